//! Uplink faults never change the active table.

use fsw_core::store::{TableKey, UplinkError, UplinkState};
use proptest::prelude::*;
use tables::capacity::MAX_IMAGE_LEN;
use tables::{TableError, TableKind};
use test_support::{dump_all, small_surrogate_image, upload_direct as upload};

const SURROGATE_0: TableKey = TableKey {
    kind: TableKind::Surrogate,
    table_id: 0,
};

#[test]
fn scripted_faults_never_touch_the_active_table() {
    let mut store = test_support::store();
    let good = small_surrogate_image(0, 1, 1.0);
    let replacement = small_surrogate_image(0, 2, 2.0);
    assert_eq!(dump_all(&store, SURROGATE_0), None);
    upload(&mut store, SURROGATE_0, &good, 50).unwrap();
    let active = dump_all(&store, SURROGATE_0).unwrap();
    assert_eq!(
        active, good,
        "dump reproduces the uploaded image byte for byte"
    );
    let unchanged = |store: &test_support::Store, step: &str| {
        assert_eq!(dump_all(store, SURROGATE_0).unwrap(), good, "after {step}");
        assert_eq!(store.active_meta(SURROGATE_0).unwrap().table_version, 1);
    };

    // Bad CRC: refused at commit, upload discarded.
    let mut corrupted = replacement.clone();
    corrupted[70] ^= 0x10;
    assert!(matches!(
        upload(&mut store, SURROGATE_0, &corrupted, 64),
        Err(UplinkError::Rejected(TableError::CrcMismatch { .. }))
    ));
    assert_eq!(store.state(), UplinkState::Idle);
    unchanged(&store, "bad CRC");

    // Wrong order: a gap, then an overlap; both refused, the upload stays
    // where it was.
    store.begin(SURROGATE_0, replacement.len() as u32).unwrap();
    store.chunk(0, &replacement[..40]).unwrap();
    assert_eq!(
        store.chunk(80, &replacement[80..100]),
        Err(UplinkError::OutOfOrder {
            expected: 40,
            offset: 80
        })
    );
    assert_eq!(
        store.chunk(20, &replacement[20..60]),
        Err(UplinkError::Overlap {
            expected: 40,
            offset: 20
        })
    );
    assert_eq!(store.chunk(40, &[]), Err(UplinkError::EmptyChunk));
    assert_eq!(
        store.chunk(40, &vec![0u8; replacement.len()]),
        Err(UplinkError::ChunkBeyondEnd {
            total: replacement.len() as u32
        })
    );
    assert_eq!(
        store.commit(),
        Err(UplinkError::Incomplete {
            received: 40,
            total: replacement.len() as u32
        })
    );
    assert_eq!(
        store.begin(SURROGATE_0, 100),
        Err(UplinkError::UploadInProgress)
    );
    assert_eq!(
        store.activate(SURROGATE_0),
        Err(UplinkError::NothingToActivate)
    );
    unchanged(&store, "out-of-order chunks");

    // Abort mid-way.
    store.abort();
    assert_eq!(store.state(), UplinkState::Idle);
    assert_eq!(
        store.chunk(40, &replacement[40..50]),
        Err(UplinkError::NoUploadInProgress)
    );
    unchanged(&store, "abort mid-way");

    // Oversize and undersize announcements; unknown slots.
    assert_eq!(
        store.begin(SURROGATE_0, MAX_IMAGE_LEN as u32 + 1),
        Err(UplinkError::ImageTooLarge {
            len: MAX_IMAGE_LEN as u32 + 1,
            capacity: MAX_IMAGE_LEN as u32
        })
    );
    assert_eq!(
        store.begin(SURROGATE_0, 10),
        Err(UplinkError::ImageTooShort { len: 10 })
    );
    let unknown = TableKey {
        kind: TableKind::Surrogate,
        table_id: 7,
    };
    assert_eq!(store.begin(unknown, 100), Err(UplinkError::UnknownTable));
    unchanged(&store, "oversize");

    // Activate without commit; commit without begin.
    assert_eq!(
        store.activate(SURROGATE_0),
        Err(UplinkError::NothingToActivate)
    );
    assert_eq!(store.commit(), Err(UplinkError::NoUploadInProgress));
    unchanged(&store, "activate without commit");

    // Header names another slot than announced.
    let other_slot = TableKey {
        kind: TableKind::Surrogate,
        table_id: 1,
    };
    assert_eq!(
        upload(&mut store, other_slot, &replacement, 64),
        Err(UplinkError::HeaderMismatch)
    );
    let limits_slot = TableKey {
        kind: TableKind::Limits,
        table_id: 0,
    };
    // A surrogate announced to a limits slot is larger than any limits
    // image: refused at once, before a byte is written.
    assert_eq!(
        upload(&mut store, limits_slot, &replacement, 64),
        Err(UplinkError::ImageTooLarge {
            len: replacement.len() as u32,
            capacity: fsw_core::nv::max_image_len(TableKind::Limits) as u32
        })
    );
    unchanged(&store, "header mismatch");

    // Committed, then aborted: staging dropped, nothing to activate.
    store.begin(SURROGATE_0, replacement.len() as u32).unwrap();
    store.chunk(0, &replacement).unwrap();
    let header = store.commit().unwrap();
    assert_eq!(header.meta.table_version, 2);
    unchanged(&store, "commit before activate");
    assert_eq!(
        store.activate(other_slot),
        Err(UplinkError::NothingToActivate)
    );
    store.abort();
    assert_eq!(
        store.activate(SURROGATE_0),
        Err(UplinkError::NothingToActivate)
    );
    unchanged(&store, "commit then abort");

    // Power cycle in the middle of an upload: the store boots with the
    // table kept in non-volatile memory, and nothing of the upload.
    store.begin(SURROGATE_0, replacement.len() as u32).unwrap();
    store.chunk(0, &replacement[..100]).unwrap();
    let nonvolatile = dump_all(&store, SURROGATE_0).unwrap();
    let (mut store, _) = fsw_core::TableStore::open(store.into_storage()).unwrap();
    assert_eq!(store.state(), UplinkState::Idle);
    unchanged(&store, "power cycle");
    // A corrupted image carried in the software is refused by `install`.
    let mut bad_image = nonvolatile.clone();
    bad_image[65] ^= 1;
    let mut empty = test_support::store();
    assert!(matches!(
        empty.install(&bad_image),
        Err(UplinkError::Rejected(_))
    ));
    assert_eq!(dump_all(&empty, SURROGATE_0), None);
    assert_eq!(empty.state(), UplinkState::Idle);

    // Finally a good replacement does become active.
    upload(&mut store, SURROGATE_0, &replacement, 33).unwrap();
    assert_eq!(dump_all(&store, SURROGATE_0).unwrap(), replacement);
    assert_eq!(
        store.dump(SURROGATE_0, replacement.len() as u32, &mut [0; 4]),
        Err(UplinkError::DumpOutOfRange {
            total: replacement.len() as u32
        })
    );
}

#[derive(Debug, Clone)]
enum Step {
    Begin {
        slot: u16,
        kind: u8,
        len_delta: i32,
        image: u8,
    },
    Chunk {
        offset_delta: i32,
        len: usize,
    },
    Commit,
    Activate {
        slot: u16,
    },
    Abort,
    Corrupt {
        at: usize,
    },
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        (0u16..3, 1u8..=3, -3i32..3, 0u8..2).prop_map(|(slot, kind, len_delta, image)| {
            Step::Begin {
                slot,
                kind,
                len_delta,
                image,
            }
        }),
        (-20i32..20, 1usize..120).prop_map(|(offset_delta, len)| Step::Chunk { offset_delta, len }),
        (-8i32..=0, 1usize..120).prop_map(|(_, len)| Step::Chunk {
            offset_delta: 0,
            len
        }),
        Just(Step::Commit),
        (0u16..2).prop_map(|slot| Step::Activate { slot }),
        Just(Step::Abort),
        (0usize..400).prop_map(|at| Step::Corrupt { at }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Random command sequences: the active image of every slot changes only
    /// through a successful activate, and then to exactly the committed image.
    #[test]
    fn random_sequences_change_the_active_table_only_by_activation(steps in proptest::collection::vec(step(), 1..40)) {
        let mut store = test_support::store();
        let images = [small_surrogate_image(0, 1, 1.0), small_surrogate_image(0, 2, -3.0)];
        upload(&mut store, SURROGATE_0, &images[0], 64).unwrap();
        let mut expected_active = images[0].clone();
        let mut sending: Vec<u8> = Vec::new();
        let mut sent = 0usize;
        let mut committed: Option<(TableKey, Vec<u8>)> = None;
        for step in steps {
            match step {
                Step::Begin { slot, kind, len_delta, image } => {
                    let key = TableKey { kind: TableKind::from_code(kind).unwrap(), table_id: slot };
                    let mut bytes = images[usize::from(image)].clone();
                    let len = (bytes.len() as i64 + i64::from(len_delta)).max(0) as usize;
                    bytes.resize(len, 0);
                    if store.begin(key, len as u32).is_ok() {
                        sending = bytes;
                        sent = 0;
                        committed = None;
                        let _ = key;
                    }
                }
                Step::Chunk { offset_delta, len } => {
                    let offset = (sent as i64 + i64::from(offset_delta)).max(0) as usize;
                    let end = (offset + len).min(sending.len());
                    if offset < end && store.chunk(offset as u32, &sending[offset..end]).is_ok() {
                        sent = end;
                    }
                }
                Step::Corrupt { at } => {
                    // Bytes not yet sent (those already sent are in the
                    // store as they were).
                    if at >= sent && at < sending.len() { sending[at] ^= 0x5A; }
                }
                Step::Commit => {
                    if store.commit().is_ok()
                        && let UplinkState::Committed { key, .. } = store.state()
                    {
                        committed = Some((key, sending.clone()));
                    }
                }
                Step::Activate { slot } => {
                    let key = TableKey { kind: TableKind::Surrogate, table_id: slot };
                    if store.activate(key).is_ok() {
                        let (committed_key, image) = committed.take().unwrap();
                        prop_assert_eq!(committed_key, key);
                        if slot == 0 { expected_active = image; }
                    }
                }
                Step::Abort => { store.abort(); committed = None; }
            }
            prop_assert_eq!(dump_all(&store, SURROGATE_0).unwrap(), expected_active.clone());
        }
    }
}
