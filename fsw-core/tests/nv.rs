//! The tables in non-volatile memory: a reset restores exactly what was
//! active, a power loss at any write of an upload leaves the old table or
//! the new one (never a mix, never none), a damaged record falls back to
//! the other bank, an activation over the link is acknowledged only once
//! stored, and a surrogate is read where it is stored.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use fsw_core::DecisionWorkspace;
use fsw_core::link::{Command, MAX_FRAME_LEN, Telemetry, decode_frame, handle_frame};
use fsw_core::nv::{
    HostMemory, NvLayout, RamStorage, Restored, SimulatedFlash, Storage, StorageError,
};
use fsw_core::store::{TableKey, TableStore, UplinkError};
use tables::{DecisionPoint, Measure, SurfaceModel, SurrogateTable, TableKind};
use test_support::{SplitMix64, frame, image, install, random_surrogate, to_f32};

const PAGE: usize = 512;
const SURROGATE_0: TableKey = TableKey {
    kind: TableKind::Surrogate,
    table_id: 0,
};

type Flash = SimulatedFlash<HostMemory>;

fn blank() -> HostMemory {
    HostMemory::erased(NvLayout::new(PAGE).total_len())
}

/// A store over `memory` as flash, losing power at write `cut` if given.
fn open(memory: HostMemory, cut: Option<u32>) -> TableStore<Flash> {
    TableStore::open(SimulatedFlash::new(memory, PAGE, cut))
        .unwrap()
        .0
}

/// The surrogate table of slot 0 for a seed (a different one per seed).
fn surrogate(seed: u64) -> SurrogateTable<f32> {
    let mut rng = SplitMix64::new(seed);
    to_f32(&random_surrogate(&mut rng, 3, 2, 3, &[Measure::Uniform]))
}

fn surrogate_image(seed: u64) -> Vec<u8> {
    image(&surrogate(seed), 0)
}

/// Upload `image` to slot 0 in 200-byte chunks, step by step; the first
/// refusal.
fn upload(store: &mut TableStore<Flash>, image: &[u8]) -> Result<(), UplinkError> {
    store.begin(SURROGATE_0, image.len() as u32)?;
    for (n, chunk) in image.chunks(200).enumerate() {
        store.chunk((n * 200) as u32, chunk)?;
    }
    store.commit()?;
    store.activate(SURROGATE_0)
}

/// The active surrogate image after a reset with `memory`.
fn after_reset(memory: HostMemory) -> Option<Vec<u8>> {
    dump_all_of(&open(memory, None), SURROGATE_0)
}

fn dump_all_of(store: &TableStore<Flash>, key: TableKey) -> Option<Vec<u8>> {
    let mut image = Vec::new();
    let mut buf = [0u8; 37];
    while let Ok(chunk) = store.dump(key, image.len() as u32, &mut buf) {
        image.extend_from_slice(&buf[..chunk.len as usize]);
        if image.len() == chunk.total as usize {
            return Some(image);
        }
    }
    None
}

#[test]
fn a_reset_restores_every_active_table_exactly() {
    let mut store = test_support::store();
    store.install(&surrogate_image(1)).unwrap();
    install(&mut store, 0, &test_support::decision_limits());
    install(
        &mut store,
        SurfaceModel::NominalRocks.id(),
        &test_support::flat_settle_boundary(0.05),
    );
    let keys = [
        SURROGATE_0,
        TableKey {
            kind: TableKind::Limits,
            table_id: 0,
        },
        TableKey {
            kind: TableKind::SettleBoundary,
            table_id: SurfaceModel::NominalRocks.id(),
        },
    ];
    let memory = store.storage().contents().to_vec();
    let (rebooted, report) = TableStore::open(RamStorage::new(memory, 2048)).unwrap();
    for (key, outcome) in report {
        let expected = if keys.contains(&key) {
            Restored::Loaded {
                sequence: 1,
                skipped: 0,
            }
        } else {
            Restored::Empty
        };
        assert_eq!(outcome, expected, "{key:?}");
        let mut a = [0u8; 64];
        let mut b = [0u8; 64];
        assert_eq!(
            rebooted.dump(key, 0, &mut a).map(|c| (c, a)),
            store.dump(key, 0, &mut b).map(|c| (c, b)),
            "{key:?}"
        );
    }
    assert_eq!(
        rebooted
            .active_limits(DecisionPoint::Deployment)
            .unwrap()
            .table,
        test_support::decision_limits()
    );
}

/// Power lost at every write of an upload — the erases of the staging
/// bank, every chunk, the record header — for the first table of a slot
/// and for a slot whose banks already hold two: the store keeps the table
/// active before, and so does a reset.
#[test]
fn a_power_loss_at_any_write_leaves_the_old_table_or_the_new_never_a_mix() {
    let versions: Vec<Vec<u8>> = (1..=3).map(surrogate_image).collect();
    let mut store = open(blank(), None);
    upload(&mut store, &versions[0]).unwrap();
    let with_one = store.into_storage().into_inner();
    // With v1 and v2 stored, v3 overwrites the bank of v1.
    let mut store = open(with_one.clone(), None);
    upload(&mut store, &versions[1]).unwrap();
    let with_two = store.into_storage().into_inner();
    for (stored, old, new) in [
        (&with_one, &versions[0], &versions[1]),
        (&with_two, &versions[1], &versions[2]),
    ] {
        // Writes of a complete upload.
        let mut store = open(stored.clone(), None);
        upload(&mut store, new).unwrap();
        let writes = store.storage().writes();
        assert_eq!(
            after_reset(store.into_storage().into_inner()).as_ref(),
            Some(new)
        );
        assert!(
            writes > 100,
            "{writes} writes: erases of the bank, then the image and header"
        );
        for cut in 0..writes {
            let mut store = open(stored.clone(), Some(cut));
            assert_eq!(dump_all_of(&store, SURROGATE_0).as_ref(), Some(old));
            let refusal = upload(&mut store, new).unwrap_err();
            // The record header is the last write: only cutting it refuses
            // the activation itself.
            let expected = if cut + 1 == writes {
                UplinkError::NotPersisted
            } else {
                UplinkError::StorageFailed
            };
            assert_eq!(refusal, expected, "cut at write {cut}");
            assert_eq!(
                dump_all_of(&store, SURROGATE_0).as_ref(),
                Some(old),
                "cut at {cut}: RAM"
            );
            assert_eq!(
                after_reset(store.into_storage().into_inner()).as_ref(),
                Some(old),
                "cut at write {cut}: after a reset"
            );
        }
    }
}

/// A committed upload that was never activated is not a table after a
/// reset, and an aborted one leaves the active table readable.
#[test]
fn only_an_activation_changes_the_table() {
    let (v1, v2) = (surrogate_image(1), surrogate_image(2));
    let mut store = open(blank(), None);
    upload(&mut store, &v1).unwrap();
    store.begin(SURROGATE_0, v2.len() as u32).unwrap();
    for (n, chunk) in v2.chunks(200).enumerate() {
        store.chunk((n * 200) as u32, chunk).unwrap();
    }
    store.commit().unwrap();
    assert_eq!(dump_all_of(&store, SURROGATE_0), Some(v1.clone()));
    let memory = store.storage().contents().to_vec();
    let (rebooted, _) = TableStore::open(RamStorage::new(memory, PAGE)).unwrap();
    let mut buf = vec![0u8; v1.len()];
    rebooted.dump(SURROGATE_0, 0, &mut buf).unwrap();
    assert_eq!(buf, v1);
    store.abort();
    assert_eq!(
        store.activate(SURROGATE_0),
        Err(UplinkError::NothingToActivate)
    );
    assert_eq!(dump_all_of(&store, SURROGATE_0), Some(v1));
}

#[test]
fn a_damaged_record_falls_back_to_the_other_bank() {
    let (v1, v2) = (surrogate_image(1), surrogate_image(2));
    let mut store = open(blank(), None);
    upload(&mut store, &v1).unwrap();
    upload(&mut store, &v2).unwrap();
    let mut bytes = store.into_storage().into_inner();
    let find = |bytes: &HostMemory, image: &[u8]| {
        bytes
            .as_ref()
            .windows(image.len())
            .position(|w| w == image)
            .unwrap()
    };
    // One flipped bit in the middle of v2's image.
    let newest = find(&bytes, &v2) + v2.len() / 2;
    bytes.as_mut()[newest] ^= 0x04;
    // Its record is intact: it is tried first, fails validation (its CRC)
    // and is skipped.
    let (store, report) = TableStore::open(RamStorage::new(bytes.clone(), PAGE)).unwrap();
    assert_eq!(
        report[0],
        (
            SURROGATE_0,
            Restored::Loaded {
                sequence: 1,
                skipped: 1
            }
        )
    );
    let mut buf = vec![0u8; v1.len()];
    store.dump(SURROGATE_0, 0, &mut buf).unwrap();
    assert_eq!(buf, v1);
    // Both damaged: nothing restored.
    let oldest = find(&bytes, &v1) + v1.len() / 2;
    bytes.as_mut()[oldest] ^= 0x04;
    let (store, report) = TableStore::open(RamStorage::new(bytes, PAGE)).unwrap();
    assert!(
        matches!(
            report[0],
            (
                SURROGATE_0,
                Restored::Rejected {
                    error: UplinkError::Rejected(tables::TableError::CrcMismatch { .. })
                }
            )
        ),
        "{:?}",
        report[0]
    );
    assert_eq!(
        store.dump(SURROGATE_0, 0, &mut buf),
        Err(UplinkError::NoActiveTable)
    );
}

#[test]
fn a_storage_smaller_than_the_layout_or_misaligned_is_refused() {
    let needed = NvLayout::new(PAGE).total_len();
    let small = RamStorage::new(HostMemory::erased(needed - PAGE), PAGE);
    assert_eq!(
        TableStore::open(small).err(),
        Some(StorageError::TooSmall {
            needed: needed as u32,
            available: (needed - PAGE) as u32
        })
    );
    let mut memory = HostMemory::erased(needed + 4);
    let shifted = RamStorage::new(&mut memory.as_mut()[1..needed + 1], PAGE);
    assert_eq!(
        TableStore::open(shifted).err(),
        Some(StorageError::Misaligned)
    );
    let odd_pages = RamStorage::new(HostMemory::erased(needed * 2), 510);
    assert_eq!(
        TableStore::open(odd_pages).err(),
        Some(StorageError::Misaligned)
    );
}

/// A surrogate is evaluated where it is stored: whatever the offset of
/// its coefficients in the image (names of other lengths move it), they
/// are placed on a 4-byte boundary and read as the table's values.
#[test]
fn a_surrogate_is_read_in_place_for_every_alignment_of_its_coefficients() {
    let mut residues = std::collections::BTreeSet::new();
    for name_len in 1..=8 {
        let mut table = surrogate(7);
        table.inputs[0].name = heapless::String::try_from(&"abcdefgh"[..name_len]).unwrap();
        let image = image(&table, 0);
        let offset = tables::surrogate_coefficient_offset(&image).unwrap();
        residues.insert(offset % 4);
        let mut store = test_support::store();
        store.install(&image).unwrap();
        let active = store.active_surrogate(DecisionPoint::Deployment).unwrap();
        assert_eq!(active.coefficients, &table.coefficients[..]);
        assert_eq!(active.multi_indices, &table.multi_indices[..]);
        assert_eq!(active.inputs, table.inputs);
        let base = store.storage().contents().as_ptr() as usize;
        let at = active.coefficients.as_ptr() as usize - base;
        assert_eq!(at % 4, 0, "coefficients at storage offset {at}");
        // And after a reset.
        let memory = store.storage().contents().to_vec();
        let (rebooted, _) = TableStore::open(RamStorage::new(memory, 2048)).unwrap();
        let active = rebooted
            .active_surrogate(DecisionPoint::Deployment)
            .unwrap();
        assert_eq!(active.coefficients, &table.coefficients[..]);
    }
    assert_eq!(residues.len(), 4, "every residue of the offset was tried");
}

/// Over the link: ACTIVATE answers only once the table is stored; with the
/// power lost writing the record header it is refused and the old table
/// stays.
#[test]
fn an_activation_over_the_link_is_acknowledged_once_stored() {
    let (v1, v2) = (surrogate_image(1), surrogate_image(2));
    let mut workspace = Box::new(DecisionWorkspace::new());
    let send = |store: &mut TableStore<Flash>,
                workspace: &mut DecisionWorkspace,
                command: &Command<'_>|
     -> String {
        let mut request = frame(command);
        let mut reply = vec![0u8; MAX_FRAME_LEN];
        let len = handle_frame(store, workspace, &mut request, &mut reply).unwrap();
        let telemetry: Telemetry<'_> = decode_frame(&mut reply[..len]).unwrap();
        format!("{telemetry:?}")
    };
    let mut store = open(blank(), None);
    for command in fsw_core::link::upload_commands(SURROGATE_0, &v1, 0) {
        let answer = send(&mut store, &mut workspace, &command);
        assert!(
            answer == "Ack" || answer.starts_with("Committed"),
            "{answer}"
        );
    }
    let stored = store.into_storage().into_inner();
    assert_eq!(after_reset(stored.clone()), Some(v1.clone()));
    // Writes of the next upload, then the same with the power lost on the
    // last (the record header).
    let mut store = open(stored.clone(), None);
    for command in fsw_core::link::upload_commands(SURROGATE_0, &v2, 0) {
        send(&mut store, &mut workspace, &command);
    }
    let writes = store.storage().writes();
    let mut store = open(stored, Some(writes - 1));
    let mut answers = Vec::new();
    for command in fsw_core::link::upload_commands(SURROGATE_0, &v2, 0) {
        answers.push(send(&mut store, &mut workspace, &command));
    }
    assert_eq!(answers.last().unwrap(), "Nak(NotPersisted)");
    assert!(
        answers[..answers.len() - 1]
            .iter()
            .all(|a| a == "Ack" || a.starts_with("Committed"))
    );
    assert_eq!(dump_all_of(&store, SURROGATE_0), Some(v1.clone()));
    assert_eq!(after_reset(store.into_storage().into_inner()), Some(v1));
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(32))]

    /// Whatever the storage holds — random bytes, or a stored table with
    /// random bytes written over parts of it — a reset never panics and
    /// only ever activates a table that passes validation.
    #[test]
    fn any_storage_contents_restore_safely(
        seed in 0u64..1000,
        damage in proptest::collection::vec((0usize..200_000, proptest::prelude::any::<u8>()), 0..40),
    ) {
        let mut bytes = blank();
        let mut rng = SplitMix64::new(seed);
        if seed % 2 == 0 {
            for b in bytes.as_mut().iter_mut() {
                *b = (rng.next_u64() & 0xff) as u8;
            }
        } else {
            let mut store = open(bytes, None);
            upload(&mut store, &surrogate_image(seed)).unwrap();
            bytes = store.into_storage().into_inner();
        }
        for (at, value) in damage {
            let at = at % bytes.as_ref().len();
            bytes.as_mut()[at] = value;
        }
        let (store, report) = TableStore::open(RamStorage::new(bytes, PAGE)).unwrap();
        for (key, outcome) in report {
            let mut buf = vec![0u8; 40_000];
            if let Restored::Loaded { .. } = outcome {
                let chunk = store.dump(key, 0, &mut buf).unwrap();
                proptest::prop_assert!(tables::decode_header(&buf[..chunk.len as usize]).is_ok());
            } else {
                proptest::prop_assert!(store.dump(key, 0, &mut buf).is_err());
            }
        }
    }
}

/// An upload in chunks of any size (the head held back until the
/// coefficients' offset is known, then the rest written where it belongs,
/// whichever chunk crosses the head's end): the stored table is the image,
/// read in place, its coefficients aligned.
#[test]
fn uploads_in_chunks_of_any_size_store_the_image_exactly() {
    let mut rng = SplitMix64::new(99);
    let table = to_f32(&random_surrogate(&mut rng, 6, 8, 4, &[Measure::Uniform]));
    let image = image(&table, 0);
    assert!(image.len() > 3 * tables::SURROGATE_HEAD_MAX_LEN);
    for chunk_len in [1usize, 7, 97, 200, 255, 256] {
        let mut store = test_support::store();
        store.begin(SURROGATE_0, image.len() as u32).unwrap();
        for (n, chunk) in image.chunks(chunk_len).enumerate() {
            store.chunk((n * chunk_len) as u32, chunk).unwrap();
        }
        store.commit().unwrap();
        store.activate(SURROGATE_0).unwrap();
        assert_eq!(
            test_support::dump_all(&store, SURROGATE_0).unwrap(),
            image,
            "chunks of {chunk_len}"
        );
        let active = store.active_surrogate(DecisionPoint::Deployment).unwrap();
        assert_eq!(
            active.coefficients,
            &table.coefficients[..],
            "chunks of {chunk_len}"
        );
    }
}

/// The host store starts as a store opened over erased storage would: its
/// storage passes the layout's check and holds no table.
#[test]
fn the_host_store_is_an_opened_empty_store() {
    let store = fsw_core::host_store();
    assert!(store.active_surrogate(DecisionPoint::Braking).is_none());
    let (reopened, report) = TableStore::open(store.into_storage()).unwrap();
    assert!(
        report
            .iter()
            .all(|(_, restored)| *restored == Restored::Empty)
    );
    assert!(reopened.active_limits(DecisionPoint::Deployment).is_none());
}

/// The README's flash layout and record vector (tables/README.md,
/// Non-volatile records), and a flash-dump reader written from it alone:
/// the bank offsets at the reference page size, the record header of the
/// golden limits image byte for byte, and the image found through it.
#[test]
fn the_flash_layout_and_record_are_the_icd_s() {
    use fsw_core::nv::{NvLayout, REFERENCE_PAGE_LEN, all_keys};
    let layout = NvLayout::new(REFERENCE_PAGE_LEN);
    assert_eq!(REFERENCE_PAGE_LEN, 2048);
    let offsets: Vec<(u8, u16, usize, usize)> = all_keys()
        .map(|k| {
            (
                k.kind.code(),
                k.table_id,
                layout.bank_offset(k, 0).unwrap(),
                layout.bank_offset(k, 1).unwrap(),
            )
        })
        .collect();
    assert_eq!(
        offsets,
        [
            (1, 0, 0, 71_680),
            (1, 1, 143_360, 215_040),
            (2, 0, 286_720, 288_768),
            (2, 1, 290_816, 292_864),
            (3, 0, 294_912, 296_960),
            (3, 1, 299_008, 301_056),
            (3, 2, 303_104, 305_152),
        ]
    );
    assert_eq!(layout.total_len(), 307_200);
    let image = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tables/data/golden/limits.bin"
    ))
    .unwrap();
    let mut store = test_support::store();
    let key = fsw_core::TableKey {
        kind: tables::TableKind::Limits,
        table_id: 0,
    };
    test_support::upload_direct(&mut store, key, &image, 0).unwrap();
    let dump = store.storage().contents().to_vec();
    // `FSW_NV_DUMP=FILE` writes this flash dump (a vector for a reader
    // written elsewhere).
    if let Some(path) = std::env::var_os("FSW_NV_DUMP") {
        std::fs::write(path, &dump).unwrap();
    }
    assert_eq!(
        dump[286_720..286_744],
        [
            0x44, 0x54, 0x4e, 0x56, 0x02, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x69, 0x00,
            0x00, 0x00, 0x88, 0x22, 0x2f, 0x61, 0x0f, 0x94, 0x4d, 0x65
        ]
    );
    // The reader of the ICD: per bank, magic, header CRC over bytes 0..20,
    // fields little-endian, the image `shift` bytes after the header.
    let read = |bank: usize| -> Option<(u32, Vec<u8>)> {
        let r = &dump[bank..bank + 24];
        let u32_at = |at: usize| u32::from_le_bytes(r[at..at + 4].try_into().unwrap());
        if &r[0..4] != b"DTNV" || u32_at(20) != tables::crc32(&r[..20]) {
            return None;
        }
        let (kind, shift, id) = (r[4], usize::from(r[5]), u16::from_le_bytes([r[6], r[7]]));
        assert_eq!((kind, shift, id), (2, 0, 0));
        let (sequence, len, image_crc) = (u32_at(8), u32_at(12) as usize, u32_at(16));
        let start = bank + 24 + shift;
        let image = dump[start..start + len].to_vec();
        assert_eq!(
            u32::from_le_bytes(image[len - 4..].try_into().unwrap()),
            image_crc
        );
        Some((sequence, image))
    };
    let (sequence, found) = read(286_720).unwrap();
    assert_eq!(sequence, 1);
    assert_eq!(found, image);
    assert!(read(288_768).is_none(), "the other bank is erased");
}
