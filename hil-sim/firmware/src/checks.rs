//! The on-target checks, shared word for word by the firmware (over
//! semihosting) and the host reference (`hil-sim`'s `firmware-reference`
//! binary): both print the same lines, with every f32 as its bit pattern,
//! so that a textual comparison is a bit-for-bit comparison.

use core::fmt::Write;
use fsw_core::store::TableStore;
use fsw_core::surrogate::SurrogateView;
use tables::DecisionPoint;

/// The golden images of the ICD (`tables/data/golden/`).
pub static SURROGATE: &[u8] = include_bytes!("../../../tables/data/golden/surrogate.bin");
/// The golden limits table.
pub static LIMITS: &[u8] = include_bytes!("../../../tables/data/golden/limits.bin");
/// The golden settle boundary.
pub static SETTLE_BOUNDARY: &[u8] =
    include_bytes!("../../../tables/data/golden/settle_boundary.bin");

/// Runs every check on `store` (empty on entry), writing one line per
/// result to `out`; returns the number of failed checks.
pub fn run(out: &mut dyn Write, store: &mut TableStore) -> u32 {
    let mut failures = 0u32;
    for (name, image) in [
        ("surrogate", SURROGATE),
        ("limits", LIMITS),
        ("settle_boundary", SETTLE_BOUNDARY),
    ] {
        match store.load_active(image) {
            Ok(header) => {
                let _ = writeln!(
                    out,
                    "load {name} ok: id {} {} bytes",
                    header.meta.table_id,
                    image.len()
                );
            }
            Err(error) => {
                failures += 1;
                let _ = writeln!(out, "load {name} FAILED: {error}");
            }
        }
    }
    // A corrupted image is refused and the active table stays.
    let mut corrupted = [0u8; 512];
    let len = SURROGATE.len().min(corrupted.len());
    if let (Some(target), Some(source)) = (corrupted.get_mut(..len), SURROGATE.get(..len)) {
        target.copy_from_slice(source);
    }
    if let Some(byte) = corrupted.get_mut(len / 2) {
        *byte ^= 0x20;
    }
    let refused = store
        .load_active(corrupted.get(..len).unwrap_or(&[]))
        .is_err();
    let _ = writeln!(out, "corrupted image refused {refused}");
    failures += u32::from(!refused);
    match store
        .active_surrogate(DecisionPoint::Deployment)
        .map(|installed| SurrogateView::of_table(&installed.table))
    {
        Some(Ok(view)) => {
            let d = view.n_inputs();
            let m = view.n_outputs();
            let mut x = [0.0f32; 12];
            let mut y = [0.0f32; 8];
            for point in 0..6u32 {
                for (k, (value, spec)) in x.iter_mut().zip(view.inputs()).enumerate().take(d) {
                    // Fixed fractions of each box, corners included.
                    let fraction = (((point * 7 + k as u32 * 3) % 11) as f32) / 10.0;
                    *value = spec.lo + (spec.hi - spec.lo) * fraction;
                }
                match view.evaluate(x.get(..d).unwrap_or(&[]), y.get_mut(..m).unwrap_or(&mut [])) {
                    Ok(()) => {
                        for (o, value) in y.iter().take(m).enumerate() {
                            let _ = writeln!(out, "evaluate {point} {o} {:08x}", value.to_bits());
                        }
                    }
                    Err(_) => {
                        failures += 1;
                        let _ = writeln!(out, "evaluate {point} FAILED");
                    }
                }
            }
        }
        _ => {
            failures += 1;
            let _ = writeln!(out, "no usable active surrogate");
        }
    }
    for navigated in [[0.1f32, -0.2], [0.5, 0.5], [f32::NAN, 0.0]] {
        let decision = fsw_core::decide(store, DecisionPoint::Deployment, &navigated);
        let _ = writeln!(
            out,
            "decide {:08x} {:08x}: go {} reasons {:08x}",
            navigated[0].to_bits(),
            navigated[1].to_bits(),
            decision.go,
            decision.reasons.0
        );
        if let Some(s) = decision.statistics {
            let _ = writeln!(
                out,
                "statistics {:08x} {:08x} {:08x} {:08x} {:08x}",
                s.miss_distance_m.to_bits(),
                s.mean_touchdown_speed_m_s.to_bits(),
                s.mean_impact_angle_deg.to_bits(),
                s.footprint_3sigma_m.to_bits(),
                s.settle_probability.to_bits()
            );
        }
    }
    let _ = writeln!(out, "checks done: {failures} failures");
    failures
}
