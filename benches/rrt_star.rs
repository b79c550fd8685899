//! RRT* benchmarks: 1k, 10k and 100k iterations on the flat unit square (the problem OMPL's
//! RRT* is usually timed on: path length, steer length 0.05) and on synthetic hills with a
//! slope limit; a batch of 8 seeds on 1 and 2 threads. After the criterion groups, a growth
//! check prints time(100k) / time(10k) against the bound of 12. RRT* is O(n log n), but on the
//! flat square the near radius is capped at the steer length for most of a 10k run, so its near
//! sets are half the size of a 100k run's and the ratio exceeds 12 there. On Hills the
//! instructions grow about 10.5x, but a 100k tree misses the L2 cache far more often than a 10k
//! one, so the time ratio lands near 12, on either side depending on the machine's other load.
//! The README's benchmark section has the figures.
//!
//! Group `rrt_star_robot/hills_10k`: the same Hills query at 10k iterations with the 25° slope
//! limit and with the robot's limits (the EspeleoRobô's defaults) instead; the target
//! is at most 3x.
//!
//! Short settings: `cargo bench --bench rrt_star -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;
use std::time::Instant;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group};
use roughplan::planners::{Batch, Distance, Limits, RrtStarConfig, rrt_star, rrt_star_batch};
use roughplan::terrain::nalgebra::Point2;
use roughplan::terrain::{
    ElevationGrid, Heightfield, Interpolation, Robot, SyntheticKind, Threads, synthetic,
};

struct Problem {
    name: &'static str,
    field: Heightfield,
    start: Point2<f64>,
    goal: Point2<f64>,
    limits: Limits,
    config: RrtStarConfig,
}

/// The flat unit square at 0.01 m, (0.1, 0.1) to (0.9, 0.9), goal radius 0.05, steer 0.05.
fn unit_square() -> Problem {
    let n = 101;
    let grid = ElevationGrid::from_heights(vec![0.0; n * n], n, n, 0.01, [0.0, 0.0]).unwrap();
    Problem {
        name: "flat_unit_square",
        field: Heightfield::new(grid, Interpolation::Bicubic),
        start: Point2::new(0.1, 0.1),
        goal: Point2::new(0.9, 0.9),
        limits: Limits::none(),
        config: RrtStarConfig {
            steer_length: Some(0.05),
            goal_radius: 0.05,
            goal_bias: 0.05,
            ..Default::default()
        },
    }
}

/// Synthetic hills, 40 m x 40 m at 0.25 m, corner to corner, slope limit 25 degrees, the
/// default steer length (2 m) and goal radius (0.5 m).
fn hills() -> Problem {
    let grid = synthetic(SyntheticKind::Hills, [40.0, 40.0], 0.25, 7).unwrap();
    Problem {
        name: "hills_slope_limit",
        field: Heightfield::new(grid, Interpolation::Bicubic),
        start: Point2::new(-17.0, -17.0),
        goal: Point2::new(17.0, 17.0),
        limits: Limits {
            max_slope_deg: Some(25.0),
            ..Limits::none()
        },
        config: RrtStarConfig::default(),
    }
}

fn run(p: &Problem, iterations: usize, seed: u64) -> f64 {
    let config = RrtStarConfig {
        iterations,
        seed,
        ..p.config.clone()
    };
    let r = rrt_star(&p.field, (p.start, p.goal), &Distance, &p.limits, &config).unwrap();
    r.cost
}

fn bench_single(c: &mut Criterion) {
    for p in [unit_square(), hills()] {
        let mut group = c.benchmark_group(format!("rrt_star/{}", p.name));
        group.sample_size(10);
        for iterations in [1_000usize, 10_000, 100_000] {
            group.throughput(Throughput::Elements(iterations as u64));
            group.bench_with_input(
                BenchmarkId::from_parameter(iterations),
                &iterations,
                |b, &n| b.iter(|| black_box(run(&p, n, 1))),
            );
        }
        group.finish();
    }
}

fn bench_batch(c: &mut Criterion) {
    let p = hills();
    let seeds: Vec<u64> = (0..8).collect();
    let config = RrtStarConfig {
        iterations: 10_000,
        ..p.config.clone()
    };
    let mut group = c.benchmark_group("rrt_star_batch/hills_8_seeds_10k");
    group.sample_size(10);
    for threads in [1usize, 2] {
        group.bench_with_input(BenchmarkId::new("threads", threads), &threads, |b, &t| {
            let batch = Batch::seeds(seeds.clone()).with_threads(Threads::new(t).unwrap());
            b.iter(|| {
                black_box(
                    rrt_star_batch(
                        &p.field,
                        (p.start, p.goal),
                        &Distance,
                        &p.limits,
                        &config,
                        &batch,
                    )
                    .unwrap(),
                )
            })
        });
    }
    group.finish();
}

fn bench_robot(c: &mut Criterion) {
    let slope = hills();
    let robot = Problem {
        limits: Limits::none()
            .with_robot(Robot::default())
            .expect("valid robot"),
        ..hills()
    };
    let mut group = c.benchmark_group("rrt_star_robot/hills_10k");
    group.sample_size(10);
    group.throughput(Throughput::Elements(10_000));
    for (name, p) in [("slope_25", &slope), ("robot", &robot)] {
        group.bench_function(name, |b| b.iter(|| black_box(run(p, 10_000, 1))));
    }
    group.finish();
}

/// Median of 3 timed runs at 10k and at 100k iterations; prints the ratio and whether it stays
/// within the bound of 12.
fn growth_check() {
    for p in [unit_square(), hills()] {
        let time = |n: usize| {
            let mut t: Vec<f64> = (0..3)
                .map(|seed| {
                    let clock = Instant::now();
                    black_box(run(&p, n, seed));
                    clock.elapsed().as_secs_f64()
                })
                .collect();
            t.sort_by(f64::total_cmp);
            t[1]
        };
        let (t10, t100) = (time(10_000), time(100_000));
        let ratio = t100 / t10;
        println!(
            "growth check {}: 10k {:.1} ms, 100k {:.1} ms, ratio {:.2} ({} 12)",
            p.name,
            1e3 * t10,
            1e3 * t100,
            ratio,
            if ratio <= 12.0 { "<=" } else { "EXCEEDS" }
        );
    }
}

criterion_group!(benches, bench_single, bench_batch, bench_robot);

/// The growth check runs unless a criterion filter is given that does not match
/// `growth_check` (or the benchmarks are only listed).
fn wants_growth_check() -> bool {
    const WITH_VALUE: &[&str] = &[
        "--warm-up-time",
        "--measurement-time",
        "--sample-size",
        "--profile-time",
        "--save-baseline",
        "--baseline",
        "--baseline-lenient",
        "--load-baseline",
        "--output-format",
        "--color",
        "--noise-threshold",
        "--confidence-level",
        "--significance-level",
        "--nresamples",
        "--plotting-backend",
        "--format",
        "--logfile",
    ];
    let mut args = std::env::args().skip(1);
    let mut filters = Vec::new();
    while let Some(a) = args.next() {
        if WITH_VALUE.contains(&a.as_str()) {
            args.next();
        } else if a == "--list" || a == "--test" {
            return false;
        } else if !a.starts_with('-') {
            filters.push(a);
        }
    }
    filters.is_empty() || filters.iter().any(|f| "growth_check".contains(f.as_str()))
}

fn main() {
    benches();
    if wants_growth_check() {
        growth_check();
    }
    Criterion::default().configure_from_args().final_summary();
}
