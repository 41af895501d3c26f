//! In-the-loop simulators of the flight core.
//!
//! - [`sil`]: software in the loop — `fsw-core` linked natively with its
//!   f32 tables, uploaded through the link frames, deciding on the
//!   navigated states of a Monte Carlo campaign whose truth is the ground
//!   dynamics; the confusion matrix of its decisions against the truth.
//! - [`pil`]: processor in the loop — the same decisions re-taken by the
//!   firmware in QEMU over its UART, compared bit for bit.
//! - [`campaign`]: the campaign runner (parallel, seeded, resumable) and
//!   its files.

pub mod campaign;
pub mod pil;
pub mod sil;
