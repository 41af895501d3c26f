//! The on-target checks, shared word for word by the firmware (over
//! semihosting) and the host reference (`hil-sim`'s `firmware-reference`
//! binary): both print the same lines, with every f32 as its bit pattern,
//! so that a textual comparison is a bit-for-bit comparison.

use core::fmt::Write;
use fsw_core::decision::Decision;
use fsw_core::nv::{NvLayout, RamStorage, Storage};
use fsw_core::store::TableStore;
use fsw_core::{DecisionWorkspace, EvaluationPlan};
use tables::DecisionPoint;

/// The golden images of the ICD (`tables/data/golden/`).
pub static SURROGATE: &[u8] = include_bytes!("../../../tables/data/golden/surrogate.bin");
/// The golden limits table.
pub static LIMITS: &[u8] = include_bytes!("../../../tables/data/golden/limits.bin");
/// The golden settle boundary.
pub static SETTLE_BOUNDARY: &[u8] =
    include_bytes!("../../../tables/data/golden/settle_boundary.bin");

/// The benchmark tables (`hil-sim/firmware/tables/`): 3 navigated and 6
/// truncated-Gaussian uncertain inputs, 715 terms.
pub static BENCH_IMAGES: [&[u8]; 5] = [
    include_bytes!("../tables/surrogate_deployment.bin"),
    include_bytes!("../tables/surrogate_braking.bin"),
    include_bytes!("../tables/limits_deployment.bin"),
    include_bytes!("../tables/limits_braking.bin"),
    include_bytes!("../tables/settle_boundary.bin"),
];

/// Page size of the checks' table storage.
pub const NV_PAGE_LEN: usize = 2048;
/// Bytes of the checks' table storage.
pub const NV_LEN: usize = NvLayout::new(NV_PAGE_LEN).total_len();

/// One line of a decision, every f32 as its bits.
fn print_decision(out: &mut dyn Write, decision: &Decision) {
    let _ = writeln!(out, "go {} reasons {:08x}", decision.go, decision.reasons.0);
    if let Some(s) = decision.statistics {
        let [x, y, z] = s.mean_landing_position_m.map(f32::to_bits);
        let _ = writeln!(
            out,
            "statistics {x:08x} {y:08x} {z:08x} {:08x} {:08x} {:08x} {:08x} {:08x}",
            s.miss_distance_m.to_bits(),
            s.mean_touchdown_speed_m_s.to_bits(),
            s.mean_impact_angle_deg.to_bits(),
            s.footprint_3sigma_m.to_bits(),
            s.settle_probability.to_bits()
        );
    }
    if let Some(m) = decision.margins {
        let _ = writeln!(
            out,
            "margins {:08x} {:08x} {:08x} {:08x} {:08x}",
            m.miss_distance_m.to_bits(),
            m.touchdown_speed_m_s.to_bits(),
            m.impact_angle_deg.to_bits(),
            m.footprint_3sigma_m.to_bits(),
            m.settle_probability.to_bits()
        );
    }
}

/// Runs every check with the table storage `nv` (all zero bytes on entry,
/// on a 4-byte boundary, [`NV_LEN`] long), writing one line per result to
/// `out`; returns the number of failed checks.
pub fn run(
    out: &mut dyn Write,
    workspace: &mut DecisionWorkspace,
    plan: &mut EvaluationPlan<f32>,
    nv: &mut [u8],
) -> u32 {
    let mut failures = 0u32;
    let mut store = match TableStore::open(RamStorage::new(nv, NV_PAGE_LEN)) {
        Ok((store, _)) => store,
        Err(error) => {
            let _ = writeln!(out, "nv open FAILED: {error}");
            return 1;
        }
    };
    for (name, image) in [
        ("surrogate", SURROGATE),
        ("limits", LIMITS),
        ("settle_boundary", SETTLE_BOUNDARY),
    ] {
        match store.install(image) {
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
    let refused = store.install(corrupted.get(..len).unwrap_or(&[])).is_err();
    let _ = writeln!(out, "corrupted image refused {refused}");
    failures += u32::from(!refused);
    let active = store.active_surrogate(DecisionPoint::Deployment);
    match active.as_ref().map(|surrogate| surrogate.view()) {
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
    // The golden surrogate's terms are not closed downwards ((0, 2)
    // without (0, 1)): it has no evaluation plan.
    if let Some(Ok(view)) = active.as_ref().map(|surrogate| surrogate.view()) {
        let refused = plan.prepare(&view) == Err(fsw_core::EvalError::NotDownwardClosed);
        let _ = writeln!(out, "golden surrogate has no plan {refused}");
        failures += u32::from(!refused);
    }
    for navigated in [[0.1f32, -0.2], [0.5, 0.5], [f32::NAN, 0.0]] {
        let decision = fsw_core::decide(&store, workspace, DecisionPoint::Deployment, &navigated);
        let _ = write!(
            out,
            "decide {:08x} {:08x}: ",
            navigated[0].to_bits(),
            navigated[1].to_bits(),
        );
        print_decision(out, &decision);
    }
    // The benchmark tables: the conditioned moments and the
    // truncated-Gaussian samples, at navigated states across the box.
    for image in BENCH_IMAGES {
        if let Err(error) = store.install(image) {
            failures += 1;
            let _ = writeln!(out, "load bench table FAILED: {error}");
        }
    }
    for point in [DecisionPoint::Deployment, DecisionPoint::Braking] {
        let Some(inputs) = store
            .active_surrogate(point)
            .map(|surrogate| surrogate.inputs)
        else {
            failures += 1;
            let _ = writeln!(out, "no bench surrogate");
            continue;
        };
        // The planned evaluation of the bench surrogate: the evaluator's
        // bits, at points across the box.
        if let Some(Ok(view)) = store
            .active_surrogate(point)
            .as_ref()
            .map(|surrogate| surrogate.view())
        {
            let prepared = plan.prepare(&view).is_ok();
            let d = view.n_inputs();
            for case in 0..3u32 {
                let mut x = [0.0f32; 12];
                for (k, (value, spec)) in x.iter_mut().zip(view.inputs()).enumerate().take(d) {
                    let fraction = (((case * 3 + k as u32 * 5) % 7) as f32) / 6.0;
                    *value = spec.lo + (spec.hi - spec.lo) * fraction;
                }
                let (mut a, mut b) = ([0.0f32; 8], [0.0f32; 8]);
                let x = x.get(..d).unwrap_or(&[]);
                let same = prepared
                    && view.evaluate(x, &mut a).is_ok()
                    && plan.evaluate(&view, x, &mut b).is_ok()
                    && a.map(f32::to_bits) == b.map(f32::to_bits);
                let _ = writeln!(
                    out,
                    "bench {point:?} planned {case}: {:08x} {:08x} identical {same}",
                    b[0].to_bits(),
                    b[7].to_bits()
                );
                failures += u32::from(!same);
            }
        }
        let mut navigated = [0.0f32; 3];
        for case in 0..4u32 {
            for (k, (value, spec)) in navigated.iter_mut().zip(inputs.iter()).enumerate() {
                let fraction = (((case * 5 + k as u32 * 2) % 9) as f32) / 8.0;
                *value = spec.lo + (spec.hi - spec.lo) * fraction;
            }
            let decision = fsw_core::decide(&store, workspace, point, &navigated);
            let _ = write!(out, "bench {point:?} {case}: ");
            print_decision(out, &decision);
            failures += u32::from(decision.statistics.is_none());
        }
    }
    // The table storage: every table went there on activation; a "reset"
    // opens it again. The storage's bytes (their CRC) and the restored
    // tables are the same on the target and the host.
    let _ = writeln!(
        out,
        "nv contents crc {:08x}",
        tables::crc32(store.storage().contents())
    );
    let store = match TableStore::open(store.into_storage()) {
        Ok((store, report)) => {
            for (key, outcome) in report {
                let _ = writeln!(
                    out,
                    "nv restore {:?} {}: {outcome:?}",
                    key.kind, key.table_id
                );
            }
            store
        }
        Err(error) => {
            let _ = writeln!(out, "nv restore FAILED: {error}");
            return failures + 1;
        }
    };
    // The restored tables decide as before: the centre of the box.
    let mut centre = [0.0f32; 3];
    if let Some(surrogate) = store.active_surrogate(DecisionPoint::Deployment) {
        for (value, spec) in centre.iter_mut().zip(surrogate.inputs.iter()) {
            *value = 0.5 * (spec.lo + spec.hi);
        }
    }
    let decision = fsw_core::decide(&store, workspace, DecisionPoint::Deployment, &centre);
    let _ = write!(out, "after restore: ");
    print_decision(out, &decision);
    failures += u32::from(decision.statistics.is_none());
    let _ = writeln!(out, "checks done: {failures} failures");
    failures
}
