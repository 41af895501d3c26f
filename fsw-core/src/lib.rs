//! The flight core: evaluates precomputed multivariate Chebyshev surrogates,
//! computes their moments, takes the go/no-go landing decisions, and accepts
//! table uploads safely.
//!
//! It is `no_std`, never allocates, keeps every buffer at a capacity fixed
//! at compile time, and never panics from its public API (no `unwrap`,
//! unchecked indexing or panicking arithmetic): every failure is a typed
//! error value. Arithmetic is generic over [`Real`] (`f32` on board, `f64`
//! on the ground); [`SurrogateView::evaluate`] is the one surrogate
//! evaluator of the whole project.
//!
//! - [`surrogate`]: the evaluator; [`chebyshev`]: 1-D recurrences.
//! - [`conditioned`]: a decision's surrogate conditioned on the navigated
//!   state, its moments (a sum of squares) and samples.
//! - [`moments`], [`measure`]: closed-form mean/covariance and conditioning.
//! - [`math`]: the decision's transcendental functions (`libm`, or
//!   `micromath` with the feature `fast-math`) and the error they add.
//! - [`sobol`]: the quasi-Monte Carlo sequence.
//! - [`decision`]: the go/no-go predicates.
//! - [`store`]: active/staging table slots and the uplink state machine.
//! - [`link`]: command/telemetry frames (postcard + CRC-32 + COBS).
//! - [`nv`]: the tables in non-volatile memory, safe against a power loss
//!   at any write.

#![no_std]

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(test)]
extern crate std;

pub mod chebyshev;
pub mod conditioned;
pub mod decision;
#[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
mod kernel;
pub mod link;
pub mod math;
pub mod measure;
pub mod moments;
pub mod nv;
pub mod real;
pub mod sobol;
pub mod store;
pub mod surrogate;

pub use conditioned::DecisionWorkspace;
pub use decision::{Decision, DecisionPoint, Reasons, decide, decide_with_tables};
pub use real::Real;
pub use store::{TableKey, TableStore, UplinkError, UplinkState};

/// A store over storage in host memory (feature `alloc`): the ground's and
/// the simulators' flight core.
#[cfg(feature = "alloc")]
pub type HostStore = TableStore<nv::RamStorage<nv::HostMemory>>;

/// An empty [`HostStore`]: a new part (every byte erased) with the
/// reference page size.
#[cfg(feature = "alloc")]
pub fn host_store() -> HostStore {
    let layout = nv::NvLayout::new(nv::REFERENCE_PAGE_LEN);
    let storage = nv::RamStorage::new(
        nv::HostMemory::erased(layout.total_len()),
        layout.page_len(),
    );
    // Word-aligned memory of the layout's own size, every byte erased:
    // the layout fits and there is nothing to restore.
    TableStore::without_tables(storage, layout)
}
pub use surrogate::{EvalError, EvaluationPlan, SurrogateView};
