//! Ground segment of the landing toolchain: the physics of the binary
//! asteroid (gravity models, CR3BP dynamics, integration with event location,
//! surface contact), uncertainty propagation and the analyses that produce the
//! flight tables.
//!
//! This crate runs on the ground only (`std`); it never becomes a dependency
//! of a flight crate. Internally it works in dimensionless CR3BP units; every
//! user-facing number is SI.

pub mod analyses;
pub mod contact;
pub mod dynamics;
pub mod gravity;
pub mod integrator;
pub mod monte_carlo;
pub mod nci;
pub mod propagation;
pub mod result_dir;
pub mod results_file;
pub mod rocks;
pub mod scenario;
pub mod shard;
pub mod table_directory;
pub mod uncertainty;
pub mod units;
pub mod uplink;
pub mod valid_range;
pub mod vector;
