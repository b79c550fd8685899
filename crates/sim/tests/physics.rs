//! The simulation crate's own integration tests: the controller on the kinematic unicycle, the
//! physics runs on flat ground and slopes, determinism, batches and input validation.

use nalgebra::{Point2, Point3};
use roughplan_sim::{
    ControllerConfig, Outcome, PathFollower, RobotConfig, SimConfig, SimError, SimModel, SimResult,
    simulate, simulate_batch,
};
use roughplan_terrain::{
    ElevationGrid, Heightfield, Interpolation, Robot, SyntheticKind, Threads, synthetic,
};

fn flat(w: f64, h: f64) -> Heightfield {
    Heightfield::new(
        synthetic(SyntheticKind::Flat, [w, h], 0.25, 0).unwrap(),
        Interpolation::Bilinear,
    )
}

/// Flat for x < `foot`, then a plane rising along +x at `deg` degrees.
fn ramp(deg: f64, foot: f64) -> Heightfield {
    let (nx, ny, r) = (61, 41, 0.25);
    let t = deg.to_radians().tan();
    let mut h = Vec::with_capacity(nx * ny);
    for _ in 0..ny {
        for ix in 0..nx {
            h.push(t * (ix as f64 * r - foot).max(0.0));
        }
    }
    Heightfield::new(
        ElevationGrid::from_heights(h, nx, ny, r, [0.0, 0.0]).unwrap(),
        Interpolation::Bilinear,
    )
}

/// Smooth hills, slopes up to about 25°.
fn rough(size: f64) -> Heightfield {
    let r = 0.2;
    let n = (size / r).round() as usize + 1;
    let mut h = Vec::with_capacity(n * n);
    for iy in 0..n {
        for ix in 0..n {
            let (x, y) = (ix as f64 * r, iy as f64 * r);
            h.push(
                0.25 * (0.9 * x).sin() * (0.7 * y).cos()
                    + 0.08 * (2.3 * x + 1.1 * y).sin()
                    + 0.03 * (5.1 * x).cos() * (4.3 * y).sin(),
            );
        }
    }
    Heightfield::new(
        ElevationGrid::from_heights(h, n, n, r, [0.0, 0.0]).unwrap(),
        Interpolation::Bicubic,
    )
}

fn pts(v: &[(f64, f64)]) -> Vec<Point3<f64>> {
    v.iter().map(|&(x, y)| Point3::new(x, y, 0.0)).collect()
}

fn report(name: &str, r: &SimResult) {
    println!(
        "{name}: {} after {:.1} s, cross-track max {:.3} / mean {:.4} / rms {:.4} m, \
         max tilt {:.1} deg, progress {:.2} of {:.2} m, {:.0} simulated s per wall s",
        r.outcome,
        r.duration,
        r.cross_track.max,
        r.cross_track.mean,
        r.cross_track.rms,
        r.max_tilt_deg,
        r.progress,
        r.path_length,
        r.real_time_factor()
    );
}

/// Integrates the unicycle under the follower from an arbitrary start (Euler, small step).
/// Returns (t, x, y) samples and checks every command against the limits.
fn drive_unicycle(
    path: &[Point3<f64>],
    cfg: &ControllerConfig,
    start: (f64, f64, f64),
    seconds: f64,
) -> Vec<(f64, f64, f64)> {
    let robot = RobotConfig::default();
    let mut f =
        PathFollower::new(path, cfg, robot.robot.track_width, robot.robot.wheel_radius).unwrap();
    let dt = 0.005;
    let (mut x, mut y, mut yaw) = start;
    let mut out = Vec::new();
    for k in 0..(seconds / dt) as usize {
        let c = f.command(x, y, yaw);
        assert!(c.v.abs() <= cfg.max_speed + 1e-12, "{c:?}");
        assert!(c.omega.abs() <= cfg.max_yaw_rate + 1e-12, "{c:?}");
        assert!(
            c.left.abs().max(c.right.abs()) <= cfg.max_wheel_speed + 1e-12,
            "{c:?}"
        );
        x += c.v * yaw.cos() * dt;
        y += c.v * yaw.sin() * dt;
        yaw += c.omega * dt;
        out.push((k as f64 * dt, x, y));
    }
    out
}

#[test]
fn controller_converges_onto_a_straight_line_from_an_offset_start() {
    let path = pts(&[(0.0, 0.0), (40.0, 0.0)]);
    let cfg = ControllerConfig::default();
    // 1 m to the left, heading 35 degrees away from the line.
    let run = drive_unicycle(&path, &cfg, (0.0, 1.0, 0.6), 60.0);
    let err = |lo: f64, hi: f64| {
        run.iter()
            .filter(|s| s.0 >= lo && s.0 < hi)
            .map(|s| s.2.abs())
            .fold(0.0f64, f64::max)
    };
    // The error decays: below a few centimetres after 15 s, a millimetre after 30 s.
    assert!(err(0.0, 1.0) > 0.9);
    assert!(err(15.0, 20.0) < 0.03, "{}", err(15.0, 20.0));
    assert!(err(30.0, 60.0) < 1e-3, "{}", err(30.0, 60.0));
    assert!(err(5.0, 10.0) > err(15.0, 20.0));
    // And it moves along at the reference speed.
    let last = run.last().unwrap();
    assert!(last.1 > 0.9 * cfg.speed * 60.0 - 5.0, "{last:?}");
}

#[test]
fn controller_converges_onto_a_circle_from_an_offset_start() {
    let r = 4.0;
    let n = 400;
    let circle: Vec<Point3<f64>> = (0..=n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            Point3::new(r * a.cos(), r * a.sin(), 0.0)
        })
        .collect();
    let cfg = ControllerConfig::default();
    for &(start, name) in &[
        ((r + 0.8, 0.0, 1.2), "outside"),
        ((r - 1.0, 0.0, 2.5), "inside"),
    ] {
        let run = drive_unicycle(&circle, &cfg, start, 50.0);
        let err = |lo: f64, hi: f64| {
            run.iter()
                .filter(|s| s.0 >= lo && s.0 < hi)
                .map(|s| ((s.1 * s.1 + s.2 * s.2).sqrt() - r).abs())
                .fold(0.0f64, f64::max)
        };
        assert!(err(0.0, 0.5) > 0.7, "{name}");
        // The axle centre trails the controlled point on a chord: d²/(2R) = 5 mm inside.
        assert!(err(25.0, 50.0) < 0.01, "{name}: {}", err(25.0, 50.0));
    }
}

#[test]
fn kinematic_runs_reach_the_goal_within_the_limits() {
    let field = flat(20.0, 20.0);
    let path = pts(&[(2.0, 2.0), (12.0, 2.0), (12.0, 12.0), (3.0, 17.0)]);
    let cfg = ControllerConfig::default();
    let r = simulate(&field, &path, &SimConfig::kinematic(0.01, 200.0)).unwrap();
    report("kinematic zig-zag", &r);
    assert_eq!(r.outcome, Outcome::GoalReached);
    assert_eq!(r.model, SimModel::Kinematic);
    assert!(r.final_goal_distance <= cfg.goal_tolerance);
    assert!(r.cross_track.max < 0.15 && r.cross_track.mean < 0.01);
    for s in &r.trajectory {
        assert!(s.cmd_v.abs() <= cfg.max_speed + 1e-12);
        assert!(s.cmd_omega.abs() <= cfg.max_yaw_rate + 1e-12);
        assert!(s.cmd_left.abs().max(s.cmd_right.abs()) <= cfg.max_wheel_speed + 1e-12);
        assert_eq!(s.z, RobotConfig::default().chassis_centre_height());
    }
    // The driven length is about the path length (the corners are cut a little).
    assert!(
        (r.distance_driven - r.path_length).abs() < 0.5,
        "{} vs {}",
        r.distance_driven,
        r.path_length
    );
}

#[test]
fn physics_follows_a_straight_path_on_flat_ground() {
    let field = flat(20.0, 10.0);
    let path = pts(&[(2.0, 5.0), (15.0, 5.0)]);
    let r = simulate(&field, &path, &SimConfig::new(1.0 / 120.0, 60.0)).unwrap();
    report("physics straight", &r);
    assert_eq!(r.outcome, Outcome::GoalReached);
    assert!(r.cross_track.max < 0.02, "{:?}", r.cross_track);
    assert!(r.cross_track.mean < 0.005, "{:?}", r.cross_track);
    assert!(r.max_tilt_deg < 1.0);
    // Near the reference speed on the straight: 13 m at 0.4 m/s plus the slow-down.
    assert!(r.duration > 32.0 && r.duration < 40.0, "{}", r.duration);
    let mid = &r.trajectory[r.trajectory.len() / 2];
    assert!((mid.v - 0.4).abs() < 0.03, "{mid:?}");
    // The driven path is on the terrain and goes from the start to the goal.
    let driven = r.driven_path();
    assert!((driven[0].xy() - Point2::new(2.0, 5.0)).norm() < 0.05);
    let tol = ControllerConfig::default().goal_tolerance;
    assert!((driven.last().unwrap().xy() - Point2::new(15.0, 5.0)).norm() <= tol);
    assert!(driven.iter().all(|p| p.z == 0.0));
}

#[test]
fn physics_follows_an_l_shaped_path_on_flat_ground() {
    let field = flat(16.0, 16.0);
    let path = pts(&[(2.0, 2.0), (12.0, 2.0), (12.0, 12.0)]);
    let r = simulate(&field, &path, &SimConfig::new(1.0 / 120.0, 90.0)).unwrap();
    report("physics L", &r);
    assert_eq!(r.outcome, Outcome::GoalReached);
    // The corner is cut by a few centimetres; elsewhere the robot is on the line.
    assert!(r.cross_track.max < 0.12, "{:?}", r.cross_track);
    assert!(r.cross_track.mean < 0.01, "{:?}", r.cross_track);
    let after_corner = r
        .trajectory
        .iter()
        .filter(|s| s.y > 5.0)
        .map(|s| s.cross_track)
        .fold(0.0, f64::max);
    assert!(after_corner < 0.02, "{after_corner}");
}

#[test]
fn physics_climbs_a_moderate_ramp_but_not_a_steep_one() {
    let path = pts(&[(1.0, 5.0), (10.0, 5.0)]);
    let easy = simulate(&ramp(20.0, 3.0), &path, &SimConfig::new(1.0 / 120.0, 60.0)).unwrap();
    report("physics ramp 20 deg", &easy);
    assert_eq!(easy.outcome, Outcome::GoalReached);
    assert!(
        (easy.max_pitch_deg - 20.0).abs() < 2.0,
        "{}",
        easy.max_pitch_deg
    );
    // 55 degrees: beyond the friction limit atan(1) = 45 degrees.
    let steep = simulate(&ramp(55.0, 3.0), &path, &SimConfig::new(1.0 / 120.0, 60.0)).unwrap();
    report("physics ramp 55 deg", &steep);
    assert!(
        matches!(steep.outcome, Outcome::Stuck | Outcome::TippedOver),
        "{}",
        steep.outcome
    );
    assert!(steep.progress < 5.0, "{}", steep.progress);
    // It stalls facing up the ramp, a heading error of almost nothing: no stall recovery.
    assert_eq!(steep.recoveries, 0);
}

/// The stall recovery changes nothing in a run that never stalls at a large heading error:
/// the trajectory is bit for bit the one without the recovery (`stall_time` 0), both models.
#[test]
fn runs_without_a_stall_are_unchanged_by_the_stall_recovery() {
    let off = |c: &SimConfig| SimConfig {
        controller: ControllerConfig {
            stall_time: 0.0,
            ..c.controller.clone()
        },
        ..c.clone()
    };
    let cases = [
        (
            flat(16.0, 16.0),
            pts(&[(2.0, 2.0), (12.0, 2.0), (12.0, 12.0)]),
            SimConfig::new(1.0 / 120.0, 90.0),
        ),
        (
            rough(8.0),
            pts(&[(1.0, 1.0), (6.0, 2.0), (6.5, 6.0)]),
            SimConfig::new(1.0 / 120.0, 40.0),
        ),
        (
            flat(16.0, 16.0),
            pts(&[(2.0, 2.0), (12.0, 2.0), (12.0, 12.0), (2.0, 12.0)]),
            SimConfig::kinematic(0.01, 90.0),
        ),
    ];
    for (field, path, with) in cases {
        let a = simulate(&field, &path, &with).unwrap();
        let b = simulate(&field, &path, &off(&with)).unwrap();
        report("with the stall recovery", &a);
        assert_eq!(a.outcome, Outcome::GoalReached);
        assert_eq!((a.recoveries, b.recoveries), (0, 0));
        assert_eq!(a.trajectory.len(), b.trajectory.len());
        for (s, t) in a.trajectory.iter().zip(&b.trajectory) {
            let (s, t) = (s.to_array(), t.to_array());
            assert!(
                s.iter().zip(&t).all(|(u, v)| u.to_bits() == v.to_bits()),
                "{s:?} vs {t:?}"
            );
        }
    }
}

#[test]
fn physics_runs_are_bit_identical() {
    let field = rough(8.0);
    let path = pts(&[(1.0, 1.0), (6.0, 2.0), (6.5, 6.0)]);
    let run = || simulate(&field, &path, &SimConfig::new(1.0 / 120.0, 12.0)).unwrap();
    let (a, b) = (run(), run());
    report("physics rough (determinism)", &a);
    assert_eq!(a.trajectory.len(), b.trajectory.len());
    assert!(a.trajectory.len() > 100);
    for (s, t) in a.trajectory.iter().zip(&b.trajectory) {
        let (s, t) = (s.to_array(), t.to_array());
        assert!(
            s.iter().zip(&t).all(|(u, v)| u.to_bits() == v.to_bits()),
            "{s:?} vs {t:?}"
        );
    }
    assert_eq!(a.outcome, b.outcome);
    assert_eq!(a.cross_track, b.cross_track);
    // The terrain is really rough for the robot.
    assert!(a.max_tilt_deg > 8.0, "{}", a.max_tilt_deg);
}

#[test]
fn batch_results_are_in_input_order_and_equal_single_runs() {
    let field = flat(12.0, 12.0);
    let paths = vec![
        pts(&[(1.0, 1.0), (10.0, 1.0)]),
        pts(&[(1.0, 1.0), (1.0, 4.0), (6.0, 4.0)]),
        pts(&[(1.0, 1.0)]),
        pts(&[(2.0, 9.0), (9.0, 2.0)]),
    ];
    for model in [SimModel::Kinematic, SimModel::Physics] {
        let sim = SimConfig {
            model,
            max_time: if model == SimModel::Physics {
                6.0
            } else {
                60.0
            },
            ..Default::default()
        };
        for threads in [1, 2] {
            let batch = simulate_batch(&field, &paths, &sim, Threads::new(threads).unwrap());
            assert_eq!(batch.len(), paths.len());
            for (p, b) in paths.iter().zip(&batch) {
                let single = simulate(&field, p, &sim);
                match (b, &single) {
                    (Ok(b), Ok(s)) => assert_eq!(b.trajectory, s.trajectory),
                    (Err(e), Err(f)) => assert_eq!(e, f),
                    _ => panic!("batch {b:?} vs single {single:?}"),
                }
            }
            assert!(matches!(batch[2], Err(SimError::InvalidPath { .. })));
        }
    }
}

#[test]
fn invalid_inputs_are_rejected_with_context() {
    let field = flat(10.0, 10.0);
    let path = pts(&[(1.0, 1.0), (8.0, 1.0)]);
    let name = |r: Result<SimResult, SimError>| match r {
        Err(SimError::InvalidParameter { name, .. }) => name,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        name(simulate(&field, &path, &SimConfig::new(0.0, 10.0))),
        "dt"
    );
    assert_eq!(
        name(simulate(&field, &path, &SimConfig::new(f64::NAN, 10.0))),
        "dt"
    );
    assert_eq!(
        name(simulate(&field, &path, &SimConfig::new(0.01, -1.0))),
        "max_time"
    );
    let bad = RobotConfig {
        robot: Robot {
            wheel_radius: -0.1,
            ..Default::default()
        },
        ..Default::default()
    };
    assert_eq!(
        name(simulate(
            &field,
            &path,
            &SimConfig {
                robot: bad,
                ..SimConfig::new(0.01, 10.0)
            }
        )),
        "robot.wheel_radius"
    );
    let bad = RobotConfig {
        robot: Robot {
            mass: 2.0,
            ..Default::default()
        },
        ..Default::default()
    };
    assert_eq!(
        name(simulate(
            &field,
            &path,
            &SimConfig {
                robot: bad,
                ..SimConfig::new(0.01, 10.0)
            }
        )),
        "robot.mass"
    );
    let bad = ControllerConfig {
        speed: 0.0,
        ..Default::default()
    };
    assert_eq!(
        name(simulate(
            &field,
            &path,
            &SimConfig {
                controller: bad,
                ..SimConfig::new(0.01, 10.0)
            }
        )),
        "controller.speed"
    );
    let e = simulate(&field, &pts(&[(1.0, 1.0)]), &SimConfig::new(0.01, 10.0)).unwrap_err();
    assert!(matches!(e, SimError::InvalidPath { .. }), "{e}");
    let e = simulate(
        &field,
        &pts(&[(1.0, 1.0), (f64::INFINITY, 1.0)]),
        &SimConfig::new(0.01, 10.0),
    )
    .unwrap_err();
    assert!(e.to_string().contains("point 1"), "{e}");
    match simulate(
        &field,
        &pts(&[(1.0, 1.0), (5.0, 5.0), (11.0, 5.0)]),
        &SimConfig::new(0.01, 10.0),
    ) {
        Err(SimError::PathOutsideTerrain { index, x, .. }) => assert_eq!((index, x), (2, 11.0)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn kinematic_outcomes_left_terrain_and_tipped_over() {
    // A strip of unknown cells across the middle.
    let (nx, ny, r) = (41, 41, 0.25);
    let mut h = vec![0.0; nx * ny];
    for iy in 0..ny {
        for ix in 19..22 {
            h[iy * nx + ix] = f64::NAN;
        }
    }
    let holed = Heightfield::new(
        ElevationGrid::from_heights(h, nx, ny, r, [0.0, 0.0]).unwrap(),
        Interpolation::Bilinear,
    );
    let path = pts(&[(1.0, 5.0), (9.0, 5.0)]);
    let k = simulate(&holed, &path, &SimConfig::kinematic(0.01, 60.0)).unwrap();
    assert_eq!(k.outcome, Outcome::LeftTerrain);
    let last = k.trajectory.last().unwrap();
    assert!(last.x > 4.5 && last.x < 4.8, "{last:?}");
    assert!(last.ground_z.is_nan());
    // Physics: the robot drops into the pit the unknown cells become.
    let p = simulate(&holed, &path, &SimConfig::new(1.0 / 120.0, 60.0)).unwrap();
    report("physics over unknown cells", &p);
    assert!(
        matches!(
            p.outcome,
            Outcome::LeftTerrain | Outcome::Stuck | Outcome::TippedOver
        ),
        "{}",
        p.outcome
    );
    assert!(p.trajectory.last().unwrap().x < 5.3);

    // Laid on a 65 degree slope the kinematic robot is beyond the 60 degree tip limit at once.
    let steep = Heightfield::new(
        synthetic(
            SyntheticKind::Incline { angle_deg: 65.0 },
            [10.0, 10.0],
            0.25,
            0,
        )
        .unwrap(),
        Interpolation::Bilinear,
    );
    let t = simulate(&steep, &path, &SimConfig::kinematic(0.01, 60.0)).unwrap();
    assert_eq!(t.outcome, Outcome::TippedOver);
    assert_eq!(t.steps, 0);
    assert!((t.max_tilt_deg - 65.0).abs() < 1e-9);
    assert_eq!(Outcome::TippedOver.as_str(), "tipped_over");
}

/// An 11.6° side slope with bumps of up to 13 cm, and a path turning left by 48° on it (found by
/// a seeded search for a corner where the plain follower stands for good; smooth side slopes of
/// 8–31° never stall it). Without the stall recovery the robot stands at the corner, the left
/// side's wheels commanded still, until the run is stuck; with it, it turns on the spot and
/// reaches the goal.
#[test]
fn a_stall_at_a_corner_on_a_bumpy_side_slope_is_recovered() {
    let (n, r) = (101usize, 0.1);
    let (deg, amp, wl) = (
        11.641364268321125f64,
        0.0871905216825127,
        0.7585462933693583,
    );
    let ph = [
        3.218599972139158,
        4.74409030852372,
        0.9319088254452262,
        5.163648330451445,
    ];
    let tau = 2.0 * std::f64::consts::PI;
    let mut h = Vec::with_capacity(n * n);
    for iy in 0..n {
        for ix in 0..n {
            let (x, y) = (ix as f64 * r, iy as f64 * r);
            h.push(
                deg.to_radians().tan() * y
                    + amp * (tau * x / wl + ph[0]).sin() * (tau * y / wl + ph[1]).sin()
                    + 0.5
                        * amp
                        * (tau * x / (0.6 * wl) + ph[2]).sin()
                        * (tau * y / (0.7 * wl) + ph[3]).cos(),
            );
        }
    }
    let field = Heightfield::new(
        ElevationGrid::from_heights(h, n, n, r, [0.0, 0.0]).unwrap(),
        Interpolation::Bicubic,
    );
    let path = pts(&[
        (7.78095626124929, 3.2852608497776052),
        (5.160355380520524, 4.745552267243178),
        (2.3264472372255707, 3.7611922541552048),
    ]);
    let with = SimConfig::new(1.0 / 120.0, 40.0);
    let without = SimConfig {
        controller: ControllerConfig {
            stall_time: 0.0,
            ..Default::default()
        },
        ..with.clone()
    };
    let off = simulate(&field, &path, &without).unwrap();
    let on = simulate(&field, &path, &with).unwrap();
    report("bumpy side slope, no recovery", &off);
    report("bumpy side slope, stall recovery", &on);
    let corner = (path[1] - path[0]).xy().norm();
    assert_eq!((off.outcome, off.recoveries), (Outcome::Stuck, 0));
    assert!(
        off.progress > corner - 1.0 && off.progress < corner + 0.2,
        "{}",
        off.progress
    );
    let standing: Vec<_> = off
        .trajectory
        .iter()
        .filter(|s| s.t >= off.duration - 4.0)
        .collect();
    for s in &standing[..standing.len() - 1] {
        assert!(s.cmd_left.abs() < 0.1 * s.cmd_right, "{s:?}");
    }
    assert_eq!(on.outcome, Outcome::GoalReached);
    assert!(on.recoveries >= 1);
}
