//! What a simulation returns.

use nalgebra::Point3;

use crate::SimModel;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Outcome {
    /// The axle centre came within the goal tolerance of the path's last point.
    GoalReached,
    /// The chassis' roll or pitch exceeded the tip limit.
    TippedOver,
    /// For the stuck time, the progress along the path did not grow by the stuck distance and
    /// the heading did not turn by the stuck angle (wheels spinning on a slope too steep, the
    /// chassis caught on an obstacle, or the goal passed farther than the goal tolerance).
    Stuck,
    /// The time limit was reached while still making progress.
    Timeout,
    /// The axle centre left the area where the terrain is known (outside the bounds or over an
    /// unknown cell).
    LeftTerrain,
}

impl Outcome {
    /// A snake-case name: `"goal_reached"`, `"tipped_over"`, `"stuck"`, `"timeout"` or
    /// `"left_terrain"`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Outcome::GoalReached => "goal_reached",
            Outcome::TippedOver => "tipped_over",
            Outcome::Stuck => "stuck",
            Outcome::Timeout => "timeout",
            Outcome::LeftTerrain => "left_terrain",
        }
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One recorded instant of a run.
///
/// Angles are radians. Roll, pitch and yaw are the chassis' Z-Y-X (Tait–Bryan) angles:
/// `R = Rz(yaw) · Ry(pitch) · Rx(roll)`, the ROS convention (x forward, y left, z up), so a
/// positive pitch is nose *down* and driving uphill gives a negative pitch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample {
    /// Time since the start of driving, seconds.
    pub t: f64,
    /// Chassis centre x, metres.
    pub x: f64,
    /// Chassis centre y, metres.
    pub y: f64,
    /// Chassis centre z, metres.
    pub z: f64,
    /// Terrain height h(x, y) under the chassis centre (from the heightfield), metres; `NaN`
    /// where unknown.
    pub ground_z: f64,
    /// Roll, radians.
    pub roll: f64,
    /// Pitch, radians (positive = nose down).
    pub pitch: f64,
    /// Yaw, radians, in (−π, π].
    pub yaw: f64,
    /// Commanded forward speed, m/s.
    pub cmd_v: f64,
    /// Commanded yaw rate, rad/s.
    pub cmd_omega: f64,
    /// Commanded left wheel speed, rad/s.
    pub cmd_left: f64,
    /// Commanded right wheel speed, rad/s.
    pub cmd_right: f64,
    /// Actual forward speed (chassis velocity along its x axis), m/s.
    pub v: f64,
    /// Actual yaw rate (chassis angular velocity about the world's z), rad/s.
    pub omega: f64,
    /// Planar distance from the chassis centre to the path, metres.
    pub cross_track: f64,
}

impl TrajectorySample {
    /// Names of the values of [`TrajectorySample::to_array`], in order.
    pub const COLUMNS: [&'static str; 15] = [
        "t",
        "x",
        "y",
        "z",
        "ground_z",
        "roll",
        "pitch",
        "yaw",
        "cmd_v",
        "cmd_omega",
        "cmd_left",
        "cmd_right",
        "v",
        "omega",
        "cross_track",
    ];

    /// The values in the order of [`TrajectorySample::COLUMNS`].
    pub fn to_array(&self) -> [f64; 15] {
        [
            self.t,
            self.x,
            self.y,
            self.z,
            self.ground_z,
            self.roll,
            self.pitch,
            self.yaw,
            self.cmd_v,
            self.cmd_omega,
            self.cmd_left,
            self.cmd_right,
            self.v,
            self.omega,
            self.cross_track,
        ]
    }
}

/// Statistics of the planar distance from the chassis centre to the path, over every step of
/// the drive, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CrossTrackStats {
    /// Largest.
    pub max: f64,
    /// Mean.
    pub mean: f64,
    /// Root mean square.
    pub rms: f64,
}

/// The result of driving a path.
#[derive(Debug, Clone, PartialEq)]
pub struct SimResult {
    /// How the run ended.
    pub outcome: Outcome,
    /// The model simulated.
    pub model: SimModel,
    /// Recorded samples, the first at the start of driving and the last at the end.
    pub trajectory: Vec<TrajectorySample>,
    /// Cross-track error statistics.
    pub cross_track: CrossTrackStats,
    /// Largest tilt of the chassis (angle between its z axis and the vertical), degrees.
    pub max_tilt_deg: f64,
    /// Largest |roll|, degrees.
    pub max_roll_deg: f64,
    /// Largest |pitch|, degrees.
    pub max_pitch_deg: f64,
    /// Driving time, seconds.
    pub duration: f64,
    /// Steps simulated while driving (the settling steps excluded).
    pub steps: usize,
    /// Planar length of the path, metres.
    pub path_length: f64,
    /// Arc length of the path covered at the end (progress of the closest point), metres.
    pub progress: f64,
    /// Planar distance from the final chassis centre to the goal, metres.
    pub final_goal_distance: f64,
    /// Planar length driven by the chassis centre (over every step), metres.
    pub distance_driven: f64,
    /// Wall-clock seconds the run took (settling included).
    pub wall_seconds: f64,
    /// How many times the path follower turned on the spot to recover from a stall (see
    /// [`PathFollower`](crate::PathFollower)); 0 for a run driven exactly as without the
    /// recovery.
    pub recoveries: usize,
}

impl SimResult {
    /// The driven path as points on the terrain, `(x, y, h(x, y))`, one per recorded sample,
    /// skipping samples within 1 mm of the previous point (the robot standing still) and
    /// samples over unknown terrain. Give it to the same evaluator as a planned path.
    pub fn driven_path(&self) -> Vec<Point3<f64>> {
        let mut out: Vec<Point3<f64>> = Vec::with_capacity(self.trajectory.len());
        for s in &self.trajectory {
            if !s.ground_z.is_finite() {
                continue;
            }
            let p = Point3::new(s.x, s.y, s.ground_z);
            if out.last().is_none_or(|q| (p.xy() - q.xy()).norm() > 1e-3) {
                out.push(p);
            }
        }
        out
    }

    /// The driven path resampled every `spacing` metres of planar arc length (the recorded
    /// chassis positions joined by straight lines, heights interpolated from the samples'
    /// terrain heights), from the first sample to the last. Samples over unknown terrain are
    /// skipped.
    ///
    /// Sums over segments (the total height variation and inclination of the planners'
    /// evaluator) depend on the number of segments: to compare a driven path with a planned
    /// one, resample it at the evaluator's step and evaluate both with that step.
    ///
    /// `spacing` must be finite and positive; otherwise (or with fewer than two usable
    /// samples) the points of [`SimResult::driven_path`] are returned.
    pub fn driven_path_resampled(&self, spacing: f64) -> Vec<Point3<f64>> {
        let pts = self.driven_path();
        if !(spacing.is_finite() && spacing > 0.0) || pts.len() < 2 {
            return pts;
        }
        // Slightly under the spacing, so that no chord exceeds it after rounding.
        let step = spacing * (1.0 - 1e-9);
        let mut out = vec![pts[0]];
        let mut carried = 0.0; // arc length since the last output point
        for w in pts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let len = (b.xy() - a.xy()).norm();
            let mut at = step - carried; // distance along this piece of the next output point
            while at <= len {
                out.push(a + (b - a) * (at / len));
                at += step;
            }
            carried = len - (at - step);
        }
        let last = pts[pts.len() - 1];
        if out
            .last()
            .is_some_and(|q| (q.xy() - last.xy()).norm() > 1e-6)
        {
            out.push(last);
        }
        out
    }

    /// The trajectory as a row-major `(samples, 15)` array of
    /// [`TrajectorySample::COLUMNS`].
    pub fn trajectory_array(&self) -> Vec<f64> {
        self.trajectory.iter().flat_map(|s| s.to_array()).collect()
    }

    /// Simulated seconds per wall-clock second.
    pub fn real_time_factor(&self) -> f64 {
        if self.wall_seconds > 0.0 {
            self.duration / self.wall_seconds
        } else {
            f64::INFINITY
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    fn result_with(points: &[(f64, f64)]) -> SimResult {
        let trajectory = points
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| TrajectorySample {
                t: i as f64,
                x,
                y,
                z: 0.2,
                ground_z: 0.5 * x,
                roll: 0.0,
                pitch: 0.0,
                yaw: 0.0,
                cmd_v: 0.0,
                cmd_omega: 0.0,
                cmd_left: 0.0,
                cmd_right: 0.0,
                v: 0.0,
                omega: 0.0,
                cross_track: 0.0,
            })
            .collect();
        SimResult {
            outcome: Outcome::GoalReached,
            model: SimModel::Kinematic,
            trajectory,
            cross_track: CrossTrackStats::default(),
            max_tilt_deg: 0.0,
            max_roll_deg: 0.0,
            max_pitch_deg: 0.0,
            duration: 0.0,
            steps: 0,
            path_length: 0.0,
            progress: 0.0,
            final_goal_distance: 0.0,
            distance_driven: 0.0,
            wall_seconds: 0.0,
            recoveries: 0,
        }
    }

    #[test]
    fn driven_path_skips_standstill_and_resampling_is_uniform() {
        let r = result_with(&[
            (0.0, 0.0),
            (0.0, 0.0),
            (0.3, 0.0),
            (0.3, 0.4),
            (0.3, 0.4),
            (1.0, 0.4),
        ]);
        let d = r.driven_path();
        assert_eq!(d.len(), 4);
        assert_eq!(d[1], Point3::new(0.3, 0.0, 0.15));
        let s = r.driven_path_resampled(0.1);
        // 0.3 + 0.4 + 0.7 = 1.4 m: 14 steps of 0.1 m, plus the start.
        assert_eq!(s.len(), 15, "{s:?}");
        for w in s.windows(2) {
            let chord = (w[1].xy() - w[0].xy()).norm();
            assert!(chord <= 0.1 && chord > 0.07, "{chord}");
        }
        assert!((s[14].xy() - Point2::new(1.0, 0.4)).norm() < 1e-6);
        // Heights follow the samples' ground heights (0.5 x here).
        assert!(s.iter().all(|p| (p.z - 0.5 * p.x).abs() < 1e-12));
        assert_eq!(r.driven_path_resampled(0.0), d);
    }
}
