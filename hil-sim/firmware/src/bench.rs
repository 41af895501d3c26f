//! Instruction counts of the flight core on the target, in QEMU with
//! `-icount shift=0` (one guest instruction per nanosecond of virtual
//! time): SysTick on the core clock (25 MHz on mps2-an386, so one tick per
//! 40 instructions) measures each call, calibrated first on a loop of known
//! length (2 instructions per iteration). Run by
//! `scripts/firmware-bench.sh`, which adds the static RAM from the ELF.

#![no_std]
#![no_main]

mod exit;

use cortex_m::peripheral::{SYST, syst::SystClkSource};
use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use fsw_core::DecisionWorkspace;
use fsw_core::nv::{NvLayout, REFERENCE_PAGE_LEN, RamStorage};
use fsw_core::store::TableStore;
use tables::DecisionPoint;

static SURROGATE_DEPLOYMENT: &[u8] = include_bytes!("../tables/surrogate_deployment.bin");
static SURROGATE_BRAKING: &[u8] = include_bytes!("../tables/surrogate_braking.bin");
static LIMITS_DEPLOYMENT: &[u8] = include_bytes!("../tables/limits_deployment.bin");
static LIMITS_BRAKING: &[u8] = include_bytes!("../tables/limits_braking.bin");
static SETTLE_BOUNDARY: &[u8] = include_bytes!("../tables/settle_boundary.bin");

/// Bytes of a table storage.
const NV_LEN: usize = NvLayout::new(REFERENCE_PAGE_LEN).total_len();

/// A table storage on a 4-byte boundary (RAM standing in for flash).
#[repr(C, align(4))]
struct Nv([u8; NV_LEN]);

/// The flight core's table storage, and a second one the upload and the
/// boot are measured on.
static mut NV: Nv = Nv([0; NV_LEN]);
static mut LOAD_NV: Nv = Nv([0; NV_LEN]);
/// The evaluation plan of the benchmark surrogate.
static mut PLAN: fsw_core::EvaluationPlan<f32> = fsw_core::EvaluationPlan::new();
/// The decisions' working memory.
static mut WORKSPACE: DecisionWorkspace = DecisionWorkspace::new();
/// The sample maps tabulated, as a decision does (its own copy).
static mut QUANTILES: fsw_core::measure::QuantileTable = fsw_core::measure::QuantileTable::new();

/// SysTick ticks elapsed between two readings of the down-counter (24 bit).
fn ticks(before: u32, after: u32) -> u32 {
    before.wrapping_sub(after) & 0x00ff_ffff
}

/// Ticks taken by `f` (at most 2²⁴ − 1, 671 M instructions).
fn measure(f: impl FnOnce()) -> u32 {
    let before = SYST::get_current();
    f();
    let after = SYST::get_current();
    ticks(before, after)
}

/// A loop of exactly 2 × `n` instructions (`subs`, `bne`) plus its set-up.
#[inline(never)]
fn known_loop(n: u32) {
    // SAFETY: only r0 and the flags, declared clobbered.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {0}, {0}, #1",
            "bne 2b",
            inout(reg) n => _,
            options(nomem, nostack),
        );
    }
}

#[entry]
fn main() -> ! {
    let Some(mut peripherals) = cortex_m::Peripherals::take() else {
        exit::fail("no peripherals");
    };
    peripherals.SYST.set_clock_source(SystClkSource::Core);
    peripherals.SYST.set_reload(0x00ff_ffff);
    peripherals.SYST.clear_current();
    peripherals.SYST.enable_counter();

    // Calibration: two loop lengths, so that the fixed cost cancels.
    let (short, long) = (100_000u32, 1_100_000u32);
    let t_short = measure(|| known_loop(short));
    let t_long = measure(|| known_loop(long));
    let per_tick = 2.0 * (long - short) as f32 / (t_long - t_short).max(1) as f32;
    hprintln!("calibration: {} instructions per tick", per_tick);
    let instructions = |t: u32| (t as f32 * per_tick) as u32;

    // SAFETY: taken once, here; no interrupts, one thread.
    #[allow(static_mut_refs)]
    let (nv, load_nv, workspace, plan, table): (
        &mut [u8],
        &mut [u8],
        &mut DecisionWorkspace,
        &mut fsw_core::EvaluationPlan<f32>,
        &mut fsw_core::measure::QuantileTable,
    ) = unsafe {
        (
            &mut NV.0,
            &mut LOAD_NV.0,
            &mut WORKSPACE,
            &mut PLAN,
            &mut QUANTILES,
        )
    };
    let mut failures = 0u32;
    let Ok((mut store, _)) = TableStore::open(RamStorage::new(nv, REFERENCE_PAGE_LEN)) else {
        exit::fail("the table storage does not open");
    };
    for image in [
        SURROGATE_DEPLOYMENT,
        SURROGATE_BRAKING,
        LIMITS_DEPLOYMENT,
        LIMITS_BRAKING,
        SETTLE_BOUNDARY,
    ] {
        if store.install(image).is_err() {
            failures += 1;
        }
    }
    // An upload in one call (written into the staging bank, validated in
    // place, activated), then a boot that finds it (every record checked,
    // the image validated in full).
    let mut load_storage = Some(RamStorage::new(load_nv, REFERENCE_PAGE_LEN));
    let mut load_store = None;
    let open = measure(|| {
        load_store = load_storage
            .take()
            .and_then(|storage| TableStore::open(core::hint::black_box(storage)).ok())
    });
    let Some((mut load_store, _)) = load_store else {
        exit::fail("the second table storage does not open");
    };
    let install = measure(|| {
        if load_store
            .install(core::hint::black_box(SURROGATE_DEPLOYMENT))
            .is_err()
        {
            failures += 1;
        }
    });
    hprintln!(
        "| open an empty table storage at boot | {} |",
        instructions(open)
    );
    hprintln!(
        "| install (upload into the staging bank, validate in place, activate), 715-term image | {} |",
        instructions(install)
    );
    let storage = load_store.into_storage();
    let mut reopened = None;
    let boot = measure(|| reopened = TableStore::open(core::hint::black_box(storage)).ok());
    if reopened
        .as_ref()
        .and_then(|(store, _)| store.active_surrogate(DecisionPoint::Deployment))
        .is_none()
    {
        failures += 1;
    }
    hprintln!(
        "| load at boot: restore and validate the stored 715-term image | {} |",
        instructions(boot)
    );

    let active = store.active_surrogate(DecisionPoint::Deployment);
    if let Some(Ok(view)) = active.as_ref().map(|surrogate| surrogate.view()) {
        let d = view.n_inputs();
        let mut x = [0.0f32; 12];
        for (value, spec) in x.iter_mut().zip(view.inputs()) {
            *value = spec.lo + 0.37 * (spec.hi - spec.lo);
        }
        let mut out = [0.0f32; 8];
        let evaluate = measure(|| {
            let inputs = core::hint::black_box(x.get(..d).unwrap_or(&[]));
            if view.evaluate(inputs, &mut out).is_err() {
                failures += 1;
            }
            core::hint::black_box(&out);
        });
        hprintln!(
            "| SurrogateView::evaluate, {} inputs, {} outputs, {} terms | {} |",
            d,
            view.n_outputs(),
            view.n_terms(),
            instructions(evaluate)
        );
        let prepare = measure(|| {
            if plan.prepare(core::hint::black_box(&view)).is_err() {
                failures += 1;
            }
        });
        let mut planned_out = [0.0f32; 8];
        let planned = measure(|| {
            let inputs = core::hint::black_box(x.get(..d).unwrap_or(&[]));
            if plan.evaluate(&view, inputs, &mut planned_out).is_err() {
                failures += 1;
            }
            core::hint::black_box(&planned_out);
        });
        if planned_out.map(f32::to_bits) != out.map(f32::to_bits) {
            failures += 1;
            hprintln!("the planned evaluation differs from the evaluator");
        }
        hprintln!(
            "| EvaluationPlan::evaluate (the same sum, each product from its parent's), {} terms | {} |",
            view.n_terms(),
            instructions(planned)
        );
        hprintln!(
            "| EvaluationPlan::prepare, once per table | {} |",
            instructions(prepare)
        );
        // The decision's moments: the surrogate conditioned on the three
        // navigated inputs, mean and landing-position covariance.
        let mut marginals = [fsw_core::measure::Marginal::Fixed(0.0f32); 12];
        for (k, (marginal, spec)) in marginals.iter_mut().zip(view.inputs()).enumerate() {
            *marginal = match spec.role {
                tables::InputRole::Navigated => {
                    fsw_core::measure::Marginal::Fixed(view.map_input(k, x[k]).unwrap_or(0.0))
                }
                tables::InputRole::Uncertain => fsw_core::measure::Marginal::Measure(spec.measure),
            };
        }
        let moments = measure(|| {
            let conditioned = workspace
                .condition(
                    core::hint::black_box(&view),
                    marginals.get(..d).unwrap_or(&[]),
                    [0, 1, 2, 3, 4],
                )
                .and_then(|()| workspace.moments());
            match conditioned {
                Ok(m) => {
                    core::hint::black_box(&m);
                }
                Err(_) => failures += 1,
            }
        });
        // The two parts: conditioning alone, then the moments alone.
        let t_condition = measure(|| {
            if workspace
                .condition(
                    core::hint::black_box(&view),
                    marginals.get(..d).unwrap_or(&[]),
                    [0, 1, 2, 3, 4],
                )
                .is_err()
            {
                failures += 1;
            }
        });
        let t_moments = measure(|| {
            if core::hint::black_box(workspace.moments()).is_err() {
                failures += 1;
            }
        });
        hprintln!(
            "| of which conditioning on the navigated state | {} |",
            instructions(t_condition)
        );
        hprintln!(
            "| of which the moments (1-D moments, Gram factors, means, covariance) | {} |",
            instructions(t_moments)
        );
        hprintln!(
            "| conditioned moments of that table (3 navigated fixed, {} terms left) | {} |",
            workspace.n_terms(),
            instructions(moments)
        );
        // One quasi-Monte Carlo sample's parts, 256 times each: the Sobol'
        // step, the six truncated-Gaussian maps, the conditioned expansion's
        // speed and angle.
        {
            let n = workspace.n_uncertain();
            let sobol = fsw_core::sobol::Sobol::new();
            let mut state = [0u32; 16];
            let t_sobol = measure(|| {
                for index in 1..=256u32 {
                    sobol.advance(core::hint::black_box(&mut state[..n]), index);
                }
            });
            let maps: [fsw_core::measure::SampleMap; 6] = core::array::from_fn(|k| {
                fsw_core::measure::SampleMap::new(
                    workspace.measure(k).unwrap_or(tables::Measure::Uniform),
                )
            });
            let mut t = [0.0f32; 6];
            let t_maps = measure(|| {
                for index in 0..256u32 {
                    let u = (index as f32 + 0.5) / 256.0;
                    for (value, map) in t.iter_mut().zip(&maps) {
                        *value = map.apply(core::hint::black_box(u));
                    }
                    core::hint::black_box(&t);
                }
            });
            // The same maps tabulated for a 1,024-sample run (what the
            // decision does), then looked up at the run's points.
            let t_tabulate = measure(|| table.build(core::hint::black_box(&maps), 1024));
            // Four points at a time, as the decision looks them up (16
            // batches of grid points, made beforehand, 4 times over).
            let mut mapped = [[0.0f32; 4]; 6];
            let batches: [[[u32; 4]; 6]; 16] = core::array::from_fn(|batch| {
                core::array::from_fn(|k| {
                    core::array::from_fn(|lane| (((batch * 4 + lane) ^ k) as u32) << 22)
                })
            });
            let t_lookups = measure(|| {
                for _ in 0..4 {
                    for bits in &batches {
                        table.apply_lanes(&maps, core::hint::black_box(bits), &mut mapped);
                        core::hint::black_box(&mapped);
                    }
                }
            });
            let mut sum = 0.0f32;
            let lanes = [[0.1f32, -0.4, 0.7, 0.95]; 6];
            let t_terms = measure(|| {
                for _ in 0..64u32 {
                    let (speeds, angles) =
                        workspace.speed_and_angle_lanes(core::hint::black_box(&lanes[..n]));
                    sum += speeds[0] + angles[3];
                }
            });
            core::hint::black_box(sum);
            hprintln!(
                "| one sample: Sobol' step ({} dimensions) | {} |",
                n,
                instructions(t_sobol) / 256
            );
            hprintln!(
                "| one sample: {} truncated-Gaussian maps, computed | {} |",
                n,
                instructions(t_maps) / 256
            );
            hprintln!(
                "| the maps tabulated for a 1,024-sample run, once per decision | {} |",
                instructions(t_tabulate)
            );
            hprintln!(
                "| one sample: {} maps looked up, 4 samples at a time | {} |",
                n,
                instructions(t_lookups) / 256
            );
            hprintln!(
                "| one sample: speed and angle through the {} conditioned terms, {} samples at a time | {} |",
                workspace.n_terms(),
                fsw_core::conditioned::SAMPLE_LANES,
                instructions(t_terms) / 256
            );
        }
        // What a decision reads before it computes: its three tables from
        // the store (headers checked, parsed or borrowed in place), and per
        // sample the settle check's boundary (a Chebyshev series in the
        // impact angle).
        let t_tables = measure(|| {
            let limits = store.active_limits(DecisionPoint::Braking);
            let limits = core::hint::black_box(limits.as_ref().map(|l| &l.table));
            let surrogate = limits
                .and_then(|l| l.surrogate())
                .and_then(|p| store.active_surrogate(p));
            let view_ok = surrogate.as_ref().is_some_and(|s| s.view().is_ok());
            let boundary = limits
                .and_then(|l| l.settle_boundary())
                .and_then(|m| store.active_settle_boundary(m));
            core::hint::black_box((view_ok, boundary.is_some()));
        });
        hprintln!(
            "| a decision's three tables read from the store | {} |",
            instructions(t_tables)
        );
        let boundary = store
            .active_limits(DecisionPoint::Braking)
            .and_then(|l| l.table.settle_boundary())
            .and_then(|m| store.active_settle_boundary(m));
        if let Some(boundary) = boundary {
            let coefficients = &boundary.table.coefficients_m_s;
            let mut sum = 0.0f32;
            let t_series = measure(|| {
                for index in 0..256u32 {
                    let x = (index as f32 + 0.5) / 128.0 - 1.0;
                    sum += fsw_core::chebyshev::series(
                        core::hint::black_box(coefficients.as_slice()),
                        x,
                    );
                }
            });
            core::hint::black_box(sum);
            hprintln!(
                "| one sample: the settle boundary's series (coefficients: {}) | {} |",
                coefficients.len(),
                instructions(t_series) / 256
            );
        } else {
            failures += 1;
        }
        let navigated: [f32; 3] = [x[0], x[1], x[2]];
        for (point, label) in [
            (
                DecisionPoint::Deployment,
                "decide, deployment, 3 navigated + 6 uncertain, 256 samples",
            ),
            (DecisionPoint::Braking, "decide, braking, 1,024 samples"),
        ] {
            let mut go = false;
            let t = measure(|| {
                go = core::hint::black_box(fsw_core::decide(
                    core::hint::black_box(&store),
                    workspace,
                    point,
                    core::hint::black_box(&navigated),
                ))
                .go
            });
            hprintln!("| {} | {} |", label, instructions(t));
            let _ = go;
        }
    } else {
        failures += 1;
    }
    // The decision's 3×3 eigenvalue (nalgebra's symmetric eigen-solver),
    // on a landing-position covariance (m²).
    let covariance = [
        [412.5f32, -37.25, 12.0],
        [-37.25, 298.0, -5.5],
        [12.0, -5.5, 7.75],
    ];
    let mut lambda = 0.0f32;
    let t_eigen = measure(|| {
        lambda =
            fsw_core::decision::largest_eigenvalue_symmetric3(core::hint::black_box(covariance));
    });
    core::hint::black_box(lambda);
    hprintln!(
        "| largest eigenvalue of a 3×3 covariance (nalgebra, in decide) | {} |",
        instructions(t_eigen)
    );
    // The transcendental functions of a decision, libm against micromath
    // (the design card's fast-math candidate), 256 calls each over the
    // decision's argument ranges; the worst relative error against libm.
    {
        use micromath::F32Ext;
        let arguments: [f32; 256] = core::array::from_fn(|i| (i as f32 + 0.5) / 256.0);
        type Pair = (&'static str, fn(f32) -> f32, fn(f32) -> f32);
        let pairs: [Pair; 4] = [
            (
                "sqrt (x in 0..100)",
                |x| libm::sqrtf(100.0 * x),
                |x| (100.0 * x).sqrt(),
            ),
            ("ln (x in 0..1)", |x| libm::logf(x), |x| x.ln()),
            (
                "exp (−4.5 x², x in 0..1)",
                |x| libm::expf(-4.5 * x * x),
                |x| (-4.5 * x * x).exp(),
            ),
            (
                "cos (π x)",
                |x| libm::cosf(core::f32::consts::PI * x),
                |x| (core::f32::consts::PI * x).cos(),
            ),
        ];
        for (name, reference, fast) in pairs {
            let mut sum = 0.0f32;
            let t_libm = measure(|| {
                for &x in core::hint::black_box(&arguments) {
                    sum += reference(x);
                }
            });
            let t_fast = measure(|| {
                for &x in core::hint::black_box(&arguments) {
                    sum += fast(x);
                }
            });
            core::hint::black_box(sum);
            let worst = arguments.iter().fold(0.0f32, |w, &x| {
                let exact = reference(x);
                let scale = if exact.abs() > 1e-3 {
                    exact.abs()
                } else {
                    1e-3
                };
                w.max((fast(x) - exact).abs() / scale)
            });
            hprintln!(
                "math {}: libm {} micromath {} instructions per call, worst relative error {}",
                name,
                instructions(t_libm) / 256,
                instructions(t_fast) / 256,
                worst
            );
        }
    }
    hprintln!("bench done: {} failures", failures);
    exit::exit(failures == 0)
}
