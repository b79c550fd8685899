//! Grid planner benchmarks: Dijkstra, A* and Lazy Theta* corner to corner, and the full cost-to-come field,
//! with the distance metric on synthetic Hills grids of 256², 1024² and 2048² nodes (0.1 m
//! resolution, so 25.5 m to 204.7 m square). Throughput is in grid nodes per second. With a
//! slope limit of 25°, Dijkstra on 256² and 1024²: each run on a freshly built heightfield, so
//! the per-cell slope bounds it builds on the way are in the timing, as for a one-off query.
//!
//! With the robot's limits (the EspeleoRobô's defaults), Dijkstra on 1024² beside the same
//! query without limits, both on a freshly built heightfield per run, 1 m inside the corners (group
//! `grid_robot_hills`): the target is at most 3x.
//!
//! Short settings: `cargo bench --bench grid_planners -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use criterion::{
    BatchSize, BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group, criterion_main,
};
use roughplan::planners::{Distance, Limits, astar, cost_to_come, dijkstra, theta_star};
use roughplan::terrain::nalgebra::{Point2, Vector2};
use roughplan::terrain::{Heightfield, Interpolation, Robot, SyntheticKind, synthetic};

const RESOLUTION: f64 = 0.1;

fn hills(nodes: usize) -> Heightfield {
    let side = (nodes - 1) as f64 * RESOLUTION;
    let grid = synthetic(SyntheticKind::Hills, [side, side], RESOLUTION, 1).expect("valid size");
    assert_eq!((grid.nx(), grid.ny()), (nodes, nodes));
    Heightfield::new(grid, Interpolation::Bicubic)
}

fn corners(field: &Heightfield) -> (Point2<f64>, Point2<f64>) {
    let b = field.bounds();
    (Point2::new(b.min_x, b.min_y), Point2::new(b.max_x, b.max_y))
}

fn grid_planners(c: &mut Criterion) {
    let limits = Limits::none();
    for nodes in [256usize, 1024, 2048] {
        let field = hills(nodes);
        let (start, goal) = corners(&field);
        let mut group = c.benchmark_group("grid_distance_hills");
        group.throughput(Throughput::Elements((nodes * nodes) as u64));
        if nodes > 256 {
            group.sample_size(10).sampling_mode(SamplingMode::Flat);
        }
        group.bench_with_input(
            BenchmarkId::new("dijkstra_corner_to_corner", nodes),
            &field,
            |b, f| {
                b.iter(|| {
                    black_box(
                        dijkstra(f, (start, goal), &Distance, &limits)
                            .expect("valid query")
                            .cost,
                    )
                })
            },
        );
        group.bench_with_input(
            BenchmarkId::new("astar_corner_to_corner", nodes),
            &field,
            |b, f| {
                b.iter(|| {
                    black_box(
                        astar(f, (start, goal), &Distance, &limits)
                            .expect("valid query")
                            .cost,
                    )
                })
            },
        );
        group.bench_with_input(
            BenchmarkId::new("theta_star_corner_to_corner", nodes),
            &field,
            |b, f| {
                b.iter(|| {
                    black_box(
                        theta_star(f, (start, goal), &Distance, &limits)
                            .expect("valid query")
                            .cost,
                    )
                })
            },
        );
        group.bench_with_input(BenchmarkId::new("cost_to_come", nodes), &field, |b, f| {
            b.iter(|| {
                black_box(
                    cost_to_come(f, start, &Distance, &limits)
                        .expect("valid query")
                        .nodes_expanded,
                )
            })
        });
        group.finish();
    }
}

fn grid_planners_slope_limit(c: &mut Criterion) {
    let limits = Limits {
        max_slope_deg: Some(25.0),
        ..Limits::none()
    };
    let mut group = c.benchmark_group("grid_distance_hills_slope_25");
    for nodes in [256usize, 1024] {
        let field = hills(nodes);
        let (start, goal) = corners(&field);
        let grid = field.grid().clone();
        group.throughput(Throughput::Elements((nodes * nodes) as u64));
        if nodes > 256 {
            group.sample_size(10).sampling_mode(SamplingMode::Flat);
        }
        group.bench_with_input(
            BenchmarkId::new("dijkstra_corner_to_corner", nodes),
            &grid,
            |b, g| {
                b.iter_batched(
                    || Heightfield::new(g.clone(), Interpolation::Bicubic),
                    |f| {
                        black_box(
                            dijkstra(&f, (start, goal), &Distance, &limits)
                                .expect("valid query")
                                .cost,
                        )
                    },
                    BatchSize::LargeInput,
                )
            },
        );
    }
    group.finish();
}

fn grid_planners_robot(c: &mut Criterion) {
    let none = Limits::none();
    let robot = Limits::none()
        .with_robot(Robot::default())
        .expect("valid robot");
    let mut group = c.benchmark_group("grid_robot_hills");
    let nodes = 1024usize;
    let field = hills(nodes);
    // 1 m inside the corners: the robot's footprint must fit on the terrain.
    let (start, goal) = corners(&field);
    let (start, goal) = (
        start + Vector2::new(1.0, 1.0),
        goal - Vector2::new(1.0, 1.0),
    );
    let grid = field.grid().clone();
    group.throughput(Throughput::Elements((nodes * nodes) as u64));
    group.sample_size(10).sampling_mode(SamplingMode::Flat);
    for (name, limits) in [("dijkstra_no_limits", &none), ("dijkstra_robot", &robot)] {
        group.bench_with_input(BenchmarkId::new(name, nodes), &grid, |b, g| {
            b.iter_batched(
                || Heightfield::new(g.clone(), Interpolation::Bicubic),
                |f| {
                    black_box(
                        dijkstra(&f, (start, goal), &Distance, limits)
                            .expect("valid query")
                            .cost,
                    )
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    grid_planners,
    grid_planners_slope_limit,
    grid_planners_robot
);
criterion_main!(benches);
