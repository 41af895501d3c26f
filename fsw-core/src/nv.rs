//! Tables in non-volatile memory, safe against a power loss at any write.
//!
//! **Storage.** [`Storage`] is a page-erased, memory-mapped memory (NOR
//! flash on board): reads are a slice, writes program bytes that were
//! erased (bits go 1 → 0 only), erasing sets a page to 0xFF.
//! [`RamStorage`] backs it with RAM (tests, emulators);
//! [`SimulatedFlash`] adds flash rules and a power cut injected at any
//! chosen write (program or erase), which leaves that write torn.
//!
//! **Layout** ([`NvLayout`]). Every table slot (kind, id) has two banks,
//! each a whole number of pages large enough for a record header and the
//! largest image of its kind (plus 3 bytes of alignment shift). A record
//! is a 24-byte header — magic `DTNV`, kind, shift, table id, sequence
//! number, image length, the image's CRC-32 (its trailer) and the CRC-32 of the header's first
//! 20 bytes — followed, `shift` bytes later, by the image. The shift puts a
//! surrogate's coefficient array on a 4-byte boundary, so that the flight
//! core evaluates it where it is stored, as `f32`.
//!
//! **Writing** (by the [`TableStore`](crate::store::TableStore), which owns
//! the storage): an upload erases the bank that does not hold the slot's
//! active table and programs the image into it as chunks arrive, each read
//! back; `activate` programs the record header last, with the next
//! sequence number. Until the header's last byte is written the new record
//! is not valid (its header CRC fails), and the active bank is never
//! touched: a power loss at any write leaves the old table or the new one,
//! never a mix.
//!
//! **Reading** ([`TableStore::open`](crate::store::TableStore::open), at
//! boot): per slot, the valid records (magic, header CRC, length within the
//! bank, the image's trailer equal to the record's CRC), newest first
//! (serial arithmetic on the sequence numbers), each validated in full in
//! place (its CRC computed once, there); the first that passes becomes
//! active.

use crate::store::{TableKey, UplinkError};
use tables::{TRAILER_LEN, TableKind, slots};

/// Bytes of a record header.
pub const RECORD_HEADER_LEN: usize = 24;
/// Page size of the reference processor class's flash (a 2 KiB sector).
pub const REFERENCE_PAGE_LEN: usize = 2048;
/// Largest shift of an image behind its record header (alignment).
pub const MAX_SHIFT: usize = 3;
/// "DTNV", little-endian.
const RECORD_MAGIC: u32 = u32::from_le_bytes(*b"DTNV");

/// Why a storage operation failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum StorageError {
    /// An address outside the storage.
    #[error("an address outside the storage")]
    OutOfRange,
    /// Programming would need a 0 → 1 transition (the bytes were not
    /// erased).
    #[error("programming bytes that were not erased")]
    NotErased,
    /// The power failed during the write (nothing more is written).
    #[error("power lost during a write")]
    PowerLost,
    /// The storage is smaller than the layout needs.
    #[error("the storage holds {available} bytes, the layout needs {needed}")]
    TooSmall {
        /// Bytes the layout needs.
        needed: u32,
        /// Bytes the storage has.
        available: u32,
    },
    /// Reading back differs from what was programmed.
    #[error("the bytes read back differ from the bytes programmed")]
    Verify,
    /// The storage does not start on a 4-byte boundary (tables are read in
    /// place as `f32`).
    #[error("the storage does not start on a 4-byte boundary")]
    Misaligned,
}

/// A page-erased, memory-mapped non-volatile memory.
pub trait Storage {
    /// Bytes per erase page (a multiple of 4).
    fn page_len(&self) -> usize;
    /// The whole memory (memory-mapped reads), starting on a 4-byte
    /// boundary.
    fn contents(&self) -> &[u8];
    /// Program `data` at `offset`; the bytes must have been erased.
    fn program(&mut self, offset: usize, data: &[u8]) -> Result<(), StorageError>;
    /// Erase page `page` (every byte 0xFF).
    fn erase(&mut self, page: usize) -> Result<(), StorageError>;
}

/// The bytes `[offset, offset + len)` of `bytes`, if inside.
fn span(bytes: &mut [u8], offset: usize, len: usize) -> Result<&mut [u8], StorageError> {
    let end = offset.checked_add(len).ok_or(StorageError::OutOfRange)?;
    bytes.get_mut(offset..end).ok_or(StorageError::OutOfRange)
}

/// The bytes of page `page`, if inside.
fn page_span(bytes: &mut [u8], page: usize, page_len: usize) -> Result<&mut [u8], StorageError> {
    let start = page.checked_mul(page_len).ok_or(StorageError::OutOfRange)?;
    span(bytes, start, page_len)
}

/// Storage in RAM: programs any bytes (no flash rules), for tests and
/// emulated targets. `B` is the memory: `&'static mut [u8]` on a target, a
/// `Vec<u8>` on a host.
#[derive(Debug)]
pub struct RamStorage<B> {
    bytes: B,
    page_len: usize,
}

impl<B: AsRef<[u8]> + AsMut<[u8]>> RamStorage<B> {
    /// Storage over `bytes` with pages of `page_len` bytes.
    pub fn new(bytes: B, page_len: usize) -> RamStorage<B> {
        RamStorage {
            bytes,
            page_len: page_len.max(1),
        }
    }

    /// The memory back.
    pub fn into_inner(self) -> B {
        self.bytes
    }
}

impl<B: AsRef<[u8]> + AsMut<[u8]>> Storage for RamStorage<B> {
    fn page_len(&self) -> usize {
        self.page_len
    }

    fn contents(&self) -> &[u8] {
        self.bytes.as_ref()
    }

    fn program(&mut self, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        tables::copy_bytes(span(self.bytes.as_mut(), offset, data.len())?, data);
        Ok(())
    }

    fn erase(&mut self, page: usize) -> Result<(), StorageError> {
        page_span(self.bytes.as_mut(), page, self.page_len)?
            .iter_mut()
            .for_each(|b| *b = 0xff);
        Ok(())
    }
}

/// Heap memory for a [`RamStorage`] or [`SimulatedFlash`] on a host
/// (feature `alloc`), on a 4-byte boundary whatever the allocator.
#[cfg(feature = "alloc")]
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostMemory(alloc::vec::Vec<u32>);

#[cfg(feature = "alloc")]
impl HostMemory {
    /// `len` bytes (rounded up to a multiple of 4), every one 0xFF (a new
    /// part).
    pub fn erased(len: usize) -> HostMemory {
        HostMemory(alloc::vec![u32::MAX; len.div_ceil(4)])
    }
}

#[cfg(feature = "alloc")]
impl AsRef<[u8]> for HostMemory {
    fn as_ref(&self) -> &[u8] {
        bytemuck::cast_slice(&self.0)
    }
}

#[cfg(feature = "alloc")]
impl AsMut<[u8]> for HostMemory {
    fn as_mut(&mut self) -> &mut [u8] {
        bytemuck::cast_slice_mut(&mut self.0)
    }
}

/// Flash-like storage with an injected power cut: programming needs
/// erased bytes, and the write number `cut_at` (0-based, programs and
/// erases counted together) is torn — half of its bytes written — after
/// which every write fails with [`StorageError::PowerLost`].
#[derive(Debug)]
pub struct SimulatedFlash<B> {
    bytes: B,
    page_len: usize,
    cut_at: Option<u32>,
    writes: u32,
}

impl<B: AsRef<[u8]> + AsMut<[u8]>> SimulatedFlash<B> {
    /// Flash over `bytes` (as found: call [`Self::erase_all`] for a new
    /// part) with pages of `page_len` bytes, losing power at write
    /// `cut_at` if given.
    pub fn new(bytes: B, page_len: usize, cut_at: Option<u32>) -> SimulatedFlash<B> {
        SimulatedFlash {
            bytes,
            page_len: page_len.max(1),
            cut_at,
            writes: 0,
        }
    }

    /// Every byte 0xFF (a new part; not counted as writes).
    pub fn erase_all(&mut self) {
        self.bytes.as_mut().iter_mut().for_each(|b| *b = 0xff);
    }

    /// The memory back (what a reset finds).
    pub fn into_inner(self) -> B {
        self.bytes
    }

    /// Writes attempted so far (the torn one included).
    pub fn writes(&self) -> u32 {
        self.writes
    }

    /// Count a write; `Ok(true)` when this one is torn.
    fn count(&mut self) -> Result<bool, StorageError> {
        let number = self.writes;
        self.writes = self.writes.saturating_add(1);
        match self.cut_at {
            Some(cut) if number > cut => Err(StorageError::PowerLost),
            Some(cut) => Ok(number == cut),
            None => Ok(false),
        }
    }
}

impl<B: AsRef<[u8]> + AsMut<[u8]>> Storage for SimulatedFlash<B> {
    fn page_len(&self) -> usize {
        self.page_len
    }

    fn contents(&self) -> &[u8] {
        self.bytes.as_ref()
    }

    fn program(&mut self, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        let torn = self.count()?;
        let target = span(self.bytes.as_mut(), offset, data.len())?;
        if target.iter().zip(data).any(|(&old, &new)| old & new != new) {
            return Err(StorageError::NotErased);
        }
        let written = if torn { data.len() / 2 } else { data.len() };
        for (old, &new) in target.iter_mut().zip(data).take(written) {
            *old &= new;
        }
        if torn {
            Err(StorageError::PowerLost)
        } else {
            Ok(())
        }
    }

    fn erase(&mut self, page: usize) -> Result<(), StorageError> {
        let torn = self.count()?;
        let target = page_span(self.bytes.as_mut(), page, self.page_len)?;
        let erased = if torn { target.len() / 2 } else { target.len() };
        target.iter_mut().take(erased).for_each(|b| *b = 0xff);
        if torn {
            Err(StorageError::PowerLost)
        } else {
            Ok(())
        }
    }
}

/// The largest image of a kind (the ICD's, [`tables::capacity::max_image_len`]).
pub use tables::capacity::max_image_len;

/// Where each slot's two banks are, for a page size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NvLayout {
    page_len: usize,
}

impl NvLayout {
    /// The layout for pages of `page_len` bytes.
    pub const fn new(page_len: usize) -> NvLayout {
        NvLayout {
            page_len: if page_len == 0 { 1 } else { page_len },
        }
    }

    /// Bytes of one bank of a slot of `kind` (whole pages).
    pub const fn bank_len(&self, kind: TableKind) -> usize {
        (RECORD_HEADER_LEN + MAX_SHIFT + max_image_len(kind)).div_ceil(self.page_len)
            * self.page_len
    }

    /// Bytes per page.
    pub const fn page_len(&self) -> usize {
        self.page_len
    }

    /// Offset of bank `bank` (0 or 1) of slot `key`.
    pub fn bank_offset(&self, key: TableKey, bank: usize) -> Option<usize> {
        if !key.has_slot() || bank > 1 {
            return None;
        }
        let mut offset = 0usize;
        for kind in TableKind::ALL {
            let bank_len = self.bank_len(kind);
            if kind == key.kind {
                return Some(offset + (usize::from(key.table_id) * 2 + bank) * bank_len);
            }
            offset += slots(kind) * 2 * bank_len;
        }
        None
    }

    /// Bytes the whole layout needs.
    pub const fn total_len(&self) -> usize {
        slots(TableKind::Surrogate) * 2 * self.bank_len(TableKind::Surrogate)
            + slots(TableKind::Limits) * 2 * self.bank_len(TableKind::Limits)
            + slots(TableKind::SettleBoundary) * 2 * self.bank_len(TableKind::SettleBoundary)
    }

    /// Whether `storage` holds this layout: large enough, of this page
    /// size (a multiple of 4), starting on a 4-byte boundary.
    pub fn check(&self, storage: &dyn Storage) -> Result<(), StorageError> {
        let available = storage.contents().len();
        if !storage.contents().as_ptr().addr().is_multiple_of(4) || !self.page_len.is_multiple_of(4)
        {
            return Err(StorageError::Misaligned);
        }
        if available < self.total_len() || storage.page_len() != self.page_len {
            return Err(StorageError::TooSmall {
                needed: u32::try_from(self.total_len()).unwrap_or(u32::MAX),
                available: u32::try_from(available).unwrap_or(u32::MAX),
            });
        }
        Ok(())
    }
}

/// Every slot key, in layout order.
pub fn all_keys() -> impl Iterator<Item = TableKey> {
    TableKind::ALL.into_iter().flat_map(|kind| {
        (0..slots(kind)).map(move |id| TableKey {
            kind,
            table_id: u16::try_from(id).unwrap_or(u16::MAX),
        })
    })
}

/// A record header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct RecordHeader {
    pub key: TableKey,
    /// Bytes between the record header and the image (≤ [`MAX_SHIFT`]).
    pub shift: u8,
    pub sequence: u32,
    pub image_len: u32,
    /// The image's own CRC-32 (its trailer): a record names the image it
    /// was written for; the CRC itself is checked when the image is
    /// validated, once.
    pub image_crc: u32,
}

impl RecordHeader {
    pub fn encode(&self) -> [u8; RECORD_HEADER_LEN] {
        let mut bytes = [0u8; RECORD_HEADER_LEN];
        let kind = self.key.kind as u8;
        let fields: [[u8; 4]; 5] = [
            RECORD_MAGIC.to_le_bytes(),
            [kind, self.shift, 0, 0],
            self.sequence.to_le_bytes(),
            self.image_len.to_le_bytes(),
            self.image_crc.to_le_bytes(),
        ];
        for (chunk, field) in bytes.chunks_exact_mut(4).zip(fields) {
            tables::copy_bytes(chunk, &field);
        }
        let id = self.key.table_id.to_le_bytes();
        if let Some(target) = bytes.get_mut(6..8) {
            tables::copy_bytes(target, &id);
        }
        let crc = tables::crc32(bytes.get(..20).unwrap_or(&[])).to_le_bytes();
        if let Some(target) = bytes.get_mut(20..24) {
            tables::copy_bytes(target, &crc);
        }
        bytes
    }

    fn decode(bytes: &[u8]) -> Option<RecordHeader> {
        let word = |at: usize| -> Option<u32> {
            let mut raw = [0u8; 4];
            tables::copy_bytes(&mut raw, bytes.get(at..at + 4)?);
            Some(u32::from_le_bytes(raw))
        };
        if word(0)? != RECORD_MAGIC || word(20)? != tables::crc32(bytes.get(..20)?) {
            return None;
        }
        let kind = TableKind::from_code(*bytes.get(4)?)?;
        let shift = *bytes.get(5)?;
        if usize::from(shift) > MAX_SHIFT {
            return None;
        }
        let table_id = u16::from_le_bytes([*bytes.get(6)?, *bytes.get(7)?]);
        Some(RecordHeader {
            key: TableKey { kind, table_id },
            shift,
            sequence: word(8)?,
            image_len: word(12)?,
            image_crc: word(16)?,
        })
    }
}

/// `a` is newer than `b` in serial-number arithmetic (RFC 1982).
pub(crate) fn newer(a: u32, b: u32) -> bool {
    a != b && a.wrapping_sub(b) < 1 << 31
}

/// The CRC-32 an image ends with (its trailer), if it is long enough.
pub(crate) fn image_trailer(image: &[u8]) -> Option<u32> {
    let at = image.len().checked_sub(TRAILER_LEN)?;
    let mut word = [0u8; 4];
    tables::copy_bytes(&mut word, image.get(at..)?);
    Some(u32::from_le_bytes(word))
}

/// Offset in the storage of the image of the record `header` in `bank`.
pub(crate) fn image_offset(
    layout: &NvLayout,
    key: TableKey,
    bank: usize,
    shift: u8,
) -> Option<usize> {
    Some(layout.bank_offset(key, bank)? + RECORD_HEADER_LEN + usize::from(shift))
}

/// The valid records of slot `key`: (bank, header), newest first.
pub(crate) fn records(
    layout: &NvLayout,
    storage: &dyn Storage,
    key: TableKey,
) -> [Option<(usize, RecordHeader)>; 2] {
    let contents = storage.contents();
    let bank_len = layout.bank_len(key.kind);
    let mut found = [None, None];
    for (bank, slot) in found.iter_mut().enumerate() {
        let Some(offset) = layout.bank_offset(key, bank) else {
            continue;
        };
        let Some(header) = contents
            .get(offset..offset + RECORD_HEADER_LEN)
            .and_then(RecordHeader::decode)
        else {
            continue;
        };
        let image_start = offset + RECORD_HEADER_LEN + usize::from(header.shift);
        let image_end = image_start.saturating_add(header.image_len as usize);
        let valid = header.key == key
            && RECORD_HEADER_LEN + usize::from(header.shift) + header.image_len as usize
                <= bank_len
            && contents
                .get(image_start..image_end)
                .is_some_and(|image| image_trailer(image) == Some(header.image_crc));
        if valid {
            *slot = Some((bank, header));
        }
    }
    if let [Some((_, a)), Some((_, b))] = &found
        && newer(b.sequence, a.sequence)
    {
        found.swap(0, 1);
    }
    if found[0].is_none() {
        found.swap(0, 1);
    }
    found
}

/// What [`TableStore::open`](crate::store::TableStore::open) found in one slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Restored {
    /// No valid record.
    Empty,
    /// The record with this sequence number is active.
    Loaded {
        /// Its sequence number.
        sequence: u32,
        /// Valid-looking newer records that failed validation.
        skipped: u8,
    },
    /// Records were found but none passed validation.
    Rejected {
        /// The last refusal.
        error: UplinkError,
    },
}

const _: () = assert!(
    slots(TableKind::Surrogate) + slots(TableKind::Limits) + slots(TableKind::SettleBoundary) == 7
);
