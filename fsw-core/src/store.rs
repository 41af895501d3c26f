//! The table store and its uplink state machine, over the tables'
//! non-volatile storage.
//!
//! The store owns the [`Storage`]. Every table slot (kind, id) has two
//! banks there ([`crate::nv`]): the active table's and a staging one. An
//! upload (`begin` → in-order `chunk`s) is programmed into the staging bank
//! as it arrives, `commit` validates it completely where it lies, and
//! `activate` writes its record header — the single write that makes it
//! the slot's table, in RAM and after any reset alike. Anything invalid,
//! partial, out of order, overlapping or oversized is refused with its own
//! [`UplinkError`], and the active bank is never written by any of these
//! steps. RAM holds only where each active table is: the predicates read
//! the tables in place ([`TableStore::active_surrogate`] borrows the
//! expansion from the storage).
//!
//! ```text
//!        begin            chunk* (in order)          commit (validate)
//! Idle ────────► Receiving ───────────────► Receiving ────────────────► Committed
//!  ▲                 │ abort                                │ activate    │ abort
//!  └─────────────────┴──────────────────────────────────────┴─────────────┘
//! ```
//! A refused chunk leaves the upload where it was (the ground resends from
//! the expected offset); so does a commit before the last byte
//! ([`UplinkError::Incomplete`]); a commit whose image fails validation
//! discards the upload, and so does a failed write to the storage.

use crate::nv::{
    MAX_SHIFT, NvLayout, RECORD_HEADER_LEN, RecordHeader, Restored, Storage, StorageError,
    image_offset, max_image_len, newer, records,
};
use crate::surrogate::{EvalError, SurrogateView};
use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};
use tables::{
    DecisionPoint, HEADER_LEN, InputSpec, LimitsTable, OutputSpec, SURROGATE_HEAD_MAX_LEN,
    SettleBoundaryTable, SurfaceModel, TRAILER_LEN, TableError, TableHeader, TableKind, TableMeta,
    TablePayload, slots,
};

/// Largest data field of an upload chunk, in bytes.
pub const MAX_CHUNK_LEN: usize = 256;

/// Surrogate slots, one per [`tables::DecisionPoint`].
pub const SURROGATE_SLOTS: usize = slots(TableKind::Surrogate);
/// Limits slots, one per [`tables::DecisionPoint`].
pub const LIMITS_SLOTS: usize = slots(TableKind::Limits);
/// Settle-boundary slots, one per [`tables::SurfaceModel`].
pub const SETTLE_BOUNDARY_SLOTS: usize = slots(TableKind::SettleBoundary);

/// Identifies a table slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, MaxSize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TableKey {
    /// Kind of table.
    pub kind: TableKind,
    /// Id within the kind.
    pub table_id: u16,
}

impl TableKey {
    /// Whether the store has a slot for this key (whether or not a table is
    /// in it).
    pub fn has_slot(&self) -> bool {
        usize::from(self.table_id) < slots(self.kind)
    }
}

/// Why an uplink step or a dump was refused. Each variant prints as a
/// sentence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, thiserror::Error, MaxSize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum UplinkError {
    /// No slot has this (kind, id).
    #[error("no table slot has this kind and id")]
    UnknownTable,
    /// `begin` or a boot load while another upload is open or committed.
    #[error("another upload is open or committed")]
    UploadInProgress,
    /// `chunk` or `commit` with no upload being received.
    #[error("no upload is being received")]
    NoUploadInProgress,
    /// The announced image is larger than the largest image of its kind.
    #[error(
        "the image of {len} bytes is larger than the {capacity} bytes a table of its kind may have"
    )]
    ImageTooLarge {
        /// Announced length.
        len: u32,
        /// Capacity.
        capacity: u32,
    },
    /// The announced image is shorter than a header and a CRC.
    #[error("the image of {len} bytes is shorter than a header and a CRC")]
    ImageTooShort {
        /// Announced length.
        len: u32,
    },
    /// A chunk starts after the next expected byte (a gap).
    #[error("chunk at offset {offset} leaves a gap: the next expected byte is {expected}")]
    OutOfOrder {
        /// Offset expected next.
        expected: u32,
        /// Offset received.
        offset: u32,
    },
    /// A chunk starts before the next expected byte (overlaps data already
    /// received).
    #[error(
        "chunk at offset {offset} overlaps data already received: the next expected byte is {expected}"
    )]
    Overlap {
        /// Offset expected next.
        expected: u32,
        /// Offset received.
        offset: u32,
    },
    /// A chunk runs past the announced image length.
    #[error("the chunk runs past the announced image length of {total} bytes")]
    ChunkBeyondEnd {
        /// Announced length.
        total: u32,
    },
    /// A chunk carries no bytes.
    #[error("the chunk carries no bytes")]
    EmptyChunk,
    /// A chunk carries more than [`crate::link::MAX_CHUNK_LEN`] bytes.
    #[error("the chunk carries {len} bytes, more than the {capacity} a chunk may hold")]
    ChunkTooLong {
        /// Bytes in the chunk.
        len: u32,
        /// The limit.
        capacity: u32,
    },
    /// `commit` before every byte arrived.
    #[error("commit after {received} of {total} bytes")]
    Incomplete {
        /// Bytes received.
        received: u32,
        /// Announced length.
        total: u32,
    },
    /// The image's header names another slot than the one announced.
    #[error("the image header names another slot than the one announced")]
    HeaderMismatch,
    /// The image failed validation (the upload is discarded).
    #[error("the image was refused: {0}")]
    Rejected(#[source] TableError),
    /// `activate` with no committed table for this slot.
    #[error("no committed table waits for activation in this slot")]
    NothingToActivate,
    /// `dump` of a slot that has no active table.
    #[error("the slot has no active table")]
    NoActiveTable,
    /// `dump` offset at or past the end of the image.
    #[error("dump offset at or past the end of the {total}-byte image")]
    DumpOutOfRange {
        /// Image length.
        total: u32,
    },
    /// `activate` could not write the table to non-volatile memory; the
    /// previously active table stays active.
    #[error(
        "the table could not be written to non-volatile memory; the previous table stays active"
    )]
    NotPersisted,
    /// Writing the upload into the storage's staging bank failed (the
    /// upload is discarded; the active table is untouched).
    #[error("the upload could not be written to non-volatile memory; it is discarded")]
    StorageFailed,
}

/// Where the uplink state machine is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, MaxSize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum UplinkState {
    /// No upload open.
    Idle,
    /// Chunks are being received.
    Receiving {
        /// Target slot.
        key: TableKey,
        /// Announced image length.
        total: u32,
        /// Bytes received so far (the next expected offset).
        received: u32,
    },
    /// A validated table waits in staging for `activate`.
    Committed {
        /// Target slot.
        key: TableKey,
        /// Its header.
        header: TableHeader,
    },
}

/// A validated table and what came with it.
#[derive(Debug, Clone)]
pub struct Installed<T> {
    /// Identity, version, creation time, provenance.
    pub meta: TableMeta,
    /// Length of its image in bytes.
    pub image_len: u32,
    /// The table.
    pub table: T,
}

/// The active surrogate of a slot, read where it is stored: the inputs and
/// outputs parsed (under a kilobyte), the multi-indices and coefficients
/// borrowed from the storage.
#[derive(Debug, Clone)]
pub struct ActiveSurrogate<'a> {
    /// Identity, version, creation time, provenance.
    pub meta: TableMeta,
    /// Length of its image in bytes.
    pub image_len: u32,
    /// The inputs (box, measure, role).
    pub inputs: heapless::Vec<InputSpec<f32>, { tables::capacity::MAX_INPUTS }>,
    /// The outputs (with their error bounds).
    pub outputs: heapless::Vec<OutputSpec<f32>, { tables::capacity::MAX_OUTPUTS }>,
    /// Stated maximum degree of any single input.
    pub max_degree: u8,
    /// Multi-indices, terms × d, term-major (in the storage).
    pub multi_indices: &'a [u8],
    /// Coefficients, terms × m, term-major (in the storage).
    pub coefficients: &'a [f32],
}

impl ActiveSurrogate<'_> {
    /// The evaluator's view of it.
    pub fn view(&self) -> Result<SurrogateView<'_, f32>, EvalError> {
        SurrogateView::new(
            &self.inputs,
            self.outputs.len(),
            usize::from(self.max_degree),
            self.multi_indices,
            self.coefficients,
        )
    }
}

/// Where a slot's active table is in the storage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct ActiveRecord {
    bank: u8,
    shift: u8,
    sequence: u32,
    image_len: u32,
    meta: TableMeta,
    /// [`image_checksum`] of the image, taken right after its CRC was
    /// verified (at boot or activation).
    checksum: u64,
}

/// A word checksum of an image (Fletcher's construction over
/// little-endian 32-bit words, the last one zero-padded: `a = Σ w`, `b =
/// Σ a`, both mod 2³²), for re-checking an image in storage at every
/// decision. Any change of one bit changes `a`; a change of two words
/// that cancels in `a` changes `b`. Its cost on the Cortex-M4F is a few
/// instructions a word (measured in `scripts/firmware-bench.sh`), where
/// the table-driven CRC-32 is about seven a byte: the CRC is what
/// establishes an image (at commit and at boot), the checksum what keeps
/// it honest afterwards.
pub fn image_checksum(image: &[u8]) -> u64 {
    let (mut a, mut b) = (0u32, 0u32);
    let mut words = image.chunks_exact(4);
    for word in &mut words {
        let mut bytes = [0u8; 4];
        tables::copy_bytes(&mut bytes, word);
        a = a.wrapping_add(u32::from_le_bytes(bytes));
        b = b.wrapping_add(a);
    }
    let rest = words.remainder();
    if !rest.is_empty() {
        let mut bytes = [0u8; 4];
        tables::copy_bytes(&mut bytes, rest);
        a = a.wrapping_add(u32::from_le_bytes(bytes));
        b = b.wrapping_add(a);
    }
    (u64::from(b) << 32) | u64::from(a)
}

/// The upload being received or committed: its bank, and the first bytes
/// held back until the image's alignment shift is known.
struct Upload {
    bank: u8,
    /// `None` until the shift is known (the head is in `head`).
    shift: Option<u8>,
    /// Sequence number its record will carry.
    sequence: u32,
    head: [u8; HEAD_LEN],
    /// Bytes in `head` not yet programmed.
    held: usize,
}

/// Bytes held back at the start of an upload: enough to find where a
/// surrogate's coefficients start (so that the image is placed with them
/// on a 4-byte boundary).
const HEAD_LEN: usize = SURROGATE_HEAD_MAX_LEN;

/// Number of slots of every kind together.
const SLOT_COUNT: usize =
    slots(TableKind::Surrogate) + slots(TableKind::Limits) + slots(TableKind::SettleBoundary);

/// Index of slot `key` in layout order.
fn slot_index(key: TableKey) -> Option<usize> {
    if !key.has_slot() {
        return None;
    }
    let id = usize::from(key.table_id);
    Some(match key.kind {
        TableKind::Surrogate => id,
        TableKind::Limits => SURROGATE_SLOTS + id,
        TableKind::SettleBoundary => SURROGATE_SLOTS + LIMITS_SLOTS + id,
    })
}

/// The table store over its storage `S`: where each slot's active table
/// is, and the uplink state. Its RAM is a few hundred bytes plus the
/// held-back head of an upload; the tables stay in the storage.
///
/// An upload: begin, the image in order in chunks, commit (full
/// validation in place), activate (the record header written).
///
/// ```
/// use fsw_core::link::MAX_CHUNK_LEN;
/// use fsw_core::nv::{NvLayout, RamStorage};
/// use fsw_core::store::{TableKey, TableStore, UplinkError};
/// use tables::{SettleBoundaryTable, SurfaceModel, TableKind, TableMeta};
///
/// let boundary = SettleBoundaryTable {
///     surface_model: SurfaceModel::Smooth,
///     impact_angle_lo_deg: 0.0,
///     impact_angle_hi_deg: 90.0,
///     coefficients_m_s: heapless::Vec::from_slice(&[0.05, -0.01]).unwrap(),
///     error_bound_m_s: 0.001,
/// };
/// let meta = TableMeta { table_id: 0, table_version: 1, creation_time_s: 0, provenance_digest: [0; 32] };
/// let mut image = [0u8; 256];
/// let len = tables::encode(&meta, &boundary, &mut image)?;
///
/// // A new part (every byte erased), 2 KiB pages.
/// let layout = NvLayout::new(2048);
/// let storage = RamStorage::new(vec![0xff; layout.total_len()], layout.page_len());
/// let (mut store, _) = TableStore::open(storage)?;
/// let key = TableKey { kind: TableKind::SettleBoundary, table_id: 0 };
/// store.begin(key, len as u32)?;
/// for (i, chunk) in image[..len].chunks(MAX_CHUNK_LEN).enumerate() {
///     store.chunk((i * MAX_CHUNK_LEN) as u32, chunk)?;
/// }
/// store.commit()?;
/// assert!(store.active_settle_boundary(SurfaceModel::Smooth).is_none()); // not yet active
/// store.activate(key)?;
/// assert_eq!(store.active_settle_boundary(SurfaceModel::Smooth).unwrap().table, boundary);
/// // A reset finds it again.
/// let (store, _) = TableStore::open(store.into_storage())?;
/// assert_eq!(store.active_settle_boundary(SurfaceModel::Smooth).unwrap().table, boundary);
/// # Ok::<(), Box<dyn core::error::Error>>(())
/// ```
pub struct TableStore<S> {
    storage: S,
    layout: NvLayout,
    active: [Option<ActiveRecord>; SLOT_COUNT],
    state: UplinkState,
    upload: Upload,
}

/// Bytes written by a dump step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, MaxSize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct DumpChunk {
    /// Offset of the first byte written.
    pub offset: u32,
    /// Bytes written.
    pub len: u32,
    /// Length of the whole image.
    pub total: u32,
}

fn u32_of(value: usize) -> u32 {
    u32::try_from(value).unwrap_or(u32::MAX)
}

/// Program `data` into `storage` at `offset` and read it back.
fn program_verified<S: Storage>(
    storage: &mut S,
    offset: usize,
    data: &[u8],
) -> Result<(), StorageError> {
    storage.program(offset, data)?;
    let end = offset
        .checked_add(data.len())
        .ok_or(StorageError::OutOfRange)?;
    if storage.contents().get(offset..end) != Some(data) {
        return Err(StorageError::Verify);
    }
    Ok(())
}

/// What [`TableStore::open`] found in each slot, in layout order.
pub type RestoreReport = [(TableKey, Restored); SLOT_COUNT];

/// Validate `image` completely for slot `key` in place; its header.
/// Routed by the unchecked header; the CRC is computed once. A refusal
/// reports what a full header check would (a CRC error before a
/// mismatch).
fn validate_image(key: TableKey, image: &[u8]) -> Result<TableHeader, UplinkError> {
    let header = tables::read_header(image).map_err(UplinkError::Rejected)?;
    if header.kind != key.kind || header.meta.table_id != key.table_id {
        tables::decode_header(image).map_err(UplinkError::Rejected)?;
        return Err(UplinkError::HeaderMismatch);
    }
    let header = match key.kind {
        TableKind::Surrogate => {
            let (header, parts) =
                tables::decode_surrogate_in_place(image).map_err(UplinkError::Rejected)?;
            // Placed by `begin`/`chunk` so that this holds for every valid
            // image; checked, as the evaluator relies on it.
            if bytemuck::try_cast_slice::<u8, f32>(parts.coefficient_bytes).is_err() {
                return Err(UplinkError::StorageFailed);
            }
            header
        }
        TableKind::Limits => {
            tables::decode::<LimitsTable>(image)
                .map_err(UplinkError::Rejected)?
                .0
        }
        TableKind::SettleBoundary => {
            tables::decode::<SettleBoundaryTable>(image)
                .map_err(UplinkError::Rejected)?
                .0
        }
    };
    Ok(header)
}

impl<S: Storage> TableStore<S> {
    /// The store over `storage`, with every slot's newest valid table
    /// active (a boot): per slot, what was found. Refused if `storage`
    /// does not hold the layout ([`NvLayout::check`]). A new part (all
    /// 0xFF) gives an empty store.
    pub fn open(storage: S) -> Result<(TableStore<S>, RestoreReport), StorageError> {
        let layout = NvLayout::new(storage.page_len());
        layout.check(&storage)?;
        let mut store = TableStore::without_tables(storage, layout);
        let empty_key = TableKey {
            kind: TableKind::Surrogate,
            table_id: 0,
        };
        let mut report = [(empty_key, Restored::Empty); SLOT_COUNT];
        for (entry, key) in report.iter_mut().zip(crate::nv::all_keys()) {
            *entry = (key, store.restore_slot(key));
        }
        Ok((store, report))
    }

    /// A store over `storage` laid out as `layout`, with no active table
    /// and no upload: what [`Self::open`] starts from once the layout fits,
    /// and all there is to a store over erased storage.
    pub(crate) fn without_tables(storage: S, layout: NvLayout) -> TableStore<S> {
        TableStore {
            storage,
            layout,
            active: [None; SLOT_COUNT],
            state: UplinkState::Idle,
            upload: Upload {
                bank: 0,
                shift: None,
                sequence: 0,
                head: [0; HEAD_LEN],
                held: 0,
            },
        }
    }

    /// Make the newest record of slot `key` that validates active.
    fn restore_slot(&mut self, key: TableKey) -> Restored {
        let mut outcome = Restored::Empty;
        let mut skipped = 0u8;
        for (bank, record) in records(&self.layout, &self.storage, key)
            .into_iter()
            .flatten()
        {
            let validated = self
                .record_image(key, bank, record.shift, record.image_len)
                .ok_or(UplinkError::Rejected(TableError::PayloadMalformed))
                .and_then(|image| validate_image(key, image));
            match validated {
                Ok(header) => {
                    let checksum = self
                        .record_image(key, bank, record.shift, record.image_len)
                        .map_or(0, image_checksum);
                    if let Some(slot) = slot_index(key).and_then(|i| self.active.get_mut(i)) {
                        *slot = Some(ActiveRecord {
                            bank: u8::try_from(bank).unwrap_or(0),
                            shift: record.shift,
                            sequence: record.sequence,
                            image_len: record.image_len,
                            meta: header.meta,
                            checksum,
                        });
                    }
                    return Restored::Loaded {
                        sequence: record.sequence,
                        skipped,
                    };
                }
                Err(error) => {
                    skipped = skipped.saturating_add(1);
                    outcome = Restored::Rejected { error };
                }
            }
        }
        outcome
    }

    /// The image of slot `key` in `bank` placed `shift` bytes after its
    /// record header, `len` bytes long.
    fn record_image(&self, key: TableKey, bank: usize, shift: u8, len: u32) -> Option<&[u8]> {
        let start = image_offset(&self.layout, key, bank, shift)?;
        self.storage
            .contents()
            .get(start..start.checked_add(len as usize)?)
    }

    /// The active record of slot `key`.
    fn active_record(&self, key: TableKey) -> Option<ActiveRecord> {
        *self.active.get(slot_index(key)?)?
    }

    /// The active image of slot `key`.
    fn active_image(&self, key: TableKey) -> Option<&[u8]> {
        let record = self.active_record(key)?;
        self.record_image(
            key,
            usize::from(record.bank),
            record.shift,
            record.image_len,
        )
    }

    /// Whether the active image of slot `key` in storage still has the
    /// checksum taken when its CRC was verified (at boot or activation);
    /// false for an empty slot. [`crate::decide`] checks every table it
    /// reads this way: a bit flipped in storage after the image was
    /// verified gives a NO-GO (`CORRUPTED_TABLE`), and at the next boot
    /// the image fails its CRC and the slot's other record, if valid, is
    /// restored.
    pub fn verify_active(&self, key: TableKey) -> bool {
        match (self.active_record(key), self.active_image(key)) {
            (Some(record), Some(image)) => image_checksum(image) == record.checksum,
            _ => false,
        }
    }

    /// The storage, writable: writes through it bypass every rule of the
    /// store (staging, validation, records). For fault injection only (a
    /// bit flipped in flash after boot, in tests and the simulators);
    /// never the way a table gets in.
    pub fn storage_mut_for_fault_injection(&mut self) -> &mut S {
        &mut self.storage
    }

    /// The storage (its contents are what a reset would find).
    pub fn storage(&self) -> &S {
        &self.storage
    }

    /// The storage back (e.g. to open it again, as after a reset).
    pub fn into_storage(self) -> S {
        self.storage
    }

    /// Where the uplink is.
    pub fn state(&self) -> UplinkState {
        self.state
    }

    /// The active surrogate of decision point `point`, read in place.
    pub fn active_surrogate(&self, point: DecisionPoint) -> Option<ActiveSurrogate<'_>> {
        let key = TableKey {
            kind: TableKind::Surrogate,
            table_id: point.id(),
        };
        let record = self.active_record(key)?;
        let (_, parts) = tables::read_surrogate_in_place(self.active_image(key)?).ok()?;
        Some(ActiveSurrogate {
            meta: record.meta,
            image_len: record.image_len,
            max_degree: parts.max_degree(),
            multi_indices: parts.multi_indices,
            coefficients: bytemuck::try_cast_slice(parts.coefficient_bytes).ok()?,
            inputs: parts.inputs,
            outputs: parts.outputs,
        })
    }

    /// A small active table of slot `key`, decoded from its image.
    fn active_small<T: TablePayload>(&self, key: TableKey) -> Option<Installed<T>> {
        let record = self.active_record(key)?;
        let image = self.active_image(key)?;
        // Validated when it became active; the structure is parsed again
        // (no CRC: a few hundred bytes, at every decision).
        tables::read_header(image).ok()?;
        let payload = image.get(HEADER_LEN..image.len().checked_sub(TRAILER_LEN)?)?;
        let mut table = T::default();
        T::parse_into(payload, &mut table).ok()?;
        Some(Installed {
            meta: record.meta,
            image_len: record.image_len,
            table,
        })
    }

    /// The active limits of decision point `point`.
    pub fn active_limits(&self, point: DecisionPoint) -> Option<Installed<LimitsTable>> {
        self.active_small(TableKey {
            kind: TableKind::Limits,
            table_id: point.id(),
        })
    }

    /// The active settle boundary of surface model `model`.
    pub fn active_settle_boundary(
        &self,
        model: SurfaceModel,
    ) -> Option<Installed<SettleBoundaryTable>> {
        self.active_small(TableKey {
            kind: TableKind::SettleBoundary,
            table_id: model.id(),
        })
    }

    /// Identity of the active table in slot `key`, if any.
    pub fn active_meta(&self, key: TableKey) -> Option<TableMeta> {
        self.active_record(key).map(|record| record.meta)
    }

    /// Open an upload of `total` bytes for slot `key`: the slot's staging
    /// bank (the one without its active table) is erased.
    pub fn begin(&mut self, key: TableKey, total: u32) -> Result<(), UplinkError> {
        if self.state != UplinkState::Idle {
            return Err(UplinkError::UploadInProgress);
        }
        if !key.has_slot() {
            return Err(UplinkError::UnknownTable);
        }
        let capacity = max_image_len(key.kind);
        if total as usize > capacity {
            return Err(UplinkError::ImageTooLarge {
                len: total,
                capacity: u32_of(capacity),
            });
        }
        if (total as usize) < HEADER_LEN + TRAILER_LEN {
            return Err(UplinkError::ImageTooShort { len: total });
        }
        let active = self.active_record(key);
        let bank = match active {
            Some(record) if record.bank == 0 => 1u8,
            _ => 0u8,
        };
        // Newer than every record in the slot, valid or refused.
        let newest = records(&self.layout, &self.storage, key)
            .into_iter()
            .flatten()
            .map(|(_, record)| record.sequence)
            .chain(active.map(|record| record.sequence))
            .reduce(|a, b| if newer(b, a) { b } else { a });
        let sequence = newest.map_or(1, |s| s.wrapping_add(1));
        self.erase_bank(key, usize::from(bank))
            .map_err(|_| UplinkError::StorageFailed)?;
        self.upload.bank = bank;
        self.upload.shift = None;
        self.upload.sequence = sequence;
        self.upload.held = 0;
        self.state = UplinkState::Receiving {
            key,
            total,
            received: 0,
        };
        Ok(())
    }

    fn erase_bank(&mut self, key: TableKey, bank: usize) -> Result<(), StorageError> {
        let offset = self
            .layout
            .bank_offset(key, bank)
            .ok_or(StorageError::OutOfRange)?;
        let page_len = self.layout.page_len();
        let first = offset / page_len;
        let pages = self.layout.bank_len(key.kind) / page_len;
        for page in first..first + pages {
            self.storage.erase(page)?;
        }
        Ok(())
    }

    /// Program `data` at `offset` and read it back.
    fn program(&mut self, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        program_verified(&mut self.storage, offset, data)
    }

    /// Append `data` at `offset`, which must be exactly the next expected
    /// byte. A refused chunk changes nothing; a failed write discards the
    /// upload ([`UplinkError::StorageFailed`]).
    pub fn chunk(&mut self, offset: u32, data: &[u8]) -> Result<(), UplinkError> {
        let UplinkState::Receiving {
            key,
            total,
            received,
        } = self.state
        else {
            return Err(UplinkError::NoUploadInProgress);
        };
        if data.is_empty() {
            return Err(UplinkError::EmptyChunk);
        }
        if data.len() > MAX_CHUNK_LEN {
            return Err(UplinkError::ChunkTooLong {
                len: u32_of(data.len()),
                capacity: u32_of(MAX_CHUNK_LEN),
            });
        }
        if offset > received {
            return Err(UplinkError::OutOfOrder {
                expected: received,
                offset,
            });
        }
        if offset < received {
            return Err(UplinkError::Overlap {
                expected: received,
                offset,
            });
        }
        let start = offset as usize;
        let end = start.saturating_add(data.len());
        if end > total as usize {
            return Err(UplinkError::ChunkBeyondEnd { total });
        }
        if self
            .store_chunk(key, start, data, end == total as usize)
            .is_err()
        {
            self.state = UplinkState::Idle;
            return Err(UplinkError::StorageFailed);
        }
        self.state = UplinkState::Receiving {
            key,
            total,
            received: u32_of(end),
        };
        Ok(())
    }

    /// Program the chunk `data` at image offset `start`: held back in the
    /// head until the shift is known (the head full or the image
    /// complete), then written where it belongs.
    fn store_chunk(
        &mut self,
        key: TableKey,
        start: usize,
        data: &[u8],
        last: bool,
    ) -> Result<(), StorageError> {
        let bank = usize::from(self.upload.bank);
        let mut rest = data;
        if self.upload.shift.is_none() {
            let held = self.upload.held;
            let room = HEAD_LEN.saturating_sub(held);
            let (into_head, after) = rest.split_at(room.min(rest.len()));
            if let Some(target) = self.upload.head.get_mut(held..held + into_head.len()) {
                tables::copy_bytes(target, into_head);
            }
            self.upload.held = held + into_head.len();
            rest = after;
            if self.upload.held < HEAD_LEN && !last {
                return Ok(());
            }
            let head = self.upload.head.get(..self.upload.held).unwrap_or(&[]);
            let shift = match key.kind {
                TableKind::Surrogate => tables::surrogate_coefficient_offset(head)
                    .map_or(0, |offset| (4 - (RECORD_HEADER_LEN + offset) % 4) % 4),
                _ => 0,
            };
            let shift = u8::try_from(shift.min(MAX_SHIFT)).unwrap_or(0);
            let at =
                image_offset(&self.layout, key, bank, shift).ok_or(StorageError::OutOfRange)?;
            let held = self.upload.head.get(..self.upload.held).unwrap_or(&[]);
            program_verified(&mut self.storage, at, held)?;
            self.upload.shift = Some(shift);
        }
        if rest.is_empty() {
            return Ok(());
        }
        let shift = self.upload.shift.unwrap_or(0);
        let image_start =
            image_offset(&self.layout, key, bank, shift).ok_or(StorageError::OutOfRange)?;
        let written = start + (data.len() - rest.len());
        self.program(image_start + written, rest)
    }

    /// Validate the received image completely where it was written. On
    /// any failure the upload is discarded.
    pub fn commit(&mut self) -> Result<TableHeader, UplinkError> {
        let UplinkState::Receiving {
            key,
            total,
            received,
        } = self.state
        else {
            return Err(UplinkError::NoUploadInProgress);
        };
        if received != total {
            return Err(UplinkError::Incomplete { received, total });
        }
        self.state = UplinkState::Idle;
        let shift = self.upload.shift.ok_or(UplinkError::StorageFailed)?;
        let image = self
            .record_image(key, usize::from(self.upload.bank), shift, total)
            .ok_or(UplinkError::StorageFailed)?;
        let header = validate_image(key, image)?;
        self.state = UplinkState::Committed { key, header };
        Ok(header)
    }

    /// Make the committed table of slot `key` active: its record header is
    /// written (the single write that switches tables, after a reset too).
    /// If that write fails — a power loss included — the previous table
    /// stays active and [`UplinkError::NotPersisted`] is returned; the
    /// upload is discarded either way.
    pub fn activate(&mut self, key: TableKey) -> Result<(), UplinkError> {
        let UplinkState::Committed {
            key: committed_key,
            header,
        } = self.state
        else {
            return Err(UplinkError::NothingToActivate);
        };
        if committed_key != key {
            return Err(UplinkError::NothingToActivate);
        }
        self.state = UplinkState::Idle;
        let bank = usize::from(self.upload.bank);
        let shift = self.upload.shift.ok_or(UplinkError::NotPersisted)?;
        let image_len = u32_of(header.image_len());
        let image = self
            .record_image(key, bank, shift, image_len)
            .ok_or(UplinkError::NotPersisted)?;
        let checksum = image_checksum(image);
        let record = RecordHeader {
            key,
            shift,
            sequence: self.upload.sequence,
            image_len,
            image_crc: crate::nv::image_trailer(image).ok_or(UplinkError::NotPersisted)?,
        };
        let offset = self
            .layout
            .bank_offset(key, bank)
            .ok_or(UplinkError::NotPersisted)?;
        self.program(offset, &record.encode())
            .map_err(|_| UplinkError::NotPersisted)?;
        if let Some(slot) = slot_index(key).and_then(|i| self.active.get_mut(i)) {
            *slot = Some(ActiveRecord {
                bank: self.upload.bank,
                shift,
                sequence: record.sequence,
                image_len,
                meta: header.meta,
                checksum,
            });
        }
        Ok(())
    }

    /// Drop any open or committed upload. Active tables are untouched.
    pub fn abort(&mut self) {
        self.state = UplinkState::Idle;
    }

    /// Upload `image` into its slot and make it active in one call (what
    /// the uplink does in steps): for tables carried in the flight
    /// software image, installed at first boot. Refused while an upload is
    /// open.
    pub fn install(&mut self, image: &[u8]) -> Result<TableHeader, UplinkError> {
        if self.state != UplinkState::Idle {
            return Err(UplinkError::UploadInProgress);
        }
        let header = tables::read_header(image).map_err(UplinkError::Rejected)?;
        let key = TableKey {
            kind: header.kind,
            table_id: header.meta.table_id,
        };
        if !key.has_slot() {
            tables::decode_header(image).map_err(UplinkError::Rejected)?;
            return Err(UplinkError::UnknownTable);
        }
        let result = self.begin(key, u32_of(image.len())).and_then(|()| {
            for (index, piece) in image.chunks(MAX_CHUNK_LEN).enumerate() {
                self.chunk(u32_of(index * MAX_CHUNK_LEN), piece)?;
            }
            let header = self.commit()?;
            self.activate(key)?;
            Ok(header)
        });
        if result.is_err() {
            self.abort();
        }
        result
    }

    /// Write bytes of the active image of slot `key`, from `offset`, into
    /// `out` (as many as fit and exist), read from the storage.
    pub fn dump(
        &self,
        key: TableKey,
        offset: u32,
        out: &mut [u8],
    ) -> Result<DumpChunk, UplinkError> {
        if !key.has_slot() {
            return Err(UplinkError::UnknownTable);
        }
        let image = self.active_image(key).ok_or(UplinkError::NoActiveTable)?;
        let total = u32_of(image.len());
        if offset >= total {
            return Err(UplinkError::DumpOutOfRange { total });
        }
        let len = (total - offset).min(u32_of(out.len()));
        let source = image
            .get(offset as usize..(offset + len) as usize)
            .unwrap_or(&[]);
        if let Some(target) = out.get_mut(..source.len()) {
            tables::copy_bytes(target, source);
        }
        Ok(DumpChunk { offset, len, total })
    }
}
