//! Codec and validator: golden images, round trips, corruption of every
//! kind, and one test per validation error.

use proptest::prelude::*;
use tables::capacity::{MAX_DEGREE, MAX_IMAGE_LEN, MAX_INPUTS, MAX_TERMS};
use tables::{
    Dimension, Field, HEADER_LEN, InputRole, LimitsTable, Measure, SettleBoundaryTable,
    SurrogateTable, TableError, TableKind, TablePayload, decode, decode_header, encode,
    encode_window,
};
use test_support::{
    GOLDEN_DIR, check_golden, fix_crc, golden_limits, golden_settle_boundary, golden_surrogate,
    image as encode_vec, input, meta, output, raw_image as frame_raw,
    raw_image_of_bytes as frame_payload, strategies::arb_surrogate,
};

#[test]
fn golden_surrogate_image_is_pinned() {
    check_golden("surrogate.bin", 0, &golden_surrogate());
}

#[test]
fn golden_limits_image_is_pinned() {
    check_golden("limits.bin", 0, &golden_limits());
}

#[test]
fn golden_settle_boundary_image_is_pinned() {
    // A nominal-rocks boundary lives in slot 1 (re-blessed when the slot
    // check was added: the image used to carry id 0).
    check_golden("settle_boundary.bin", 1, &golden_settle_boundary());
}

/// Regression: a settle boundary was accepted in any slot (a flat-rocks
/// boundary into the smooth slot), and limits naming slots that do not
/// exist (surrogate 7, settle boundary 300) were accepted.
#[test]
fn tables_in_the_wrong_slot_and_limits_naming_missing_slots_are_refused() {
    let mut flat = golden_settle_boundary();
    flat.surface_model = tables::SurfaceModel::FlatRocks;
    let mut buf = vec![0u8; MAX_IMAGE_LEN];
    assert_eq!(
        encode(&meta(0), &flat, &mut buf),
        Err(TableError::SlotMismatch {
            table_id: 0,
            expected: 2
        })
    );
    // Written by hand into slot 0, it is refused on decoding.
    let good = encode_vec(&flat, 2);
    let mut image = good.clone();
    image[8..10].copy_from_slice(&0u16.to_le_bytes());
    fix_crc(&mut image);
    assert_eq!(
        decode::<SettleBoundaryTable>(&image).map(|_| ()),
        Err(TableError::SlotMismatch {
            table_id: 0,
            expected: 2
        })
    );
    assert!(decode::<SettleBoundaryTable>(&good).is_ok());
    for (surrogate_id, settle_boundary_id, field) in [
        (7, 0, Field::SurrogateId),
        (2, 0, Field::SurrogateId),
        (0, 300, Field::SettleBoundaryId),
        (1, 3, Field::SettleBoundaryId),
    ] {
        let limits = LimitsTable {
            surrogate_id,
            settle_boundary_id,
            ..golden_limits()
        };
        assert_eq!(
            TablePayload::validate(&limits),
            Err(TableError::OutOfRange { field })
        );
        let image = frame_raw(TableKind::Limits, &limits);
        assert_eq!(
            decode::<LimitsTable>(&image).map(|_| ()),
            Err(TableError::OutOfRange { field })
        );
    }
}

#[test]
fn golden_header_bytes_match_the_icd() {
    // Independent of the encoder: the ICD's header layout, byte by byte.
    let golden = std::fs::read(format!("{GOLDEN_DIR}/surrogate.bin")).unwrap();
    assert_eq!(&golden[0..4], b"DTBL");
    assert_eq!(
        u16::from_le_bytes([golden[4], golden[5]]),
        2,
        "format version 2"
    );
    assert_eq!(golden[6], 1, "kind Surrogate");
    assert_eq!(golden[7], 0);
    assert_eq!(u16::from_le_bytes([golden[8], golden[9]]), 0, "table id");
    assert_eq!(&golden[10..12], &[0, 0]);
    assert_eq!(u32::from_le_bytes(golden[12..16].try_into().unwrap()), 7);
    let payload_len = u32::from_le_bytes(golden[16..20].try_into().unwrap()) as usize;
    assert_eq!(golden.len(), HEADER_LEN + payload_len + 4);
    assert_eq!(
        u64::from_le_bytes(golden[20..28].try_into().unwrap()),
        1_790_000_000
    );
    assert_eq!(golden[28], 0);
    assert_eq!(golden[59], 31);
    let crc = u32::from_le_bytes(golden[golden.len() - 4..].try_into().unwrap());
    assert_eq!(crc, tables::crc32(&golden[..golden.len() - 4]));
    // Payload starts with the declared dimensions: d = 2, m = 2, 4 terms, degree 3.
    assert_eq!(&golden[60..65], &[2, 2, 4, 3, 2]);
}

#[test]
fn a_maximal_surrogate_fits_the_capacity() {
    // 9 inputs, 8 outputs, 1,600 distinct terms: the sizing requirement.
    let inputs: Vec<_> = (0..9)
        .map(|k| {
            input(
                &format!("x{k}"),
                -1.0,
                1.0,
                Measure::Uniform,
                InputRole::Uncertain,
            )
        })
        .collect();
    let outputs: Vec<_> = (0..8).map(|o| output(&format!("y{o}"), "m", 0.0)).collect();
    let mut table = SurrogateTable::new(&inputs, &outputs, MAX_DEGREE as u8).unwrap();
    for term in 0..MAX_TERMS {
        let mut index = [0u8; 9];
        let mut rest = term;
        for entry in index.iter_mut() {
            *entry = (rest % 5) as u8;
            rest /= 5;
        }
        table.push_term(&index, &[1.0e-3 * term as f32; 8]).unwrap();
    }
    let image = encode_vec(&table, 0);
    assert!(image.len() <= MAX_IMAGE_LEN);
    let (_, decoded) = decode::<SurrogateTable<f32>>(&image).unwrap();
    assert_eq!(decoded, table);
    // One more term does not fit.
    assert!(matches!(
        table.push_term(&[4; 9], &[0.0; 8]),
        Err(TableError::DimensionOverCapacity {
            dimension: Dimension::Terms,
            ..
        })
    ));
}

#[test]
fn encode_window_reproduces_every_slice_of_the_image() {
    let table = golden_surrogate();
    let image = encode_vec(&table, 0);
    for chunk in [1usize, 7, 16, 64] {
        let mut assembled = Vec::new();
        let mut offset = 0;
        while offset < image.len() {
            let mut out = vec![0u8; chunk];
            let total = encode_window(&meta(0), &table, offset, &mut out).unwrap();
            assert_eq!(total, image.len());
            let end = (offset + chunk).min(total);
            assembled.extend_from_slice(&out[..end - offset]);
            offset = end;
        }
        assert_eq!(assembled, image, "chunk size {chunk}");
    }
}

#[test]
fn encode_refuses_a_small_buffer_and_invalid_tables() {
    let table = golden_surrogate();
    let len = encode_vec(&table, 0).len();
    let mut small = vec![0u8; len - 1];
    assert_eq!(
        encode(&meta(0), &table, &mut small),
        Err(TableError::BufferTooSmall { needed: len as u32 })
    );
    let mut bad = golden_surrogate();
    bad.coefficients[3] = f32::NAN;
    let mut buf = vec![0u8; MAX_IMAGE_LEN];
    assert!(matches!(
        encode(&meta(0), &bad, &mut buf),
        Err(TableError::NonFinite { .. })
    ));
}

#[test]
fn every_single_bit_flip_is_rejected() {
    for image in [
        encode_vec(&golden_surrogate(), 0),
        encode_vec(&golden_limits(), 0),
        encode_vec(&golden_settle_boundary(), 1),
    ] {
        for byte in 0..image.len() {
            for bit in 0..8 {
                let mut corrupted = image.clone();
                corrupted[byte] ^= 1 << bit;
                assert!(
                    decode_header(&corrupted).is_err(),
                    "flip of bit {bit} of byte {byte} accepted"
                );
            }
        }
    }
}

#[test]
fn every_truncation_is_rejected() {
    let image = encode_vec(&golden_surrogate(), 0);
    for len in 0..image.len() {
        let result = decode::<SurrogateTable<f32>>(&image[..len]);
        assert!(result.is_err(), "truncation to {len} bytes accepted");
        let expected_short = len < HEADER_LEN + 4;
        match result {
            Err(TableError::TooShort { .. }) => assert!(expected_short),
            Err(TableError::LengthMismatch { .. }) => assert!(!expected_short),
            Err(other) => panic!("truncation to {len}: unexpected {other:?}"),
            Ok(_) => unreachable!(),
        }
    }
    // An extended image is refused as well.
    let mut longer = image.clone();
    longer.push(0);
    assert!(matches!(
        decode::<SurrogateTable<f32>>(&longer),
        Err(TableError::LengthMismatch { .. })
    ));
}

#[test]
fn framing_errors_have_their_own_variants() {
    let image = encode_vec(&golden_surrogate(), 0);

    let mut bad = image.clone();
    bad[0] = b'X';
    assert_eq!(decode_header(&bad), Err(TableError::BadMagic));

    // A version-1 image (the format before the slot rules) and a future one.
    for version in [1u8, 3] {
        let mut bad = image.clone();
        bad[4] = version;
        assert_eq!(
            decode_header(&bad),
            Err(TableError::UnsupportedVersion {
                found: u16::from(version)
            })
        );
    }

    let mut bad = image.clone();
    bad[6] = 9;
    assert_eq!(
        decode_header(&bad),
        Err(TableError::UnknownKind { found: 9 })
    );

    let mut bad = image.clone();
    bad[7] = 1;
    assert_eq!(decode_header(&bad), Err(TableError::ReservedNotZero));

    let mut bad = image.clone();
    bad[16] ^= 1;
    assert!(matches!(
        decode_header(&bad),
        Err(TableError::LengthMismatch { .. })
    ));

    let mut bad = image.clone();
    bad[HEADER_LEN] ^= 0x40;
    assert!(matches!(
        decode_header(&bad),
        Err(TableError::CrcMismatch { .. })
    ));

    assert_eq!(
        decode::<LimitsTable>(&image).map(|_| ()),
        Err(TableError::WrongKind {
            expected: TableKind::Limits,
            found: TableKind::Surrogate
        })
    );
}

#[test]
fn dimensions_over_capacity_are_rejected_before_parsing() {
    let mut payload = postcard::to_allocvec(&golden_surrogate()).unwrap();
    payload[0] = (MAX_INPUTS + 1) as u8;
    let image = frame_payload(TableKind::Surrogate, &payload);
    assert_eq!(
        decode::<SurrogateTable<f32>>(&image).map(|_| ()),
        Err(TableError::DimensionOverCapacity {
            dimension: Dimension::Inputs,
            value: MAX_INPUTS as u32 + 1,
            capacity: MAX_INPUTS as u32
        })
    );
    let mut payload = postcard::to_allocvec(&golden_surrogate()).unwrap();
    payload[3] = (MAX_DEGREE + 1) as u8;
    let image = frame_payload(TableKind::Surrogate, &payload);
    assert!(matches!(
        decode::<SurrogateTable<f32>>(&image),
        Err(TableError::DimensionOverCapacity {
            dimension: Dimension::Degree,
            ..
        })
    ));
    // 2,000 terms: n_terms is a varint u16 at byte 2.
    let mut payload = postcard::to_allocvec(&golden_surrogate()).unwrap();
    payload.splice(2..3, [0xD0, 0x0F]);
    let image = frame_payload(TableKind::Surrogate, &payload);
    assert!(matches!(
        decode::<SurrogateTable<f32>>(&image),
        Err(TableError::DimensionOverCapacity {
            dimension: Dimension::Terms,
            value: 2000,
            ..
        })
    ));
}

#[test]
fn content_errors_have_their_own_variants() {
    let cases: Vec<(&str, SurrogateTable<f32>, TableError)> = vec![
        (
            "empty box",
            {
                let mut t = golden_surrogate();
                t.inputs[1].lo = t.inputs[1].hi;
                t
            },
            TableError::EmptyBox { input: 1 },
        ),
        (
            "lo > hi",
            {
                let mut t = golden_surrogate();
                t.inputs[0].lo = 5.0;
                t
            },
            TableError::EmptyBox { input: 0 },
        ),
        (
            "nan lo",
            {
                let mut t = golden_surrogate();
                t.inputs[0].lo = f32::NAN;
                t
            },
            TableError::NonFinite {
                field: Field::InputLower(0),
            },
        ),
        (
            "inf hi",
            {
                let mut t = golden_surrogate();
                t.inputs[1].hi = f32::INFINITY;
                t
            },
            TableError::NonFinite {
                field: Field::InputUpper(1),
            },
        ),
        (
            "nan coefficient",
            {
                let mut t = golden_surrogate();
                t.coefficients[5] = f32::NAN;
                t
            },
            TableError::NonFinite {
                field: Field::Coefficient { term: 2, output: 1 },
            },
        ),
        (
            "negative error bound",
            {
                let mut t = golden_surrogate();
                t.outputs[0].error_bound = -1.0;
                t
            },
            TableError::OutOfRange {
                field: Field::OutputErrorBound(0),
            },
        ),
        (
            "k sigma zero",
            {
                let mut t = golden_surrogate();
                t.inputs[1].measure = Measure::TruncatedGaussian { k_sigma: 0.0 };
                t
            },
            TableError::OutOfRange {
                field: Field::InputKSigma(1),
            },
        ),
        (
            "index beyond degree",
            {
                let mut t = golden_surrogate();
                t.multi_indices[7] = 4;
                t
            },
            TableError::IndexBeyondDegree { term: 3, input: 1 },
        ),
        (
            "duplicate multi-index",
            {
                let mut t = golden_surrogate();
                t.multi_indices[6] = 1;
                t.multi_indices[7] = 0;
                t
            },
            TableError::DuplicateMultiIndex {
                first: 1,
                second: 3,
            },
        ),
        (
            "dimension disagrees with array",
            {
                let mut t = golden_surrogate();
                t.n_terms = 3;
                t
            },
            TableError::InconsistentDimensions {
                dimension: Dimension::Terms,
            },
        ),
        (
            "zero outputs",
            {
                let mut t = golden_surrogate();
                t.n_outputs = 0;
                t
            },
            TableError::DimensionZero {
                dimension: Dimension::Outputs,
            },
        ),
    ];
    for (what, table, expected) in cases {
        assert_eq!(table.validate(), Err(expected), "{what}: validate");
        let image = frame_raw(TableKind::Surrogate, &table);
        assert_eq!(
            decode::<SurrogateTable<f32>>(&image).map(|_| ()),
            Err(expected),
            "{what}: decode"
        );
    }
}

#[test]
fn limits_and_settle_boundary_content_errors() {
    let limits_cases: Vec<(LimitsTable, TableError)> = vec![
        (
            LimitsTable {
                max_miss_distance_m: 0.0,
                ..golden_limits()
            },
            TableError::OutOfRange {
                field: Field::MaxMissDistance,
            },
        ),
        (
            LimitsTable {
                max_footprint_3sigma_m: f32::NAN,
                ..golden_limits()
            },
            TableError::NonFinite {
                field: Field::MaxFootprint,
            },
        ),
        (
            LimitsTable {
                min_settle_probability: 1.5,
                ..golden_limits()
            },
            TableError::OutOfRange {
                field: Field::MinSettleProbability,
            },
        ),
        (
            LimitsTable {
                touchdown_speed_output: 0,
                ..golden_limits()
            },
            TableError::OutOfRange {
                field: Field::OutputIndex,
            },
        ),
        (
            LimitsTable {
                target_site_m: [0.0, f32::INFINITY, 0.0],
                ..golden_limits()
            },
            TableError::NonFinite {
                field: Field::TargetSite(1),
            },
        ),
        (
            LimitsTable {
                sample_count: 0,
                ..golden_limits()
            },
            TableError::DimensionZero {
                dimension: Dimension::Samples,
            },
        ),
    ];
    for (table, expected) in limits_cases {
        let image = frame_raw(TableKind::Limits, &table);
        assert_eq!(decode::<LimitsTable>(&image).map(|_| ()), Err(expected));
    }
    let mut settle = golden_settle_boundary();
    settle.impact_angle_hi_deg = 95.0;
    let image = frame_raw(TableKind::SettleBoundary, &settle);
    assert_eq!(
        decode::<SettleBoundaryTable>(&image).map(|_| ()),
        Err(TableError::OutOfRange {
            field: Field::ImpactAngleUpper
        })
    );
    let mut settle = golden_settle_boundary();
    settle.coefficients_m_s[2] = f32::NAN;
    let image = frame_raw(TableKind::SettleBoundary, &settle);
    assert_eq!(
        decode::<SettleBoundaryTable>(&image).map(|_| ()),
        Err(TableError::NonFinite {
            field: Field::SettleCoefficient(2)
        })
    );
}

#[test]
fn non_canonical_payloads_are_rejected() {
    // Trailing byte after a valid payload.
    let mut payload = postcard::to_allocvec(&golden_limits()).unwrap();
    payload.push(0);
    let image = frame_payload(TableKind::Limits, &payload);
    assert_eq!(
        decode::<LimitsTable>(&image).map(|_| ()),
        Err(TableError::NonCanonicalPayload)
    );
    // Over-long varint: surrogate_id 0 written as two bytes.
    let mut payload = postcard::to_allocvec(&golden_limits()).unwrap();
    payload.splice(0..1, [0x80, 0x00]);
    let image = frame_payload(TableKind::Limits, &payload);
    assert!(decode::<LimitsTable>(&image).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn surrogate_round_trips(table in arb_surrogate(), id in 0u16..2) {
        let image = encode_vec(&table, id);
        let (header, decoded) = decode::<SurrogateTable<f32>>(&image).unwrap();
        prop_assert_eq!(header.meta.table_id, id);
        prop_assert_eq!(decoded, table);
    }

    /// An id that has no slot of its kind is refused by the encoder and,
    /// in an image made anyway, by the decoder: one rule for every kind.
    #[test]
    fn ids_without_a_slot_are_refused_both_ways(id in 2u16..) {
        let mut buf = vec![0u8; tables::capacity::MAX_IMAGE_LEN];
        let meta = test_support::meta(id);
        let refused = matches!(
            tables::encode(&meta, &golden_surrogate(), &mut buf),
            Err(TableError::NoSlot { .. })
        );
        prop_assert!(refused, "the encoder wrote an image for id {}", id);
        let mut image = test_support::image(&golden_surrogate(), 0);
        image[8..10].copy_from_slice(&id.to_le_bytes());
        test_support::fix_crc(&mut image);
        prop_assert_eq!(
            decode::<SurrogateTable<f32>>(&image).unwrap_err(),
            TableError::NoSlot { kind: TableKind::Surrogate, table_id: id, last: 1 }
        );
    }

    #[test]
    fn limits_round_trip(
        target in proptest::array::uniform3(-1.0e4f32..1.0e4),
        bounds in proptest::array::uniform4(1.0e-3f32..1.0e3),
        probability in 0.0f32..=1.0,
        samples in 64u16..=4096,
    ) {
        let table = LimitsTable {
            target_site_m: target,
            max_miss_distance_m: bounds[0],
            max_mean_touchdown_speed_m_s: bounds[1],
            max_mean_impact_angle_deg: bounds[2],
            max_footprint_3sigma_m: bounds[3],
            min_settle_probability: probability,
            sample_count: samples,
            ..golden_limits()
        };
        let image = encode_vec(&table, 1);
        prop_assert_eq!(decode::<LimitsTable>(&image).unwrap().1, table);
    }

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let _ = decode::<SurrogateTable<f32>>(&bytes);
        let _ = decode::<LimitsTable>(&bytes);
        let _ = decode::<SettleBoundaryTable>(&bytes);
    }

    #[test]
    fn random_payloads_behind_a_valid_frame_never_panic(
        kind in 1u8..=3,
        payload in proptest::collection::vec(any::<u8>(), 0..512),
    ) {
        let image = frame_payload(TableKind::from_code(kind).unwrap(), &payload);
        let _ = decode::<SurrogateTable<f32>>(&image);
        let _ = decode::<LimitsTable>(&image);
        let _ = decode::<SettleBoundaryTable>(&image);
    }

    #[test]
    fn mutated_payloads_are_rejected_or_re_encode_identically(
        position in any::<prop::sample::Index>(),
        value in any::<u8>(),
    ) {
        // A mutation behind a fixed CRC either fails validation or decodes to
        // a table whose image is exactly the mutated one (canonical encoding).
        let mut payload = postcard::to_allocvec(&golden_surrogate()).unwrap();
        let at = position.index(payload.len());
        payload[at] = value;
        let image = frame_payload(TableKind::Surrogate, &payload);
        if let Ok((_, table)) = decode::<SurrogateTable<f32>>(&image) {
            let mut reencoded = vec![0u8; MAX_IMAGE_LEN];
            let len = encode(&meta(0), &table, &mut reencoded).unwrap();
            prop_assert_eq!(&reencoded[..len], &image[..]);
        }
    }

    #[test]
    fn in_place_decoding_agrees_with_decoding(
        position in any::<prop::sample::Index>(),
        value in any::<u8>(),
        mutate in any::<bool>(),
        table in arb_surrogate(),
    ) {
        // The flight core validates a stored surrogate in place: it must
        // accept exactly what `decode` accepts, refuse with the same error,
        // and read the same values.
        let mut payload = postcard::to_allocvec(&table).unwrap();
        if mutate {
            let at = position.index(payload.len());
            payload[at] = value;
        }
        let image = frame_payload(TableKind::Surrogate, &payload);
        let decoded = decode::<SurrogateTable<f32>>(&image);
        let in_place = tables::decode_surrogate_in_place(&image);
        match (&decoded, &in_place) {
            (Ok((header, table)), Ok((in_place_header, parts))) => {
                prop_assert_eq!(header, in_place_header);
                prop_assert_eq!(&parts.inputs, &table.inputs);
                prop_assert_eq!(&parts.outputs, &table.outputs);
                prop_assert_eq!(parts.multi_indices, &table.multi_indices[..]);
                let bytes: Vec<u8> = table.coefficients.iter().flat_map(|c| c.to_le_bytes()).collect();
                prop_assert_eq!(parts.coefficient_bytes, &bytes[..]);
                // Where the coefficients start, from the image's head alone.
                let offset = tables::surrogate_coefficient_offset(
                    &image[..tables::SURROGATE_HEAD_MAX_LEN.min(image.len())],
                ).unwrap();
                prop_assert_eq!(&image[offset..offset + bytes.len()], &bytes[..]);
                let read = tables::read_surrogate_in_place(&image).unwrap().1;
                prop_assert_eq!(read.multi_indices, parts.multi_indices);
            }
            (Err(a), Err(b)) => prop_assert_eq!(a, b),
            _ => prop_assert!(false, "decode {:?} but in place {:?}", decoded.is_ok(), in_place.is_ok()),
        }
    }
}

#[test]
fn the_coefficient_offset_needs_only_the_head_and_a_surrogate() {
    let image = encode_vec(&golden_surrogate(), 0);
    let offset = tables::surrogate_coefficient_offset(&image).unwrap();
    let head = tables::SURROGATE_HEAD_MAX_LEN.min(offset - 1);
    assert_eq!(
        tables::surrogate_coefficient_offset(&image[..head]),
        Some(offset)
    );
    let coefficients = &golden_surrogate().coefficients;
    assert_eq!(image[offset..offset + 4], coefficients[0].to_le_bytes());
    // Too few bytes, or another kind: no answer.
    assert_eq!(
        tables::surrogate_coefficient_offset(&image[..HEADER_LEN + 3]),
        None
    );
    let limits = encode_vec(&golden_limits(), 0);
    assert_eq!(tables::surrogate_coefficient_offset(&limits), None);
}

#[test]
fn canonical_order_is_total_degree_then_lexicographic_and_strict() {
    use tables::is_canonical;
    // d = 2: (0,0) < (0,1) < (1,0) < (0,2) < (1,1) < (2,0).
    assert!(is_canonical(&[0, 0, 0, 1, 1, 0, 0, 2, 1, 1, 2, 0], 2));
    assert!(is_canonical(&[], 2));
    assert!(is_canonical(&[3, 1], 2));
    // Lexicographic but not graded, a repeat, a descent: not canonical.
    assert!(!is_canonical(&[0, 2, 1, 0], 2));
    assert!(!is_canonical(&[0, 1, 0, 1], 2));
    assert!(!is_canonical(&[1, 0, 0, 1], 2));
    // A canonical table validates in one pass; the same terms with a
    // repeat out of order are still found by the fallback.
    let table = test_support::to_f32(&test_support::random_surrogate(
        &mut test_support::SplitMix64::new(3),
        4,
        2,
        3,
        &[tables::Measure::Uniform],
    ));
    assert!(is_canonical(&table.multi_indices, 4));
    assert_eq!(table.check(), Ok(()));
    let mut repeated = table.clone();
    let (first, last) = (0, repeated.n_terms as usize - 1);
    let copy: Vec<u8> = repeated.multi_indices[4 * first..4 * first + 4].to_vec();
    repeated.multi_indices[4 * last..4 * last + 4].copy_from_slice(&copy);
    assert!(!is_canonical(&repeated.multi_indices, 4));
    assert!(matches!(
        repeated.check(),
        Err(TableError::DuplicateMultiIndex { first: 0, .. })
    ));
}
