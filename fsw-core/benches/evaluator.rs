//! Throughput of the flight evaluator against the naive reference, and of
//! the on-board moment and decision computations.
//!
//! `cargo bench -p fsw-core --bench evaluator` prints criterion's estimates
//! and, at the end, the speed-up of the recurrence evaluator over the naive
//! cos(k·arccos t) reference measured in the same run.
#![allow(
    missing_docs,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]

use criterion::{BenchmarkId, Criterion, Throughput};
use fsw_core::SurrogateView;
use fsw_core::moments::moments;
use std::hint::black_box;
use std::time::Duration;
use tables::Measure;
use test_support::{
    SplitMix64 as SplitMix, naive_evaluate, random_point, random_surrogate, to_f32,
};

const GROUP: &str = "surrogate_9in_8out_total_degree_4";

fn evaluation(c: &mut Criterion) {
    let mut rng = SplitMix(42);
    let table64 = random_surrogate(&mut rng, 9, 8, 4, &[Measure::Uniform]);
    let table32 = to_f32(&table64);
    let terms = table64.n_terms;
    let points: Vec<Vec<f64>> = (0..64).map(|_| random_point(&mut rng, &table64)).collect();
    let points32: Vec<Vec<f32>> = points
        .iter()
        .map(|p| p.iter().map(|&v| v as f32).collect())
        .collect();
    let view64 = SurrogateView::of_table(&table64).unwrap();
    let view32 = SurrogateView::of_table(&table32).unwrap();

    let mut group = c.benchmark_group(GROUP);
    group.throughput(Throughput::Elements(1));
    let mut i = 0usize;
    group.bench_function(BenchmarkId::new("recurrence_f64", terms), |b| {
        let mut out = [0.0f64; 8];
        b.iter(|| {
            i = (i + 1) % points.len();
            view64.evaluate(black_box(&points[i]), &mut out).unwrap();
            black_box(out)
        })
    });
    group.bench_function(BenchmarkId::new("recurrence_f32", terms), |b| {
        let mut out = [0.0f32; 8];
        b.iter(|| {
            i = (i + 1) % points.len();
            view32.evaluate(black_box(&points32[i]), &mut out).unwrap();
            black_box(out)
        })
    });
    let mut plan64 = Box::new(fsw_core::EvaluationPlan::<f64>::new());
    plan64.prepare(&view64).unwrap();
    group.bench_function(BenchmarkId::new("planned_f64", terms), |b| {
        let mut out = [0.0f64; 8];
        b.iter(|| {
            i = (i + 1) % points.len();
            plan64
                .evaluate(&view64, black_box(&points[i]), &mut out)
                .unwrap();
            black_box(out)
        })
    });
    let mut plan32 = Box::new(fsw_core::EvaluationPlan::<f32>::new());
    plan32.prepare(&view32).unwrap();
    group.bench_function(BenchmarkId::new("planned_f32", terms), |b| {
        let mut out = [0.0f32; 8];
        b.iter(|| {
            i = (i + 1) % points.len();
            plan32
                .evaluate(&view32, black_box(&points32[i]), &mut out)
                .unwrap();
            black_box(out)
        })
    });
    group.bench_function(BenchmarkId::new("naive_f64", terms), |b| {
        b.iter(|| {
            i = (i + 1) % points.len();
            black_box(naive_evaluate(&table64, black_box(&points[i])))
        })
    });
    group.bench_function(BenchmarkId::new("naive_f32_table", terms), |b| {
        b.iter(|| {
            i = (i + 1) % points.len();
            black_box(naive_evaluate(&table32, black_box(&points[i])))
        })
    });
    group.finish();

    let mut group = c.benchmark_group("moments_9in_8out_total_degree_4");
    group.throughput(Throughput::Elements(1));
    group.bench_function("closed_form_f32", |b| {
        b.iter(|| black_box(moments(black_box(&view32)).unwrap()))
    });
    group.bench_function("closed_form_f64", |b| {
        b.iter(|| black_box(moments(black_box(&view64)).unwrap()))
    });
    group.finish();
}

/// Mean time per iteration (ns) from criterion's saved estimate.
fn mean_ns(group: &str, function: &str, parameter: u16) -> Option<f64> {
    let path = format!(
        "{}/criterion/{group}/{function}/{parameter}/new/estimates.json",
        std::env::var("CARGO_TARGET_DIR").unwrap_or_else(|_| concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../target"
        )
        .into())
    );
    let text = std::fs::read_to_string(path).ok()?;
    let value: serde_json::Value = serde_json::from_str(&text).ok()?;
    value["mean"]["point_estimate"].as_f64()
}

fn main() {
    let mut criterion = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(30)
        .configure_from_args();
    evaluation(&mut criterion);
    criterion.final_summary();

    let terms = random_surrogate(&mut SplitMix(42), 9, 8, 4, &[Measure::Uniform]).n_terms;
    let get = |f: &str| mean_ns(GROUP, f, terms);
    if let (Some(r64), Some(r32), Some(n64), Some(n32)) = (
        get("recurrence_f64"),
        get("recurrence_f32"),
        get("naive_f64"),
        get("naive_f32_table"),
    ) {
        println!("\n{GROUP} ({terms} terms), evaluations per second:");
        println!(
            "  recurrence f64 {:>12.0}   naive {:>10.0}   ratio {:.1}x",
            1e9 / r64,
            1e9 / n64,
            n64 / r64
        );
        println!(
            "  recurrence f32 {:>12.0}   naive {:>10.0}   ratio {:.1}x",
            1e9 / r32,
            1e9 / n32,
            n32 / r32
        );
    }
}
