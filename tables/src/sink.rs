//! A postcard output flavor that never needs a buffer of its own: it streams
//! the serialised bytes into a running CRC and either counts them, copies a
//! window of them into the caller's buffer, or compares them with reference
//! bytes. This is how an image is written, dumped chunk by chunk from a
//! decoded table, and checked for canonical encoding, all in fixed memory.

use crate::crc32::{self, Crc32Digest};
use postcard::ser_flavors::Flavor;

/// What the sink does with each byte besides the CRC.
pub(crate) enum SinkMode<'a> {
    /// Only count.
    Count,
    /// Copy the bytes whose absolute position lies in
    /// `[window_start, window_start + out.len())` into `out`.
    Window {
        /// Destination of the window.
        out: &'a mut [u8],
        /// Absolute position of `out[0]`.
        window_start: usize,
    },
    /// Compare with `reference`; any difference (including a longer stream)
    /// sets `mismatch`.
    Compare {
        /// Bytes the stream must reproduce.
        reference: &'a [u8],
        /// Set on the first difference.
        mismatch: bool,
    },
}

/// Streaming sink; see the module documentation.
pub(crate) struct Sink<'a> {
    /// Absolute position of the next byte.
    pub position: usize,
    /// Running CRC over everything fed so far (kept by a window only: a
    /// count is a length, a comparison's reference had its CRC checked).
    pub crc: Crc32Digest,
    /// What to do with the bytes.
    pub mode: SinkMode<'a>,
}

impl<'a> Sink<'a> {
    /// A sink starting at absolute position zero.
    pub fn new(mode: SinkMode<'a>) -> Sink<'a> {
        Sink {
            position: 0,
            crc: crc32::digest(),
            mode,
        }
    }

    /// Feed bytes (header, payload or trailer). Only a window keeps the
    /// CRC (the per-call update was a third of a 715-term table's load on
    /// the Cortex-M4F).
    pub fn feed(&mut self, data: &[u8]) {
        match &mut self.mode {
            // A count is only a length.
            SinkMode::Count => {}
            SinkMode::Window { out, window_start } => {
                self.crc.update(data);
                copy_window(out, *window_start, self.position, data);
            }
            SinkMode::Compare {
                reference,
                mismatch,
            } => {
                let end = self.position.saturating_add(data.len());
                let same = reference
                    .get(self.position..end)
                    .is_some_and(|expected| expected.iter().zip(data).all(|(a, b)| a == b));
                if !same {
                    *mismatch = true;
                }
            }
        }
        self.position = self.position.saturating_add(data.len());
    }

    /// Feed bytes that are not covered by the CRC (the CRC trailer itself).
    pub fn feed_uncovered(&mut self, data: &[u8]) {
        if let SinkMode::Window { out, window_start } = &mut self.mode {
            copy_window(out, *window_start, self.position, data);
        }
        self.position = self.position.saturating_add(data.len());
    }
}

/// Copy the part of `data` (at absolute `position`) that falls inside the
/// window `[window_start, window_start + out.len())`.
fn copy_window(out: &mut [u8], window_start: usize, position: usize, data: &[u8]) {
    let window_end = window_start.saturating_add(out.len());
    let data_end = position.saturating_add(data.len());
    let start = position.max(window_start);
    let end = data_end.min(window_end);
    if start >= end {
        return;
    }
    if let (Some(dst), Some(src)) = (
        out.get_mut(start - window_start..end - window_start),
        data.get(start - position..end - position),
    ) {
        crate::copy_bytes(dst, src);
    }
}

/// A borrowed sink so that the caller keeps the state after serialisation.
pub(crate) struct SinkRef<'s, 'a>(pub &'s mut Sink<'a>);

impl Flavor for SinkRef<'_, '_> {
    type Output = ();

    fn try_extend(&mut self, data: &[u8]) -> postcard::Result<()> {
        self.0.feed(data);
        Ok(())
    }

    fn try_push(&mut self, data: u8) -> postcard::Result<()> {
        self.0.feed(&[data]);
        Ok(())
    }

    fn finalize(self) -> postcard::Result<()> {
        Ok(())
    }
}
