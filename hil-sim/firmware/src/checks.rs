//! The on-target checks, shared word for word by the firmware and the host
//! reference (`hil-sim`'s `firmware-reference` binary), in named sections:
//! each prints its results as lines, every f32 as its bit pattern, so that
//! a textual comparison is a bit-for-bit comparison. The firmware runs them
//! twice: as the `fsw-firmware` image, printing every line (compared with
//! the host's by `scripts/firmware-check.sh`), and as the defmt-test suite
//! `tests/on_target.rs`, one test per section, each comparing the CRC-32
//! of its lines with the host's (`tests/expected.txt`, written by
//! `firmware-reference --expected`).

// Shared by three programs (the image, the test suite, the host
// reference), each using a part.
#![allow(dead_code)]

use core::fmt::Write;
use fsw_core::decision::Decision;
use fsw_core::nv::{NvLayout, RamStorage, SimulatedFlash, Storage};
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

/// Bytes of the power-cut section's scratch memory: two storages and an
/// image.
pub const SCRATCH_LEN: usize = 2 * NV_LEN + 32 * 1024;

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

/// The store of the checks: over RAM standing in for flash.
pub type Store<'a> = TableStore<RamStorage<&'a mut [u8]>>;

/// What the sections share: the store (taken and given back by a reset),
/// the decision workspace, an evaluation plan, and scratch memory for the
/// power-cut section ([`SCRATCH_LEN`] bytes).
pub struct State<'a> {
    /// The store; `None` only if a reset failed.
    pub store: Option<Store<'a>>,
    /// The decisions' working memory.
    pub workspace: &'a mut DecisionWorkspace,
    /// An evaluation plan.
    pub plan: &'a mut EvaluationPlan<f32>,
    /// Scratch memory.
    pub scratch: &'a mut [u8],
}

impl<'a> State<'a> {
    /// The state over the table storage `nv` (all zero bytes, on a 4-byte
    /// boundary, [`NV_LEN`] long); `None` if the storage does not open.
    pub fn new(
        nv: &'a mut [u8],
        workspace: &'a mut DecisionWorkspace,
        plan: &'a mut EvaluationPlan<f32>,
        scratch: &'a mut [u8],
    ) -> Option<State<'a>> {
        let (store, _) = TableStore::open(RamStorage::new(nv, NV_PAGE_LEN)).ok()?;
        Some(State {
            store: Some(store),
            workspace,
            plan,
            scratch,
        })
    }
}

/// The fingerprint of a section's lines: their CRC-32 and their count.
pub struct Fingerprint {
    digest: crc::Digest<'static, u32>,
    /// Lines written.
    pub lines: u32,
}

/// CRC-32/ISO-HDLC, as the tables'.
const FINGERPRINT_CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

impl Default for Fingerprint {
    fn default() -> Self {
        Fingerprint {
            digest: FINGERPRINT_CRC.digest(),
            lines: 0,
        }
    }
}

impl Fingerprint {
    /// The CRC-32 of everything written.
    pub fn crc(&self) -> u32 {
        self.digest.clone().finalize()
    }
}

impl Write for Fingerprint {
    fn write_str(&mut self, text: &str) -> core::fmt::Result {
        self.digest.update(text.as_bytes());
        self.lines += u32::try_from(text.matches('\n').count()).unwrap_or(0);
        Ok(())
    }
}

/// Run section `name` into a fingerprint: (fingerprint, failed checks), or
/// `None` for an unknown name.
pub fn fingerprint(name: &str, state: &mut State<'_>) -> Option<(Fingerprint, u32)> {
    let (_, section) = SECTIONS.iter().find(|(n, _)| *n == name)?;
    let mut print = Fingerprint::default();
    let failures = section(&mut print, state);
    Some((print, failures))
}

/// The host's fingerprint of section `name` in `expected` (lines
/// `name crc lines`, the CRC in hex): what `firmware-reference
/// --expected` writes.
pub fn expected_fingerprint(expected: &str, name: &str) -> Option<(u32, u32)> {
    let line = expected
        .lines()
        .find(|line| line.split_whitespace().next() == Some(name))?;
    let mut fields = line.split_whitespace().skip(1);
    let crc = u32::from_str_radix(fields.next()?, 16).ok()?;
    let lines = fields.next()?.parse().ok()?;
    Some((crc, lines))
}

/// A section: writes its lines to `out`, returns its failed checks.
pub type Section = fn(&mut dyn Write, &mut State<'_>) -> u32;

/// Every section, in the order they run (each builds on the store the
/// previous ones left).
pub const SECTIONS: [(&str, Section); 7] = [
    ("tables", tables_section),
    ("evaluator", evaluator_section),
    ("plans", plans_section),
    ("decisions", decisions_section),
    ("bench", bench_section),
    ("storage", storage_section),
    ("power_cut", power_cut_section),
];

/// Runs every section, writing a heading and the lines of each to `out`;
/// returns the number of failed checks.
pub fn run(out: &mut dyn Write, state: &mut State<'_>) -> u32 {
    let mut failures = 0u32;
    for (name, section) in SECTIONS {
        let _ = writeln!(out, "== {name}");
        failures += section(out, state);
    }
    let _ = writeln!(out, "checks done: {failures} failures");
    failures
}

/// The store of `state`, or a failed check.
macro_rules! store_of {
    ($out:expr, $state:expr) => {
        match $state.store.as_mut() {
            Some(store) => store,
            None => {
                let _ = writeln!($out, "no store");
                return 1;
            }
        }
    };
}

/// The golden images installed (uploaded into the storage, validated in
/// place, activated); a corrupted one refused.
fn tables_section(out: &mut dyn Write, state: &mut State<'_>) -> u32 {
    let store = store_of!(out, state);
    let mut failures = 0u32;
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
    let refusal = store.install(corrupted.get(..len).unwrap_or(&[]));
    let _ = writeln!(out, "corrupted image: {refusal:?}");
    failures += u32::from(refusal.is_ok());
    failures
}

/// The golden surrogate evaluated at fixed fractions of its box; it has no
/// evaluation plan (its terms are not closed downwards).
fn evaluator_section(out: &mut dyn Write, state: &mut State<'_>) -> u32 {
    let plan = &mut *state.plan;
    let store = store_of!(out, state);
    let mut failures = 0u32;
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
    failures
}

/// Total-degree surrogates of 2 to 4 inputs and 8 outputs (6 to 35 terms:
/// odd and even counts) built on board: the planned evaluation is the
/// evaluator's bits at points across the box.
fn plans_section(out: &mut dyn Write, state: &mut State<'_>) -> u32 {
    let mut failures = 0u32;
    for (d, degree) in [(2usize, 2u8), (2, 3), (3, 3), (4, 3), (3, 4)] {
        let Some((table, count)) = total_degree_table(d, degree) else {
            return failures + 1;
        };
        let Ok(view) = fsw_core::SurrogateView::of_table(&table) else {
            return failures + 1;
        };
        let prepared = state.plan.prepare(&view);
        let mut identical = prepared.is_ok();
        let mut last = 0u32;
        for case in 0..4u32 {
            let x: [f32; 4] = core::array::from_fn(|k| {
                let fraction = (((case * 5 + k as u32 * 3) % 7) as f32) / 6.0;
                -1.0 - k as f32 + (3.0 + 2.0 * k as f32) * fraction
            });
            let x = x.get(..d).unwrap_or(&[]);
            let (mut a, mut b) = ([0.0f32; 8], [0.0f32; 8]);
            identical &= view.evaluate(x, &mut a).is_ok()
                && state.plan.evaluate(&view, x, &mut b).is_ok()
                && a.map(f32::to_bits) == b.map(f32::to_bits);
            last = b[3].to_bits();
        }
        let _ = writeln!(
            out,
            "plan of {d} inputs, degree {degree}, {count} terms: {:?}, identical {identical}, {last:08x}",
            prepared.map(|()| "prepared")
        );
        failures += u32::from(!identical);
    }
    failures
}

/// A surrogate of `d` ≤ 4 uniform inputs (input k on [−1 − k, 2 + k]) and
/// 8 outputs over every multi-index of total degree ≤ `degree`, in
/// canonical order, with fixed coefficients; and its term count.
fn total_degree_table(d: usize, degree: u8) -> Option<(tables::SurrogateTable<f32>, u32)> {
    let spec = |k: usize| {
        tables::InputSpec::new(
            "x",
            "m",
            -1.0 - k as f32,
            2.0 + k as f32,
            tables::Measure::Uniform,
            tables::InputRole::Uncertain,
        )
        .ok()
    };
    let inputs = [spec(0)?, spec(1)?, spec(2)?, spec(3)?];
    let output = tables::OutputSpec::new("y", "m", 0.0f32).ok()?;
    let outputs: [tables::OutputSpec<f32>; 8] = core::array::from_fn(|_| output.clone());
    let mut table = tables::SurrogateTable::new(inputs.get(..d)?, &outputs, degree).ok()?;
    let base = u32::from(degree) + 1;
    let mut count = 0u32;
    for total in 0..=u32::from(degree) {
        for code in 0..base.pow(d as u32) {
            let mut index = [0u8; 4];
            let mut rest = code;
            for entry in index.iter_mut().take(d).rev() {
                *entry = (rest % base) as u8;
                rest /= base;
            }
            if index.iter().map(|&n| u32::from(n)).sum::<u32>() != total {
                continue;
            }
            let coefficients: [f32; 8] = core::array::from_fn(|o| {
                (((count * 7 + o as u32 * 3) % 13) as f32 - 6.0) / (1.0 + total as f32)
            });
            count += 1;
            table.push_term(index.get(..d)?, &coefficients).ok()?;
        }
    }
    Some((table, count))
}

/// Decisions with the golden tables (a NaN among them).
fn decisions_section(out: &mut dyn Write, state: &mut State<'_>) -> u32 {
    let workspace = &mut *state.workspace;
    let store = store_of!(out, state);
    for navigated in [[0.1f32, -0.2], [0.5, 0.5], [f32::NAN, 0.0]] {
        let decision = fsw_core::decide(store, workspace, DecisionPoint::Deployment, &navigated);
        let _ = write!(
            out,
            "decide {:08x} {:08x}: ",
            navigated[0].to_bits(),
            navigated[1].to_bits(),
        );
        print_decision(out, &decision);
    }
    0
}

/// The benchmark tables: the planned evaluation, the conditioned moments
/// and the truncated-Gaussian samples, at navigated states across the box.
fn bench_section(out: &mut dyn Write, state: &mut State<'_>) -> u32 {
    let (workspace, plan) = (&mut *state.workspace, &mut *state.plan);
    let store = store_of!(out, state);
    let mut failures = 0u32;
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
            let decision = fsw_core::decide(store, workspace, point, &navigated);
            let _ = write!(out, "bench {point:?} {case}: ");
            print_decision(out, &decision);
            failures += u32::from(decision.statistics.is_none());
        }
    }
    failures
}

/// A reset: the storage opened again (its bytes and what it restores), and
/// the restored tables decide as before.
fn storage_section(out: &mut dyn Write, state: &mut State<'_>) -> u32 {
    let Some(store) = state.store.take() else {
        let _ = writeln!(out, "no store");
        return 1;
    };
    let mut failures = 0u32;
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
            return 1;
        }
    };
    // The restored tables decide as before: the centre of the box.
    let mut centre = [0.0f32; 3];
    if let Some(surrogate) = store.active_surrogate(DecisionPoint::Deployment) {
        for (value, spec) in centre.iter_mut().zip(surrogate.inputs.iter()) {
            *value = 0.5 * (spec.lo + spec.hi);
        }
    }
    let decision = fsw_core::decide(&store, state.workspace, DecisionPoint::Deployment, &centre);
    let _ = write!(out, "after restore: ");
    print_decision(out, &decision);
    failures += u32::from(decision.statistics.is_none());
    state.store = Some(store);
    failures
}

/// A power loss at every write of an upload (the erases of the staging
/// bank, every chunk, the record header) over flash holding the benchmark
/// tables: after each, the store and a reset still have the table active
/// before. The flash's bytes are rebuilt from the store's storage for each
/// cut.
fn power_cut_section(out: &mut dyn Write, state: &mut State<'_>) -> u32 {
    let Some(store) = state.store.as_ref() else {
        let _ = writeln!(out, "no store");
        return 1;
    };
    let (baseline, rest) = state.scratch.split_at_mut(NV_LEN);
    let (flash_bytes, rest) = rest.split_at_mut(NV_LEN.min(rest.len()));
    let Some(replacement) = rest.get_mut(..BENCH_IMAGES[0].len()) else {
        let _ = writeln!(out, "scratch too small");
        return 1;
    };
    tables::copy_bytes(baseline, store.storage().contents());
    let key = fsw_core::TableKey {
        kind: tables::TableKind::Surrogate,
        table_id: DecisionPoint::Deployment.id(),
    };
    let old = store.active_meta(key);
    // The replacement: the deployment surrogate with the next version (its
    // CRC made again), 117 chunks.
    tables::copy_bytes(replacement, BENCH_IMAGES[0]);
    let Ok(mut header) = tables::read_header(replacement) else {
        let _ = writeln!(out, "the bench image has no header");
        return 1;
    };
    header.meta.table_version = header.meta.table_version.wrapping_add(1);
    if let Some(target) = replacement.get_mut(..tables::HEADER_LEN) {
        tables::copy_bytes(target, &header.to_bytes());
    }
    let covered = replacement.len() - tables::TRAILER_LEN;
    let crc = tables::crc32(replacement.get(..covered).unwrap_or(&[])).to_le_bytes();
    if let Some(target) = replacement.get_mut(covered..) {
        tables::copy_bytes(target, &crc);
    }
    let replacement: &[u8] = replacement;
    let mut failures = 0u32;
    let mut cut = 0u32;
    loop {
        tables::copy_bytes(flash_bytes, baseline);
        let flash = SimulatedFlash::new(&mut *flash_bytes, NV_PAGE_LEN, Some(cut));
        let Ok((mut store, _)) = TableStore::open(flash) else {
            let _ = writeln!(out, "cut {cut}: the flash does not open");
            return failures + 1;
        };
        let result = store
            .install(replacement)
            .map(|header| header.meta.table_version);
        let completed = result.is_ok();
        let in_ram = store.active_meta(key);
        let flash = store.into_storage().into_inner();
        let after_reset = TableStore::open(RamStorage::new(&mut *flash, NV_PAGE_LEN))
            .ok()
            .and_then(|(store, _)| store.active_meta(key));
        if completed {
            // No write was cut: every cut before it was checked.
            let _ = writeln!(
                out,
                "power cut at each of {cut} writes: the old table stayed; uncut: {result:?}"
            );
            break;
        }
        if in_ram != old || after_reset != old {
            failures += 1;
            let _ = writeln!(out, "cut {cut}: {result:?}, not the old table");
        }
        cut += 1;
        if cut > 4096 {
            failures += 1;
            break;
        }
    }
    failures
}
