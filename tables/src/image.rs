//! Whole images: encode a validated table, decode and validate bytes.

use crate::capacity::MAX_IMAGE_LEN;
use crate::error::{Dimension, TableError};
use crate::header::{HEADER_LEN, TRAILER_LEN, TableHeader, TableKind, TableMeta, saturating_u32};
use crate::sink::{Sink, SinkMode, SinkRef};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// A table payload: a postcard-serialisable structure of one kind with its
/// own validation.
pub trait TablePayload: Serialize + DeserializeOwned + Default {
    /// Header kind of this payload.
    const KIND: TableKind;

    /// Parse `payload` into `place`, overwriting it (used by
    /// [`decode_into`] so that a large table is never built on the stack).
    /// The default parses a value and moves it in: fine for small tables.
    fn parse_into(payload: &[u8], place: &mut Self) -> Result<(), TableError> {
        *place = postcard::from_bytes(payload).map_err(|_| TableError::PayloadMalformed)?;
        Ok(())
    }

    /// Check the declared dimensions at the start of an encoded payload
    /// against the compile-time capacities, before the full payload is
    /// parsed, so that an oversize table gets
    /// [`TableError::DimensionOverCapacity`] rather than a parse error.
    fn check_declared_dimensions(payload: &[u8]) -> Result<(), TableError>;

    /// Check every value of a parsed payload.
    fn validate(&self) -> Result<(), TableError>;

    /// Check that the content belongs in slot `table_id` of its kind (the
    /// header's id). Most kinds fit any slot; the store refuses ids it has
    /// no slot for.
    fn check_slot(&self, table_id: u16) -> Result<(), TableError> {
        let _ = table_id;
        Ok(())
    }

    /// Whether `payload` is exactly postcard's encoding of `self` (the
    /// canonical-encoding check of [`decode_into`]). The default streams
    /// postcard's encoding of `self` against the payload.
    fn is_encoding_of_self(&self, payload: &[u8]) -> bool {
        reproduces(self, payload)
    }
}

/// Whether postcard's encoding of `value` is exactly `payload`.
pub(crate) fn reproduces<T: Serialize + ?Sized>(value: &T, payload: &[u8]) -> bool {
    let mut check = Sink::new(SinkMode::Compare {
        reference: payload,
        mismatch: false,
    });
    postcard::serialize_with_flavor(value, SinkRef(&mut check)).is_ok()
        && check.position == payload.len()
        && matches!(
            check.mode,
            SinkMode::Compare {
                mismatch: false,
                ..
            }
        )
}

/// Stream the image of `table` through `sink`: header, payload, CRC.
fn stream<T: TablePayload>(
    meta: &TableMeta,
    table: &T,
    payload_len: u32,
    sink: &mut Sink<'_>,
) -> Result<(), TableError> {
    let header = TableHeader {
        kind: T::KIND,
        meta: *meta,
        payload_len,
    };
    sink.feed(&header.to_bytes());
    postcard::serialize_with_flavor(table, SinkRef(sink))
        .map_err(|_| TableError::SerializeFailed)?;
    let crc = sink.crc.clone().finalize();
    sink.feed_uncovered(&crc.to_le_bytes());
    Ok(())
}

/// Payload length of `table` in bytes.
fn payload_len<T: TablePayload>(table: &T) -> Result<u32, TableError> {
    let mut counter = Sink::new(SinkMode::Count);
    postcard::serialize_with_flavor(table, SinkRef(&mut counter))
        .map_err(|_| TableError::SerializeFailed)?;
    Ok(saturating_u32(counter.position))
}

/// Length in bytes of the image of `table` (validated first).
pub fn encoded_len<T: TablePayload>(table: &T) -> Result<usize, TableError> {
    table.validate()?;
    let len = HEADER_LEN + payload_len(table)? as usize + TRAILER_LEN;
    if len > MAX_IMAGE_LEN {
        return Err(TableError::DimensionOverCapacity {
            dimension: Dimension::ImageLength,
            value: saturating_u32(len),
            capacity: saturating_u32(MAX_IMAGE_LEN),
        });
    }
    Ok(len)
}

/// Write the image of `table` into `buf`; returns the image length.
/// The table is validated first: an invalid table is never written.
pub fn encode<T: TablePayload>(
    meta: &TableMeta,
    table: &T,
    buf: &mut [u8],
) -> Result<usize, TableError> {
    let len = encoded_len(table)?;
    let slots = crate::ids::slots(T::KIND);
    if usize::from(meta.table_id) >= slots {
        return Err(TableError::NoSlot {
            kind: T::KIND,
            table_id: meta.table_id,
            last: saturating_u32(slots.saturating_sub(1)) as u16,
        });
    }
    table.check_slot(meta.table_id)?;
    let Some(out) = buf.get_mut(..len) else {
        return Err(TableError::BufferTooSmall {
            needed: saturating_u32(len),
        });
    };
    encode_window(meta, table, 0, out)
}

/// Write bytes `[offset, offset + out.len())` of the image of `table` into
/// `out` (bytes past the image end are left untouched); returns the whole
/// image length. Lets a stored table be dumped chunk by chunk without a
/// buffer for the whole image. It does not re-validate `table` (that is
/// quadratic in the term count): use it for tables that were validated on
/// the way in; [`encode`] validates.
pub fn encode_window<T: TablePayload>(
    meta: &TableMeta,
    table: &T,
    offset: usize,
    out: &mut [u8],
) -> Result<usize, TableError> {
    let payload = payload_len(table)?;
    let len = HEADER_LEN + payload as usize + TRAILER_LEN;
    let mut sink = Sink::new(SinkMode::Window {
        out,
        window_start: offset,
    });
    stream(meta, table, payload, &mut sink)?;
    Ok(len)
}

/// Check the framing of an image (length, magic, version, kind, reserved
/// bytes, declared length, CRC) and return its header. The payload is not
/// parsed; [`decode`] does that.
pub fn decode_header(bytes: &[u8]) -> Result<TableHeader, TableError> {
    let header = read_header(bytes)?;
    let crc_at = bytes.len() - TRAILER_LEN;
    let (covered, trailer) = bytes.split_at(crc_at);
    let mut stored = [0u8; TRAILER_LEN];
    crate::copy_bytes(&mut stored, trailer);
    let stored = u32::from_le_bytes(stored);
    let computed = crate::crc32::crc32(covered);
    if stored != computed {
        return Err(TableError::CrcMismatch { stored, computed });
    }
    Ok(header)
}

/// The framing checks of [`decode_header`] without the CRC: for routing an
/// image to its slot before [`decode_into`] checks all of it (the CRC of a
/// 30 KB image is 200,000 instructions on a Cortex-M4F; computed once).
/// Nothing read here may be trusted before that.
pub fn read_header(bytes: &[u8]) -> Result<TableHeader, TableError> {
    if bytes.len() < HEADER_LEN + TRAILER_LEN {
        return Err(TableError::TooShort {
            len: saturating_u32(bytes.len()),
        });
    }
    let over = |capacity: usize| TableError::DimensionOverCapacity {
        dimension: Dimension::ImageLength,
        value: saturating_u32(bytes.len()),
        capacity: saturating_u32(capacity),
    };
    if bytes.len() > MAX_IMAGE_LEN {
        return Err(over(MAX_IMAGE_LEN));
    }
    let header = TableHeader::parse(bytes)?;
    let actual_payload = bytes.len() - HEADER_LEN - TRAILER_LEN;
    if header.payload_len as usize != actual_payload {
        return Err(TableError::LengthMismatch {
            declared_payload: header.payload_len,
            actual_payload: saturating_u32(actual_payload),
        });
    }
    let kind_capacity = crate::capacity::max_image_len(header.kind);
    if bytes.len() > kind_capacity {
        return Err(over(kind_capacity));
    }
    Ok(header)
}

/// Decode and fully validate an image of kind `T`, returning the table by
/// value (on the ground; on board use [`decode_into`]).
pub fn decode<T: TablePayload>(bytes: &[u8]) -> Result<(TableHeader, T), TableError> {
    let mut table = T::default();
    let header = decode_into(bytes, &mut table)?;
    Ok((header, table))
}

/// Decode and fully validate an image of kind `T` into `place`, which is
/// overwritten even when the image is refused (decode into a staging
/// buffer, never into a table in use).
///
/// Checks: framing ([`decode_header`]), kind, declared dimensions against
/// capacity, payload structure, every value, that the content belongs in
/// the header's slot ([`TablePayload::check_slot`]), and that the payload is the
/// canonical encoding of the decoded table (so that re-encoding the table
/// reproduces the image byte for byte).
pub fn decode_into<T: TablePayload>(
    bytes: &[u8],
    place: &mut T,
) -> Result<TableHeader, TableError> {
    let header = decode_header(bytes)?;
    if header.kind != T::KIND {
        return Err(TableError::WrongKind {
            expected: T::KIND,
            found: header.kind,
        });
    }
    let payload = bytes
        .get(HEADER_LEN..bytes.len() - TRAILER_LEN)
        .ok_or(TableError::PayloadMalformed)?;
    T::check_declared_dimensions(payload)?;
    T::parse_into(payload, place)?;
    let table: &T = place;
    table.validate()?;
    table.check_slot(header.meta.table_id)?;
    if !table.is_encoding_of_self(payload) {
        return Err(TableError::NonCanonicalPayload);
    }
    Ok(header)
}
