//! A robot's pose on a heightfield: where its wheels rest, how its chassis tilts, how much room
//! is left under its belly.

use std::borrow::Cow;

use nalgebra::Point2;

use super::Robot;
use super::plane::{Facets, Plane, resting_plane};
use crate::{Heightfield, TerrainError};

/// The robot has six wheels: left front, left middle, left rear, right front, right middle,
/// right rear.
pub const WHEEL_COUNT: usize = 6;

/// Pairs of neighbouring wheels along a side (front–middle, middle–rear).
pub(super) const NEIGHBOURS: [(usize, usize); 4] = [(0, 1), (1, 2), (3, 4), (4, 5)];

/// Along-track offsets of the contact-patch samples, as fractions of the wheel radius.
pub(crate) const PATCH_ALONG: [f64; 7] = [-0.9, -0.6, -0.3, 0.0, 0.3, 0.6, 0.9];
/// Belly samples: a grid of this many points along and across the chassis' bottom.
pub(crate) const BELLY_ALONG: usize = 7;
pub(crate) const BELLY_ACROSS: usize = 5;
/// The contact patches' samples (all wheels), then the belly's: every height a pose reads.
pub(super) const PATCH_SAMPLES: usize = WHEEL_COUNT * PATCH_ALONG.len();
pub(super) const BELLY: usize = BELLY_ALONG * BELLY_ACROSS;
pub(super) const SAMPLES: usize = PATCH_SAMPLES + BELLY;

/// The robot placed on the terrain at `(x, y)` heading `yaw`.
///
/// The model (rigid chassis, no suspension, static):
///
/// * **The ground** the pose rests on is the bilinear interpolant of the grid's node heights,
///   whatever the field's own interpolation: a surface through the nodes that never rises
///   above a cell's highest node nor sinks below its lowest. The bicubic patches between nodes
///   overshoot them on rough ground (a ridge or a hollow of centimetres that no node shows),
///   which a 0.3 m wheel and a 0.55 m belly over a 0.3 m grid do not meet; judged against the
///   physics simulation (which drives on a surface linear between the nodes) the poses on the
///   bilinear surface separate driven drives from failed ones better (see the repository's
///   `docs/traversability.md`, "The ground under the pose"). On a bilinear field it is the
///   field's own surface.
/// * **Wheel support.** A wheel of radius `r` at horizontal position `p` rests on the highest
///   point of the terrain under it, as a vertical disc would: its centre is at
///   `max h(q) + √(r² − s²)` over points `q` under its centre line, `s` being `q`'s offset
///   from `p` along the heading (7 samples over ±0.9 r). So a wheel in front of a kerb is
///   lifted by it as a real wheel is. The support height is the centre's height minus `r`.
/// * **Chassis plane.** The rigid chassis rests on the wheel centres: its plane is the lowest
///   plane that no wheel centre lies above, i.e. the facet of the wheel centres' upper convex
///   hull above the chassis' centre (three wheels carry it; the others hang at or below
///   it). On a plane every wheel touches and the chassis is parallel to the terrain.
/// * **Roll and pitch** are the chassis plane's Euler angles (yaw, then pitch, then roll):
///   `pitch = atan(b)`, positive nose up, and `roll = atan(c / √(1 + b²))`, positive when the
///   left side is higher, for the plane `z = a + b u + c v` in the heading's frame (u
///   forward, v to the left).
/// * **Step** is the largest difference, between neighbouring wheels of a side, of how far
///   they hang below the chassis plane: zero wherever the terrain under the wheels is planar,
///   whatever its slope; half a kerb's height when the front wheels stand on it.
/// * **Roughness** is the RMS of the six wheels' gaps below the chassis plane, metres.
/// * **Clearance** is the smallest distance, perpendicular to the chassis, between the
///   chassis' bottom and the terrain under it (a 7 × 5 grid over the chassis' bottom):
///   `ground_clearance` on any plane, less over a ridge, negative where the terrain would
///   cut into the belly.
///
/// Every sample must have a height: unknown terrain anywhere under the footprint makes
/// [`Robot::pose`] fail.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotPose {
    /// Centre x, metres.
    pub x: f64,
    /// Centre y, metres.
    pub y: f64,
    /// Heading, radians.
    pub yaw: f64,
    /// Ground height under the centre as the chassis sees it: the chassis plane, lowered by
    /// the wheel radius, at the centre, metres.
    pub height: f64,
    /// Support height of each wheel (its centre's height minus its radius), metres.
    pub wheel_support: [f64; WHEEL_COUNT],
    /// Roll, degrees, positive when the left side is higher.
    pub roll_deg: f64,
    /// Pitch, degrees, positive nose up.
    pub pitch_deg: f64,
    /// Largest step between neighbouring wheels, metres (≥ 0).
    pub step: f64,
    /// Belly clearance, metres.
    pub clearance: f64,
    /// RMS of the wheels' gaps below the chassis plane, metres (≥ 0).
    pub roughness: f64,
}

/// The wheels placed and the chassis plane of a pose, and its belly's samples.
pub(super) struct Placed {
    centres: [[f64; 3]; WHEEL_COUNT],
    plane: Plane,
    tilt_cos: f64,
    belly: Belly,
}

/// The belly's samples: their heights, or the pose's centre split by
/// [`Heightfield::centre_split`] when every sample of the pose lands in a known cell inside
/// the grid ([`Heightfield::offsets_inside`]): the belly's samples are then located from the
/// pose's frame when needed, and only their cells are read when the cells' height bounds
/// decide.
// On the stack of one pose computation; boxing the larger variant would allocate per pose.
#[allow(clippy::large_enum_variant)]
pub(super) enum Belly {
    Heights([f64; BELLY]),
    Inside { base: [i64; 2], r: [f64; 2] },
}

/// A robot with what every pose of it needs worked out once: the lift of each contact-patch
/// sample (a disc of radius r over a point at `s` along it rests `√(r² − s²)` above it), the
/// triangles of wheels that can carry the chassis ([`Facets`]), the belly samples' places in
/// the chassis' frame. Its poses and decisions are bit for bit the [`Robot`]'s (which prepares
/// one per call); planners prepare it once per query. It reads as the robot it was made of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedRobot {
    robot: Robot,
    pub(super) lifts: [f64; PATCH_ALONG.len()],
    pub(super) facets: Facets,
    pub(super) belly_uv: [(f64, f64); BELLY],
}

impl std::ops::Deref for PreparedRobot {
    type Target = Robot;

    fn deref(&self) -> &Robot {
        &self.robot
    }
}

/// The lifts of the contact-patch samples for wheels of radius `r`.
fn patch_lifts(r: f64) -> [f64; PATCH_ALONG.len()] {
    PATCH_ALONG.map(|fa| {
        let ds = fa * r;
        (r * r - ds * ds).sqrt()
    })
}

impl Placed {
    /// Each wheel's centre on its patch's samples (the first `PATCH_SAMPLES` of `heights`, as
    /// a disc of radius r resting on the highest), and the chassis plane resting on them. (The
    /// tests' entry: the poses place their wheels by `new_wheels`, the grid's rows their own way.)
    #[cfg(test)]
    pub(super) fn new(model: &PreparedRobot, heights: &[f64; SAMPLES], belly: Belly) -> Placed {
        let mut wheels = [0.0; PATCH_SAMPLES];
        wheels.copy_from_slice(&heights[..PATCH_SAMPLES]);
        Placed::new_wheels(model, &wheels, belly)
    }

    /// [`Placed::new`] from the contact patches' samples alone.
    #[inline(always)]
    fn new_wheels(model: &PreparedRobot, heights: &[f64; PATCH_SAMPLES], belly: Belly) -> Placed {
        Placed::new_with(
            &model.robot,
            &model.lifts,
            heights,
            belly,
            |_, z: &[f64; WHEEL_COUNT]| model.facets.resting_plane(z),
        )
    }

    /// [`Placed::new`] by the definitions alone: the lifts computed for the pose, the chassis
    /// plane by [`resting_plane`] from the six centres (the tests' reference).
    fn new_reference(robot: &Robot, heights: &[f64; SAMPLES], belly: Belly) -> Placed {
        let lifts = patch_lifts(robot.wheel_radius);
        let mut wheels = [0.0; PATCH_SAMPLES];
        wheels.copy_from_slice(&heights[..PATCH_SAMPLES]);
        Placed::new_with(robot, &lifts, &wheels, belly, |centres, _| {
            resting_plane(centres)
        })
    }

    #[inline(always)]
    fn new_with(
        robot: &Robot,
        lifts: &[f64; PATCH_ALONG.len()],
        heights: &[f64; PATCH_SAMPLES],
        belly: Belly,
        plane_of: impl FnOnce(&[[f64; 3]; WHEEL_COUNT], &[f64; WHEEL_COUNT]) -> Plane,
    ) -> Placed {
        let mut centres = [[0.0; 3]; WHEEL_COUNT];
        let mut z = [0.0; WHEEL_COUNT];
        for (i, [u, v]) in robot.wheel_xy().into_iter().enumerate() {
            let mut top = f64::NEG_INFINITY;
            for (k, lift) in lifts.iter().enumerate() {
                top = top.max(heights[i * PATCH_ALONG.len() + k] + lift);
            }
            centres[i] = [u, v, top];
            z[i] = top;
        }
        let plane = plane_of(&centres, &z);
        let tilt_cos = 1.0 / (1.0 + plane.b * plane.b + plane.c * plane.c).sqrt();
        Placed {
            centres,
            plane,
            tilt_cos,
            belly,
        }
    }

    /// The pose, with `clearance` for its clearance.
    #[inline(always)]
    pub(super) fn pose(
        &self,
        robot: &Robot,
        p: Point2<f64>,
        yaw: f64,
        clearance: f64,
    ) -> RobotPose {
        let (plane, centres, r) = (self.plane, &self.centres, robot.wheel_radius);
        let gaps: [f64; WHEEL_COUNT] =
            std::array::from_fn(|i| plane.at(centres[i][0], centres[i][1]) - centres[i][2]);
        let step = NEIGHBOURS
            .iter()
            .map(|&(i, j)| (gaps[i] - gaps[j]).abs())
            .fold(0.0, f64::max);
        let roughness = (gaps.iter().map(|g| g * g).sum::<f64>() / WHEEL_COUNT as f64).sqrt();
        RobotPose {
            x: p.x,
            y: p.y,
            yaw,
            height: plane.a - r,
            wheel_support: std::array::from_fn(|i| centres[i][2] - r),
            roll_deg: (plane.c / (1.0 + plane.b * plane.b).sqrt())
                .atan()
                .to_degrees(),
            pitch_deg: plane.b.atan().to_degrees(),
            step,
            clearance,
            roughness,
        }
    }

    /// The belly's clearance; with `enough`, a lower bound of it instead where that bound is
    /// at least `enough` (the cells' height bounds alone show it).
    ///
    /// The chassis' bottom lies (ground_clearance − r) from the wheel-centre plane along its
    /// normal; a belly sample's clearance is `(bottom − h) · tilt_cos`, `bottom` the bottom's
    /// height above the sample, and the clearance the least of them. With `h` replaced by an
    /// upper bound of it the same rounded operations give at most that bit for bit (each is
    /// monotone), so a lower bound.
    #[inline(always)]
    pub(super) fn clearance(
        &self,
        robot: &Robot,
        belly_uv: &[(f64, f64); BELLY],
        field: &Heightfield,
        enough: Option<f64>,
    ) -> f64 {
        self.clearance_in(robot, belly_uv, field, None, enough)
    }

    /// [`Placed::clearance`], the belly's samples located from `frame` (the pose's) when they
    /// were not evaluated ([`Belly::Inside`]; NaN, which keeps no limit, without the frame).
    #[inline(always)]
    pub(super) fn clearance_in(
        &self,
        robot: &Robot,
        belly_uv: &[(f64, f64); BELLY],
        field: &Heightfield,
        frame: Option<&PoseFrame>,
        enough: Option<f64>,
    ) -> f64 {
        let (plane, tilt_cos) = (self.plane, self.tilt_cos);
        let bottom_offset = (robot.ground_clearance - robot.wheel_radius) / tilt_cos;
        let bottom = |k: usize| {
            let (u, v) = belly_uv[k];
            plane.at(u, v) + bottom_offset
        };
        let mut clearance = f64::INFINITY;
        match &self.belly {
            Belly::Heights(heights) => {
                for (k, h) in heights.iter().enumerate() {
                    clearance = clearance.min((bottom(k) - h) * tilt_cos);
                }
            }
            &Belly::Inside { base, r } => {
                let Some(frame) = frame else {
                    return f64::NAN;
                };
                let steps = &frame.steps[PATCH_SAMPLES..];
                if let Some(enough) = enough {
                    let mut least = f64::INFINITY;
                    for (k, &d) in steps.iter().enumerate() {
                        let c = Heightfield::locate_offset_inside(base, r, d);
                        let h = field.cell_height_bound(c.ix, c.iy);
                        least = least.min((bottom(k) - h) * tilt_cos);
                    }
                    if least >= enough {
                        return least;
                    }
                }
                for (k, &d) in steps.iter().enumerate() {
                    let c = Heightfield::locate_offset_inside(base, r, d);
                    clearance =
                        clearance.min((bottom(k) - field.node_bilinear_located(c)) * tilt_cos);
                }
            }
        }
        clearance
    }
}

impl RobotPose {
    /// The pose heading the other way on the same footprint: yaw + π, roll and pitch of
    /// opposite sign, the rest the same.
    pub fn reversed(&self) -> RobotPose {
        RobotPose {
            yaw: self.yaw + std::f64::consts::PI,
            roll_deg: -self.roll_deg,
            pitch_deg: -self.pitch_deg,
            ..*self
        }
    }
}

impl Robot {
    /// The robot at `p` heading `yaw` (radians) on `field` (see [`RobotPose`] for the model).
    ///
    /// Errors: invalid robot fields or a non-finite pose ([`TerrainError::InvalidParameter`]),
    /// a footprint point outside the terrain ([`TerrainError::OutOfBounds`]) or on a cell of
    /// unknown height ([`TerrainError::UnknownCell`]).
    pub fn pose(
        &self,
        field: &Heightfield,
        p: Point2<f64>,
        yaw: f64,
    ) -> Result<RobotPose, TerrainError> {
        self.validate()?;
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(TerrainError::invalid(
                "position",
                format!("({}, {})", p.x, p.y),
                "a finite point",
            ));
        }
        if !yaw.is_finite() {
            return Err(TerrainError::invalid(
                "yaw",
                yaw,
                "a finite angle in radians",
            ));
        }
        self.pose_unchecked(field, p, yaw)
    }

    /// [`Robot::pose`] without validating the robot or the pose (the planners' hot path: both
    /// are checked once per query). For many poses, [`Robot::prepare`] the robot once.
    pub fn pose_unchecked(
        &self,
        field: &Heightfield,
        p: Point2<f64>,
        yaw: f64,
    ) -> Result<RobotPose, TerrainError> {
        self.prepare().pose_unchecked(field, p, yaw)
    }

    /// See [`PreparedRobot::pose_keeps_limits`] (which this prepares the robot for, each call:
    /// for many poses, [`Robot::prepare`] it once).
    pub fn pose_keeps_limits(
        &self,
        field: &Heightfield,
        p: Point2<f64>,
        yaw: f64,
    ) -> Result<[bool; 2], TerrainError> {
        self.prepare().pose_keeps_limits(field, p, yaw)
    }

    /// The robot with what each of its poses needs worked out once (see [`PreparedRobot`]);
    /// not validated.
    pub fn prepare(&self) -> PreparedRobot {
        let uv = self.wheel_xy();
        PreparedRobot {
            robot: *self,
            lifts: patch_lifts(self.wheel_radius),
            facets: Facets::new(uv),
            belly_uv: std::array::from_fn(|k| self.belly_uv(k)),
        }
    }
}

impl PreparedRobot {
    /// The robot it was prepared from.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// [`Robot::pose_unchecked`], bit for bit.
    pub fn pose_unchecked(
        &self,
        field: &Heightfield,
        p: Point2<f64>,
        yaw: f64,
    ) -> Result<RobotPose, TerrainError> {
        self.pose_unchecked_in(field, p, &self.pose_frame(field, yaw))
    }

    /// [`Robot::pose_unchecked`] at the heading of `frame` (built by [`Robot::pose_frame`] for
    /// this robot; a frame built for another grid resolution is rebuilt).
    pub fn pose_unchecked_in(
        &self,
        field: &Heightfield,
        p: Point2<f64>,
        frame: &PoseFrame,
    ) -> Result<RobotPose, TerrainError> {
        let frame = self.frame_on(field, frame);
        let frame: &PoseFrame = &frame;
        let yaw = frame.yaw;
        let Some(placed) = self.place(field, p, frame) else {
            return self.pose_every_sample(field, p, frame);
        };
        let clearance = placed.clearance_in(self, &self.belly_uv, field, Some(frame), None);
        Ok(placed.pose(self, p, yaw, clearance))
    }

    /// Whether the robot's pose at `p` heading `yaw` keeps its limits, and whether the pose
    /// heading the other way (`yaw + π`: the same footprint, roll and pitch of opposite sign)
    /// does: `[forward, backward]`, exactly `robot.violation(&pose).is_none()` for the pose
    /// [`Robot::pose_unchecked`] gives and for that pose reversed; its error where the
    /// footprint lacks terrain.
    ///
    /// Cheaper than the pose: the belly's 35 heights are not evaluated when neither pose can
    /// keep the other limits, nor when the cells' height bounds
    /// ([`Heightfield::cell_height_bound`]) alone leave the belly at least `min_clearance`
    /// above the terrain everywhere (a lower bound of the clearance that keeps the limit
    /// proves the exact one does).
    pub fn pose_keeps_limits(
        &self,
        field: &Heightfield,
        p: Point2<f64>,
        yaw: f64,
    ) -> Result<[bool; 2], TerrainError> {
        self.pose_keeps_limits_in(field, p, &self.pose_frame(field, yaw))
    }

    /// [`Robot::pose_keeps_limits`] at the heading of `frame` (built by [`Robot::pose_frame`]
    /// for this robot; a frame built for another grid resolution is rebuilt): the poses of a
    /// segment share one heading, so one frame serves them all.
    pub fn pose_keeps_limits_in(
        &self,
        field: &Heightfield,
        p: Point2<f64>,
        frame: &PoseFrame,
    ) -> Result<[bool; 2], TerrainError> {
        let frame = self.frame_on(field, frame);
        let frame: &PoseFrame = &frame;
        let Some(placed) = self.place(field, p, frame) else {
            let pose = self.pose_every_sample(field, p, frame)?;
            return Ok([
                self.violation(&pose).is_none(),
                self.violation(&pose.reversed()).is_none(),
            ]);
        };
        Ok(self.placed_keeps_limits_in(field, &placed, p, Some(frame), frame.yaw))
    }

    /// The decision of [`Robot::pose_keeps_limits`] on the placed wheels (belly heights or
    /// their cells). (The tests' entry: the poses decide by `placed_keeps_limits_in`, the
    /// grid's rows by `row_keeps_limits`.)
    #[cfg(test)]
    pub(super) fn placed_keeps_limits(
        &self,
        field: &Heightfield,
        placed: &Placed,
        p: Point2<f64>,
        yaw: f64,
    ) -> [bool; 2] {
        self.placed_keeps_limits_in(field, placed, p, None, yaw)
    }

    /// [`PreparedRobot::placed_keeps_limits`] with the pose's frame (for a belly not
    /// evaluated, [`Belly::Inside`]).
    #[inline(always)]
    fn placed_keeps_limits_in(
        &self,
        field: &Heightfield,
        placed: &Placed,
        p: Point2<f64>,
        frame: Option<&PoseFrame>,
        yaw: f64,
    ) -> [bool; 2] {
        // The other limits first, with no clearance limit in the way.
        let pose = placed.pose(self, p, yaw, f64::INFINITY);
        let keeps = [
            self.violation(&pose).is_none(),
            self.violation(&pose.reversed()).is_none(),
        ];
        if keeps == [false, false] {
            return keeps;
        }
        let clearance =
            placed.clearance_in(self, &self.belly_uv, field, frame, Some(self.min_clearance));
        let pose = RobotPose { clearance, ..pose };
        [
            keeps[0] && self.violation(&pose).is_none(),
            keeps[1] && self.violation(&pose.reversed()).is_none(),
        ]
    }

    /// The wheels placed on the terrain and the chassis plane, the belly's samples evaluated
    /// or, where every sample lands in a known cell inside the grid, left to be located from
    /// `frame` when needed ([`Belly::Inside`]); `None` when a sample has no height. `frame`
    /// fits `field`.
    ///
    /// Where the whole footprint is inside and known (one check of the range of its cells), the
    /// samples are located with no per-sample check: the cells and fractions
    /// [`Heightfield::locate_offset`] gives there, by the same operations.
    #[inline(always)]
    fn place(&self, field: &Heightfield, p: Point2<f64>, frame: &PoseFrame) -> Option<Placed> {
        let (base, r) = field.centre_split(p)?;
        let mut heights = [0.0; PATCH_SAMPLES];
        if frame
            .reach
            .is_some_and(|reach| field.offsets_inside(base, r, reach))
        {
            for (d, h) in frame.steps[..PATCH_SAMPLES].iter().zip(&mut heights) {
                *h = field.node_bilinear_located(Heightfield::locate_offset_inside(base, r, *d));
            }
            return Some(Placed::new_wheels(
                self,
                &heights,
                Belly::Inside { base, r },
            ));
        }
        for (d, h) in frame.steps[..PATCH_SAMPLES].iter().zip(&mut heights) {
            *h = field.node_bilinear_located(field.locate_offset(base, r, *d).ok()?);
        }
        let mut belly = [0.0; BELLY];
        for (d, h) in frame.steps[PATCH_SAMPLES..].iter().zip(&mut belly) {
            *h = field.node_bilinear_located(field.locate_offset(base, r, *d).ok()?);
        }
        Some(Placed::new_wheels(self, &heights, Belly::Heights(belly)))
    }
}

impl Robot {
    /// The pose computed the plain way, as it is defined: every one of the 77 samples located
    /// ([`Heightfield::locate_offset`], the samples' convention) and evaluated one at a time,
    /// the error of the first sample without a height. The path where a sample has no height
    /// (for its error), and the tests' reference. `frame` fits `field`.
    #[cold]
    #[inline(never)]
    fn pose_every_sample(
        &self,
        field: &Heightfield,
        p: Point2<f64>,
        frame: &PoseFrame,
    ) -> Result<RobotPose, TerrainError> {
        let mut heights = [0.0; SAMPLES];
        for (k, h) in heights.iter_mut().enumerate() {
            *h = sample_height(field, p, frame, k)?;
        }
        let mut belly = [0.0; BELLY];
        belly.copy_from_slice(&heights[PATCH_SAMPLES..]);
        let placed = Placed::new_reference(self, &heights, Belly::Heights(belly));
        let belly_uv = std::array::from_fn(|k| self.belly_uv(k));
        let clearance = placed.clearance(self, &belly_uv, field, None);
        Ok(placed.pose(self, p, frame.yaw, clearance))
    }

    /// The belly sample `k`'s position in the chassis' frame (u forward, v left).
    #[inline]
    fn belly_uv(&self, k: usize) -> (f64, f64) {
        let (i, j) = (k / BELLY_ACROSS, k % BELLY_ACROSS);
        (
            self.chassis_length * (i as f64 / (BELLY_ALONG - 1) as f64 - 0.5),
            self.chassis_width * (j as f64 / (BELLY_ACROSS - 1) as f64 - 0.5),
        )
    }

    /// `frame` where it was built for `field`'s grid resolution, otherwise the frame of its
    /// heading rebuilt for `field`.
    pub(super) fn frame_on<'a>(
        &self,
        field: &Heightfield,
        frame: &'a PoseFrame,
    ) -> Cow<'a, PoseFrame> {
        if frame.fits(field) {
            Cow::Borrowed(frame)
        } else {
            Cow::Owned(self.pose_frame(field, frame.yaw))
        }
    }

    /// The frame of this robot's poses heading `yaw` on `field`'s grid: every sample's offset
    /// from the pose's centre (see [`PoseFrame`]). The poses of one segment share it.
    pub fn pose_frame(&self, field: &Heightfield, yaw: f64) -> PoseFrame {
        let (s, c) = yaw.sin_cos();
        let res = field.resolution();
        let r = self.wheel_radius;
        let mut frame = PoseFrame {
            yaw,
            resolution: res,
            steps: [[0.0; 2]; SAMPLES],
            reach: None,
        };
        let mut put = |k: usize, u: f64, v: f64| {
            let (x, y) = (u * c - v * s, u * s + v * c);
            frame.steps[k] = [x / res, y / res];
        };
        let wheels = self.wheel_xy();
        // Bounds of the samples' |u| and |v| (up to their rounding: a few ulps): the wheels'
        // patches reach 0.9 r along, the belly half the chassis.
        let mut extent = [0.5 * self.chassis_length, 0.5 * self.chassis_width];
        let mut finite = extent.iter().all(|x| x.is_finite()) && r.is_finite();
        for [u, v] in wheels {
            finite &= u.is_finite() && v.is_finite();
            extent = [
                extent[0].max(u.abs() + 0.9 * r.abs()),
                extent[1].max(v.abs()),
            ];
        }
        for (w, [u, v]) in wheels.iter().enumerate() {
            for (k, fa) in PATCH_ALONG.iter().enumerate() {
                put(w * PATCH_ALONG.len() + k, u + fa * r, *v);
            }
        }
        for k in 0..BELLY {
            let (u, v) = self.belly_uv(k);
            put(PATCH_SAMPLES + k, u, v);
        }
        // |u c − v s| ≤ U |c| + V |s| (and alike for the other axis), U and V those bounds;
        // the margin covers the rounding of the offsets and of the bounds (a few ulps), the
        // absolute term their underflow.
        let pad = |b: f64| b * (1.0 + 1e-12) + 1e-300;
        let (rx, ry) = (
            pad((extent[0] * c.abs() + extent[1] * s.abs()) / res),
            pad((extent[0] * s.abs() + extent[1] * c.abs()) / res),
        );
        if finite && rx.is_finite() && ry.is_finite() {
            frame.reach = Some([[-rx, -ry], [rx, ry]]);
        }
        frame
    }
}

/// The offsets of a robot's pose samples at one heading on one grid (the wheels' contact
/// patches, wheel by wheel, rear to front along each, then the belly's grid), built by
/// [`Robot::pose_frame`].
///
/// Where a pose samples the terrain: with `(s, c) = yaw.sin_cos()`, a sample at `(u, v)` in
/// the chassis' frame (u forward, v left) lies `(u c − v s, u s + v c)` from the centre,
/// `d = (u c − v s, u s + v c) / resolution` grid steps. The centre's grid coordinates,
/// snapped to a grid line within a billionth of a step, are split into an integer part `i`
/// and a remainder `ρ`; the sample's cell is `i + floor(ρ + d)` and its fraction there
/// `ρ + d − floor(ρ + d)` (per axis). So at a node (`ρ = 0`) every sample has the same cell
/// offset and fractions at every node, which the grid planners' batched poses use.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseFrame {
    yaw: f64,
    resolution: f64,
    /// Per sample, its offset from the centre in grid steps.
    pub(super) steps: [[f64; 2]; SAMPLES],
    /// Bounds of the offsets per axis, `[least, largest]` (`None` if an offset is not finite).
    reach: Option<[[f64; 2]; 2]>,
}

impl PoseFrame {
    /// The heading, radians.
    pub fn yaw(&self) -> f64 {
        self.yaw
    }

    /// True when the frame was built for `field`'s grid resolution.
    #[inline]
    pub(super) fn fits(&self, field: &Heightfield) -> bool {
        self.resolution == field.resolution()
    }
}

/// The height of the surface the pose rests on (the nodes' bilinear interpolant) at the
/// pose's sample `k`, or why there is none (the error names the sample's position, to the
/// rounding of its offset times the resolution).
fn sample_height(
    field: &Heightfield,
    p: Point2<f64>,
    frame: &PoseFrame,
    k: usize,
) -> Result<f64, TerrainError> {
    let [dx, dy] = frame.steps[k];
    let q = Point2::new(p.x + dx * frame.resolution, p.y + dy * frame.resolution);
    let located = match field.centre_split(p) {
        Some((base, r)) => field.locate_offset(base, r, frame.steps[k]),
        None => Err(true),
    };
    match located {
        Ok(c) => Ok(field.node_bilinear_located(c)),
        Err(true) => Err(field.out_of_bounds(q)),
        Err(false) => Err(TerrainError::UnknownCell { x: q.x, y: q.y }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ElevationGrid, Interpolation};

    fn field_of(f: impl Fn(f64, f64) -> f64, n: usize, res: f64) -> Heightfield {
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

    use crate::test_rng::unit as rng;

    /// Bit for bit (`{:?}` of the pose or the error) the same as [`Robot::pose_every_sample`].
    fn same_as_every_sample(robot: &Robot, field: &Heightfield, p: Point2<f64>, yaw: f64) -> bool {
        let fast = robot.pose_unchecked(field, p, yaw);
        let plain = robot.pose_every_sample(field, p, &robot.pose_frame(field, yaw));
        let same = match (&fast, &plain) {
            (Ok(a), Ok(b)) => {
                let bits = |q: &RobotPose| {
                    let mut v = vec![q.x, q.y, q.yaw, q.height, q.roll_deg, q.pitch_deg];
                    v.extend([q.step, q.clearance, q.roughness]);
                    v.extend(q.wheel_support);
                    v.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
                };
                bits(a) == bits(b)
            }
            _ => format!("{fast:?}") == format!("{plain:?}"),
        };
        if !same {
            eprintln!("at {p:?} yaw {yaw}: {fast:?} vs {plain:?}");
        }
        same
    }

    /// The fast location: where `offsets_inside` says the footprint's cells are inside the
    /// grid and known, each of the 77 samples has exactly `locate_offset`'s cell and fractions
    /// (bits), and the frame's reach bounds every offset. Random robots, headings and
    /// resolutions; centres at random, on grid lines and nodes, next to the border and next to
    /// unknown cells; origins up to 3 km. Both answers of `offsets_inside` occur, and the fast
    /// path is refused whenever a sample's cell is outside or unknown.
    #[test]
    fn fast_location_is_locate_offset_where_the_footprint_is_inside_and_known() {
        let mut rnd = rng(4242);
        let (mut inside, mut refused) = (0, 0);
        for case in 0..40 {
            let n = 12 + (rnd() * 20.0) as usize;
            let res = [0.02, 0.05, 0.1, 0.25, 0.3][case % 5];
            let origin = if case % 2 == 0 {
                [0.0, 0.0]
            } else {
                [3000.0 * (rnd() - 0.5), 3000.0 * (rnd() - 0.5)]
            };
            let mut h: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
            if case % 3 != 0 {
                for _ in 0..3 {
                    h[(rnd() * (n * n) as f64) as usize] = f64::NAN;
                }
            }
            let grid = ElevationGrid::from_heights(h, n, n, res, origin).unwrap();
            let field = Heightfield::new(grid, Interpolation::Bilinear);
            let mut robot = Robot::default();
            let s = (n as f64 * res / 3.0).min(2.0) * (0.2 + 0.8 * rnd());
            robot.chassis_length *= s;
            robot.chassis_width *= s;
            robot.wheelbase *= s;
            robot.track_width *= s;
            robot.wheel_radius *= s * (0.5 + rnd());
            let robot = robot.prepare();
            let side = n as f64 * res;
            for k in 0..400 {
                let yaw = if k % 4 == 0 {
                    (k / 4 % 8) as f64 * std::f64::consts::FRAC_PI_4
                } else {
                    6.3 * rnd() - 3.15
                };
                let frame = robot.pose_frame(&field, yaw);
                let [lo, hi] = frame.reach.unwrap();
                for d in &frame.steps {
                    assert!(lo[0] <= d[0] && d[0] <= hi[0] && lo[1] <= d[1] && d[1] <= hi[1]);
                }
                let mut q = [rnd() * side, rnd() * side];
                if k % 3 == 0 {
                    // On a grid line, or a node.
                    q[0] = (q[0] / res).round() * res;
                    if k % 2 == 0 {
                        q[1] = (q[1] / res).round() * res;
                    }
                }
                let p = Point2::new(origin[0] + q[0], origin[1] + q[1]);
                let Some((base, r)) = field.centre_split(p) else {
                    continue;
                };
                let located: Vec<_> = frame
                    .steps
                    .iter()
                    .map(|&d| field.locate_offset(base, r, d))
                    .collect();
                if field.offsets_inside(base, r, [lo, hi]) {
                    inside += 1;
                    for (&d, l) in frame.steps.iter().zip(&located) {
                        let fast = Heightfield::locate_offset_inside(base, r, d);
                        let plain = l.expect("a sample inside the grid and known");
                        assert_eq!((fast.ix, fast.iy), (plain.ix, plain.iy));
                        assert_eq!(fast.u.to_bits(), plain.u.to_bits());
                        assert_eq!(fast.v.to_bits(), plain.v.to_bits());
                    }
                } else {
                    refused += 1;
                }
                // A sample outside or on an unknown cell is never taken by the fast path
                // (even when a neighbour within the snapping tolerance would answer).
                let (nx, ny) = (field.grid().nx(), field.grid().ny());
                let all_plain = frame.steps.iter().all(|&d| {
                    let c = Heightfield::locate_offset_inside(base, r, d);
                    c.ix < nx - 1 && c.iy < ny - 1 && field.cell_is_known(c.ix, c.iy)
                });
                if !all_plain {
                    assert!(!field.offsets_inside(base, r, [lo, hi]));
                }
            }
        }
        assert!(
            inside > 2000 && refused > 2000,
            "{inside} inside, {refused} refused"
        );
    }

    /// Skipping the samples that cannot decide (by the cells' height bounds) gives the same
    /// pose, bit for bit, as evaluating all 77: random rough terrains (bicubic and bilinear,
    /// unknown nodes, offsets up to 3 km), random robots, centres anywhere (on grid lines and
    /// nodes too, near and past the border) at random and grid headings; and the decision of
    /// `pose_keeps_limits` is the limits' on that pose, both ways, for random limits. With the
    /// bounds lowered by a millimetre (a deliberate breakage) this test fails.
    #[test]
    fn skipping_samples_gives_the_pose_of_every_sample() {
        let mut rnd = rng(1313);
        let (mut poses, mut errors, mut kept) = (0, 0, [0, 0]);
        for case in 0..60 {
            let n = 30 + (rnd() * 30.0) as usize;
            let res = [0.02, 0.05, 0.1, 0.25][case % 4];
            let offset = if case % 3 == 0 {
                3000.0 * (rnd() - 0.5)
            } else {
                0.0
            };
            let amp = [0.005, 0.03, 0.1, 0.3][(case / 4) % 4];
            let (f1, f2, ph) = (1.0 + 6.0 * rnd(), 1.0 + 6.0 * rnd(), 6.0 * rnd());
            let mut h = Vec::with_capacity(n * n);
            for iy in 0..n {
                for ix in 0..n {
                    let (x, y) = (ix as f64 * res, iy as f64 * res);
                    let z = amp * ((f1 * x + ph).sin() * (f2 * y).cos() + 0.5 * (rnd() - 0.5));
                    h.push(offset + z);
                }
            }
            if case % 5 == 1 {
                for _ in 0..4 {
                    let k = (rnd() * (n * n) as f64) as usize;
                    h[k] = f64::NAN;
                }
            }
            let interpolation = if case % 2 == 0 {
                Interpolation::Bicubic
            } else {
                Interpolation::Bilinear
            };
            let grid = ElevationGrid::from_heights(h, n, n, res, [0.0, 0.0]).unwrap();
            let field = Heightfield::new(grid, interpolation);
            let scale = (n as f64 * res / 3.0).min(2.0);
            let mut robot = Robot::default();
            let s = scale * (0.3 + 0.7 * rnd());
            robot.chassis_length *= s;
            robot.chassis_width *= s;
            robot.wheelbase *= s;
            robot.track_width *= s;
            robot.wheel_radius *= s * (0.5 + rnd());
            robot.ground_clearance = robot.wheel_radius * (0.2 + rnd());
            robot.max_roll_deg = 5.0 + 40.0 * rnd();
            robot.max_pitch_up_deg = 5.0 + 40.0 * rnd();
            robot.max_pitch_down_deg = 5.0 + 40.0 * rnd();
            robot.max_step = amp * 2.0 * rnd();
            robot.min_clearance = robot.ground_clearance * (1.2 * rnd() - 0.1);
            let side = n as f64 * res;
            for k in 0..200 {
                let (mut x, mut y) = (side * (rnd() * 1.2 - 0.1), side * (rnd() * 1.2 - 0.1));
                if k % 4 == 0 {
                    x = (x / res).round() * res;
                }
                if k % 6 == 0 {
                    y = (y / res).round() * res;
                }
                let yaw = if k % 2 == 0 {
                    std::f64::consts::FRAC_PI_4 * (k % 8) as f64
                } else {
                    (rnd() - 0.5) * 8.0
                };
                let p = Point2::new(x, y);
                assert!(same_as_every_sample(&robot, &field, p, yaw), "case {case}");
                // The decision is the limits' on the plain pose, both ways.
                let plain = robot
                    .pose_every_sample(&field, p, &robot.pose_frame(&field, yaw))
                    .map(|q| [q, q.reversed()].map(|q| robot.violation(&q).is_none()));
                let decided = robot.pose_keeps_limits(&field, p, yaw);
                assert_eq!(
                    format!("{decided:?}"),
                    format!("{plain:?}"),
                    "case {case} at {p:?}, yaw {yaw}"
                );
                match plain {
                    Ok(keeps) => {
                        poses += 1;
                        for (n, k) in kept.iter_mut().zip(keeps) {
                            *n += usize::from(k);
                        }
                    }
                    Err(_) => errors += 1,
                }
            }
        }
        // Poses and errors, poses that keep the limits and that break them, were all tried.
        assert!(
            poses > 3000 && errors > 1000,
            "{poses} poses, {errors} errors"
        );
        for k in kept {
            assert!(
                k > poses / 10 && k < poses * 9 / 10,
                "{kept:?} of {poses} kept"
            );
        }
    }

    /// How often the decision needs the belly's heights on Hills (the benchmarks' terrains:
    /// 0.1 m and 0.25 m): the share of poses whose clearance the cells' height bounds alone
    /// prove, at the four grid axes. `cargo test -p roughplan-terrain --lib belly_bound_stats
    /// -- --ignored --nocapture`.
    #[test]
    #[ignore = "statistics for the docs, not a check"]
    fn belly_bound_stats() {
        use crate::{SyntheticKind, synthetic};
        let robot = Robot::default().prepare();
        for (res, side, seed) in [(0.1, 51.1, 1), (0.25, 40.0, 7)] {
            let grid = synthetic(SyntheticKind::Hills, [side, side], res, seed).unwrap();
            let field = Heightfield::new(grid, Interpolation::Bicubic);
            let g = field.grid();
            let (mut poses, mut bounded, mut others_fail) = (0, 0, 0);
            for iy in (0..g.ny()).step_by(3) {
                for ix in (0..g.nx()).step_by(3) {
                    let [x, y] = g.node_position(ix, iy);
                    for a in 0..4 {
                        let yaw = a as f64 * std::f64::consts::FRAC_PI_4;
                        let frame = robot.pose_frame(&field, yaw);
                        let Some(placed) = robot.place(&field, Point2::new(x, y), &frame) else {
                            continue;
                        };
                        poses += 1;
                        let pose = placed.pose(&robot, Point2::new(x, y), yaw, f64::INFINITY);
                        if robot.violation(&pose).is_some()
                            && robot.violation(&pose.reversed()).is_some()
                        {
                            others_fail += 1;
                            continue;
                        }
                        let uv = &robot.belly_uv;
                        let (f, enough) = (Some(&frame), Some(robot.min_clearance));
                        let c = placed.clearance_in(&robot, uv, &field, f, enough);
                        let exact = placed.clearance_in(&robot, uv, &field, f, None);
                        if c != exact {
                            bounded += 1;
                        }
                    }
                }
            }
            eprintln!(
                "Hills at {res} m: {poses} poses, {:.1} % fail the other limits both ways, {:.1} % have the clearance proven by the bounds",
                100.0 * others_fail as f64 / poses as f64,
                100.0 * bounded as f64 / poses as f64
            );
        }
    }

    /// On any plane `z = gx x + gy y`, roll and pitch are the plane's exact Euler angles at the
    /// heading, every wheel touches, and the clearance is the ground clearance.
    #[test]
    fn on_planes_roll_and_pitch_are_exact() {
        let robot = Robot::default();
        let mut rnd = rng(7);
        for _ in 0..40 {
            let (gx, gy) = (rnd() - 0.5, rnd() - 0.5);
            let field = field_of(|x, y| gx * x + gy * y, 41, 0.1);
            let yaw = (rnd() - 0.5) * 6.0;
            let pose = robot.pose(&field, Point2::new(2.0, 2.0), yaw).unwrap();
            let (s, c) = yaw.sin_cos();
            let b = gx * c + gy * s;
            let cc = -gx * s + gy * c;
            let pitch = b.atan().to_degrees();
            let roll = (cc / (1.0 + b * b).sqrt()).atan().to_degrees();
            assert!((pose.pitch_deg - pitch).abs() < 1e-6, "{pose:?} {pitch}");
            assert!((pose.roll_deg - roll).abs() < 1e-6, "{pose:?} {roll}");
            assert!(pose.step < 1e-9 && pose.roughness < 1e-9, "{pose:?}");
            // A vertical disc's centre is r √(1 + b²) above the plane (the sampled patch finds it
            // to within 2 mm); the bottom lies r − ground_clearance below the centres' plane.
            let tilt_cos = 1.0 / (1.0 + b * b + cc * cc).sqrt();
            let r = robot.wheel_radius;
            let clearance = r * (1.0 + b * b).sqrt() * tilt_cos - r + robot.ground_clearance;
            assert!(
                (pose.clearance - clearance).abs() < 2e-3,
                "{pose:?} {clearance}"
            );
            // The tilt of the chassis' normal is the terrain's slope.
            let tilt = tilt_cos.acos();
            let slope = (gx * gx + gy * gy).sqrt().atan();
            assert!((tilt - slope).abs() < 1e-9);
        }
        // Flat ground: exactly the ground clearance, the height the terrain's.
        let flat = field_of(|_, _| 1.5, 21, 0.1);
        let pose = robot.pose(&flat, Point2::new(1.0, 1.0), 0.3).unwrap();
        assert!((pose.clearance - 0.08).abs() < 1e-12 && (pose.height - 1.5).abs() < 1e-12);
        assert!(pose.wheel_support.iter().all(|&h| (h - 1.5).abs() < 1e-12));
    }

    /// The resting plane is the minimum over planes of `max_i (z_i − b u_i − c v_i)` at the
    /// origin: checked against a brute-force minimisation of that convex function.
    #[test]
    fn resting_plane_matches_brute_force_minimisation() {
        let robot = Robot::default();
        let mut rnd = rng(11);
        for _ in 0..60 {
            let pts: [[f64; 3]; WHEEL_COUNT] = std::array::from_fn(|i| {
                let [u, v] = robot.wheel_xy()[i];
                [u, v, 0.2 * (rnd() - 0.5)]
            });
            let plane = resting_plane(&pts);
            assert!(pts.iter().all(|p| p[2] <= plane.at(p[0], p[1]) + 1e-12));
            let height = |b: f64, c: f64| {
                pts.iter()
                    .map(|p| p[2] - b * p[0] - c * p[1])
                    .fold(f64::NEG_INFINITY, f64::max)
            };
            let mut best = f64::INFINITY;
            let n = 400;
            for i in 0..=n {
                for j in 0..=n {
                    let b = -1.0 + 2.0 * i as f64 / n as f64;
                    let c = -1.0 + 2.0 * j as f64 / n as f64;
                    best = best.min(height(b, c));
                }
            }
            // Brute force on a 0.005 grid of slopes: within 0.005 x 0.27 m of the optimum.
            assert!(plane.a <= best + 1e-12, "{plane:?} vs {best}");
            assert!(plane.a >= best - 0.003, "{plane:?} vs {best}");
        }
    }

    #[test]
    fn a_bump_under_the_belly_takes_clearance_and_a_kerb_under_the_front_is_a_step() {
        let robot = Robot::default();
        // A narrow 5 cm bump under the centre, out of the wheels' reach.
        let bump = field_of(
            |x, y| 0.05 * (-((x - 2.0).powi(2) + (y - 2.0).powi(2)) / 0.002).exp(),
            81,
            0.05,
        );
        let pose = robot.pose(&bump, Point2::new(2.0, 2.0), 0.0).unwrap();
        assert!((pose.clearance - 0.03).abs() < 1e-3, "{pose:?}");
        assert!(pose.roll_deg.abs() < 1e-6 && pose.pitch_deg.abs() < 1e-6);
        // A kerb of 6 cm (a steep smooth rise at x = 2.2) under the front wheels only.
        let kerb = field_of(|x, _| 0.06 / (1.0 + (-(x - 2.2) / 0.01).exp()), 81, 0.05);
        let pose = robot.pose(&kerb, Point2::new(2.0, 2.0), 0.0).unwrap();
        // Front wheels on the kerb (6 cm: the nodes' bilinear surface does not overshoot it),
        // the others on the ground.
        let w = pose.wheel_support;
        assert!((w[0] - 0.06).abs() < 3e-3 && w[0] == w[3], "{pose:?}");
        assert!(w[1].abs() < 1e-6 && w[2].abs() < 1e-6, "{pose:?}");
        // The chassis rests on the front and rear wheels: pitch atan(front / wheelbase); the
        // middle wheels hang half the front's height.
        let pitch = (w[0] / 0.54).atan().to_degrees();
        assert!((pose.pitch_deg - pitch).abs() < 1e-6, "{pose:?} {pitch}");
        assert!((pose.step - 0.5 * w[0]).abs() < 1e-6, "{pose:?}");
        assert!(pose.roll_deg.abs() < 1e-6);
        // Heading the other way it is the rear wheels' kerb: the same pitch, nose down.
        let back = robot
            .pose(&kerb, Point2::new(2.0, 2.0), std::f64::consts::PI)
            .unwrap();
        assert!((back.pitch_deg + pitch).abs() < 1e-6, "{back:?}");
    }

    #[test]
    fn the_pose_rests_on_the_nodes_bilinear_surface_whatever_the_interpolation() {
        // Rough ground at 0.3 m (node noise of ±10 cm on a tilted wave), bicubic and bilinear
        // over the same nodes: every pose is bit for bit the same, and so is its decision,
        // while the two interpolants differ by centimetres under the footprints.
        let mut r = rng(42);
        let n = 40;
        let res = 0.3;
        let heights: Vec<f64> = (0..n * n)
            .map(|k| {
                let (x, y) = ((k % n) as f64 * res, (k / n) as f64 * res);
                0.15 * x + 0.3 * (0.7 * y).sin() + 0.2 * (r() - 0.5)
            })
            .collect();
        let grid = ElevationGrid::from_heights(heights, n, n, res, [0.0, 0.0]).unwrap();
        let cubic = Heightfield::new(grid.clone(), Interpolation::Bicubic);
        let linear = Heightfield::new(grid, Interpolation::Bilinear);
        let robot = Robot {
            min_clearance: 0.05,
            max_step: 0.1,
            ..Robot::default()
        };
        let mut apart = 0.0f64;
        for _ in 0..500 {
            let p = Point2::new(1.0 + 9.7 * r(), 1.0 + 9.7 * r());
            let yaw = 6.3 * r() - 3.15;
            let a = robot.pose(&cubic, p, yaw).unwrap();
            let b = robot.pose(&linear, p, yaw).unwrap();
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
            assert_eq!(
                robot.pose_keeps_limits(&cubic, p, yaw).unwrap(),
                robot.pose_keeps_limits(&linear, p, yaw).unwrap()
            );
            apart = apart.max((cubic.height(p).unwrap() - linear.height(p).unwrap()).abs());
        }
        assert!(apart > 0.01, "{apart}");
    }

    #[test]
    fn unknown_terrain_under_the_footprint_is_an_error() {
        let robot = Robot::default();
        let mut h = vec![0.0; 41 * 41];
        h[20 * 41 + 23] = f64::NAN;
        let field = Heightfield::new(
            ElevationGrid::from_heights(h, 41, 41, 0.1, [0.0, 0.0]).unwrap(),
            Interpolation::Bicubic,
        );
        // The hole at (2.3, 2.0) is under the front-middle of the footprint.
        assert!(matches!(
            robot.pose(&field, Point2::new(2.0, 2.0), 0.0),
            Err(TerrainError::UnknownCell { .. })
        ));
        assert!(robot.pose(&field, Point2::new(1.0, 1.0), 0.0).is_ok());
        // Near the border the wheels fall off the terrain.
        assert!(matches!(
            robot.pose(&field, Point2::new(0.1, 2.0), 0.0),
            Err(TerrainError::OutOfBounds { .. })
        ));
        assert!(matches!(
            robot.pose(&field, Point2::new(f64::NAN, 2.0), 0.0),
            Err(TerrainError::InvalidParameter {
                name: "position",
                ..
            })
        ));
    }
}
