//! Heightfield query benchmarks: height-only and height + gradient queries, bilinear and
//! bicubic, on a synthetic Hills grid of 1024 x 1024 nodes (0.05 m, 51.15 m square), 100k
//! uniformly random query points per iteration (the same points for every variant). Also times
//! building the heightfield (node derivatives) and the paper's preprocessing steps on the grid.
//!
//! Short settings: `cargo bench --bench heightfield -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use roughplan::terrain::nalgebra::Point2;
use roughplan::terrain::{
    ElevationGrid, Heightfield, HoleFill, Interpolation, Smoothing, SyntheticKind, synthetic,
};

const NODES: usize = 1024;
const RESOLUTION: f64 = 0.05;
const QUERIES: usize = 100_000;

fn hills() -> ElevationGrid {
    let side = (NODES - 1) as f64 * RESOLUTION;
    let grid = synthetic(SyntheticKind::Hills, [side, side], RESOLUTION, 1).expect("valid size");
    assert_eq!((grid.nx(), grid.ny()), (NODES, NODES));
    grid
}

fn query_points(grid: &ElevationGrid) -> Vec<Point2<f64>> {
    let b = grid.bounds();
    let mut rng = Pcg64::seed_from_u64(2021);
    (0..QUERIES)
        .map(|_| {
            Point2::new(
                rng.random_range(b.min_x..=b.max_x),
                rng.random_range(b.min_y..=b.max_y),
            )
        })
        .collect()
}

fn queries(c: &mut Criterion) {
    let grid = hills();
    let points = query_points(&grid);
    let mut group = c.benchmark_group("heightfield_hills_1024");
    group.throughput(Throughput::Elements(QUERIES as u64));
    for interpolation in [Interpolation::Bilinear, Interpolation::Bicubic] {
        let field = Heightfield::new(grid.clone(), interpolation);
        let name = format!("{interpolation:?}").to_lowercase();
        group.bench_with_input(BenchmarkId::new("height", &name), &points, |b, pts| {
            b.iter(|| {
                let mut sum = 0.0;
                for &p in pts {
                    sum += field.height(p).unwrap_or(0.0);
                }
                black_box(sum)
            })
        });
        group.bench_with_input(
            BenchmarkId::new("height_and_gradient", &name),
            &points,
            |b, pts| {
                b.iter(|| {
                    let mut sum = 0.0;
                    for &p in pts {
                        if let Some(s) = field.sample(p) {
                            sum += s.height + s.gradient.x + s.gradient.y;
                        }
                    }
                    black_box(sum)
                })
            },
        );
    }
    group.finish();
}

fn grid_steps(c: &mut Criterion) {
    let grid = hills();
    let mut group = c.benchmark_group("grid_1024");
    group.sample_size(10);
    group.throughput(Throughput::Elements((NODES * NODES) as u64));
    for interpolation in [Interpolation::Bilinear, Interpolation::Bicubic] {
        let name = format!("{interpolation:?}").to_lowercase();
        // The grid's copy is made in the untimed set-up.
        group.bench_with_input(BenchmarkId::new("heightfield_new", &name), &grid, |b, g| {
            b.iter_batched(
                || g.clone(),
                |g| black_box(Heightfield::new(g, interpolation)),
                BatchSize::LargeInput,
            )
        });
    }
    group.bench_with_input(
        BenchmarkId::new("smooth", "butterworth_3_0.8"),
        &grid,
        |b, g| b.iter(|| black_box(g.smooth(Smoothing::paper()).expect("valid filter"))),
    );
    // A 200 x 200 node hole in the middle, filled harmonically.
    let mut heights = grid.heights().to_vec();
    for iy in 412..612 {
        for ix in 412..612 {
            heights[iy * NODES + ix] = f64::NAN;
        }
    }
    let holed = ElevationGrid::from_heights(heights, NODES, NODES, RESOLUTION, grid.origin())
        .expect("valid grid");
    group.bench_with_input(
        BenchmarkId::new("fill_holes", "harmonic_200x200"),
        &holed,
        |b, g| {
            b.iter(|| {
                black_box(
                    g.fill_holes(HoleFill::Harmonic {
                        max_hole_cells: None,
                    })
                    .expect("valid method"),
                )
            })
        },
    );
    group.finish();
}

criterion_group!(benches, queries, grid_steps);
criterion_main!(benches);
