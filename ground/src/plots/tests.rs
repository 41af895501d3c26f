//! Plot tests: each figure is written, decoded with the `png` crate and
//! checked for its pixel size and for drawn content.

use std::fs::File;
use std::io::BufReader;
use std::path::PathBuf;

use super::*;

fn output_path(name: &str) -> PathBuf {
    std::env::temp_dir()
        .join("ground-harness-plots-tests")
        .join(format!("{name}-{}.png", std::process::id()))
}

/// Decodes a PNG and returns (width, height, RGB bytes).
fn decode(path: &PathBuf) -> (u32, u32, Vec<u8>) {
    let file = File::open(path).expect("PNG written");
    let mut reader = png::Decoder::new(BufReader::new(file))
        .read_info()
        .expect("valid PNG header");
    let mut rgb = vec![0; reader.output_buffer_size().expect("buffer size")];
    let info = reader.next_frame(&mut rgb).expect("valid PNG data");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    rgb.truncate(info.buffer_size());
    (info.width, info.height, rgb)
}

/// Number of pixels darker than mid-grey in rows `rows` of an RGB image.
fn dark_pixels(rgb: &[u8], width: u32, rows: std::ops::Range<u32>) -> usize {
    let row_bytes = 3 * width as usize;
    rgb.chunks(row_bytes)
        .skip(rows.start as usize)
        .take((rows.end - rows.start) as usize)
        .flat_map(|row| row.chunks(3))
        .filter(|px| px.iter().map(|&c| u32::from(c)).sum::<u32>() < 3 * 128)
        .count()
}

fn sample_histogram() -> Histogram {
    let bin_edges: Vec<f64> = (0..=18).map(|i| 5.0 * f64::from(i)).collect();
    let heights = bin_edges
        .windows(2)
        .map(|w| {
            let mid = 0.5 * (w[0] + w[1]);
            (mid.to_radians() * 2.0).sin() / 57.3
        })
        .collect();
    Histogram {
        bin_edges,
        heights,
        y_label: "probability density (1/deg)".into(),
        label: "samples".into(),
    }
}

#[test]
fn histogram_png_has_requested_size_and_drawn_title() {
    let path = output_path("histogram");
    let curve = Curve {
        label: "sin 2θ / 57.3".into(),
        points: (0..=90)
            .map(|d| (f64::from(d), (f64::from(d).to_radians() * 2.0).sin() / 57.3))
            .collect(),
    };
    let figure = Figure::new(&path, "Tilt histogram").with_size(640, 480);
    histogram_with_curve(&figure, "tilt (deg)", &sample_histogram(), &[curve]).expect("plot");
    let (width, height, rgb) = decode(&path);
    assert_eq!((width, height), (640, 480));
    // The title is text in the top 45 rows: glyphs make dark pixels there;
    // without a working font the band stays white.
    let title_ink = dark_pixels(&rgb, width, 0..45);
    assert!(title_ink > 50, "title band has {title_ink} dark pixels");
}

#[test]
fn scatter_projections_png_has_requested_size() {
    let path = output_path("projections");
    let bodies = [
        EllipseOutline::body("Dimorphos", [1133.4, 0.0, 0.0], [88.5, 87.0, 58.0], 0.0),
        EllipseOutline::body("Didymos", [-10.6, 0.0, 0.0], [425.5, 424.5, 310.0], 0.3),
    ];
    let points: Vec<[f64; 3]> = (0..50)
        .map(|k| {
            let t = f64::from(k) * 0.1;
            [1133.4 + 60.0 * t.cos(), 90.0 * t.sin(), 5.0 * t]
        })
        .collect();
    let track: Vec<[f64; 3]> = (0..100)
        .map(|k| [2000.0 - 8.0 * f64::from(k), 1.0 * f64::from(k), 0.0])
        .collect();
    let figure = Figure::new(&path, "Final positions, synodic frame").with_size(1500, 520);
    scatter_projections(&figure, &points, &[track], &bodies).expect("plot");
    let (width, height, rgb) = decode(&path);
    assert_eq!((width, height), (1500, 520));
    assert!(dark_pixels(&rgb, width, 40..height) > 500);
}

#[test]
fn line_plot_log_axes_png_has_requested_size() {
    let path = output_path("line");
    let series = [Curve {
        label: "γ".into(),
        points: (1..=100)
            .map(|k| (f64::from(k), 1.0 / f64::from(k).sqrt()))
            .collect(),
    }];
    let options = LineOptions {
        log_x: true,
        log_y: true,
        markers: vec![VerticalMarker {
            x: 10.0,
            label: "touchdown".into(),
        }],
    };
    let figure = Figure::new(&path, "Pseudo-diffusion").with_size(800, 600);
    line_plot(&figure, "time (h)", "γ (-)", &series, &options).expect("plot");
    let (width, height, _) = decode(&path);
    assert_eq!((width, height), (800, 600));
}

#[test]
fn log_axis_rejects_non_positive_values() {
    let series = [Curve {
        label: "bad".into(),
        points: vec![(0.0, 1.0), (1.0, 2.0)],
    }];
    let options = LineOptions {
        log_x: true,
        ..LineOptions::default()
    };
    let figure = Figure::new(output_path("never-written"), "x");
    let result = line_plot(&figure, "t (s)", "y (-)", &series, &options);
    assert!(
        matches!(result, Err(PlotError::InvalidData(_))),
        "{result:?}"
    );
}

#[test]
fn zero_size_is_rejected() {
    let figure = Figure::new(output_path("zero"), "x").with_size(0, 100);
    let result = histogram_with_curve(&figure, "x (m)", &sample_histogram(), &[]);
    assert!(
        matches!(result, Err(PlotError::InvalidSize { .. })),
        "{result:?}"
    );
}

#[test]
fn rotated_outline_is_the_exact_projection() {
    let (a, b, c, yaw) = (3.0_f64, 2.0_f64, 1.0_f64, 0.4_f64);
    let body = EllipseOutline::body("body", [1.0, -2.0, 0.5], [a, b, c], yaw);
    // x–y: every outline vertex lies on the rotated ellipse (to 1e-12).
    for (x, y) in body.outline_m(0, 1) {
        let (dx, dy) = (x - 1.0, y + 2.0);
        let (u, v) = (
            dx * yaw.cos() + dy * yaw.sin(),
            -dx * yaw.sin() + dy * yaw.cos(),
        );
        assert!(((u / a).powi(2) + (v / b).powi(2) - 1.0).abs() < 1e-12);
    }
    // x–z: the silhouette's half-width along x is the support function
    // sqrt(a² cos² + b² sin²) of the rotated ellipse; along z it is c.
    let outline = body.outline_m(0, 2);
    let max_x = outline.iter().map(|p| p.0 - 1.0).fold(f64::MIN, f64::max);
    let max_z = outline.iter().map(|p| p.1 - 0.5).fold(f64::MIN, f64::max);
    let expected = (a * a * yaw.cos().powi(2) + b * b * yaw.sin().powi(2)).sqrt();
    assert!(
        (max_x - expected).abs() < 1e-3 * expected,
        "{max_x} vs {expected}"
    );
    assert!((max_z - c).abs() < 1e-3 * c);
}

#[test]
fn equal_scale_gives_the_same_metres_per_pixel_on_both_axes() {
    let ((x0, x1), (y0, y1)) = projections::equal_scale((0.0, 100.0), (0.0, 10.0), 400, 300);
    let (sx, sy) = ((x1 - x0) / 400.0, (y1 - y0) / 300.0);
    assert!((sx - sy).abs() < 1e-12 * sx);
    assert!(x0 <= 0.0 && x1 >= 100.0 && y0 <= 0.0 && y1 >= 10.0);
}

#[test]
fn tick_labels_are_short() {
    let cases = [
        (0.0, "0"),
        (0.7000000000000001, "0.7"),
        (1000.0, "1000"),
        (-500.0, "-500"),
        (0.0125, "0.0125"),
        (12.5, "12.5"),
        (2.0e-5, "2e-5"),
        (1.5e6, "1.5e6"),
    ];
    for (value, expected) in cases {
        assert_eq!(canvas::format_tick(&value), expected, "{value}");
    }
}

#[test]
fn confidence_outline_is_the_marginal_ellipse() {
    let covariance = [[4.0, 1.5, 0.5], [1.5, 9.0, -2.0], [0.5, -2.0, 1.0]];
    let mean = [10.0, -5.0, 2.0];
    let outline = EllipseOutline::confidence("3σ", mean, covariance, 3.0, 1);
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        // Every vertex satisfies dᵀ (9 C_ij)⁻¹ d = 1 for the 2 × 2 block.
        let (p, q, r) = (
            9.0 * covariance[i][i],
            9.0 * covariance[j][j],
            9.0 * covariance[i][j],
        );
        let det = p * q - r * r;
        for (x, y) in outline.outline_m(i, j) {
            let (dx, dy) = (x - mean[i], y - mean[j]);
            let form = (q * dx * dx - 2.0 * r * dx * dy + p * dy * dy) / det;
            assert!((form - 1.0).abs() < 1e-12, "({i},{j}): {form}");
        }
    }
}
