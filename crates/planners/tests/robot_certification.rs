//! The robot certification (poses centred in certified tiles are not computed) changes no
//! decision: every planner gives bit-identical results with it and without it, and the segment
//! check the same answers, on terrain where it certifies much and refuses much.

use nalgebra::Point2;
use roughplan_planners::{
    Distance, Limits, RrtStarConfig, astar, dijkstra, rrt_star, shortcut, theta_star,
};
use roughplan_terrain::{ElevationGrid, Heightfield, Interpolation, Robot};

/// Gentle waves with a steep mound and a pit in the middle and a few unknown nodes, 9 m square
/// at 0.1 m (or coarser).
fn terrain(res: f64, interpolation: Interpolation) -> Heightfield {
    let n = (9.0 / res) as usize + 1;
    let mut h = Vec::with_capacity(n * n);
    for iy in 0..n {
        for ix in 0..n {
            let (x, y) = (ix as f64 * res, iy as f64 * res);
            let mound = 0.9 * (-((x - 4.5).powi(2) + (y - 4.0).powi(2)) / 0.8).exp();
            let pit = -0.4 * (-((x - 2.0).powi(2) + (y - 6.5).powi(2)) / 0.1).exp();
            h.push(0.05 * (0.9 * x).sin() * (0.7 * y).cos() + 0.04 * x + mound + pit);
        }
    }
    for (ix, iy) in [(n / 3, n / 5), (2 * n / 3, 3 * n / 4), (n / 5, n / 2)] {
        h[iy * n + ix] = f64::NAN;
    }
    Heightfield::new(
        ElevationGrid::from_heights(h, n, n, res, [0.0, 0.0]).unwrap(),
        interpolation,
    )
}

#[test]
fn planners_give_the_same_results_with_and_without_certification() {
    let robot = Robot::default();
    let limits = Limits::none().with_robot(robot).unwrap();
    for (res, interpolation) in [
        (0.1, Interpolation::Bicubic),
        (0.15, Interpolation::Bilinear),
    ] {
        let with = terrain(res, interpolation);
        let without = terrain(res, interpolation).with_robot_certification(None);
        let query = (Point2::new(1.0, 1.0), Point2::new(8.0, 8.0));
        let d1 = dijkstra(&with, query, &Distance, &limits).unwrap();
        let d0 = dijkstra(&without, query, &Distance, &limits).unwrap();
        assert!(d1.found);
        assert_eq!(
            (d1.path.clone(), d1.cost.to_bits()),
            (d0.path, d0.cost.to_bits())
        );
        let a1 = astar(&with, query, &Distance, &limits).unwrap();
        let a0 = astar(&without, query, &Distance, &limits).unwrap();
        assert_eq!((a1.path, a1.cost.to_bits()), (a0.path, a0.cost.to_bits()));
        let t1 = theta_star(&with, query, &Distance, &limits).unwrap();
        let t0 = theta_star(&without, query, &Distance, &limits).unwrap();
        assert_eq!((t1.path, t1.cost.to_bits()), (t0.path, t0.cost.to_bits()));
        let s1 = shortcut(&d1.path, &with, &Distance, &limits).unwrap();
        let s0 = shortcut(&d1.path, &without, &Distance, &limits).unwrap();
        assert_eq!((s1.path, s1.cost.to_bits()), (s0.path, s0.cost.to_bits()));
        let config = RrtStarConfig {
            iterations: 1500,
            seed: 3,
            ..Default::default()
        };
        let r1 = rrt_star(&with, query, &Distance, &limits, &config).unwrap();
        let r0 = rrt_star(&without, query, &Distance, &limits, &config).unwrap();
        assert!(r1.found);
        assert_eq!((r1.path, r1.cost.to_bits()), (r0.path, r0.cost.to_bits()));
        // The certification did fire, and did not certify everything.
        let (built, certified) = with.robot_certificate(&robot).tile_counts();
        assert!(
            certified > built / 4 && certified < built,
            "{res}: {certified} of {built} tiles"
        );
    }
}

#[test]
fn segment_checks_are_the_same_with_and_without_certification() {
    let robot = Robot {
        max_pitch_up_deg: 20.0,
        max_step: 0.05,
        ..Robot::default()
    };
    let limits = Limits::none().with_robot(robot).unwrap();
    let with = terrain(0.1, Interpolation::Bicubic);
    let without = terrain(0.1, Interpolation::Bicubic).with_robot_certification(None);
    let mut state = 17u64;
    let mut rnd = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut allowed, mut refused) = (0, 0);
    for _ in 0..600 {
        let a = Point2::new(9.0 * rnd(), 9.0 * rnd());
        let b = a + nalgebra::Vector2::new(rnd() - 0.5, rnd() - 0.5) * 4.0;
        let v1 = limits.check_segment(&with, a, b).unwrap();
        let v0 = limits.check_segment(&without, a, b).unwrap();
        assert_eq!(format!("{v1:?}"), format!("{v0:?}"), "{a} -> {b}");
        assert_eq!(
            limits.segment_allowed(&with, a, b),
            limits.segment_allowed(&without, a, b)
        );
        if v1.is_none() {
            allowed += 1;
        } else {
            refused += 1;
        }
    }
    assert!(allowed > 100 && refused > 100, "{allowed} {refused}");
}
