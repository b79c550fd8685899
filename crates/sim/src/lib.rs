//! Simulation of a six-wheeled skid-steer robot driving a planned path over a heightfield, on
//! the rapier physics engine.
//!
//! * The terrain becomes a rapier heightfield collider with the same node heights, in the same
//!   frame (world z up), see [`UNKNOWN_PIT_DEPTH`] for unknown cells.
//! * The robot ([`RobotConfig`], defaults after the EspeleoRobô) is a box chassis on six wheels
//!   with velocity motors on revolute joints, the wheels of each side at that side's speed.
//! * The [`PathFollower`] ([`ControllerConfig`]) steers it with a vector field around the path
//!   and feedback linearization of the unicycle.
//! * [`simulate`] drives one path with the settings of a [`SimConfig`] (the robot, the
//!   controller, the model, the time step and limit) and returns the driven trajectory, the
//!   cross-track error, the largest tilt and how the run ended ([`Outcome`]); with
//!   [`SimModel::Kinematic`] it uses the unicycle model, without physics. [`simulate_batch`]
//!   drives many paths in parallel.
//!
//! ```
//! use roughplan_sim::{Outcome, SimConfig, simulate};
//! use roughplan_terrain::{Heightfield, Interpolation, SyntheticKind, synthetic};
//! use nalgebra::Point3;
//!
//! let grid = synthetic(SyntheticKind::Flat, [10.0, 10.0], 0.25, 0).unwrap();
//! let field = Heightfield::new(grid, Interpolation::Bilinear);
//! let path = [Point3::new(1.0, 1.0, 0.0), Point3::new(8.0, 1.0, 0.0), Point3::new(8.0, 8.0, 0.0)];
//! let run = simulate(&field, &path, &SimConfig::kinematic(0.01, 120.0)).unwrap();
//! assert_eq!(run.outcome, Outcome::GoalReached);
//! assert!(run.cross_track.max < 0.3);
//! // The driven path can be measured like a planned one.
//! assert!(run.driven_path().len() > 10);
//! ```

mod config;
mod controller;
mod error;
mod path;
mod result;
mod robot;
mod simulate;
mod terrain;

pub use config::{ControllerConfig, RobotConfig, SimConfig, SimModel};
pub use controller::{Command, PathFollower};
pub use error::SimError;
pub use result::{CrossTrackStats, Outcome, SimResult, TrajectorySample};
pub use simulate::{simulate, simulate_batch};
pub use terrain::UNKNOWN_PIT_DEPTH;
