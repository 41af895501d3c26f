//! `ground rocks fit`: the Beta distribution of the rock-perturbed normal's
//! tilt for the nominal and flat boulder shapes (model.md §3).

use super::CliError;
use crate::plots::{self, Curve, Figure, Histogram, PlotError};
use crate::report::Report;
use ground_harness::contact::RockModel;
use ground_harness::rocks::{
    FLAT_BOULDER, MAX_TILT_DEG, NOMINAL_BOULDER, RockFit, fit_rock_beta, tilt_density_per_deg,
};
use std::path::{Path, PathBuf};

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
    /// Replace whatever --out holds (a foreign directory, another
    /// command's result) once this run has finished.
    #[arg(long)]
    pub force: bool,
}

/// Run a rocks command.
pub fn run(command: RocksCommand) -> Result<(), CliError> {
    let RocksCommand::Fit(args) = command;
    let mut report = Report::new(args.out.as_deref(), "rocks", "ground rocks fit", args.force)?;
    let header = [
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
    ];
    println!(
        "{:<8} {:>18} {:>18} {:>18} {:>18} {:>10}",
        "shape", "alpha (MoM)", "beta (MoM)", "alpha (MLE)", "beta (MLE)", "mean tilt"
    );
    let mut rows = Vec::new();
    for (name, shape) in [("nominal", NOMINAL_BOULDER), ("flat", FLAT_BOULDER)] {
        let fit = fit_rock_beta(shape, args.samples, args.seed)
            .map_err(|e| CliError::Argument(format!("--samples {}: {e}", args.samples)))?;
        report.figure(&format!("rock_tilt_{name}.png"), |path| {
            plot_fit(&fit, path)
        })?;
        let pm = |v: f64, se: f64| format!("{v:.4} ± {se:.4}");
        println!(
            "{name:<8} {:>18} {:>18} {:>18} {:>18} {:>8.2}°",
            pm(fit.alpha_mom, fit.alpha_mom_standard_error),
            pm(fit.beta_mom, fit.beta_mom_standard_error),
            pm(fit.alpha_mle, fit.alpha_mle_standard_error),
            pm(fit.beta_mle, fit.beta_mle_standard_error),
            fit.mean_tilt_deg
        );
        rows.push([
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
        ]);
    }
    report.csv("rock_fits.csv", header, rows)?;
    let target = report.target().to_path_buf();
    report.commit()?;
    println!(
        "scenarios carry the method-of-moments values (see rocks::reference); files in {}",
        target.display()
    );
    Ok(())
}

/// Plots the fit: the tilt histogram with the MoM and MLE Beta densities,
/// in 1/deg over the tilt in degrees, as a PNG at `path`.
pub fn plot_fit(fit: &RockFit, path: &Path) -> Result<(), PlotError> {
    let title = format!(
        "Boulder normal tilt, b/a = {:.2}, c/a = {:.2} ({} samples)",
        fit.shape.b_over_a, fit.shape.c_over_a, fit.samples
    );
    let curve = |name: &str, model: RockModel| {
        let points = (0..360)
            .map(|k| (k as f64 + 0.5) * MAX_TILT_DEG / 360.0)
            .map(|t| (t, tilt_density_per_deg(&model, t)))
            .filter(|(_, y)| y.is_finite())
            .collect();
        Curve {
            label: format!("{name}: Beta({:.3}, {:.3})", model.alpha, model.beta),
            points,
        }
    };
    let histogram = Histogram {
        bin_edges: fit.histogram.bin_edges_deg.clone(),
        heights: fit.histogram.density_per_deg.clone(),
        y_label: "probability density (1/deg)".into(),
        label: "projected-area-weighted tilts".into(),
    };
    plots::histogram_with_curve(
        &Figure::new(path, title),
        "tilt of the surface normal from vertical (deg)",
        &histogram,
        &[curve("MoM", fit.mom()), curve("MLE", fit.mle())],
    )
}

#[cfg(test)]
mod tests {
    #![allow(clippy::expect_used)]
    use super::plot_fit;
    use ground_harness::rocks::{NOMINAL_BOULDER, fit_rock_beta};

    #[test]
    fn plot_fit_writes_a_png_of_the_default_size() {
        let fit = fit_rock_beta(NOMINAL_BOULDER, 10_000, 1).expect("fit");
        let path = std::env::temp_dir()
            .join("ground-harness-rocks-tests")
            .join(format!("fit-{}.png", std::process::id()));
        plot_fit(&fit, &path).expect("plot");
        let bytes = std::fs::read(&path).expect("written");
        // PNG signature, then the IHDR chunk with width and height (big-endian).
        assert_eq!(bytes.get(..8), Some(&b"\x89PNG\r\n\x1a\n"[..]));
        assert_eq!(bytes.get(12..16), Some(&b"IHDR"[..]));
        let width = bytes
            .get(16..20)
            .map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]));
        let height = bytes
            .get(20..24)
            .map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]));
        assert_eq!(width, Some(crate::plots::DEFAULT_WIDTH_PX));
        assert_eq!(height, Some(crate::plots::DEFAULT_HEIGHT_PX));
    }
}
