//! The fixed 60-byte image header (little-endian, byte-addressed so that it
//! can be written and read without postcard).

use crate::error::TableError;

/// First four bytes of every table image: ASCII `"DTBL"`.
pub const MAGIC: [u8; 4] = *b"DTBL";
/// Format version this crate writes and accepts. Bumped on any change to the
/// byte layout of the header or of any payload.
pub const FORMAT_VERSION: u16 = 2;
/// Header length in bytes.
pub const HEADER_LEN: usize = 60;
/// Trailer (CRC-32) length in bytes.
pub const TRAILER_LEN: usize = 4;

const OFFSET_MAGIC: usize = 0;
const OFFSET_VERSION: usize = 4;
const OFFSET_KIND: usize = 6;
const OFFSET_RESERVED: usize = 7;
const OFFSET_TABLE_ID: usize = 8;
const OFFSET_RESERVED_2: usize = 10;
const OFFSET_TABLE_VERSION: usize = 12;
const OFFSET_PAYLOAD_LEN: usize = 16;
const OFFSET_CREATION_TIME: usize = 20;
const OFFSET_PROVENANCE: usize = 28;

/// The kind of a table, byte 6 of the header.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
pub enum TableKind {
    /// A multivariate Chebyshev surrogate ([`SurrogateTable`](crate::SurrogateTable)).
    Surrogate = 1,
    /// Go/no-go thresholds ([`LimitsTable`](crate::LimitsTable)).
    Limits = 2,
    /// Settle-region boundary ([`SettleBoundaryTable`](crate::SettleBoundaryTable)).
    SettleBoundary = 3,
}

impl TableKind {
    /// All kinds, in code order.
    pub const ALL: [TableKind; 3] = [
        TableKind::Surrogate,
        TableKind::Limits,
        TableKind::SettleBoundary,
    ];

    /// The kind with header code `code`, if any.
    pub fn from_code(code: u8) -> Option<TableKind> {
        match code {
            1 => Some(TableKind::Surrogate),
            2 => Some(TableKind::Limits),
            3 => Some(TableKind::SettleBoundary),
            _ => None,
        }
    }

    /// The header code of this kind.
    pub fn code(self) -> u8 {
        self as u8
    }
}

/// A kind is written as its header code (one byte, `1` Surrogate, `2`
/// Limits, `3` SettleBoundary) wherever it is serialised: in the uplink's
/// slot keys and telemetry as in the image header and the flash record.
/// One numbering, everywhere.
impl serde::Serialize for TableKind {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_u8(self.code())
    }
}

impl<'de> serde::Deserialize<'de> for TableKind {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let code = <u8 as serde::Deserialize>::deserialize(deserializer)?;
        TableKind::from_code(code).ok_or_else(|| {
            <D::Error as serde::de::Error>::invalid_value(
                serde::de::Unexpected::Unsigned(u64::from(code)),
                &"a table kind code: 1, 2 or 3",
            )
        })
    }
}

impl postcard::experimental::max_size::MaxSize for TableKind {
    /// One byte: postcard writes a `u8` as itself.
    const POSTCARD_MAX_SIZE: usize = 1;
}

/// What the ground says about a table besides its content: identity,
/// version, creation time and provenance.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    postcard::experimental::max_size::MaxSize,
)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TableMeta {
    /// Slot the table is meant for, within its kind (see the ICD's table-id
    /// assignments).
    pub table_id: u16,
    /// Version of this table's content, set by the ground. The store does
    /// not enforce an order: going back to an older table is the ground's
    /// decision.
    pub table_version: u32,
    /// Creation time, seconds since 1970-01-01T00:00:00 UTC.
    pub creation_time_s: u64,
    /// SHA-256 of the provenance record (scenario, code revision, settings)
    /// kept on the ground beside the image.
    pub provenance_digest: [u8; 32],
}

/// A decoded, structurally valid header.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    postcard::experimental::max_size::MaxSize,
)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TableHeader {
    /// Kind of the payload.
    pub kind: TableKind,
    /// Identity, version, creation time and provenance.
    pub meta: TableMeta,
    /// Payload length in bytes.
    pub payload_len: u32,
}

impl TableHeader {
    /// Total image length this header announces (header + payload + CRC).
    pub fn image_len(&self) -> usize {
        HEADER_LEN
            .saturating_add(self.payload_len as usize)
            .saturating_add(TRAILER_LEN)
    }

    /// The 60 header bytes.
    pub fn to_bytes(&self) -> [u8; HEADER_LEN] {
        let mut out = [0u8; HEADER_LEN];
        put(&mut out, OFFSET_MAGIC, &MAGIC);
        put(&mut out, OFFSET_VERSION, &FORMAT_VERSION.to_le_bytes());
        put(&mut out, OFFSET_KIND, &[self.kind.code()]);
        put(&mut out, OFFSET_RESERVED, &[0]);
        put(&mut out, OFFSET_TABLE_ID, &self.meta.table_id.to_le_bytes());
        put(&mut out, OFFSET_RESERVED_2, &[0, 0]);
        put(
            &mut out,
            OFFSET_TABLE_VERSION,
            &self.meta.table_version.to_le_bytes(),
        );
        put(
            &mut out,
            OFFSET_PAYLOAD_LEN,
            &self.payload_len.to_le_bytes(),
        );
        put(
            &mut out,
            OFFSET_CREATION_TIME,
            &self.meta.creation_time_s.to_le_bytes(),
        );
        put(&mut out, OFFSET_PROVENANCE, &self.meta.provenance_digest);
        out
    }

    /// Parse and check the header at the start of `bytes` (magic, version,
    /// kind, reserved bytes). Lengths and CRC are checked by
    /// [`decode`](crate::decode).
    pub fn parse(bytes: &[u8]) -> Result<TableHeader, TableError> {
        let Some(header) = bytes.get(..HEADER_LEN) else {
            return Err(TableError::TooShort {
                len: saturating_u32(bytes.len()),
            });
        };
        if take::<4>(header, OFFSET_MAGIC) != MAGIC {
            return Err(TableError::BadMagic);
        }
        let version = u16::from_le_bytes(take(header, OFFSET_VERSION));
        if version != FORMAT_VERSION {
            return Err(TableError::UnsupportedVersion { found: version });
        }
        let [kind_code] = take::<1>(header, OFFSET_KIND);
        let kind =
            TableKind::from_code(kind_code).ok_or(TableError::UnknownKind { found: kind_code })?;
        if take::<1>(header, OFFSET_RESERVED) != [0]
            || take::<2>(header, OFFSET_RESERVED_2) != [0, 0]
        {
            return Err(TableError::ReservedNotZero);
        }
        let table_id = u16::from_le_bytes(take(header, OFFSET_TABLE_ID));
        let slots = crate::ids::slots(kind);
        if usize::from(table_id) >= slots {
            return Err(TableError::NoSlot {
                kind,
                table_id,
                last: u16::try_from(slots.saturating_sub(1)).unwrap_or(u16::MAX),
            });
        }
        Ok(TableHeader {
            kind,
            meta: TableMeta {
                table_id: u16::from_le_bytes(take(header, OFFSET_TABLE_ID)),
                table_version: u32::from_le_bytes(take(header, OFFSET_TABLE_VERSION)),
                creation_time_s: u64::from_le_bytes(take(header, OFFSET_CREATION_TIME)),
                provenance_digest: take(header, OFFSET_PROVENANCE),
            },
            payload_len: u32::from_le_bytes(take(header, OFFSET_PAYLOAD_LEN)),
        })
    }
}

/// `usize` to `u32`, saturating (lengths in errors).
pub(crate) fn saturating_u32(value: usize) -> u32 {
    u32::try_from(value).unwrap_or(u32::MAX)
}

/// Copy `value` into `out` at `offset`; offsets are constants inside the
/// header, so the range always exists.
fn put(out: &mut [u8; HEADER_LEN], offset: usize, value: &[u8]) {
    if let Some(dst) = out.get_mut(offset..offset + value.len()) {
        crate::copy_bytes(dst, value);
    }
}

/// Read `N` bytes at `offset` of a header slice (zeros if out of range,
/// which the constant offsets exclude).
fn take<const N: usize>(header: &[u8], offset: usize) -> [u8; N] {
    let mut out = [0u8; N];
    if let Some(src) = header.get(offset..offset + N) {
        crate::copy_bytes(&mut out, src);
    }
    out
}
