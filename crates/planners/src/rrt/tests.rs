//! Unit tests of RRT*: a naive O(n²) reference implementation as oracle, the tree invariants,
//! monotone costs, determinism, paths, informed sampling and the error paths.

use nalgebra::{Point2, Point3};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use roughplan_terrain::{ElevationGrid, Heightfield, Interpolation, Threads};

use super::planner::Problem;
use super::sampler::{Ellipse, Sampler};
use super::*;
use crate::metric::test_support::Opaque;
use crate::{Combined, Distance, Energy, HeightVariation, Limits, Metric, PlanError, Query, Slope};

/// A rough synthetic terrain, 20 m x 14 m at 0.25 m: hills and a ridge, optionally with a block
/// of unknown nodes.
fn rough(hole: bool, interpolation: Interpolation) -> Heightfield {
    let r = 0.25;
    let (nx, ny) = (81, 57);
    let mut h = Vec::with_capacity(nx * ny);
    for iy in 0..ny {
        for ix in 0..nx {
            let (x, y) = (ix as f64 * r, iy as f64 * r);
            let mut z = 0.8 * (0.45 * x).sin() * (0.6 * y).cos() + 0.3 * (1.3 * x + 0.4 * y).sin();
            z += 1.5 * (-((x - 10.0).powi(2) / 2.0 + (y - 7.0).powi(2) / 8.0)).exp();
            if hole && (30..40).contains(&ix) && (5..20).contains(&iy) {
                z = f64::NAN;
            }
            h.push(z);
        }
    }
    Heightfield::new(
        ElevationGrid::from_heights(h, nx, ny, r, [0.0, 0.0]).unwrap(),
        interpolation,
    )
}

fn flat(size: f64, r: f64) -> Heightfield {
    let n = (size / r).round() as usize + 1;
    Heightfield::new(
        ElevationGrid::from_heights(vec![0.0; n * n], n, n, r, [0.0, 0.0]).unwrap(),
        Interpolation::Bicubic,
    )
}

/// Uphill costs extra, downhill does not: cost(a → b) ≠ cost(b → a).
struct Uphill;
impl Metric for Uphill {
    fn name(&self) -> &str {
        "uphill"
    }
    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        let (ha, hb) = (field.height(a)?, field.height(b)?);
        Some(((b - a).norm_squared() + (hb - ha).powi(2)).sqrt() + 3.0 * (hb - ha).max(0.0))
    }
    fn lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        (b - a).norm() + 3.0 * (b.z - a.z).max(0.0)
    }
    fn planar_rate(&self) -> f64 {
        1.0
    }
}

/// Planar length times the mean gradient norm: no lower bound, no planar rate (like the paper's
/// height variation).
struct Gradient;
impl Metric for Gradient {
    fn name(&self) -> &str {
        "gradient"
    }
    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        let m = nalgebra::center(&a, &b);
        let g = |p| field.gradient(p).map(|g| g.norm());
        Some((b - a).norm() * (g(a)? + g(m)? + g(b)?) / 3.0)
    }
}

/// A broken metric.
struct Negative;
impl Metric for Negative {
    fn name(&self) -> &str {
        "negative"
    }
    fn segment_cost(&self, _: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        Some(-(b - a).norm())
    }
}

fn sloped() -> Limits {
    Limits {
        max_slope_deg: Some(35.0),
        ..Limits::none()
    }
}

fn cfg(iterations: usize, seed: u64) -> RrtStarConfig {
    RrtStarConfig {
        iterations,
        seed,
        steer_length: Some(1.0),
        ..Default::default()
    }
}

/// The textbook O(n²) RRT*: linear nearest and near searches, every candidate's cost computed,
/// cost-to-come recomputed by walking to the root. Same samples (same RNG stream) as the planner.
fn naive<M: Metric>(
    field: &Heightfield,
    start: Point2<f64>,
    goal: Point2<f64>,
    metric: &M,
    limits: &Limits,
    config: &RrtStarConfig,
) -> (Vec<Point2<f64>>, Vec<Option<usize>>, f64) {
    let problem = Problem::new(field, Query::new(start, goal), metric, limits, config).unwrap();
    let (eta, gamma) = (problem.eta, problem.gamma);
    let prepared = limits.prepare().unwrap();
    let mut rng = Pcg64::seed_from_u64(config.seed);
    let sampler = Sampler {
        bounds: field.bounds(),
        check_points: true,
        goal,
        goal_bias: config.goal_bias,
    };
    let mut pts = vec![start];
    let mut parent: Vec<Option<usize>> = vec![None];
    let cost_of = |pts: &[Point2<f64>], parent: &[Option<usize>], mut i: usize| {
        let mut c = 0.0;
        while let Some(p) = parent[i] {
            c += metric.segment_cost(field, pts[p], pts[i]).unwrap();
            i = p;
        }
        c
    };
    let gr2 = config.goal_radius * config.goal_radius;
    let best = |pts: &[Point2<f64>], parent: &[Option<usize>]| {
        (0..pts.len())
            .filter(|&i| (pts[i] - goal).norm_squared() <= gr2)
            .map(|i| cost_of(pts, parent, i))
            .fold(f64::INFINITY, f64::min)
    };
    let k = metric.planar_rate();
    let extend = |target: Point2<f64>,
                  pts: &mut Vec<Point2<f64>>,
                  parent: &mut Vec<Option<usize>>|
     -> bool {
        let (ni, d2) = (0..pts.len())
            .map(|i| (i, (pts[i] - target).norm_squared()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        let d = d2.sqrt();
        if d == 0.0 {
            return false;
        }
        let xn = pts[ni];
        let x = if d <= eta {
            target
        } else {
            xn + (target - xn) * (eta / d)
        };
        if !limits.segment_allowed(field, xn, x) {
            return false;
        }
        let n = (pts.len() + 1) as f64;
        let r = config
            .radius
            .unwrap_or((gamma * (n.ln() / n).sqrt()).min(eta));
        let mut near: Vec<usize> = (0..pts.len())
            .filter(|&i| (pts[i] - x).norm_squared() <= r * r)
            .collect();
        if !near.contains(&ni) {
            near.push(ni);
        }
        let costs: Vec<f64> = (0..pts.len()).map(|i| cost_of(pts, parent, i)).collect();
        let mut best_parent = None;
        let mut best_total = f64::INFINITY;
        for &i in &near {
            let Some(c) = metric.segment_cost(field, pts[i], x) else {
                continue;
            };
            if costs[i] + c < best_total && limits.segment_allowed(field, pts[i], x) {
                best_total = costs[i] + c;
                best_parent = Some(i);
            }
        }
        let Some(p) = best_parent else { return false };
        pts.push(x);
        parent.push(Some(p));
        let new = pts.len() - 1;
        for &i in &near {
            if i == p {
                continue;
            }
            let Some(c) = metric.segment_cost(field, x, pts[i]) else {
                continue;
            };
            if best_total + c < cost_of(pts, parent, i) && limits.segment_allowed(field, x, pts[i])
            {
                parent[i] = Some(new);
            }
        }
        true
    };
    let mut ellipse = None;
    for _ in 0..config.iterations {
        let c = best(&pts, &parent);
        if config.informed && k > 0.0 && c.is_finite() {
            ellipse = Some(Ellipse {
                f1: start,
                f2: goal,
                a: 0.5 * (c / k + config.goal_radius),
            });
        }
        if let Some(t) = sampler.sample(&mut rng, field, &prepared, ellipse.as_ref())
            && extend(t, &mut pts, &mut parent)
        {
            let x = *pts.last().unwrap();
            if config.goal_radius == 0.0
                && !best(&pts, &parent).is_finite()
                && (x - goal).norm() <= eta
            {
                extend(goal, &mut pts, &mut parent);
            }
        }
    }
    let b = best(&pts, &parent);
    (pts, parent, b)
}

fn compare_with_naive<M: Metric>(
    field: &Heightfield,
    metric: &M,
    limits: &Limits,
    config: &RrtStarConfig,
) {
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(18.5, 12.0));
    let config = RrtStarConfig {
        keep_tree: true,
        check_invariants: true,
        ..config.clone()
    };
    let fast = rrt_star(field, (s, g), metric, limits, &config).unwrap();
    let (pts, parents, best) = naive(field, s, g, metric, limits, &config);
    let tree = fast.tree.as_ref().unwrap();
    assert_eq!(
        tree.len(),
        pts.len(),
        "{}: tree sizes differ",
        metric.name()
    );
    for i in 0..pts.len() {
        assert_eq!(
            tree.vertices[i].xy(),
            pts[i],
            "{}: vertex {i}",
            metric.name()
        );
    }
    for i in 0..pts.len() {
        if tree.parents[i].map(|p| p as usize) != parents[i] {
            let (a, b) = (tree.parents[i].unwrap() as usize, parents[i].unwrap());
            let ca = tree.costs[a] + metric.segment_cost(field, pts[a], pts[i]).unwrap();
            let cb = tree.costs[b] + metric.segment_cost(field, pts[b], pts[i]).unwrap();
            panic!(
                "{}: parent of {i}: {a} (total {ca}) vs naive {b} (total {cb}); stored {}",
                metric.name(),
                tree.costs[i]
            );
        }
    }
    if best.is_finite() {
        assert!(
            (fast.cost - best).abs() <= 1e-9 * best,
            "{}: {} vs {best}",
            metric.name(),
            fast.cost
        );
    } else {
        assert!(!fast.found);
    }
}

#[test]
fn matches_a_naive_reference_implementation_vertex_for_vertex() {
    let field = rough(true, Interpolation::Bicubic);
    let limits = sloped();
    for (informed, goal_radius, seed) in [
        (false, 0.5, 1),
        (true, 0.5, 2),
        (false, 0.0, 3),
        (true, 1.0, 4),
    ] {
        let config = RrtStarConfig {
            informed,
            goal_radius,
            goal_bias: 0.1,
            ..cfg(700, seed)
        };
        compare_with_naive(&field, &Distance, &limits, &config);
        compare_with_naive(&field, &Uphill, &limits, &config);
        compare_with_naive(&field, &Gradient, &limits, &config);
    }
    // A fixed radius, and the default γ and η on a field without limits or holes.
    let config = RrtStarConfig {
        radius: Some(1.5),
        ..cfg(500, 5)
    };
    compare_with_naive(
        &rough(false, Interpolation::Bilinear),
        &Uphill,
        &Limits::none(),
        &config,
    );
    let config = RrtStarConfig {
        iterations: 500,
        seed: 6,
        ..Default::default()
    };
    compare_with_naive(
        &rough(false, Interpolation::Bicubic),
        &Distance,
        &Limits::none(),
        &config,
    );
}

#[test]
fn invariants_hold_after_every_iteration_with_limits_and_several_metrics() {
    let field = rough(true, Interpolation::Bicubic);
    let limits = sloped();
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(18.5, 12.0));
    let metrics: [&dyn Metric; 3] = [&Distance, &Uphill, &Gradient];
    for (k, metric) in metrics.into_iter().enumerate() {
        let config = RrtStarConfig {
            check_invariants: true,
            informed: k == 0,
            ..cfg(1500, 10 + k as u64)
        };
        let r = rrt_star(&field, (s, g), metric, &limits, &config).unwrap();
        assert!(r.found, "{}", metric.name());
        assert!(r.nodes > 500);
    }
}

#[test]
fn rewiring_lowers_costs_and_reaches_goal_vertices_in_subtrees() {
    // With many iterations the tree keeps improving goal vertices through rewired ancestors:
    // check that the best cost improves after the first solution and still matches the path.
    let field = rough(false, Interpolation::Bicubic);
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(18.5, 12.0));
    let r = rrt_star(&field, (s, g), &Distance, &Limits::none(), &cfg(4000, 3)).unwrap();
    let first = r
        .cost_history
        .iter()
        .copied()
        .find(|c| c.is_finite())
        .unwrap();
    assert!(
        r.cost < first,
        "no improvement after the first solution: {first} -> {}",
        r.cost
    );
    let along: f64 = r
        .path
        .windows(2)
        .map(|w| Distance.segment_cost(&field, w[0].xy(), w[1].xy()).unwrap())
        .sum();
    assert!((along - r.cost).abs() <= 1e-9 * r.cost);
}

#[test]
fn best_cost_never_increases_and_longer_runs_extend_shorter_ones() {
    let field = rough(true, Interpolation::Bicubic);
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(18.5, 12.0));
    for metric in [&Distance as &dyn Metric, &Uphill] {
        let short = rrt_star(&field, (s, g), metric, &sloped(), &cfg(2000, 8)).unwrap();
        let long = rrt_star(&field, (s, g), metric, &sloped(), &cfg(4000, 8)).unwrap();
        assert_eq!(short.cost_history.len(), 2000);
        assert_eq!(long.cost_history.len(), 4000);
        assert!(
            long.cost_history.windows(2).all(|w| w[1] <= w[0]),
            "history increases"
        );
        assert_eq!(
            &long.cost_history[..2000],
            &short.cost_history[..],
            "the 4k run does not extend the 2k run"
        );
        assert!(long.cost <= short.cost);
        assert_eq!(short.cost, *short.cost_history.last().unwrap());
    }
    // Subsampled history: entries after iterations 100, 200, ...
    let sub = rrt_star(
        &field,
        (s, g),
        &Distance,
        &sloped(),
        &RrtStarConfig {
            history_every: 100,
            ..cfg(2050, 8)
        },
    )
    .unwrap();
    let full = rrt_star(&field, (s, g), &Distance, &sloped(), &cfg(2050, 8)).unwrap();
    assert_eq!(sub.cost_history.len(), 20);
    for (i, c) in sub.cost_history.iter().enumerate() {
        assert_eq!(*c, full.cost_history[(i + 1) * 100 - 1]);
    }
    let none = rrt_star(
        &field,
        (s, g),
        &Distance,
        &sloped(),
        &RrtStarConfig {
            history_every: 0,
            ..cfg(300, 8)
        },
    )
    .unwrap();
    assert!(none.cost_history.is_empty());
}

#[test]
fn same_seed_same_result_other_seed_other_tree() {
    let field = rough(true, Interpolation::Bicubic);
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(18.5, 12.0));
    let config = RrtStarConfig {
        keep_tree: true,
        ..cfg(1500, 21)
    };
    let a = rrt_star(&field, (s, g), &Uphill, &sloped(), &config).unwrap();
    let b = rrt_star(&field, (s, g), &Uphill, &sloped(), &config).unwrap();
    assert_eq!(
        RrtStarResult {
            seconds: 0.0,
            ..a.clone()
        },
        RrtStarResult { seconds: 0.0, ..b }
    );
    let c = rrt_star(
        &field,
        (s, g),
        &Uphill,
        &sloped(),
        &RrtStarConfig { seed: 22, ..config },
    )
    .unwrap();
    assert_ne!(a.tree, c.tree);
}

#[test]
fn paths_start_at_start_end_in_the_goal_region_and_cost_their_segments() {
    let field = rough(true, Interpolation::Bicubic);
    let limits = sloped();
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(18.5, 12.0));
    let metrics: [&dyn Metric; 3] = [&Distance, &Uphill, &Gradient];
    for metric in metrics {
        for goal_radius in [0.0, 0.3, 1.0] {
            let config = RrtStarConfig {
                goal_radius,
                ..cfg(2500, 4)
            };
            let r = rrt_star(&field, (s, g), metric, &limits, &config).unwrap();
            assert!(r.found, "{} radius {goal_radius}", metric.name());
            assert_eq!(r.path[0].xy(), s);
            assert_eq!(r.path[0].z, field.height(s).unwrap());
            let end = r.path.last().unwrap().xy();
            assert!(
                (end - g).norm() <= goal_radius,
                "ends {} m from the goal",
                (end - g).norm()
            );
            if goal_radius == 0.0 {
                assert_eq!(end, g);
            }
            let mut sum = 0.0;
            for w in r.path.windows(2) {
                assert!(
                    limits.segment_allowed(&field, w[0].xy(), w[1].xy()),
                    "segment {} -> {} not allowed",
                    w[0],
                    w[1]
                );
                assert!(
                    (w[1].xy() - w[0].xy()).norm() <= 1.0 + 1e-12,
                    "longer than the steer length"
                );
                assert_eq!(w[1].z, field.height(w[1].xy()).unwrap());
                sum += metric.segment_cost(&field, w[0].xy(), w[1].xy()).unwrap();
            }
            assert!(
                (sum - r.cost).abs() <= 1e-9 * r.cost,
                "{}: {sum} vs {}",
                metric.name(),
                r.cost
            );
            let plan = r.as_plan();
            assert_eq!(
                (plan.cost, plan.found, plan.nodes_expanded, &plan.path),
                (r.cost, true, r.nodes, &r.path)
            );
        }
    }
}

#[test]
fn flat_plane_cost_approaches_the_straight_line() {
    let field = flat(10.0, 0.5);
    let (s, g) = (Point2::new(0.5, 0.5), Point2::new(9.5, 9.0));
    let straight = (g - s).norm();
    for goal_radius in [0.0, 0.2] {
        let config = RrtStarConfig {
            goal_radius,
            ..cfg(6000, 2)
        };
        let r = rrt_star(&field, (s, g), &Distance, &Limits::none(), &config).unwrap();
        assert!(r.cost >= straight - goal_radius - 1e-9);
        assert!(
            r.cost <= 1.03 * straight,
            "{} vs straight {straight}",
            r.cost
        );
    }
}

#[test]
fn informed_is_no_worse_than_plain_over_seeds() {
    let field = rough(false, Interpolation::Bicubic);
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(18.5, 12.0));
    let median = |informed: bool| {
        let mut c: Vec<f64> = (0..5)
            .map(|seed| {
                let config = RrtStarConfig {
                    informed,
                    ..cfg(3000, 100 + seed)
                };
                let r = rrt_star(&field, (s, g), &Distance, &Limits::none(), &config).unwrap();
                assert_eq!(r.informed, informed);
                r.cost
            })
            .collect();
        c.sort_by(f64::total_cmp);
        c[2]
    };
    let (plain, informed) = (median(false), median(true));
    assert!(
        informed <= plain,
        "informed median {informed} > plain {plain}"
    );
}

#[test]
fn informed_falls_back_to_plain_for_metrics_without_planar_rate() {
    let field = rough(false, Interpolation::Bicubic);
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(18.5, 12.0));
    let plain = rrt_star(&field, (s, g), &Gradient, &Limits::none(), &cfg(1000, 1)).unwrap();
    let inf = rrt_star(
        &field,
        (s, g),
        &Gradient,
        &Limits::none(),
        &RrtStarConfig {
            informed: true,
            ..cfg(1000, 1)
        },
    )
    .unwrap();
    assert!(!inf.informed);
    assert_eq!(plain.cost_history, inf.cost_history);
    assert_eq!(plain.path, inf.path);
}

#[test]
fn every_vertex_of_an_informed_run_after_the_first_solution_came_from_the_ellipse() {
    // Goal bias off: after the first solution every sample lies in the current ellipse, so every
    // vertex added later lies within η of it (steering moves towards the sample).
    let field = flat(10.0, 0.5);
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(9.0, 5.0));
    let config = RrtStarConfig {
        informed: true,
        goal_bias: 0.0,
        keep_tree: true,
        ..cfg(3000, 9)
    };
    let r = rrt_star(&field, (s, g), &Distance, &Limits::none(), &config).unwrap();
    let tree = r.tree.unwrap();
    let first = r.cost_history.iter().position(|c| c.is_finite()).unwrap();
    // Vertices are added at most one per iteration (two with the exact goal), so the vertices
    // from index 2 * first + 3 on were all added after the first solution.
    let ellipse = Ellipse {
        f1: s,
        f2: g,
        a: 0.5 * (r.cost_history[first] + config.goal_radius),
    };
    let late = &tree.vertices[(2 * first + 3).min(tree.len())..];
    assert!(late.len() > 500);
    for v in late {
        let p = v.xy();
        let slack = (p - s).norm() + (p - g).norm() - 2.0 * ellipse.a;
        assert!(
            slack <= 2.0 * 1.0 + 1e-9,
            "vertex {p} is {slack} m outside the ellipse"
        );
    }
    // And the later vertices concentrate: most lie inside the ellipse itself.
    let inside = late.iter().filter(|v| ellipse.contains(v.xy())).count();
    assert!(
        inside as f64 > 0.9 * late.len() as f64,
        "{inside} of {}",
        late.len()
    );
}

#[test]
fn start_in_goal_region_gives_a_zero_cost_single_point_path() {
    let field = flat(10.0, 0.5);
    let s = Point2::new(5.0, 5.0);
    let r = rrt_star(
        &field,
        (s, Point2::new(5.2, 5.0)),
        &Distance,
        &Limits::none(),
        &cfg(50, 0),
    )
    .unwrap();
    assert!(r.found);
    assert_eq!(r.cost, 0.0);
    assert_eq!(r.path, vec![Point3::new(5.0, 5.0, 0.0)]);
}

#[test]
fn start_equal_to_an_exact_goal_is_found_at_once() {
    let field = flat(10.0, 0.5);
    let s = Point2::new(3.0, 4.0);
    let config = RrtStarConfig {
        goal_radius: 0.0,
        informed: true,
        check_invariants: true,
        ..cfg(200, 1)
    };
    let r = rrt_star(&field, (s, s), &Distance, &Limits::none(), &config).unwrap();
    assert!(r.found && r.informed);
    assert_eq!((r.cost, r.path.len()), (0.0, 1));
    assert!(r.cost_history.iter().all(|&c| c == 0.0));
}

#[test]
fn an_unreachable_goal_is_not_an_error() {
    // A full-height band of unknown nodes cuts the terrain in two.
    let (nx, ny, r) = (41, 21, 0.25);
    let h: Vec<f64> = (0..nx * ny)
        .map(|k| {
            if (18..22).contains(&(k % nx)) {
                f64::NAN
            } else {
                0.0
            }
        })
        .collect();
    let field = Heightfield::new(
        ElevationGrid::from_heights(h, nx, ny, r, [0.0, 0.0]).unwrap(),
        Interpolation::Bicubic,
    );
    let config = RrtStarConfig {
        keep_tree: true,
        check_invariants: true,
        ..cfg(800, 1)
    };
    let res = rrt_star(
        &field,
        (Point2::new(1.0, 2.5), Point2::new(9.0, 2.5)),
        &Distance,
        &Limits::none(),
        &config,
    )
    .unwrap();
    assert!(!res.found);
    assert!(res.path.is_empty());
    assert_eq!(res.cost, f64::INFINITY);
    assert!(res.cost_history.iter().all(|c| c.is_infinite()));
    let tree = res.tree.unwrap();
    assert!(tree.vertices.iter().all(|v| v.x < 18.0 * r));
    assert_eq!(tree.parent_indices()[0], -1);
    assert!(res.nodes > 100);
}

#[test]
fn tree_output_is_consistent() {
    let field = rough(true, Interpolation::Bicubic);
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(18.5, 12.0));
    let r = rrt_star(
        &field,
        (s, g),
        &Uphill,
        &sloped(),
        &RrtStarConfig {
            keep_tree: true,
            ..cfg(1000, 2)
        },
    )
    .unwrap();
    let t = r.tree.unwrap();
    assert_eq!(t.len(), r.nodes);
    assert_eq!(t.parents[0], None);
    assert_eq!(t.costs[0], 0.0);
    for i in 1..t.len() {
        let p = t.parents[i].unwrap() as usize;
        let c = Uphill
            .segment_cost(&field, t.vertices[p].xy(), t.vertices[i].xy())
            .unwrap();
        assert!((t.costs[p] + c - t.costs[i]).abs() <= 1e-9 * t.costs[i].max(1.0));
        assert_eq!(t.parent_indices()[i], p as i64);
    }
    assert!(
        rrt_star(&field, (s, g), &Uphill, &sloped(), &cfg(100, 2))
            .unwrap()
            .tree
            .is_none()
    );
}

#[test]
fn time_budget_stops_the_run() {
    let field = flat(10.0, 0.5);
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(9.0, 9.0));
    let config = RrtStarConfig {
        iterations: 0,
        time_budget: Some(0.05),
        ..Default::default()
    };
    let r = rrt_star(&field, (s, g), &Distance, &Limits::none(), &config).unwrap();
    assert!(r.seconds >= 0.05 && r.seconds < 2.0, "{}", r.seconds);
    assert!(r.iterations > 10);
    // Both limits: whichever comes first (here the iteration count).
    let config = RrtStarConfig {
        iterations: 10,
        time_budget: Some(100.0),
        ..Default::default()
    };
    assert_eq!(
        rrt_star(&field, (s, g), &Distance, &Limits::none(), &config)
            .unwrap()
            .iterations,
        10
    );
}

#[test]
fn defaults_follow_the_reference_code() {
    let field = flat(10.0, 0.5);
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(9.0, 9.0));
    let config = RrtStarConfig {
        iterations: 10,
        ..Default::default()
    };
    let r = rrt_star(&field, (s, g), &Distance, &Limits::none(), &config).unwrap();
    assert!((r.steer_length - 10.0 / 20.0).abs() < 1e-12);
    let gamma = 2.0 * 1.5f64.sqrt() * (100.0 / std::f64::consts::PI).sqrt();
    assert!((r.gamma - gamma).abs() < 1e-9);
    // With a hole, the free area (and γ) shrinks by the unknown cells' share.
    let holed = rough(true, Interpolation::Bicubic);
    let r = rrt_star(&holed, (s, g), &Distance, &Limits::none(), &config).unwrap();
    let b = holed.bounds();
    let known_cells = (0..56)
        .flat_map(|iy| (0..80).map(move |ix| (ix, iy)))
        .filter(|&(ix, iy)| holed.cell_is_known(ix, iy))
        .count();
    let area = known_cells as f64 * 0.0625;
    assert!(area < b.width() * b.height());
    assert!((r.gamma - 2.0 * 1.5f64.sqrt() * (area / std::f64::consts::PI).sqrt()).abs() < 1e-9);
}

#[test]
fn bad_input_is_an_error_naming_the_value() {
    let field = rough(true, Interpolation::Bicubic);
    let ok = Point2::new(1.0, 1.0);
    let run = |s: Point2<f64>, g: Point2<f64>, c: &RrtStarConfig| {
        rrt_star(&field, (s, g), &Distance, &sloped(), c)
    };
    let which = |e: PlanError| match e {
        PlanError::InvalidEndpoint { which, .. } => which,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        which(run(Point2::new(-5.0, 1.0), ok, &cfg(10, 0)).unwrap_err()),
        "start"
    );
    assert_eq!(
        which(run(ok, Point2::new(f64::NAN, 1.0), &cfg(10, 0)).unwrap_err()),
        "goal"
    );
    // A node of the hole.
    assert_eq!(
        which(run(ok, Point2::new(8.5, 3.0), &cfg(10, 0)).unwrap_err()),
        "goal"
    );
    let e = run(
        ok,
        Point2::new(18.0, 12.0),
        &RrtStarConfig {
            goal_bias: 1.5,
            ..cfg(10, 0)
        },
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            PlanError::InvalidParameter {
                name: "goal_bias",
                ..
            }
        ),
        "{e}"
    );
    let e = rrt_star(
        &field,
        (ok, Point2::new(18.0, 12.0)),
        &Negative,
        &Limits::none(),
        &cfg(50, 0),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            PlanError::InvalidParameter {
                name: "segment cost",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn batch_matches_single_runs_whatever_the_thread_count() {
    let field = rough(true, Interpolation::Bicubic);
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(18.5, 12.0));
    let config = cfg(800, 0);
    let seeds = [5, 1, 9, 3, 7];
    let strip = |v: Vec<RrtStarResult>| {
        v.into_iter()
            .map(|r| RrtStarResult { seconds: 0.0, ..r })
            .collect::<Vec<_>>()
    };
    let one = strip(
        rrt_star_batch(
            &field,
            (s, g),
            &Uphill,
            &sloped(),
            &config,
            &Batch::seeds(seeds).with_threads(Threads::new(1).unwrap()),
        )
        .unwrap(),
    );
    let two = strip(
        rrt_star_batch(
            &field,
            (s, g),
            &Uphill,
            &sloped(),
            &config,
            &Batch::seeds(seeds).with_threads(Threads::new(2).unwrap()),
        )
        .unwrap(),
    );
    let all = strip(
        rrt_star_batch(
            &field,
            (s, g),
            &Uphill,
            &sloped(),
            &config,
            &Batch::seeds(seeds),
        )
        .unwrap(),
    );
    assert_eq!(one, two);
    assert_eq!(one, all);
    for (r, &seed) in one.iter().zip(&seeds) {
        let single = rrt_star(
            &field,
            (s, g),
            &Uphill,
            &sloped(),
            &RrtStarConfig {
                seed,
                ..config.clone()
            },
        )
        .unwrap();
        assert_eq!(
            r,
            &RrtStarResult {
                seconds: 0.0,
                ..single
            }
        );
    }
    let summary = BatchSummary::from_results(&one);
    assert_eq!(
        (summary.runs, summary.found),
        (5, one.iter().filter(|r| r.found).count())
    );
    let costs: Vec<f64> = one.iter().filter(|r| r.found).map(|r| r.cost).collect();
    assert_eq!(
        summary.cost.unwrap().min,
        costs.iter().copied().fold(f64::INFINITY, f64::min)
    );
    assert!(
        rrt_star_batch(
            &field,
            (s, g),
            &Uphill,
            &sloped(),
            &config,
            &Batch::seeds(Vec::new()).with_threads(Threads::new(2).unwrap())
        )
        .unwrap()
        .is_empty()
    );
}

#[test]
fn the_slope_limit_of_the_test_terrain_binds() {
    let field = rough(true, Interpolation::Bicubic);
    let (mut forbidden, mut known) = (0, 0);
    for iy in 0..140 {
        for ix in 0..200 {
            let p = Point2::new(ix as f64 * 0.1, iy as f64 * 0.1);
            if field.contains(p) {
                known += 1;
                forbidden += !sloped().point_allowed(&field, p) as usize;
            }
        }
    }
    let share = forbidden as f64 / known as f64;
    assert!(share > 0.03 && share < 0.5, "forbidden share {share}");
}

#[test]
fn builtin_metrics_match_the_reference_keep_the_invariants_and_say_if_informed() {
    let field = rough(true, Interpolation::Bicubic);
    let limits = sloped();
    let combined = Combined::for_terrain(&field, [0.5, 0.3, 0.2], &limits).unwrap();
    let metrics: [(&dyn Metric, bool); 4] = [
        (&HeightVariation::three_point(), false),
        (&Slope::paper(), false),
        (&Energy::default(), true),
        (&combined, true),
    ];
    for (metric, qualifies) in metrics {
        assert_eq!(metric.planar_rate() > 0.0, qualifies, "{}", metric.name());
        let config = RrtStarConfig {
            informed: true,
            goal_bias: 0.1,
            ..cfg(400, 31)
        };
        compare_with_naive(&field, &metric, &limits, &config);
        let r = rrt_star(
            &field,
            (Point2::new(1.0, 1.0), Point2::new(18.5, 12.0)),
            metric,
            &limits,
            &config,
        )
        .unwrap();
        assert_eq!(r.informed, qualifies, "{}", metric.name());
    }
}

/// Distance costs with a useless (NaN or negative) or a trivial (0) lower bound.
struct Bound(f64);
impl Metric for Bound {
    fn name(&self) -> &str {
        "bound"
    }
    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        Distance.segment_cost(field, a, b)
    }
    fn lower_bound(&self, _: Point3<f64>, _: Point3<f64>) -> f64 {
        self.0
    }
}

#[test]
fn a_nan_or_negative_lower_bound_counts_as_zero() {
    let field = rough(true, Interpolation::Bicubic);
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(18.5, 12.0));
    let config = cfg(800, 3);
    let zero = rrt_star(&field, (s, g), &Bound(0.0), &sloped(), &config).unwrap();
    assert!(zero.found);
    for bad in [f64::NAN, -1.0, f64::NEG_INFINITY] {
        let r = rrt_star(&field, (s, g), &Bound(bad), &sloped(), &config).unwrap();
        assert_eq!(
            RrtStarResult { seconds: 0.0, ..r },
            RrtStarResult {
                seconds: 0.0,
                ..zero.clone()
            }
        );
    }
    // And with the true bound the same tree is built (the bound only prunes work).
    let exact = rrt_star(
        &field,
        (s, g),
        &Distance,
        &sloped(),
        &RrtStarConfig {
            keep_tree: true,
            ..config.clone()
        },
    )
    .unwrap();
    let trivial = rrt_star(
        &field,
        (s, g),
        &Bound(0.0),
        &sloped(),
        &RrtStarConfig {
            keep_tree: true,
            ..config
        },
    )
    .unwrap();
    assert_eq!(exact.tree, trivial.tree);
}

/// A `MetricKind` runs as the metric it holds, with each near vertex's bound from the near-set
/// query's squared distance: every built-in kind grows the naive reference's tree, with segment
/// checks (limits, a hole) and without (the nearest vertex is then never looked for), and the
/// same tree, to the bit, as the kind behind [`Opaque`] (no shortcuts).
#[test]
fn metric_kinds_match_the_reference_and_the_planner_without_shortcuts() {
    let (s, g) = (Point2::new(1.0, 1.0), Point2::new(18.5, 12.0));
    for (field, limits) in [
        (rough(true, Interpolation::Bicubic), sloped()),
        (rough(false, Interpolation::Bicubic), Limits::none()),
    ] {
        for name in crate::MetricKind::NAMES {
            let kind = crate::MetricKind::from_name(name, &field, &limits).unwrap();
            assert!(kind.as_kind().is_some() && Opaque(&kind).as_kind().is_none());
            let config = RrtStarConfig {
                goal_bias: 0.1,
                ..cfg(400, 41)
            };
            compare_with_naive(&field, &kind, &limits, &config);
            let config = RrtStarConfig {
                keep_tree: true,
                ..cfg(1500, 42)
            };
            let a = rrt_star(&field, (s, g), &kind, &limits, &config).unwrap();
            let b = rrt_star(&field, (s, g), &Opaque(&kind), &limits, &config).unwrap();
            let (ta, tb) = (a.tree.unwrap(), b.tree.unwrap());
            assert!(ta.len() > 1000, "{name}: {} vertices", ta.len());
            assert_eq!(ta.vertices, tb.vertices, "{name}");
            assert_eq!(ta.parents, tb.parents, "{name}");
            let bits = |c: &[f64]| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&ta.costs), bits(&tb.costs), "{name}");
            assert_eq!(a.cost.to_bits(), b.cost.to_bits(), "{name}");
            assert_eq!(a.path, b.path, "{name}");
        }
    }
}

/// The OMPL benchmark's problem (the flat unit square at 0.01 m, 2000 iterations) gives the
/// costs, to the bit, and the node counts it gave before RRT*'s shortcuts.
#[test]
fn the_flat_square_gives_the_costs_it_gave_before_the_shortcuts() {
    let n = 101;
    let grid = ElevationGrid::from_heights(vec![0.0; n * n], n, n, 0.01, [0.0, 0.0]).unwrap();
    let field = Heightfield::new(grid, Interpolation::Bicubic);
    let kind = crate::MetricKind::Distance(Distance);
    for (seed, cost, nodes) in [
        (1, 1.125_700_842_925_295_5, 1921),
        (2, 1.134_457_106_431_303_2, 1897),
        (3, 1.129_391_357_681_538_6, 1909),
    ] {
        let config = RrtStarConfig {
            iterations: 2000,
            seed,
            steer_length: Some(0.05),
            goal_radius: 0.05,
            goal_bias: 0.05,
            ..Default::default()
        };
        let q = (Point2::new(0.1, 0.1), Point2::new(0.9, 0.9));
        let r = rrt_star(&field, q, &kind, &Limits::none(), &config).unwrap();
        assert_eq!((r.cost, r.nodes), (cost, nodes), "seed {seed}");
    }
}
