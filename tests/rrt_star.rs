//! RRT* end to end through the public API: the paper's experiment on the motocross field
//! against Dijkstra, and paths, costs, determinism and batch runs on synthetic terrains, with
//! the path costs checked by the independent path evaluator.

use std::path::PathBuf;

use roughplan::planners::{
    Batch, BatchSummary, Distance, Energy, Limits, Metric, RrtStarConfig, RrtStarResult, dijkstra,
    path_cost, rrt_star, rrt_star_batch,
};
use roughplan::terrain::nalgebra::Point2;
use roughplan::terrain::{
    ElevationGrid, GridOptions, Heightfield, Interpolation, SyntheticKind, Threads,
    read_point_cloud, synthetic,
};

const PAPER_START: (f64, f64) = (13.8, -4.1);
const PAPER_GOAL: (f64, f64) = (-15.0, 1.25);

fn paper_field() -> Option<Heightfield> {
    let path = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/campinhoremaster3.pcd"
    ));
    if !path.exists() {
        eprintln!("skipping: ../shared/data/campinhoremaster3.pcd not found");
        return None;
    }
    let cloud = read_point_cloud(&path).unwrap();
    // The paper's preprocessing: 0.1 m grid of maximum heights, hole filling, Butterworth
    // smoothing, decimation to 0.3 m.
    let grid = ElevationGrid::from_points_with(&cloud, &GridOptions::paper()).unwrap();
    assert!((grid.resolution() - 0.3).abs() < 1e-12);
    Some(Heightfield::new(grid, Interpolation::Bicubic))
}

fn p(xy: (f64, f64)) -> Point2<f64> {
    Point2::new(xy.0, xy.1)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The paper's Fig. 8 / Table 1 comparison: at 10k iterations the median RRT* distance over 5
/// seeds is at most Dijkstra's on the 0.3 m grid (the paper: 30.12 m against 31.94 m).
#[test]
fn paper_field_rrt_star_median_beats_dijkstra_at_10k_iterations() {
    let Some(field) = paper_field() else { return };
    let (start, goal) = (p(PAPER_START), p(PAPER_GOAL));
    let limits = Limits::none();
    let grid = dijkstra(&field, (start, goal), &Distance, &limits).unwrap();
    assert!(grid.found);
    // Exact goal, so that both planners connect the same two points.
    let config = RrtStarConfig {
        iterations: 10_000,
        goal_radius: 0.0,
        ..Default::default()
    };
    let runs = rrt_star_batch(
        &field,
        (start, goal),
        &Distance,
        &limits,
        &config,
        &Batch::seeds([1, 2, 3, 4, 5]),
    )
    .unwrap();
    let costs: Vec<f64> = runs.iter().map(|r| r.cost).collect();
    let summary = BatchSummary::from_results(&runs);
    println!(
        "paper field, distance: Dijkstra 0.3 m {:.3} m; RRT* 10k iterations, 5 seeds: {:?}, median {:.3} m \
         (q1 {:.3}, q3 {:.3}), median {:.3} s per run, steer {:.3} m, gamma {:.3}",
        grid.cost,
        costs
            .iter()
            .map(|c| (c * 1000.0).round() / 1000.0)
            .collect::<Vec<_>>(),
        summary.cost.unwrap().median,
        summary.cost.unwrap().q1,
        summary.cost.unwrap().q3,
        summary.seconds.unwrap().median,
        runs[0].steer_length,
        runs[0].gamma,
    );
    assert_eq!(summary.found, 5);
    for r in &runs {
        assert_eq!(r.path.last().unwrap().xy(), goal);
        let evaluated = path_cost(&r.path, &field, None, &Distance).unwrap();
        assert!(
            (evaluated - r.cost).abs() <= 1e-9 * r.cost,
            "{evaluated} vs {}",
            r.cost
        );
    }
    let med = median(costs);
    assert!(
        med <= grid.cost,
        "RRT* median {med} > Dijkstra {}",
        grid.cost
    );
    // Far below the straight line's 3D length would be impossible.
    assert!(med >= (goal - start).norm());
}

/// With more iterations the best cost never increases for a fixed seed (the paper's Fig. 8).
#[test]
fn paper_field_cost_decreases_with_iterations() {
    let Some(field) = paper_field() else { return };
    let (start, goal) = (p(PAPER_START), p(PAPER_GOAL));
    let config = RrtStarConfig {
        iterations: 6_000,
        seed: 11,
        history_every: 1_000,
        ..Default::default()
    };
    let r = rrt_star(&field, (start, goal), &Distance, &Limits::none(), &config).unwrap();
    assert_eq!(r.cost_history.len(), 6);
    assert!(
        r.cost_history.windows(2).all(|w| w[1] <= w[0]),
        "{:?}",
        r.cost_history
    );
    println!(
        "paper field, best cost after 1k..6k iterations (seed 11): {:?}",
        r.cost_history
    );
}

fn motocross() -> Heightfield {
    let grid = synthetic(SyntheticKind::Motocross, [38.0, 27.0], 0.3, 3).unwrap();
    Heightfield::new(grid, Interpolation::Bicubic)
}

fn strip(results: Vec<RrtStarResult>) -> Vec<RrtStarResult> {
    results
        .into_iter()
        .map(|r| RrtStarResult { seconds: 0.0, ..r })
        .collect()
}

#[test]
fn motocross_paths_respect_limits_and_cost_what_the_evaluator_says() {
    let field = motocross();
    let (start, goal) = (p(PAPER_START), p(PAPER_GOAL));
    let no_go = vec![
        Point2::new(-2.0, -6.0),
        Point2::new(2.0, -6.0),
        Point2::new(2.0, 3.0),
        Point2::new(-2.0, 3.0),
    ];
    let limits = Limits::new(Some(25.0), vec![no_go]).unwrap();
    let metrics: [&dyn Metric; 2] = [&Distance, &Energy::default()];
    for metric in metrics {
        let config = RrtStarConfig {
            iterations: 4_000,
            seed: 5,
            informed: true,
            ..Default::default()
        };
        let r = rrt_star(&field, (start, goal), metric, &limits, &config).unwrap();
        assert!(r.found, "{}", metric.name());
        assert!(r.informed);
        assert_eq!(r.path[0].xy(), start);
        assert!((r.path.last().unwrap().xy() - goal).norm() <= config.goal_radius);
        for w in r.path.windows(2) {
            assert!(
                limits.segment_allowed(&field, w[0].xy(), w[1].xy()),
                "{}: {} -> {}",
                metric.name(),
                w[0],
                w[1]
            );
        }
        let evaluated = path_cost(&r.path, &field, None, metric).unwrap();
        assert!(
            (evaluated - r.cost).abs() <= 1e-9 * r.cost,
            "{}: {evaluated} vs {}",
            metric.name(),
            r.cost
        );
    }
}

#[test]
fn batch_results_are_identical_on_one_and_two_threads() {
    let field = motocross();
    let (start, goal) = (p(PAPER_START), p(PAPER_GOAL));
    let limits = Limits {
        max_slope_deg: Some(30.0),
        ..Limits::none()
    };
    let config = RrtStarConfig {
        iterations: 2_000,
        keep_tree: true,
        ..Default::default()
    };
    let seeds = [3, 1, 4, 1, 5, 9, 2, 6];
    let one = strip(
        rrt_star_batch(
            &field,
            (start, goal),
            &Distance,
            &limits,
            &config,
            &Batch::seeds(seeds).with_threads(Threads::new(1).unwrap()),
        )
        .unwrap(),
    );
    let two = strip(
        rrt_star_batch(
            &field,
            (start, goal),
            &Distance,
            &limits,
            &config,
            &Batch::seeds(seeds).with_threads(Threads::new(2).unwrap()),
        )
        .unwrap(),
    );
    assert_eq!(one, two);
    // Seeds 1 (positions 1 and 3) give the same run; different seeds differ.
    assert_eq!(one[1], one[3]);
    assert_ne!(one[0].tree, one[1].tree);
}

#[test]
fn flat_terrain_cost_is_close_to_the_straight_line() {
    let field = Heightfield::new(
        synthetic(SyntheticKind::Flat, [20.0, 20.0], 0.5, 0).unwrap(),
        Interpolation::Bicubic,
    );
    let (start, goal) = (Point2::new(2.0, 3.0), Point2::new(18.0, 16.0));
    let config = RrtStarConfig {
        iterations: 10_000,
        goal_radius: 0.0,
        seed: 4,
        ..Default::default()
    };
    let r = rrt_star(&field, (start, goal), &Distance, &Limits::none(), &config).unwrap();
    let straight = (goal - start).norm();
    assert!(r.cost >= straight - 1e-9);
    assert!(r.cost <= 1.02 * straight, "{} vs {straight}", r.cost);
}

#[test]
fn more_iterations_never_cost_more_on_hills() {
    let field = Heightfield::new(
        synthetic(SyntheticKind::Hills, [40.0, 40.0], 0.25, 2).unwrap(),
        Interpolation::Bicubic,
    );
    let (start, goal) = (Point2::new(-17.0, -15.0), Point2::new(16.0, 17.0));
    let limits = Limits {
        max_slope_deg: Some(25.0),
        ..Limits::none()
    };
    let energy = Energy::default();
    let run = |iterations| {
        rrt_star(
            &field,
            (start, goal),
            &energy,
            &limits,
            &RrtStarConfig {
                iterations,
                seed: 9,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let (short, long) = (run(2_000), run(4_000));
    assert!(long.cost <= short.cost);
    assert_eq!(&long.cost_history[..2_000], &short.cost_history[..]);
    assert!(long.cost_history.windows(2).all(|w| w[1] <= w[0]));
}
