//! Figures shared by the commands.

use crate::plots::EllipseOutline;
use ground_harness::propagation::Propagator;

/// Outlines of both bodies at time `t` (dimensionless), in metres, in the
/// synodic frame with the origin at the barycentre (`dimorphos_centred =
/// false`) or at Dimorphos' centre (`true`).
pub fn body_outlines(
    propagator: &Propagator,
    t: f64,
    dimorphos_centred: bool,
) -> Vec<EllipseOutline> {
    let units = propagator.units();
    let dynamics = propagator.dynamics();
    let origin = if dimorphos_centred {
        dynamics.secondary_position()
    } else {
        [0.0; 3]
    };
    let centre =
        |p: [f64; 3]| units.position_to_m([p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]]);
    let axes = |a: [f64; 3]| a.map(|v| units.length_to_m(v));
    vec![
        EllipseOutline::body(
            "Didymos",
            centre(dynamics.primary_position()),
            axes(propagator.didymos_surface().semi_axes()),
            dynamics.primary_spin().phase_rad(t),
        ),
        EllipseOutline::body(
            "Dimorphos",
            centre(dynamics.secondary_position()),
            axes(propagator.dimorphos().surface().semi_axes()),
            0.0,
        ),
    ]
}

/// A synodic position (dimensionless) in metres from the chosen origin.
pub fn position_m(propagator: &Propagator, r: [f64; 3], dimorphos_centred: bool) -> [f64; 3] {
    let origin = if dimorphos_centred {
        propagator.dynamics().secondary_position()
    } else {
        [0.0; 3]
    };
    propagator
        .units()
        .position_to_m([r[0] - origin[0], r[1] - origin[1], r[2] - origin[2]])
}
