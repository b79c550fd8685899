#![doc = include_str!("../README.md")]
//!
//! ---
//!
//! This crate is the workspace root: it re-exports the member crates so that the integration
//! tests in `tests/` and the benchmarks in `benches/` reach everything through one name, and
//! it runs the README's Rust example as a doc test. It is never published; library users
//! depend on the member crates directly (`roughplan-terrain`, `roughplan-planners`,
//! `roughplan-sim`).

pub use roughplan_planners as planners;
pub use roughplan_sim as sim;
pub use roughplan_terrain as terrain;

/// The examples of `docs/rust.md`, compiled by `cargo test` (doc tests only).
#[cfg(doctest)]
#[doc = include_str!("../docs/rust.md")]
pub struct RustGuide;
