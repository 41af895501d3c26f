//! Link frames: round trips, corruption, random bytes, and a whole upload
//! and decision carried over frames.

use fsw_core::decision::DecisionPoint;
use fsw_core::link::{
    Command, FrameError, MAX_CHUNK_LEN, MAX_FRAME_LEN, Telemetry, decode_frame, encode_frame,
    handle_frame,
};
use fsw_core::store::{TableKey, UplinkError};
use proptest::prelude::*;
use tables::TableKind;
use test_support::{exchange, frame, unchecked_frame as oversized_frame};

const KEY: TableKey = TableKey {
    kind: TableKind::Limits,
    table_id: 0,
};

#[test]
fn frames_end_with_the_only_zero_byte() {
    let data = [0u8; MAX_CHUNK_LEN];
    let frame = frame(&Command::Chunk {
        offset: 0,
        data: &data,
    });
    assert!(frame.len() <= MAX_FRAME_LEN);
    assert_eq!(frame.last(), Some(&0));
    assert!(!frame[..frame.len() - 1].contains(&0));
    let mut copy = frame.clone();
    let decoded: Command<'_> = decode_frame(&mut copy).unwrap();
    assert_eq!(
        decoded,
        Command::Chunk {
            offset: 0,
            data: &data
        }
    );
}

#[test]
fn every_single_bit_flip_of_a_frame_is_rejected() {
    for message in [
        Command::Begin {
            key: KEY,
            total: 112,
        },
        Command::Chunk {
            offset: 64,
            data: &[1, 0, 2, 0, 0, 3, 255],
        },
        Command::Dump {
            key: KEY,
            offset: 3,
            len: 200,
        },
    ] {
        let frame = frame(&message);
        for byte in 0..frame.len() {
            for bit in 0..8 {
                let mut corrupted = frame.clone();
                corrupted[byte] ^= 1 << bit;
                let result = decode_frame::<Command<'_>>(&mut corrupted);
                assert!(
                    result.is_err(),
                    "{message:?}: flip {byte}.{bit} accepted as {result:?}"
                );
            }
        }
    }
}

#[test]
fn truncated_frames_are_rejected() {
    let frame = frame(&Command::Begin {
        key: KEY,
        total: 112,
    });
    for len in 0..frame.len() - 1 {
        let mut part = frame[..len].to_vec();
        assert!(
            decode_frame::<Command<'_>>(&mut part).is_err(),
            "length {len}"
        );
    }
    let mut empty: [u8; 0] = [];
    assert_eq!(
        decode_frame::<Command<'_>>(&mut empty),
        Err(FrameError::TooShort)
    );
}

#[test]
fn oversize_messages_are_refused_when_encoding() {
    let data = [7u8; MAX_CHUNK_LEN + 100];
    let mut buf = vec![0u8; MAX_FRAME_LEN];
    assert_eq!(
        encode_frame(
            &Command::Chunk {
                offset: 0,
                data: &data
            },
            &mut buf
        ),
        Err(FrameError::TooLong)
    );
    let mut small = [0u8; 4];
    assert_eq!(
        encode_frame(&Command::Commit, &mut small),
        Err(FrameError::BufferTooSmall)
    );
}

#[test]
fn a_table_upload_dump_and_decision_over_frames() {
    let limits = tables::LimitsTable {
        surrogate_id: 0,
        settle_boundary_id: 0,
        landing_position_outputs: [0, 1, 2],
        touchdown_speed_output: 3,
        impact_angle_output: 4,
        target_site_m: [0.0, 87.0, 0.0],
        max_miss_distance_m: 100.0,
        max_mean_touchdown_speed_m_s: 0.1,
        max_mean_impact_angle_deg: 25.0,
        max_footprint_3sigma_m: 150.0,
        min_settle_probability: 0.9,
        sample_count: 64,
    };
    let meta = tables::TableMeta {
        table_id: 0,
        table_version: 3,
        creation_time_s: 5,
        provenance_digest: [9; 32],
    };
    let mut image = vec![0u8; 512];
    let len = tables::encode(&meta, &limits, &mut image).unwrap();
    image.truncate(len);

    let mut store = test_support::store();
    let mut reply = exchange(
        &mut store,
        &Command::Begin {
            key: KEY,
            total: len as u32,
        },
    );
    assert_eq!(
        decode_frame::<Telemetry<'_>>(&mut reply).unwrap(),
        Telemetry::Ack
    );
    for (i, piece) in image.chunks(40).enumerate() {
        let mut reply = exchange(
            &mut store,
            &Command::Chunk {
                offset: (i * 40) as u32,
                data: piece,
            },
        );
        assert_eq!(
            decode_frame::<Telemetry<'_>>(&mut reply).unwrap(),
            Telemetry::Ack
        );
    }
    let mut reply = exchange(&mut store, &Command::Commit);
    assert!(
        matches!(decode_frame::<Telemetry<'_>>(&mut reply).unwrap(), Telemetry::Committed(h) if h.meta == meta)
    );
    let mut reply = exchange(&mut store, &Command::Activate { key: KEY });
    assert_eq!(
        decode_frame::<Telemetry<'_>>(&mut reply).unwrap(),
        Telemetry::Ack
    );

    let mut reply = exchange(
        &mut store,
        &Command::Dump {
            key: KEY,
            offset: 0,
            len: 1000,
        },
    );
    match decode_frame::<Telemetry<'_>>(&mut reply).unwrap() {
        Telemetry::DumpData { chunk, data } => {
            assert_eq!(chunk.total as usize, len);
            assert_eq!(data, &image[..]);
        }
        other => panic!("{other:?}"),
    }
    let mut reply = exchange(&mut store, &Command::Status { key: KEY });
    assert!(
        matches!(decode_frame::<Telemetry<'_>>(&mut reply).unwrap(), Telemetry::Status { active: Some(m), .. } if m == meta)
    );

    // No surrogate or settle boundary yet: a NO-GO decision comes back.
    let navigated = heapless::Vec::from_slice(&[0.1]).unwrap();
    let mut reply = exchange(
        &mut store,
        &Command::Decide {
            point: DecisionPoint::Deployment,
            navigated,
        },
    );
    match decode_frame::<Telemetry<'_>>(&mut reply).unwrap() {
        Telemetry::Decision(decision) => {
            assert!(!decision.go);
            assert!(decision.reasons.contains(fsw_core::Reasons::NO_SURROGATE));
        }
        other => panic!("{other:?}"),
    }
    // A refused step comes back as a Nak with its error.
    let mut reply = exchange(&mut store, &Command::Activate { key: KEY });
    assert_eq!(
        decode_frame::<Telemetry<'_>>(&mut reply).unwrap(),
        Telemetry::Nak(UplinkError::NothingToActivate)
    );
    // A corrupted command frame is answered, not acted on.
    let mut frame = frame(&Command::Abort);
    frame[1] ^= 0x01;
    let mut out = vec![0u8; MAX_FRAME_LEN];
    let n = handle_frame(
        &mut store,
        &mut fsw_core::DecisionWorkspace::new(),
        &mut frame,
        &mut out,
    )
    .unwrap();
    assert!(matches!(
        decode_frame::<Telemetry<'_>>(&mut out[..n]).unwrap(),
        Telemetry::FrameRejected(_)
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_bytes_never_panic(mut bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let mut copy = bytes.clone();
        let _ = decode_frame::<Command<'_>>(&mut bytes);
        let _ = decode_frame::<Telemetry<'_>>(&mut copy);
    }

    #[test]
    fn commands_round_trip(offset in any::<u32>(), data in proptest::collection::vec(any::<u8>(), 1..MAX_CHUNK_LEN), total in any::<u32>()) {
        for command in [
            Command::Chunk { offset, data: &data },
            Command::Begin { key: KEY, total },
            Command::Dump { key: KEY, offset, len: (total % 300) as u16 },
        ] {
            let mut frame = frame(&command);
            let decoded: Command<'_> = decode_frame(&mut frame).unwrap();
            prop_assert_eq!(decoded, command);
        }
    }

    #[test]
    fn random_command_frames_never_panic_the_handler(mut bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let mut store = test_support::store();
        let mut reply = vec![0u8; MAX_FRAME_LEN];
        let n = handle_frame(&mut store, &mut fsw_core::DecisionWorkspace::new(), &mut bytes, &mut reply).unwrap();
        prop_assert!(n <= MAX_FRAME_LEN);
    }
}

#[test]
fn trailing_bytes_after_a_message_are_rejected() {
    // A valid message followed by one extra byte, with a correct CRC over
    // both.
    let mut raw = postcard::to_allocvec(&Command::Commit).unwrap();
    raw.push(0x07);
    let mut frame = test_support::frame_of_body(&raw);
    assert_eq!(
        decode_frame::<Command<'_>>(&mut frame),
        Err(FrameError::Payload)
    );
}

/// Regression: a 1,039-byte frame (1,038 before the version byte) carrying a 1,024-byte chunk after
/// `Begin { total: 2000 }` was acknowledged and the chunk stored, although
/// frames are at most `MAX_FRAME_LEN` and chunks at most `MAX_CHUNK_LEN`
/// bytes (`encode_frame` itself refuses such a message).
#[test]
fn over_length_frames_and_chunks_are_refused_with_their_own_errors() {
    // A surrogate: an image of 2,000 bytes is within its capacity.
    const SURROGATE_KEY: TableKey = TableKey {
        kind: TableKind::Surrogate,
        table_id: 0,
    };
    let mut store = test_support::store();
    let begin = exchange(
        &mut store,
        &Command::Begin {
            key: SURROGATE_KEY,
            total: 2000,
        },
    );
    let mut begin = begin;
    assert_eq!(
        decode_frame::<Telemetry<'_>>(&mut begin).unwrap(),
        Telemetry::Ack
    );
    let data = [0xAA; 1024];
    let mut frame = oversized_frame(&Command::Chunk {
        offset: 0,
        data: &data,
    });
    assert_eq!(frame.len(), 1039);
    let mut reply = vec![0u8; MAX_FRAME_LEN];
    let len = handle_frame(
        &mut store,
        &mut fsw_core::DecisionWorkspace::new(),
        &mut frame,
        &mut reply,
    )
    .unwrap();
    let telemetry: Telemetry<'_> = decode_frame(&mut reply[..len]).unwrap();
    assert_eq!(
        telemetry,
        Telemetry::FrameRejected(FrameError::FrameTooLong {
            len: 1039,
            capacity: MAX_FRAME_LEN as u32
        })
    );
    assert_eq!(
        store.state(),
        fsw_core::UplinkState::Receiving {
            key: SURROGATE_KEY,
            total: 2000,
            received: 0
        }
    );
    // A chunk over the limit inside a frame that fits is refused by the
    // store, which stays where it was.
    let data = [0x55; MAX_CHUNK_LEN + 40];
    let mut frame = oversized_frame(&Command::Chunk {
        offset: 0,
        data: &data,
    });
    assert!(frame.len() <= MAX_FRAME_LEN);
    let len = handle_frame(
        &mut store,
        &mut fsw_core::DecisionWorkspace::new(),
        &mut frame,
        &mut reply,
    )
    .unwrap();
    let telemetry: Telemetry<'_> = decode_frame(&mut reply[..len]).unwrap();
    assert_eq!(
        telemetry,
        Telemetry::Nak(UplinkError::ChunkTooLong {
            len: (MAX_CHUNK_LEN + 40) as u32,
            capacity: MAX_CHUNK_LEN as u32
        })
    );
    assert_eq!(
        store.chunk(0, &[1; MAX_CHUNK_LEN + 1]),
        Err(UplinkError::ChunkTooLong {
            len: MAX_CHUNK_LEN as u32 + 1,
            capacity: MAX_CHUNK_LEN as u32
        })
    );
    assert!(store.chunk(0, &[1; MAX_CHUNK_LEN]).is_ok());
}

/// The size bounds derived with postcard's `MaxSize` hold for the largest
/// messages of each direction, and those messages fit a frame.
#[test]
fn the_largest_messages_fit_their_derived_bounds_and_a_frame() {
    use fsw_core::decision::{Decision, Margins, Reasons, Statistics};
    use fsw_core::link::{MAX_COMMAND_LEN, MAX_MESSAGE_LEN, MAX_TELEMETRY_LEN};
    use fsw_core::store::DumpChunk;
    let data = [0xFF; MAX_CHUNK_LEN];
    let decision = Decision {
        point: DecisionPoint::Braking,
        go: false,
        reasons: Reasons(u32::MAX),
        statistics: Some(Statistics {
            mean_landing_position_m: [f32::MAX; 3],
            miss_distance_m: f32::MAX,
            mean_touchdown_speed_m_s: f32::MAX,
            mean_impact_angle_deg: f32::MAX,
            footprint_3sigma_m: f32::MAX,
            settle_probability: 1.0,
            samples: u16::MAX,
        }),
        margins: Some(Margins::default()),
    };
    let telemetry = [
        Telemetry::DumpData {
            chunk: DumpChunk {
                offset: u32::MAX,
                len: u32::MAX,
                total: u32::MAX,
            },
            data: &data,
        },
        Telemetry::Decision(decision),
    ];
    for message in &telemetry {
        let len = postcard::to_allocvec(message).unwrap().len();
        assert!(len <= MAX_TELEMETRY_LEN, "{len} > {MAX_TELEMETRY_LEN}");
        assert!(!frame(message).is_empty());
    }
    let navigated = heapless::Vec::from_slice(&[f32::MAX; 12]).unwrap();
    let commands = [
        Command::Chunk {
            offset: u32::MAX,
            data: &data,
        },
        Command::Decide {
            point: DecisionPoint::Deployment,
            navigated,
        },
    ];
    for message in &commands {
        let len = postcard::to_allocvec(message).unwrap().len();
        assert!(len <= MAX_COMMAND_LEN, "{len} > {MAX_COMMAND_LEN}");
        assert!(!frame(message).is_empty());
    }
    const { assert!(MAX_TELEMETRY_LEN <= MAX_MESSAGE_LEN && MAX_COMMAND_LEN <= MAX_MESSAGE_LEN) };
}

/// The README's test vector (tables/README.md, Uplink frames): the
/// upload of the golden limits image in chunks of 64 bytes, frame by
/// frame, byte for byte; and the sizes the ICD states.
#[test]
fn the_wire_bytes_and_sizes_are_the_icd_s() {
    fn hex(bytes: &[u8]) -> String {
        bytes
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<Vec<_>>()
            .join(" ")
    }
    let image = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tables/data/golden/limits.bin"
    ))
    .unwrap();
    let key = TableKey {
        kind: TableKind::Limits,
        table_id: 0,
    };
    let frames: Vec<String> = fsw_core::link::upload_commands(key, &image, 64)
        .map(|command| hex(&test_support::frame(&command)))
        .collect();
    assert_eq!(
        frames,
        [
            "02 82 02 02 06 69 7d 19 ee 3a 00",
            "03 82 01 07 40 44 54 42 4c 02 02 02 01 01 01 01 02 07 01 01 02 29 01 01 05 80 3b b1 6a 01 01 01 01 20 01 02 03 04 05 06 07 08 09 0a 0b 0c 0d 0e 0f 10 11 12 13 14 15 16 17 18 19 1a 1b 1c 1d 1e 1f 02 01 06 01 f3 1d 40 61 00",
            "08 82 01 40 29 02 03 04 01 01 01 01 01 03 ae 42 01 01 01 01 01 07 c8 42 cd cc cc 3d 01 03 c8 41 01 11 16 43 66 66 66 3f 80 02 88 22 2f 61 a9 ec 80 e4 00",
            "07 82 02 1a 89 62 a6 00",
            "04 82 03 02 05 77 7d 64 56 00",
        ]
    );
    // The kind in a slot key is the header's code: Limits = 2.
    assert_eq!(
        postcard::to_allocvec(&Command::Activate { key }).unwrap(),
        [3, 2, 0]
    );
    assert_eq!(
        hex(&test_support::frame(&fsw_core::link::Telemetry::Ack)),
        "02 82 05 36 e8 6c 48 00"
    );
    assert_eq!(MAX_FRAME_LEN, 328);
    assert_eq!(fsw_core::link::MAX_MESSAGE_LEN, 320);
    assert_eq!(fsw_core::link::MAX_CHUNK_LEN, 256);
    assert_eq!(fsw_core::link::LINK_VERSION, 0x82);
}

/// A frame of the first protocol (no version byte: the message's first
/// byte, a command tag, where the version goes) is refused as a version
/// mismatch, and the store answers it so.
#[test]
fn a_frame_of_the_first_protocol_is_refused_by_its_version() {
    let message = postcard::to_allocvec(&Command::Commit).unwrap();
    let mut old = message.clone();
    old.extend_from_slice(&tables::crc32(&message).to_le_bytes());
    let mut frame = cobs::encode_vec(&old);
    frame.push(0);
    assert_eq!(
        decode_frame::<Command<'_>>(&mut frame.clone()),
        Err(FrameError::UnsupportedVersion { found: 2 })
    );
    let mut store = test_support::store();
    let mut reply = vec![0u8; MAX_FRAME_LEN];
    let len = handle_frame(
        &mut store,
        &mut fsw_core::DecisionWorkspace::new(),
        &mut frame,
        &mut reply,
    )
    .unwrap();
    assert_eq!(
        decode_frame::<Telemetry<'_>>(&mut reply[..len]).unwrap(),
        Telemetry::FrameRejected(FrameError::UnsupportedVersion { found: 2 })
    );
}
