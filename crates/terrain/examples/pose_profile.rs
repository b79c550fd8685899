//! Times the robot's pose on synthetic Hills: every node of a 256² grid at 0.1 m at four
//! headings, several rounds; prints the median time per pose and a checksum of the poses, then
//! the same for the decision alone (`PreparedRobot::pose_keeps_limits`, both ways) and how many
//! poses keep the limits, and the same decisions for the grid's nodes in blocks of 16 × 16
//! (`PreparedRobot::node_poses_keep_limits`, the grid planners' batched poses: the same
//! checksum).
//!
//!     cargo run --release -p roughplan-terrain --example pose_profile [ROUNDS] [pose|decision|nodes]
//!
//! (The second argument runs only that sweep, e.g. for instruction counts.)

use std::time::Instant;

use nalgebra::Point2;
use roughplan_terrain::{Heightfield, Interpolation, Robot, SyntheticKind, synthetic};

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5);
    let only = std::env::args().nth(2);
    let run = |name: &str| only.as_deref().is_none_or(|o| o == name);
    let grid = synthetic(SyntheticKind::Hills, [25.5, 25.5], 0.1, 1).expect("a valid size");
    let field = Heightfield::new(grid, Interpolation::Bicubic);
    // Prepared once, as the planners do (`Robot::pose_unchecked` prepares it for each call).
    let robot = Robot::default().prepare();
    let g = field.grid();
    // Every node at four headings: `each(p, yaw)` for each, the sum of what it returns.
    let sweep = |each: &dyn Fn(Point2<f64>, f64) -> Option<f64>| {
        let mut times = Vec::new();
        let mut checksum = 0.0f64;
        for _ in 0..rounds {
            let t0 = Instant::now();
            let (mut n, mut sum) = (0usize, 0.0f64);
            for iy in 0..g.ny() {
                for ix in 0..g.nx() {
                    let [x, y] = g.node_position(ix, iy);
                    for a in 0..4 {
                        let yaw = a as f64 * std::f64::consts::FRAC_PI_4;
                        if let Some(v) = each(Point2::new(x, y), yaw) {
                            sum += v;
                            n += 1;
                        }
                    }
                }
            }
            times.push(t0.elapsed().as_secs_f64() / n as f64);
            checksum = sum;
        }
        times.sort_by(f64::total_cmp);
        (1e9 * times[times.len() / 2], 1e9 * times[0], checksum)
    };
    if run("pose") {
        let (median, min, checksum) = sweep(&|p, yaw| {
            let q = robot.pose_unchecked(&field, p, yaw).ok()?;
            Some(q.roll_deg + q.pitch_deg + q.step + q.clearance + q.roughness)
        });
        println!(
            "pose: median {median:.1} ns per pose over {rounds} rounds (min {min:.1}); checksum {checksum:.17e}"
        );
    }
    if run("decision") {
        let (median, min, kept) = sweep(&|p, yaw| {
            let [f, b] = robot.pose_keeps_limits(&field, p, yaw).ok()?;
            Some(f64::from(u8::from(f) + 2 * u8::from(b)))
        });
        println!(
            "decision: median {median:.1} ns per pose over {rounds} rounds (min {min:.1}); checksum {kept}"
        );
    }
    if run("nodes") {
        const B: usize = 16;
        let frames: Vec<_> = (0..4)
            .map(|a| robot.pose_frame(&field, a as f64 * std::f64::consts::FRAC_PI_4))
            .collect();
        let mut times = Vec::new();
        let mut checksum = 0.0f64;
        for _ in 0..rounds {
            let t0 = Instant::now();
            let (mut n, mut sum) = (0usize, 0.0f64);
            let mut out = [None; B * B];
            for by in (0..g.ny()).step_by(B) {
                for bx in (0..g.nx()).step_by(B) {
                    for frame in &frames {
                        out.fill(None);
                        robot.node_poses_keep_limits(&field, frame, [bx, by], [B, B], &mut out);
                        for [f, b] in out.iter().flatten() {
                            sum += f64::from(u8::from(*f) + 2 * u8::from(*b));
                            n += 1;
                        }
                    }
                }
            }
            times.push(t0.elapsed().as_secs_f64() / n as f64);
            checksum = sum;
        }
        times.sort_by(f64::total_cmp);
        let (median, min) = (1e9 * times[times.len() / 2], 1e9 * times[0]);
        println!(
            "nodes: median {median:.1} ns per pose over {rounds} rounds (min {min:.1}); checksum {checksum}"
        );
    }
}
