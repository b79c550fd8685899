//! Profiling driver (not part of the library): RRT* on the flat unit square of
//! `benches/ompl_compare.py` (101² zero heights at 0.01 m, bicubic, (0.1, 0.1) to (0.9, 0.9),
//! goal radius 0.05, steer 0.05, goal bias 0.05, the distance metric as the Python binding
//! passes it), seeds `1..=seeds`.
//! `rrt_profile [iterations] [seeds] [repeats] [tree]` prints, per seed, the cost, the node
//! count and a checksum of the path's bits (with `tree`: of the whole tree's vertices, parents
//! and costs too), then the median time of a run.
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
                let mix = |h: u64, v: u64| h.rotate_left(7) ^ v;
                let mut sum = r.path.iter().fold(0u64, |h, p| {
                    [p.x, p.y, p.z].iter().fold(h, |h, v| mix(h, v.to_bits()))
                });
                if let Some(t) = &r.tree {
                    for ((p, parent), c) in t.vertices.iter().zip(&t.parents).zip(&t.costs) {
                        for v in [p.x, p.y, p.z, *c] {
                            sum = mix(sum, v.to_bits());
                        }
                        sum = mix(sum, parent.map_or(u64::MAX, u64::from));
                    }
                }
                println!(
                    "seed {seed}: cost {:.17} nodes {} path {} checksum {sum:016x}",
                    r.cost,
                    r.nodes,
                    r.path.len()
                );
            }
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "median {:.3} ms of {} runs",
        1e3 * times[times.len() / 2],
        times.len()
    );
}
