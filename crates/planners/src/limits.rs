//! Hard limits: what the robot cannot traverse at any cost.
//!
//! Three kinds: cells of unknown height, slopes steeper than the robot can drive, and no-go
//! polygons. The polygon geometry (point in polygon, segment against polygon edges) is
//! parry2d's.

use nalgebra::Point2;
use parry2d_f64::math::Vector2;
use parry2d_f64::utils::{point_in_poly2d, segments_intersection2d};
use roughplan_terrain::{
    Heightfield, PoseFrame, PreparedRobot, Robot, RobotViolation, SlopeLimit, TerrainError,
};

use crate::PlanError;

/// Hard traversability limits.
///
/// A point is traversable when the heightfield has a height there (unknown cells are never
/// traversable), its slope (analytic normal against the vertical) does not exceed
/// `max_slope_deg`, and it lies in no no-go zone (a zone is closed: its border is inside).
///
/// A segment is traversable when
/// * it lies entirely in the known area: checked exactly, cell by cell, so a segment that
///   clips the corner of an unknown cell is rejected;
/// * the slope is within the limit at every point of it: certified, not sampled (the
///   heightfield's [`Heightfield::slope_violation`]: per-cell gradient bounds, and Bernstein
///   subdivision of the squared gradient along the segment where a bound exceeds the limit);
/// * it touches no no-go zone: its ends are outside every zone and it crosses no zone's
///   border, so a segment that cuts a zone's corner is rejected even when no sample falls
///   inside;
/// * with a `robot`, the robot driving it heads along it and every pose it takes breaks none
///   of the robot's limits ([`Robot::violation`]), with known terrain under its whole
///   footprint: poses are checked at both ends and at most [`Robot::pose_spacing`] (a quarter
///   of the footprint's length) apart, at the segment's heading ([`Limits::robot_poses`]).
///
/// The planners call [`Limits::prepare`] once per query, which validates the limits and
/// converts the polygons; [`PreparedLimits`] answers the same questions without converting
/// them again.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Limits {
    /// Maximum slope angle the robot can drive, degrees (0 to 90); `None` for no limit.
    pub max_slope_deg: Option<f64>,
    /// Polygons (lists of at least 3 vertices, either orientation, implicitly closed) the
    /// robot must not enter.
    pub no_go: Vec<Vec<Point2<f64>>>,
    /// The robot whose limits (roll, pitch, step, clearance over its footprint) every pose
    /// along a segment must keep; `None` to plan for a point.
    pub robot: Option<Robot>,
}

impl Limits {
    /// No limits but the known area.
    pub fn none() -> Self {
        Self::default()
    }

    /// Validated limits.
    pub fn new(
        max_slope_deg: Option<f64>,
        no_go: Vec<Vec<Point2<f64>>>,
    ) -> Result<Self, PlanError> {
        let limits = Limits {
            max_slope_deg,
            no_go,
            robot: None,
        };
        limits.validate()?;
        Ok(limits)
    }

    /// These limits with the robot's limits as well (validated).
    pub fn with_robot(self, robot: Robot) -> Result<Self, PlanError> {
        let limits = Limits {
            robot: Some(robot),
            ..self
        };
        limits.validate()?;
        Ok(limits)
    }

    /// Where the robot stands while driving `a → b`: at both ends and at most
    /// [`Robot::pose_spacing`] apart in between, `(point, heading)` with the heading of the
    /// segment (0 for a segment of length 0).
    pub fn robot_poses(
        robot: &Robot,
        a: Point2<f64>,
        b: Point2<f64>,
    ) -> impl Iterator<Item = (Point2<f64>, f64)> {
        let d = b - a;
        let len = d.norm();
        let yaw = if len > 0.0 { d.y.atan2(d.x) } else { 0.0 };
        let n = if len > 0.0 {
            (len / robot.pose_spacing()).ceil().max(1.0) as usize
        } else {
            0
        };
        (0..=n).map(move |i| {
            let p = if i == n {
                b
            } else {
                a + d * (i as f64 / n as f64)
            };
            (p, yaw)
        })
    }

    /// Checks the slope limit (finite, 0 to 90 degrees), the polygons (at least 3 vertices,
    /// all finite) and the robot ([`Robot::validate`]).
    pub fn validate(&self) -> Result<(), PlanError> {
        if let Some(robot) = &self.robot {
            robot.validate().map_err(|e| match e {
                TerrainError::InvalidParameter {
                    name,
                    value,
                    expected,
                } => PlanError::invalid(name, value, expected),
                other => PlanError::invalid("robot", other, "a valid robot"),
            })?;
        }
        if let Some(max) = self.max_slope_deg
            && !(max.is_finite() && (0.0..=90.0).contains(&max))
        {
            return Err(PlanError::invalid(
                "max_slope_deg",
                max,
                "an angle in degrees from 0 to 90, or None for no limit",
            ));
        }
        for (i, zone) in self.no_go.iter().enumerate() {
            if zone.len() < 3 {
                return Err(PlanError::invalid(
                    "no_go",
                    format!("zone {i} with {} vertices", zone.len()),
                    "polygons of at least 3 vertices",
                ));
            }
            if let Some((j, v)) = zone
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.x.is_finite() && v.y.is_finite()))
            {
                return Err(PlanError::invalid(
                    "no_go",
                    format!("zone {i}, vertex {j} = ({}, {})", v.x, v.y),
                    "finite vertex coordinates",
                ));
            }
        }
        Ok(())
    }

    /// Validates the limits and prepares them for many queries.
    pub fn prepare(&self) -> Result<PreparedLimits, PlanError> {
        self.validate()?;
        Ok(self.prepare_unchecked())
    }

    fn prepare_unchecked(&self) -> PreparedLimits {
        PreparedLimits {
            slope: self.max_slope_deg.map(SlopeLimit::new),
            zones: self.no_go.iter().map(|z| Zone::new(z)).collect(),
            robot: self.robot.map(|r| Box::new(r.prepare())),
        }
    }

    /// True when there is no slope limit, no no-go zone and no robot.
    pub fn is_unlimited(&self) -> bool {
        self.max_slope_deg.is_none() && self.no_go.is_empty() && self.robot.is_none()
    }

    /// True when `p` is traversable. (Preparing limits without no-go zones allocates nothing.)
    pub fn point_allowed(&self, field: &Heightfield, p: Point2<f64>) -> bool {
        self.prepare_unchecked().point_allowed(field, p)
    }

    /// True when the straight segment `a → b` is traversable.
    pub fn segment_allowed(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> bool {
        self.prepare_unchecked().segment_allowed(field, a, b)
    }

    /// Why the straight segment `a → b` is not traversable, or `None` when it is: the same
    /// decision as [`Limits::segment_allowed`], with a witness. Checked in this order: a point
    /// without height (an end, or where the segment leaves the known area), a point where the
    /// slope exceeds the limit (as [`Heightfield::sample`] evaluates it), a no-go zone it
    /// touches. Errors for invalid limits or non-finite ends.
    ///
    /// ```
    /// use nalgebra::Point2;
    /// use roughplan_planners::{Limits, Violation};
    /// use roughplan_terrain::{synthetic, Heightfield, Interpolation, SyntheticKind};
    ///
    /// let grid = synthetic(SyntheticKind::Incline { angle_deg: 20.0 }, [10.0, 10.0], 0.5, 0).unwrap();
    /// let field = Heightfield::new(grid, Interpolation::Bicubic);
    /// let (a, b) = (Point2::new(1.0, 1.0), Point2::new(8.0, 3.0));
    /// assert_eq!(Limits::new(Some(25.0), vec![]).unwrap().check_segment(&field, a, b), Ok(None));
    /// let v = Limits::new(Some(15.0), vec![]).unwrap().check_segment(&field, a, b).unwrap();
    /// assert!(matches!(v, Some(Violation::Slope { slope_deg, .. }) if slope_deg > 15.0));
    /// ```
    pub fn check_segment(
        &self,
        field: &Heightfield,
        a: Point2<f64>,
        b: Point2<f64>,
    ) -> Result<Option<Violation>, PlanError> {
        let prepared = self.prepare()?;
        for (which, p) in [("a", a), ("b", b)] {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(PlanError::invalid(
                    which,
                    format!("({}, {})", p.x, p.y),
                    "a finite point",
                ));
            }
        }
        Ok(prepared.check_segment(field, a, b))
    }

    /// The index of a no-go zone containing `p` (border included), if any.
    pub fn no_go_at(&self, p: Point2<f64>) -> Option<usize> {
        if self.no_go.is_empty() {
            None
        } else {
            self.prepare_unchecked().no_go_at(p)
        }
    }

    /// Checks that a start or goal point can be used, saying why not: invalid limits, outside
    /// the terrain, on an unknown cell, beyond the slope limit or inside a no-go zone.
    pub fn check_endpoint(
        &self,
        field: &Heightfield,
        which: &'static str,
        p: Point2<f64>,
    ) -> Result<(), PlanError> {
        self.validate()?;
        let fail = |reason: String| PlanError::InvalidEndpoint {
            which,
            x: p.x,
            y: p.y,
            reason,
        };
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(fail("is not a finite point".into()));
        }
        let sample = field.try_sample(p).map_err(|e| {
            let b = field.bounds();
            match e {
                TerrainError::UnknownCell { .. } => fail("lies in a cell of unknown height".into()),
                _ => fail(format!(
                    "is outside the terrain bounds x {}..{}, y {}..{}",
                    b.min_x, b.max_x, b.min_y, b.max_y
                )),
            }
        })?;
        if let Some(max) = self.max_slope_deg {
            let deg = sample.slope().to_degrees();
            if deg > max {
                return Err(fail(format!(
                    "lies on a slope of {deg:.2} degrees, beyond the limit of {max} degrees"
                )));
            }
        }
        if let Some(i) = self.no_go_at(p) {
            return Err(fail(format!("lies inside no-go zone {i}")));
        }
        if let Some(robot) = &self.robot {
            check_robot_endpoint(robot, field, p).map_err(fail)?;
        }
        Ok(())
    }
}

/// Headings tried for a start or goal pose.
const ENDPOINT_HEADINGS: usize = 16;

/// The robot must be able to stand at `p` at some heading; else the reason, from the heading
/// whose violation is the smallest (relative to its limit).
fn check_robot_endpoint(robot: &Robot, field: &Heightfield, p: Point2<f64>) -> Result<(), String> {
    let b = field.bounds();
    let length = robot.footprint_length();
    if length > b.width().min(b.height()) {
        return Err(format!(
            "cannot hold the robot: its footprint ({length} m long) is larger than the terrain ({} m x {} m)",
            b.width(),
            b.height()
        ));
    }
    let mut best: Option<(f64, f64, RobotViolation)> = None;
    let mut unknown = None;
    let robot = robot.prepare();
    for k in 0..ENDPOINT_HEADINGS {
        let yaw = std::f64::consts::TAU * k as f64 / ENDPOINT_HEADINGS as f64;
        match robot.pose_unchecked(field, p, yaw) {
            Err(e) => unknown = Some(e),
            Ok(pose) => match robot.violation(&pose) {
                None => return Ok(()),
                Some(v) => {
                    let rel = v.relative_excess();
                    if best.is_none_or(|(r, _, _)| rel < r) {
                        best = Some((rel, yaw, v));
                    }
                }
            },
        }
    }
    Err(match (best, unknown) {
        (Some((_, yaw, v)), _) => format!(
            "breaks the robot's limits at every heading (at the best of {ENDPOINT_HEADINGS}, {:.1} degrees: {v})",
            yaw.to_degrees()
        ),
        (None, Some(e)) => format!(
            "leaves part of the robot's footprint without terrain height at every heading ({e})"
        ),
        (None, None) => "cannot hold the robot".into(),
    })
}

/// Why a segment is not traversable (see [`Limits::check_segment`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Violation {
    /// No height at `(x, y)`: outside the terrain, or on a cell of unknown height.
    NoHeight {
        /// The point's x.
        x: f64,
        /// The point's y.
        y: f64,
    },
    /// The slope at `(x, y)` is `slope_deg`, beyond the limit `max_deg`.
    Slope {
        /// The point's x.
        x: f64,
        /// The point's y.
        y: f64,
        /// The slope there, degrees.
        slope_deg: f64,
        /// The limit, degrees.
        max_deg: f64,
    },
    /// The segment touches no-go zone `zone` (an end inside it, or crossing its border).
    NoGo {
        /// The zone's index in [`Limits::no_go`].
        zone: usize,
    },
    /// The robot centred at `(x, y)`, heading `yaw` (radians, the segment's heading), breaks
    /// one of its limits.
    Robot {
        /// The pose's x.
        x: f64,
        /// The pose's y.
        y: f64,
        /// The pose's heading, radians.
        yaw: f64,
        /// Which limit, the pose's value and the limit's.
        violation: RobotViolation,
    },
    /// The robot centred at `(x, y)`, heading `yaw`, has no terrain height under part of its
    /// footprint: at `(px, py)`.
    RobotNoHeight {
        /// The pose's x.
        x: f64,
        /// The pose's y.
        y: f64,
        /// The pose's heading, radians.
        yaw: f64,
        /// The footprint point's x.
        px: f64,
        /// The footprint point's y.
        py: f64,
    },
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Violation::NoHeight { x, y } => write!(f, "no height at ({x}, {y})"),
            Violation::Slope {
                x,
                y,
                slope_deg,
                max_deg,
            } => write!(
                f,
                "slope of {slope_deg} degrees at ({x}, {y}), beyond the limit of {max_deg} degrees"
            ),
            Violation::NoGo { zone } => write!(f, "enters no-go zone {zone}"),
            Violation::Robot {
                x,
                y,
                yaw,
                violation,
            } => write!(
                f,
                "the robot at ({x}, {y}) heading {:.1} degrees: {violation}",
                yaw.to_degrees()
            ),
            Violation::RobotNoHeight { x, y, yaw, px, py } => write!(
                f,
                "the robot at ({x}, {y}) heading {:.1} degrees has no terrain height under its footprint at ({px}, {py})",
                yaw.to_degrees()
            ),
        }
    }
}

/// The prepared robot's pose at `p` heading as `frame` (the robot's [`Robot::pose_frame`] on
/// `field`: one per segment), as a violation if it breaks a limit or lacks terrain.
#[inline]
pub(crate) fn robot_pose_violation(
    robot: &PreparedRobot,
    field: &Heightfield,
    p: Point2<f64>,
    frame: &PoseFrame,
) -> Option<Violation> {
    let yaw = frame.yaw();
    // The decision alone first (most poses keep the limits); the pose's values only to say
    // how one breaks them.
    if let Ok([true, _]) = robot.pose_keeps_limits_in(field, p, frame) {
        return None;
    }
    match robot.pose_unchecked_in(field, p, frame) {
        Ok(pose) => robot.violation(&pose).map(|violation| Violation::Robot {
            x: p.x,
            y: p.y,
            yaw,
            violation,
        }),
        Err(e) => {
            let (px, py) = match e {
                TerrainError::OutOfBounds { x, y, .. } | TerrainError::UnknownCell { x, y } => {
                    (x, y)
                }
                _ => (p.x, p.y),
            };
            Some(Violation::RobotNoHeight {
                x: p.x,
                y: p.y,
                yaw,
                px,
                py,
            })
        }
    }
}

/// Known height and slope limit at `p` (no zones).
#[inline]
fn point_terrain_allowed(slope: Option<&SlopeLimit>, field: &Heightfield, p: Point2<f64>) -> bool {
    match slope {
        Some(limit) => field.slope_within(p, limit) == Some(true),
        None => field.contains(p),
    }
}

#[inline]
fn v2(p: Point2<f64>) -> Vector2 {
    Vector2::new(p.x, p.y)
}

/// A no-go polygon in parry's vector type, with its bounding box.
#[derive(Debug, Clone)]
struct Zone {
    vertices: Vec<Vector2>,
    min: Vector2,
    max: Vector2,
}

impl Zone {
    fn new(vertices: &[Point2<f64>]) -> Self {
        let vertices: Vec<Vector2> = vertices.iter().map(|&p| v2(p)).collect();
        let min = vertices
            .iter()
            .fold(Vector2::splat(f64::INFINITY), |m, v| m.min(*v));
        let max = vertices
            .iter()
            .fold(Vector2::splat(f64::NEG_INFINITY), |m, v| m.max(*v));
        Zone { vertices, min, max }
    }

    /// Edges `(c, d)` of the closed polygon.
    fn edges(&self) -> impl Iterator<Item = (Vector2, Vector2)> + '_ {
        let n = self.vertices.len();
        (0..n).map(move |i| (self.vertices[i], self.vertices[(i + 1) % n]))
    }

    /// Inside or on the border.
    fn contains(&self, p: Vector2) -> bool {
        if p.x < self.min.x || p.x > self.max.x || p.y < self.min.y || p.y > self.max.y {
            return false;
        }
        if point_in_poly2d(p, &self.vertices) {
            return true;
        }
        // The border belongs to the zone (parry's test leaves it to rounding).
        let tol = 1e-12 * (1.0 + p.x.abs().max(p.y.abs()));
        self.edges().any(|(c, d)| {
            let e = d - c;
            let len2 = e.length_squared();
            let t = if len2 > 0.0 {
                ((p - c).dot(e) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (c + e * t - p).length() <= tol
        })
    }

    /// True when the segment `a → b` meets the zone's border.
    fn crosses_border(&self, a: Vector2, b: Vector2) -> bool {
        let (lo, hi) = (a.min(b), a.max(b));
        if hi.x < self.min.x || lo.x > self.max.x || hi.y < self.min.y || lo.y > self.max.y {
            return false;
        }
        let ab = (b - a).length();
        self.edges().any(|(c, d)| {
            let eps = 1e-12 * ab * (d - c).length();
            segments_intersection2d(a, b, c, d, eps).is_some()
        })
    }
}

/// [`Limits`] validated and prepared for many queries (the no-go polygons converted to
/// parry's types once, with their bounding boxes).
#[derive(Debug, Clone)]
pub struct PreparedLimits {
    slope: Option<SlopeLimit>,
    zones: Vec<Zone>,
    /// Boxed: a robot is 14 numbers, and the prepared limits travel by value.
    robot: Option<Box<PreparedRobot>>,
}

impl PreparedLimits {
    /// The slope limit in degrees.
    pub fn max_slope_deg(&self) -> Option<f64> {
        self.slope.map(|s| s.max_deg())
    }

    /// The prepared slope limit, if any.
    pub fn slope_limit(&self) -> Option<&SlopeLimit> {
        self.slope.as_ref()
    }

    /// True when there is at least one no-go zone.
    pub fn has_no_go(&self) -> bool {
        !self.zones.is_empty()
    }

    /// True when there is no slope limit, no no-go zone and no robot.
    pub fn is_unlimited(&self) -> bool {
        self.slope.is_none() && self.zones.is_empty() && self.robot.is_none()
    }

    /// The robot, if its limits apply, prepared for its poses (it reads as the [`Robot`]).
    pub fn robot(&self) -> Option<&PreparedRobot> {
        self.robot.as_deref()
    }

    /// The first pose along `a → b` (see [`Limits::robot_poses`]) that breaks the robot's
    /// limits or lacks terrain under its footprint; `None` when all keep them or there is no
    /// robot. Poses centred where the field's [`Heightfield::robot_certificate`] certifies the
    /// robot are not computed (they keep the limits: the same answer).
    pub fn robot_violation(
        &self,
        field: &Heightfield,
        a: Point2<f64>,
        b: Point2<f64>,
    ) -> Option<Violation> {
        let robot = self.robot.as_deref()?;
        // Poses centred in a tile that certifies the robot keep its limits: not computed.
        let certificate = field.robot_certificate(robot);
        // Every pose of the segment has its heading: one frame for them all.
        let mut frame = None;
        Limits::robot_poses(robot, a, b).find_map(|(p, yaw)| {
            if certificate.certifies(field, p) {
                None
            } else {
                let frame = frame.get_or_insert_with(|| robot.pose_frame(field, yaw));
                robot_pose_violation(robot, field, p, frame)
            }
        })
    }

    /// The index of a no-go zone containing `p` (border included), if any.
    pub fn no_go_at(&self, p: Point2<f64>) -> Option<usize> {
        let q = v2(p);
        self.zones.iter().position(|z| z.contains(q))
    }

    /// True when `p` is traversable (see [`Limits`]).
    #[inline]
    pub fn point_allowed(&self, field: &Heightfield, p: Point2<f64>) -> bool {
        point_terrain_allowed(self.slope.as_ref(), field, p) && self.no_go_at(p).is_none()
    }

    /// True when the straight segment `a → b` is traversable (see [`Limits`]).
    pub fn segment_allowed(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> bool {
        self.segment_allowed_with(field, a, b, || covered(field, a, b))
    }

    /// [`PreparedLimits::segment_allowed`] with the known-area test `covered()` (the segment
    /// lies in the known area; only asked when the field is not fully known) given by the
    /// caller, who may know a faster way to the same answer.
    #[inline]
    pub(crate) fn segment_allowed_with(
        &self,
        field: &Heightfield,
        a: Point2<f64>,
        b: Point2<f64>,
        covered: impl FnOnce() -> bool,
    ) -> bool {
        self.point_allowed(field, a)
            && self.point_allowed(field, b)
            && (field.is_fully_known() || covered())
            && self.slope_between_allowed(field, a, b)
            && !self.crosses_no_go(a, b)
            && self.robot_violation(field, a, b).is_none()
    }

    /// Why the segment `a → b` is not traversable, or `None` (see [`Limits::check_segment`]).
    pub fn check_segment(
        &self,
        field: &Heightfield,
        a: Point2<f64>,
        b: Point2<f64>,
    ) -> Option<Violation> {
        let no_height = |e: TerrainError| match e {
            TerrainError::OutOfBounds { x, y, .. } | TerrainError::UnknownCell { x, y } => {
                Violation::NoHeight { x, y }
            }
            _ => Violation::NoHeight { x: a.x, y: a.y },
        };
        // Coverage and slope together: a limit of 90 degrees holds wherever there is a height.
        let limit = self.slope.unwrap_or(SlopeLimit::new(90.0));
        match field.slope_violation(a, b, &limit) {
            Err(e) => return Some(no_height(e)),
            Ok(Some(w)) => {
                return Some(Violation::Slope {
                    x: w.point.x,
                    y: w.point.y,
                    slope_deg: w.slope_deg,
                    max_deg: limit.max_deg(),
                });
            }
            Ok(None) => {}
        }
        let (va, vb) = (v2(a), v2(b));
        if let Some(zone) = self
            .zones
            .iter()
            .position(|z| z.contains(va) || z.contains(vb) || z.crosses_border(va, vb))
        {
            return Some(Violation::NoGo { zone });
        }
        self.robot_violation(field, a, b)
    }

    /// True when the segment `a → b` meets the border of a no-go zone.
    #[inline]
    pub(crate) fn crosses_no_go(&self, a: Point2<f64>, b: Point2<f64>) -> bool {
        let (a, b) = (v2(a), v2(b));
        self.zones.iter().any(|z| z.crosses_border(a, b))
    }

    /// True when a no-go zone's bounding box, grown by `margin` on every side, contains `p`.
    pub(crate) fn near_no_go(&self, p: Point2<f64>, margin: f64) -> bool {
        self.zones.iter().any(|z| {
            p.x >= z.min.x - margin
                && p.x <= z.max.x + margin
                && p.y >= z.min.y - margin
                && p.y <= z.max.y + margin
        })
    }

    /// The slope limit at every point of `a → b`, certified (the ends themselves are checked
    /// by the caller; false where part of the segment has no height).
    #[inline]
    pub(crate) fn slope_between_allowed(
        &self,
        field: &Heightfield,
        a: Point2<f64>,
        b: Point2<f64>,
    ) -> bool {
        let Some(limit) = &self.slope else {
            return true;
        };
        matches!(field.slope_violation_between(a, b, limit), Ok(None))
    }
}

/// Parameters `t` in (0, 1), increasing, where `f0 + t (f1 - f0)` crosses an integer.
fn crossings(f0: f64, f1: f64) -> impl Iterator<Item = f64> {
    let d = f1 - f0;
    let (first, last, step): (i64, i64, i64) = if d.abs() < 1e-12 || !d.is_finite() {
        (1, 0, 1)
    } else if d > 0.0 {
        (f0.floor() as i64 + 1, f1.ceil() as i64 - 1, 1)
    } else {
        (f0.ceil() as i64 - 1, f1.floor() as i64 + 1, -1)
    };
    let count = if d.abs() < 1e-12 || !d.is_finite() {
        0
    } else {
        ((last - first) * step + 1).max(0)
    };
    (0..count).map(move |i| ((first + i * step) as f64 - f0) / d)
}

/// True when the whole segment `a → b` lies in the known area of `field` (the union of the
/// closed cells with four known corners). Exact up to rounding: the segment is cut where it
/// crosses grid lines, each piece lies in one closed cell, and the piece's midpoint decides.
pub(crate) fn covered(field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> bool {
    let g = field.grid();
    let o = g.origin();
    let r = g.resolution();
    let (fx0, fx1) = ((a.x - o[0]) / r, (b.x - o[0]) / r);
    let (fy0, fy1) = ((a.y - o[1]) / r, (b.y - o[1]) / r);
    if !(fx0.is_finite() && fx1.is_finite() && fy0.is_finite() && fy1.is_finite()) {
        return false;
    }
    let limit = (g.nx() + g.ny()) as f64 + 2.0;
    if fx0.abs().max(fx1.abs()) > 4.0 * limit || fy0.abs().max(fy1.abs()) > 4.0 * limit {
        return false;
    }
    let mut xs = crossings(fx0, fx1).peekable();
    let mut ys = crossings(fy0, fy1).peekable();
    let mut t0 = 0.0;
    loop {
        let t1 = match (xs.peek().copied(), ys.peek().copied()) {
            (Some(x), Some(y)) if x <= y => xs.next().unwrap_or(1.0),
            (Some(_), Some(_)) => ys.next().unwrap_or(1.0),
            (Some(_), None) => xs.next().unwrap_or(1.0),
            (None, Some(_)) => ys.next().unwrap_or(1.0),
            (None, None) => 1.0,
        };
        if t1 > t0 || t1 >= 1.0 {
            let tm = 0.5 * (t0 + t1.min(1.0));
            if !field.contains(a + (b - a) * tm) {
                return false;
            }
            t0 = t1;
        }
        if t1 >= 1.0 {
            return true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::test_support::field_of;
    use crate::metric::{lerp, pieces};
    use roughplan_terrain::{ElevationGrid, Interpolation};

    fn flat_with_unknown(nx: usize, ny: usize, unknown: &[(usize, usize)]) -> Heightfield {
        let mut h = vec![0.0; nx * ny];
        for &(ix, iy) in unknown {
            h[iy * nx + ix] = f64::NAN;
        }
        Heightfield::new(
            ElevationGrid::from_heights(h, nx, ny, 1.0, [0.0, 0.0]).unwrap(),
            Interpolation::Bicubic,
        )
    }

    /// Brute force: dense samples along the segment.
    fn covered_dense(field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> bool {
        (0..=4000).all(|i| field.contains(a + (b - a) * (i as f64 / 4000.0)))
    }

    #[test]
    fn segment_cutting_a_polygon_corner_is_rejected() {
        let field = field_of(|_, _| 0.0, 11, 1.0, [0.0, 0.0], Interpolation::Bicubic);
        let square = vec![
            Point2::new(4.0, 4.0),
            Point2::new(6.0, 4.0),
            Point2::new(6.0, 6.0),
            Point2::new(4.0, 6.0),
        ];
        let limits = Limits::new(None, vec![square]).unwrap();
        // Clips the corner (6, 6) (the line x + y = 11.96): every half-resolution sample is outside.
        let (a, b) = (Point2::new(4.9, 7.06), Point2::new(7.1, 4.86));
        let n = pieces((b - a).norm(), 0.5);
        assert!((0..=n).all(|i| limits.no_go_at(lerp(a, b, i, n)).is_none()));
        assert!(!limits.segment_allowed(&field, a, b));
        // Passing just outside the corner (x + y = 12.04) is fine.
        assert!(limits.segment_allowed(&field, Point2::new(4.9, 7.14), Point2::new(7.1, 4.94)));
        // Inside, on the border, outside.
        assert_eq!(limits.no_go_at(Point2::new(5.0, 5.0)), Some(0));
        assert_eq!(limits.no_go_at(Point2::new(6.0, 5.0)), Some(0));
        assert_eq!(limits.no_go_at(Point2::new(6.01, 5.0)), None);
        assert!(!limits.point_allowed(&field, Point2::new(4.5, 4.5)));
        // A segment through the whole zone, ends outside.
        assert!(!limits.segment_allowed(&field, Point2::new(3.0, 5.0), Point2::new(7.0, 5.0)));
    }

    #[test]
    fn segment_crossing_a_thin_unknown_strip_is_rejected() {
        // One unknown node makes its four cells unknown: the strip x in (4, 6) at y in (4, 6).
        let field = flat_with_unknown(11, 11, &[(5, 5)]);
        let limits = Limits::none();
        assert!(!limits.segment_allowed(&field, Point2::new(1.0, 5.0), Point2::new(9.0, 5.0)));
        // Clipping the corner (4, 4) of the unknown area (the line x + y = 8.02): no
        // half-resolution sample falls inside.
        let (a, b) = (Point2::new(2.52, 5.5), Point2::new(5.5, 2.52));
        let n = pieces((b - a).norm(), 0.5);
        assert!((0..=n).all(|i| field.contains(lerp(a, b, i, n))));
        assert!(!limits.segment_allowed(&field, a, b));
        assert!(limits.segment_allowed(&field, Point2::new(2.48, 5.5), Point2::new(5.5, 2.48)));
        // Along the border of the unknown area: the neighbouring cell is known.
        assert!(limits.segment_allowed(&field, Point2::new(1.0, 4.0), Point2::new(9.0, 4.0)));
    }

    #[test]
    fn exact_coverage_matches_dense_sampling() {
        let field = flat_with_unknown(9, 8, &[(3, 3), (6, 2), (0, 7), (5, 6), (4, 4)]);
        let mut state = 12345u64;
        let mut rnd = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut disagree = 0;
        for _ in 0..3000 {
            let a = Point2::new(rnd() * 8.0, rnd() * 7.0);
            let b = if rnd() < 0.3 {
                Point2::new(a.x.round(), (a.y + 2.0 * rnd()).min(7.0))
            } else {
                Point2::new(rnd() * 8.0, rnd() * 7.0)
            };
            if covered(&field, a, b) != covered_dense(&field, a, b) {
                // Dense sampling can only miss a sliver; never claim coverage it disproves.
                assert!(!covered(&field, a, b), "{a} -> {b}");
                disagree += 1;
            }
        }
        assert!(disagree < 10, "{disagree}");
    }

    #[test]
    fn slope_limit_rejects_steep_points_and_segments() {
        // Steep ridge around x = 5 (slope up to ~63 degrees), flat elsewhere.
        let field = field_of(
            |x, _| 2.0 * (-(x - 5.0) * (x - 5.0)).exp(),
            41,
            0.25,
            [0.0, 0.0],
            Interpolation::Bicubic,
        );
        let limits = Limits::new(Some(30.0), vec![]).unwrap();
        assert!(limits.point_allowed(&field, Point2::new(1.0, 5.0)));
        assert!(!limits.point_allowed(&field, Point2::new(4.5, 5.0)));
        // Both ends flat, the middle crosses the ridge.
        assert!(!limits.segment_allowed(&field, Point2::new(1.0, 5.0), Point2::new(9.0, 5.0)));
        assert!(limits.segment_allowed(&field, Point2::new(1.0, 1.0), Point2::new(1.0, 9.0)));
        assert!(Limits::none().segment_allowed(
            &field,
            Point2::new(1.0, 5.0),
            Point2::new(9.0, 5.0)
        ));
        let err = limits
            .check_endpoint(&field, "goal", Point2::new(4.5, 5.0))
            .unwrap_err();
        assert!(
            matches!(err, PlanError::InvalidEndpoint { which: "goal", .. }),
            "{err}"
        );
    }

    /// `check_segment` is `segment_allowed` with a witness: the same decision on random
    /// segments (holes, zones, a slope limit), and each witness is what it says.
    #[test]
    fn check_segment_agrees_with_segment_allowed_and_its_witness_holds() {
        let (nx, ny, r) = (15usize, 12usize, 0.4);
        let mut state = 99u64;
        let mut rnd = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let h: Vec<f64> = (0..nx * ny)
            .map(|k| if k % 37 == 5 { f64::NAN } else { 0.5 * rnd() })
            .collect();
        let zone = vec![
            Point2::new(2.0, 2.0),
            Point2::new(3.0, 2.2),
            Point2::new(2.4, 3.1),
        ];
        for interpolation in [Interpolation::Bicubic, Interpolation::Bilinear] {
            let field = Heightfield::new(
                ElevationGrid::from_heights(h.clone(), nx, ny, r, [0.0, 0.0]).unwrap(),
                interpolation,
            );
            let b = field.bounds();
            let mut kinds = [0usize; 4];
            for (k, limits) in [
                Limits::none(),
                Limits::new(Some(30.0), vec![]).unwrap(),
                Limits::new(Some(40.0), vec![zone.clone()]).unwrap(),
            ]
            .iter()
            .enumerate()
            {
                for _ in 0..400 {
                    let p = Point2::new(b.min_x + rnd() * b.width(), b.min_y + rnd() * b.height());
                    let q = p + nalgebra::Vector2::new(rnd() - 0.5, rnd() - 0.5) * 3.0;
                    let v = limits.check_segment(&field, p, q).unwrap();
                    assert_eq!(
                        v.is_none(),
                        limits.segment_allowed(&field, p, q),
                        "{interpolation:?} limits {k}: {p} -> {q}: {v:?}"
                    );
                    match v {
                        None => kinds[0] += 1,
                        Some(Violation::NoHeight { x, y }) => {
                            assert!(field.height(Point2::new(x, y)).is_none());
                            kinds[1] += 1;
                        }
                        Some(Violation::Slope {
                            x,
                            y,
                            slope_deg,
                            max_deg,
                        }) => {
                            let at = field.slope(Point2::new(x, y)).unwrap().to_degrees();
                            assert!(at == slope_deg && slope_deg > max_deg);
                            kinds[2] += 1;
                        }
                        Some(Violation::NoGo { zone }) => {
                            assert_eq!(zone, 0);
                            kinds[3] += 1;
                        }
                        Some(other) => panic!("no robot here, got {other:?}"),
                    }
                }
            }
            assert!(kinds.iter().all(|&n| n > 3), "{interpolation:?}: {kinds:?}");
        }
        let field = flat_with_unknown(5, 5, &[]);
        let bad = Limits {
            max_slope_deg: Some(120.0),
            no_go: vec![],
            robot: None,
        };
        let (a, b) = (Point2::new(1.0, 1.0), Point2::new(2.0, 2.0));
        assert!(matches!(
            bad.check_segment(&field, a, b),
            Err(PlanError::InvalidParameter { .. })
        ));
        assert!(matches!(
            Limits::none().check_segment(&field, Point2::new(f64::NAN, 1.0), b),
            Err(PlanError::InvalidParameter { name: "a", .. })
        ));
        assert_eq!(
            Limits::none()
                .check_segment(&field, a, Point2::new(9.0, 2.0))
                .unwrap(),
            Some(Violation::NoHeight { x: 9.0, y: 2.0 })
        );
    }

    #[test]
    fn invalid_limits_are_rejected_with_the_value() {
        let tri = vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(0.0, 1.0),
        ];
        for bad in [-1.0, 91.0, f64::NAN] {
            assert!(matches!(
                Limits::new(Some(bad), vec![]),
                Err(PlanError::InvalidParameter {
                    name: "max_slope_deg",
                    ..
                })
            ));
        }
        let err = Limits::new(None, vec![tri.clone(), tri[..2].to_vec()]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "invalid no_go = zone 1 with 2 vertices: expected polygons of at least 3 vertices"
        );
        let err = Limits::new(
            None,
            vec![vec![
                Point2::new(0.0, 0.0),
                Point2::new(f64::NAN, 0.0),
                Point2::new(0.0, 1.0),
            ]],
        )
        .unwrap_err();
        assert!(err.to_string().contains("zone 0, vertex 1"), "{err}");
        // check_endpoint validates too.
        let field = field_of(|_, _| 0.0, 5, 1.0, [0.0, 0.0], Interpolation::Bicubic);
        let bad = Limits {
            max_slope_deg: None,
            no_go: vec![tri[..2].to_vec()],
            robot: None,
        };
        assert!(matches!(
            bad.check_endpoint(&field, "start", Point2::new(3.0, 3.0)),
            Err(PlanError::InvalidParameter { .. })
        ));
    }

    #[test]
    fn endpoints_outside_unknown_or_in_a_zone_are_named() {
        let field = flat_with_unknown(6, 6, &[(3, 3)]);
        let zone = vec![
            Point2::new(0.5, 0.5),
            Point2::new(1.5, 0.5),
            Point2::new(1.0, 1.5),
        ];
        let limits = Limits::new(None, vec![zone]).unwrap();
        let reason = |p: Point2<f64>| match limits.check_endpoint(&field, "start", p) {
            Err(PlanError::InvalidEndpoint {
                which: "start",
                reason,
                ..
            }) => reason,
            other => panic!("{other:?}"),
        };
        assert!(reason(Point2::new(-1.0, 2.0)).contains("outside"));
        assert!(reason(Point2::new(3.2, 2.9)).contains("unknown"));
        assert!(reason(Point2::new(1.0, 0.8)).contains("no-go zone 0"));
        assert!(reason(Point2::new(f64::NAN, 0.8)).contains("finite"));
        assert!(
            limits
                .check_endpoint(&field, "start", Point2::new(4.5, 0.5))
                .is_ok()
        );
    }
}
