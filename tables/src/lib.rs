//! The flight-table interface control document (ICD) between the ground
//! segment and the flight core.
//!
//! A table image is a fixed little-endian header, a [postcard] payload and a
//! CRC-32 over both (see `tables/README.md` for the byte layout). Three kinds
//! of table exist: [`SurrogateTable`] (a multivariate Chebyshev surrogate),
//! [`LimitsTable`] (the go/no-go thresholds) and [`SettleBoundaryTable`] (the
//! edge of the settling region as a 1-D Chebyshev series).
//!
//! [`decode`] validates *everything* before a table can be used and reports
//! each failure as its own [`TableError`] variant; [`encode`] writes an image
//! into a caller's buffer. This crate is `no_std`, never allocates and never
//! panics from its public API: every capacity is a compile-time constant in
//! [`capacity`].
//!
//! Encode a table into an image and decode it back (every value is
//! validated both ways):
//!
//! ```
//! use tables::{LimitsTable, TableMeta, decode, encode};
//!
//! let limits = LimitsTable {
//!     surrogate_id: 0,       // the deployment surrogate
//!     settle_boundary_id: 1, // the nominal-rocks boundary
//!     landing_position_outputs: [0, 1, 2],
//!     touchdown_speed_output: 3,
//!     impact_angle_output: 4,
//!     target_site_m: [0.0, 87.0, 0.0],
//!     max_miss_distance_m: 100.0,
//!     max_mean_touchdown_speed_m_s: 0.10,
//!     max_mean_impact_angle_deg: 25.0,
//!     max_footprint_3sigma_m: 150.0,
//!     min_settle_probability: 0.9,
//!     sample_count: 256,
//! };
//! let meta = TableMeta {
//!     table_id: 0,
//!     table_version: 3,
//!     creation_time_s: 1_790_000_000,
//!     provenance_digest: [0; 32],
//! };
//! let mut image = [0u8; 256];
//! let len = encode(&meta, &limits, &mut image)?;
//! let (header, decoded) = decode::<LimitsTable>(&image[..len])?;
//! assert_eq!((header.meta, decoded), (meta, limits));
//! // One flipped bit and the image is refused, saying why.
//! image[70] ^= 1;
//! let error = decode::<LimitsTable>(&image[..len]).unwrap_err();
//! assert!(error.to_string().starts_with("CRC mismatch"));
//! # Ok::<(), tables::TableError>(())
//! ```

#![no_std]

pub mod capacity;
mod crc32;
mod error;
mod header;
mod ids;
mod image;
mod limits;
mod reader;
mod settle;
mod sink;
mod surrogate;

pub use crate::crc32::crc32;

/// Copy `src` into the start of `dst`, as many bytes as both have. Unlike
/// `copy_from_slice` it has no length-mismatch panic path, so that no panic
/// is reachable from the flight code even where the compiler cannot prove
/// two lengths equal.
pub fn copy_bytes(dst: &mut [u8], src: &[u8]) {
    dst.iter_mut().zip(src).for_each(|(d, s)| *d = *s);
}
pub use crate::error::{Dimension, Field, TableError};
pub use crate::header::{
    FORMAT_VERSION, HEADER_LEN, MAGIC, TRAILER_LEN, TableHeader, TableKind, TableMeta,
};
pub use crate::ids::{DecisionPoint, slots};
pub use crate::image::{
    TablePayload, decode, decode_header, decode_into, encode, encode_window, encoded_len,
    read_header,
};
pub use crate::limits::LimitsTable;
pub use crate::settle::{SettleBoundaryTable, SurfaceModel};
pub use crate::surrogate::{
    InputRole, InputSpec, Measure, Name, OutputSpec, SURROGATE_HEAD_MAX_LEN, SurrogateParts,
    SurrogateTable, TableScalar, Unit, decode_surrogate_in_place, is_canonical,
    read_surrogate_in_place, surrogate_coefficient_offset,
};
