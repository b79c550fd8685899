//! Simulation speed: 10 s of driving (1200 steps at dt = 1/120 s) with the physics and the
//! kinematic model, on flat ground and on a rough synthetic terrain (smooth hills at 0.2 m,
//! slopes up to about 28 degrees). Throughput is in simulation steps per second: divide by 120
//! for simulated seconds per wall second (the physics runs also pay one second of settling).
//!
//! Short settings: `cargo bench --bench sim -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use roughplan::sim::{SimConfig, SimModel, simulate};
use roughplan::terrain::nalgebra::Point3;
use roughplan::terrain::{ElevationGrid, Heightfield, Interpolation, SyntheticKind, synthetic};

fn rough() -> Heightfield {
    let (n, r) = (101, 0.2);
    let mut h = Vec::with_capacity(n * n);
    for iy in 0..n {
        for ix in 0..n {
            let (x, y) = (ix as f64 * r, iy as f64 * r);
            h.push(
                0.25 * (0.9 * x).sin() * (0.7 * y).cos()
                    + 0.08 * (2.3 * x + 1.1 * y).sin()
                    + 0.03 * (5.1 * x).cos() * (4.3 * y).sin(),
            );
        }
    }
    let grid = ElevationGrid::from_heights(h, n, n, r, [0.0, 0.0]).expect("valid grid");
    Heightfield::new(grid, Interpolation::Bicubic)
}

fn sim(c: &mut Criterion) {
    let flat = Heightfield::new(
        synthetic(SyntheticKind::Flat, [20.0, 20.0], 0.25, 0).expect("valid size"),
        Interpolation::Bilinear,
    );
    let rough = rough();
    let path: Vec<Point3<f64>> = [(2.0, 2.0), (17.0, 4.0), (15.0, 17.0)]
        .iter()
        .map(|&(x, y)| Point3::new(x, y, 0.0))
        .collect();
    let mut group = c.benchmark_group("simulate_10s");
    group.sample_size(10);
    group.throughput(Throughput::Elements(1200));
    for (name, field) in [("flat", &flat), ("rough", &rough)] {
        for (model_name, model) in [
            ("physics", SimModel::Physics),
            ("kinematic", SimModel::Kinematic),
        ] {
            let sim = SimConfig {
                model,
                max_time: 10.0,
                ..SimConfig::default()
            };
            group.bench_with_input(BenchmarkId::new(model_name, name), &sim, |b, sim| {
                b.iter(|| {
                    let r = simulate(field, &path, sim).expect("runs");
                    assert_eq!(r.steps, 1200);
                    black_box(r)
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, sim);
criterion_main!(benches);
