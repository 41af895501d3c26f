//! Three orthogonal projections (x–y, x–z, y–z) of points and tracks, with
//! ellipsoidal bodies drawn as their projected outlines.

use plotters::prelude::*;

use super::canvas::{
    self, AXIS_FONT_PX, Area, LABEL_FONT_PX, TITLE_FONT_PX, render, series_colour,
};
use super::{Figure, PlotError};

/// An ellipsoidal body to outline in every panel: centre, semi-axes and a
/// rotation about +z of the body's axes relative to the plot frame (a
/// body rotating about z, such as Didymos in the synodic frame).
///
/// Each panel draws the body's silhouette, the exact orthogonal projection
/// of the ellipsoid on that plane: with `S = R_z(yaw) diag(a², b², c²)
/// R_z(yaw)ᵀ`, the outline in the (i, j) plane is the ellipse whose shape
/// matrix is the (i, j) sub-block of `S`.
#[derive(Debug, Clone, PartialEq)]
pub struct EllipseOutline {
    /// Legend entry (e.g. `"Dimorphos"`).
    pub label: String,
    /// Centre in the plot frame, m.
    pub centre_m: [f64; 3],
    /// Semi-axes along the body's own x, y, z axes, m.
    pub semi_axes_m: [f64; 3],
    /// Rotation of the body's axes about +z relative to the plot frame, rad.
    pub yaw_rad: f64,
}

/// Number of vertices of a drawn outline.
const OUTLINE_VERTICES: usize = 181;

impl EllipseOutline {
    /// Shape matrix `R_z(yaw) diag(a², b², c²) R_z(yaw)ᵀ`, m².
    fn shape_matrix_m2(&self) -> [[f64; 3]; 3] {
        let [a, b, c] = self.semi_axes_m;
        let (sin, cos) = self.yaw_rad.sin_cos();
        let (a2, b2) = (a * a, b * b);
        let xy = (a2 - b2) * cos * sin;
        [
            [a2 * cos * cos + b2 * sin * sin, xy, 0.0],
            [xy, a2 * sin * sin + b2 * cos * cos, 0.0],
            [0.0, 0.0, c * c],
        ]
    }

    /// Outline in the plane of axes `(i, j)` (0 = x, 1 = y, 2 = z), m.
    pub(super) fn outline_m(&self, i: usize, j: usize) -> Vec<(f64, f64)> {
        let s = self.shape_matrix_m2();
        let entry =
            |r: usize, c: usize| s.get(r).and_then(|row| row.get(c)).copied().unwrap_or(0.0);
        let centre = |k: usize| self.centre_m.get(k).copied().unwrap_or(0.0);
        // Cholesky factor of the 2 × 2 block [[p, r], [r, q]].
        let (p, q, r) = (entry(i, i), entry(j, j), entry(i, j));
        let l11 = p.max(0.0).sqrt();
        let l21 = if l11 > 0.0 { r / l11 } else { 0.0 };
        let l22 = (q - l21 * l21).max(0.0).sqrt();
        (0..OUTLINE_VERTICES)
            .map(|k| {
                let t = std::f64::consts::TAU * (k as f64) / ((OUTLINE_VERTICES - 1) as f64);
                let (sin, cos) = t.sin_cos();
                (centre(i) + l11 * cos, centre(j) + l21 * cos + l22 * sin)
            })
            .collect()
    }
}

const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];
const PANELS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

/// Draws three panels side by side — x–y, x–z and y–z — each with the
/// `points_m` as dots, the `tracks_m` as polylines and the `bodies` as
/// outlines, at the same scale on both axes of a panel so that shapes are
/// not distorted. Coordinates are in metres in whatever frame the caller
/// uses (the title should name it); axes are labelled `x (m)` etc.
pub fn scatter_projections(
    figure: &Figure,
    points_m: &[[f64; 3]],
    tracks_m: &[Vec<[f64; 3]>],
    bodies: &[EllipseOutline],
) -> Result<(), PlotError> {
    validate(points_m, tracks_m, bodies)?;
    render(figure, |root| {
        let body_area = root.titled(&figure.title, ("sans-serif", TITLE_FONT_PX))?;
        let panels = body_area.split_evenly((1, 3));
        for (panel_index, (panel, &(i, j))) in panels.iter().zip(PANELS.iter()).enumerate() {
            draw_panel(panel, i, j, panel_index == 0, points_m, tracks_m, bodies)?;
        }
        Ok(())
    })
}

fn validate(
    points_m: &[[f64; 3]],
    tracks_m: &[Vec<[f64; 3]>],
    bodies: &[EllipseOutline],
) -> Result<(), PlotError> {
    if points_m.is_empty() && tracks_m.iter().all(Vec::is_empty) && bodies.is_empty() {
        return Err(PlotError::InvalidData(
            "nothing to draw: no points, tracks or bodies".into(),
        ));
    }
    canvas::check_finite(points_m.iter().flatten(), "points")?;
    canvas::check_finite(tracks_m.iter().flatten().flatten(), "tracks")?;
    for body in bodies {
        canvas::check_finite(
            body.centre_m
                .iter()
                .chain(&body.semi_axes_m)
                .chain(std::iter::once(&body.yaw_rad)),
            &format!("body '{}'", body.label),
        )?;
        if body.semi_axes_m.iter().any(|&s| s <= 0.0) {
            return Err(PlotError::InvalidData(format!(
                "body '{}' has a non-positive semi-axis",
                body.label
            )));
        }
    }
    Ok(())
}

/// Range of the data in the (i, j) plane, padded by 5 %.
fn panel_extent(
    i: usize,
    j: usize,
    points_m: &[[f64; 3]],
    tracks_m: &[Vec<[f64; 3]>],
    bodies: &[EllipseOutline],
) -> ((f64, f64), (f64, f64)) {
    let pick = |p: &[f64; 3], k: usize| p.get(k).copied().unwrap_or(0.0);
    let data = points_m.iter().chain(tracks_m.iter().flatten());
    let outlines: Vec<(f64, f64)> = bodies.iter().flat_map(|b| b.outline_m(i, j)).collect();
    let xs = data
        .clone()
        .map(|p| pick(p, i))
        .chain(outlines.iter().map(|p| p.0));
    let ys = data.map(|p| pick(p, j)).chain(outlines.iter().map(|p| p.1));
    let (x_lo, x_hi) = canvas::extent(xs).unwrap_or((-1.0, 1.0));
    let (y_lo, y_hi) = canvas::extent(ys).unwrap_or((-1.0, 1.0));
    (
        canvas::pad_range(x_lo, x_hi, 0.05),
        canvas::pad_range(y_lo, y_hi, 0.05),
    )
}

/// Grows the narrower of the two ranges about its centre so that one metre
/// spans the same number of pixels on both axes of a `width_px × height_px`
/// plotting area.
pub(super) fn equal_scale(
    (x_lo, x_hi): (f64, f64),
    (y_lo, y_hi): (f64, f64),
    width_px: u32,
    height_px: u32,
) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (f64::from(width_px.max(1)), f64::from(height_px.max(1)));
    let (dx, dy) = (x_hi - x_lo, y_hi - y_lo);
    let metres_per_px = (dx / w).max(dy / h);
    let (cx, cy) = (0.5 * (x_lo + x_hi), 0.5 * (y_lo + y_hi));
    let (half_x, half_y) = (0.5 * metres_per_px * w, 0.5 * metres_per_px * h);
    ((cx - half_x, cx + half_x), (cy - half_y, cy + half_y))
}

fn draw_panel(
    panel: &Area<'_>,
    i: usize,
    j: usize,
    with_legend: bool,
    points_m: &[[f64; 3]],
    tracks_m: &[Vec<[f64; 3]>],
    bodies: &[EllipseOutline],
) -> Result<(), PlotError> {
    let (x_name, y_name) = (
        AXIS_NAMES.get(i).copied().unwrap_or("?"),
        AXIS_NAMES.get(j).copied().unwrap_or("?"),
    );
    let (x_range, y_range) = panel_extent(i, j, points_m, tracks_m, bodies);
    let builder = || {
        let mut b = ChartBuilder::on(panel);
        b.margin(12).x_label_area_size(50).y_label_area_size(75);
        b
    };
    // Building a chart draws nothing; the first build only measures the
    // plotting area so the ranges can be set to equal scale.
    let (plot_w, plot_h) = builder()
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?
        .plotting_area()
        .dim_in_pixel();
    let ((x0, x1), (y0, y1)) = equal_scale(x_range, y_range, plot_w, plot_h);
    let mut chart = builder().build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(format!("{x_name} (m)"))
        .y_desc(format!("{y_name} (m)"))
        .axis_desc_style(("sans-serif", AXIS_FONT_PX))
        .label_style(("sans-serif", LABEL_FONT_PX))
        .x_label_formatter(&canvas::format_tick)
        .y_label_formatter(&canvas::format_tick)
        .x_labels(6)
        .y_labels(8)
        .draw()?;

    let pick = |p: &[f64; 3], k: usize| p.get(k).copied().unwrap_or(0.0);
    for (index, track) in tracks_m.iter().enumerate() {
        let colour = series_colour(index + 2).mix(0.7);
        chart.draw_series(LineSeries::new(
            track.iter().map(|p| (pick(p, i), pick(p, j))),
            colour.stroke_width(1),
        ))?;
    }
    let point_colour = series_colour(0);
    chart.draw_series(
        points_m
            .iter()
            .map(|p| Circle::new((pick(p, i), pick(p, j)), 2, point_colour.filled())),
    )?;
    for (index, body) in bodies.iter().enumerate() {
        let colour = if index == 0 { BLACK } else { series_colour(3) };
        let series = chart.draw_series(LineSeries::new(
            body.outline_m(i, j),
            colour.stroke_width(2),
        ))?;
        if with_legend {
            series.label(&body.label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        }
    }
    if with_legend && !bodies.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(("sans-serif", LABEL_FONT_PX))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
    }
    Ok(())
}
