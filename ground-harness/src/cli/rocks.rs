//! `ground rocks fit`: the Beta distribution of the rock-perturbed normal's
//! tilt for the nominal and flat boulder shapes (model.md §3).

use super::output::plot_error;
use super::{CliError, OutputDir};
use crate::rocks::{FLAT_BOULDER, NOMINAL_BOULDER, fit_rock_beta, plot_fit};
use std::path::PathBuf;

/// Rocks commands.
#[derive(Debug, clap::Subcommand)]
pub enum RocksCommand {
    /// Fit Beta(α, β) to tilt/90° for both boulder shapes, by the method of
    /// moments and by maximum likelihood; write a histogram-and-fit plot and
    /// a CSV/JSON summary per shape.
    Fit(FitArgs),
}

/// Arguments of `ground rocks fit`.
#[derive(Debug, clap::Args)]
pub struct FitArgs {
    /// Projected-area samples per shape (the shipped values use 4,000,000).
    #[arg(long, default_value_t = 400_000)]
    pub samples: usize,
    /// Random seed (the shipped values use 2022).
    #[arg(long, default_value_t = 2022)]
    pub seed: u64,
    /// Output directory (default out/rocks).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run a rocks command.
pub fn run(command: RocksCommand) -> Result<(), CliError> {
    let RocksCommand::Fit(args) = command;
    let out = OutputDir::new(args.out.as_deref(), "rocks")?;
    let mut summary = out.csv("rock_fits.csv")?;
    let summary_path = out.path("rock_fits.csv");
    summary
        .write_record([
            "shape",
            "b_over_a",
            "c_over_a",
            "samples",
            "seed",
            "alpha_mom",
            "alpha_mom_se",
            "beta_mom",
            "beta_mom_se",
            "alpha_mle",
            "alpha_mle_se",
            "beta_mle",
            "beta_mle_se",
            "mean_tilt_deg",
        ])
        .map_err(|e| super::output::csv_error(&summary_path, e))?;
    println!(
        "{:<8} {:>18} {:>18} {:>18} {:>18} {:>10}",
        "shape", "alpha (MoM)", "beta (MoM)", "alpha (MLE)", "beta (MLE)", "mean tilt"
    );
    for (name, shape) in [("nominal", NOMINAL_BOULDER), ("flat", FLAT_BOULDER)] {
        let fit = fit_rock_beta(shape, args.samples, args.seed)
            .map_err(|e| CliError::Argument(format!("--samples {}: {e}", args.samples)))?;
        let plot = out.path(&format!("rock_tilt_{name}.png"));
        plot_fit(&fit, &plot).map_err(|e| plot_error(&plot, e))?;
        let pm = |v: f64, se: f64| format!("{v:.4} ± {se:.4}");
        println!(
            "{name:<8} {:>18} {:>18} {:>18} {:>18} {:>8.2}°",
            pm(fit.alpha_mom, fit.alpha_mom_standard_error),
            pm(fit.beta_mom, fit.beta_mom_standard_error),
            pm(fit.alpha_mle, fit.alpha_mle_standard_error),
            pm(fit.beta_mle, fit.beta_mle_standard_error),
            fit.mean_tilt_deg
        );
        summary
            .write_record([
                name.to_string(),
                shape.b_over_a.to_string(),
                shape.c_over_a.to_string(),
                args.samples.to_string(),
                args.seed.to_string(),
                fit.alpha_mom.to_string(),
                fit.alpha_mom_standard_error.to_string(),
                fit.beta_mom.to_string(),
                fit.beta_mom_standard_error.to_string(),
                fit.alpha_mle.to_string(),
                fit.alpha_mle_standard_error.to_string(),
                fit.beta_mle.to_string(),
                fit.beta_mle_standard_error.to_string(),
                fit.mean_tilt_deg.to_string(),
            ])
            .map_err(|e| super::output::csv_error(&summary_path, e))?;
    }
    summary.flush().map_err(|source| CliError::Io {
        path: summary_path.clone(),
        source,
    })?;
    println!(
        "scenarios carry the method-of-moments values (see rocks::reference); files in {}",
        out.root().display()
    );
    Ok(())
}
