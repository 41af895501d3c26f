//! The NLP solvers of the designs: SLSQP (sequential quadratic
//! programming, gradients by forward differences) and COBYLA (linear
//! approximations, no gradients), both the pure-Rust translations of
//! NLopt 2.7.1's (`slsqp`, `cobyla` crates), behind one interface.
//!
//! A problem is a function x ↦ (objective, constraints) with every
//! constraint feasible at ≤ 0, on a box. One evaluation gives the
//! objective and all constraints (a design evaluates them together: one
//! set of propagations), and evaluations are cached by the bits of x, so
//! the solvers' separate calls for the objective and each constraint at
//! the same point cost one evaluation. SLSQP's gradients are forward
//! differences with a fixed step per variable (`steps`), shared between
//! the objective and the constraints.

use std::cell::RefCell;
use std::collections::HashMap;

use super::DesignError;

/// Which NLP solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// SLSQP with forward-difference gradients (the default: fewer
    /// evaluations on the point design, see docs/decisions.md).
    Slsqp,
    /// COBYLA, derivative-free.
    Cobyla,
}

impl Solver {
    /// The name on the command line and in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Solver::Slsqp => "slsqp",
            Solver::Cobyla => "cobyla",
        }
    }
}

/// Stopping and step settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SolverSettings {
    /// The solver.
    pub solver: Solver,
    /// Most evaluations of the problem (each solver stops there).
    pub max_evaluations: usize,
    /// Relative change of the objective at which the solver stops.
    pub objective_tolerance: f64,
    /// Relative change of x at which the solver stops.
    pub step_tolerance: f64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            solver: Solver::Slsqp,
            max_evaluations: 2000,
            objective_tolerance: 1e-7,
            step_tolerance: 1e-7,
        }
    }
}

/// One evaluation of the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The objective.
    pub objective: f64,
    /// The constraints, feasible at ≤ 0.
    pub constraints: Vec<f64>,
}

impl Evaluation {
    /// The largest constraint violation (0 when feasible).
    pub fn max_violation(&self) -> f64 {
        self.constraints.iter().fold(0.0_f64, |m, &c| m.max(c))
    }
}

/// A problem for [`minimize`].
pub struct Problem<'a> {
    /// Box of each variable.
    pub bounds: Vec<(f64, f64)>,
    /// Forward-difference step of each variable (SLSQP).
    pub steps: Vec<f64>,
    /// Number of constraints of every evaluation.
    pub constraint_count: usize,
    /// x ↦ evaluation; an `Err` ends the solve with that error.
    pub evaluate: &'a dyn Fn(&[f64]) -> Result<Evaluation, DesignError>,
}

/// What the solver reports after each iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct Iteration {
    /// Iteration number from 1 (SLSQP: a gradient evaluation; COBYLA: an
    /// evaluation).
    pub iteration: usize,
    /// Evaluations so far.
    pub evaluations: usize,
    /// The objective at the iterate.
    pub objective: f64,
    /// Its largest constraint violation.
    pub max_violation: f64,
    /// |x − previous iterate| in the scaled variables.
    pub step: f64,
}

/// The result of a solve.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SolverReport {
    /// The solver.
    pub solver: Solver,
    /// The solution.
    pub x: Vec<f64>,
    /// Its objective.
    pub objective: f64,
    /// Its largest constraint violation.
    pub max_violation: f64,
    /// Iterations (see [`Iteration::iteration`]).
    pub iterations: usize,
    /// Evaluations of the problem (cache misses, including the finite
    /// differences).
    pub evaluations: usize,
    /// The solver's status.
    pub status: String,
}

struct Cache<'a> {
    problem: &'a Problem<'a>,
    entries: RefCell<HashMap<Vec<u64>, Evaluation>>,
    failure: RefCell<Option<DesignError>>,
    iterations: RefCell<(usize, Option<Vec<f64>>)>,
}

impl Cache<'_> {
    fn get(&self, x: &[f64]) -> Evaluation {
        let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
        if let Some(found) = self.entries.borrow().get(&key) {
            return found.clone();
        }
        let result = if self.failure.borrow().is_some() {
            None
        } else {
            match (self.problem.evaluate)(x) {
                Ok(evaluation) => Some(evaluation),
                Err(error) => {
                    *self.failure.borrow_mut() = Some(error);
                    None
                }
            }
        };
        // After a failure every value is NaN, which stops both solvers.
        let evaluation = result.unwrap_or_else(|| Evaluation {
            objective: f64::NAN,
            constraints: vec![f64::NAN; self.problem.constraint_count],
        });
        self.entries.borrow_mut().insert(key, evaluation.clone());
        evaluation
    }

    fn evaluations(&self) -> usize {
        self.entries.borrow().len()
    }

    /// The forward-difference derivative of `value` along each variable.
    fn gradient(&self, x: &[f64], value: impl Fn(&Evaluation) -> f64, out: &mut [f64]) {
        let centre = value(&self.get(x));
        for (i, slot) in out.iter_mut().enumerate() {
            let (low, high) = self.problem.bounds[i];
            let mut step = self.problem.steps[i];
            if x[i] + step > high && x[i] - step >= low {
                step = -step;
            }
            let mut shifted = x.to_vec();
            shifted[i] += step;
            *slot = (value(&self.get(&shifted)) - centre) / step;
        }
    }

    fn record_iteration(&self, x: &[f64], on_iteration: &dyn Fn(&Iteration)) {
        let evaluation = self.get(x);
        let mut state = self.iterations.borrow_mut();
        let step = state.1.as_ref().map_or(0.0, |previous| {
            previous
                .iter()
                .zip(x)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        });
        state.0 += 1;
        state.1 = Some(x.to_vec());
        on_iteration(&Iteration {
            iteration: state.0,
            evaluations: self.evaluations(),
            objective: evaluation.objective,
            max_violation: evaluation.max_violation(),
            step,
        });
    }
}

/// Minimise `problem` from `x0` with `settings`, calling `on_iteration`
/// after every iteration.
pub fn minimize(
    problem: &Problem<'_>,
    x0: &[f64],
    settings: &SolverSettings,
    on_iteration: &dyn Fn(&Iteration),
) -> Result<SolverReport, DesignError> {
    let n = problem.bounds.len();
    if x0.len() != n || problem.steps.len() != n {
        return Err(DesignError::NoSolution(format!(
            "the start point has {} values, the box {n} and the steps {}",
            x0.len(),
            problem.steps.len()
        )));
    }
    let cache = Cache {
        problem,
        entries: RefCell::new(HashMap::new()),
        failure: RefCell::new(None),
        iterations: RefCell::new((0, None)),
    };
    let x0: Vec<f64> = x0
        .iter()
        .zip(&problem.bounds)
        .map(|(&v, &(low, high))| v.clamp(low, high))
        .collect();
    let (status, x) = match settings.solver {
        Solver::Slsqp => {
            let tolerances = slsqp::StopTols {
                ftol_rel: settings.objective_tolerance,
                xtol_rel: settings.step_tolerance,
                ..slsqp::StopTols::default()
            };
            let objective = |x: &[f64], gradient: Option<&mut [f64]>, _: &mut ()| {
                if let Some(gradient) = gradient {
                    cache.gradient(x, |e| e.objective, gradient);
                    cache.record_iteration(x, on_iteration);
                }
                cache.get(x).objective
            };
            let constraints: Vec<_> = (0..problem.constraint_count)
                .map(|k| {
                    let cache = &cache;
                    move |x: &[f64], gradient: Option<&mut [f64]>, _: &mut ()| {
                        if let Some(gradient) = gradient {
                            cache.gradient(x, |e| e.constraints[k], gradient);
                        }
                        cache.get(x).constraints[k]
                    }
                })
                .collect();
            match slsqp::minimize(
                objective,
                &x0,
                &problem.bounds,
                &constraints,
                (),
                settings.max_evaluations,
                Some(tolerances),
            ) {
                Ok((status, x, _)) => (format!("{status:?}"), x),
                Err((status, x, _)) => (format!("{status:?}"), x),
            }
        }
        Solver::Cobyla => {
            let tolerances = cobyla::StopTols {
                ftol_rel: settings.objective_tolerance,
                xtol_rel: settings.step_tolerance,
                ..cobyla::StopTols::default()
            };
            let objective = |x: &[f64], _: &mut ()| {
                cache.record_iteration(x, on_iteration);
                cache.get(x).objective
            };
            let constraints: Vec<_> = (0..problem.constraint_count)
                .map(|k| {
                    let cache = &cache;
                    // COBYLA's constraints are feasible at ≥ 0.
                    move |x: &[f64], _: &mut ()| -cache.get(x).constraints[k]
                })
                .collect();
            let rho: Vec<f64> = problem
                .bounds
                .iter()
                .map(|(low, high)| 0.1 * (high - low))
                .collect();
            match cobyla::minimize(
                objective,
                &x0,
                &problem.bounds,
                &constraints,
                (),
                settings.max_evaluations,
                cobyla::RhoBeg::Set(rho),
                Some(tolerances),
            ) {
                Ok((status, x, _)) => (format!("{status:?}"), x),
                Err((status, x, _)) => (format!("{status:?}"), x),
            }
        }
    };
    if let Some(error) = cache.failure.borrow_mut().take() {
        return Err(error);
    }
    let evaluation = cache.get(&x);
    if !evaluation.objective.is_finite() {
        return Err(DesignError::NoSolution(format!(
            "{} ended ({status}) at a point without a finite objective",
            settings.solver.as_str()
        )));
    }
    let iterations = cache.iterations.borrow().0;
    Ok(SolverReport {
        solver: settings.solver,
        objective: evaluation.objective,
        max_violation: evaluation.max_violation(),
        x,
        iterations,
        evaluations: cache.evaluations(),
        status,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min (x−3)² + (y+1)² subject to x + y ≥ 3 (i.e. 3 − x − y ≤ 0):
    /// the optimum is (3.5, −0.5), objective 0.5.
    fn quadratic(x: &[f64]) -> Result<Evaluation, DesignError> {
        Ok(Evaluation {
            objective: (x[0] - 3.0).powi(2) + (x[1] + 1.0).powi(2),
            constraints: vec![3.0 - x[0] - x[1]],
        })
    }

    #[test]
    fn both_solvers_find_the_optimum_of_a_constrained_quadratic() {
        let problem = Problem {
            bounds: vec![(-10.0, 10.0), (-10.0, 10.0)],
            steps: vec![1e-7, 1e-7],
            constraint_count: 1,
            evaluate: &quadratic,
        };
        for solver in [Solver::Slsqp, Solver::Cobyla] {
            let settings = SolverSettings {
                solver,
                objective_tolerance: 1e-10,
                step_tolerance: 1e-10,
                ..SolverSettings::default()
            };
            let iterations = RefCell::new(0);
            let report = minimize(&problem, &[0.0, 0.0], &settings, &|_| {
                *iterations.borrow_mut() += 1
            })
            .unwrap();
            assert!((report.x[0] - 3.5).abs() < 1e-4, "{report:?}");
            assert!((report.x[1] + 0.5).abs() < 1e-4, "{report:?}");
            assert!(report.max_violation < 1e-6, "{report:?}");
            assert_eq!(report.iterations, *iterations.borrow());
            assert!(report.iterations > 0 && report.evaluations > 0);
        }
    }

    #[test]
    fn an_evaluation_error_ends_the_solve_with_it() {
        let failing = |_: &[f64]| -> Result<Evaluation, DesignError> {
            Err(DesignError::NoSolution("boom".into()))
        };
        let problem = Problem {
            bounds: vec![(-1.0, 1.0)],
            steps: vec![1e-6],
            constraint_count: 0,
            evaluate: &failing,
        };
        let error = minimize(&problem, &[0.0], &SolverSettings::default(), &|_| {}).unwrap_err();
        assert!(error.to_string().contains("boom"), "{error}");
    }
}
