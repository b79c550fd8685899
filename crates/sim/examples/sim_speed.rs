//! Measures the simulation speed (simulated seconds per wall-clock second) of the physics and
//! the kinematic model on flat ground and on a rough synthetic terrain.
//!
//! `cargo run --release -p roughplan-sim --example sim_speed`

use std::time::Instant;

use nalgebra::Point3;
use roughplan_sim::{SimConfig, SimModel, simulate};
use roughplan_terrain::{ElevationGrid, Heightfield, Interpolation, SyntheticKind, synthetic};

/// 20 m x 20 m of smooth hills at 0.2 m, slopes up to about 28 degrees.
fn rough() -> Heightfield {
    let (n, r) = (101, 0.2);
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
    let grid = ElevationGrid::from_heights(h, n, n, r, [0.0, 0.0]).expect("grid");
    Heightfield::new(grid, Interpolation::Bicubic)
}

fn main() {
    let flat = Heightfield::new(
        synthetic(SyntheticKind::Flat, [20.0, 20.0], 0.25, 0).expect("grid"),
        Interpolation::Bilinear,
    );
    let l_path: Vec<Point3<f64>> = [(2.0, 2.0), (12.0, 2.0), (12.0, 12.0)]
        .iter()
        .map(|&(x, y)| Point3::new(x, y, 0.0))
        .collect();
    let rough_path: Vec<Point3<f64>> = [(2.0, 2.0), (17.0, 4.0), (15.0, 17.0), (3.0, 15.0)]
        .iter()
        .map(|&(x, y)| Point3::new(x, y, 0.0))
        .collect();
    let rough = rough();
    for (name, field, path) in [("flat L", &flat, &l_path), ("rough", &rough, &rough_path)] {
        for model in [SimModel::Physics, SimModel::Kinematic] {
            let sim = SimConfig {
                model,
                ..SimConfig::default()
            };
            let clock = Instant::now();
            let r = simulate(field, path, &sim).expect("simulation");
            let wall = clock.elapsed().as_secs_f64();
            println!(
                "{name:7} {:9}: {} after {:6.1} simulated s in {:7.3} wall s = {:8.1} simulated s per wall s; \
                 cross-track max {:.3} mean {:.3} rms {:.3} m; max tilt {:.1} deg",
                format!("{model:?}"),
                r.outcome,
                r.duration,
                wall,
                r.duration / wall,
                r.cross_track.max,
                r.cross_track.mean,
                r.cross_track.rms,
                r.max_tilt_deg
            );
        }
    }
}
