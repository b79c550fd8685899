//! The planners crate's error type.

use roughplan_terrain::{TerrainError, compact};

/// What can go wrong when setting up or running a planner. Variants carry the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// A parameter is outside its valid range.
    #[error("invalid {name} = {value}: expected {expected}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// The value given, formatted.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// The start or goal cannot be used: outside the terrain, on an unknown cell, on an
    /// obstacle or beyond the slope limit.
    #[error("{which} ({}, {}) {reason}", compact(*x), compact(*y))]
    InvalidEndpoint {
        /// `"start"` or `"goal"`.
        which: &'static str,
        /// Its x.
        x: f64,
        /// Its y.
        y: f64,
        /// Why it cannot be used.
        reason: String,
    },
    /// The computation was stopped through its [`Cancel`](roughplan_terrain::Cancel) handle
    /// before it finished.
    #[error("cancelled before it finished")]
    Cancelled,
    /// An error from the terrain model.
    #[error(transparent)]
    Terrain(#[from] TerrainError),
}

impl PlanError {
    /// Shorthand for [`PlanError::InvalidParameter`].
    pub fn invalid(
        name: &'static str,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        PlanError::InvalidParameter {
            name,
            value: roughplan_terrain::compact_value(value),
            expected: expected.into(),
        }
    }
}
