//! The search: argmin's particle swarm as the global search over the unit cube of
//! design parameters (its population evaluated in parallel through argmin's rayon
//! `bulk_cost`), then argmin's Nelder-Mead to polish the best design found (the
//! swarm's or a baseline's). Each stage checkpoints after every iteration with
//! argmin's file checkpointing, and the record of every evaluation travels inside
//! the checkpointed solver, so a resumed run continues to the same answer and the
//! same history.
//!
//! Determinism: the swarm's generator is seeded (xoshiro256++, serialisable), every
//! evaluation is a pure function of its parameters, and each iteration's new
//! evaluations are recorded in parameter order (not completion order), so one
//! thread and several give the same history.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use argmin::core::checkpointing::CheckpointingFrequency;
use argmin::core::{
    CostFunction, Error, Executor, IterState, Problem, Solver, State, TerminationReason,
    TerminationStatus, KV,
};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use argmin_checkpointing_file::FileCheckpoint;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::objective::{Evaluate, Evaluation};
use crate::OptimizeError;

/// Maps a unit-cube point to physical design parameters.
pub type ToPhysical = Arc<dyn Fn(&[f64]) -> Vec<f64> + Send + Sync>;

/// One evaluated design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistoryRecord {
    /// Order of evaluation (0-based over the whole run).
    pub index: usize,
    /// `baseline:NAME`, `swarm`, `polish`.
    pub stage: String,
    /// Search iteration within the stage (0 = initial population or simplex).
    pub iteration: usize,
    /// The design in the unit cube.
    pub unit: Vec<f64>,
    /// The evaluation.
    pub evaluation: Evaluation,
}

/// One iteration of a stage, for the convergence figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Stage name.
    pub stage: String,
    /// Iteration within the stage.
    pub iteration: usize,
    /// Evaluations so far in the whole run (after this iteration).
    pub evaluations: usize,
    /// Best cost so far in this stage.
    pub best_cost: f64,
}

/// Search settings (from the config's `search` section).
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSettings {
    /// Seed of the swarm's generator.
    pub seed: u64,
    /// Particles.
    pub population: usize,
    /// Swarm iterations after the initial population.
    pub iterations: usize,
    /// Polish evaluations.
    pub polish_evals: usize,
    /// Wall-time budget, s, checked between iterations.
    pub budget_s: Option<f64>,
}

/// Hooks into a running search.
#[derive(Clone, Default)]
pub struct SearchHooks {
    /// Called after every new evaluation with the run's evaluation count and the best
    /// cost so far.
    pub progress: Option<Arc<dyn Fn(usize, f64) + Send + Sync>>,
    /// Fail the run (as an interruption would) once this many evaluations are done:
    /// how the tests interrupt a run to resume it.
    pub interrupt_after_evals: Option<usize>,
}

/// What a search returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchReport {
    /// Every evaluation, in order.
    pub history: Vec<HistoryRecord>,
    /// Per-iteration bests.
    pub iterations: Vec<IterationRecord>,
    /// Index into `history` of the best design scored by the full evaluator.
    pub best: usize,
    /// Wall time of the stages run in this process, s.
    pub wall_time_s: f64,
    /// Why each stage stopped.
    pub stops: Vec<String>,
}

/// Clamp a point to the unit cube; also return how far outside it was.
fn clamp_unit(x: &[f64]) -> (Vec<f64>, f64) {
    let c: Vec<f64> = x.iter().map(|v| v.clamp(0.0, 1.0)).collect();
    let out = x.iter().zip(&c).map(|(a, b)| (a - b).abs()).sum();
    (c, out)
}

/// A unit-cube point as its exact bit patterns: the evaluation cache's key, and what
/// makes two designs the same one.
pub(crate) fn key(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// argmin's view of the objective: cost of a unit-cube point. Points outside the
/// cube (Nelder-Mead's reflections) cost their clamped point's cost plus a penalty.
struct CostFn {
    eval: Arc<dyn Evaluate>,
    to_physical: ToPhysical,
    cache: Arc<Mutex<HashMap<Vec<u64>, Evaluation>>>,
    fresh: Mutex<Vec<(Vec<f64>, Evaluation)>>,
    count: Arc<AtomicUsize>,
    best: Arc<Mutex<f64>>,
    hooks: SearchHooks,
}

/// Penalty per unit of distance outside the cube, in cost units (mm per cycle).
const OUTSIDE_PENALTY: f64 = 100.0;

impl CostFunction for CostFn {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Vec<f64>) -> Result<f64, Error> {
        let (u, outside) = clamp_unit(x);
        let k = key(&u);
        let cached = self
            .cache
            .lock()
            .map_err(poisoned)?
            .get(&k)
            .map(|e| e.cost());
        if let Some(c) = cached {
            return Ok(c + OUTSIDE_PENALTY * outside);
        }
        if let Some(n) = self.hooks.interrupt_after_evals {
            if self.count.load(Ordering::SeqCst) >= n {
                return Err(Error::msg(format!("interrupted after {n} evaluations")));
            }
        }
        let ev = self.eval.evaluate(&(self.to_physical)(&u));
        let c = ev.cost();
        self.cache.lock().map_err(poisoned)?.insert(k, ev.clone());
        self.fresh.lock().map_err(poisoned)?.push((u, ev));
        let n = self.count.fetch_add(1, Ordering::SeqCst) + 1;
        let best = {
            let mut b = self.best.lock().map_err(poisoned)?;
            *b = b.min(c);
            *b
        };
        if let Some(p) = &self.hooks.progress {
            p(n, best);
        }
        Ok(c + OUTSIDE_PENALTY * outside)
    }
}

fn poisoned<T>(_: T) -> Error {
    Error::msg("an evaluation panicked (poisoned lock)")
}

impl CostFn {
    /// The evaluations made since the last call, in parameter order, duplicates
    /// (two threads on the same point) merged.
    fn drain(&self) -> Vec<(Vec<f64>, Evaluation)> {
        let mut v = match self.fresh.lock() {
            Ok(mut g) => std::mem::take(&mut *g),
            Err(_) => Vec::new(),
        };
        v.sort_by(|a, b| {
            a.0.iter()
                .zip(&b.0)
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        v.dedup_by(|a, b| key(&a.0) == key(&b.0));
        v
    }
}

/// A solver wrapped with the run's records and budgets; checkpointed with it.
#[derive(Clone, Serialize, Deserialize)]
struct Recorded<S> {
    inner: S,
    stage: String,
    history: Vec<HistoryRecord>,
    iterations: Vec<IterationRecord>,
    /// Evaluations before this stage started.
    evals_before: usize,
    max_evals: usize,
    budget_s: Option<f64>,
    elapsed_s: f64,
    #[serde(skip)]
    clock: Option<Instant>,
}

impl<S> Recorded<S> {
    fn new(
        inner: S,
        stage: &str,
        evals_before: usize,
        max_evals: usize,
        budget_s: Option<f64>,
    ) -> Self {
        Recorded {
            inner,
            stage: stage.to_string(),
            history: Vec::new(),
            iterations: Vec::new(),
            evals_before,
            max_evals,
            budget_s,
            elapsed_s: 0.0,
            clock: None,
        }
    }

    fn record<I: State<Float = f64>>(
        &mut self,
        problem: &Problem<CostFn>,
        state: &I,
        iteration: usize,
    ) {
        if let Some(p) = problem.problem.as_ref() {
            for (unit, evaluation) in p.drain() {
                self.history.push(HistoryRecord {
                    index: self.evals_before + self.history.len(),
                    stage: self.stage.clone(),
                    iteration,
                    unit,
                    evaluation,
                });
            }
        }
        let best = self
            .history
            .iter()
            .map(|h| h.evaluation.cost())
            .fold(state.get_best_cost(), f64::min);
        self.iterations.push(IterationRecord {
            stage: self.stage.clone(),
            iteration,
            evaluations: self.evals_before + self.history.len(),
            best_cost: best,
        });
        let now = Instant::now();
        if let Some(c) = self.clock {
            self.elapsed_s += (now - c).as_secs_f64();
        }
        self.clock = Some(now);
    }
}

impl<S, I> Solver<CostFn, I> for Recorded<S>
where
    S: Solver<CostFn, I>,
    I: State<Float = f64>,
{
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn init(&mut self, problem: &mut Problem<CostFn>, state: I) -> Result<(I, Option<KV>), Error> {
        self.clock = Some(Instant::now());
        let (state, kv) = self.inner.init(problem, state)?;
        self.record(problem, &state, 0);
        Ok((state, kv))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<CostFn>,
        state: I,
    ) -> Result<(I, Option<KV>), Error> {
        if self.clock.is_none() {
            self.clock = Some(Instant::now()); // resumed from a checkpoint
        }
        let iteration = state.get_iter() as usize + 1;
        let (state, kv) = self.inner.next_iter(problem, state)?;
        self.record(problem, &state, iteration);
        Ok((state, kv))
    }

    fn terminate_internal(&mut self, state: &I) -> TerminationStatus {
        let st = self.inner.terminate_internal(state);
        if st.terminated() {
            return st;
        }
        if self.history.len() >= self.max_evals {
            return TerminationStatus::Terminated(TerminationReason::SolverExit(
                "evaluation budget spent".into(),
            ));
        }
        if self.budget_s.is_some_and(|b| self.elapsed_s >= b) {
            return TerminationStatus::Terminated(TerminationReason::SolverExit(
                "time budget spent".into(),
            ));
        }
        TerminationStatus::NotTerminated
    }
}

/// Everything a stage needs.
struct StageContext<'a> {
    to_physical: ToPhysical,
    count: Arc<AtomicUsize>,
    best: Arc<Mutex<f64>>,
    hooks: &'a SearchHooks,
    checkpoints: Option<PathBuf>,
}

impl StageContext<'_> {
    fn cost_fn(
        &self,
        eval: Arc<dyn Evaluate>,
        cache: Arc<Mutex<HashMap<Vec<u64>, Evaluation>>>,
    ) -> CostFn {
        CostFn {
            eval,
            to_physical: self.to_physical.clone(),
            cache,
            fresh: Mutex::new(Vec::new()),
            count: self.count.clone(),
            best: self.best.clone(),
            hooks: self.hooks.clone(),
        }
    }

    fn checkpoint(&self, name: &str) -> Option<FileCheckpoint> {
        self.checkpoints.as_ref().map(|d| {
            FileCheckpoint::new(
                d.to_string_lossy().to_string(),
                name.to_string(),
                CheckpointingFrequency::Always,
            )
        })
    }
}

fn search_err(e: Error) -> OptimizeError {
    OptimizeError::Search(e.to_string())
}

/// Run the search over the `dim`-dimensional unit cube.
///
/// - `swarm_eval` scores the swarm's designs (the full dynamics or a screening
///   fidelity); `full_eval` scores the baselines, the polish and the re-evaluation
///   of the swarm's best when the two differ (`same_evaluator` false).
/// - `baselines` are named unit-cube points evaluated first (with `full_eval`).
/// - `checkpoints`: a folder for the stages' checkpoints; a stage whose checkpoint
///   is there resumes from it (delete the folder to start over).
#[allow(clippy::too_many_arguments)]
pub fn run_search(
    dim: usize,
    to_physical: ToPhysical,
    swarm_eval: Arc<dyn Evaluate>,
    full_eval: Arc<dyn Evaluate>,
    same_evaluator: bool,
    baselines: &[(String, Vec<f64>)],
    settings: &SearchSettings,
    checkpoints: Option<&Path>,
    hooks: &SearchHooks,
) -> Result<SearchReport, OptimizeError> {
    use rayon::prelude::*;
    let start = Instant::now();
    if let Some(d) = checkpoints {
        std::fs::create_dir_all(d)
            .map_err(|e| OptimizeError::Search(format!("creating {}: {e}", d.display())))?;
    }
    let ctx = StageContext {
        to_physical: to_physical.clone(),
        count: Arc::new(AtomicUsize::new(0)),
        best: Arc::new(Mutex::new(f64::INFINITY)),
        hooks,
        checkpoints: checkpoints.map(Path::to_path_buf),
    };
    let mut history: Vec<HistoryRecord> = Vec::new();
    let mut iterations = Vec::new();
    let mut stops = Vec::new();

    // Baselines: evaluated in parallel, stored beside the checkpoints.
    let baseline_file = checkpoints.map(|d| d.join("baselines.json"));
    let stored: Option<Vec<HistoryRecord>> = baseline_file
        .as_ref()
        .and_then(|f| std::fs::read_to_string(f).ok())
        .and_then(|t| serde_json::from_str(&t).ok());
    let base_records = match stored {
        Some(r) if r.len() == baselines.len() => r,
        _ => {
            let evals: Vec<Evaluation> = baselines
                .par_iter()
                .map(|(_, u)| full_eval.evaluate(&to_physical(u)))
                .collect();
            let r: Vec<HistoryRecord> = baselines
                .iter()
                .zip(evals)
                .enumerate()
                .map(|(i, ((name, u), evaluation))| HistoryRecord {
                    index: i,
                    stage: format!("baseline:{name}"),
                    iteration: 0,
                    unit: u.clone(),
                    evaluation,
                })
                .collect();
            if let Some(p) = &hooks.progress {
                let mut best = f64::INFINITY;
                for (i, h) in r.iter().enumerate() {
                    best = best.min(h.evaluation.cost());
                    p(i + 1, best);
                }
            }
            if let Some(f) = &baseline_file {
                let text =
                    serde_json::to_string(&r).map_err(|e| OptimizeError::Search(e.to_string()))?;
                write_atomic(f, text.as_bytes())?;
            }
            r
        }
    };
    history.extend(base_records);
    ctx.count.store(history.len(), Ordering::SeqCst);
    for h in &history {
        let mut b = ctx
            .best
            .lock()
            .map_err(|_| OptimizeError::Search("lock".into()))?;
        *b = b.min(h.evaluation.cost());
    }
    let full_cache: Arc<Mutex<HashMap<Vec<u64>, Evaluation>>> = Arc::new(Mutex::new(
        history
            .iter()
            .map(|h| (key(&h.unit), h.evaluation.clone()))
            .collect(),
    ));
    let swarm_cache = if same_evaluator {
        full_cache.clone()
    } else {
        Arc::new(Mutex::new(HashMap::new()))
    };

    // Stage 1: particle swarm.
    let swarm_max = settings.population * (settings.iterations + 1);
    if settings.iterations > 0 || settings.population > 0 {
        let pso = ParticleSwarm::new((vec![0.0; dim], vec![1.0; dim]), settings.population)
            .with_rng_generator(Xoshiro256PlusPlus::seed_from_u64(settings.seed));
        let solver = Recorded::new(pso, "swarm", history.len(), swarm_max, settings.budget_s);
        let mut exec = Executor::new(ctx.cost_fn(swarm_eval.clone(), swarm_cache), solver)
            .configure(|s| s.max_iters(settings.iterations as u64))
            .ctrlc(false);
        if let Some(c) = ctx.checkpoint("swarm") {
            exec = exec.checkpointing(c);
        }
        let res = exec.run().map_err(search_err)?;
        stops.push(format!(
            "swarm: {}",
            reason(res.state.get_termination_reason())
        ));
        let rec = res.solver;
        iterations.extend(rec.iterations);
        history.extend(rec.history);
    }
    ctx.count.store(history.len(), Ordering::SeqCst);

    // The polish starts from the best full-fidelity design: a baseline's, or the
    // swarm's best re-evaluated with the full evaluator.
    let best_of = |h: &[HistoryRecord], full_only: bool| -> Option<usize> {
        h.iter()
            .enumerate()
            .filter(|(_, r)| !full_only || r.evaluation.evaluator == "full" || same_evaluator)
            .min_by(|a, b| a.1.evaluation.cost().total_cmp(&b.1.evaluation.cost()))
            .map(|(i, _)| i)
    };
    let mut start_unit = best_of(&history, true).map(|i| history[i].unit.clone());
    if !same_evaluator {
        if let Some(i) = history
            .iter()
            .enumerate()
            .filter(|(_, r)| r.stage == "swarm")
            .min_by(|a, b| a.1.evaluation.cost().total_cmp(&b.1.evaluation.cost()))
            .map(|(i, _)| i)
        {
            let u = history[i].unit.clone();
            let cached = full_cache
                .lock()
                .ok()
                .and_then(|c| c.get(&key(&u)).cloned());
            let evaluation = match cached {
                Some(e) => e,
                None => full_eval.evaluate(&to_physical(&u)),
            };
            full_cache
                .lock()
                .map_err(|_| OptimizeError::Search("lock".into()))?
                .insert(key(&u), evaluation.clone());
            history.push(HistoryRecord {
                index: history.len(),
                stage: "swarm-best-full".into(),
                iteration: 0,
                unit: u,
                evaluation,
            });
            start_unit = best_of(&history, true).map(|i| history[i].unit.clone());
        }
    }
    ctx.count.store(history.len(), Ordering::SeqCst);

    // Stage 2: Nelder-Mead polish, its initial simplex evaluated in parallel first.
    if settings.polish_evals > 0 && settings.polish_evals <= dim {
        stops.push(format!(
            "polish: skipped (its budget of {} evaluations is below the simplex's {})",
            settings.polish_evals,
            dim + 1
        ));
    }
    if let (Some(x0), true) = (start_unit, settings.polish_evals > dim) {
        let step = 0.1;
        let mut simplex = vec![x0.clone()];
        for i in 0..dim {
            let mut p = x0.clone();
            p[i] = if p[i] + step <= 1.0 {
                p[i] + step
            } else {
                p[i] - step
            };
            simplex.push(p);
        }
        let cost = ctx.cost_fn(full_eval.clone(), full_cache.clone());
        let solver = Recorded::new(
            NelderMead::new(simplex.clone())
                .with_sd_tolerance(1e-6)
                .map_err(search_err)?,
            "polish",
            history.len(),
            settings.polish_evals,
            settings
                .budget_s
                .map(|b| (b - start.elapsed().as_secs_f64()).max(0.0)),
        );
        let resuming = ctx
            .checkpoints
            .as_ref()
            .is_some_and(|d| d.join("polish.arg").exists());
        if !resuming {
            // the simplex in parallel (argmin's Nelder-Mead evaluates it one by one);
            // these evaluations are recorded as the polish's iteration 0
            cost.bulk_cost(&simplex).map_err(search_err)?;
        }
        let mut exec = Executor::new(cost, solver)
            .configure(|s: IterState<Vec<f64>, (), (), (), (), f64>| s.max_iters(10_000))
            .ctrlc(false);
        if let Some(c) = ctx.checkpoint("polish") {
            exec = exec.checkpointing(c);
        }
        let res = exec.run().map_err(search_err)?;
        stops.push(format!(
            "polish: {}",
            reason(res.state.get_termination_reason())
        ));
        let rec = res.solver;
        iterations.extend(rec.iterations);
        history.extend(rec.history);
    }
    for (i, h) in history.iter_mut().enumerate() {
        h.index = i;
    }
    let best = best_of(&history, true)
        .ok_or_else(|| OptimizeError::Search("no design was evaluated".into()))?;
    Ok(SearchReport {
        history,
        iterations,
        best,
        wall_time_s: start.elapsed().as_secs_f64(),
        stops,
    })
}

fn reason(r: Option<&TerminationReason>) -> String {
    match r {
        Some(TerminationReason::SolverExit(s)) => s.clone(),
        Some(r) => format!("{r:?}"),
        None => "not terminated".into(),
    }
}

/// Write `bytes` to `path` atomically (temp file + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OptimizeError> {
    let tmp = path.with_extension(format!("tmp.{}", std::process::id()));
    std::fs::write(&tmp, bytes)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| OptimizeError::Search(format!("writing {}: {e}", path.display())))
}
