//! The SIL simulator on tables built from a small point design: its
//! decisions are `fsw_core::decide` on the same inputs (it adds no logic),
//! its tables arrive through the link frames, its campaign does not depend
//! on the thread count and resumes, and the fault cases never give a GO.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use fsw_core::{DecisionPoint, decide};
use ground_harness::analyses::design::DesignProblem;
use ground_harness::analyses::design::point::{PointDesignConfig, point_design};
use ground_harness::analyses::design::robust::UncertaintyModel;
use ground_harness::analyses::flight_tables::{
    ANGLE_OUTPUT, FlightModel, FlightTableConfig, POSITION_OUTPUTS, SPEED_OUTPUT,
};
use ground_harness::scenario::{NavigationParameters, Scenario};
use hil_sim::campaign::{self, Spec};
use hil_sim::sil::{Campaign, SilConfig, TableSet, fault_cases, summarise};
use tables::{LimitsTable, SurfaceModel};

struct Fixture {
    scenario: Scenario,
    problem: DesignProblem,
    decision: ground_harness::analyses::design::DecisionVector,
    config: FlightTableConfig,
    tables: TableSet,
}

fn fixture() -> Fixture {
    let scenario = Scenario::load(None).unwrap();
    let problem = DesignProblem::new(&scenario, None, 0.0, 90.0, 12.0).unwrap();
    let design = point_design(
        &problem,
        &PointDesignConfig {
            braking_time_range_h: (0.5, 1.5),
            max_braking_lead_h: 0.5,
            ..PointDesignConfig::default()
        },
        &|_, _| {},
    )
    .unwrap();
    let config = FlightTableConfig {
        bound_samples: 64,
        box_samples: 64,
        uncertainty: UncertaintyModel {
            position_3sigma_m: 1.0,
            magnitude_3sigma_percent: 0.1,
            pointing_3sigma_deg: 0.05,
        },
        navigation: NavigationParameters {
            position_3sigma_m: 1.0,
            velocity_3sigma_mm_s: 0.1,
        },
        ..FlightTableConfig::default()
    };
    let model = FlightModel::new(&problem, design.decision, config.clone()).unwrap();
    let mut images = Vec::new();
    for point in [DecisionPoint::Deployment, DecisionPoint::Braking] {
        let built = model.build(point, &|| {}).unwrap();
        let name = match point {
            DecisionPoint::Deployment => "deployment",
            DecisionPoint::Braking => "braking",
        };
        images.push((
            format!("surrogate_{name}.bin"),
            test_support::image(&built.table, point.id()),
        ));
        let limits = LimitsTable {
            surrogate_id: point.id(),
            settle_boundary_id: SurfaceModel::NominalRocks.id(),
            landing_position_outputs: POSITION_OUTPUTS,
            touchdown_speed_output: SPEED_OUTPUT,
            impact_angle_output: ANGLE_OUTPUT,
            target_site_m: problem.target_position_m().map(|v| v as f32),
            max_miss_distance_m: 100.0,
            max_mean_touchdown_speed_m_s: 0.1,
            max_mean_impact_angle_deg: 40.0,
            max_footprint_3sigma_m: 200.0,
            min_settle_probability: 0.5,
            sample_count: 256,
        };
        images.push((
            format!("limits_{name}.bin"),
            test_support::image(&limits, point.id()),
        ));
    }
    // A settle boundary that lets touchdowns up to 9 cm/s settle.
    images.push((
        "settle_boundary_nominal-rocks.bin".into(),
        test_support::image(
            &test_support::flat_settle_boundary(0.09),
            SurfaceModel::NominalRocks.id(),
        ),
    ));
    let tables = TableSet {
        directory: "memory".into(),
        images,
        provenance: serde_json::json!({"settings": {"config": config}}),
    };
    Fixture {
        scenario,
        problem,
        decision: design.decision,
        config,
        tables,
    }
}

#[test]
fn the_simulator_adds_nothing_to_the_flight_core_s_decisions() {
    let f = fixture();
    // Through the frames …
    let store = f
        .tables
        .upload(ground_harness::uplink::LinkFaults::default(), 1)
        .unwrap();
    // … and, for the reference, straight into a store.
    let mut direct = test_support::store();
    for (_, image) in &f.tables.images {
        let key = ground_harness::uplink::key_of(image).unwrap();
        test_support::upload_direct(&mut direct, key, image, 0).unwrap();
    }
    let config = SilConfig {
        samples: 12,
        seed: 3,
        surfaces: vec![SurfaceModel::Smooth, SurfaceModel::NominalRocks],
    };
    let campaign = Campaign::new(
        &store,
        &f.problem,
        &f.scenario,
        f.decision,
        f.config.clone(),
        config.clone(),
    )
    .unwrap();
    let mut gos = 0;
    let mut workspace = Box::new(fsw_core::DecisionWorkspace::new());
    let mut records = Vec::new();
    for surface in &config.surfaces {
        for index in 0..config.samples {
            let record = campaign.sample(*surface, index).unwrap();
            let reference = decide(
                &direct,
                &mut workspace,
                DecisionPoint::Deployment,
                &record.deployment.navigated,
            );
            assert_eq!(record.deployment.go, reference.go);
            assert_eq!(record.deployment.reasons, reference.reasons.0);
            let margins = reference.margins.map(|m| {
                [
                    m.miss_distance_m,
                    m.touchdown_speed_m_s,
                    m.impact_angle_deg,
                    m.footprint_3sigma_m,
                    m.settle_probability,
                ]
            });
            // Bit for bit.
            assert_eq!(
                record.deployment.margins.map(|m| m.map(f32::to_bits)),
                margins.map(|m| m.map(f32::to_bits))
            );
            // A lander that touched down before t_Δv takes no braking
            // decision.
            assert_eq!(record.braking.is_none(), record.before_braking);
            let braking_go = match &record.braking {
                Some(braking) => {
                    let reference = decide(
                        &direct,
                        &mut workspace,
                        DecisionPoint::Braking,
                        &braking.navigated,
                    );
                    assert_eq!(braking.go, reference.go);
                    assert_eq!(braking.reasons, reference.reasons.0);
                    assert_eq!(
                        braking.statistics.map(|s| s.map(f32::to_bits)),
                        reference.statistics.map(|s| [
                            s.miss_distance_m.to_bits(),
                            s.mean_touchdown_speed_m_s.to_bits(),
                            s.mean_impact_angle_deg.to_bits(),
                            s.footprint_3sigma_m.to_bits(),
                            s.settle_probability.to_bits(),
                        ])
                    );
                    gos += usize::from(braking.go);
                    braking.go
                }
                None => true,
            };
            assert_eq!(record.combined_go, record.deployment.go && braking_go);
            gos += usize::from(record.deployment.go);
            records.push(record);
        }
    }
    assert!(gos > 0, "no GO at all: the check would be vacuous");
    // The surrogate errors stay inside the tables' bounds.
    let summary = summarise(&records, &store);
    for errors in summary.errors.values() {
        for e in errors {
            assert!(e.samples > 0);
            assert_eq!(e.within_bound, 1.0, "{e:?}");
        }
    }
    // The fault cases never give a GO, and each gives its reason.
    let navigated: Vec<(Vec<f32>, Option<Vec<f32>>)> = records
        .iter()
        .map(|r| {
            (
                r.deployment.navigated.clone(),
                r.braking.as_ref().map(|b| b.navigated.clone()),
            )
        })
        .collect();
    let faults = fault_cases(&f.tables, &store, &navigated).unwrap();
    assert_eq!(faults.len(), 6);
    for fault in &faults {
        assert_eq!(fault.go, 0, "{fault:?}");
        assert_eq!(fault.expected_reason, fault.decisions, "{fault:?}");
        assert!(fault.decisions > 0);
    }
    let check = campaign::check(&summary, &faults, 0.5);
    assert!(check.failures.is_empty(), "{check:?}");
}

#[test]
fn shards_of_a_campaign_concatenate_to_the_single_run() {
    let f = fixture();
    let store = f
        .tables
        .upload(ground_harness::uplink::LinkFaults::default(), 1)
        .unwrap();
    let config = SilConfig {
        samples: 4,
        seed: 3,
        surfaces: vec![SurfaceModel::Smooth, SurfaceModel::NominalRocks],
    };
    let spec = Spec {
        config: config.clone(),
        tables: vec!["t".into()],
        design: "d".into(),
    };
    let campaign = Campaign::new(
        &store,
        &f.problem,
        &f.scenario,
        f.decision,
        f.config.clone(),
        config.clone(),
    )
    .unwrap();
    let root = test_support::scratch_dir("hil-sim-shards");
    let single = campaign::run(&campaign, &spec, &root.join("single"), false, &|_, _| {}).unwrap();
    let single_text =
        std::fs::read_to_string(root.join("single").join(campaign::SAMPLES_FILE)).unwrap();
    assert_eq!(single.len(), 8);
    let total = campaign::work_items(&config).len() as u64;
    for count in [1u32, 2, 3, 7] {
        let mut joined = String::new();
        for index in 0..count {
            let shard = ground_harness::shard::Shard { index, count };
            let dir = root.join(format!("{count}-{index}"));
            let records = campaign::run_range(
                &campaign,
                &spec,
                &dir,
                false,
                shard.range(total),
                &|_, _| {},
            )
            .unwrap();
            assert_eq!(
                records.len() as u64,
                shard.range(total).end - shard.range(total).start
            );
            joined.push_str(&std::fs::read_to_string(dir.join(campaign::SAMPLES_FILE)).unwrap());
        }
        assert_eq!(joined, single_text, "{count} shards");
    }
    // A shard resumed over another shard's rows is refused.
    let dir = root.join("2-0");
    let error = campaign::run_range(&campaign, &spec, &dir, true, 4..8, &|_, _| {})
        .err()
        .unwrap();
    assert!(error.to_string().contains("another shard"), "{error}");
}

#[test]
fn a_campaign_is_the_same_on_one_and_two_threads_and_resumes() {
    let f = fixture();
    let store = f
        .tables
        .upload(ground_harness::uplink::LinkFaults::default(), 1)
        .unwrap();
    let config = SilConfig {
        samples: 6,
        seed: 5,
        surfaces: vec![SurfaceModel::Smooth],
    };
    let spec = Spec {
        config: config.clone(),
        tables: vec!["t".into()],
        design: "d".into(),
    };
    let campaign = Campaign::new(
        &store,
        &f.problem,
        &f.scenario,
        f.decision,
        f.config.clone(),
        config,
    )
    .unwrap();
    let root = test_support::scratch_dir("hil-sim-campaign");
    let mut files = Vec::new();
    for threads in [1, 2] {
        let dir = root.join(threads.to_string());
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| campaign::run(&campaign, &spec, &dir, false, &|_, _| {}))
            .unwrap();
        files.push(std::fs::read(dir.join(campaign::SAMPLES_FILE)).unwrap());
    }
    assert_eq!(files[0], files[1]);
    // Interrupted after three samples and a partial line: resumed, equal.
    let dir = root.join("resumed");
    std::fs::create_dir_all(&dir).unwrap();
    let text = String::from_utf8(files[0].clone()).unwrap();
    let mut partial: String = text.lines().take(3).map(|l| format!("{l}\n")).collect();
    partial.push_str("{\"surface\":");
    std::fs::write(dir.join(campaign::SAMPLES_FILE), partial).unwrap();
    std::fs::write(
        dir.join(campaign::SPEC_FILE),
        serde_json::to_string_pretty(&spec).unwrap() + "\n",
    )
    .unwrap();
    campaign::run(&campaign, &spec, &dir, true, &|_, _| {}).unwrap();
    assert_eq!(
        std::fs::read(dir.join(campaign::SAMPLES_FILE)).unwrap(),
        files[0]
    );
    // A resumed row whose decision was edited (GO for a NO-GO, or the
    // reverse): the decision is re-taken, and the resume refused.
    let edited = root.join("edited");
    std::fs::create_dir_all(&edited).unwrap();
    let first: String = text.lines().take(3).map(|l| format!("{l}\n")).collect();
    let flipped = if first.contains("\"go\":false") {
        first.replacen("\"go\":false", "\"go\":true", 1)
    } else {
        first.replacen("\"go\":true", "\"go\":false", 1)
    };
    assert_ne!(flipped, first);
    std::fs::write(edited.join(campaign::SAMPLES_FILE), &flipped).unwrap();
    std::fs::write(
        edited.join(campaign::SPEC_FILE),
        serde_json::to_string_pretty(&spec).unwrap() + "\n",
    )
    .unwrap();
    let error = campaign::run(&campaign, &spec, &edited, true, &|_, _| {})
        .err()
        .unwrap();
    assert!(
        error
            .to_string()
            .contains("decision is not the flight core's"),
        "{error}"
    );
    // A fresh run over a finished campaign is refused, the file kept.
    let error = campaign::run(&campaign, &spec, &dir, false, &|_, _| {})
        .err()
        .unwrap();
    assert!(error.to_string().contains("earlier campaign"), "{error}");
    assert_eq!(
        std::fs::read(dir.join(campaign::SAMPLES_FILE)).unwrap(),
        files[0]
    );
    // Another spec is refused on resume.
    let other = Spec {
        design: "other".into(),
        ..spec.clone()
    };
    let error = campaign::run(&campaign, &other, &dir, true, &|_, _| {})
        .err()
        .unwrap();
    assert!(error.to_string().contains("--resume"), "{error}");
}

/// A flight core behind a link that alters one bit of every decision's
/// telemetry (the lowest bit of the miss-distance margin): what a target
/// that computes differently from the host looks like to the PIL check.
struct AlteringLink(ground_harness::uplink::MemoryLink);

impl ground_harness::uplink::FrameLink for AlteringLink {
    fn send_frame(&mut self, frame: &[u8]) -> Result<(), ground_harness::uplink::UplinkError> {
        self.0.send_frame(frame)
    }

    fn receive_frame(
        &mut self,
        timeout: std::time::Duration,
    ) -> Result<Option<Vec<u8>>, ground_harness::uplink::UplinkError> {
        use fsw_core::link::{MAX_FRAME_LEN, Telemetry, decode_frame, encode_frame};
        let Some(mut frame) = self.0.receive_frame(timeout)? else {
            return Ok(None);
        };
        let original = frame.clone();
        match decode_frame::<Telemetry<'_>>(&mut frame) {
            Ok(Telemetry::Decision(mut decision)) => {
                if let Some(margins) = decision.margins.as_mut() {
                    margins.miss_distance_m = f32::from_bits(margins.miss_distance_m.to_bits() ^ 1);
                }
                let mut out = vec![0u8; MAX_FRAME_LEN];
                let len = encode_frame(&Telemetry::Decision(decision), &mut out).unwrap();
                out.truncate(len - 1);
                Ok(Some(out))
            }
            _ => Ok(Some(original)),
        }
    }
}

#[test]
fn pil_passes_on_an_identical_flight_core_over_a_lossy_link_and_fails_on_one_bit() {
    use ground_harness::uplink::{LinkFaults, MemoryLink, UplinkSettings};
    let f = fixture();
    let native = f.tables.upload(LinkFaults::default(), 1).unwrap();
    let config = SilConfig {
        samples: 4,
        seed: 5,
        surfaces: vec![SurfaceModel::NominalRocks],
    };
    let campaign = Campaign::new(
        &native,
        &f.problem,
        &f.scenario,
        f.decision,
        f.config.clone(),
        config,
    )
    .unwrap();
    let records: Vec<_> = (0..4)
        .map(|i| campaign.sample(SurfaceModel::NominalRocks, i).unwrap())
        .collect();
    let settings = UplinkSettings {
        timeout: std::time::Duration::from_millis(1),
        attempts: 20,
        ..UplinkSettings::default()
    };
    // A flight core in memory that loses, duplicates and corrupts frames:
    // the retries carry the session through, every decision identical.
    let lossy = LinkFaults {
        drop: 0.05,
        duplicate: 0.05,
        corrupt: 0.05,
    };
    let mut link = MemoryLink::new(test_support::store(), lossy, 7);
    let summary = hil_sim::pil::run(
        &mut link,
        settings,
        &f.tables,
        &native,
        &records,
        4,
        &mut |_| {},
    )
    .unwrap();
    assert!(summary.passed(), "{}", summary.markdown());
    assert_eq!(summary.tables_verified, f.tables.images.len());
    assert!(summary.corrupted_upload_refused);
    assert_eq!(summary.from_sil, summary.identical_to_sil);
    assert!(summary.from_sil >= 4);
    assert_eq!((summary.faults, summary.faults_no_go), (6, 6));
    assert!(summary.retries > 0, "the faults were injected");
    // One bit of one margin differs: every decision with margins is a
    // mismatch against both references (the fault decisions have none),
    // and the run fails.
    let mut altering = AlteringLink(MemoryLink::new(
        test_support::store(),
        LinkFaults::default(),
        7,
    ));
    let summary = hil_sim::pil::run(
        &mut altering,
        UplinkSettings::default(),
        &f.tables,
        &native,
        &records,
        4,
        &mut |_| {},
    )
    .unwrap();
    assert!(!summary.passed());
    assert_eq!(summary.identical_to_native, summary.faults);
    assert_eq!(summary.identical_to_sil, 0);
    assert!(summary.mismatches.iter().any(|m| m.against == "sil"));
    assert!(summary.markdown().contains("| verdict | FAIL |"));
}
