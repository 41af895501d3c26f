//! PNG plots for the harness's reports, drawn with `plotters` on its bitmap
//! backend and encoded with the `png` crate.
//!
//! Text is rendered with plotters' `ab_glyph` backend from a font embedded in
//! the binary (DejaVu Sans, `assets/fonts/`, Bitstream Vera / Arev licence),
//! registered at run time under the family names `sans-serif`, `serif` and
//! `monospace`. A plot therefore never depends on system fonts or on
//! fontconfig and renders the same on every machine. The text backend draws
//! one glyph per character without shaping: combining marks (`γ` followed by
//! U+0303) are not composed, so labels should use precomposed characters or
//! plain names (`gamma~`).
//!
//! Helpers, one per kind of figure the analyses produce:
//! - [`histogram_with_curve`]: a density histogram with overlaid curves
//!   (the rock-tilt fit with its Beta densities);
//! - [`scatter_projections`]: points and tracks in three panels (x–y, x–z,
//!   y–z) with the bodies drawn as projected ellipse outlines, at equal scale
//!   on both axes of each panel (trajectories, Monte Carlo final positions);
//!   [`scatter_projections_series`] draws several labelled point series in
//!   their own colours (final positions by outcome);
//! - [`line_plot`]: curves with optional logarithmic axes and vertical
//!   markers (γ̃ against time, convergence studies);
//! - [`heat_map`]: values on a grid with a colour bar (linear or log), a
//!   contour line, curves and labelled markers (γ̃ maps, minimum-speed
//!   maps); [`error_bar_plot`]: points with vertical error bars on a log x
//!   axis (Monte Carlo fractions against γ̃).
//!
//! Every helper takes a [`Figure`] (output path, title, size in pixels) and
//! axis labels that should carry units, e.g. `"tilt (deg)"`. Input data is
//! checked: non-finite values, empty inputs and non-positive values on a
//! logarithmic axis are reported as [`PlotError::InvalidData`], never drawn
//! silently wrong.

mod canvas;
mod font;
mod heatmap;
mod histogram;
mod line;
mod projections;

#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

pub use heatmap::{
    ColourScale, ErrorBarSeries, HeatMap, HeatMapOptions, MapMarker, MapPoints, error_bar_plot,
    heat_map,
};
pub use histogram::{Curve, Histogram, histogram_with_curve};
pub use line::{LineOptions, VerticalMarker, line_plot};
pub use projections::{
    EllipseOutline, PointSeries, scatter_projections, scatter_projections_series,
};

/// Default figure width in pixels.
pub const DEFAULT_WIDTH_PX: u32 = 1200;
/// Default figure height in pixels.
pub const DEFAULT_HEIGHT_PX: u32 = 800;
/// Largest accepted width or height in pixels (keeps a mistyped size from
/// allocating gigabytes).
pub const MAX_SIDE_PX: u32 = 16_384;

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The embedded font could not be parsed or registered.
    #[error("the embedded plot font could not be registered")]
    Font,
    /// Width or height is zero or above [`MAX_SIDE_PX`].
    #[error("figure size {width_px} x {height_px} px is outside 1..={max} px per side")]
    InvalidSize {
        /// Requested width in pixels.
        width_px: u32,
        /// Requested height in pixels.
        height_px: u32,
        /// Largest accepted side in pixels.
        max: u32,
    },
    /// The data cannot be drawn as asked (empty, non-finite, non-positive on
    /// a logarithmic axis, mismatched lengths); the message says which.
    #[error("invalid plot data: {0}")]
    InvalidData(String),
    /// plotters failed while drawing.
    #[error("drawing failed: {0}")]
    Drawing(String),
    /// The output file could not be created or written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file that was being written.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// PNG encoding failed.
    #[error("PNG encoding of {path} failed: {source}")]
    Png {
        /// The file that was being written.
        path: PathBuf,
        /// The encoder's error.
        source: png::EncodingError,
    },
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for PlotError
{
    fn from(error: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        Self::Drawing(error.to_string())
    }
}

/// Where and how large one PNG figure is, and its title.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Figure {
    /// Output file (PNG). Missing parent directories are created.
    pub path: PathBuf,
    /// Title drawn at the top of the figure.
    pub title: String,
    /// Width in pixels.
    pub width_px: u32,
    /// Height in pixels.
    pub height_px: u32,
}

impl Figure {
    /// A figure of the default size ([`DEFAULT_WIDTH_PX`] ×
    /// [`DEFAULT_HEIGHT_PX`]).
    pub fn new(path: impl AsRef<Path>, title: impl Into<String>) -> Self {
        Self {
            path: path.as_ref().to_path_buf(),
            title: title.into(),
            width_px: DEFAULT_WIDTH_PX,
            height_px: DEFAULT_HEIGHT_PX,
        }
    }

    /// The same figure with another size in pixels.
    #[must_use]
    pub fn with_size(mut self, width_px: u32, height_px: u32) -> Self {
        self.width_px = width_px;
        self.height_px = height_px;
        self
    }
}
