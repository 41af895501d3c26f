//! End-to-end tests of the integrator against closed-form solutions.

#![allow(
    clippy::unwrap_used,
    reason = "in a test a failed unwrap is a test failure with its message"
)]

mod convergence;
mod events;
mod reference;
mod work_precision;
