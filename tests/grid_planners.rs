//! Grid planners against independent oracles, metric properties, limits on paths, and the
//! paper's experiment on its motocross field.

use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use roughplan::planners::{
    Combined, Distance, Energy, HeightVariation, Limits, Metric, MetricKind, PlanError, PlanResult,
    Slope, Traversability, astar, cost_to_come, dijkstra, evaluate, path_cost, shortcut,
    theta_star,
};
use roughplan::terrain::nalgebra::{Point2, Point3};
use roughplan::terrain::process::GridOptions;
use roughplan::terrain::{ElevationGrid, Heightfield, Interpolation, read_point_cloud};

// ---------------------------------------------------------------------------------------------
// Random small problems

/// A random small terrain with unknown nodes, no-go polygons and a slope limit.
struct Case {
    field: Heightfield,
    limits: Limits,
}

fn random_case(seed: u64) -> Case {
    let mut rng = Pcg64::seed_from_u64(seed);
    let nx = rng.random_range(3..9usize);
    let ny = rng.random_range(3..9usize);
    let r = [0.5, 1.0, 0.3][rng.random_range(0..3usize)];
    let origin = [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
    let (a, b, c) = (
        rng.random_range(-0.6..0.6),
        rng.random_range(-0.6..0.6),
        rng.random_range(0.0..0.8),
    );
    let unknown_rate = [0.0, 0.08, 0.2][rng.random_range(0..3usize)];
    let mut h = Vec::with_capacity(nx * ny);
    for iy in 0..ny {
        for ix in 0..nx {
            let (x, y) = (ix as f64 * r, iy as f64 * r);
            let z = a * x
                + b * y
                + c * (1.7 * x + 0.3).sin() * (1.1 * y).cos()
                + rng.random_range(-0.1..0.1);
            h.push(if rng.random::<f64>() < unknown_rate {
                f64::NAN
            } else {
                z
            });
        }
    }
    if h.iter().all(|v| v.is_nan()) {
        h[0] = 0.0;
    }
    let interpolation = if rng.random::<bool>() {
        Interpolation::Bicubic
    } else {
        Interpolation::Bilinear
    };
    let field = Heightfield::new(
        ElevationGrid::from_heights(h, nx, ny, r, origin).unwrap(),
        interpolation,
    );
    let bounds = field.bounds();
    let mut no_go = Vec::new();
    for _ in 0..rng.random_range(0..3usize) {
        let cx = rng.random_range(bounds.min_x..bounds.max_x);
        let cy = rng.random_range(bounds.min_y..bounds.max_y);
        let size = rng.random_range(0.1..1.2) * r;
        let k = rng.random_range(3..6usize);
        let phase = rng.random_range(0.0..std::f64::consts::TAU);
        no_go.push(
            (0..k)
                .map(|i| {
                    let t = phase + i as f64 * std::f64::consts::TAU / k as f64;
                    let rad = size * rng.random_range(0.4..1.0);
                    Point2::new(cx + rad * t.cos(), cy + rad * t.sin())
                })
                .collect(),
        );
    }
    let max_slope_deg = if rng.random::<f64>() < 0.5 {
        Some(rng.random_range(15.0..50.0))
    } else {
        None
    };
    Case {
        field,
        limits: Limits::new(max_slope_deg, no_go).unwrap(),
    }
}

/// Every metric, boxed for iteration (the planners accept `dyn Metric` too).
fn all_metrics(field: &Heightfield, limits: &Limits) -> Vec<Box<dyn Metric>> {
    vec![
        Box::new(Distance),
        Box::new(HeightVariation::three_point()),
        Box::new(HeightVariation::subsampled(None)),
        Box::new(HeightVariation::subsampled(Some(0.17))),
        Box::new(Slope::analytic()),
        Box::new(Slope::paper()),
        Box::new(Combined::for_terrain(field, [0.5, 0.3, 0.2], limits).unwrap()),
        Box::new(
            Combined::with_parts(
                [0.2, 0.2, 0.6],
                [1.0, 0.3, 30.0],
                HeightVariation::subsampled(None),
                Slope::paper(),
            )
            .unwrap(),
        ),
        Box::new(Energy::default()),
        Box::new(Energy {
            mass_kg: 12.0,
            gravity: 3.7,
            rolling_resistance: 0.4,
        }),
        Box::new(MetricKind::from_name("combined", field, limits).unwrap()),
        Box::new(Traversability::default()),
        Box::new(
            Combined::for_terrain(field, [0.5, 0.3, 0.2], limits)
                .unwrap()
                .with_traversability([0.4, 0.2, 0.1, 0.3], Traversability::default())
                .unwrap(),
        ),
    ]
}

fn node_point(field: &Heightfield, k: usize) -> Point2<f64> {
    let g = field.grid();
    let [x, y] = g.node_position(k % g.nx(), k / g.nx());
    Point2::new(x, y)
}

/// The textbook graph, built from the public, unoptimised checks only: explicit adjacency
/// lists of `(neighbour, segment_cost)`.
fn adjacency(
    field: &Heightfield,
    limits: &Limits,
    metric: &dyn Metric,
) -> (Vec<bool>, Vec<Vec<(usize, f64)>>) {
    let g = field.grid();
    let (nx, ny) = (g.nx(), g.ny());
    let allowed: Vec<bool> = (0..nx * ny)
        .map(|k| limits.point_allowed(field, node_point(field, k)))
        .collect();
    let mut adj = vec![Vec::new(); nx * ny];
    for k in 0..nx * ny {
        if !allowed[k] {
            continue;
        }
        let (ix, iy) = ((k % nx) as i64, (k / nx) as i64);
        for dy in -1..=1i64 {
            for dx in -1..=1i64 {
                let (jx, jy) = (ix + dx, iy + dy);
                if (dx, dy) == (0, 0) || jx < 0 || jy < 0 || jx >= nx as i64 || jy >= ny as i64 {
                    continue;
                }
                let m = (jy as usize) * nx + jx as usize;
                let (a, b) = (node_point(field, k), node_point(field, m));
                if allowed[m]
                    && limits.segment_allowed(field, a, b)
                    && let Some(c) = metric.segment_cost(field, a, b)
                {
                    adj[k].push((m, c));
                }
            }
        }
    }
    (allowed, adj)
}

/// O(V²) Dijkstra (no heap) over explicit adjacency lists.
fn oracle_dijkstra(adj: &[Vec<(usize, f64)>], source: usize) -> Vec<f64> {
    let n = adj.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    dist[source] = 0.0;
    loop {
        let next = (0..n)
            .filter(|&v| !done[v] && dist[v].is_finite())
            .min_by(|&a, &b| dist[a].total_cmp(&dist[b]));
        let Some(u) = next else { break };
        done[u] = true;
        for &(v, c) in &adj[u] {
            if dist[u] + c < dist[v] {
                dist[v] = dist[u] + c;
            }
        }
    }
    dist
}

/// The oracle's snapping: the nearest allowed node (ties: lower index) that the straight
/// segment reaches within the limits.
fn oracle_snap(
    field: &Heightfield,
    limits: &Limits,
    allowed: &[bool],
    p: Point2<f64>,
) -> Option<usize> {
    let mut nodes: Vec<usize> = (0..allowed.len()).filter(|&k| allowed[k]).collect();
    nodes.sort_by(|&a, &b| {
        let (da, db) = (
            (node_point(field, a) - p).norm_squared(),
            (node_point(field, b) - p).norm_squared(),
        );
        da.total_cmp(&db).then(a.cmp(&b))
    });
    nodes.into_iter().find(|&k| {
        node_point(field, k) == p || limits.segment_allowed(field, p, node_point(field, k))
    })
}

fn close(a: f64, b: f64) -> bool {
    if a.is_infinite() || b.is_infinite() {
        return a == b;
    }
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300) + 1e-12
}

fn xy(p: &Point3<f64>) -> Point2<f64> {
    Point2::new(p.x, p.y)
}

/// Path invariants: ends at the query's points, in bounds, every segment within the limits,
/// the cost equal to the evaluator's cost of the path in the planner's own sampling.
fn check_path(
    field: &Heightfield,
    limits: &Limits,
    metric: &dyn Metric,
    start: Point2<f64>,
    goal: Point2<f64>,
    res: &PlanResult,
) {
    check_path_sampled(field, limits, metric, start, goal, res, None)
}

/// [`check_path`] with the evaluator resampling at `step` (Theta* costs its segments over
/// pieces no longer than a grid diagonal, the evaluator's pieces at that step).
fn check_path_sampled(
    field: &Heightfield,
    limits: &Limits,
    metric: &dyn Metric,
    start: Point2<f64>,
    goal: Point2<f64>,
    res: &PlanResult,
    step: Option<f64>,
) {
    assert!(res.found);
    let (first, last) = (res.path.first().unwrap(), res.path.last().unwrap());
    assert_eq!((first.x, first.y), (start.x, start.y));
    assert_eq!((last.x, last.y), (goal.x, goal.y));
    let b = field.bounds();
    for p in &res.path {
        assert!(b.contains(p.x, p.y), "{p} out of bounds");
        let h = field.height(xy(p)).unwrap();
        assert!(
            (p.z - h).abs() <= 1e-9 * (1.0 + h.abs()),
            "z of {p} is not the terrain's height {h}"
        );
    }
    for w in res.path.windows(2) {
        assert!(
            limits.segment_allowed(field, xy(&w[0]), xy(&w[1])),
            "segment {} -> {} breaks a limit",
            w[0],
            w[1]
        );
    }
    let evaluated = path_cost(&res.path, field, step, metric).unwrap();
    assert!(
        close(res.cost, evaluated),
        "{}: planner {} vs evaluator {}",
        metric.name(),
        res.cost,
        evaluated
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Between nodes: Dijkstra and A* equal the textbook oracle, for every metric.
    #[test]
    fn dijkstra_and_astar_equal_the_oracle_between_nodes(seed in any::<u64>()) {
        let Case { field, limits } = random_case(seed);
        let mut rng = Pcg64::seed_from_u64(seed ^ 0x5eed);
        for metric in all_metrics(&field, &limits) {
            let metric = metric.as_ref();
            let (allowed, adj) = adjacency(&field, &limits, metric);
            let nodes: Vec<usize> = (0..allowed.len()).filter(|&k| allowed[k]).collect();
            if nodes.len() < 2 {
                continue;
            }
            for _ in 0..3 {
                let s = nodes[rng.random_range(0..nodes.len())];
                let oracle = oracle_dijkstra(&adj, s);
                let ctc = cost_to_come(&field, node_point(&field, s), metric, &limits).unwrap();
                for (k, &want) in oracle.iter().enumerate() {
                    let got = ctc.costs()[k];
                    prop_assert!(close(got, want), "{}: cost-to-come of node {k} {got} vs oracle {want}", metric.name());
                }
                let t = nodes[rng.random_range(0..nodes.len())];
                let (ps, pt) = (node_point(&field, s), node_point(&field, t));
                let d = dijkstra(&field, (ps, pt), metric, &limits).unwrap();
                let a = astar(&field, (ps, pt), metric, &limits).unwrap();
                prop_assert!(close(d.cost, oracle[t]), "{}: dijkstra {} vs oracle {}", metric.name(), d.cost, oracle[t]);
                prop_assert!(close(a.cost, d.cost), "{}: astar {} vs dijkstra {}", metric.name(), a.cost, d.cost);
                prop_assert_eq!(d.found, oracle[t].is_finite());
                prop_assert_eq!(a.found, d.found);
                if d.found {
                    check_path(&field, &limits, metric, ps, pt, &d);
                    check_path(&field, &limits, metric, ps, pt, &a);
                } else {
                    prop_assert!(d.path.is_empty() && a.path.is_empty());
                }
            }
        }
    }

    /// Anywhere in the bounds: the planners fail exactly when `check_endpoint` does, and
    /// otherwise cost join + oracle + join.
    #[test]
    fn off_node_queries_equal_the_oracle_with_joins(seed in any::<u64>()) {
        let Case { field, limits } = random_case(seed);
        let mut rng = Pcg64::seed_from_u64(seed ^ 0xface);
        let b = field.bounds();
        for metric in all_metrics(&field, &limits) {
            let metric = metric.as_ref();
            let (allowed, adj) = adjacency(&field, &limits, metric);
            for _ in 0..3 {
                let mut pick = || Point2::new(rng.random_range(b.min_x - 0.2..b.max_x + 0.2), rng.random_range(b.min_y - 0.2..b.max_y + 0.2));
                let (s, g) = (pick(), pick());
                let valid = limits.check_endpoint(&field, "start", s).is_ok() && limits.check_endpoint(&field, "goal", g).is_ok();
                let d = dijkstra(&field, (s, g), metric, &limits);
                let a = astar(&field, (s, g), metric, &limits);
                let (ns, ng) = (oracle_snap(&field, &limits, &allowed, s), oracle_snap(&field, &limits, &allowed, g));
                // A join the metric cannot cost (e.g. a robot's footprint off the terrain) is
                // an invalid endpoint too.
                let join = |p: Point2<f64>, q: Point2<f64>| if p == q { Some(0.0) } else { metric.segment_cost(&field, p, q) };
                let joins = ns.zip(ng).and_then(|(ns, ng)| {
                    Some((join(s, node_point(&field, ns))?, join(node_point(&field, ng), g)?))
                });
                if !valid || joins.is_none() {
                    prop_assert!(matches!(d, Err(PlanError::InvalidEndpoint { .. })), "{d:?}");
                    prop_assert!(matches!(a, Err(PlanError::InvalidEndpoint { .. })), "{a:?}");
                    continue;
                }
                let (d, a) = (d.unwrap(), a.unwrap());
                let (ns, ng) = (ns.unwrap(), ng.unwrap());
                let (js, jg) = joins.unwrap();
                let inner = oracle_dijkstra(&adj, ns)[ng];
                let want = js + inner + jg;
                prop_assert!(close(d.cost, want), "{}: dijkstra {} vs oracle {}", metric.name(), d.cost, want);
                prop_assert!(close(a.cost, d.cost), "{}: astar {} vs dijkstra {}", metric.name(), a.cost, d.cost);
                if d.found {
                    check_path(&field, &limits, metric, s, g, &d);
                    check_path(&field, &limits, metric, s, g, &a);
                }
            }
        }
    }

    /// Fast grid edge costs equal segment costs, and lower bounds never exceed the cost of a
    /// chain of segments, for every metric.
    #[test]
    fn edge_costs_and_lower_bounds(seed in any::<u64>()) {
        let Case { field, limits } = random_case(seed);
        let g = field.grid();
        let mut rng = Pcg64::seed_from_u64(seed ^ 0xbead);
        for metric in all_metrics(&field, &limits) {
            for iy in 0..g.ny() {
                for ix in 0..g.nx() {
                    for (jx, jy) in [(ix + 1, iy), (ix, iy + 1), (ix + 1, iy + 1), (ix.wrapping_sub(1), iy + 1)] {
                        if jx >= g.nx() || jy >= g.ny() {
                            continue;
                        }
                        let (pa, pb) = (node_point(&field, g.index(ix, iy)), node_point(&field, g.index(jx, jy)));
                        for (a, b, p, q) in [((ix, iy), (jx, jy), pa, pb), ((jx, jy), (ix, iy), pb, pa)] {
                            let fast = metric.grid_edge_cost(&field, a, b);
                            let slow = metric.segment_cost(&field, p, q);
                            match (fast, slow) {
                                (Some(f), Some(s)) => prop_assert!((f - s).abs() <= 1e-12 * s.abs().max(1.0), "{}: {f} vs {s}", metric.name()),
                                (None, None) => {}
                                // The fast path may skip a check the edge's segment fails on
                                // (e.g. its midpoint height) only when the edge is not traversable.
                                (f, s) => prop_assert!(!Limits::none().segment_allowed(&field, p, q), "{}: {f:?} vs {s:?}", metric.name()),
                            }
                        }
                    }
                }
            }
            // Random chains through known points.
            let b = field.bounds();
            for _ in 0..20 {
                let k = rng.random_range(1..5usize);
                let pts: Vec<Point2<f64>> = (0..=k)
                    .map(|_| Point2::new(rng.random_range(b.min_x..=b.max_x), rng.random_range(b.min_y..=b.max_y)))
                    .collect();
                let costs: Option<Vec<f64>> = pts.windows(2).map(|w| metric.segment_cost(&field, w[0], w[1])).collect();
                let Some(costs) = costs else { continue };
                let lift = |p: Point2<f64>| Point3::new(p.x, p.y, field.height(p).unwrap());
                let total: f64 = costs.iter().sum();
                let bound = metric.lower_bound(lift(pts[0]), lift(pts[k]));
                prop_assert!(bound <= total * (1.0 + 1e-12) + 1e-12, "{}: bound {bound} > cost {total}", metric.name());
                let planar: f64 = pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
                prop_assert!(metric.planar_rate() * planar <= total * (1.0 + 1e-12) + 1e-12, "{}: planar rate", metric.name());
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// A*'s grid heuristic, by brute force on every edge of random terrains: consistent
    /// (`h(u) <= c(u, v) + h(v)` for every traversable edge and goal node), zero at the goal,
    /// never above the oracle's cost between any two nodes, and at least the any-angle bound.
    #[test]
    fn grid_lower_bounds_are_consistent_and_admissible(seed in any::<u64>()) {
        let Case { field, limits } = random_case(seed);
        let g = field.grid();
        let lift = |k: usize| {
            let p = node_point(&field, k);
            Point3::new(p.x, p.y, g.heights()[k])
        };
        let tol = |c: f64| 1e-12 * c.abs().max(1.0);
        for metric in all_metrics(&field, &limits) {
            let metric = metric.as_ref();
            let (allowed, adj) = adjacency(&field, &limits, metric);
            let nodes: Vec<usize> = (0..allowed.len()).filter(|&k| allowed[k]).collect();
            let mut edges = 0;
            for &t in &nodes {
                let pt = lift(t);
                prop_assert_eq!(metric.grid_lower_bound(pt, pt), 0.0);
                for &u in &nodes {
                    let hu = metric.grid_lower_bound(lift(u), pt);
                    prop_assert!(hu >= metric.lower_bound(lift(u), pt) - tol(hu), "{}: grid bound below the any-angle bound", metric.name());
                    for &(v, c) in &adj[u] {
                        let hv = metric.grid_lower_bound(lift(v), pt);
                        prop_assert!(hu <= c + hv + tol(c + hv), "{}: h({u}) = {hu} > c({u}, {v}) = {c} + h({v}) = {hv}, goal {t}", metric.name());
                        edges += 1;
                    }
                }
            }
            for &u in &nodes {
                let cost = oracle_dijkstra(&adj, u);
                for &t in &nodes {
                    let h = metric.grid_lower_bound(lift(u), lift(t));
                    prop_assert!(h <= cost[t] + tol(cost[t]), "{}: h = {h} > cost {} from {u} to {t}", metric.name(), cost[t]);
                }
            }
            prop_assert!(nodes.len() < 2 || edges > 0 || adj.iter().all(|a| a.is_empty()));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Lazy Theta* on random terrains with unknown cells, no-go zones and slope limits, for
    /// every metric: it finds a path exactly when the grid planners do, every segment passes
    /// the limits, the cost is the evaluator's; for distance it is never longer than A*'s path measured
    /// the same way.
    #[test]
    fn theta_star_respects_limits_and_beats_the_grid_on_distance(seed in any::<u64>()) {
        let Case { field, limits } = random_case(seed);
        let mut rng = Pcg64::seed_from_u64(seed ^ 0x7e7a);
        let b = field.bounds();
        for metric in all_metrics(&field, &limits) {
            let metric = metric.as_ref();
            for _ in 0..3 {
                let mut pick = || Point2::new(rng.random_range(b.min_x..=b.max_x), rng.random_range(b.min_y..=b.max_y));
                let (s, g) = (pick(), pick());
                let (Ok(a), t) = (astar(&field, (s, g), metric, &limits), theta_star(&field, (s, g), metric, &limits)) else {
                    let invalid = matches!(theta_star(&field, (s, g), metric, &limits), Err(PlanError::InvalidEndpoint { .. }));
                    prop_assert!(invalid, "{}: A* rejects the query, Theta* must too", metric.name());
                    continue;
                };
                let t = t.unwrap();
                prop_assert_eq!(t.found, a.found, "{}", metric.name());
                if !t.found {
                    continue;
                }
                let diagonal = std::f64::consts::SQRT_2 * field.grid().resolution();
                check_path_sampled(&field, &limits, metric, s, g, &t, Some(diagonal));
                if metric.name() == "distance" {
                    // A* costs a start or goal join as one segment, Theta* over pieces no
                    // longer than a diagonal (a join is longer when the limits refuse nearer
                    // nodes): compare both paths measured Theta*'s way.
                    let grid = path_cost(&a.path, &field, Some(diagonal), metric).unwrap();
                    prop_assert!(t.cost <= grid * (1.0 + 1e-12), "theta* {} > A*'s path {} (A* reports {})", t.cost, grid, a.cost);
                }
            }
        }
    }

    /// Shortcutting any planner's path never raises its cost, keeps its ends and the limits,
    /// reports the evaluator's cost, and gives the same answer twice.
    #[test]
    fn shortcut_never_raises_the_cost_and_keeps_the_limits(seed in any::<u64>()) {
        let Case { field, limits } = random_case(seed);
        let mut rng = Pcg64::seed_from_u64(seed ^ 0x5c07);
        let b = field.bounds();
        for metric in all_metrics(&field, &limits) {
            let metric = metric.as_ref();
            for _ in 0..3 {
                let mut pick = || Point2::new(rng.random_range(b.min_x..=b.max_x), rng.random_range(b.min_y..=b.max_y));
                let (s, g) = (pick(), pick());
                let Ok(d) = dijkstra(&field, (s, g), metric, &limits) else { continue };
                if !d.found {
                    continue;
                }
                let short = shortcut(&d.path, &field, metric, &limits).unwrap();
                prop_assert!(short.cost <= d.cost * (1.0 + 1e-12) + 1e-12, "{}: {} > {}", metric.name(), short.cost, d.cost);
                check_path(&field, &limits, metric, s, g, &short);
                prop_assert!(short.path.len() <= d.path.len());
                let again = shortcut(&d.path, &field, metric, &limits).unwrap();
                prop_assert_eq!(&again.path, &short.path);
                prop_assert_eq!(again.cost.to_bits(), short.cost.to_bits());
            }
        }
    }
}

#[test]
fn theta_star_on_flat_ground_is_within_half_a_percent_of_the_straight_line() {
    let h = vec![0.7; 81 * 61];
    let field = Heightfield::new(
        ElevationGrid::from_heights(h, 81, 61, 0.25, [-3.0, 2.0]).unwrap(),
        Interpolation::Bicubic,
    );
    let mut rng = Pcg64::seed_from_u64(3);
    let b = field.bounds();
    let mut worst: f64 = 0.0;
    for _ in 0..40 {
        let mut pick = || {
            Point2::new(
                rng.random_range(b.min_x..=b.max_x),
                rng.random_range(b.min_y..=b.max_y),
            )
        };
        let (s, g) = (pick(), pick());
        let line = (g - s).norm();
        if line < 2.0 {
            continue;
        }
        let t = theta_star(&field, (s, g), &Distance, &Limits::none()).unwrap();
        let a = astar(&field, (s, g), &Distance, &Limits::none()).unwrap();
        assert!(t.cost >= line * (1.0 - 1e-12));
        assert!(
            t.cost <= 1.005 * line,
            "{s} -> {g}: {} vs the line {line} (A* {})",
            t.cost,
            a.cost
        );
        worst = worst.max(t.cost / line - 1.0);
    }
    // Far tighter than the grid's up to 8 % detour.
    assert!(worst < 0.005, "{worst}");
}

#[test]
fn shortcut_straightens_a_staircase_and_rejects_bad_paths() {
    let h = vec![0.0; 11 * 11];
    let field = Heightfield::new(
        ElevationGrid::from_heights(h, 11, 11, 1.0, [0.0, 0.0]).unwrap(),
        Interpolation::Bicubic,
    );
    let stairs: Vec<Point2<f64>> = (0..20)
        .map(|i| Point2::new(((i + 1) / 2) as f64 * 0.5, (i / 2) as f64 * 0.5))
        .collect();
    let s = shortcut(&stairs, &field, &Distance, &Limits::none()).unwrap();
    assert_eq!(s.path.len(), 2);
    assert!((s.cost - (stairs[19] - stairs[0]).norm()).abs() < 1e-12);
    // A wall in the way: the result goes around it, every segment allowed.
    let wall = vec![
        Point2::new(2.0, 1.0),
        Point2::new(2.2, 1.0),
        Point2::new(2.2, 4.0),
        Point2::new(2.0, 4.0),
    ];
    let limits = Limits::new(None, vec![wall]).unwrap();
    let d = dijkstra(
        &field,
        (Point2::new(1.0, 2.0), Point2::new(6.0, 3.0)),
        &Distance,
        &limits,
    )
    .unwrap();
    let s = shortcut(&d.path, &field, &Distance, &limits).unwrap();
    assert!(s.cost < d.cost && s.path.len() > 2);
    for w in s.path.windows(2) {
        assert!(limits.segment_allowed(&field, xy(&w[0]), xy(&w[1])));
    }
    // Bad input names what is wrong.
    let through = [Point2::new(1.0, 2.0), Point2::new(6.0, 3.0)];
    let err = shortcut(&through, &field, &Distance, &limits).unwrap_err();
    assert!(err.to_string().contains("segment 0"), "{err}");
    let outside = [Point2::new(1.0, 2.0), Point2::new(60.0, 3.0)];
    let err = shortcut(&outside, &field, &Distance, &limits).unwrap_err();
    assert!(err.to_string().contains("point 1"), "{err}");
    assert!(shortcut::<Point2<f64>, _>(&[], &field, &Distance, &limits).is_err());
}

// ---------------------------------------------------------------------------------------------
// Metric properties that need a planner

#[test]
fn combined_with_one_dominant_weight_ranks_like_that_metric() {
    let grid = roughplan::terrain::synthetic(
        roughplan::terrain::SyntheticKind::Hills,
        [20.0, 20.0],
        0.5,
        7,
    )
    .unwrap();
    let field = Heightfield::new(grid, Interpolation::Bicubic);
    let limits = Limits::none();
    let (s, g) = (Point2::new(-8.0, -7.5), Point2::new(8.3, 7.9));
    let eps = 1e-7;
    let parts: [(Box<dyn Metric>, [f64; 3]); 3] = [
        (Box::new(Distance), [1.0 - 2.0 * eps, eps, eps]),
        (
            Box::new(HeightVariation::default()),
            [eps, 1.0 - 2.0 * eps, eps],
        ),
        (Box::new(Slope::default()), [eps, eps, 1.0 - 2.0 * eps]),
    ];
    for (metric, weights) in parts {
        let combined = Combined::for_terrain(&field, weights, &limits).unwrap();
        let own = dijkstra(&field, (s, g), metric.as_ref(), &limits).unwrap();
        let via = dijkstra(&field, (s, g), &combined, &limits).unwrap();
        let own_cost = path_cost(&own.path, &field, None, metric.as_ref()).unwrap();
        let via_cost = path_cost(&via.path, &field, None, metric.as_ref()).unwrap();
        assert!(
            (via_cost - own_cost).abs() <= 1e-4 * own_cost,
            "{}: {via_cost} vs {own_cost}",
            metric.name()
        );
        // And it orders random paths as the metric does.
        let mut rng = Pcg64::seed_from_u64(3);
        let paths: Vec<Vec<Point2<f64>>> = (0..30)
            .map(|_| {
                let mut p = vec![s];
                p.extend((0..4).map(|_| {
                    Point2::new(rng.random_range(-9.0..9.0), rng.random_range(-9.0..9.0))
                }));
                p.push(g);
                p
            })
            .collect();
        let by = |m: &dyn Metric| -> Vec<f64> {
            paths
                .iter()
                .map(|p| path_cost(p, &field, Some(0.5), m).unwrap())
                .collect()
        };
        let (a, c) = (by(metric.as_ref()), by(&combined));
        for i in 0..paths.len() {
            for j in 0..paths.len() {
                if a[i] < a[j] * (1.0 - 1e-3) {
                    assert!(
                        c[i] < c[j],
                        "{}: paths {i} and {j} ranked differently",
                        metric.name()
                    );
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The paper's field

const PCD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/campinhoremaster3.pcd"
);
const START: (f64, f64) = (13.8, -4.1);
const GOAL: (f64, f64) = (-15.0, 1.25);

/// The paper's field at `0.1 · decimate` m (0.1 m maximum heights, harmonic filling of the
/// interior holes, Butterworth smoothing, decimation), or `None` when the data is absent.
fn paper_field(decimate: usize) -> Option<Heightfield> {
    if !std::path::Path::new(PCD).exists() {
        println!("skipping: ../shared/data/campinhoremaster3.pcd not found");
        return None;
    }
    let cloud = read_point_cloud(PCD).unwrap();
    let options = GridOptions {
        decimate,
        ..GridOptions::paper()
    };
    let grid = ElevationGrid::from_points_with(&cloud, &options).unwrap();
    Some(Heightfield::new(grid, Interpolation::Bicubic))
}

#[test]
fn paper_field_distance_path_is_about_32_m_and_grows_on_finer_grids() {
    let Some(field) = paper_field(3) else { return };
    let (s, g) = (Point2::new(START.0, START.1), Point2::new(GOAL.0, GOAL.1));
    let limits = Limits::none();
    println!(
        "0.3 m grid: {} x {} nodes, {} known; start known: {}, goal known: {}",
        field.grid().nx(),
        field.grid().ny(),
        field.grid().known_count(),
        field.contains(s),
        field.contains(g)
    );
    let d = dijkstra(&field, (s, g), &Distance, &limits).unwrap();
    let a = astar(&field, (s, g), &Distance, &limits).unwrap();
    println!(
        "dijkstra distance at 0.3 m: {:.3} m ({} nodes expanded, {:.4} s); A*: {:.3} m ({} nodes, {:.4} s)",
        d.cost, d.nodes_expanded, d.seconds, a.cost, a.nodes_expanded, a.seconds
    );
    assert!(d.found && (d.cost - a.cost).abs() < 1e-9 * d.cost);
    assert!(a.nodes_expanded < d.nodes_expanded);
    assert!(
        (29.0..35.0).contains(&d.cost),
        "paper: 31.944 m, got {}",
        d.cost
    );
    let mut by_resolution = Vec::new();
    for k in 1..=5 {
        let field = paper_field(k).unwrap();
        let res = dijkstra(&field, (s, g), &Distance, &limits).unwrap();
        println!(
            "resolution {:.1} m: distance {:.3} m, {} nodes expanded, {:.4} s",
            0.1 * k as f64,
            res.cost,
            res.nodes_expanded,
            res.seconds
        );
        by_resolution.push(res.cost);
    }
    // Fig. 8: the finer the grid, the more relief it captures and the longer the path.
    assert!(
        by_resolution[0] > by_resolution[2] && by_resolution[2] > by_resolution[4],
        "{by_resolution:?}"
    );
}

#[test]
fn paper_field_each_metric_path_is_best_in_its_own_metric() {
    let Some(field) = paper_field(3) else { return };
    let (s, g) = (Point2::new(START.0, START.1), Point2::new(GOAL.0, GOAL.1));
    let limits = Limits::none();
    let combined = Combined::for_terrain(&field, [1.0 / 3.0; 3], &limits).unwrap();
    println!(
        "combined scales (per planar metre): {:?}",
        combined.scales()
    );
    let metrics: Vec<Box<dyn Metric>> = vec![
        Box::new(Distance),
        Box::new(HeightVariation::default()),
        Box::new(Slope::default()),
        Box::new(combined),
        Box::new(Energy::default()),
    ];
    let paths: Vec<PlanResult> = metrics
        .iter()
        .map(|m| dijkstra(&field, (s, g), m.as_ref(), &limits).unwrap())
        .collect();
    println!(
        "| path optimised for | distance (m) | height (m) | inclination (deg) | max slope (deg) | energy (J) | points |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (m, p) in metrics.iter().zip(&paths) {
        assert!(p.found);
        let e = evaluate(&p.path, &field, Some(0.1)).unwrap();
        let own = evaluate(&p.path, &field, None).unwrap();
        println!(
            "| {} | {:.3} | {:.3} ({:.3}) | {:.2} ({:.2}) | {:.2} | {:.0} | {} |",
            m.name(),
            e.distance,
            e.height_variation,
            own.height_variation,
            e.inclination_deg,
            own.inclination_deg,
            e.max_slope_deg,
            e.energy_j,
            p.path.len()
        );
    }
    println!(
        "(height and inclination at a 0.1 m evaluation step; in brackets at the planner's own vertices)"
    );
    for (i, m) in metrics.iter().enumerate() {
        let costs: Vec<f64> = paths
            .iter()
            .map(|p| path_cost(&p.path, &field, None, m.as_ref()).unwrap())
            .collect();
        assert!(close(costs[i], paths[i].cost));
        for (j, c) in costs.iter().enumerate() {
            assert!(
                costs[i] <= c * (1.0 + 1e-9),
                "{}: own path {} > path of {} {}",
                m.name(),
                costs[i],
                metrics[j].name(),
                c
            );
        }
        let resampled: Vec<f64> = paths
            .iter()
            .map(|p| path_cost(&p.path, &field, Some(0.1), m.as_ref()).unwrap())
            .collect();
        println!(
            "{} of each path at a 0.1 m step: {:?}",
            m.name(),
            resampled
                .iter()
                .map(|c| format!("{c:.3}"))
                .collect::<Vec<_>>()
        );
        // Resampled at one step, the distance and height paths stay the best in their metrics
        // (the slope sum grows with the number of samples, so longer paths lose there).
        if i < 2 {
            assert!(
                resampled.iter().all(|c| resampled[i] <= *c),
                "{}: {resampled:?}",
                m.name()
            );
        }
    }
}

/// A join to the grid longer than a grid diagonal (the nearer nodes are in no-go zones) is
/// costed over pieces like every other Lazy Theta* segment: the cost is the evaluator's at
/// the diagonal step.
#[test]
fn theta_star_costs_a_long_join_over_pieces() {
    let (n, r) = (20usize, 0.5);
    let mut h = Vec::with_capacity(n * n);
    for iy in 0..n {
        for ix in 0..n {
            let (x, y) = (ix as f64 * r, iy as f64 * r);
            h.push(0.3 * (1.3 * x).sin() * (0.9 * y).cos() + 0.05 * x);
        }
    }
    let field = Heightfield::new(
        ElevationGrid::from_heights(h, n, n, r, [0.0, 0.0]).unwrap(),
        Interpolation::Bicubic,
    );
    let goal = Point2::new(5.2, 5.1);
    // Small squares around every node within a diagonal of the goal.
    let square = |cx: f64, cy: f64| {
        vec![
            Point2::new(cx - 0.05, cy - 0.05),
            Point2::new(cx + 0.05, cy - 0.05),
            Point2::new(cx + 0.05, cy + 0.05),
            Point2::new(cx - 0.05, cy + 0.05),
        ]
    };
    let diagonal = std::f64::consts::SQRT_2 * r;
    let mut no_go = Vec::new();
    for iy in 0..n {
        for ix in 0..n {
            let p = Point2::new(ix as f64 * r, iy as f64 * r);
            if (p - goal).norm() <= diagonal + 1e-9 {
                no_go.push(square(p.x, p.y));
            }
        }
    }
    let limits = Limits::new(None, no_go).unwrap();
    let start = Point2::new(1.1, 1.3);
    for metric in [
        &Slope::paper() as &dyn Metric,
        &HeightVariation::subsampled(None),
        &Distance,
    ] {
        let t = theta_star(&field, (start, goal), metric, &limits).unwrap();
        assert!(t.found);
        let last = t.path[t.path.len() - 2];
        assert!(
            (xy(&last) - goal).norm() > diagonal,
            "the goal's join is longer than a diagonal: {last}"
        );
        check_path_sampled(&field, &limits, metric, start, goal, &t, Some(diagonal));
    }
}
