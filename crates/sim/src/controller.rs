//! The path follower: a vector field around the path, tracked by feedback linearization of the
//! unicycle, turned into skid-steer wheel speeds.

use std::f64::consts::FRAC_2_PI;

use nalgebra::{Point2, Point3, Vector2};

use crate::path::{Polyline, Tracker};
use crate::{ControllerConfig, SimError};

/// What the follower asks of the robot at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Command {
    /// Forward speed of the axle centre, m/s.
    pub v: f64,
    /// Yaw rate, rad/s (counter-clockwise positive).
    pub omega: f64,
    /// Angular speed of the left wheels, rad/s (positive rolls forward).
    pub left: f64,
    /// Angular speed of the right wheels, rad/s.
    pub right: f64,
}

/// Follows a path with the artificial vector field of Gonçalves et al., tracked by feedback
/// linearization of the unicycle model, and converts the result to skid-steer wheel speeds.
///
/// **Vector field.** At a point `p`, let `d` be the distance to the closest point of the path,
/// `n̂` the unit vector from `p` towards it and `t̂` the path's unit tangent there (the bisector
/// of the two segments' directions at a vertex). The desired direction of motion is
///
/// ```text
/// u(p) = normalise(G(d) n̂ + H(d) t̂),   G(d) = (2/π) atan(k_f d),   H(d) = sqrt(1 − G(d)²)
/// ```
///
/// far from the path (G → 1) the field points at the path, on it (G = 0) along it. The path is
/// extended beyond its last point along the direction of its last metre, so the field stays
/// defined there. The closest points are tracked: the axle centre's is searched near the
/// previous one, the controlled point's only forward of its previous one and at most
/// `d_fl + 0.5 m` (plus twice the centre's distance to the path) ahead of the centre's, so
/// that neither jumps to another stretch of a path that passes near itself.
///
/// **Speed.** The controlled point moves at `v_ref · u(p)`, slowed in proportion to the
/// remaining length `L − s` (s = arc length of the axle centre's closest point) over the last
/// `slow_down_distance`, and never below `min_speed`:
/// `v_ref' = clamp(v_ref (L − s) / slow_down_distance, min_speed, v_ref)`.
///
/// **Feedback linearization.** The unicycle `ẋ = v cos ψ, ẏ = v sin ψ, ψ̇ = ω` is not
/// controllable at its axle centre in every direction, but the point `P = (x, y) + d_fl (cos ψ,
/// sin ψ)` ahead of it is: `Ṗ = [[cos ψ, −d_fl sin ψ], [sin ψ, d_fl cos ψ]] (v, ω)`, an
/// invertible map. Asking `Ṗ = v_ref' u(P)` gives
///
/// ```text
/// v = cos ψ ẋ_P + sin ψ ẏ_P,        ω = (−sin ψ ẋ_P + cos ψ ẏ_P) / d_fl
/// ```
///
/// **Skid steering.** Each side's wheels turn at `ω_L = (v − ω χB/2) / r` and
/// `ω_R = (v + ω χB/2) / r` (B = track width, r = wheel radius, χ ≥ 1 the skid factor).
///
/// **Limits.** When `|v| > v_max`, `|ω| > ω_max` or a wheel speed exceeds its limit, `v` and `ω`
/// are divided by the same factor (the largest of the ratios), so the commanded curvature
/// `ω / v` is kept.
///
/// **Stall recovery** ([`PathFollower::command_at`]; the settings `stall_*` and `recovery_*` of
/// [`ControllerConfig`]). With a heading error `θ` (from the heading to `u(P)`) the law above
/// asks for `v = v_ref' cos θ`, `ω = v_ref' sin θ / d_fl`, and the inner side's wheels stand
/// still where `tan |θ| = 2 d_fl / (χ B)` (24.4° for the defaults): the robot must pivot about
/// that side's braked wheels. Where the ground does not let it (a side slope, bumps under the
/// wheels) it stands, `θ` stays where it is, and so does the command. When for `stall_time`
/// the progress has not grown by `stall_distance` nor the heading turned by `stall_yaw_deg`
/// while `|θ| ≥ stall_heading_deg`, the follower turns the robot on the spot instead
/// (`v = 0`, `ω = ±recovery_yaw_rate` towards `u(P)`: both sides' wheels at the same speed in
/// opposite directions, a turn that needs no braked side), until `|θ| ≤ recovery_exit_deg`,
/// and then follows the field again. The stall timer restarts then and whenever the robot
/// progresses or turns, so until a stall first lasts `stall_time` the commands are exactly
/// those of [`PathFollower::command`].
#[derive(Debug, Clone)]
pub struct PathFollower {
    cfg: ControllerConfig,
    track_width: f64,
    wheel_radius: f64,
    path: Polyline,
    field_path: Polyline,
    centre: Tracker,
    point: Tracker,
    progress: f64,
    heading_error: f64,
    stall: Option<StallClock>,
    recovering: bool,
    recoveries: usize,
}

/// Where the stall timer last restarted.
#[derive(Debug, Clone, Copy)]
struct StallClock {
    t: f64,
    progress: f64,
    yaw: f64,
}

/// Wraps an angle into [−π, π].
fn wrapped(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

impl PathFollower {
    /// A follower for `path` (its x and y; heights are ignored) for a robot of the given track
    /// width B and wheel radius r (metres).
    pub fn new(
        path: &[Point3<f64>],
        controller: &ControllerConfig,
        track_width: f64,
        wheel_radius: f64,
    ) -> Result<Self, SimError> {
        controller.validate()?;
        for (name, v) in [("track_width", track_width), ("wheel_radius", wheel_radius)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::invalid(name, v, "a finite number of metres > 0"));
            }
        }
        let path = Polyline::from_path(path)?;
        let field_path = path.extended(
            controller.lookahead + 2.0 * controller.goal_tolerance + 1.0,
            1.0,
        );
        Ok(PathFollower {
            cfg: controller.clone(),
            track_width,
            wheel_radius,
            path,
            field_path,
            centre: Tracker::new(),
            point: Tracker::monotone(),
            progress: 0.0,
            heading_error: 0.0,
            stall: None,
            recovering: false,
            recoveries: 0,
        })
    }

    /// The settings.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// Planar length of the path, metres.
    pub fn path_length(&self) -> f64 {
        self.path.length()
    }

    /// The goal: the path's last point.
    pub fn goal(&self) -> Point2<f64> {
        self.path.end()
    }

    /// Arc length of the axle centre's closest point on the path, as of the last
    /// [`PathFollower::command`].
    pub fn progress(&self) -> f64 {
        self.progress
    }

    /// The heading error `θ` of the last command: the angle from the heading to the field's
    /// direction at the controlled point, radians in [−π, π] (counter-clockwise positive).
    pub fn heading_error(&self) -> f64 {
        self.heading_error
    }

    /// How many times [`PathFollower::command_at`] has started a stall recovery.
    pub fn recoveries(&self) -> usize {
        self.recoveries
    }

    /// True while [`PathFollower::command_at`] turns the robot on the spot to recover from a
    /// stall.
    pub fn recovering(&self) -> bool {
        self.recovering
    }

    /// True when `(x, y)` is within the goal tolerance of the goal and the progress (as of the
    /// last [`PathFollower::command`]) has come within `2 × tolerance + d_fl + 0.5 m` of the
    /// path's length (so that a path ending where it starts is not finished at once).
    pub fn goal_reached(&self, x: f64, y: f64) -> bool {
        let tol = self.cfg.goal_tolerance;
        let near_end = self.path.length() - (2.0 * tol + self.cfg.lookahead + 0.5);
        (Point2::new(x, y) - self.goal()).norm() <= tol && self.progress >= near_end
    }

    /// The field's unit direction at `p`, with the closest point searched over the whole
    /// (extended) path.
    pub fn field_direction(&self, p: Point2<f64>) -> Vector2<f64> {
        let c = self.field_path.closest(p);
        self.direction_from(p, &c)
    }

    fn direction_from(&self, p: Point2<f64>, c: &crate::path::Closest) -> Vector2<f64> {
        let t = self.field_path.tangent(c);
        if c.distance <= 1e-12 {
            return t;
        }
        let n = (c.point - p) / c.distance;
        let g = FRAC_2_PI * (self.cfg.field_gain * c.distance).atan();
        let h = (1.0 - g * g).max(0.0).sqrt();
        let u = n * g + t * h;
        let norm = u.norm();
        if norm > 1e-9 { u / norm } else { t }
    }

    /// The command for a robot whose axle centre is at `(x, y)` with heading `yaw` (radians,
    /// from +x, counter-clockwise). Updates the progress along the path.
    ///
    /// The closest points are searched near the previous ones (see the crate's path tracking),
    /// starting from the beginning of the path: the robot is expected to start near the path's
    /// first point and to be driven by successive calls.
    pub fn command(&mut self, x: f64, y: f64, yaw: f64) -> Command {
        let c = self.centre.update(&self.path, Point2::new(x, y));
        self.progress = c.s;
        let (s, co) = yaw.sin_cos();
        let p = Point2::new(x + self.cfg.lookahead * co, y + self.cfg.lookahead * s);
        if !self.point.is_started() {
            // The controlled point's search starts where the axle centre's is (so that, on a
            // path that ends where it starts, it is not caught by the extension).
            self.point.start_at(c.s, c.distance);
        }
        // The controlled point's closest point may not run ahead of the centre's by more than
        // the look-ahead and a margin: it cannot jump onto a later branch of the path (or the
        // extension) that happens to pass nearby.
        let limit = c.s + self.cfg.lookahead + 0.5 + 2.0 * c.distance;
        let cp = self.point.update_until(&self.field_path, p, limit);
        let u = self.direction_from(p, &cp);
        let remaining = (self.path.length() - c.s).max(0.0);
        let speed = (self.cfg.speed * remaining / self.cfg.slow_down_distance)
            .clamp(self.cfg.min_speed, self.cfg.speed);
        let (xp, yp) = (speed * u.x, speed * u.y);
        let v = co * xp + s * yp;
        let omega = (-s * xp + co * yp) / self.cfg.lookahead;
        self.heading_error = (-s * u.x + co * u.y).atan2(co * u.x + s * u.y);
        self.limit(v, omega)
    }

    /// The command at time `t` (seconds, increasing from call to call) for a robot at `(x, y)`
    /// with heading `yaw`: [`PathFollower::command`] with the stall recovery (see
    /// [`PathFollower`]). With `stall_time` 0 it is [`PathFollower::command`].
    pub fn command_at(&mut self, t: f64, x: f64, y: f64, yaw: f64) -> Command {
        let follow = self.command(x, y, yaw);
        if self.cfg.stall_time == 0.0 {
            return follow;
        }
        let theta = self.heading_error;
        let restart = StallClock {
            t,
            progress: self.progress,
            yaw,
        };
        if self.recovering {
            if theta.abs() > self.cfg.recovery_exit_deg.to_radians() {
                return self.spin(theta);
            }
            self.recovering = false;
            self.stall = Some(restart);
            return follow;
        }
        let clock = match self.stall {
            Some(c)
                if self.progress < c.progress + self.cfg.stall_distance
                    && wrapped(yaw - c.yaw).abs() < self.cfg.stall_yaw_deg.to_radians() =>
            {
                c
            }
            _ => {
                self.stall = Some(restart);
                return follow;
            }
        };
        if t - clock.t >= self.cfg.stall_time
            && theta.abs() >= self.cfg.stall_heading_deg.to_radians()
        {
            self.recovering = true;
            self.recoveries += 1;
            return self.spin(theta);
        }
        follow
    }

    /// Turning on the spot towards a heading error `theta`.
    fn spin(&self, theta: f64) -> Command {
        self.limit(0.0, self.cfg.recovery_yaw_rate.copysign(theta))
    }

    /// Wheel speeds of `(v, ω)` after the curvature-preserving saturation.
    pub fn limit(&self, v: f64, omega: f64) -> Command {
        let half = 0.5 * self.cfg.skid_factor * self.track_width;
        let wheels = |v: f64, w: f64| {
            (
                (v - w * half) / self.wheel_radius,
                (v + w * half) / self.wheel_radius,
            )
        };
        let (l, r) = wheels(v, omega);
        let k = 1f64
            .max(v.abs() / self.cfg.max_speed)
            .max(omega.abs() / self.cfg.max_yaw_rate)
            .max(l.abs().max(r.abs()) / self.cfg.max_wheel_speed);
        let (v, omega) = (v / k, omega / k);
        let (left, right) = wheels(v, omega);
        Command {
            v,
            omega,
            left,
            right,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn follower(path: &[(f64, f64)], cfg: &ControllerConfig) -> PathFollower {
        let p: Vec<Point3<f64>> = path.iter().map(|&(x, y)| Point3::new(x, y, 0.0)).collect();
        PathFollower::new(&p, cfg, 0.44, 0.15).unwrap()
    }

    #[test]
    fn field_points_at_the_path_far_away_and_along_it_on_it() {
        let f = follower(&[(0.0, 0.0), (10.0, 0.0)], &ControllerConfig::default());
        // On the path: the tangent.
        assert_relative_eq!(
            f.field_direction(Point2::new(3.0, 0.0)),
            Vector2::new(1.0, 0.0),
            epsilon = 1e-12
        );
        // Far above: almost straight down.
        let u = f.field_direction(Point2::new(3.0, 1000.0));
        assert!(u.y < -0.999 && u.x > 0.0, "{u}");
        // At distance d: the components are G and H.
        let d = 0.4;
        let g = FRAC_2_PI * (2.0f64 * d).atan();
        let u = f.field_direction(Point2::new(3.0, -d));
        assert_relative_eq!(u.y, g, epsilon = 1e-12);
        assert_relative_eq!(u.x, (1.0 - g * g).sqrt(), epsilon = 1e-12);
        assert_relative_eq!(u.norm(), 1.0, epsilon = 1e-12);
    }

    #[test]
    fn feedback_linearization_inverts_the_point_kinematics() {
        let cfg = ControllerConfig {
            max_speed: 100.0,
            max_yaw_rate: 100.0,
            max_wheel_speed: 1e4,
            ..Default::default()
        };
        for &(x, y, yaw) in &[(1.0, 0.5, 0.3), (2.0, -1.0, -1.0), (1.5, 0.2, 1.2)] {
            let mut f = follower(&[(0.0, 0.0), (20.0, 0.0)], &cfg);
            let c = f.command(x, y, yaw);
            // Velocity of P from (v, ω) must equal the field times the speed.
            let d = cfg.lookahead;
            let xp = c.v * f64::cos(yaw) - d * c.omega * f64::sin(yaw);
            let yp = c.v * f64::sin(yaw) + d * c.omega * f64::cos(yaw);
            let p = Point2::new(x + d * f64::cos(yaw), y + d * f64::sin(yaw));
            let u = f.field_direction(p) * cfg.speed;
            assert_relative_eq!(xp, u.x, epsilon = 1e-12);
            assert_relative_eq!(yp, u.y, epsilon = 1e-12);
            // Skid-steer conversion.
            assert_relative_eq!(
                c.right - c.left,
                c.omega * cfg.skid_factor * 0.44 / 0.15,
                epsilon = 1e-12
            );
            assert_relative_eq!(0.5 * (c.right + c.left), c.v / 0.15, epsilon = 1e-12);
        }
    }

    #[test]
    fn saturation_keeps_the_curvature_and_respects_every_limit() {
        let cfg = ControllerConfig::default();
        let f = follower(&[(0.0, 0.0), (20.0, 0.0)], &cfg);
        for &(v, w) in &[
            (2.0, 0.1),
            (0.1, 5.0),
            (-3.0, 2.0),
            (0.5, 1.2),
            (0.2, 0.0),
            (0.0, 0.3),
        ] {
            let c = f.limit(v, w);
            assert!(c.v.abs() <= cfg.max_speed + 1e-12);
            assert!(c.omega.abs() <= cfg.max_yaw_rate + 1e-12);
            assert!(
                c.left.abs() <= cfg.max_wheel_speed + 1e-12
                    && c.right.abs() <= cfg.max_wheel_speed + 1e-12
            );
            // Same curvature (same ratio), same signs.
            assert_relative_eq!(c.v * w, c.omega * v, epsilon = 1e-12);
            assert!(c.v * v >= 0.0 && c.omega * w >= 0.0);
        }
        // Inside the limits nothing changes.
        let c = f.limit(0.3, 0.5);
        assert_eq!((c.v, c.omega), (0.3, 0.5));
    }

    #[test]
    fn speed_falls_near_the_goal_but_not_below_the_minimum() {
        let cfg = ControllerConfig::default();
        let mut f = follower(&[(0.0, 0.0), (10.0, 0.0)], &cfg);
        // Drive along so that the progress follows.
        let at = |f: &mut PathFollower, x_to: f64| {
            let mut c = Command::default();
            let mut x = 0.0;
            while x <= x_to + 1e-9 {
                c = f.command(x, 0.0, 0.0);
                x += 0.05;
            }
            c
        };
        let far = at(&mut f, 2.0);
        assert_relative_eq!(far.v, cfg.speed, epsilon = 1e-12);
        let mut f = follower(&[(0.0, 0.0), (10.0, 0.0)], &cfg);
        let near = at(&mut f, 9.5);
        assert_relative_eq!(near.v, cfg.speed * 0.5, epsilon = 1e-9);
        let last = f.command(9.99, 0.0, 0.0);
        assert_relative_eq!(last.v, cfg.min_speed, epsilon = 1e-12);
        assert!(f.goal_reached(9.8, 0.05) && !f.goal_reached(9.7, 0.0));
        // A path that ends where it starts is not finished at its start.
        let mut loop_ = follower(&[(0.0, 0.0), (5.0, 0.0), (5.0, 5.0), (0.0, 0.0)], &cfg);
        loop_.command(0.0, 0.0, 0.0);
        assert!(loop_.progress() < 1e-12 && !loop_.goal_reached(0.0, 0.0));
    }

    /// A robot that stands at the corner of an L-shaped path, heading along the first leg:
    /// the heading error is about 45° and nothing moves.
    fn standing_at_a_corner(cfg: &ControllerConfig) -> PathFollower {
        follower(&[(0.0, 0.0), (5.0, 0.0), (5.0, 5.0)], cfg)
    }

    #[test]
    fn a_stall_at_a_large_heading_error_turns_the_robot_on_the_spot() {
        let cfg = ControllerConfig::default();
        let mut f = standing_at_a_corner(&cfg);
        let dt = 0.01;
        let (x, y) = (4.9, 0.0);
        let mut plain = standing_at_a_corner(&cfg);
        let mut first_spin = None;
        for i in 0..300 {
            let t = i as f64 * dt;
            let c = f.command_at(t, x, y, 0.0);
            let p = plain.command(x, y, 0.0);
            assert!(
                f.heading_error() > 20f64.to_radians(),
                "{}",
                f.heading_error()
            );
            if t < cfg.stall_time - 1e-9 {
                // Until the stall has lasted stall_time: the plain follower's command, bit for bit.
                assert_eq!(c, p, "t = {t}");
                assert!(!f.recovering() && f.recoveries() == 0);
            } else {
                // Then a turn on the spot towards the path (counter-clockwise), both sides at
                // the same speed in opposite directions.
                first_spin.get_or_insert(t);
                assert_eq!(c.v, 0.0);
                assert_relative_eq!(c.omega, cfg.recovery_yaw_rate, epsilon = 1e-12);
                assert_relative_eq!(c.left, -c.right, epsilon = 1e-12);
                assert!(c.right > 0.0);
                assert!(f.recovering() && f.recoveries() == 1);
            }
        }
        assert_relative_eq!(first_spin.unwrap(), cfg.stall_time, epsilon = 1e-9);
        // The robot turns as commanded (on the spot): once it faces the field's direction the
        // recovery ends and the follower drives again, with the plain follower's command.
        let (mut t, mut yaw) = (3.0, 0.0);
        loop {
            let c = f.command_at(t, x, y, yaw);
            let p = plain.command(x, y, yaw);
            if !f.recovering() {
                assert_eq!(c, p);
                break;
            }
            yaw += c.omega * dt;
            t += dt;
            assert!(
                t < 6.0,
                "still recovering at a heading error of {}",
                f.heading_error()
            );
        }
        assert!(f.heading_error().abs() <= cfg.recovery_exit_deg.to_radians());
        assert!(yaw > 30f64.to_radians(), "{yaw}");
        assert_eq!(f.recoveries(), 1);
        // A clockwise heading error spins the other way.
        let mut f = follower(&[(0.0, 0.0), (5.0, 0.0), (5.0, -5.0)], &cfg);
        let c = (0..200)
            .map(|i| f.command_at(i as f64 * dt, x, y, 0.0))
            .last()
            .unwrap();
        assert!(f.recovering() && c.omega < 0.0 && c.left > 0.0, "{c:?}");
    }

    #[test]
    fn no_recovery_without_a_stall_at_a_large_heading_error() {
        let cfg = ControllerConfig::default();
        let dt = 0.01;
        // Standing still but facing along the path (a climb too steep): no recovery.
        let mut f = follower(&[(0.0, 0.0), (10.0, 0.0)], &cfg);
        for i in 0..1000 {
            f.command_at(i as f64 * dt, 2.0, 0.0, 0.0);
        }
        assert!(f.heading_error().abs() < 1e-12 && f.recoveries() == 0);
        // At the corner but turning (the heading changes by more than stall_yaw_deg a second).
        let mut f = standing_at_a_corner(&cfg);
        for i in 0..300 {
            let yaw = (i as f64 * dt * 10.0f64).to_radians();
            f.command_at(i as f64 * dt, 4.9, 0.0, yaw);
        }
        assert_eq!(f.recoveries(), 0);
        // At the corner, progressing slowly (more than stall_distance a second).
        let mut f = standing_at_a_corner(&cfg);
        for i in 0..300 {
            f.command_at(i as f64 * dt, 4.0 + 0.06 * i as f64 * dt, 0.0, 0.0);
        }
        assert_eq!(f.recoveries(), 0);
        // With stall_time 0 the recovery is off.
        let off = ControllerConfig {
            stall_time: 0.0,
            ..cfg.clone()
        };
        let (mut f, mut plain) = (standing_at_a_corner(&off), standing_at_a_corner(&off));
        for i in 0..1000 {
            let c = f.command_at(i as f64 * dt, 4.9, 0.0, 0.0);
            assert_eq!(c, plain.command(4.9, 0.0, 0.0));
        }
        assert_eq!(f.recoveries(), 0);
    }

    #[test]
    fn invalid_settings_are_rejected_with_their_name() {
        let p = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0)];
        let bad = ControllerConfig {
            lookahead: 0.0,
            ..Default::default()
        };
        match PathFollower::new(&p, &bad, 0.44, 0.15) {
            Err(SimError::InvalidParameter { name, .. }) => {
                assert_eq!(name, "controller.lookahead")
            }
            other => panic!("{other:?}"),
        }
        let bad = ControllerConfig {
            skid_factor: 0.5,
            ..Default::default()
        };
        assert!(PathFollower::new(&p, &bad, 0.44, 0.15).is_err());
        assert!(PathFollower::new(&p, &ControllerConfig::default(), f64::NAN, 0.15).is_err());
        // The stall recovery's settings, each with its name and value.
        let cases: [(ControllerConfig, &str, &str); 7] = [
            (
                ControllerConfig {
                    stall_time: -1.0,
                    ..Default::default()
                },
                "controller.stall_time",
                "-1",
            ),
            (
                ControllerConfig {
                    stall_distance: 0.0,
                    ..Default::default()
                },
                "controller.stall_distance",
                "0",
            ),
            (
                ControllerConfig {
                    stall_yaw_deg: f64::NAN,
                    ..Default::default()
                },
                "controller.stall_yaw_deg",
                "NaN",
            ),
            (
                ControllerConfig {
                    stall_heading_deg: 180.0,
                    ..Default::default()
                },
                "controller.stall_heading_deg",
                "180",
            ),
            (
                ControllerConfig {
                    recovery_exit_deg: 25.0,
                    ..Default::default()
                },
                "controller.recovery_exit_deg",
                "25",
            ),
            (
                ControllerConfig {
                    recovery_yaw_rate: 0.0,
                    ..Default::default()
                },
                "controller.recovery_yaw_rate",
                "0",
            ),
            (
                ControllerConfig {
                    recovery_yaw_rate: 2.0,
                    ..Default::default()
                },
                "controller.recovery_yaw_rate",
                "2",
            ),
        ];
        for (bad, field, value) in cases {
            let e = PathFollower::new(&p, &bad, 0.44, 0.15).unwrap_err();
            let text = e.to_string();
            assert!(
                matches!(&e, SimError::InvalidParameter { name, .. } if *name == field)
                    && text.contains(&format!("{field} = {value}")),
                "{text}"
            );
        }
        let off = ControllerConfig {
            stall_time: 0.0,
            ..Default::default()
        };
        assert!(PathFollower::new(&p, &off, 0.44, 0.15).is_ok());
    }
}
