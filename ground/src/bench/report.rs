//! The results of a benchmark run, as Markdown (screen and `bench.md`) and
//! JSON (`bench.json`, every number at full precision).

use super::machine::MachineInfo;
use super::rhs::RhsReport;
use super::trajectories::TrajectoryReport;
use super::work_precision::WorkPrecisionReport;
use crate::report::{Align, Table};
use serde::Serialize;
use std::fmt::Write;

/// The command that gives representative numbers.
pub const RELEASE_COMMAND: &str = "cargo run --release -p ground -- bench";

/// Below this 2-thread speed-up the report remarks on it.
const DEPRESSED_SPEED_UP: f64 = 1.7;

/// Everything one run measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchReport {
    /// Machine and build.
    pub machine: MachineInfo,
    /// Scenario label.
    pub scenario: String,
    /// Whether the quick plan was used.
    pub quick: bool,
    /// Right-hand-side throughput.
    pub rhs: RhsReport,
    /// Landing-trajectory throughput.
    pub trajectories: TrajectoryReport,
    /// Work–precision sweeps.
    pub work_precision: WorkPrecisionReport,
    /// The landing-safety maps (skipped with `--no-maps`).
    pub maps: Option<super::maps::MapsReport>,
    /// The design (skipped with `--no-design`).
    pub design: Option<super::design::DesignReport>,
    /// Wall time of the whole run (s).
    pub total_wall_time_s: f64,
}

/// The warning printed and written when the benchmark runs in a debug build.
#[must_use]
pub fn debug_build_warning() -> String {
    format!(
        "WARNING: this is a DEBUG build (debug assertions on, little optimisation). \
         The timings below are NOT representative. Run `{RELEASE_COMMAND}`."
    )
}

/// A rate with an SI prefix: `12.3 M`.
fn si(value: f64) -> String {
    let (scaled, prefix) = if value >= 1e9 {
        (value * 1e-9, " G")
    } else if value >= 1e6 {
        (value * 1e-6, " M")
    } else if value >= 1e3 {
        (value * 1e-3, " k")
    } else {
        (value, " ")
    };
    format!("{scaled:.3}{prefix}").trim_end().to_string()
}

fn optional(value: Option<f64>) -> String {
    value.map_or_else(|| "—".to_string(), |v| format!("{v:.2e}"))
}

impl BenchReport {
    /// The report as Markdown: conditions, then the three sections.
    #[must_use]
    pub fn to_markdown(&self) -> String {
        let mut text = String::new();
        self.write_conditions(&mut text);
        self.write_rhs(&mut text);
        self.write_trajectories(&mut text);
        self.write_work_precision(&mut text);
        self.write_maps(&mut text);
        self.write_design(&mut text);
        text
    }

    fn write_design(&self, text: &mut String) {
        let Some(d) = &self.design else {
            return;
        };
        let _ = writeln!(text, "## 5. Landing design\n");
        let _ = writeln!(
            text,
            "On the default pool ({} thread(s)). The robust optimisation costs its chain evaluations × one evaluation (each evaluation propagates every node of both segments once); the validation is extrapolated from a reduced sample of the point design on the three surface models to 2 designs × 3 surface models × 10,000 samples. Budgets: {:.0} s and {:.0} s.\n",
            d.threads, d.budgets_s.0, d.budgets_s.1
        );
        let mut table = Table::new(&[("measurement", Align::Left), ("value", Align::Right)]);
        for (name, value) in [
            (
                "point design: wall time (s)".to_string(),
                format!("{:.1}", d.point_s),
            ),
            (
                "point design: backward shootings".to_string(),
                d.point_shootings.to_string(),
            ),
            (
                format!(
                    "robust chain, levels {}/{}: nodes (propagations) per evaluation",
                    d.levels.0, d.levels.1
                ),
                d.chain_nodes.to_string(),
            ),
            (
                "robust chain: one evaluation (s)".to_string(),
                format!("{:.3}", d.chain_s),
            ),
            (
                "robust chain: evaluations within the budget".to_string(),
                format!("{:.0}", d.evaluations_in_budget),
            ),
            (
                "short robust solve: iterations / evaluations / wall time (s)".to_string(),
                format!(
                    "{} / {} / {:.1}",
                    d.robust_iterations, d.robust_evaluations, d.robust_s
                ),
            ),
            (
                "validation: samples / wall time (s)".to_string(),
                format!("{} / {:.1}", d.validation_samples, d.validation_s),
            ),
            (
                "validation, default size (extrapolated, s)".to_string(),
                format!(
                    "{:.0} ({})",
                    d.validation_full_s,
                    if d.validation_full_s <= d.budgets_s.1 {
                        "within budget"
                    } else {
                        "over budget"
                    }
                ),
            ),
        ] {
            table.row([name, value]);
        }
        let _ = write!(text, "{table}");
        let _ = writeln!(text);
    }

    fn write_maps(&self, text: &mut String) {
        let Some(maps) = &self.maps else {
            return;
        };
        let _ = writeln!(
            text,
            "## 4. Landing-safety maps
"
        );
        let _ = writeln!(
            text,
            "Each map once on a reduced grid spanning the full ranges, on the default pool ({} thread(s)); the full-grid time is the reduced time × (full cells / reduced cells) (an upper estimate for the minimum-speed map, whose bisections start from closer neighbours on the full grid). Budget: {:.0} s per full map.\n",
            maps.threads, maps.budget_s
        );
        let mut table = Table::new(&[
            ("map", Align::Left),
            ("cells", Align::Right),
            ("full cells", Align::Right),
            ("trajectories", Align::Right),
            ("wall time (s)", Align::Right),
            ("trajectories/s", Align::Right),
            ("full grid (s)", Align::Right),
            ("within budget", Align::Left),
        ]);
        for run in &maps.runs {
            table.row([
                format!(
                    "{}{}",
                    run.map,
                    if run.is_full { " (full size)" } else { "" }
                ),
                run.cells.to_string(),
                run.full_cells.to_string(),
                run.trajectories.to_string(),
                format!("{:.1}", run.wall_time_s),
                si(run.trajectories_per_s),
                format!(
                    "{:.0}{}",
                    run.extrapolated_full_s,
                    if run.is_full {
                        " (measured)"
                    } else {
                        " (extrapolated)"
                    }
                ),
                if run.extrapolated_full_s <= maps.budget_s {
                    "yes"
                } else {
                    "no"
                }
                .to_string(),
            ]);
        }
        let _ = write!(text, "{table}");
        let _ = writeln!(text);
    }

    fn write_conditions(&self, text: &mut String) {
        let m = &self.machine;
        let _ = writeln!(text, "# ground bench\n");
        if !m.release_build {
            let _ = writeln!(text, "> **{}**\n", debug_build_warning());
        }
        let _ = writeln!(text, "- scenario: {}", self.scenario);
        let _ = writeln!(
            text,
            "- plan: {}; total wall time {:.1} s",
            if self.quick {
                "quick (--quick: sizes for a smoke test, numbers are noisy)"
            } else {
                "full"
            },
            self.total_wall_time_s
        );
        let _ = writeln!(
            text,
            "- build: {}",
            if m.release_build {
                "release (no debug assertions)"
            } else {
                "**DEBUG** (debug assertions on)"
            }
        );
        let _ = writeln!(
            text,
            "- machine: {} hardware thread(s) available (std::thread::available_parallelism), {}, {}/{}",
            m.available_parallelism,
            m.cpu_model.as_deref().unwrap_or("CPU model unknown"),
            m.os,
            m.arch
        );
        let load = |load: Option<[f64; 3]>| {
            load.map_or_else(
                || "unknown".to_string(),
                |[one, five, fifteen]| format!("{one:.2} / {five:.2} / {fifteen:.2}"),
            )
        };
        let _ = writeln!(
            text,
            "- load average (1/5/15 min): {} at start, {} at end{}",
            load(m.load_average_at_start),
            load(m.load_average_at_end),
            if m.looks_shared() {
                " — above the core count: other processes were probably running"
            } else {
                ""
            }
        );
        if let Some(cpu) = m.cpu_use {
            let _ = writeln!(
                text,
                "- CPU use over the run (/proc/stat): {:.2} of {} CPUs busy on average; this process {:.2} cores, other processes {:.2} cores",
                cpu.machine_busy_cores, cpu.cpus, cpu.process_cores, cpu.other_cores
            );
        }
        let _ = writeln!(text);
    }

    fn write_rhs(&self, text: &mut String) {
        let r = &self.rhs;
        let _ = writeln!(text, "## 1. Right-hand side\n");
        let _ = writeln!(
            text,
            "Full CR3BP state derivative (`Cr3bp` through `OdeSystem<6>`, Didymos spinning at {:.4} n relative to the synodic frame), swept over {} fixed states ({} near Dimorphos, the rest 0.6–3 km from the barycentre; seed {}); warm-up {:.3} s, at least {:.3} s timed per row in {} samples; evaluations/s and ns/evaluation are means over the row, the best sample is the least disturbed by other processes.\n",
            r.didymos_spin_rate,
            r.points,
            r.points_near_dimorphos,
            r.seed,
            r.warm_up_s,
            r.measure_s,
            super::timing::SAMPLES_PER_MEASUREMENT
        );
        let mut table = Table::new(&[
            ("configuration", Align::Left),
            ("Didymos", Align::Left),
            ("Dimorphos", Align::Left),
            ("evaluations/s", Align::Right),
            ("best sample (evaluations/s)", Align::Right),
            ("ns/evaluation", Align::Right),
            ("× point masses", Align::Right),
        ]);
        for row in &r.state_derivative {
            table.row([
                row.label.to_string(),
                row.didymos_model.to_string(),
                row.dimorphos_model.to_string(),
                si(row.evaluations_per_s),
                si(row.best_sample_evaluations_per_s),
                format!("{:.1}", row.ns_per_evaluation),
                format!("{:.2}", row.cost_relative_to_point_masses),
            ]);
        }
        let _ = write!(text, "{table}");
        let _ = writeln!(
            text,
            "\nBare `GravityModel::acceleration` of each body's model, at the same points in the body's frame:\n"
        );
        let mut table = Table::new(&[
            ("body", Align::Left),
            ("model", Align::Left),
            ("evaluations/s", Align::Right),
            ("best sample (evaluations/s)", Align::Right),
            ("ns/evaluation", Align::Right),
            ("× point mass", Align::Right),
        ]);
        for row in &r.acceleration {
            table.row([
                row.body.to_string(),
                row.model.to_string(),
                si(row.evaluations_per_s),
                si(row.best_sample_evaluations_per_s),
                format!("{:.1}", row.ns_per_evaluation),
                format!("{:.2}", row.cost_relative_to_point_mass),
            ]);
        }
        let _ = write!(text, "{table}");
        let _ = writeln!(text);
    }

    fn write_trajectories(&self, text: &mut String) {
        let t = &self.trajectories;
        let _ = writeln!(text, "## 2. Landing trajectories\n");
        let _ = writeln!(
            text,
            "{} landings at the DART crater (latitude 0°, longitude 90°), speed {}–{} cm/s, impact angle {}–{}°, azimuth 0–360°, restitution {}–{}, nominal rocks Beta({}, {}); seed {}; each propagated {} h with bounces at rtol {:.0e}, atol {:.0e}. One untimed pass per pool, then timed passes, the pools interleaved, for at least {:.3} s each.\n",
            t.count,
            t.speed_range_cm_s[0],
            t.speed_range_cm_s[1],
            t.impact_angle_range_deg[0],
            t.impact_angle_range_deg[1],
            t.restitution_range[0],
            t.restitution_range[1],
            t.rock_beta_alpha_beta[0],
            t.rock_beta_alpha_beta[1],
            t.seed,
            t.span_h,
            t.tolerance_rtol_atol[0],
            t.tolerance_rtol_atol[1],
            t.measure_s,
        );
        let columns = [
            "threads",
            "trajectories timed",
            "wall time (s)",
            "trajectories/s",
            "ms/trajectory",
            "speed-up",
            "best pass (trajectories/s)",
            "best-pass speed-up",
            "control speed-up",
            "control best-pass speed-up",
        ];
        let mut table = Table::new(&columns.map(|c| (c, Align::Right)));
        for pool in &t.pools {
            table.row([
                pool.threads.to_string(),
                pool.timing.operations.to_string(),
                format!("{:.3}", pool.timing.seconds),
                format!("{:.1}", pool.trajectories_per_s),
                format!("{:.3}", pool.ms_per_trajectory),
                format!("{:.2}", pool.speed_up),
                format!("{:.1}", pool.best_pass_trajectories_per_s),
                format!("{:.2}", pool.best_pass_speed_up),
                format!("{:.2}", pool.control_speed_up),
                format!("{:.2}", pool.control_best_pass_speed_up),
            ]);
        }
        let _ = write!(text, "{table}");
        let _ = writeln!(
            text,
            "\nSpeed-ups are relative to the first pool. The control is a CPU-bound kernel ({} independent chains of dependent square roots) timed on the same pools, interleaved with the trajectories: its speed-up is what the cores delivered during the run. Best-pass figures use the fastest single pass, the least disturbed by other processes.",
            super::trajectories::CONTROL_CHAINS
        );
        let _ = writeln!(
            text,
            "\nPer trajectory (mean): {:.1} accepted steps, {:.1} rejected, {:.0} RHS evaluations, {:.0} event-function evaluations, {:.2} impacts on Dimorphos (first touchdown included).",
            t.mean_accepted_steps,
            t.mean_rejected_steps,
            t.mean_rhs_evaluations,
            t.mean_event_evaluations,
            t.mean_bounces
        );
        let outcomes: Vec<String> = t
            .outcomes
            .iter()
            .map(|o| format!("{} {}", o.outcome, o.count))
            .collect();
        let _ = writeln!(text, "Outcomes: {}.", outcomes.join(", "));
        let threads: Vec<String> = t.pools.iter().map(|p| p.threads.to_string()).collect();
        if t.identical_across_threads {
            let _ = writeln!(
                text,
                "Determinism: every trajectory is bit-identical on {} thread(s) (every pass compared with the first).",
                threads.join(" and ")
            );
        } else {
            let _ = writeln!(
                text,
                "**Determinism: {} of {} trajectories DIFFER between {} thread(s).**",
                t.mismatched_trajectories,
                t.count,
                threads.join(" and ")
            );
        }
        let two = t.pools.iter().find(|p| p.threads == 2);
        if let Some(pool) = two
            && pool.speed_up < DEPRESSED_SPEED_UP
        {
            let reason = if self.machine.available_parallelism < 2 {
                "this machine offers fewer than 2 hardware threads.".to_string()
            } else if pool.control_speed_up < DEPRESSED_SPEED_UP {
                format!(
                    "the CPU-bound control reached only {:.2} on the same pool, so the machine did not deliver 2 cores to this process (other processes sharing them, or virtual CPUs not running in parallel){}, and the number says little about the propagation's scaling.",
                    pool.control_speed_up,
                    if self.machine.looks_shared() {
                        " (the load average agrees)"
                    } else {
                        ""
                    }
                )
            } else {
                format!(
                    "the CPU-bound control reached {:.2}, so the loss is in the propagation itself (load balance of a few long trajectories, allocation, memory).",
                    pool.control_speed_up
                )
            };
            let _ = writeln!(
                text,
                "**Note:** the 2-thread speed-up {:.2} is below {DEPRESSED_SPEED_UP}: {reason}",
                pool.speed_up
            );
        }
        let _ = writeln!(text);
    }

    fn write_work_precision(&self, text: &mut String) {
        let w = &self.work_precision;
        let a = &w.approach;
        let _ = writeln!(text, "## 3. Work–precision\n");
        let _ = writeln!(
            text,
            "Ballistic approach arc, no contact: deployment at ({:.1}, {:.1}, {:.1}) m from the barycentre ({:.1} m), velocity ({:.3}, {:.3}, {:.3}) cm/s (synodic), to the first touchdown on Dimorphos after {:.3} h (reference touchdown at latitude {:.2}°, longitude {:.2}°, {:.3} cm/s). The deployment state comes from a backward run from a touchdown at the crater at {:.2} cm/s, impact angle {:.1}°, azimuth {:.1}°. atol = rtol × {:.0e}; reference rtol {:.0e}. Errors are of the located touchdown (time, and the state there) against the reference.\n",
            a.deployment_position_m[0],
            a.deployment_position_m[1],
            a.deployment_position_m[2],
            a.deployment_distance_m,
            a.deployment_velocity_cm_s[0],
            a.deployment_velocity_cm_s[1],
            a.deployment_velocity_cm_s[2],
            a.flight_time_h,
            a.reference_touchdown_latitude_deg,
            a.reference_touchdown_longitude_deg,
            a.reference_touchdown_speed_cm_s,
            a.touchdown_speed_cm_s,
            a.touchdown_impact_angle_deg,
            a.touchdown_azimuth_deg,
            w.atol_over_rtol,
            w.reference_rtol
        );
        let columns = [
            "rtol",
            "atol",
            "accepted",
            "rejected",
            "RHS evaluations",
            "ms/run",
            "touchdown Δt (s)",
            "Δr (m)",
            "Δv (mm/s)",
        ];
        let mut table = Table::new(&columns.map(|c| (c, Align::Right)));
        for row in w.approach_rows.iter().chain([&w.approach_reference]) {
            let reference = std::ptr::eq(row, &w.approach_reference);
            let error = |value: Option<f64>| {
                if reference {
                    "—".to_string()
                } else {
                    optional(value)
                }
            };
            table.row([
                format!(
                    "{:.0e}{}",
                    row.rtol,
                    if reference { " (reference)" } else { "" }
                ),
                format!("{:.0e}", row.atol),
                row.accepted_steps.to_string(),
                row.rejected_steps.to_string(),
                row.rhs_evaluations.to_string(),
                format!("{:.3}", row.ms_per_run),
                error(row.touchdown_time_error_s),
                error(row.position_error_m),
                error(row.velocity_error_mm_s),
            ]);
        }
        let _ = write!(text, "{table}");
        let Some(reference) = &w.bouncing_reference else {
            let _ = writeln!(text, "\n(The sweep with bounces was not run.)");
            return;
        };
        let _ = writeln!(
            text,
            "\nFull landing with bounces: touchdown at the crater at {:.2} cm/s, impact angle {:.1}°, restitution {}, nominal rocks, {} h. Reference (rtol {:.0e}): {} after {} impact(s) at {:.3} h. Touchdown times compared over the impacts after the landing present in both runs.\n",
            w.bouncing_speed_cm_s,
            w.bouncing_impact_angle_deg,
            w.bouncing_restitution,
            w.bouncing_span_h,
            reference.rtol,
            reference.outcome,
            reference.bounces,
            reference.outcome_time_h
        );
        let mut table = Table::new(&[
            ("rtol", Align::Right),
            ("accepted", Align::Right),
            ("rejected", Align::Right),
            ("RHS evaluations", Align::Right),
            ("ms/run", Align::Right),
            ("outcome", Align::Left),
            ("impacts", Align::Right),
            ("same as reference", Align::Left),
            ("common touchdowns", Align::Right),
            ("2nd touchdown Δt (s)", Align::Right),
            ("max touchdown Δt (s)", Align::Right),
            ("final Δr (m)", Align::Right),
        ]);
        for row in w.bouncing_rows.iter().chain([reference]) {
            let is_reference = std::ptr::eq(row, reference);
            let unless_reference = |text: String| {
                if is_reference {
                    "—".to_string()
                } else {
                    text
                }
            };
            table.row([
                format!(
                    "{:.0e}{}",
                    row.rtol,
                    if is_reference { " (reference)" } else { "" }
                ),
                row.accepted_steps.to_string(),
                row.rejected_steps.to_string(),
                row.rhs_evaluations.to_string(),
                format!("{:.3}", row.ms_per_run),
                row.outcome.to_string(),
                row.bounces.to_string(),
                if row.matches_reference {
                    "yes"
                } else {
                    "**no**"
                }
                .to_string(),
                row.common_touchdowns.to_string(),
                unless_reference(optional(row.second_touchdown_time_error_s)),
                unless_reference(optional(row.max_touchdown_time_error_s)),
                unless_reference(format!("{:.2e}", row.final_position_difference_m)),
            ]);
        }
        let _ = write!(text, "{table}");
        let _ = writeln!(text);
    }
}
