//! Profiling driver (not part of the library): RRT* on the flat unit square of
//! `benches/ompl_compare.py` (101² zero heights at 0.01 m, bicubic, (0.1, 0.1) to (0.9, 0.9),
//! goal radius 0.05, steer 0.05, goal bias 0.05, the distance metric as the Python binding
//! passes it), seeds `1..=seeds`.
//! `rrt_profile [iterations] [seeds] [repeats] [tree]` prints, per seed, the cost, the node
//! count and a checksum of the path's bits (with `tree`: of the whole tree's vertices, parents
//! and costs too), then the median time of a run.
#[path = "common/rrt_report.rs"]
mod rrt_report;

use nalgebra::Point2;
use roughplan_planners::{Distance, Limits, MetricKind, RrtStarConfig, rrt_star};
use roughplan_terrain::{ElevationGrid, Heightfield, Interpolation};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, d: usize| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let (iterations, seeds, repeats) = (arg(1, 10_000), arg(2, 9), arg(3, 1));
    let keep_tree = args.get(4).is_some_and(|s| s == "tree");
    let n = 101;
    let grid = ElevationGrid::from_heights(vec![0.0; n * n], n, n, 0.01, [0.0, 0.0]).unwrap();
    let field = Heightfield::new(grid, Interpolation::Bicubic);
    let metric = MetricKind::Distance(Distance);
    let (s, g) = (Point2::new(0.1, 0.1), Point2::new(0.9, 0.9));
    let mut times = Vec::new();
    for rep in 0..repeats {
        for seed in 1..=seeds as u64 {
            let config = RrtStarConfig {
                iterations,
                seed,
                steer_length: Some(0.05),
                goal_radius: 0.05,
                goal_bias: 0.05,
                keep_tree,
                ..Default::default()
            };
            let t = std::time::Instant::now();
            let r = rrt_star(&field, (s, g), &metric, &Limits::none(), &config).unwrap();
            times.push(t.elapsed().as_secs_f64());
            if rep == 0 {
                rrt_report::print_run(seed, &r);
            }
        }
    }
    rrt_report::print_median(times);
}
