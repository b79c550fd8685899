//! Workspace root of roughplan: re-exports the member crates so that the integration tests in
//! `tests/` and the benchmarks in `benches/` can reach everything through one name.
//!
//! Library users depend on the member crates directly (`roughplan-terrain`,
//! `roughplan-planners`, `roughplan-sim`).

pub use roughplan_planners as planners;
pub use roughplan_sim as sim;
pub use roughplan_terrain as terrain;
