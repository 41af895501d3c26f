//! The tables in non-volatile memory: a reset restores exactly what was
//! active, a power loss at any write leaves the old table or the new one
//! (never a mix, never none), a damaged record falls back to the other
//! bank, and an activation over the link is acknowledged only once stored.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use fsw_core::DecisionWorkspace;
use fsw_core::link::{Command, MAX_FRAME_LEN, Telemetry, decode_frame, handle_frame_persisted};
use fsw_core::nv::{
    NvLayout, RamStorage, Restored, SimulatedFlash, Storage, StorageError, persist, restore,
};
use fsw_core::store::{TableKey, TableStore, UplinkError};
use tables::{Measure, SurfaceModel, TableKind};
use test_support::{SplitMix64, dump_all, frame, image, install, random_surrogate, to_f32};

const PAGE: usize = 512;
const SURROGATE_0: TableKey = TableKey {
    kind: TableKind::Surrogate,
    table_id: 0,
};

fn blank() -> Vec<u8> {
    vec![0xff; NvLayout::new(PAGE).total_len()]
}

/// A surrogate image for slot 0 (a different one per seed).
fn surrogate_image(seed: u64) -> Vec<u8> {
    let mut rng = SplitMix64::new(seed);
    let table = to_f32(&random_surrogate(&mut rng, 3, 2, 3, &[Measure::Uniform]));
    image(&table, 0)
}

/// A store with `image` uploaded and committed, not yet activated, over an
/// active `previous` (if any).
fn committed(previous: Option<&[u8]>, image: &[u8]) -> Box<TableStore> {
    let mut store = test_support::store();
    if let Some(previous) = previous {
        store.load_active(previous).unwrap();
    }
    store.begin(SURROGATE_0, image.len() as u32).unwrap();
    for (n, chunk) in image.chunks(200).enumerate() {
        store.chunk((n * 200) as u32, chunk).unwrap();
    }
    store.commit().unwrap();
    store
}

/// The active surrogate image after a reset with `storage`.
fn after_reset(storage: &dyn Storage) -> Option<Vec<u8>> {
    let mut store = test_support::store();
    restore(&mut store, storage).unwrap();
    dump_all(&store, SURROGATE_0)
}

#[test]
fn a_reset_restores_every_active_table_exactly() {
    let mut bytes = blank();
    let mut flash = SimulatedFlash::new(&mut bytes, PAGE, None);
    let mut store = test_support::store();
    let surrogate = surrogate_image(1);
    store.load_active(&surrogate).unwrap();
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
    for key in keys {
        assert_eq!(persist(&store, key, &mut flash), Ok(1));
    }
    let mut rebooted = test_support::store();
    let report = restore(&mut rebooted, &flash).unwrap();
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
        assert_eq!(dump_all(&rebooted, key), dump_all(&store, key), "{key:?}");
    }
}

/// Power lost at every write of an activation, for the first record of a
/// slot and for a slot whose banks already hold two: the reset restores
/// the table active before, and the store reverts to it at once.
#[test]
fn a_power_loss_at_any_write_leaves_the_old_table_or_the_new_never_a_mix() {
    let versions: Vec<Vec<u8>> = (1..=3).map(surrogate_image).collect();
    let mut baseline = blank();
    {
        let mut flash = SimulatedFlash::new(&mut baseline, PAGE, None);
        let store = committed(None, &versions[0]);
        let mut store = store;
        store.activate_persisted(SURROGATE_0, &mut flash).unwrap();
    }
    // History: v1 stored (one bank used); the next activation writes v2
    // into the other bank. Then, with v1 and v2 stored, v3 overwrites the
    // bank of v1.
    let mut with_two = baseline.clone();
    {
        let mut flash = SimulatedFlash::new(&mut with_two, PAGE, None);
        let mut store = committed(Some(&versions[0]), &versions[1]);
        assert_eq!(store.activate_persisted(SURROGATE_0, &mut flash), Ok(2));
    }
    for (stored, old, new) in [
        (&baseline, &versions[0], &versions[1]),
        (&with_two, &versions[1], &versions[2]),
    ] {
        // Writes of a complete activation.
        let mut bytes = stored.clone();
        let mut flash = SimulatedFlash::new(&mut bytes, PAGE, None);
        let mut store = committed(Some(old), new);
        store.activate_persisted(SURROGATE_0, &mut flash).unwrap();
        let writes = flash.writes();
        assert_eq!(after_reset(&flash).as_ref(), Some(new));
        assert!(
            writes > 100,
            "{writes} writes: erases of the bank, then the image and header"
        );
        for cut in 0..writes {
            let mut bytes = stored.clone();
            let mut flash = SimulatedFlash::new(&mut bytes, PAGE, Some(cut));
            let mut store = committed(Some(old), new);
            assert_eq!(
                store.activate_persisted(SURROGATE_0, &mut flash),
                Err(UplinkError::NotPersisted),
                "cut at write {cut}"
            );
            assert_eq!(
                dump_all(&store, SURROGATE_0).as_ref(),
                Some(old),
                "cut at {cut}: RAM"
            );
            // The new record becomes valid with its header, the last
            // write: any cut before leaves the old table.
            assert_eq!(
                after_reset(&flash).as_ref(),
                Some(old),
                "cut at write {cut}"
            );
        }
    }
}

#[test]
fn a_damaged_record_falls_back_to_the_other_bank() {
    let (v1, v2) = (surrogate_image(1), surrogate_image(2));
    let mut bytes = blank();
    let layout = NvLayout::new(PAGE);
    {
        let mut flash = SimulatedFlash::new(&mut bytes, PAGE, None);
        let mut store = committed(None, &v1);
        store.activate_persisted(SURROGATE_0, &mut flash).unwrap();
        let mut store = committed(Some(&v1), &v2);
        store.activate_persisted(SURROGATE_0, &mut flash).unwrap();
    }
    // v2 is in bank 1; one flipped bit of its image.
    let newest = layout.bank_offset(SURROGATE_0, 1).unwrap() + 24 + v2.len() / 2;
    bytes[newest] ^= 0x04;
    let storage = RamStorage::new(&mut bytes, PAGE);
    let mut store = test_support::store();
    let report = restore(&mut store, &storage).unwrap();
    assert_eq!(
        report[0],
        (
            SURROGATE_0,
            Restored::Loaded {
                sequence: 1,
                skipped: 0
            }
        )
    );
    assert_eq!(dump_all(&store, SURROGATE_0), Some(v1.clone()));
    // Both damaged: nothing restored, the slot stays as it was.
    let oldest = layout.bank_offset(SURROGATE_0, 0).unwrap() + 24 + v1.len() / 2;
    bytes[oldest] ^= 0x04;
    let storage = RamStorage::new(&mut bytes, PAGE);
    let mut store = test_support::store();
    let report = restore(&mut store, &storage).unwrap();
    assert_eq!(report[0], (SURROGATE_0, Restored::Empty));
    assert_eq!(dump_all(&store, SURROGATE_0), None);
}

#[test]
fn a_storage_smaller_than_the_layout_is_refused() {
    let needed = NvLayout::new(PAGE).total_len();
    let mut bytes = vec![0xff; needed - PAGE];
    let mut storage = RamStorage::new(&mut bytes, PAGE);
    let mut store = committed(None, &surrogate_image(1));
    store.activate(SURROGATE_0).unwrap();
    assert_eq!(
        persist(&store, SURROGATE_0, &mut storage),
        Err(StorageError::TooSmall {
            needed: needed as u32,
            available: (needed - PAGE) as u32
        })
    );
    let mut other = test_support::store();
    assert!(restore(&mut other, &storage).is_err());
}

/// Over the link: ACTIVATE answers only once the table is stored; with the
/// power lost during the write it is refused and the old table stays.
#[test]
fn an_activation_over_the_link_is_acknowledged_once_stored() {
    let (v1, v2) = (surrogate_image(1), surrogate_image(2));
    let mut workspace = Box::new(DecisionWorkspace::new());
    let send = |store: &mut TableStore,
                workspace: &mut DecisionWorkspace,
                storage: &mut dyn Storage,
                command: &Command<'_>|
     -> String {
        let mut request = frame(command);
        let mut reply = vec![0u8; MAX_FRAME_LEN];
        let len =
            handle_frame_persisted(store, workspace, storage, &mut request, &mut reply).unwrap();
        let telemetry: Telemetry<'_> = decode_frame(&mut reply[..len]).unwrap();
        format!("{telemetry:?}")
    };
    let mut bytes = blank();
    let mut flash = SimulatedFlash::new(&mut bytes, PAGE, None);
    let mut store = test_support::store();
    for command in fsw_core::link::upload_commands(SURROGATE_0, &v1, 0) {
        let answer = send(&mut store, &mut workspace, &mut flash, &command);
        assert!(
            answer == "Ack" || answer.starts_with("Committed"),
            "{answer}"
        );
    }
    assert_eq!(after_reset(&flash), Some(v1.clone()));
    // The power is lost on the third write of the next activation.
    let mut flash = SimulatedFlash::new(&mut bytes, PAGE, Some(2));
    let mut answers = Vec::new();
    for command in fsw_core::link::upload_commands(SURROGATE_0, &v2, 0) {
        answers.push(send(&mut store, &mut workspace, &mut flash, &command));
    }
    assert_eq!(answers.last().unwrap(), "Nak(NotPersisted)");
    assert_eq!(dump_all(&store, SURROGATE_0), Some(v1.clone()));
    assert_eq!(after_reset(&flash), Some(v1));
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
            for b in bytes.iter_mut() {
                *b = (rng.next_u64() & 0xff) as u8;
            }
        } else {
            let mut flash = SimulatedFlash::new(&mut bytes, PAGE, None);
            let mut store = committed(None, &surrogate_image(seed));
            store.activate_persisted(SURROGATE_0, &mut flash).unwrap();
        }
        for (at, value) in damage {
            let at = at % bytes.len();
            bytes[at] = value;
        }
        let storage = RamStorage::new(&mut bytes, PAGE);
        let mut store = test_support::store();
        let report = restore(&mut store, &storage).unwrap();
        for (key, outcome) in report {
            if let Restored::Loaded { .. } = outcome {
                let image = dump_all(&store, key).unwrap();
                proptest::prop_assert!(tables::decode_header(&image).is_ok());
            } else {
                proptest::prop_assert!(dump_all(&store, key).is_none());
            }
        }
    }
}
