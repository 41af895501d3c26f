//! Three orthogonal projections (x–y, x–z, y–z) of points and tracks, with
//! ellipsoidal bodies drawn as their projected outlines.

use plotters::prelude::*;

use super::canvas::{
    self, AXIS_FONT_PX, Area, LABEL_FONT_PX, TITLE_FONT_PX, render, series_colour,
};
use super::{Figure, PlotError};

/// An ellipsoid to outline in every panel: a body (centre, semi-axes and a
/// rotation about +z of the body's axes relative to the plot frame, such
/// as Didymos in the synodic frame) or a confidence ellipsoid of a point
/// cloud (centre and n² × covariance).
///
/// Each panel draws the ellipsoid's silhouette, the exact orthogonal
/// projection on that plane: with the shape matrix `S` (for a body
/// `R_z(yaw) diag(a², b², c²) R_z(yaw)ᵀ`), the outline in the (i, j)
/// plane is the ellipse whose shape matrix is the (i, j) sub-block of `S`.
#[derive(Debug, Clone, PartialEq)]
pub struct EllipseOutline {
    /// Legend entry (e.g. `"Dimorphos"`).
    pub label: String,
    /// Centre in the plot frame, m.
    pub centre_m: [f64; 3],
    /// Shape matrix `S` (the ellipsoid is (x − c)ᵀ S⁻¹ (x − c) ≤ 1), m².
    pub shape_m2: [[f64; 3]; 3],
    /// Index into the series palette of the outline's colour; `None` draws
    /// it in the body colour (black).
    pub colour_index: Option<usize>,
}

/// Number of vertices of a drawn outline.
const OUTLINE_VERTICES: usize = 181;

impl EllipseOutline {
    /// A body with semi-axes `semi_axes_m` along its own x, y, z axes,
    /// rotated by `yaw_rad` about +z relative to the plot frame.
    pub fn body(
        label: impl Into<String>,
        centre_m: [f64; 3],
        semi_axes_m: [f64; 3],
        yaw_rad: f64,
    ) -> Self {
        let [a, b, c] = semi_axes_m;
        let (sin, cos) = yaw_rad.sin_cos();
        let (a2, b2) = (a * a, b * b);
        let xy = (a2 - b2) * cos * sin;
        EllipseOutline {
            label: label.into(),
            centre_m,
            shape_m2: [
                [a2 * cos * cos + b2 * sin * sin, xy, 0.0],
                [xy, a2 * sin * sin + b2 * cos * cos, 0.0],
                [0.0, 0.0, c * c],
            ],
            colour_index: None,
        }
    }

    /// The `sigmas`-σ ellipsoid of a Gaussian with mean `mean_m` and
    /// covariance `covariance_m2`, drawn in series colour `colour_index`:
    /// its projection on a plane is the `sigmas`-σ ellipse of the
    /// marginal, since the marginal's covariance is the sub-block.
    pub fn confidence(
        label: impl Into<String>,
        mean_m: [f64; 3],
        covariance_m2: [[f64; 3]; 3],
        sigmas: f64,
        colour_index: usize,
    ) -> Self {
        EllipseOutline {
            label: label.into(),
            centre_m: mean_m,
            shape_m2: covariance_m2.map(|row| row.map(|v| v * sigmas * sigmas)),
            colour_index: Some(colour_index),
        }
    }

    /// Outline in the plane of axes `(i, j)` (0 = x, 1 = y, 2 = z), m.
    pub(super) fn outline_m(&self, i: usize, j: usize) -> Vec<(f64, f64)> {
        let s = self.shape_m2;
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
    let series = [Dots {
        label: None,
        points_m,
        colour: series_colour(0),
    }];
    draw_projections(figure, &series, tracks_m, bodies)
}

/// A labelled set of points of one colour for [`scatter_projections_series`].
#[derive(Debug, Clone, PartialEq)]
pub struct PointSeries {
    /// Legend entry (e.g. `"settled (183)"`).
    pub label: String,
    /// Points, m, in the plot frame.
    pub points_m: Vec<[f64; 3]>,
    /// Index into the Tableau 10 palette (0 blue, 1 orange, 2 green, 3 red,
    /// 4 purple, 5 brown, 6 pink, 7 grey, 8 olive, 9 cyan; cycling).
    pub colour_index: usize,
}

/// As [`scatter_projections`], with several point series, each in its own
/// colour and with a legend entry (in the first panel, with the bodies).
/// Series are drawn in the given order, later ones on top; an empty series
/// still gets its legend entry.
pub fn scatter_projections_series(
    figure: &Figure,
    series: &[PointSeries],
    tracks_m: &[Vec<[f64; 3]>],
    bodies: &[EllipseOutline],
) -> Result<(), PlotError> {
    let dots: Vec<Dots<'_>> = series
        .iter()
        .map(|s| Dots {
            label: Some(&s.label),
            points_m: &s.points_m,
            colour: series_colour(s.colour_index),
        })
        .collect();
    draw_projections(figure, &dots, tracks_m, bodies)
}

/// One colour of dots, labelled or not.
struct Dots<'a> {
    label: Option<&'a str>,
    points_m: &'a [[f64; 3]],
    colour: RGBColor,
}

fn draw_projections(
    figure: &Figure,
    series: &[Dots<'_>],
    tracks_m: &[Vec<[f64; 3]>],
    bodies: &[EllipseOutline],
) -> Result<(), PlotError> {
    let points_m: Vec<[f64; 3]> = series
        .iter()
        .flat_map(|s| s.points_m.iter().copied())
        .collect();
    validate(&points_m, tracks_m, bodies)?;
    render(figure, |root| {
        let body_area = root.titled(&figure.title, ("sans-serif", TITLE_FONT_PX))?;
        let panels = body_area.split_evenly((1, 3));
        for (panel_index, (panel, &(i, j))) in panels.iter().zip(PANELS.iter()).enumerate() {
            draw_panel(
                panel,
                (i, j),
                panel_index == 0,
                (&points_m, series),
                tracks_m,
                bodies,
            )?;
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
            body.centre_m.iter().chain(body.shape_m2.iter().flatten()),
            &format!("body '{}'", body.label),
        )?;
        // A zero semi-axis is a degenerate ellipse (a sample without
        // dispersion): drawn as a line or a point.
        if (0..3).any(|k| body.shape_m2[k][k] < 0.0) {
            return Err(PlotError::InvalidData(format!(
                "body '{}' has a negative squared semi-axis",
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
    (i, j): (usize, usize),
    with_legend: bool,
    (points_m, series): (&[[f64; 3]], &[Dots<'_>]),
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
    let mut labelled = false;
    for dots in series {
        let colour = dots.colour;
        let drawn = chart.draw_series(
            dots.points_m
                .iter()
                .map(|p| Circle::new((pick(p, i), pick(p, j)), 2, colour.filled())),
        )?;
        if let (true, Some(label)) = (with_legend, dots.label) {
            labelled = true;
            drawn
                .label(label)
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
        }
    }
    for (index, body) in bodies.iter().enumerate() {
        let colour = match body.colour_index {
            Some(k) => series_colour(k),
            None if index == 0 => BLACK,
            None => series_colour(3),
        };
        let outline = body.outline_m(i, j);
        let first = outline.first().copied().unwrap_or((0.0, 0.0));
        let degenerate = outline
            .iter()
            .all(|p| (p.0 - first.0).abs() + (p.1 - first.1).abs() == 0.0);
        let series = if degenerate {
            // A point-mass ellipse: a ring marker at its centre.
            chart.draw_series(
                outline
                    .first()
                    .map(|&p| Circle::new(p, 5, colour.stroke_width(2))),
            )?
        } else {
            chart.draw_series(LineSeries::new(outline, colour.stroke_width(2)))?
        };
        if with_legend {
            series.label(&body.label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        }
    }
    if with_legend && (labelled || !bodies.is_empty()) {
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

#[cfg(test)]
mod series_tests {
    use super::*;

    /// Pixels of exactly `colour` in the PNG at `path`.
    fn count_colour(path: &std::path::Path, colour: RGBColor) -> usize {
        let file = std::fs::File::open(path).expect("PNG written");
        let mut reader = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .expect("valid PNG");
        let mut rgb = vec![0; reader.output_buffer_size().expect("buffer size")];
        let info = reader.next_frame(&mut rgb).expect("valid PNG data");
        rgb.truncate(info.buffer_size());
        rgb.chunks(3)
            .filter(|px| px == &[colour.0, colour.1, colour.2])
            .count()
    }

    #[test]
    fn each_series_is_drawn_in_its_own_colour() {
        let path = std::env::temp_dir()
            .join("ground-harness-plots-tests")
            .join(format!("series-{}.png", std::process::id()));
        let ring = |radius: f64| -> Vec<[f64; 3]> {
            (0..40)
                .map(|k| {
                    let t = f64::from(k) * 0.157;
                    [radius * t.cos(), radius * t.sin(), 0.1 * radius * t.sin()]
                })
                .collect()
        };
        let series = [
            PointSeries {
                label: "inner".into(),
                points_m: ring(50.0),
                colour_index: 2,
            },
            PointSeries {
                label: "outer".into(),
                points_m: ring(200.0),
                colour_index: 1,
            },
            PointSeries {
                label: "empty".into(),
                points_m: Vec::new(),
                colour_index: 4,
            },
        ];
        let figure = Figure::new(&path, "Series").with_size(900, 360);
        scatter_projections_series(&figure, &series, &[], &[]).expect("plot");
        let (green, orange, blue) = (series_colour(2), series_colour(1), series_colour(0));
        assert!(count_colour(&path, green) > 100);
        assert!(count_colour(&path, orange) > 100);
        // The single-colour default is not used for labelled series.
        assert_eq!(count_colour(&path, blue), 0);
        // No series, no tracks, no bodies: nothing to draw.
        let empty = [PointSeries {
            label: "none".into(),
            points_m: Vec::new(),
            colour_index: 0,
        }];
        assert!(scatter_projections_series(&figure, &empty, &[], &[]).is_err());
    }
}
