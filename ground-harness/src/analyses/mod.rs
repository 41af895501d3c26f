//! Analyses: studies that run the NCI engine ([`crate::nci`]) on the
//! dynamics ([`crate::propagation`]), each a function of its configuration
//! (resolution, seeds) returning plain data that the `ground` front-end
//! writes and plots.
//!
//! - [`typical_trajectory`]: the landing trajectory of the NCI studies
//!   (a ballistic arc to the DART crater and its bounces) as a black box
//!   of the uncertain restitution and Dimorphos' gravity;
//! - [`nci_accuracy`]: sparse-grid NCI against least squares on a Latin
//!   hypercube, both against Monte Carlo, along that trajectory;
//! - [`nci_convergence`]: each method's error against the number of runs;
//! - [`gamma_map`]: γ̃ maps of surface motion over touchdown speed × impact
//!   angle, their Monte Carlo checks and the settle boundary they give
//!   ([`settle_boundary`]: its Chebyshev series for the flight table);
//! - [`min_velocity`]: the minimum touchdown speed from the deployment
//!   distance, nominal and over uncertain dynamics, over the surface or
//!   the incoming direction.

pub mod design;
pub mod flight_tables;
pub mod gamma_map;
pub mod min_velocity;
pub mod nci_accuracy;
pub mod nci_convergence;
pub mod settle_boundary;
pub mod typical_trajectory;
