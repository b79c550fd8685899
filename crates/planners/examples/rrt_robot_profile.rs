//! Profiling driver (not part of the library): RRT* 10k on the 40 m Hills at 0.25 m (seed 7)
//! of `benches/robot_speed.py`, (−17, −17) to (17, 17), the distance metric, with the 25°
//! slope limit (`slope`) or with the slope limit and the default robot's limits (`robot`),
//! seeds `0..seeds`.
//! `rrt_robot_profile [robot|slope] [seeds] [repeats]` prints, per seed, the cost, the node
//! count and a checksum of the whole tree's bits (vertices, parents, costs), then the median
//! time of a run.
#[path = "common/rrt_report.rs"]
mod rrt_report;

use nalgebra::Point2;
use roughplan_planners::{Distance, Limits, MetricKind, RrtStarConfig, rrt_star};
use roughplan_terrain::{Heightfield, Interpolation, Robot, SyntheticKind, synthetic};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let robot = args.get(1).is_none_or(|s| s != "slope");
    let arg = |i: usize, d: usize| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let (seeds, repeats) = (arg(2, 3), arg(3, 1));
    let grid = synthetic(SyntheticKind::Hills, [40.0, 40.0], 0.25, 7).expect("a valid size");
    let field = Heightfield::new(grid, Interpolation::Bicubic);
    let mut limits = Limits::new(Some(25.0), vec![]).expect("a valid slope limit");
    if robot {
        limits = limits
            .with_robot(Robot::default())
            .expect("the default robot is valid");
    }
    let metric = MetricKind::Distance(Distance);
    let (s, g) = (Point2::new(-17.0, -17.0), Point2::new(17.0, 17.0));
    let mut times = Vec::new();
    for rep in 0..repeats {
        for seed in 0..seeds as u64 {
            let config = RrtStarConfig {
                iterations: 10_000,
                seed,
                keep_tree: true,
                ..Default::default()
            };
            let t = std::time::Instant::now();
            let r = rrt_star(&field, (s, g), &metric, &limits, &config).expect("a plan");
            times.push(t.elapsed().as_secs_f64());
            if rep == 0 {
                rrt_report::print_run(seed, &r);
            }
        }
    }
    rrt_report::print_median(times);
}
