//! The simulation crate's error type.

use roughplan_terrain::TerrainError;

/// What can go wrong when setting up or running a simulation. Variants carry the offending value
/// and what was expected.
///
/// A robot that does not reach its goal is not an error: the run ends with an
/// [`Outcome`](crate::Outcome) other than [`Outcome::GoalReached`](crate::Outcome::GoalReached).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A parameter (of the robot, the controller or the run) is outside its valid range.
    #[error("invalid {name} = {value}: expected {expected}")]
    InvalidParameter {
        /// The parameter's name, e.g. `"robot.wheel_radius"`.
        name: &'static str,
        /// The value given, formatted.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// The path cannot be driven: too few points, a non-finite coordinate, or no length.
    #[error("invalid path: {message}")]
    InvalidPath {
        /// What was wrong, naming the point's index when there is one.
        message: String,
    },
    /// A point of the path has no terrain under it (outside the bounds or on an unknown cell).
    #[error(
        "path point {index} at ({}, {}) has no terrain under it: {reason}",
        roughplan_terrain::compact(*x), roughplan_terrain::compact(*y)
    )]
    PathOutsideTerrain {
        /// Index of the point in the path.
        index: usize,
        /// Its x.
        x: f64,
        /// Its y.
        y: f64,
        /// Why (the terrain's message).
        reason: String,
    },
    /// The physics state became non-finite (the simulation blew up).
    #[error(
        "the physics state became non-finite at t = {time} s; try a smaller dt or more solver iterations"
    )]
    Diverged {
        /// Simulated time of the failure, seconds since the start of driving.
        time: f64,
    },
    /// The run was stopped through its [`Cancel`](roughplan_terrain::Cancel) handle before it
    /// ended.
    #[error("cancelled before it finished")]
    Cancelled,
    /// An error from the terrain model.
    #[error(transparent)]
    Terrain(#[from] TerrainError),
}

impl SimError {
    /// Shorthand for [`SimError::InvalidParameter`].
    pub fn invalid(
        name: &'static str,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        SimError::InvalidParameter {
            name,
            value: roughplan_terrain::compact_value(value),
            expected: expected.into(),
        }
    }
}
