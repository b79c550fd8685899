//! Certifying regions for a robot: every pose whose centre lies in a tile of the grid keeps
//! the robot's limits, proven from bounds on how far the terrain under the footprint is from a
//! plane, without computing the poses.
//!
//! The argument (the repository's `docs/traversability.md`, "Speed", has it in full): over the
//! tile grown by the footprint's sample radius, let `|h(q) − A(q)| ≤ δ` for an affine `A` of
//! gradient `g` ([`Heightfield::affine_fit`]). In the pose's frame `A = α + b₀u + c₀v` with
//! `b₀² + c₀² = |g|²` at any heading. Each wheel centre is then `A(wheel) + φ + εᵢ` with
//! `|εᵢ| ≤ δ`, where `φ = max_k(b₀ s_k + lift_k)` over the contact-patch samples is the same for
//! every wheel, so the wheel centres lie within `δ` of one plane `A + φ`. The resting plane
//! `P` differs from it by a plane `D` with `D ≥ −δ` at every wheel and `D(0) ≤ δ` (it is a
//! facet over the centre, at most as high there as the facet through the exact hull), so by the
//! wheels' central symmetry `D ≤ 3δ` at the wheels, `|∂D/∂u| ≤ 2δ / (wheelbase / 2)`,
//! `|∂D/∂v| ≤ 2δ / (track / 2)`; every gap below `P` is in `[0, 4δ]`, so step and roughness
//! are at most `4δ`; roll and pitch are at most `atan(|g| + the tilt bound)`; and the belly,
//! `φ + D − e ≥ r − 2δ −` (the extrapolation of `D` beyond the wheels) above the terrain
//! vertically, keeps the clearance computed from it. Every step adds a margin for rounding.

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Mutex};

use nalgebra::Point2;

use super::pose::{BELLY_ACROSS, BELLY_ALONG, PATCH_ALONG};
use super::{Robot, RobotLimit, RobotPose, RobotViolation};
use crate::Heightfield;

/// Worst-case values of a pose's quantities over a set of poses: the largest |roll|, pitch
/// nose up, pitch nose down, step and roughness, and the smallest clearance. Every limit of a
/// [`Robot`] is judged on these ([`Robot::bounds_violation`]), so a limit that holds for the
/// bounds holds for every pose they bound; a single pose is its own bounds
/// ([`PoseBounds::of`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseBounds {
    /// Largest |roll|, degrees.
    pub roll_deg: f64,
    /// Largest pitch nose up, degrees (negative when every pose is nose down).
    pub pitch_up_deg: f64,
    /// Largest pitch nose down, degrees.
    pub pitch_down_deg: f64,
    /// Largest step between neighbouring wheels, metres.
    pub step: f64,
    /// Largest roughness, metres.
    pub roughness: f64,
    /// Smallest belly clearance, metres.
    pub clearance: f64,
}

impl PoseBounds {
    /// The bounds of the single pose `pose`: its own values.
    pub fn of(pose: &RobotPose) -> Self {
        PoseBounds {
            roll_deg: pose.roll_deg.abs(),
            pitch_up_deg: pose.pitch_deg,
            pitch_down_deg: -pose.pitch_deg,
            step: pose.step,
            roughness: pose.roughness,
            clearance: pose.clearance,
        }
    }

    /// True when every bound is a number (a bound that is NaN bounds nothing).
    fn is_finite(&self) -> bool {
        [
            self.roll_deg,
            self.pitch_up_deg,
            self.pitch_down_deg,
            self.step,
            self.roughness,
            self.clearance,
        ]
        .iter()
        .all(|x| x.is_finite())
    }
}

impl Robot {
    /// The first limit (in the order of [`RobotLimit::ALL`]) that the worst case `bounds`
    /// breaks, if any: the one place where the limits are judged, for a single pose
    /// ([`Robot::violation`]) and for the certified regions alike. Each limit is monotone in
    /// its quantity, so bounds that keep it prove every pose they bound keeps it.
    pub fn bounds_violation(&self, bounds: &PoseBounds) -> Option<RobotViolation> {
        let v = |limit, value, bound| {
            Some(RobotViolation {
                limit,
                value,
                bound,
            })
        };
        if bounds.roll_deg > self.max_roll_deg {
            return v(RobotLimit::Roll, bounds.roll_deg, self.max_roll_deg);
        }
        if bounds.pitch_up_deg > self.max_pitch_up_deg {
            return v(
                RobotLimit::PitchUp,
                bounds.pitch_up_deg,
                self.max_pitch_up_deg,
            );
        }
        if bounds.pitch_down_deg > self.max_pitch_down_deg {
            return v(
                RobotLimit::PitchDown,
                bounds.pitch_down_deg,
                self.max_pitch_down_deg,
            );
        }
        if bounds.step > self.max_step {
            return v(RobotLimit::Step, bounds.step, self.max_step);
        }
        if bounds.clearance < self.min_clearance {
            return v(RobotLimit::Clearance, bounds.clearance, self.min_clearance);
        }
        None
    }

    /// The largest distance from the centre of any point the pose samples (contact patches
    /// and belly), at any heading, metres.
    pub(crate) fn sample_radius(&self) -> f64 {
        let r = self.wheel_radius;
        let reach = PATCH_ALONG.iter().fold(0.0f64, |m, f| m.max(f.abs())) * r;
        let wheels = self
            .wheel_xy()
            .iter()
            .fold(0.0f64, |m, [u, v]| m.max((u.abs() + reach).hypot(v.abs())));
        // The belly's samples reach its corners (±length / 2, ±width / 2).
        const { assert!(BELLY_ALONG >= 2 && BELLY_ACROSS >= 2) };
        wheels.max((0.5 * self.chassis_length).hypot(0.5 * self.chassis_width))
    }

    /// Worst-case bounds of every pose, at any heading, whose samples all lie where
    /// `|h − A| ≤ delta` for an affine `A` of gradient norm `gradient`, with `|h| ≤ max_abs_height`
    /// there, and coordinates and the grid's resolution at most `coord_abs`; `None` when no bound follows (a degenerate
    /// wheel layout, or numbers too large to bound the rounding). See the module's argument.
    pub(crate) fn affine_pose_bounds(
        &self,
        gradient: f64,
        delta: f64,
        max_abs_height: f64,
        coord_abs: f64,
    ) -> Option<PoseBounds> {
        let (hx, hy) = (0.5 * self.wheelbase, 0.5 * self.track_width);
        let r = self.wheel_radius;
        // The resting plane's facets are well conditioned only for a sane wheel rectangle.
        if !(hx.min(hy) >= 1e-3 * hx.max(hy) && gradient.is_finite() && delta >= 0.0) {
            return None;
        }
        let reach = self.sample_radius();
        // Wheel-centre heights and frame coordinates are at most `zabs`: the resting plane's
        // tolerance is 1e-9 of that, and a choice among up to 20 facets can move it 20 times.
        let zabs = 1.0 + max_abs_height + delta + 2.0 * r + reach;
        let tol = 1e-9 * zabs;
        // Rounding of positions (a sample moved by the rotation's rounding, or by snapping
        // onto a grid line, by at most a billionth of a cell, which is less than `coord_abs`,
        // moves A by the gradient times the shift), of sums and of the plane's arithmetic.
        let slack = 21.0 * tol + 1e-12 * zabs + gradient * 1e-9 * (reach + coord_abs);
        let d = delta + slack;
        let (bu, bv) = (2.0 * d / hx, 2.0 * d / hy);
        let angle = |t: f64| t.atan().to_degrees() + 1e-9;
        let pitch = angle(gradient + bu);
        let roll = angle(gradient + bv);
        let extra_u = (0.5 * self.chassis_length - hx).max(0.0);
        let extra_v = (0.5 * self.chassis_width - hy).max(0.0);
        // The belly's height above the terrain, vertically, under the resting plane.
        let above = r * (1.0 - 1e-12) - 2.0 * d - bu * extra_u - bv * extra_v;
        let tilt = gradient + bu.hypot(bv);
        let cos_min = (1.0 - 1e-12) / (1.0 + tilt * tilt).sqrt();
        let clearance =
            if above >= 0.0 { above * cos_min } else { above } + self.ground_clearance - r - slack;
        let bounds = PoseBounds {
            roll_deg: roll,
            pitch_up_deg: pitch,
            pitch_down_deg: pitch,
            step: 4.0 * d + tol + slack,
            roughness: 4.0 * d + slack,
            clearance,
        };
        bounds.is_finite().then_some(bounds)
    }
}

/// Nodes per side of a certified tile (pose centres in the closed square of `TILE + 1` nodes).
pub(crate) const CERT_TILE: usize = 2;

const UNBUILT: u8 = 0;
const CERTIFIED: u8 = 1;
const NOT_CERTIFIED: u8 = 2;

/// Which tiles of a field certify a robot: every pose centred in a certified tile, at any
/// heading, keeps the robot's limits and has known terrain under its footprint, so the exact
/// pose need not be computed (a tile not certified says nothing: its poses are computed).
/// Built lazily, a tile at a time, on the first question about it; get it from
/// [`Heightfield::robot_certificate`].
#[derive(Debug)]
pub struct RobotCertificate {
    robot: Robot,
    /// False when certification is switched off: nothing is certified.
    enabled: bool,
    /// The bound `delta` is multiplied by this (1 unless a test breaks it on purpose).
    delta_scale: f64,
    tiles_x: usize,
    tiles_y: usize,
    states: Box<[AtomicU8]>,
}

impl RobotCertificate {
    fn new(field: &Heightfield, robot: Robot, enabled: bool, delta_scale: f64) -> Self {
        let g = field.grid();
        let tiles_x = (g.nx() - 1).div_ceil(CERT_TILE).max(1);
        let tiles_y = (g.ny() - 1).div_ceil(CERT_TILE).max(1);
        let states = if enabled {
            (0..tiles_x * tiles_y)
                .map(|_| AtomicU8::new(UNBUILT))
                .collect()
        } else {
            Box::default()
        };
        RobotCertificate {
            robot,
            enabled,
            delta_scale,
            tiles_x,
            tiles_y,
            states,
        }
    }

    /// The robot certified.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// True when every pose of the robot centred at `p`, at any heading, is proven to keep its
    /// limits with known terrain under its footprint. `field` must be the field the
    /// certificate was obtained from.
    #[inline]
    pub fn certifies(&self, field: &Heightfield, p: Point2<f64>) -> bool {
        if !self.enabled {
            return false;
        }
        let g = field.grid();
        let o = g.origin();
        let r = g.resolution();
        let (fx, fy) = ((p.x - o[0]) / r, (p.y - o[1]) / r);
        // NaN fails the comparisons.
        if !(fx >= 0.0 && fy >= 0.0 && fx <= (g.nx() - 1) as f64 && fy <= (g.ny() - 1) as f64) {
            return false;
        }
        let tx = ((fx / CERT_TILE as f64) as usize).min(self.tiles_x - 1);
        let ty = ((fy / CERT_TILE as f64) as usize).min(self.tiles_y - 1);
        let state = &self.states[ty * self.tiles_x + tx];
        match state.load(Ordering::Relaxed) {
            CERTIFIED => true,
            NOT_CERTIFIED => false,
            _ => {
                let ok = self.certify_tile(field, tx, ty);
                state.store(
                    if ok { CERTIFIED } else { NOT_CERTIFIED },
                    Ordering::Relaxed,
                );
                ok
            }
        }
    }

    /// Whether tile `(tx, ty)` certifies the robot (computed; the same answer every time).
    fn certify_tile(&self, field: &Heightfield, tx: usize, ty: usize) -> bool {
        let g = field.grid();
        let (nx, ny) = (g.nx(), g.ny());
        let r = g.resolution();
        // Pose centres lie in nodes tx·TILE ..= (tx + 1)·TILE (index units); their samples
        // within the sample radius, grown for the rounding of positions.
        let grow = self.robot.sample_radius() / r * (1.0 + 1e-9) + 1e-6;
        let span = |t: usize, n: usize| {
            let lo = (t * CERT_TILE) as f64 - grow;
            let hi = ((t + 1) * CERT_TILE).min(n - 1) as f64 + grow;
            (lo >= 0.0 && hi <= (n - 1) as f64).then(|| (lo.floor() as usize, hi.ceil() as usize))
        };
        let (Some((ix0, ix1)), Some((iy0, iy1))) = (span(tx, nx), span(ty, ny)) else {
            return false;
        };
        // The bounds of step (at least 4 delta) and clearance (at most the ground clearance
        // less 2 delta) cannot keep the limits beyond this `delta`.
        let cap = (0.25 * self.robot.max_step)
            .min(0.5 * (self.robot.ground_clearance - self.robot.min_clearance))
            / self.delta_scale;
        let Some(fit) = field.affine_fit(ix0, iy0, ix1, iy1, cap) else {
            return false;
        };
        let o = g.origin();
        let coord_abs = o[0].abs().max(o[1].abs()) + (nx.max(ny) as f64) * r;
        let gradient = fit.gradient[0].hypot(fit.gradient[1]);
        match self.robot.affine_pose_bounds(
            gradient,
            fit.delta * self.delta_scale,
            fit.max_abs_height,
            coord_abs,
        ) {
            Some(bounds) => self.robot.bounds_violation(&bounds).is_none(),
            None => false,
        }
    }

    /// Tiles built so far and how many of them certify (for reports and tests).
    pub fn tile_counts(&self) -> (usize, usize) {
        self.states.iter().fold((0, 0), |(b, c), s| {
            let s = s.load(Ordering::Relaxed);
            (b + (s != UNBUILT) as usize, c + (s == CERTIFIED) as usize)
        })
    }
}

/// A field's certificates, one per robot asked about (a few at most), and whether they certify.
#[derive(Debug)]
pub(crate) struct CertificateCache {
    certificates: Mutex<Vec<Arc<RobotCertificate>>>,
    /// `None`: certification off; else the factor on `delta` (1 normally).
    mode: Option<f64>,
}

impl Default for CertificateCache {
    fn default() -> Self {
        CertificateCache {
            certificates: Mutex::new(Vec::new()),
            mode: Some(1.0),
        }
    }
}

impl Clone for CertificateCache {
    /// A clone starts without certificates (they are rebuilt on demand, to the same answers).
    fn clone(&self) -> Self {
        CertificateCache {
            certificates: Mutex::new(Vec::new()),
            mode: self.mode,
        }
    }
}

impl Heightfield {
    /// The certificate of `robot` on this field (built lazily by tiles; kept with the field, so
    /// later queries with the same robot reuse its tiles).
    pub fn robot_certificate(&self, robot: &Robot) -> Arc<RobotCertificate> {
        let cache = &self.certificates;
        let mut list = cache
            .certificates
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some(c) = list.iter().find(|c| c.robot == *robot) {
            return Arc::clone(c);
        }
        let c = Arc::new(RobotCertificate::new(
            self,
            *robot,
            cache.mode.is_some(),
            cache.mode.unwrap_or(1.0),
        ));
        list.push(Arc::clone(&c));
        c
    }

    /// For tests: this field with the robot certification switched off (`None`; every pose is
    /// then computed) or with its `delta` scaled by the factor given (1 is the normal,
    /// rigorous certification; less than 1 breaks it on purpose).
    #[doc(hidden)]
    pub fn with_robot_certification(mut self, mode: Option<f64>) -> Self {
        self.certificates = CertificateCache {
            certificates: Mutex::new(Vec::new()),
            mode,
        };
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ElevationGrid, Interpolation, SyntheticKind, synthetic};

    use crate::test_rng::unit as rng;

    /// A random smooth terrain: a tilt plus three long waves, `n` x `n` nodes, some unknown.
    fn smooth_field(
        rnd: &mut impl FnMut() -> f64,
        n: usize,
        res: f64,
        amplitude: f64,
        holes: usize,
        interpolation: Interpolation,
    ) -> Heightfield {
        let (gx, gy) = (0.5 * (rnd() - 0.5), 0.5 * (rnd() - 0.5));
        let waves: Vec<[f64; 4]> = (0..3)
            .map(|_| {
                let k = 0.3 + 1.2 * rnd();
                let th = std::f64::consts::TAU * rnd();
                [
                    k * th.cos(),
                    k * th.sin(),
                    std::f64::consts::TAU * rnd(),
                    amplitude * rnd(),
                ]
            })
            .collect();
        let mut h = Vec::with_capacity(n * n);
        for iy in 0..n {
            for ix in 0..n {
                let (x, y) = (ix as f64 * res, iy as f64 * res);
                let z = gx * x
                    + gy * y
                    + waves
                        .iter()
                        .map(|w| w[3] * (w[0] * x + w[1] * y + w[2]).sin())
                        .sum::<f64>();
                h.push(z);
            }
        }
        for _ in 0..holes {
            let k = (rnd() * (n * n) as f64) as usize;
            h[k.min(n * n - 1)] = f64::NAN;
        }
        Heightfield::new(
            ElevationGrid::from_heights(h, n, n, res, [-1.0, 2.0]).unwrap(),
            interpolation,
        )
    }

    fn random_robot(rnd: &mut impl FnMut() -> f64) -> Robot {
        let d = Robot::default();
        let s = 0.6 + 0.8 * rnd();
        let ground_clearance = d.ground_clearance * (0.6 + 0.8 * rnd());
        Robot {
            chassis_length: d.chassis_length * s * (0.8 + 0.4 * rnd()),
            chassis_width: d.chassis_width * s * (0.8 + 0.4 * rnd()),
            wheel_radius: d.wheel_radius * s * (0.7 + 0.6 * rnd()),
            wheelbase: d.wheelbase * s * (0.8 + 0.4 * rnd()),
            track_width: d.track_width * s * (0.8 + 0.4 * rnd()),
            ground_clearance,
            max_roll_deg: 15.0 + 30.0 * rnd(),
            max_pitch_up_deg: 15.0 + 30.0 * rnd(),
            max_pitch_down_deg: 15.0 + 40.0 * rnd(),
            max_step: 0.01 + 0.1 * rnd(),
            min_clearance: ground_clearance * 0.8 * rnd(),
            ..d
        }
    }

    /// Brute force over tile `(tx, ty)`'s pose centres and many headings: the first pose that
    /// breaks a limit or lacks terrain, if any.
    fn tile_counterexample(
        field: &Heightfield,
        robot: &Robot,
        (tx, ty): (usize, usize),
        rnd: &mut impl FnMut() -> f64,
        centres: usize,
    ) -> Option<(Point2<f64>, f64)> {
        let g = field.grid();
        let (lo_x, hi_x) = (tx * CERT_TILE, ((tx + 1) * CERT_TILE).min(g.nx() - 1));
        let (lo_y, hi_y) = (ty * CERT_TILE, ((ty + 1) * CERT_TILE).min(g.ny() - 1));
        let [x0, y0] = g.node_position(lo_x, lo_y);
        let [x1, y1] = g.node_position(hi_x, hi_y);
        (0..centres).find_map(|i| {
            // The corners first, then random centres.
            let (fx, fy) = match i {
                0 => (0.0, 0.0),
                1 => (1.0, 0.0),
                2 => (0.0, 1.0),
                3 => (1.0, 1.0),
                _ => (rnd(), rnd()),
            };
            let p = Point2::new(x0 + fx * (x1 - x0), y0 + fy * (y1 - y0));
            (0..24).find_map(|k| {
                let yaw = if k < 8 {
                    std::f64::consts::FRAC_PI_4 * k as f64
                } else {
                    std::f64::consts::TAU * rnd()
                };
                match robot.pose(field, p, yaw) {
                    Ok(pose) if robot.violation(&pose).is_none() => None,
                    _ => Some((p, yaw)),
                }
            })
        })
    }

    /// Every tile certified on random smooth terrains (bicubic and bilinear, with and without
    /// unknown nodes) and random robots holds: every pose centred in it, at every heading
    /// tried, keeps the limits over known terrain. Returns the tiles certified and the
    /// counterexamples found.
    fn check_certified_tiles(delta_scale: f64, seeds: u64) -> (usize, usize, usize) {
        let (mut certified, mut refused, mut broken) = (0, 0, 0);
        for seed in 0..seeds {
            let mut rnd = rng(1000 + seed);
            let interpolation = if seed % 2 == 0 {
                Interpolation::Bicubic
            } else {
                Interpolation::Bilinear
            };
            let res = 0.05 + 0.15 * rnd();
            let amplitude = 0.02 + 0.1 * rnd();
            let holes = if seed % 3 == 0 { 0 } else { 3 };
            let field = smooth_field(&mut rnd, 48, res, amplitude, holes, interpolation)
                .with_robot_certification(Some(delta_scale));
            let robot = random_robot(&mut rnd);
            let cert = field.robot_certificate(&robot);
            for ty in 0..cert.tiles_y {
                for tx in 0..cert.tiles_x {
                    let g = field.grid();
                    let [x, y] = g.node_position(
                        (tx * CERT_TILE + 1).min(g.nx() - 1),
                        (ty * CERT_TILE + 1).min(g.ny() - 1),
                    );
                    if !cert.certifies(&field, Point2::new(x, y)) {
                        refused += 1;
                        continue;
                    }
                    certified += 1;
                    if let Some((p, yaw)) =
                        tile_counterexample(&field, &robot, (tx, ty), &mut rnd, 12)
                    {
                        broken += 1;
                        assert!(
                            delta_scale < 1.0,
                            "seed {seed}: tile ({tx}, {ty}) certified, but the pose at {p} heading {yaw} breaks: {:?} ({robot:?})",
                            robot.pose(&field, p, yaw).map(|q| robot.violation(&q))
                        );
                    }
                }
            }
        }
        (certified, refused, broken)
    }

    #[test]
    fn certified_tiles_keep_every_pose_within_the_limits() {
        let (certified, refused, broken) = check_certified_tiles(1.0, 24);
        assert_eq!(broken, 0);
        assert!(certified > 200 && refused > 200, "{certified} {refused}");
    }

    /// The check above catches a certification whose bound is too small: with `delta` scaled
    /// down, certified tiles hold poses that break the limits.
    #[test]
    fn a_broken_certification_is_caught() {
        let (certified, _, broken) = check_certified_tiles(0.05, 24);
        assert!(broken > 0, "{certified} certified, none broken");
    }

    /// The affine fit's `delta` bounds every evaluated height: over random rectangles of
    /// random terrains (holes included), the heights minus the fit's gradient span at most
    /// `2 delta`, and a fit exists exactly when every cell is known.
    #[test]
    fn affine_fit_bounds_every_height() {
        let mut rnd = rng(5);
        let mut tight = 0.0f64;
        for seed in 0..40 {
            let interpolation = if seed % 2 == 0 {
                Interpolation::Bicubic
            } else {
                Interpolation::Bilinear
            };
            let res = 0.1 + rnd();
            let field = smooth_field(&mut rnd, 24, res, 0.5, seed % 3, interpolation);
            let g = field.grid();
            for _ in 0..20 {
                let ix0 = (rnd() * 18.0) as usize;
                let iy0 = (rnd() * 18.0) as usize;
                let ix1 = ix0 + 1 + (rnd() * 5.0) as usize;
                let iy1 = iy0 + 1 + (rnd() * 5.0) as usize;
                let fit = field.affine_fit(ix0, iy0, ix1, iy1, f64::INFINITY);
                assert_eq!(
                    fit.is_some(),
                    field.unknown_cells_in(ix0, iy0, ix1, iy1) == 0
                );
                let Some(fit) = fit else { continue };
                let [x0, y0] = g.node_position(ix0, iy0);
                let [x1, y1] = g.node_position(ix1, iy1);
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for i in 0..=60 {
                    for j in 0..=60 {
                        let p = Point2::new(
                            x0 + (x1 - x0) * i as f64 / 60.0,
                            y0 + (y1 - y0) * j as f64 / 60.0,
                        );
                        let h = field.height(p).unwrap();
                        let w = h - fit.gradient[0] * p.x - fit.gradient[1] * p.y;
                        lo = lo.min(w);
                        hi = hi.max(w);
                        assert!(h.abs() <= fit.max_abs_height);
                    }
                }
                assert!(
                    hi - lo <= 2.0 * fit.delta,
                    "{} > 2 x {}",
                    hi - lo,
                    fit.delta
                );
                tight = tight.max((hi - lo) / (2.0 * fit.delta));
            }
        }
        // Not vacuous: the bound is within a factor of two of the sampled spread somewhere.
        assert!(tight > 0.5, "{tight}");
    }

    /// On a plane every tile away from the border certifies a robot whose limits the plane
    /// keeps, and none when the plane is steeper than its pitch limit.
    #[test]
    fn planes_certify_when_their_slope_is_within_the_limits() {
        let robot = Robot::default();
        for (angle, expect) in [(0.0, true), (15.0, true), (40.0, false)] {
            let grid = synthetic(
                SyntheticKind::Incline { angle_deg: angle },
                [10.0, 10.0],
                0.1,
                0,
            )
            .unwrap();
            let field = Heightfield::new(grid, Interpolation::Bicubic);
            let cert = field.robot_certificate(&robot);
            assert_eq!(
                cert.certifies(&field, Point2::new(5.0, 5.0)),
                expect,
                "{angle}"
            );
            // The footprint does not fit at the border.
            assert!(!cert.certifies(&field, Point2::new(0.1, 5.0)));
        }
    }

    /// Report (`--ignored --nocapture`): certified tiles and counterexamples found as `delta`
    /// is scaled down.
    #[test]
    #[ignore]
    fn breakage_scales() {
        for scale in [1.0, 0.5, 0.25, 0.1, 0.05, 0.0] {
            println!("scale {scale}: {:?}", check_certified_tiles(scale, 24));
        }
    }

    /// Report (`--ignored --nocapture`): on Hills (the benchmarks' terrains), the
    /// fraction of node poses certified, of nodes whose exact poses keep the limits at the four
    /// grid axes, and quantiles of `(delta, gradient)` over the tiles' regions.
    #[test]
    #[ignore]
    fn hills_stats() {
        // The RRT* benchmark's terrain at 0.1 m and 0.25 m, and the Dijkstra benchmark's.
        for (side, res, seed) in [(40.0, 0.1, 7), (40.0, 0.25, 7), (102.3, 0.1, 1)] {
            let grid = synthetic(SyntheticKind::Hills, [side, side], res, seed).unwrap();
            let field = Heightfield::new(grid, Interpolation::Bicubic);
            let robot = Robot::default();
            let cert = field.robot_certificate(&robot);
            let g = field.grid();
            let (mut n, mut c, mut exact_ok) = (0, 0, 0);
            let mut deltas = Vec::new();
            for iy in (0..g.ny()).step_by(1) {
                for ix in (0..g.nx()).step_by(1) {
                    let [x, y] = g.node_position(ix, iy);
                    let p = Point2::new(x, y);
                    n += 1;
                    if cert.certifies(&field, p) {
                        c += 1;
                    }
                    if (ix + iy) % 7 == 0 {
                        let ok = (0..4).all(|a| {
                            robot
                                .pose(&field, p, a as f64 * 0.785)
                                .map(|q| robot.violation(&q).is_none())
                                .unwrap_or(false)
                        });
                        exact_ok += ok as usize;
                    }
                }
            }
            for ty in 0..cert.tiles_y {
                for tx in 0..cert.tiles_x {
                    let grow = robot.sample_radius() / res + 1e-6;
                    let lo = (tx * CERT_TILE) as f64 - grow;
                    let hi = ((tx + 1) * CERT_TILE) as f64 + grow;
                    let loy = (ty * CERT_TILE) as f64 - grow;
                    let hiy = ((ty + 1) * CERT_TILE) as f64 + grow;
                    if lo < 0.0
                        || loy < 0.0
                        || hi > (g.nx() - 1) as f64
                        || hiy > (g.ny() - 1) as f64
                    {
                        continue;
                    }
                    if let Some(f) = field.affine_fit(
                        lo.floor() as usize,
                        loy.floor() as usize,
                        hi.ceil() as usize,
                        hiy.ceil() as usize,
                        f64::INFINITY,
                    ) {
                        deltas.push((f.delta, f.gradient[0].hypot(f.gradient[1])));
                    }
                }
            }
            deltas.sort_by(|a, b| a.0.total_cmp(&b.0));
            let q = |f: f64| deltas[((deltas.len() - 1) as f64 * f) as usize];
            println!(
                "{side} m, seed {seed}, res {res}: nodes {n}, certified {:.3}, exact all-4-axes ok {:.3}; tiles {:?}; delta q10 {:?} q50 {:?} q90 {:?}",
                c as f64 / n as f64,
                exact_ok as f64 / (n as f64 / 7.0),
                cert.tile_counts(),
                q(0.1),
                q(0.5),
                q(0.9)
            );
        }
    }
}
