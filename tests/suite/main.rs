//! The CLI's integration tests: each module drives the `foxtail` binary (or the
//! library crates beside it) and states what it checks.
//!
//! Every test file of the root package is a module of this one test binary: each
//! test binary is compiled at opt-level 3 and linked on its own, so one binary
//! instead of one per file saves compile and link work in CI, and a long test in
//! one file runs beside the others' instead of alone. A new test file `NAME.rs` goes in this folder
//! with a `mod NAME;` line below (and `use crate::common;` where it used
//! `mod common;`); run one with `cargo test --profile ci --test suite NAME::`.
//! Tests run in parallel in one process: give each its own temp folder
//! (`common::tempdir` names it after the calling file) and never change the
//! process's working directory or environment.

#[path = "../common/mod.rs"]
mod common;

mod bench_report;
mod calibrate;
mod cli;
mod executors;
mod gaits;
mod optimize;
mod reproduce;
mod slurm;
mod statics_vs_drag;
mod step_trace;
