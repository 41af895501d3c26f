//! The table store and its uplink state machine.
//!
//! Each table slot (kind, id) has two buffers: the active one, read by the
//! predicates, and a staging one. An upload is assembled in one fixed
//! assembly buffer (`begin` → in-order `chunk`s), validated completely by
//! `commit` into the staging buffer, and made active by `activate`, which
//! only flips which buffer is active. Anything invalid, partial, out of
//! order, overlapping or oversized is refused with its own [`UplinkError`],
//! and the active table is never written by any of these steps.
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
//! discards the upload.

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};
use tables::capacity::MAX_IMAGE_LEN;
use tables::{
    DecisionPoint, HEADER_LEN, LimitsTable, SettleBoundaryTable, SurfaceModel, SurrogateTable,
    TRAILER_LEN, TableError, TableHeader, TableKind, TableMeta, TablePayload, slots,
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
    /// The announced image is larger than the assembly buffer.
    #[error("the image of {len} bytes is larger than the {capacity}-byte assembly buffer")]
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

/// A table kind the store holds, with an all-zero empty value so that a
/// store in a `static` lives in `.bss` (zero-initialised RAM) rather than
/// in `.data` (which would also cost its size in flash).
pub trait StoredTable: TablePayload {
    /// The placeholder of an empty buffer (never read: see `SlotPair`).
    const EMPTY: Self;
}

impl StoredTable for SurrogateTable<f32> {
    const EMPTY: Self = SurrogateTable::empty();
}

impl StoredTable for LimitsTable {
    const EMPTY: Self = LimitsTable::empty();
}

impl StoredTable for SettleBoundaryTable {
    const EMPTY: Self = SettleBoundaryTable::empty();
}

const EMPTY_META: TableMeta = TableMeta {
    table_id: 0,
    table_version: 0,
    creation_time_s: 0,
    provenance_digest: [0; 32],
};

/// Active and staging buffers of one slot. A buffer is read only when its
/// `filled` flag is set; `active` names the active buffer.
#[derive(Debug)]
struct SlotPair<T> {
    buffers: [Installed<T>; 2],
    filled: [bool; 2],
    active: Option<usize>,
}

impl<T: StoredTable> SlotPair<T> {
    const fn new() -> SlotPair<T> {
        SlotPair {
            buffers: [const {
                Installed {
                    meta: EMPTY_META,
                    image_len: 0,
                    table: T::EMPTY,
                }
            }; 2],
            filled: [false; 2],
            active: None,
        }
    }

    fn active(&self) -> Option<&Installed<T>> {
        let index = self.active?;
        if *self.filled.get(index)? {
            self.buffers.get(index)
        } else {
            None
        }
    }

    fn staging_index(&self) -> usize {
        match self.active {
            Some(0) => 1,
            _ => 0,
        }
    }

    /// Decode `image` straight into the staging buffer (never through the
    /// stack: a surrogate is ~70 KB). The buffer counts as empty until the
    /// image has passed every check.
    fn stage(&mut self, image: &[u8]) -> Result<(), UplinkError> {
        let staging = self.staging_index();
        let (Some(buffer), Some(filled)) =
            (self.buffers.get_mut(staging), self.filled.get_mut(staging))
        else {
            return Err(UplinkError::UnknownTable);
        };
        *filled = false;
        let header =
            tables::decode_into(image, &mut buffer.table).map_err(UplinkError::Rejected)?;
        buffer.meta = header.meta;
        buffer.image_len = u32_of(image.len());
        *filled = true;
        Ok(())
    }

    fn clear_staging(&mut self) {
        let staging = self.staging_index();
        if let Some(filled) = self.filled.get_mut(staging) {
            *filled = false;
        }
    }

    /// Make the staging buffer active; false if it is empty.
    fn activate(&mut self) -> bool {
        let staging = self.staging_index();
        if self.filled.get(staging).copied().unwrap_or(false) {
            self.active = Some(staging);
            true
        } else {
            false
        }
    }
}

/// What the store does with a slot, whatever the kind of table in it.
trait Slot {
    /// Validate `image` into the staging buffer.
    fn stage(&mut self, image: &[u8]) -> Result<(), UplinkError>;
    /// Forget the staged table.
    fn clear_staging(&mut self);
    /// Make the staged table active; false if none is staged.
    fn activate(&mut self) -> bool;
    /// Identity of the active table.
    fn active_meta(&self) -> Option<TableMeta>;
    /// Bytes of the active image from `offset` into `out`.
    fn dump(&self, offset: u32, out: &mut [u8]) -> Result<DumpChunk, UplinkError>;
    /// Which buffer is active.
    fn active_index(&self) -> Option<usize>;
    /// Make `index` the active buffer again (undoing an activation).
    fn restore_active(&mut self, index: Option<usize>);
}

impl<T: StoredTable> Slot for SlotPair<T> {
    fn stage(&mut self, image: &[u8]) -> Result<(), UplinkError> {
        SlotPair::stage(self, image)
    }

    fn clear_staging(&mut self) {
        SlotPair::clear_staging(self);
    }

    fn activate(&mut self) -> bool {
        SlotPair::activate(self)
    }

    fn active_meta(&self) -> Option<TableMeta> {
        self.active().map(|installed| installed.meta)
    }

    fn dump(&self, offset: u32, out: &mut [u8]) -> Result<DumpChunk, UplinkError> {
        dump_installed(self.active(), offset, out)
    }

    fn active_index(&self) -> Option<usize> {
        self.active
    }

    fn restore_active(&mut self, index: Option<usize>) {
        self.active = index;
    }
}

/// All table slots, the assembly buffer and the uplink state. Its size is
/// fixed at compile time (see the README for the figure); construct it once,
/// e.g. as a `static`, with the `const` [`TableStore::new`].
///
/// An upload: begin, the image in order in chunks, commit (full
/// validation into the staging buffer), activate.
///
/// ```
/// use fsw_core::link::MAX_CHUNK_LEN;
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
/// let mut store = Box::new(TableStore::new()); // ~290 KB: not on a test thread's stack
/// let key = TableKey { kind: TableKind::SettleBoundary, table_id: 0 };
/// store.begin(key, len as u32)?;
/// for (i, chunk) in image[..len].chunks(MAX_CHUNK_LEN).enumerate() {
///     store.chunk((i * MAX_CHUNK_LEN) as u32, chunk)?;
/// }
/// store.commit()?;
/// assert!(store.active_settle_boundary(SurfaceModel::Smooth).is_none()); // not yet active
/// store.activate(key)?;
/// assert_eq!(store.active_settle_boundary(SurfaceModel::Smooth).unwrap().table, boundary);
/// // A chunk out of order is refused and changes nothing.
/// store.begin(key, len as u32)?;
/// assert_eq!(store.chunk(10, &image[10..20]), Err(UplinkError::OutOfOrder { expected: 0, offset: 10 }));
/// # Ok::<(), Box<dyn core::error::Error>>(())
/// ```
pub struct TableStore {
    slots: Slots,
    assembly: [u8; MAX_IMAGE_LEN],
    state: UplinkState,
}

/// The slot pairs of every kind.
struct Slots {
    surrogates: [SlotPair<SurrogateTable<f32>>; SURROGATE_SLOTS],
    limits: [SlotPair<LimitsTable>; LIMITS_SLOTS],
    settle_boundaries: [SlotPair<SettleBoundaryTable>; SETTLE_BOUNDARY_SLOTS],
}

impl Slots {
    /// The slot `key` (the one place that dispatches on the table kind).
    fn get(&self, key: TableKey) -> Option<&dyn Slot> {
        let id = usize::from(key.table_id);
        match key.kind {
            TableKind::Surrogate => self.surrogates.get(id).map(|s| s as &dyn Slot),
            TableKind::Limits => self.limits.get(id).map(|s| s as &dyn Slot),
            TableKind::SettleBoundary => self.settle_boundaries.get(id).map(|s| s as &dyn Slot),
        }
    }

    /// The slot `key`, mutably.
    fn get_mut(&mut self, key: TableKey) -> Option<&mut dyn Slot> {
        let id = usize::from(key.table_id);
        match key.kind {
            TableKind::Surrogate => self.surrogates.get_mut(id).map(|s| s as &mut dyn Slot),
            TableKind::Limits => self.limits.get_mut(id).map(|s| s as &mut dyn Slot),
            TableKind::SettleBoundary => self
                .settle_boundaries
                .get_mut(id)
                .map(|s| s as &mut dyn Slot),
        }
    }
}

impl Default for TableStore {
    fn default() -> Self {
        TableStore::new()
    }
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

impl TableStore {
    /// An empty store: no tables, no upload.
    pub const fn new() -> TableStore {
        TableStore {
            slots: Slots {
                surrogates: [const { SlotPair::new() }; SURROGATE_SLOTS],
                limits: [const { SlotPair::new() }; LIMITS_SLOTS],
                settle_boundaries: [const { SlotPair::new() }; SETTLE_BOUNDARY_SLOTS],
            },
            assembly: [0; MAX_IMAGE_LEN],
            state: UplinkState::Idle,
        }
    }

    /// Where the uplink is.
    pub fn state(&self) -> UplinkState {
        self.state
    }

    /// The active surrogate of decision point `point`.
    pub fn active_surrogate(
        &self,
        point: DecisionPoint,
    ) -> Option<&Installed<SurrogateTable<f32>>> {
        self.slots.surrogates.get(usize::from(point.id()))?.active()
    }

    /// The active limits of decision point `point`.
    pub fn active_limits(&self, point: DecisionPoint) -> Option<&Installed<LimitsTable>> {
        self.slots.limits.get(usize::from(point.id()))?.active()
    }

    /// The active settle boundary of surface model `model`.
    pub fn active_settle_boundary(
        &self,
        model: SurfaceModel,
    ) -> Option<&Installed<SettleBoundaryTable>> {
        self.slots
            .settle_boundaries
            .get(usize::from(model.id()))?
            .active()
    }

    /// Identity of the active table in slot `key`, if any.
    pub fn active_meta(&self, key: TableKey) -> Option<TableMeta> {
        self.slots.get(key)?.active_meta()
    }

    /// Open an upload of `total` bytes for slot `key`.
    pub fn begin(&mut self, key: TableKey, total: u32) -> Result<(), UplinkError> {
        if self.state != UplinkState::Idle {
            return Err(UplinkError::UploadInProgress);
        }
        if !key.has_slot() {
            return Err(UplinkError::UnknownTable);
        }
        if total as usize > MAX_IMAGE_LEN {
            return Err(UplinkError::ImageTooLarge {
                len: total,
                capacity: u32_of(MAX_IMAGE_LEN),
            });
        }
        if (total as usize) < HEADER_LEN + TRAILER_LEN {
            return Err(UplinkError::ImageTooShort { len: total });
        }
        self.state = UplinkState::Receiving {
            key,
            total,
            received: 0,
        };
        Ok(())
    }

    /// Append `data` at `offset`, which must be exactly the next expected
    /// byte. A refused chunk changes nothing.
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
        let Some(destination) = self.assembly.get_mut(start..end) else {
            return Err(UplinkError::ChunkBeyondEnd { total });
        };
        tables::copy_bytes(destination, data);
        self.state = UplinkState::Receiving {
            key,
            total,
            received: u32_of(end),
        };
        Ok(())
    }

    /// Validate the assembled image completely and place it in the slot's
    /// staging buffer. On any failure the upload is discarded.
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
        let header = self.install_staging(key, total as usize)?;
        self.state = UplinkState::Committed { key, header };
        Ok(header)
    }

    /// Decode the first `len` assembly bytes as a table for `key` into the
    /// slot's staging buffer.
    fn install_staging(&mut self, key: TableKey, len: usize) -> Result<TableHeader, UplinkError> {
        let image = self.assembly.get(..len).ok_or(UplinkError::ImageTooLarge {
            len: u32_of(len),
            capacity: u32_of(MAX_IMAGE_LEN),
        })?;
        stage_image(&mut self.slots, key, image)
    }

    /// Make the committed table of slot `key` active. The previously active
    /// table becomes the staging buffer (overwritten by the next commit).
    pub fn activate(&mut self, key: TableKey) -> Result<(), UplinkError> {
        let UplinkState::Committed {
            key: committed_key, ..
        } = self.state
        else {
            return Err(UplinkError::NothingToActivate);
        };
        if committed_key != key {
            return Err(UplinkError::NothingToActivate);
        }
        let activated = self.slots.get_mut(key).is_some_and(|slot| slot.activate());
        if !activated {
            return Err(UplinkError::NothingToActivate);
        }
        self.state = UplinkState::Idle;
        Ok(())
    }

    /// [`Self::activate`], then write the newly active table to `storage`
    /// ([`crate::nv::persist`]) so that it survives a reset. If the write
    /// fails (a power loss included) the previously active table is made
    /// active again and [`UplinkError::NotPersisted`] is returned: what is
    /// active always matches what a reset would restore.
    pub fn activate_persisted(
        &mut self,
        key: TableKey,
        storage: &mut dyn crate::nv::Storage,
    ) -> Result<u32, UplinkError> {
        let previous = self
            .slots
            .get(key)
            .ok_or(UplinkError::NothingToActivate)?
            .active_index();
        self.activate(key)?;
        match crate::nv::persist(self, key, storage) {
            Ok(sequence) => Ok(sequence),
            Err(_) => {
                if let Some(slot) = self.slots.get_mut(key) {
                    slot.restore_active(previous);
                }
                Err(UplinkError::NotPersisted)
            }
        }
    }

    /// Drop any open or committed upload. Active tables are untouched.
    pub fn abort(&mut self) {
        if let UplinkState::Committed { key, .. } = self.state
            && let Some(slot) = self.slots.get_mut(key)
        {
            slot.clear_staging();
        }
        self.state = UplinkState::Idle;
    }

    /// Boot-time load of an image kept in non-volatile memory: validated
    /// exactly like an upload, then made active. Refused while an upload is
    /// open.
    pub fn load_active(&mut self, image: &[u8]) -> Result<TableHeader, UplinkError> {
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
        if image.len() > MAX_IMAGE_LEN {
            return Err(UplinkError::ImageTooLarge {
                len: u32_of(image.len()),
                capacity: u32_of(MAX_IMAGE_LEN),
            });
        }
        // Staged straight from the image (no copy into the assembly buffer).
        let header = stage_image(&mut self.slots, key, image)?;
        self.state = UplinkState::Committed { key, header };
        self.activate(key)?;
        Ok(header)
    }

    /// Write bytes of the active image of slot `key`, from `offset`, into
    /// `out` (as many as fit and exist). The image is re-encoded from the
    /// decoded table, which reproduces the uploaded bytes exactly because
    /// only canonical encodings are accepted.
    pub fn dump(
        &self,
        key: TableKey,
        offset: u32,
        out: &mut [u8],
    ) -> Result<DumpChunk, UplinkError> {
        self.slots
            .get(key)
            .ok_or(UplinkError::UnknownTable)?
            .dump(offset, out)
    }
}

/// Decode `image` as a table for `key` into the slot's staging buffer.
/// Routed by the unchecked header; staging checks everything, the CRC
/// once. A refusal here reports what a full header check would (a CRC
/// error before a mismatch).
fn stage_image(slots: &mut Slots, key: TableKey, image: &[u8]) -> Result<TableHeader, UplinkError> {
    let header = tables::read_header(image).map_err(UplinkError::Rejected)?;
    if header.kind != key.kind || header.meta.table_id != key.table_id {
        tables::decode_header(image).map_err(UplinkError::Rejected)?;
        return Err(UplinkError::HeaderMismatch);
    }
    slots
        .get_mut(key)
        .ok_or(UplinkError::UnknownTable)?
        .stage(image)?;
    Ok(header)
}

fn dump_installed<T: TablePayload>(
    installed: Option<&Installed<T>>,
    offset: u32,
    out: &mut [u8],
) -> Result<DumpChunk, UplinkError> {
    let installed = installed.ok_or(UplinkError::NoActiveTable)?;
    let total = installed.image_len;
    if offset >= total {
        return Err(UplinkError::DumpOutOfRange { total });
    }
    let len = (total - offset).min(u32_of(out.len()));
    let window = out.get_mut(..len as usize).unwrap_or(&mut []);
    tables::encode_window(&installed.meta, &installed.table, offset as usize, window)
        .map_err(UplinkError::Rejected)?;
    Ok(DumpChunk { offset, len, total })
}
