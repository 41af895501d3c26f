//! Heat maps of values on a rectilinear grid (γ̃ over speed × angle,
//! minimum speeds over latitude × longitude), with a colour bar, a contour
//! line, overlaid curves and labelled markers; and scatter plots with
//! vertical error bars.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::canvas::{
    self, AXIS_FONT_PX, Area, LABEL_FONT_PX, TITLE_FONT_PX, render, series_colour,
};
use super::{Curve, Figure, PlotError};

/// How values map to colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColourScale {
    /// Linear between the smallest and largest value.
    Linear,
    /// Logarithmic (every value must be positive).
    Log,
}

impl ColourScale {
    /// Logarithmic when `log`, else linear.
    pub fn logarithmic(log: bool) -> ColourScale {
        if log {
            ColourScale::Log
        } else {
            ColourScale::Linear
        }
    }
}

/// Values on a grid: `values[j][i]` at `(x[i], y[j])`; `None` is drawn
/// grey (no value).
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// Column positions, increasing.
    pub x: Vec<f64>,
    /// Row positions, increasing.
    pub y: Vec<f64>,
    /// One row per y, one value per x.
    pub values: Vec<Vec<Option<f64>>>,
}

/// A point drawn on the map with a label beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct MapMarker {
    /// Position in x-axis units.
    pub x: f64,
    /// Position in y-axis units.
    pub y: f64,
    /// Text beside it.
    pub label: String,
}

/// A cloud of unlabelled points drawn over the map (small dots in a series
/// colour), with a legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct MapPoints {
    /// Legend entry.
    pub label: String,
    /// Positions in axis units; those outside the grid's extent are not
    /// drawn.
    pub points: Vec<(f64, f64)>,
    /// Index into the series palette.
    pub colour_index: usize,
}

/// What is drawn over the cells.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMapOptions {
    /// Colour scale.
    pub scale: ColourScale,
    /// Label of the colour bar (with unit).
    pub colour_label: String,
    /// A contour line at this value (white, dashed by segments).
    pub contour: Option<f64>,
    /// Curves in axis units, with a legend.
    pub curves: Vec<Curve>,
    /// Labelled points.
    pub markers: Vec<MapMarker>,
    /// Point clouds.
    pub points: Vec<MapPoints>,
}

/// Width of the colour-bar panel in pixels.
const COLOUR_BAR_PX: u32 = 170;

/// Anchors of the viridis colour map (0 → dark purple, 1 → yellow).
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The colour of `f` in [0, 1] on the viridis map.
fn viridis(f: f64) -> RGBColor {
    let f = f.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f64;
    let k = (f.floor() as usize).min(VIRIDIS.len() - 2);
    let w = f - k as f64;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) * (1.0 - w) + f64::from(q) * w).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Cell edges of grid positions: midway between neighbours, half a step
/// beyond the ends (one position: ±0.5).
fn edges(positions: &[f64]) -> Vec<f64> {
    match positions {
        [] => Vec::new(),
        [only] => vec![only - 0.5, only + 0.5],
        _ => {
            let n = positions.len();
            let mut e = Vec::with_capacity(n + 1);
            e.push(positions[0] - (positions[1] - positions[0]) / 2.0);
            for w in positions.windows(2) {
                e.push((w[0] + w[1]) / 2.0);
            }
            e.push(positions[n - 1] + (positions[n - 1] - positions[n - 2]) / 2.0);
            e
        }
    }
}

/// The value as drawn: its logarithm on a log scale.
fn scaled(value: f64, scale: ColourScale) -> f64 {
    match scale {
        ColourScale::Linear => value,
        ColourScale::Log => value.log10(),
    }
}

/// Line segments of the contour at `level` of the grid (marching squares
/// on the cell centres, linear interpolation of the scaled values).
fn contour_segments(map: &HeatMap, level: f64) -> Vec<[(f64, f64); 2]> {
    let mut segments = Vec::new();
    let value = |i: usize, j: usize| map.values.get(j).and_then(|r| r.get(i)).copied().flatten();
    for j in 0..map.y.len().saturating_sub(1) {
        for i in 0..map.x.len().saturating_sub(1) {
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let Some(v) = corners
                .iter()
                .map(|&(a, b)| value(a, b))
                .collect::<Option<Vec<f64>>>()
            else {
                continue;
            };
            let mut crossings = Vec::new();
            for k in 0..4 {
                let (p, q) = (corners[k], corners[(k + 1) % 4]);
                let (a, b) = (v[k] - level, v[(k + 1) % 4] - level);
                if (a < 0.0) != (b < 0.0) {
                    let w = a / (a - b);
                    let at = |c: (usize, usize)| (map.x[c.0], map.y[c.1]);
                    let (pa, pb) = (at(p), at(q));
                    crossings.push((pa.0 + w * (pb.0 - pa.0), pa.1 + w * (pb.1 - pa.1)));
                }
            }
            match crossings.as_slice() {
                [a, b] => segments.push([*a, *b]),
                [a, b, c, d] => {
                    // A saddle: pair the crossings by the centre's side.
                    let centre = v.iter().sum::<f64>() / 4.0 - level;
                    if (centre < 0.0) == (v[0] - level < 0.0) {
                        segments.push([*a, *d]);
                        segments.push([*b, *c]);
                    } else {
                        segments.push([*a, *b]);
                        segments.push([*c, *d]);
                    }
                }
                _ => {}
            }
        }
    }
    segments
}

/// Draws `map` as coloured cells with a colour bar, the contour, curves and
/// markers of `options`, and writes the PNG. Axis labels carry units.
pub fn heat_map(
    figure: &Figure,
    x_label: &str,
    y_label: &str,
    map: &HeatMap,
    options: &HeatMapOptions,
) -> Result<(), PlotError> {
    if map.x.is_empty() || map.y.is_empty() {
        return Err(PlotError::InvalidData(
            "a heat map needs at least one row and column".into(),
        ));
    }
    if map.values.len() != map.y.len() || map.values.iter().any(|r| r.len() != map.x.len()) {
        return Err(PlotError::InvalidData(format!(
            "{} rows of values for {} y positions of {} columns",
            map.values.len(),
            map.y.len(),
            map.x.len()
        )));
    }
    canvas::check_finite(map.x.iter().chain(&map.y), "grid positions")?;
    let present: Vec<f64> = map.values.iter().flatten().flatten().copied().collect();
    canvas::check_finite(&present, "values")?;
    if options.scale == ColourScale::Log && present.iter().any(|v| *v <= 0.0) {
        return Err(PlotError::InvalidData(
            "a logarithmic colour scale needs positive values".into(),
        ));
    }
    for curve in &options.curves {
        canvas::check_finite(
            curve.points.iter().flat_map(|(x, y)| [x, y]),
            &format!("curve '{}'", curve.label),
        )?;
    }
    let scale = options.scale;
    let (lo, hi) = canvas::extent(present.iter().map(|v| scaled(*v, scale))).unwrap_or((0.0, 1.0));
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    let fraction = |v: f64| (scaled(v, scale) - lo) / (hi - lo);
    let x_edges = edges(&map.x);
    let y_edges = edges(&map.y);
    let x_range = (x_edges[0], x_edges[x_edges.len() - 1]);
    let y_range = (y_edges[0], y_edges[y_edges.len() - 1]);

    render(figure, |root| {
        let (main, bar) = root.split_horizontally(figure.width_px.saturating_sub(COLOUR_BAR_PX));
        let mut chart = ChartBuilder::on(&main)
            .caption(&figure.title, ("sans-serif", TITLE_FONT_PX))
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(80)
            .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .axis_desc_style(("sans-serif", AXIS_FONT_PX))
            .label_style(("sans-serif", LABEL_FONT_PX))
            .x_label_formatter(&canvas::format_tick)
            .y_label_formatter(&canvas::format_tick)
            .draw()?;
        let grey = RGBColor(200, 200, 200);
        let cells = map.values.iter().enumerate().flat_map(|(j, row)| {
            let (x_edges, y_edges) = (&x_edges, &y_edges);
            row.iter().enumerate().map(move |(i, v)| {
                let colour = v.map_or(grey, |v| viridis(fraction(v)));
                Rectangle::new(
                    [(x_edges[i], y_edges[j]), (x_edges[i + 1], y_edges[j + 1])],
                    colour.filled(),
                )
            })
        });
        chart.draw_series(cells)?;
        if let Some(level) = options.contour {
            let segments = contour_segments(
                &HeatMap {
                    values: map
                        .values
                        .iter()
                        .map(|r| r.iter().map(|v| v.map(|v| scaled(v, scale))).collect())
                        .collect(),
                    ..map.clone()
                },
                scaled(level, scale),
            );
            chart
                .draw_series(
                    segments
                        .into_iter()
                        .map(|s| PathElement::new(s.to_vec(), WHITE.stroke_width(3))),
                )?
                .label(format!("contour {}", canvas::format_tick(&level)))
                .legend(|(x, y)| {
                    PathElement::new(
                        vec![(x, y), (x + 20, y)],
                        RGBColor(150, 150, 150).stroke_width(3),
                    )
                });
        }
        for (index, curve) in options.curves.iter().enumerate() {
            let colour = [RGBColor(230, 30, 30), BLACK, RGBColor(255, 140, 0)]
                .get(index)
                .copied()
                .unwrap_or_else(|| series_colour(index));
            chart
                .draw_series(LineSeries::new(
                    curve.points.iter().copied(),
                    colour.stroke_width(2),
                ))?
                .label(&curve.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        for cloud in &options.points {
            canvas::check_finite(cloud.points.iter().flat_map(|p| [&p.0, &p.1]), "points")?;
            let colour = series_colour(cloud.colour_index);
            let (x_range, y_range) = (chart.x_range(), chart.y_range());
            chart
                .draw_series(
                    cloud
                        .points
                        .iter()
                        .filter(|p| x_range.contains(&p.0) && y_range.contains(&p.1))
                        .map(|&p| Circle::new(p, 2, colour.mix(0.6).filled())),
                )?
                .label(&cloud.label)
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
        }
        for marker in &options.markers {
            chart.draw_series(std::iter::once(Circle::new(
                (marker.x, marker.y),
                6,
                WHITE.filled(),
            )))?;
            chart.draw_series(std::iter::once(Circle::new(
                (marker.x, marker.y),
                6,
                BLACK.stroke_width(2),
            )))?;
            // Black text on a white halo: readable on every colour.
            let (px, py) = chart.backend_coord(&(marker.x, marker.y));
            let style = |colour: &RGBColor| {
                ("sans-serif", LABEL_FONT_PX)
                    .into_font()
                    .color(colour)
                    .pos(Pos::new(HPos::Left, VPos::Bottom))
            };
            for (dx, dy) in [
                (-1, 0),
                (1, 0),
                (0, -1),
                (0, 1),
                (-1, -1),
                (1, 1),
                (-1, 1),
                (1, -1),
            ] {
                main.draw(&Text::new(
                    marker.label.clone(),
                    (px + 8 + dx, py - 4 + dy),
                    style(&WHITE),
                ))?;
            }
            main.draw(&Text::new(
                marker.label.clone(),
                (px + 8, py - 4),
                style(&BLACK),
            ))?;
        }
        if options.contour.is_some() || !options.curves.is_empty() || !options.points.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .label_font(("sans-serif", LABEL_FONT_PX))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()?;
        }
        colour_bar(&bar, lo, hi, scale, &options.colour_label)
    })
}

/// The colour bar: the map from `lo` to `hi` (scaled values) with ticks in
/// value units.
fn colour_bar(
    area: &Area<'_>,
    lo: f64,
    hi: f64,
    scale: ColourScale,
    label: &str,
) -> Result<(), PlotError> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(70)
        .margin_bottom(80)
        .margin_right(10)
        .y_label_area_size(100)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    let formatter = move |v: &f64| match scale {
        ColourScale::Linear => canvas::format_tick(v),
        ColourScale::Log => canvas::format_tick(&10f64.powf(*v)),
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .axis_desc_style(("sans-serif", AXIS_FONT_PX))
        .label_style(("sans-serif", LABEL_FONT_PX))
        .y_label_formatter(&formatter)
        .draw()?;
    let steps = 200;
    chart.draw_series((0..steps).map(|k| {
        let (a, b) = (
            lo + (hi - lo) * f64::from(k) / f64::from(steps),
            lo + (hi - lo) * f64::from(k + 1) / f64::from(steps),
        );
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            viridis(f64::from(k) / f64::from(steps - 1)).filled(),
        )
    }))?;
    Ok(())
}

/// Points `(x, y, σ_y)` of one series of an [`error_bar_plot`].
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorBarSeries {
    /// Legend entry.
    pub label: String,
    /// Points with their 1σ vertical error.
    pub points: Vec<(f64, f64, f64)>,
    /// Draw open circles (a second kind of point of the same colour).
    pub hollow: bool,
    /// Palette index of the colour (Tableau 10).
    pub colour_index: usize,
}

/// Points with vertical error bars on a logarithmic x axis and a linear y
/// axis from 0 to 1 (fractions), one colour per series, and an optional
/// labelled vertical line (a threshold).
pub fn error_bar_plot(
    figure: &Figure,
    x_label: &str,
    y_label: &str,
    series: &[ErrorBarSeries],
    vertical: Option<(f64, String)>,
) -> Result<(), PlotError> {
    let xs: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .chain(vertical.iter().map(|v| v.0))
        .collect();
    canvas::check_finite(&xs, "x values")?;
    for s in series {
        canvas::check_finite(
            s.points.iter().flat_map(|(_, y, e)| [y, e]),
            &format!("series '{}'", s.label),
        )?;
    }
    let Some((x_lo, x_hi)) = canvas::extent(xs.iter().copied()) else {
        return Err(PlotError::InvalidData("no points".into()));
    };
    if x_lo <= 0.0 {
        return Err(PlotError::InvalidData(format!(
            "logarithmic x axis needs positive values, smallest is {x_lo}"
        )));
    }
    let (x_lo, x_hi) = (x_lo / 2.0, x_hi * 2.0);
    render(figure, |root| {
        draw_error_bars(
            root,
            figure,
            (x_lo..x_hi).log_scale(),
            (x_label, y_label),
            series,
            vertical.as_ref(),
        )
    })
}

fn draw_error_bars<X>(
    root: &Area<'_>,
    figure: &Figure,
    x_spec: X,
    (x_label, y_label): (&str, &str),
    series: &[ErrorBarSeries],
    vertical: Option<&(f64, String)>,
) -> Result<(), PlotError>
where
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(root)
        .caption(&figure.title, ("sans-serif", TITLE_FONT_PX))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(x_spec, -0.05..1.05)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .axis_desc_style(("sans-serif", AXIS_FONT_PX))
        .label_style(("sans-serif", LABEL_FONT_PX))
        .x_label_formatter(&canvas::format_tick)
        .y_label_formatter(&canvas::format_tick)
        .draw()?;
    for (index, s) in series.iter().enumerate() {
        let colour = series_colour(index);
        chart.draw_series(s.points.iter().map(|&(x, y, e)| {
            PathElement::new(
                vec![(x, (y - e).max(0.0)), (x, (y + e).min(1.0))],
                colour.stroke_width(2),
            )
        }))?;
        chart
            .draw_series(
                s.points
                    .iter()
                    .map(|&(x, y, _)| Circle::new((x, y), 5, colour.filled())),
            )?
            .label(&s.label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, colour.filled()));
    }
    if let Some((x, label)) = vertical {
        let grey = RGBColor(90, 90, 90);
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(*x, -0.05), (*x, 1.05)],
            grey.stroke_width(2),
        )))?;
        chart.draw_series(std::iter::once(Text::new(
            label.clone(),
            (*x, 0.5),
            ("sans-serif", LABEL_FONT_PX)
                .into_font()
                .color(&grey)
                .pos(Pos::new(HPos::Left, VPos::Top)),
        )))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font(("sans-serif", LABEL_FONT_PX))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}
