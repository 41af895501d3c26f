//! Which error `tables::decode` reports when an image has several faults:
//! one test per row of the README's validation table, each image carrying
//! the row's fault and a later one, and the earlier must win (the rule:
//! framing in header order, then the kind asked for, then the declared
//! dimensions, then the structure, then the values in payload order, each
//! value's finiteness before its range, then the slot, then the canonical
//! encoding).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use tables::capacity::{MAX_IMAGE_LEN, max_image_len};
use tables::{
    Dimension, Field, LimitsTable, SettleBoundaryTable, SurrogateTable, TableError, TableKind,
    decode,
};
use test_support::{
    fix_crc, golden_limits, golden_settle_boundary, golden_surrogate, raw_image, raw_image_of_bytes,
};

fn surrogate_error(image: &[u8]) -> TableError {
    decode::<SurrogateTable<f32>>(image).unwrap_err()
}

/// Offsets of header fields (README, Image).
const KIND: usize = 6;
const RESERVED: usize = 7;
const TABLE_ID: usize = 8;
const VERSION: usize = 4;

fn golden_image() -> Vec<u8> {
    test_support::image(&golden_surrogate(), 0)
}

#[test]
fn the_per_kind_and_overall_image_lengths_are_the_icd_s() {
    assert_eq!(MAX_IMAGE_LEN, 71_197);
    assert_eq!(max_image_len(TableKind::Surrogate), 71_197);
    assert_eq!(max_image_len(TableKind::Limits), 110);
    assert_eq!(max_image_len(TableKind::SettleBoundary), 206);
}

#[test]
fn too_short_comes_first() {
    let image = golden_image();
    assert!(matches!(
        surrogate_error(&image[..63]),
        TableError::TooShort { len: 63 }
    ));
}

#[test]
fn an_image_over_the_largest_length_is_refused_before_its_header_is_read() {
    // 200,000 bytes with a bad magic too: the length wins.
    let image = vec![0x55u8; 200_000];
    assert_eq!(
        surrogate_error(&image),
        TableError::DimensionOverCapacity {
            dimension: Dimension::ImageLength,
            value: 200_000,
            capacity: 71_197
        }
    );
}

#[test]
fn header_fields_in_order_magic_version_kind_reserved_slot() {
    let mut image = golden_image();
    image[0] = b'X';
    image[VERSION] = 9;
    assert_eq!(surrogate_error(&image), TableError::BadMagic);
    let mut image = golden_image();
    image[VERSION] = 9;
    image[KIND] = 9;
    assert!(matches!(
        surrogate_error(&image),
        TableError::UnsupportedVersion { found: 9 }
    ));
    let mut image = golden_image();
    image[KIND] = 9;
    image[RESERVED] = 1;
    assert!(matches!(
        surrogate_error(&image),
        TableError::UnknownKind { found: 9 }
    ));
    let mut image = golden_image();
    image[RESERVED] = 1;
    image[TABLE_ID] = 7;
    assert_eq!(surrogate_error(&image), TableError::ReservedNotZero);
}

#[test]
fn an_id_without_a_slot_is_refused_for_every_kind_before_the_lengths_and_the_crc() {
    for (kind, image) in [
        (TableKind::Surrogate, golden_image()),
        (TableKind::Limits, test_support::image(&golden_limits(), 0)),
        (
            TableKind::SettleBoundary,
            test_support::image(&golden_settle_boundary(), 1),
        ),
    ] {
        let last = tables::slots(kind) as u16 - 1;
        let mut image = image;
        image[TABLE_ID] = (last + 1) as u8;
        // A wrong CRC (not fixed) and a truncated payload too.
        image.truncate(image.len() - 1);
        let error = tables::decode_header(&image).unwrap_err();
        assert_eq!(
            error,
            TableError::NoSlot {
                kind,
                table_id: last + 1,
                last
            },
            "{kind:?}"
        );
    }
}

#[test]
fn length_mismatch_then_the_kind_s_length_then_the_crc() {
    let mut image = golden_image();
    image.push(0);
    assert!(matches!(
        surrogate_error(&image),
        TableError::LengthMismatch { .. }
    ));
    // A limits image longer than any limits table, consistently declared,
    // with a bad CRC: the kind's length wins.
    let payload = vec![0u8; 200];
    let mut image = raw_image_of_bytes(TableKind::Limits, &payload);
    let last = image.len() - 1;
    image[last] ^= 1;
    assert_eq!(
        decode::<LimitsTable>(&image).unwrap_err(),
        TableError::DimensionOverCapacity {
            dimension: Dimension::ImageLength,
            value: 264,
            capacity: 110
        }
    );
    let mut image = golden_image();
    let last = image.len() - 1;
    image[last] ^= 1;
    assert!(matches!(
        surrogate_error(&image),
        TableError::CrcMismatch { .. }
    ));
}

#[test]
fn the_kind_asked_for_comes_before_the_payload() {
    let image = test_support::image(&golden_limits(), 0);
    assert!(matches!(
        surrogate_error(&image),
        TableError::WrongKind {
            expected: TableKind::Surrogate,
            found: TableKind::Limits
        }
    ));
}

#[test]
fn declared_dimensions_come_before_the_values() {
    // A degree over capacity and a NaN coefficient: the degree.
    let mut table = golden_surrogate();
    table.max_degree = 33;
    table.coefficients[0] = f32::NAN;
    let image = raw_image(TableKind::Surrogate, &table);
    assert!(matches!(
        surrogate_error(&image),
        TableError::DimensionOverCapacity {
            dimension: Dimension::Degree,
            ..
        }
    ));
    // Too many inputs declared, over a payload that does not parse.
    let mut payload = postcard::to_allocvec(&golden_surrogate()).unwrap();
    payload[0] = 13;
    payload.truncate(10);
    let image = raw_image_of_bytes(TableKind::Surrogate, &payload);
    assert!(matches!(
        surrogate_error(&image),
        TableError::DimensionOverCapacity {
            dimension: Dimension::Inputs,
            ..
        }
    ));
    // A sample count over capacity and a NaN target: the count.
    let mut limits = golden_limits();
    limits.sample_count = 5000;
    limits.target_site_m[0] = f32::NAN;
    let image = raw_image(TableKind::Limits, &limits);
    assert!(matches!(
        decode::<LimitsTable>(&image).unwrap_err(),
        TableError::DimensionOverCapacity {
            dimension: Dimension::Samples,
            ..
        }
    ));
    // A settle boundary without coefficients and with lo ≥ hi: the count.
    let mut boundary = golden_settle_boundary();
    boundary.coefficients_m_s.clear();
    boundary.impact_angle_lo_deg = 50.0;
    boundary.impact_angle_hi_deg = 10.0;
    let mut image = raw_image(TableKind::SettleBoundary, &boundary);
    image[TABLE_ID] = 1;
    fix_crc(&mut image);
    assert_eq!(
        decode::<SettleBoundaryTable>(&image).unwrap_err(),
        TableError::DimensionZero {
            dimension: Dimension::SettleCoefficients
        }
    );
}

#[test]
fn a_name_over_its_capacity_does_not_parse() {
    // The first input's name "dv" (length byte 2) made 17 bytes long.
    let payload = postcard::to_allocvec(&golden_surrogate()).unwrap();
    let at = payload
        .windows(3)
        .position(|w| w == [2, b'd', b'v'])
        .unwrap();
    let mut patched = payload[..at].to_vec();
    patched.push(17);
    patched.extend_from_slice(b"a_seventeen_bytes");
    patched.extend_from_slice(&payload[at + 3..]);
    let image = raw_image_of_bytes(TableKind::Surrogate, &patched);
    assert_eq!(surrogate_error(&image), TableError::PayloadMalformed);
}

#[test]
fn inconsistent_dimensions_come_before_the_values() {
    let mut table = golden_surrogate();
    table.n_terms = 3;
    table.coefficients[0] = f32::NAN;
    let image = raw_image(TableKind::Surrogate, &table);
    assert!(matches!(
        surrogate_error(&image),
        TableError::InconsistentDimensions { .. }
    ));
}

#[test]
fn within_a_value_finiteness_comes_before_order_and_range() {
    let mut table = golden_surrogate();
    table.inputs[0].lo = f32::NAN;
    table.inputs[0].hi = -5.0;
    let image = raw_image(TableKind::Surrogate, &table);
    assert_eq!(
        surrogate_error(&image),
        TableError::NonFinite {
            field: Field::InputLower(0)
        }
    );
    // The boxes (field 5) before the output bounds (field 6).
    let mut table = golden_surrogate();
    table.inputs[1].lo = 2.0;
    table.outputs[0].error_bound = -1.0;
    let image = raw_image(TableKind::Surrogate, &table);
    assert_eq!(surrogate_error(&image), TableError::EmptyBox { input: 1 });
}

#[test]
fn the_multi_indices_come_before_the_coefficients() {
    let mut table = golden_surrogate();
    table.multi_indices[1] = 9;
    table.coefficients[0] = f32::NAN;
    let image = raw_image(TableKind::Surrogate, &table);
    assert_eq!(
        surrogate_error(&image),
        TableError::IndexBeyondDegree { term: 0, input: 1 }
    );
    let mut table = golden_surrogate();
    let (first, second) = (table.multi_indices[0], table.multi_indices[1]);
    table.multi_indices[2] = first;
    table.multi_indices[3] = second;
    table.coefficients[0] = f32::NAN;
    let image = raw_image(TableKind::Surrogate, &table);
    assert_eq!(
        surrogate_error(&image),
        TableError::DuplicateMultiIndex {
            first: 0,
            second: 1
        }
    );
    let mut table = golden_surrogate();
    table.coefficients[3] = f32::INFINITY;
    let image = raw_image(TableKind::Surrogate, &table);
    assert_eq!(
        surrogate_error(&image),
        TableError::NonFinite {
            field: Field::Coefficient { term: 1, output: 1 }
        }
    );
}

#[test]
fn an_empty_angle_interval_names_its_upper_end_and_the_slot_comes_after_the_values() {
    let mut boundary = golden_settle_boundary();
    boundary.impact_angle_lo_deg = 40.0;
    boundary.impact_angle_hi_deg = 40.0;
    let mut image = raw_image(TableKind::SettleBoundary, &boundary);
    image[TABLE_ID] = 2; // also the wrong slot for nominal rocks
    fix_crc(&mut image);
    assert_eq!(
        decode::<SettleBoundaryTable>(&image).unwrap_err(),
        TableError::OutOfRange {
            field: Field::ImpactAngleUpper
        }
    );
    let mut image = raw_image(TableKind::SettleBoundary, &golden_settle_boundary());
    image[TABLE_ID] = 2;
    fix_crc(&mut image);
    assert_eq!(
        decode::<SettleBoundaryTable>(&image).unwrap_err(),
        TableError::SlotMismatch {
            table_id: 2,
            expected: 1
        }
    );
}

#[test]
fn the_canonical_encoding_is_checked_last() {
    // A trailing byte after a valid payload.
    let mut payload = postcard::to_allocvec(&golden_limits()).unwrap();
    payload.push(0);
    let image = raw_image_of_bytes(TableKind::Limits, &payload);
    assert_eq!(
        decode::<LimitsTable>(&image).unwrap_err(),
        TableError::NonCanonicalPayload
    );
}
