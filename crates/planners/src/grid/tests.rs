//! Unit tests of the grid planners (the oracle comparisons live in the workspace's
//! `tests/grid_planners.rs`).

use super::*;
use crate::metric::test_support::{bumpy, field_of};
use crate::{Distance, Energy, Slope, evaluate::path_cost};
use approx::assert_relative_eq;
use roughplan_terrain::{ElevationGrid, Interpolation};

fn flat(n: usize, r: f64) -> Heightfield {
    field_of(|_, _| 0.0, n, r, [0.0, 0.0], Interpolation::Bicubic)
}

#[test]
fn flat_grid_distance_is_the_octile_distance() {
    let field = flat(8, 1.0);
    let (s, g) = (Point2::new(0.0, 0.0), Point2::new(5.0, 3.0));
    for res in [
        dijkstra(&field, (s, g), &Distance, &Limits::none()).unwrap(),
        astar(&field, (s, g), &Distance, &Limits::none()).unwrap(),
    ] {
        assert!(res.found);
        assert_relative_eq!(res.cost, 3.0 * 2f64.sqrt() + 2.0, max_relative = 1e-12);
        // Exactly on nodes: no join segments, 6 nodes for 5 steps.
        assert_eq!(res.path.len(), 6);
        assert_eq!(res.path[0], Point3::new(0.0, 0.0, 0.0));
        assert_eq!(*res.path.last().unwrap(), Point3::new(5.0, 3.0, 0.0));
    }
    let d = dijkstra(&field, (s, g), &Distance, &Limits::none()).unwrap();
    let a = astar(&field, (s, g), &Distance, &Limits::none()).unwrap();
    assert!(
        a.nodes_expanded < d.nodes_expanded,
        "{} vs {}",
        a.nodes_expanded,
        d.nodes_expanded
    );
}

#[test]
fn off_node_endpoints_are_joined_and_their_cost_counted() {
    let field = field_of(bumpy, 15, 0.5, [0.0, 0.0], Interpolation::Bicubic);
    let (s, g) = (Point2::new(0.7, 0.45), Point2::new(6.1, 5.3));
    let res = dijkstra(&field, (s, g), &Energy::default(), &Limits::none()).unwrap();
    assert_eq!((res.path[0].x, res.path[0].y), (s.x, s.y));
    let last = res.path.last().unwrap();
    assert_eq!((last.x, last.y), (g.x, g.y));
    assert_relative_eq!(res.path[0].z, field.height(s).unwrap());
    // The start joins its nearest node (0.5, 0.5).
    assert_eq!((res.path[1].x, res.path[1].y), (0.5, 0.5));
    let evaluated = path_cost(&res.path, &field, None, &Energy::default()).unwrap();
    assert_relative_eq!(res.cost, evaluated, max_relative = 1e-9);
}

#[test]
fn start_equal_to_goal_is_a_one_point_path() {
    let field = flat(5, 1.0);
    let p = Point2::new(1.3, 2.2);
    let res = astar(&field, (p, p), &Slope::default(), &Limits::none()).unwrap();
    assert!(res.found);
    assert_eq!((res.cost, res.path.len(), res.nodes_expanded), (0.0, 1, 0));
}

#[test]
fn unreachable_goal_is_not_an_error() {
    // A column of unknown nodes at x = 3 cuts the grid in two.
    let (nx, ny) = (7, 5);
    let h: Vec<f64> = (0..nx * ny)
        .map(|k| if k % nx == 3 { f64::NAN } else { 0.0 })
        .collect();
    let field = Heightfield::new(
        ElevationGrid::from_heights(h, nx, ny, 1.0, [0.0, 0.0]).unwrap(),
        Interpolation::Bicubic,
    );
    for res in [
        dijkstra(
            &field,
            (Point2::new(0.5, 1.0), Point2::new(5.5, 3.0)),
            &Distance,
            &Limits::none(),
        )
        .unwrap(),
        astar(
            &field,
            (Point2::new(0.5, 1.0), Point2::new(5.5, 3.0)),
            &Distance,
            &Limits::none(),
        )
        .unwrap(),
    ] {
        assert!(!res.found);
        assert!(res.path.is_empty() && res.cost == f64::INFINITY);
        assert!(res.nodes_expanded > 0);
    }
    // A no-go wall does the same on a fully known field.
    let field = flat(7, 1.0);
    let wall = vec![
        Point2::new(2.9, -1.0),
        Point2::new(3.1, -1.0),
        Point2::new(3.1, 7.0),
        Point2::new(2.9, 7.0),
    ];
    let limits = Limits::new(None, vec![wall]).unwrap();
    let res = dijkstra(
        &field,
        (Point2::new(0.0, 0.0), Point2::new(6.0, 6.0)),
        &Distance,
        &limits,
    )
    .unwrap();
    assert!(!res.found);
}

#[test]
fn bad_endpoints_and_metrics_are_errors_naming_them() {
    let field = flat(6, 1.0);
    let zone = vec![
        Point2::new(3.5, 3.5),
        Point2::new(5.0, 3.5),
        Point2::new(5.0, 5.0),
    ];
    let limits = Limits::new(None, vec![zone]).unwrap();
    let err = dijkstra(
        &field,
        (Point2::new(-0.5, 1.0), Point2::new(1.0, 1.0)),
        &Distance,
        &limits,
    )
    .unwrap_err();
    assert!(
        matches!(err, PlanError::InvalidEndpoint { which: "start", .. }),
        "{err}"
    );
    let err = astar(
        &field,
        (Point2::new(1.0, 1.0), Point2::new(4.8, 4.0)),
        &Distance,
        &limits,
    )
    .unwrap_err();
    assert!(
        matches!(err, PlanError::InvalidEndpoint { which: "goal", .. }),
        "{err}"
    );
    let err = dijkstra(
        &field,
        (Point2::new(1.0, 1.0), Point2::new(2.0, 2.0)),
        &Energy {
            mass_kg: -1.0,
            ..Energy::default()
        },
        &limits,
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            PlanError::InvalidParameter {
                name: "mass_kg",
                ..
            }
        ),
        "{err}"
    );

    struct Negative;
    impl Metric for Negative {
        fn name(&self) -> &str {
            "negative"
        }
        fn segment_cost(&self, _: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
            Some(if a == b { 0.0 } else { -1.0 })
        }
        fn grid_edge_cost(
            &self,
            _: &Heightfield,
            _: (usize, usize),
            _: (usize, usize),
        ) -> Option<f64> {
            Some(-1.0)
        }
    }
    let err = dijkstra(
        &field,
        (Point2::new(1.0, 1.0), Point2::new(2.0, 2.0)),
        &Negative,
        &Limits::none(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("metric cost"), "{err}");
}

#[test]
fn snapping_skips_nodes_the_join_cannot_reach() {
    // The nearest node (2, 2) of the start lies behind a thin no-go sliver.
    let field = flat(6, 1.0);
    let sliver = vec![
        Point2::new(1.75, 1.5),
        Point2::new(1.8, 1.5),
        Point2::new(1.8, 2.6),
        Point2::new(1.75, 2.6),
    ];
    let limits = Limits::new(None, vec![sliver]).unwrap();
    let start = Point2::new(1.6, 2.1);
    let res = dijkstra(&field, (start, Point2::new(4.0, 4.0)), &Distance, &limits).unwrap();
    assert_eq!((res.path[1].x, res.path[1].y), (1.0, 2.0));
    for w in res.path.windows(2) {
        assert!(limits.segment_allowed(
            &field,
            Point2::new(w[0].x, w[0].y),
            Point2::new(w[1].x, w[1].y)
        ));
    }
}

#[test]
fn cost_to_come_matches_dijkstra_and_extracts_paths() {
    let field = field_of(bumpy, 12, 0.4, [1.0, -1.0], Interpolation::Bicubic);
    let limits = Limits::new(Some(28.0), vec![]).unwrap();
    let start = Point2::new(1.9, -0.3);
    let ctc = cost_to_come(&field, start, &Energy::default(), &limits).unwrap();
    assert_eq!(ctc.shape(), (12, 12));
    let mut reachable = 0;
    for iy in 0..12 {
        for ix in 0..12 {
            let [x, y] = field.grid().node_position(ix, iy);
            let c = ctc.cost(ix, iy).unwrap();
            if !limits.point_allowed(&field, Point2::new(x, y)) {
                assert_eq!(c, f64::INFINITY);
                assert!(ctc.path_to_node(&field, ix, iy).is_none());
                continue;
            }
            let d = dijkstra(
                &field,
                (start, Point2::new(x, y)),
                &Energy::default(),
                &limits,
            )
            .unwrap();
            if !d.found {
                assert_eq!(c, f64::INFINITY);
                continue;
            }
            reachable += 1;
            assert_relative_eq!(c, d.cost, max_relative = 1e-12);
            let path = ctc.path_to_node(&field, ix, iy).unwrap();
            assert_eq!((path[0].x, path[0].y), (start.x, start.y));
            assert_relative_eq!(
                path_cost(&path, &field, None, &Energy::default()).unwrap(),
                c,
                max_relative = 1e-9
            );
        }
    }
    assert!(reachable > 50, "{reachable}");
    assert_eq!(ctc.cost(12, 0), None);
    assert_eq!(ctc.costs().len(), 144);
    assert_eq!(
        ctc.parents()[field.grid().index(ctc.start_node().0, ctc.start_node().1)],
        u32::MAX
    );
}

/// Distance with only the any-angle bound (the 3D straight line) as A*'s heuristic.
struct StraightLineBound;

impl Metric for StraightLineBound {
    fn name(&self) -> &str {
        "distance, straight-line bound"
    }
    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        Distance.segment_cost(field, a, b)
    }
    fn lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        Distance.lower_bound(a, b)
    }
    fn planar_rate(&self) -> f64 {
        1.0
    }
    fn grid_edge_cost(
        &self,
        field: &Heightfield,
        a: (usize, usize),
        b: (usize, usize),
    ) -> Option<f64> {
        Distance.grid_edge_cost(field, a, b)
    }
}

#[test]
fn the_octile_bound_expands_fewer_nodes_for_the_same_cost() {
    let field = field_of(bumpy, 60, 0.25, [0.0, 0.0], Interpolation::Bicubic);
    let (s, g) = (Point2::new(0.3, 0.2), Point2::new(14.2, 9.1));
    let d = dijkstra(&field, (s, g), &Distance, &Limits::none()).unwrap();
    let octile = astar(&field, (s, g), &Distance, &Limits::none()).unwrap();
    let straight = astar(&field, (s, g), &StraightLineBound, &Limits::none()).unwrap();
    assert_relative_eq!(octile.cost, d.cost, max_relative = 1e-12);
    assert_relative_eq!(straight.cost, d.cost, max_relative = 1e-12);
    assert!(
        3 * octile.nodes_expanded < 2 * straight.nodes_expanded,
        "octile {} vs straight line {} (Dijkstra {})",
        octile.nodes_expanded,
        straight.nodes_expanded,
        d.nodes_expanded
    );
    // The octile bound is exact on flat ground: A* expands little more than one optimal path's
    // worth of nodes, ties broken by node index.
    let flat = flat(40, 0.5);
    let (s, g) = (Point2::new(0.0, 0.0), Point2::new(19.5, 6.0));
    let a = astar(&flat, (s, g), &Distance, &Limits::none()).unwrap();
    assert_relative_eq!(
        a.cost,
        12.0 * 0.5 * 2f64.sqrt() + 27.0 * 0.5,
        max_relative = 1e-12
    );
    let straight = astar(&flat, (s, g), &StraightLineBound, &Limits::none()).unwrap();
    assert!(
        3 * a.nodes_expanded < straight.nodes_expanded,
        "flat: octile {} vs straight line {}",
        a.nodes_expanded,
        straight.nodes_expanded
    );
}

#[test]
fn octile_distance_is_the_grid_path_length_on_flat_ground() {
    use crate::octile;
    assert_eq!(octile(3.0, 0.0), 3.0);
    assert_eq!(octile(-2.0, 5.0), 5.0 + 2.0 * (2f64.sqrt() - 1.0));
    assert_relative_eq!(octile(1.0, 1.0), 2f64.sqrt(), max_relative = 1e-15);
    let field = flat(9, 1.0);
    for (x, y) in [(8.0, 3.0), (2.0, 7.0), (5.0, 5.0), (0.0, 6.0)] {
        let d = dijkstra(
            &field,
            (Point2::new(0.0, 0.0), Point2::new(x, y)),
            &Distance,
            &Limits::none(),
        )
        .unwrap();
        assert_relative_eq!(d.cost, octile(x, y), max_relative = 1e-12);
    }
}

/// Lazy Theta* on a `MetricKind` runs as the metric it holds: the same path, cost bits and
/// expansion count as the kind behind `Opaque` (matched at every call), for every built-in
/// metric, on a bumpy field with a hole and with the slope limit.
#[test]
fn theta_star_on_a_kind_equals_theta_star_without_the_shortcut() {
    use crate::MetricKind;
    use crate::metric::test_support::Opaque;
    let mut field = field_of(bumpy, 40, 0.25, [0.0, 0.0], Interpolation::Bicubic);
    let mut h = field.grid().heights().to_vec();
    for iy in 15..22 {
        for ix in 12..19 {
            h[iy * 40 + ix] = f64::NAN;
        }
    }
    field = Heightfield::new(
        ElevationGrid::from_heights(h, 40, 40, 0.25, [0.0, 0.0]).unwrap(),
        Interpolation::Bicubic,
    );
    let sloped = Limits {
        max_slope_deg: Some(35.0),
        ..Limits::none()
    };
    let q = (Point2::new(0.3, 0.4), Point2::new(9.1, 8.7));
    let mut found = 0;
    for limits in [Limits::none(), sloped] {
        for name in MetricKind::NAMES {
            let kind = MetricKind::from_name(name, &field, &limits).unwrap();
            match (
                theta_star(&field, q, &kind, &limits),
                theta_star(&field, q, &Opaque(&kind), &limits),
            ) {
                (Ok(a), Ok(b)) => {
                    found += usize::from(a.found && a.path.len() >= 2);
                    assert_eq!(a.path, b.path, "{name}");
                    assert_eq!(a.cost.to_bits(), b.cost.to_bits(), "{name}");
                    assert_eq!(a.nodes_expanded, b.nodes_expanded, "{name}");
                }
                // The robot's traversability refuses this bumpy start: the same error.
                (Err(a), Err(b)) => assert_eq!(format!("{a:?}"), format!("{b:?}"), "{name}"),
                (a, b) => panic!("{name}: {a:?} against {b:?}"),
            }
        }
    }
    assert!(found >= 5, "{found} paths found");
}

#[test]
fn cost_to_come_costs_alone_are_the_fields_costs() {
    // Off-node and on-node starts, a slope limit, and 600² nodes (Dijkstra's batches).
    let small = field_of(bumpy, 12, 0.4, [1.0, -1.0], Interpolation::Bicubic);
    let big = field_of(bumpy, 600, 0.05, [0.0, 0.0], Interpolation::Bicubic);
    let limits = Limits::new(Some(28.0), vec![]).unwrap();
    let cases = [
        (&small, Point2::new(1.9, -0.3), &limits),
        (&small, Point2::new(1.0, -1.0), &limits),
        (&big, Point2::new(0.05, 0.05), &Limits::none()),
        (&big, Point2::new(14.98, 3.01), &limits),
    ];
    let config = SearchConfig::default();
    for (field, start, limits) in cases {
        for metric in [&Distance as &dyn Metric, &Energy::default()] {
            let whole = cost_to_come(field, start, metric, limits).unwrap();
            let alone = cost_to_come_costs_with(field, start, metric, limits, &config).unwrap();
            let bits = |c: &[f64]| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(whole.costs()),
                bits(&alone),
                "{start:?}, {}",
                metric.name()
            );
            assert!(alone.iter().filter(|c| c.is_finite()).count() > 100);
            // Into a buffer that holds another search's field, or garbage: the same bits.
            let n = field.grid().nx() * field.grid().ny();
            let mut into = (0..n).map(|i| -(i as f64) - 0.5).collect::<Vec<_>>();
            into[0] = f64::NAN;
            for round in 0..2 {
                cost_to_come_costs_into(field, start, metric, limits, &config, &mut into).unwrap();
                assert_eq!(
                    bits(&into),
                    bits(&alone),
                    "into, round {round}, {start:?}, {}",
                    metric.name()
                );
                // The next round's buffer holds a field from elsewhere.
                let elsewhere =
                    Point2::new(0.6 * field.grid().nx() as f64 * field.resolution(), 0.0);
                cost_to_come_costs_into(
                    field,
                    elsewhere,
                    metric,
                    &Limits::none(),
                    &config,
                    &mut into,
                )
                .unwrap();
                assert_ne!(bits(&into), bits(&alone));
            }
        }
    }
    // A buffer of the wrong length is refused, naming both lengths.
    for len in [0, 143, 145] {
        let mut wrong = vec![0.0; len];
        let err = cost_to_come_costs_into(
            &small,
            Point2::new(1.9, -0.3),
            &Distance,
            &limits,
            &config,
            &mut wrong,
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains(&format!("{len} values"))
                && err.contains("144 values")
                && err.contains("12 x 12"),
            "{err}"
        );
        assert!(wrong.iter().all(|&c| c == 0.0), "untouched on a refusal");
    }
    // Bad input is refused as by the whole field.
    let err = cost_to_come_costs_with(
        &small,
        Point2::new(f64::NAN, 0.0),
        &Distance,
        &limits,
        &config,
    );
    assert!(err.is_err());
}
