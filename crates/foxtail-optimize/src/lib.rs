//! Design optimisation of foxtail bristle sets.

pub mod print;
