//! The one description of every scenario field: its dotted path, the label
//! `ground scenario show` prints, its unit, its valid range and a one-line
//! meaning. Validation messages ([`super::validation`]) and the rendering
//! ([`super::render`]) read their labels, units and ranges from here, and a
//! test checks that the comment above each key of the default scenario
//! file carries the same one-line meaning, so the four cannot drift apart.
//!
//! Ranges are physical, not just "positive": a finite but absurd value (a
//! period of 1e300 h) is refused here, naming the field, instead of failing
//! later somewhere else.

use crate::valid_range::ValidRange;

/// One scenario field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSpec {
    /// Dotted path in the TOML document (`bodies.dimorphos.extents_m`).
    pub path: &'static str,
    /// Short label for `scenario show` and for messages.
    pub label: &'static str,
    /// Unit of the value (`""` for dimensionless numbers, flags and names).
    pub unit: &'static str,
    /// Valid values of a number (each element of a list of numbers);
    /// `None` for names, switches and text, which the schema checks.
    pub range: Option<ValidRange>,
    /// What the field means, in one line (also the comment above its key in
    /// the default scenario file).
    pub doc: &'static str,
    /// Whether the default scenario file may leave it out (an override, or
    /// a field of a model the default does not use).
    pub optional: bool,
}

impl FieldSpec {
    /// The message for a value outside [`range`](Self::range):
    /// `expected <label> in <range>`.
    pub fn expected(&self) -> String {
        match self.range {
            Some(range) => format!("expected {} in {range}", self.label),
            None => format!("expected {}", self.label),
        }
    }
}

/// Largest extent of a body (m): 100 km.
const MAX_EXTENT_M: f64 = 1e5;
/// Largest Stokes coefficient magnitude (unnormalised; a homogeneous body
/// has |C_nm| well below 1).
const MAX_STOKES: f64 = 1.0;

/// The gravity fields of one body.
macro_rules! gravity_fields {
    ($body:literal, $balmino_optional:literal) => {
        [
            FieldSpec {
                path: concat!("bodies.", $body, ".gravity.model"),
                label: "gravity",
                unit: "",
                range: None,
                doc: "Gravity model: \"point-mass\", \"spherical-harmonics\" or \"ellipsoid\" (exact homogeneous ellipsoid of extents_m, valid down to the surface).",
                optional: false,
            },
            FieldSpec {
                path: concat!("bodies.", $body, ".gravity.coefficients"),
                label: "coefficient source",
                unit: "",
                range: None,
                doc: "Spherical-harmonic coefficients: \"balmino\" (derived from extents_m, Balmino 1994) or \"explicit\" (cosine and sine rows).",
                optional: $balmino_optional,
            },
            FieldSpec {
                path: concat!("bodies.", $body, ".gravity.degree"),
                label: "degree",
                unit: "",
                range: Some(ValidRange::closed(0.0, 16.0, "")),
                doc: "Degree and order of the Balmino series.",
                optional: $balmino_optional,
            },
            FieldSpec {
                path: concat!("bodies.", $body, ".gravity.reference_radius_m"),
                label: "reference radius R",
                unit: "m",
                range: Some(ValidRange::open_closed(0.0, MAX_EXTENT_M, "m")),
                doc: "Reference radius R of explicit coefficients (m); default Balmino's radius of the extents.",
                optional: true,
            },
            FieldSpec {
                path: concat!("bodies.", $body, ".gravity.cosine"),
                label: "coefficient C_nm",
                unit: "",
                range: Some(ValidRange::closed(-MAX_STOKES, MAX_STOKES, "")),
                doc: "Explicit unnormalised C_nm rows [[C00], [C10, C11], [C20, C21, C22], ...], C00 = 1.",
                optional: true,
            },
            FieldSpec {
                path: concat!("bodies.", $body, ".gravity.sine"),
                label: "coefficient S_nm",
                unit: "",
                range: Some(ValidRange::closed(-MAX_STOKES, MAX_STOKES, "")),
                doc: "Explicit unnormalised S_nm rows of the same shape as cosine (default all zero; S_n0 = 0).",
                optional: true,
            },
        ]
    };
}

const DIDYMOS_GRAVITY: [FieldSpec; 6] = gravity_fields!("didymos", false);
// The default scenario gives Dimorphos the exact ellipsoid: its Balmino
// series fields are not in the default file.
const DIMORPHOS_GRAVITY: [FieldSpec; 6] = gravity_fields!("dimorphos", true);

/// Beta shape parameters of a rock model's tilt.
macro_rules! beta_fields {
    ($model:literal, $what:literal) => {
        [
            FieldSpec {
                path: concat!("surface.rock_tilt.", $model, ".alpha"),
                label: "Beta shape α",
                unit: "",
                range: Some(ValidRange::open_closed(0.0, 1000.0, "")),
                doc: concat!("Beta shape parameter alpha of the ", $what, " tilt."),
                optional: false,
            },
            FieldSpec {
                path: concat!("surface.rock_tilt.", $model, ".beta"),
                label: "Beta shape β",
                unit: "",
                range: Some(ValidRange::open_closed(0.0, 1000.0, "")),
                doc: concat!("Beta shape parameter beta of the ", $what, " tilt."),
                optional: false,
            },
        ]
    };
}

const NOMINAL_TILT: [FieldSpec; 2] = beta_fields!("nominal", "nominal rocks'");
const FLAT_TILT: [FieldSpec; 2] = beta_fields!("flat", "flat rocks'");

/// Every field other than the gravity and rock-tilt groups, in file order
/// (a slice: adding a field is adding its entry).
const FIELDS: &[FieldSpec] = &[
    FieldSpec {
        path: "description",
        label: "description",
        unit: "",
        range: None,
        doc: "One-line description of the parameter set (not inherited).",
        optional: false,
    },
    FieldSpec {
        path: "base",
        label: "base",
        unit: "",
        range: None,
        doc: "Scenario this file starts from: an embedded name or a path relative to this file.",
        optional: true,
    },
    FieldSpec {
        path: "system.mass_kg",
        label: "total mass M",
        unit: "kg",
        range: Some(ValidRange::open_closed(0.0, 1e18, "kg")),
        doc: "Total mass of Didymos and Dimorphos (kg); reported beside n²L³, the dynamics do not use it.",
        optional: false,
    },
    FieldSpec {
        path: "system.mass_ratio",
        label: "mass ratio μ = m2/(m1 + m2)",
        unit: "",
        range: Some(ValidRange::open_closed(0.0, 0.5, "")),
        doc: "Mass ratio μ = m_Dimorphos / (m_Didymos + m_Dimorphos).",
        optional: false,
    },
    FieldSpec {
        path: "system.separation_m",
        label: "separation L (length unit)",
        unit: "m",
        range: Some(ValidRange::open_closed(0.0, 1e6, "m")),
        doc: "Distance between the centres of mass (m): the CR3BP length unit L.",
        optional: false,
    },
    FieldSpec {
        path: "system.period_h",
        label: "orbital period P",
        unit: "h",
        range: Some(ValidRange::open_closed(0.0, 1e4, "h")),
        doc: "Period of the circular mutual orbit (h): the CR3BP time unit is P/(2π).",
        optional: false,
    },
    FieldSpec {
        path: "bodies.didymos.extents_m",
        label: "extents (full axes, x × y × z)",
        unit: "m",
        range: Some(ValidRange::open_closed(0.0, MAX_EXTENT_M, "m")),
        doc: "Full axes [2a, 2b, 2c] of Didymos' ellipsoidal shape (m), longest first, along its body x, y, z axes (z the spin axis); also the surface of a crash.",
        optional: false,
    },
    FieldSpec {
        path: "bodies.didymos.rotation_period_h",
        label: "rotation period P_rot",
        unit: "h",
        range: Some(ValidRange::open_closed(0.0, 1e4, "h")),
        doc: "Sidereal rotation period of Didymos (h), prograde about the orbit normal; its body frame turns relative to the synodic frame at 2π/P_rot − n.",
        optional: false,
    },
    FieldSpec {
        path: "bodies.didymos.initial_phase_deg",
        label: "initial phase",
        unit: "deg",
        range: Some(ValidRange::closed(-360.0, 360.0, "deg")),
        doc: "Angle of Didymos' body x axis from the synodic x axis at t = 0 (deg, about +z).",
        optional: false,
    },
    FieldSpec {
        path: "bodies.didymos.spinning",
        label: "rotation",
        unit: "",
        range: None,
        doc: "false freezes Didymos in the synodic frame at initial_phase_deg (the source paper's simplification).",
        optional: false,
    },
    FieldSpec {
        path: "bodies.dimorphos.extents_m",
        label: "extents (full axes, x × y × z)",
        unit: "m",
        range: Some(ValidRange::open_closed(0.0, MAX_EXTENT_M, "m")),
        doc: "Full axes [2a, 2b, 2c] of Dimorphos' ellipsoidal shape (m), longest first, along the synodic x, y, z axes (tidally locked, long axis towards Didymos); also the contact surface.",
        optional: false,
    },
    FieldSpec {
        path: "surface.restitution",
        label: "coefficient of restitution ε",
        unit: "",
        range: Some(ValidRange::closed(0.0, 1.0, "")),
        doc: "Range [lower, upper] of the coefficient of restitution ε: the uncertain interval of the analyses.",
        optional: false,
    },
    FieldSpec {
        path: "surface.restitution_nominal",
        label: "nominal coefficient of restitution",
        unit: "",
        range: Some(ValidRange::closed(0.0, 1.0, "")),
        doc: "Nominal coefficient of restitution, inside surface.restitution.",
        optional: false,
    },
    FieldSpec {
        path: "surface.rocks",
        label: "rocks",
        unit: "",
        range: None,
        doc: "Rocks perturbing the surface normal at each impact: \"off\" (smooth), \"nominal\" (b/a = 0.7, c/a = 0.44) or \"flat\" (b/a = 0.9, c/a = 0.2).",
        optional: false,
    },
    FieldSpec {
        path: "surface.friction_coefficient",
        label: "friction coefficient μ",
        unit: "",
        range: Some(ValidRange::closed(0.0, 2.0, "")),
        doc: "Coulomb friction coefficient μ of a bounce: the tangential speed drops by μ times the normal impulse, to zero at most; 0 keeps it (the literature's bounce law).",
        optional: false,
    },
    FieldSpec {
        path: "surface.settle_speed_mm_s",
        label: "settling speed",
        unit: "mm/s",
        range: Some(ValidRange::open_closed(0.0, 100.0, "mm/s")),
        doc: "A trajectory settles when its post-impact speed relative to the surface falls below this (mm/s).",
        optional: false,
    },
    FieldSpec {
        path: "surface.settle_criterion",
        label: "settling criterion",
        unit: "",
        range: None,
        doc: "Which post-impact speed is compared: \"full-speed\" (normal and tangential) or \"normal-speed\" (the literature's, which lets sliding landers settle).",
        optional: false,
    },
    FieldSpec {
        path: "surface.max_bounces",
        label: "bounce limit",
        unit: "",
        range: Some(ValidRange::closed(1.0, 100_000.0, "")),
        doc: "A trajectory still bouncing at this many impacts ends as still hopping, never as settled.",
        optional: false,
    },
    FieldSpec {
        path: "integrator.rtol",
        label: "relative tolerance rtol",
        unit: "",
        range: Some(ValidRange::closed(1e-14, 0.1, "")),
        doc: "DOP853 relative tolerance of every state component (dimensionless).",
        optional: false,
    },
    FieldSpec {
        path: "integrator.atol",
        label: "absolute tolerance atol",
        unit: "",
        range: Some(ValidRange::open_closed(0.0, 1.0, "")),
        doc: "DOP853 absolute tolerance of every state component (dimensionless: position in L, velocity in L·n).",
        optional: false,
    },
    FieldSpec {
        path: "outcome.escape_radius_m",
        label: "escape radius",
        unit: "m",
        range: Some(ValidRange::open_closed(0.0, 1e8, "m")),
        doc: "A trajectory has escaped beyond this distance from the barycentre (m); must exceed deployment_distance_m.",
        optional: false,
    },
    FieldSpec {
        path: "outcome.final_time_h",
        label: "final time",
        unit: "h",
        range: Some(ValidRange::open_closed(0.0, 1000.0, "h")),
        doc: "Propagation span after the first touchdown or after deployment, depending on the analysis (h).",
        optional: false,
    },
    FieldSpec {
        path: "outcome.deployment_distance_m",
        label: "deployment distance",
        unit: "m",
        range: Some(ValidRange::open_closed(0.0, 1e7, "m")),
        doc: "Distance of the deployment point from the barycentre (m).",
        optional: false,
    },
    FieldSpec {
        path: "navigation.position_3sigma_m",
        label: "navigation position error (3σ per axis)",
        unit: "m",
        range: Some(ValidRange::closed(0.0, 1000.0, "m")),
        doc: "Navigation knowledge error of the position per synodic axis at the decision points, 3σ (m).",
        optional: false,
    },
    FieldSpec {
        path: "navigation.velocity_3sigma_mm_s",
        label: "navigation velocity error (3σ per axis)",
        unit: "mm/s",
        range: Some(ValidRange::closed(0.0, 100.0, "mm/s")),
        doc: "Navigation knowledge error of the velocity per synodic axis at the decision points, 3σ (mm/s).",
        optional: false,
    },
];

/// Every field of a scenario.
pub fn all() -> impl Iterator<Item = &'static FieldSpec> {
    FIELDS
        .iter()
        .chain(&DIDYMOS_GRAVITY)
        .chain(&DIMORPHOS_GRAVITY)
        .chain(&NOMINAL_TILT)
        .chain(&FLAT_TILT)
}

/// The field at `path`. Every path the code asks for is in the table (a
/// test checks it), so a miss is a programming error reported as a field
/// with that path and no range.
pub fn field(path: &str) -> FieldSpec {
    all()
        .find(|f| f.path == path)
        .copied()
        .unwrap_or(FieldSpec {
            path: "",
            label: "a valid value",
            unit: "",
            range: None,
            doc: "",
            optional: false,
        })
}
