//! Robot limits through the public API: every planner's path passes the independent segment
//! check, the check's witnesses are what they say, and bad endpoints name the limit.

use roughplan::planners::{
    Distance, Limits, PlanError, RrtStarConfig, Violation, astar, dijkstra, rrt_star, theta_star,
};
use roughplan::terrain::nalgebra::Point2;
use roughplan::terrain::{
    ElevationGrid, Heightfield, Interpolation, Robot, RobotLimit, SyntheticKind, synthetic,
};

fn hills(size: f64, res: f64, seed: u64) -> Heightfield {
    let grid = synthetic(SyntheticKind::Hills, [size, size], res, seed).unwrap();
    Heightfield::new(grid, Interpolation::Bicubic)
}

fn from_fn(f: impl Fn(f64, f64) -> f64, n: usize, res: f64) -> Heightfield {
    let mut h = Vec::with_capacity(n * n);
    for iy in 0..n {
        for ix in 0..n {
            h.push(f(ix as f64 * res, iy as f64 * res));
        }
    }
    Heightfield::new(
        ElevationGrid::from_heights(h, n, n, res, [0.0, 0.0]).unwrap(),
        Interpolation::Bicubic,
    )
}

fn assert_path_keeps(limits: &Limits, field: &Heightfield, path: &[Point2<f64>], who: &str) {
    for w in path.windows(2) {
        assert_eq!(
            limits.check_segment(field, w[0], w[1]),
            Ok(None),
            "{who}: {} -> {}",
            w[0],
            w[1]
        );
    }
}

/// On hills with tight limits, every planner finds a path and every segment of it keeps the
/// robot's limits by the public check; the point-only path breaks them.
#[test]
fn every_planner_returns_paths_that_keep_the_robot_limits() {
    let field = hills(16.0, 0.2, 3);
    let b = field.bounds();
    let (start, goal) = (
        Point2::new(b.min_x + 1.5, b.min_y + 1.5),
        Point2::new(b.max_x - 1.5, b.max_y - 1.5),
    );
    let robot = Robot {
        max_roll_deg: 12.0,
        max_pitch_up_deg: 12.0,
        max_pitch_down_deg: 15.0,
        ..Robot::default()
    };
    let limits = Limits::none().with_robot(robot).unwrap();
    let free = dijkstra(&field, (start, goal), &Distance, &Limits::none()).unwrap();
    let free_xy: Vec<Point2<f64>> = free.path.iter().map(|p| p.xy()).collect();
    let broken = free_xy
        .windows(2)
        .filter(|w| limits.check_segment(&field, w[0], w[1]) != Ok(None))
        .count();
    assert!(
        broken > 0,
        "the unlimited path should break the tight limits"
    );

    let d = dijkstra(&field, (start, goal), &Distance, &limits).unwrap();
    let a = astar(&field, (start, goal), &Distance, &limits).unwrap();
    let t = theta_star(&field, (start, goal), &Distance, &limits).unwrap();
    let config = RrtStarConfig {
        iterations: 3000,
        seed: 4,
        ..Default::default()
    };
    let r = rrt_star(&field, (start, goal), &Distance, &limits, &config).unwrap();
    assert!(
        d.found && a.found && t.found,
        "{} {} {}",
        d.found,
        a.found,
        t.found
    );
    assert!((d.cost - a.cost).abs() <= 1e-9 * d.cost);
    assert!(d.cost >= free.cost - 1e-9);
    for (who, path) in [
        ("dijkstra", &d.path),
        ("astar", &a.path),
        ("theta*", &t.path),
        ("rrt*", &r.path),
    ] {
        let xy: Vec<Point2<f64>> = path.iter().map(|p| p.xy()).collect();
        assert_path_keeps(&limits, &field, &xy, who);
    }
}

/// Each witness of `check_segment` holds: the pose it names breaks the limit it names by the
/// amount it says, or has no terrain under it; and the decision equals `segment_allowed`.
#[test]
fn robot_violations_are_what_they_say() {
    let field = hills(12.0, 0.2, 5);
    let robot = Robot {
        max_roll_deg: 15.0,
        max_pitch_up_deg: 15.0,
        max_pitch_down_deg: 20.0,
        max_step: 0.03,
        min_clearance: 0.06,
        ..Robot::default()
    };
    let limits = Limits::none().with_robot(robot).unwrap();
    let b = field.bounds();
    let mut state = 17u64;
    let mut rnd = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut seen = std::collections::HashSet::new();
    let (mut ok, mut no_height) = (0, 0);
    for _ in 0..400 {
        let a = Point2::new(b.min_x + rnd() * b.width(), b.min_y + rnd() * b.height());
        let q = a + nalgebra_vec(rnd() - 0.5, rnd() - 0.5) * 4.0;
        let v = limits.check_segment(&field, a, q).unwrap();
        assert_eq!(v.is_none(), limits.segment_allowed(&field, a, q));
        match v {
            None => ok += 1,
            Some(Violation::Robot {
                x,
                y,
                yaw,
                violation,
            }) => {
                let pose = robot.pose(&field, Point2::new(x, y), yaw).unwrap();
                assert_eq!(robot.violation(&pose), Some(violation));
                assert!(violation.excess() > 0.0);
                seen.insert(violation.limit);
            }
            Some(Violation::RobotNoHeight { x, y, yaw, px, py }) => {
                assert!(robot.pose(&field, Point2::new(x, y), yaw).is_err());
                assert!(field.height(Point2::new(px, py)).is_none());
                no_height += 1;
            }
            Some(Violation::NoHeight { .. }) => no_height += 1,
            Some(other) => panic!("{other:?}"),
        }
    }
    assert!(ok > 5 && no_height > 5, "{ok} {no_height}");
    // Limits are checked in the order roll, pitch up, pitch down, step, clearance: the first
    // kinds are the ones met first.
    for limit in [RobotLimit::Roll, RobotLimit::PitchUp] {
        assert!(seen.contains(&limit), "{limit} never seen: {seen:?}");
    }
    assert!(seen.len() >= 3, "{seen:?}");
}

fn nalgebra_vec(x: f64, y: f64) -> roughplan::terrain::nalgebra::Vector2<f64> {
    roughplan::terrain::nalgebra::Vector2::new(x, y)
}

/// A start on a 40-degree incline, where the robot breaks a 30-degree limit at every heading,
/// is an error that names the limit and by how much; the same start is fine for 45 degrees.
#[test]
fn a_start_the_robot_cannot_stand_on_names_the_limit() {
    let t = 40f64.to_radians().tan();
    let field = from_fn(|x, _| t * x, 60, 0.1);
    let (start, goal) = (Point2::new(3.0, 3.0), Point2::new(3.0, 4.0));
    let tight = Limits::none()
        .with_robot(Robot {
            max_roll_deg: 30.0,
            max_pitch_up_deg: 30.0,
            max_pitch_down_deg: 30.0,
            ..Robot::default()
        })
        .unwrap();
    let err = dijkstra(&field, (start, goal), &Distance, &tight).unwrap_err();
    let text = err.to_string();
    assert!(
        matches!(err, PlanError::InvalidEndpoint { which: "start", .. }),
        "{text}"
    );
    assert!(
        text.contains("every heading") && text.contains("by ") && text.contains("_deg"),
        "{text}"
    );
    let loose = Limits::none()
        .with_robot(Robot {
            max_roll_deg: 45.0,
            max_pitch_up_deg: 45.0,
            max_pitch_down_deg: 45.0,
            ..Robot::default()
        })
        .unwrap();
    let r = dijkstra(&field, (start, goal), &Distance, &loose).unwrap();
    assert!(r.found);
    // A robot longer than the terrain is refused with the sizes.
    let tiny = from_fn(|_, _| 0.0, 5, 0.1);
    let err = dijkstra(
        &tiny,
        (Point2::new(0.1, 0.1), Point2::new(0.3, 0.3)),
        &Distance,
        &loose,
    )
    .unwrap_err();
    assert!(err.to_string().contains("larger than the terrain"), "{err}");
    // Invalid robots are refused with the field's name.
    let err = Limits::none()
        .with_robot(Robot {
            wheel_radius: f64::NAN,
            ..Robot::default()
        })
        .unwrap_err();
    assert!(err.to_string().contains("wheel_radius = NaN"), "{err}");
}
