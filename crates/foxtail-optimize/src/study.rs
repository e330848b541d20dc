//! Studies that justify the objective's settings, on random designs of a problem's
//! design space (uniform in the unit cube, seeded):
//!
//! - the cycle count: do the objective's cycles rank designs as a longer run does?
//!   One run of `long_cycles` per design gives both rankings, since a run's first
//!   cycles do not depend on how long it goes on;
//! - the screening fidelity: at least 5x cheaper and a Spearman rank correlation of
//!   at least 0.9 with the full dynamics, or it is not worth keeping.

use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::objective::{steady_value, Evaluate, Evaluation, Fidelity};
use crate::problem::OptimizeProblem;
use crate::stats::spearman;

/// `n` seeded random points of the `dim`-dimensional unit cube.
pub fn random_designs(dim: usize, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            (0..dim)
                .map(|_| (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
                .collect()
        })
        .collect()
}

/// One design of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyDesign {
    /// Physical parameters.
    pub parameters: Vec<f64>,
    /// The reference evaluation (full dynamics; the long run in a cycle study).
    pub reference: Evaluation,
    /// The cheaper evaluation (screening), if any.
    pub cheap: Option<Evaluation>,
    /// Objective by the configured cycles (cycle study).
    pub objective_by_config: Option<f64>,
    /// Objective by the long run's cycles (cycle study).
    pub objective_long: Option<f64>,
}

/// A study's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyReport {
    /// `cycles` or `screening`.
    pub kind: String,
    /// Designs that both evaluations scored.
    pub scored: usize,
    /// Spearman rank correlation between the two rankings.
    pub spearman: Option<f64>,
    /// Mean wall time of the reference and the cheap evaluation, s. In a cycle study
    /// the second is not measured: it is the long run's time scaled to the
    /// configured cycles (one run gives both rankings).
    pub mean_wall_s: (f64, f64),
    /// How much cheaper the cheap evaluation is (reference / cheap wall time).
    pub speedup: Option<f64>,
    /// The designs.
    pub designs: Vec<StudyDesign>,
}

/// The cycle-count study: the objective from the config's cycles against the one
/// from `long_cycles` (both leave out the first cycle), on `n` random designs.
pub fn cycle_study(
    problem: &OptimizeProblem,
    n: usize,
    long_cycles: usize,
    seed: u64,
) -> StudyReport {
    use rayon::prelude::*;
    let mut ev = (*problem.full).clone();
    ev.fidelity.cycles = long_cycles.max(problem.config.objective.cycles);
    ev.fidelity.name = format!("full, {} cycles", ev.fidelity.cycles);
    let cfg_cycles = problem.config.objective.cycles;
    let m = problem.config.objective.measure;
    let period = problem.full.period_s;
    let designs: Vec<StudyDesign> = random_designs(problem.space.dim(), n, seed)
        .par_iter()
        .map(|u| {
            let p = problem.space.to_physical(u);
            let e = ev.evaluate(&p);
            // single-environment objectives only: the study reads the first environment
            let t = e
                .environments
                .first()
                .map(|x| x.travel_per_cycle_mm.clone())
                .unwrap_or_default();
            let short = (t.len() >= cfg_cycles)
                .then(|| steady_value(&t[..cfg_cycles], m, period))
                .flatten();
            let long = steady_value(&t, m, period).filter(|_| e.objective.is_some());
            StudyDesign {
                parameters: p,
                reference: e,
                cheap: None,
                objective_by_config: short,
                objective_long: long,
            }
        })
        .collect();
    let pairs: Vec<(f64, f64)> = designs
        .iter()
        .filter_map(|d| Some((d.objective_by_config?, d.objective_long?)))
        .collect();
    let (a, b): (Vec<f64>, Vec<f64>) = pairs.iter().copied().unzip();
    let w = designs.iter().map(|d| d.reference.wall_time_s).sum::<f64>() / n.max(1) as f64;
    StudyReport {
        kind: "cycles".into(),
        scored: pairs.len(),
        spearman: spearman(&a, &b),
        mean_wall_s: (w, w * cfg_cycles as f64 / ev.fidelity.cycles as f64),
        speedup: None,
        designs,
    }
}

/// The screening study: the screening fidelity against the full dynamics on `n`
/// random designs.
pub fn screening_study(
    problem: &OptimizeProblem,
    screening: &Fidelity,
    n: usize,
    seed: u64,
) -> StudyReport {
    use rayon::prelude::*;
    let mut cheap = (*problem.full).clone();
    cheap.fidelity = screening.clone();
    let designs: Vec<StudyDesign> = random_designs(problem.space.dim(), n, seed)
        .par_iter()
        .map(|u| {
            let p = problem.space.to_physical(u);
            StudyDesign {
                reference: problem.full.evaluate(&p),
                cheap: Some(cheap.evaluate(&p)),
                parameters: p,
                objective_by_config: None,
                objective_long: None,
            }
        })
        .collect();
    let pairs: Vec<(f64, f64)> = designs
        .iter()
        .filter_map(|d| Some((d.reference.objective?, d.cheap.as_ref()?.objective?)))
        .collect();
    let (a, b): (Vec<f64>, Vec<f64>) = pairs.iter().copied().unzip();
    let nn = designs.len().max(1) as f64;
    let wf = designs.iter().map(|d| d.reference.wall_time_s).sum::<f64>() / nn;
    let wc = designs
        .iter()
        .filter_map(|d| d.cheap.as_ref())
        .map(|e| e.wall_time_s)
        .sum::<f64>()
        / nn;
    StudyReport {
        kind: "screening".into(),
        scored: pairs.len(),
        spearman: spearman(&a, &b),
        mean_wall_s: (wf, wc),
        speedup: (wc > 0.0).then(|| wf / wc),
        designs,
    }
}
