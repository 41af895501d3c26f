//! Processor in the loop: the SIL campaign's decisions re-taken by the
//! flight core on the target (the firmware `pil` in QEMU, over its UART)
//! and compared bit for bit.
//!
//! The tables go up with the uplink protocol (`ground_harness::uplink`,
//! each command acknowledged, lost frames resent) and are dumped back and
//! compared; a corrupted upload must be refused with the active tables
//! untouched. Then every decision of the SIL records (each sample's
//! deployment and, when taken, braking decision) is asked of the target
//! with the same navigated state, and its telemetry must equal, bit for
//! bit, both the SIL record (GO, reasons, margins, statistics) and the
//! decision of the flight core linked natively on the same tables (the
//! whole `Decision`, compared by its postcard encoding). Fault decisions
//! (NaN in the navigation, a state outside the box, a wrong input count)
//! are compared the same way and must be NO-GO with their reason.

use std::time::Instant;

use fsw_core::HostStore;
use fsw_core::{Decision, DecisionPoint, DecisionWorkspace, Reasons, decide};
use ground_harness::uplink::{FrameLink, Session, UplinkError, UplinkSettings, key_of};
use serde::Serialize;

use crate::sil::{DecisionRecord, SampleRecord, TableSet};

/// Why a PIL run could not be completed (a mismatch is a result, not an
/// error).
#[derive(Debug, thiserror::Error)]
pub enum PilError {
    /// The link failed.
    #[error("uplink: {0}")]
    Uplink(#[from] UplinkError),
    /// A table image is not one.
    #[error("table {file}: {reason}")]
    Table {
        /// The file.
        file: String,
        /// Why.
        reason: String,
    },
}

/// One decision that differed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mismatch {
    /// What was asked (sample, decision point).
    pub case: String,
    /// Against what: "native" or "sil".
    pub against: String,
    /// The target's decision.
    pub target: String,
    /// The reference.
    pub reference: String,
}

/// The result of a PIL run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PilSummary {
    /// Tables uploaded and verified by dump.
    pub tables_verified: usize,
    /// The corrupted upload was refused and the active table stayed.
    pub corrupted_upload_refused: bool,
    /// Decisions asked of the target.
    pub decisions: usize,
    /// Of which GO.
    pub go: usize,
    /// Decisions bit-identical to the native flight core's.
    pub identical_to_native: usize,
    /// Decisions from SIL records bit-identical to the record.
    pub identical_to_sil: usize,
    /// Decisions that came from SIL records.
    pub from_sil: usize,
    /// Fault decisions NO-GO with their reason.
    pub faults_no_go: usize,
    /// Fault decisions asked.
    pub faults: usize,
    /// Frames sent, retries included.
    pub frames_sent: usize,
    /// Commands sent again.
    pub retries: usize,
    /// Seconds of the upload.
    pub upload_seconds: f64,
    /// Seconds of the decisions.
    pub decision_seconds: f64,
    /// Every difference (empty when the run passes).
    pub mismatches: Vec<Mismatch>,
}

impl PilSummary {
    /// Whether the run passes: every table verified, the corrupted upload
    /// refused, every decision identical, every fault NO-GO.
    pub fn passed(&self) -> bool {
        self.mismatches.is_empty()
            && self.corrupted_upload_refused
            && self.identical_to_native == self.decisions
            && self.identical_to_sil == self.from_sil
            && self.faults_no_go == self.faults
    }

    /// The report in Markdown.
    pub fn markdown(&self) -> String {
        let mut text = String::from("# Processor in the loop\n\n| check | result |\n|---|---|\n");
        let verdict = if self.passed() { "PASS" } else { "FAIL" };
        for (what, value) in [
            ("verdict", verdict.to_string()),
            (
                "tables uploaded and verified by dump",
                self.tables_verified.to_string(),
            ),
            (
                "corrupted upload refused, active table unchanged",
                self.corrupted_upload_refused.to_string(),
            ),
            (
                "decisions bit-identical to the native flight core",
                format!("{} / {}", self.identical_to_native, self.decisions),
            ),
            (
                "decisions bit-identical to the SIL records",
                format!("{} / {}", self.identical_to_sil, self.from_sil),
            ),
            ("of which GO", self.go.to_string()),
            (
                "fault decisions NO-GO with their reason",
                format!("{} / {}", self.faults_no_go, self.faults),
            ),
            (
                "frames sent (commands sent again)",
                format!("{} ({})", self.frames_sent, self.retries),
            ),
            (
                "upload, decisions (s)",
                format!("{:.1}, {:.1}", self.upload_seconds, self.decision_seconds),
            ),
        ] {
            text.push_str(&format!("| {what} | {value} |\n"));
        }
        if self.identical_to_native == self.decisions && self.identical_to_sil < self.from_sil {
            text.push_str(
                "\nThe target agrees with this build's native flight core but not with the SIL \
                 records: they were made by another build of the flight core. Re-run the SIL \
                 campaign with this build.\n",
            );
        }
        if !self.mismatches.is_empty() {
            text.push_str(
                "\n## Mismatches\n\n| case | against | target | reference |\n|---|---|---|---|\n",
            );
            for m in &self.mismatches {
                text.push_str(&format!(
                    "| {} | {} | {} | {} |\n",
                    m.case, m.against, m.target, m.reference
                ));
            }
        }
        text
    }
}

/// The decision as a SIL record would hold it.
fn as_record(navigated: &[f32], decision: &Decision) -> DecisionRecord {
    DecisionRecord::of(navigated, decision)
}

/// Bit patterns of a record's values, for an exact comparison.
fn record_bits(record: &DecisionRecord) -> (bool, u32, Option<[u32; 5]>, Option<[u32; 5]>) {
    (
        record.go,
        record.reasons,
        record.margins.map(|m| m.map(f32::to_bits)),
        record.statistics.map(|s| s.map(f32::to_bits)),
    )
}

fn describe(decision: &Decision) -> String {
    format!(
        "go {} reasons {:#x} margins {:?} statistics {:?}",
        decision.go,
        decision.reasons.0,
        decision.margins.map(|m| {
            [
                m.miss_distance_m,
                m.touchdown_speed_m_s,
                m.impact_angle_deg,
                m.footprint_3sigma_m,
                m.settle_probability,
            ]
            .map(f32::to_bits)
        }),
        decision.statistics.map(|s| {
            [
                s.miss_distance_m,
                s.mean_touchdown_speed_m_s,
                s.mean_impact_angle_deg,
                s.footprint_3sigma_m,
                s.settle_probability,
            ]
            .map(f32::to_bits)
        })
    )
}

/// Run the PIL check over `link` (the target's UART): upload and verify
/// `tables`, refuse a corrupted upload, then re-take the decisions of the
/// first `samples` SIL `records` and the fault decisions, comparing each
/// with `native` (a store holding the same tables) and with the record.
pub fn run<L: FrameLink>(
    link: &mut L,
    settings: UplinkSettings,
    tables: &TableSet,
    native: &HostStore,
    records: &[SampleRecord],
    samples: usize,
    log: &mut dyn FnMut(&str),
) -> Result<PilSummary, PilError> {
    let mut quiet = |_: &str| {};
    let mut session = Session::new(link, settings, &mut quiet);
    let started = Instant::now();
    let mut tables_verified = 0;
    for (file, image) in &tables.images {
        session.upload(image)?;
        session.verify(image)?;
        tables_verified += 1;
        log(&format!("pil: {file} uploaded and verified"));
    }
    // A corrupted image (one bit of the payload flipped after the
    // ground's check) is refused by the flight core; the active table
    // stays.
    let corrupted_upload_refused = match tables.images.first() {
        Some((file, image)) => {
            let key = key_of(image)?;
            let meta = tables::decode_header(image)
                .map_err(|e| PilError::Table {
                    file: file.clone(),
                    reason: e.to_string(),
                })?
                .meta;
            let mut corrupted = image.clone();
            let middle = corrupted.len() / 2;
            if let Some(byte) = corrupted.get_mut(middle) {
                *byte ^= 0x10;
            }
            let refused = matches!(
                session.upload_unchecked(key, &meta, &corrupted),
                Err(UplinkError::Refused { .. })
            );
            refused && session.verify(image).is_ok()
        }
        None => true,
    };
    log(&format!(
        "pil: corrupted upload refused and the active table unchanged: {corrupted_upload_refused}"
    ));
    let upload_seconds = started.elapsed().as_secs_f64();

    let started = Instant::now();
    let mut workspace = Box::new(DecisionWorkspace::new());
    let mut summary = PilSummary {
        tables_verified,
        corrupted_upload_refused,
        decisions: 0,
        go: 0,
        identical_to_native: 0,
        identical_to_sil: 0,
        from_sil: 0,
        faults_no_go: 0,
        faults: 0,
        frames_sent: 0,
        retries: 0,
        upload_seconds,
        decision_seconds: 0.0,
        mismatches: Vec::new(),
    };
    let mut ask = |session: &mut Session<'_, L>,
                   summary: &mut PilSummary,
                   case: String,
                   point: DecisionPoint,
                   navigated: &[f32],
                   sil: Option<&DecisionRecord>|
     -> Result<Decision, PilError> {
        let target = session.decide(point, navigated)?;
        let reference = decide(native, &mut workspace, point, navigated);
        summary.decisions += 1;
        summary.go += usize::from(target.go);
        let bytes = |d: &Decision| postcard::to_allocvec(d).unwrap_or_default();
        if bytes(&target) == bytes(&reference) {
            summary.identical_to_native += 1;
        } else {
            summary.mismatches.push(Mismatch {
                case: case.clone(),
                against: "native".into(),
                target: describe(&target),
                reference: describe(&reference),
            });
        }
        if let Some(record) = sil {
            summary.from_sil += 1;
            if record_bits(&as_record(navigated, &target)) == record_bits(record) {
                summary.identical_to_sil += 1;
            } else {
                summary.mismatches.push(Mismatch {
                    case,
                    against: "sil".into(),
                    target: describe(&target),
                    reference: format!("{:?}", record_bits(record)),
                });
            }
        }
        Ok(target)
    };
    let chosen: Vec<&SampleRecord> = records.iter().take(samples).collect();
    for (n, record) in chosen.iter().enumerate() {
        let label = format!("{:?} sample {}", record.surface, record.index);
        ask(
            &mut session,
            &mut summary,
            format!("{label} deployment"),
            DecisionPoint::Deployment,
            &record.deployment.navigated,
            Some(&record.deployment),
        )?;
        if let Some(braking) = &record.braking {
            ask(
                &mut session,
                &mut summary,
                format!("{label} braking"),
                DecisionPoint::Braking,
                &braking.navigated,
                Some(braking),
            )?;
        }
        if (n + 1) % 10 == 0 || n + 1 == chosen.len() {
            log(&format!("pil: {} / {} samples", n + 1, chosen.len()));
        }
    }
    // Fault decisions, from the first record's navigated states.
    if let Some(record) = chosen.first() {
        let mut cases: Vec<(String, DecisionPoint, Vec<f32>, Reasons)> = Vec::new();
        let mut points = vec![(
            DecisionPoint::Deployment,
            record.deployment.navigated.clone(),
        )];
        if let Some(braking) = &record.braking {
            points.push((DecisionPoint::Braking, braking.navigated.clone()));
        }
        for (point, navigated) in points {
            let mut nan = navigated.clone();
            if let Some(v) = nan.first_mut() {
                *v = f32::NAN;
            }
            cases.push((
                format!("{point:?} NaN navigation"),
                point,
                nan,
                Reasons::NON_FINITE_INPUT,
            ));
            let mut outside = navigated.clone();
            if let Some(v) = outside.first_mut() {
                *v = 1.0e6;
            }
            cases.push((
                format!("{point:?} outside the box"),
                point,
                outside,
                Reasons::INPUT_OUTSIDE_BOX,
            ));
            let mut longer = navigated.clone();
            longer.push(0.0);
            cases.push((
                format!("{point:?} one input too many"),
                point,
                longer,
                Reasons::INPUT_COUNT,
            ));
        }
        for (case, point, navigated, reason) in cases {
            let decision = ask(&mut session, &mut summary, case, point, &navigated, None)?;
            summary.faults += 1;
            summary.faults_no_go += usize::from(!decision.go && decision.reasons.contains(reason));
        }
    }
    summary.decision_seconds = started.elapsed().as_secs_f64();
    summary.frames_sent = session.frames_sent;
    summary.retries = session.retries;
    Ok(summary)
}
