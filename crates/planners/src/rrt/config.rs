//! Settings of the RRT* planner.

use crate::PlanError;

/// Settings of [`rrt_star`](crate::rrt_star) and [`rrt_star_batch`](crate::rrt_star_batch).
///
/// Every field is public; start from [`RrtStarConfig::default`] and change what you need:
///
/// ```
/// use roughplan_planners::RrtStarConfig;
/// let config = RrtStarConfig { iterations: 2_000, seed: 7, informed: true, ..Default::default() };
/// assert!(config.validate().is_ok());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct RrtStarConfig {
    /// Number of iterations (one sample each). `0` means "no iteration limit" and is only
    /// allowed together with a [`time_budget`](Self::time_budget). Default 10 000, the paper's
    /// choice.
    pub iterations: usize,
    /// Wall-clock budget in seconds; when both limits are given the planner stops at whichever
    /// is reached first. A time budget makes the result depend on the machine's speed.
    pub time_budget: Option<f64>,
    /// Steer length η in metres: a new vertex is at most this far from its nearest vertex.
    /// `None` uses the reference code's `sqrt(area) / 20`, `area` being the terrain's bounding
    /// rectangle.
    pub steer_length: Option<f64>,
    /// The constant γ of the shrinking rewire radius `r = min(γ (ln n / n)^(1/2), η)`. `None`
    /// uses the paper's `γ = 2 (1 + 1/d)^(1/d) (area_free / π)^(1/d)` with `d = 2`, the free
    /// area being estimated from the known cells whose centre the limits allow.
    pub gamma: Option<f64>,
    /// A fixed rewire radius in metres that replaces the shrinking one (and is not capped by η).
    pub radius: Option<f64>,
    /// Radius of the goal region in metres: any vertex this close (in the plane) to the goal
    /// reaches it. `0` asks for the exact goal point: it is connected to the tree as soon as a
    /// vertex lies within η of it. Default 0.5 m.
    pub goal_radius: f64,
    /// Probability in `[0, 1)` of sampling the goal point instead of a uniform point.
    /// Default 0.05.
    pub goal_bias: f64,
    /// Seed of the random number generator (PCG-64); equal seeds give equal results unless a
    /// time budget is set.
    pub seed: u64,
    /// Informed RRT* (Gammell et al. 2014): once a path of cost `c` exists, sample only the
    /// planar ellipse of points that can still lie on a cheaper path. Effective only for metrics
    /// with [`Metric::planar_rate`](crate::Metric::planar_rate) `k > 0`; for other metrics the
    /// planner samples the whole terrain and reports
    /// [`RrtStarResult::informed`](crate::RrtStarResult::informed) `== false`.
    pub informed: bool,
    /// Return the whole tree (vertices and parent indices) in the result.
    pub keep_tree: bool,
    /// Test and debug mode: after every iteration verify that every stored cost-to-come equals
    /// the cost recomputed with the metric along the vertex's parent chain, that the tree is
    /// acyclic and connected, and that the children lists match the parents. Costs O(n) metric
    /// evaluations per iteration. A failed check is a bug of the planner and panics.
    pub check_invariants: bool,
    /// Record the best cost in [`RrtStarResult::cost_history`](crate::RrtStarResult::cost_history)
    /// after every `history_every`-th iteration (1 = after every iteration; 0 = no history).
    pub history_every: usize,
    /// A handle to stop the run (every run of a batch) from another thread: polled every 64
    /// iterations; a cancelled run returns [`PlanError::Cancelled`]. `None` by default.
    pub cancel: Option<roughplan_terrain::Cancel>,
}

impl Default for RrtStarConfig {
    fn default() -> Self {
        RrtStarConfig {
            iterations: 10_000,
            time_budget: None,
            steer_length: None,
            gamma: None,
            radius: None,
            goal_radius: 0.5,
            goal_bias: 0.05,
            seed: 0,
            informed: false,
            keep_tree: false,
            check_invariants: false,
            history_every: 1,
            cancel: None,
        }
    }
}

/// Most iterations a run may ask for: vertex indices are `u32`.
pub(crate) const MAX_ITERATIONS: usize = (u32::MAX - 2) as usize;

fn positive_finite(name: &'static str, v: Option<f64>, unit: &str) -> Result<(), PlanError> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => Err(PlanError::invalid(
            name,
            x,
            format!("a finite number of {unit} > 0, or None"),
        )),
        _ => Ok(()),
    }
}

impl RrtStarConfig {
    /// Checks every field, naming the first invalid one and its value.
    pub fn validate(&self) -> Result<(), PlanError> {
        if self.iterations == 0 && self.time_budget.is_none() {
            return Err(PlanError::invalid(
                "iterations",
                0,
                "at least 1 iteration, or a time_budget (iterations = 0 means no iteration limit)",
            ));
        }
        if self.iterations > MAX_ITERATIONS {
            return Err(PlanError::invalid(
                "iterations",
                self.iterations,
                format!("at most {MAX_ITERATIONS} (vertex indices are 32-bit)"),
            ));
        }
        positive_finite("time_budget", self.time_budget, "seconds")?;
        positive_finite("steer_length", self.steer_length, "metres")?;
        positive_finite("gamma", self.gamma, "metres")?;
        positive_finite("radius", self.radius, "metres")?;
        if !(self.goal_radius.is_finite() && self.goal_radius >= 0.0) {
            return Err(PlanError::invalid(
                "goal_radius",
                self.goal_radius,
                "a finite number of metres >= 0",
            ));
        }
        if !(0.0..1.0).contains(&self.goal_bias) {
            return Err(PlanError::invalid(
                "goal_bias",
                self.goal_bias,
                "a probability in [0, 1)",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(err: PlanError) -> &'static str {
        match err {
            PlanError::InvalidParameter { name, .. } => name,
            other => panic!("expected InvalidParameter, got {other:?}"),
        }
    }

    #[test]
    fn default_is_valid() {
        RrtStarConfig::default().validate().unwrap();
        RrtStarConfig {
            iterations: 0,
            time_budget: Some(0.5),
            ..Default::default()
        }
        .validate()
        .unwrap();
        RrtStarConfig {
            goal_radius: 0.0,
            goal_bias: 0.0,
            ..Default::default()
        }
        .validate()
        .unwrap();
    }

    #[test]
    fn every_invalid_field_is_named() {
        let d = RrtStarConfig::default;
        let cases: Vec<(RrtStarConfig, &str)> = vec![
            (
                RrtStarConfig {
                    iterations: 0,
                    ..d()
                },
                "iterations",
            ),
            (
                RrtStarConfig {
                    iterations: usize::MAX,
                    ..d()
                },
                "iterations",
            ),
            (
                RrtStarConfig {
                    time_budget: Some(-1.0),
                    ..d()
                },
                "time_budget",
            ),
            (
                RrtStarConfig {
                    time_budget: Some(0.0),
                    ..d()
                },
                "time_budget",
            ),
            (
                RrtStarConfig {
                    time_budget: Some(f64::NAN),
                    ..d()
                },
                "time_budget",
            ),
            (
                RrtStarConfig {
                    time_budget: Some(f64::INFINITY),
                    ..d()
                },
                "time_budget",
            ),
            (
                RrtStarConfig {
                    steer_length: Some(0.0),
                    ..d()
                },
                "steer_length",
            ),
            (
                RrtStarConfig {
                    steer_length: Some(-0.1),
                    ..d()
                },
                "steer_length",
            ),
            (
                RrtStarConfig {
                    steer_length: Some(f64::NAN),
                    ..d()
                },
                "steer_length",
            ),
            (
                RrtStarConfig {
                    gamma: Some(0.0),
                    ..d()
                },
                "gamma",
            ),
            (
                RrtStarConfig {
                    radius: Some(f64::NAN),
                    ..d()
                },
                "radius",
            ),
            (
                RrtStarConfig {
                    goal_radius: -0.5,
                    ..d()
                },
                "goal_radius",
            ),
            (
                RrtStarConfig {
                    goal_radius: f64::NAN,
                    ..d()
                },
                "goal_radius",
            ),
            (
                RrtStarConfig {
                    goal_radius: f64::INFINITY,
                    ..d()
                },
                "goal_radius",
            ),
            (
                RrtStarConfig {
                    goal_bias: 1.0,
                    ..d()
                },
                "goal_bias",
            ),
            (
                RrtStarConfig {
                    goal_bias: -0.01,
                    ..d()
                },
                "goal_bias",
            ),
            (
                RrtStarConfig {
                    goal_bias: f64::NAN,
                    ..d()
                },
                "goal_bias",
            ),
        ];
        for (config, name) in cases {
            let err = config.validate().unwrap_err();
            let msg = err.to_string();
            assert_eq!(field_of(err), name, "{config:?}: {msg}");
        }
    }
}
