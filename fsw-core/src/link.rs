//! Commands and telemetry on the serial link, and the handler that applies
//! commands to the table store.
//!
//! A frame is `COBS(version ‖ postcard(message) ‖ CRC-32(version ‖
//! postcard(message)) LE) ‖ 0x00`: a version byte ([`LINK_VERSION`]),
//! postcard for the structure, a CRC-32/ISO-HDLC to catch corruption, COBS
//! so that 0x00 only ever delimits frames. Encoding and decoding use fixed
//! buffers of at most [`MAX_FRAME_LEN`] bytes. The byte layout of every
//! message is in `tables/README.md` (Uplink frames).

use crate::conditioned::DecisionWorkspace;
use crate::decision::{Decision, DecisionPoint, decide};
use crate::nv::Storage;
pub use crate::store::MAX_CHUNK_LEN;
use crate::store::{DumpChunk, TableKey, TableStore, UplinkError, UplinkState};
use heapless::Vec;
use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};
use tables::capacity::MAX_INPUTS;
use tables::{TableHeader, TableMeta};

/// Largest postcard message either way (a chunk or dump with its fields,
/// or a decision): at least [`MAX_COMMAND_LEN`] and [`MAX_TELEMETRY_LEN`]
/// (checked at compile time).
pub const MAX_MESSAGE_LEN: usize = MAX_CHUNK_LEN + 64;

/// The link protocol's version, the first byte of every frame body. Its
/// high bit is set so that a frame of the first protocol (no version
/// byte; its first byte a command tag 0–7) is refused as a version
/// mismatch, never read as a message. Version 2 introduced the byte and
/// writes table kinds as their header codes (1–3) instead of 0–2.
pub const LINK_VERSION: u8 = 0x82;

/// Bytes of a postcard varint holding a `u32` (lengths and enum tags).
const VARINT_U32_MAX: usize = 5;

const fn max(a: usize, b: usize) -> usize {
    if a > b { a } else { b }
}

/// Largest postcard encoding of a [`Command`]: an enum tag and the largest
/// variant's fields, from the field types' `MaxSize` (a chunk's byte slice
/// counts as its length varint and [`MAX_CHUNK_LEN`] bytes).
pub const MAX_COMMAND_LEN: usize = VARINT_U32_MAX
    + max(
        max(
            TableKey::POSTCARD_MAX_SIZE + u32::POSTCARD_MAX_SIZE,
            u32::POSTCARD_MAX_SIZE + VARINT_U32_MAX + MAX_CHUNK_LEN,
        ),
        max(
            TableKey::POSTCARD_MAX_SIZE + u32::POSTCARD_MAX_SIZE + u16::POSTCARD_MAX_SIZE,
            DecisionPoint::POSTCARD_MAX_SIZE + Vec::<f32, MAX_INPUTS>::POSTCARD_MAX_SIZE,
        ),
    );

/// Largest postcard encoding of a [`Telemetry`] message, as for
/// [`MAX_COMMAND_LEN`] (dumped bytes count as their length varint and
/// [`MAX_CHUNK_LEN`] bytes).
pub const MAX_TELEMETRY_LEN: usize = VARINT_U32_MAX
    + max(
        max(
            max(
                TableHeader::POSTCARD_MAX_SIZE,
                UplinkError::POSTCARD_MAX_SIZE,
            ),
            DumpChunk::POSTCARD_MAX_SIZE + VARINT_U32_MAX + MAX_CHUNK_LEN,
        ),
        max(
            UplinkState::POSTCARD_MAX_SIZE + Option::<TableMeta>::POSTCARD_MAX_SIZE,
            max(Decision::POSTCARD_MAX_SIZE, FrameError::POSTCARD_MAX_SIZE),
        ),
    );

const _: () = assert!(MAX_COMMAND_LEN <= MAX_MESSAGE_LEN);
const _: () = assert!(MAX_TELEMETRY_LEN <= MAX_MESSAGE_LEN);
/// Largest frame on the wire, including the CRC, COBS overhead and the
/// terminating zero.
pub const MAX_FRAME_LEN: usize = cobs::max_encoding_length(1 + MAX_MESSAGE_LEN + 4) + 1;

/// A command from the ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Command<'a> {
    /// Open an upload of `total` bytes into slot `key`.
    Begin {
        /// Target slot.
        key: TableKey,
        /// Image length in bytes.
        total: u32,
    },
    /// Image bytes at `offset`.
    Chunk {
        /// Offset of `data[0]` in the image.
        offset: u32,
        /// Up to [`MAX_CHUNK_LEN`] bytes.
        #[serde(borrow)]
        data: &'a [u8],
    },
    /// Validate the assembled image into staging.
    Commit,
    /// Make the committed table of `key` active.
    Activate {
        /// Slot.
        key: TableKey,
    },
    /// Drop the open or committed upload.
    Abort,
    /// Read `len` bytes of the active image of `key` from `offset`.
    Dump {
        /// Slot.
        key: TableKey,
        /// First byte.
        offset: u32,
        /// Bytes wanted (at most [`MAX_CHUNK_LEN`] are returned).
        len: u16,
    },
    /// Report the uplink state and the active table of `key`.
    Status {
        /// Slot.
        key: TableKey,
    },
    /// Take a go/no-go decision.
    Decide {
        /// Decision point.
        point: DecisionPoint,
        /// Navigated inputs, in the surrogate's order.
        navigated: Vec<f32, MAX_INPUTS>,
    },
}

/// A reply to the ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Telemetry<'a> {
    /// The command was applied.
    Ack,
    /// `Commit` succeeded; the header of the staged table.
    Committed(TableHeader),
    /// The command was refused; nothing changed except as the uplink rules
    /// say (a refused commit discards the upload).
    Nak(UplinkError),
    /// Dumped image bytes.
    DumpData {
        /// Where the bytes are.
        chunk: DumpChunk,
        /// The bytes.
        #[serde(borrow)]
        data: &'a [u8],
    },
    /// Uplink state and the slot's active table.
    Status {
        /// Uplink state.
        state: UplinkState,
        /// The slot's active table, if any.
        active: Option<TableMeta>,
    },
    /// A decision.
    Decision(Decision),
    /// A frame could not be decoded.
    FrameRejected(FrameError),
}

/// Why a frame could not be built or read. Each variant prints as a
/// sentence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, thiserror::Error, MaxSize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum FrameError {
    /// The message does not fit the frame buffers.
    #[error("the message is longer than a frame may carry")]
    TooLong,
    /// A received frame is longer than [`MAX_FRAME_LEN`].
    #[error("the frame has {len} bytes, more than the {capacity} a frame may have")]
    FrameTooLong {
        /// Bytes received.
        len: u32,
        /// The limit.
        capacity: u32,
    },
    /// The output buffer is too small.
    #[error("the output buffer is too small for the frame")]
    BufferTooSmall,
    /// Fewer bytes than a CRC (the terminating zero is optional).
    #[error("the frame is shorter than its CRC")]
    TooShort,
    /// The COBS encoding is broken.
    #[error("the frame's COBS encoding is broken")]
    Cobs,
    /// The CRC does not match.
    #[error("the frame's CRC does not match")]
    Crc,
    /// The message does not parse, or bytes follow it.
    #[error("the frame's message does not parse, or bytes follow it")]
    Payload,
    /// The frame is of another version of the link protocol.
    #[error("the frame is of link protocol version {found:#04x}, not {LINK_VERSION:#04x}")]
    UnsupportedVersion {
        /// Its first byte.
        found: u8,
    },
}

/// Encode `message` as a frame into `out`; returns the frame length
/// (terminating zero included).
///
/// ```
/// use fsw_core::link::{Command, FrameError, MAX_FRAME_LEN, decode_frame, encode_frame};
///
/// let mut frame = [0u8; MAX_FRAME_LEN];
/// let len = encode_frame(&Command::Chunk { offset: 256, data: &[1, 0, 2] }, &mut frame)?;
/// assert_eq!(frame[len - 1], 0); // the only zero byte ends the frame
/// let command: Command<'_> = decode_frame(&mut frame[..len])?;
/// assert_eq!(command, Command::Chunk { offset: 256, data: &[1, 0, 2] });
/// // A corrupted frame is refused.
/// let len = encode_frame(&Command::Commit, &mut frame)?;
/// frame[1] ^= 0x40;
/// assert!(decode_frame::<Command<'_>>(&mut frame[..len]).is_err());
/// # Ok::<(), FrameError>(())
/// ```
pub fn encode_frame<T: Serialize>(message: &T, out: &mut [u8]) -> Result<usize, FrameError> {
    let mut raw = [0u8; 1 + MAX_MESSAGE_LEN + 4];
    raw[0] = LINK_VERSION;
    let used = 1 + postcard::to_slice(
        message,
        raw.get_mut(1..1 + MAX_MESSAGE_LEN).unwrap_or(&mut []),
    )
    .map_err(|_| FrameError::TooLong)?
    .len();
    let crc = tables::crc32(raw.get(..used).unwrap_or(&[]));
    tables::copy_bytes(
        raw.get_mut(used..used + 4).ok_or(FrameError::TooLong)?,
        &crc.to_le_bytes(),
    );
    let encoded = cobs::try_encode(raw.get(..used + 4).unwrap_or(&[]), out)
        .map_err(|_| FrameError::BufferTooSmall)?;
    *out.get_mut(encoded).ok_or(FrameError::BufferTooSmall)? = 0;
    Ok(encoded + 1)
}

/// Decode a frame (with or without its terminating zero) in place and parse
/// its message, which may borrow from `frame`. A frame longer than
/// [`MAX_FRAME_LEN`] is refused before it is read: no encoder of this
/// protocol writes one.
pub fn decode_frame<'a, T: Deserialize<'a>>(frame: &'a mut [u8]) -> Result<T, FrameError> {
    if frame.len() > MAX_FRAME_LEN {
        return Err(FrameError::FrameTooLong {
            len: crate::surrogate::saturating_u32(frame.len()),
            capacity: crate::surrogate::saturating_u32(MAX_FRAME_LEN),
        });
    }
    let body_len = match frame.split_last() {
        Some((0, _)) => frame.len() - 1,
        Some(_) => frame.len(),
        None => return Err(FrameError::TooShort),
    };
    let body = frame.get_mut(..body_len).ok_or(FrameError::TooShort)?;
    if body.contains(&0) {
        return Err(FrameError::Cobs);
    }
    let decoded = cobs::decode_in_place(body).map_err(|_| FrameError::Cobs)?;
    let body: &'a [u8] = body.get(..decoded).ok_or(FrameError::Cobs)?;
    if body.len() < 5 {
        return Err(FrameError::TooShort);
    }
    let (covered, crc) = body.split_at(body.len() - 4);
    let mut stored = [0u8; 4];
    tables::copy_bytes(&mut stored, crc);
    if u32::from_le_bytes(stored) != tables::crc32(covered) {
        return Err(FrameError::Crc);
    }
    let Some((&version, message)) = covered.split_first() else {
        return Err(FrameError::TooShort);
    };
    if version != LINK_VERSION {
        return Err(FrameError::UnsupportedVersion { found: version });
    }
    match postcard::take_from_bytes(message) {
        Ok((value, [])) => Ok(value),
        _ => Err(FrameError::Payload),
    }
}

/// Apply one command frame to `store` (a decision uses `workspace`) and write
/// the reply frame into `reply` (at least [`MAX_FRAME_LEN`] bytes); returns
/// the reply length. An `Activate` is acknowledged only once the table is
/// in the store's non-volatile storage.
pub fn handle_frame<S: Storage>(
    store: &mut TableStore<S>,
    workspace: &mut DecisionWorkspace,
    frame: &mut [u8],
    reply: &mut [u8],
) -> Result<usize, FrameError> {
    let mut dump = [0u8; MAX_CHUNK_LEN];
    let telemetry = match decode_frame::<Command<'_>>(frame) {
        Ok(command) => handle_command(store, workspace, &command, &mut dump),
        Err(error) => Telemetry::FrameRejected(error),
    };
    encode_frame(&telemetry, reply)
}

/// Apply one command to `store`; `dump` receives dumped bytes.
pub fn handle_command<'d, S: Storage>(
    store: &mut TableStore<S>,
    workspace: &mut DecisionWorkspace,
    command: &Command<'_>,
    dump: &'d mut [u8; MAX_CHUNK_LEN],
) -> Telemetry<'d> {
    let ack = |result: Result<(), UplinkError>| match result {
        Ok(()) => Telemetry::Ack,
        Err(error) => Telemetry::Nak(error),
    };
    match command {
        Command::Begin { key, total } => ack(store.begin(*key, *total)),
        Command::Chunk { offset, data } => ack(store.chunk(*offset, data)),
        Command::Commit => match store.commit() {
            Ok(header) => Telemetry::Committed(header),
            Err(error) => Telemetry::Nak(error),
        },
        Command::Activate { key } => ack(store.activate(*key)),
        Command::Abort => {
            store.abort();
            Telemetry::Ack
        }
        Command::Dump { key, offset, len } => {
            let wanted = usize::from(*len).min(MAX_CHUNK_LEN);
            let window = dump.get_mut(..wanted).unwrap_or(&mut []);
            match store.dump(*key, *offset, window) {
                Ok(chunk) => Telemetry::DumpData {
                    chunk,
                    data: dump.get(..chunk.len as usize).unwrap_or(&[]),
                },
                Err(error) => Telemetry::Nak(error),
            }
        }
        Command::Status { key } => Telemetry::Status {
            state: store.state(),
            active: store.active_meta(*key),
        },
        Command::Decide { point, navigated } => {
            Telemetry::Decision(decide(store, workspace, *point, navigated))
        }
    }
}

/// The commands that upload `image` into slot `key` and make it active, in
/// order: `Begin`, the image in `Chunk`s of `chunk_len` bytes (at most
/// [`MAX_CHUNK_LEN`]; 0 means the largest), `Commit`, `Activate`. This is
/// the ground side of an upload, used by the ground's uplink, the
/// in-the-loop simulators and the tests alike. The chunks borrow `image`.
pub fn upload_commands(
    key: TableKey,
    image: &[u8],
    chunk_len: usize,
) -> impl Iterator<Item = Command<'_>> + '_ {
    let chunk_len = if chunk_len == 0 {
        MAX_CHUNK_LEN
    } else {
        chunk_len.min(MAX_CHUNK_LEN)
    };
    let total = crate::surrogate::saturating_u32(image.len());
    let chunks = image
        .chunks(chunk_len)
        .enumerate()
        .map(move |(index, data)| Command::Chunk {
            offset: crate::surrogate::saturating_u32(index.saturating_mul(chunk_len)),
            data,
        });
    core::iter::once(Command::Begin { key, total })
        .chain(chunks)
        .chain([Command::Commit, Command::Activate { key }])
}
