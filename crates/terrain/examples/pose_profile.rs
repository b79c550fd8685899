//! Times the robot's pose on synthetic Hills: every node of a 256² grid at 0.1 m at four
//! headings, several rounds; prints the median time per pose and a checksum of the poses.
//!
//!     cargo run --release -p roughplan-terrain --example pose_profile [ROUNDS]

use std::time::Instant;

use nalgebra::Point2;
use roughplan_terrain::{Heightfield, Interpolation, Robot, SyntheticKind, synthetic};

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5);
    let grid = synthetic(SyntheticKind::Hills, [25.5, 25.5], 0.1, 1).expect("a valid size");
    let field = Heightfield::new(grid, Interpolation::Bicubic);
    let robot = Robot::default();
    let g = field.grid();
    let mut times = Vec::new();
    let mut checksum = 0.0f64;
    for _ in 0..rounds {
        let t0 = Instant::now();
        let (mut n, mut sum) = (0usize, 0.0f64);
        for iy in 0..g.ny() {
            for ix in 0..g.nx() {
                let [x, y] = g.node_position(ix, iy);
                for a in 0..4 {
                    if let Ok(p) = robot.pose_unchecked(
                        &field,
                        Point2::new(x, y),
                        a as f64 * std::f64::consts::FRAC_PI_4,
                    ) {
                        sum += p.roll_deg + p.pitch_deg + p.step + p.clearance + p.roughness;
                        n += 1;
                    }
                }
            }
        }
        times.push(t0.elapsed().as_secs_f64() / n as f64);
        checksum = sum;
    }
    times.sort_by(f64::total_cmp);
    println!(
        "median {:.1} ns per pose over {} rounds (min {:.1}); checksum {checksum:.17e}",
        1e9 * times[times.len() / 2],
        rounds,
        1e9 * times[0]
    );
}
