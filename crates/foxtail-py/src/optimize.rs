//! `optimize` and `evaluate`: the design optimizer, called as the CLI's
//! `src/optimize_cmd.rs` calls it.
//!
//! Both run on a worker thread (and, for the search's parallel evaluations, a
//! thread pool of its own) while the calling thread runs Python's signal handlers.
//! On Ctrl-C every worker's simulations stop at their next sample (the dynamics
//! crate's per-thread stop flag, set on each of them), and the search, which has no
//! way to be stopped from outside, is unwound from its progress hook with a marker
//! payload (`resume_unwind` runs no panic hook: nothing is printed); the marker is
//! recognised here and the `KeyboardInterrupt` raised. No checkpoint is written for
//! the interrupted iteration, and the output folder is only written on success.

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use foxtail_model::overrides;
use foxtail_optimize::config::{Environment, OptimizeConfig};
use foxtail_optimize::objective::Evaluation;
use foxtail_optimize::problem::{OptimizeProblem, RunOptions};
use foxtail_optimize::search::SearchHooks;
use foxtail_optimize::space::BristleValues;
use foxtail_optimize::OptimizeError;
use pyo3::prelude::*;
use serde_json::{json, Value};

use crate::dynamics::scenario_failure;
use crate::interrupt::{SignalPoll, ThreadStop, POLL_INTERVAL};
use crate::{panic_message, Failure};

/// The unwinding payload that ends an interrupted search.
struct Interrupted;

fn opt_failure(e: OptimizeError) -> Failure {
    if e.is_bad_input() {
        Failure::BadInput(e.to_string())
    } else {
        Failure::Solver(e.to_string())
    }
}

/// Run `work` on a worker thread with its own thread pool, every thread's
/// simulations stopping once `flag` is set, while this thread (the GIL released)
/// runs Python's signal handlers; a handler's exception sets `flag`.
fn run_interruptible<T: Send>(
    py: Python<'_>,
    flag: Arc<AtomicBool>,
    work: impl FnOnce() -> Result<T, Failure> + Send,
) -> PyResult<T> {
    let result = py.detach(|| {
        let pool_flag = flag.clone();
        let pool = rayon::ThreadPoolBuilder::new()
            .thread_name(|i| format!("foxtail-py-{i}"))
            .start_handler(move |_| {
                foxtail_dynamics::sim::set_thread_stop_flag(Some(pool_flag.clone()));
            })
            .build()
            .map_err(|e| Failure::Panic(format!("starting the thread pool: {e}")))?;
        let mut poll = SignalPoll::new(flag.clone());
        let outcome = std::thread::scope(|s| {
            let worker = s.spawn(|| {
                let _stop = ThreadStop::set(&flag);
                catch_unwind(AssertUnwindSafe(|| pool.install(work)))
            });
            while !worker.is_finished() {
                std::thread::sleep(POLL_INTERVAL / 5);
                poll.poll();
            }
            worker.join()
        });
        if let Some(e) = poll.error.take() {
            return Err(Failure::Interrupted(e));
        }
        match outcome {
            Ok(Ok(r)) => r,
            Ok(Err(p)) | Err(p) => {
                if p.downcast_ref::<Interrupted>().is_some() {
                    Err(Failure::Panic("interrupted without a signal".into()))
                } else {
                    Err(Failure::Panic(panic_message(p)))
                }
            }
        }
    });
    result.map_err(PyErr::from)
}

/// Load an optimisation config from a path (the CLI's `OptimizeProblem::load`) or
/// from JSON text, whose scenario path is relative to the working directory.
fn load_problem(
    config_path: Option<&str>,
    config_json: Option<&str>,
    sets: &[String],
) -> Result<OptimizeProblem, Failure> {
    match (config_path, config_json) {
        (Some(p), _) => OptimizeProblem::load(Path::new(p), sets).map_err(opt_failure),
        (None, Some(text)) => {
            let origin = "<dict>";
            let parse = |message: String| {
                Failure::BadInput(
                    OptimizeError::Parse {
                        origin: origin.into(),
                        message,
                    }
                    .to_string(),
                )
            };
            let written: OptimizeConfig =
                serde_json::from_str(text).map_err(|e| parse(e.to_string()))?;
            let cfg = if sets.is_empty() {
                written
            } else {
                let mut v = serde_json::to_value(&written).map_err(|e| parse(e.to_string()))?;
                overrides::apply_all(&mut v, sets, &["search", "objective", "design", "recheck"])
                    .map_err(|e| parse(e.to_string()))?;
                serde_json::from_value(v)
                    .map_err(|e| parse(format!("{e} (after --set {})", sets.join(", --set "))))?
            };
            cfg.validate(origin).map_err(opt_failure)?;
            let scenario = PathBuf::from(&cfg.scenario);
            OptimizeProblem::new(cfg, origin, &scenario, None).map_err(opt_failure)
        }
        (None, None) => Err(Failure::BadInput(
            "optimize: give a config (a path or a dict)".into(),
        )),
    }
}

/// `foxtail optimize`: JSON text `{"report": ..., "recommended": ...}`, the search's
/// report and the scenario `recommended.json` holds; with `out`, that file is
/// written there too.
#[pyfunction]
#[pyo3(signature = (config_path, config_json, sets, budget_evals, budget_s, seed, out))]
#[allow(clippy::too_many_arguments)]
pub fn optimize(
    py: Python<'_>,
    config_path: Option<String>,
    config_json: Option<String>,
    sets: Vec<String>,
    budget_evals: Option<usize>,
    budget_s: Option<f64>,
    seed: Option<u64>,
    out: Option<String>,
) -> PyResult<String> {
    let problem = py
        .detach(|| load_problem(config_path.as_deref(), config_json.as_deref(), &sets))
        .map_err(PyErr::from)?;
    if budget_evals == Some(0) {
        return Err(Failure::BadInput("budget_evals 0: give at least 1".into()).into());
    }
    if budget_s.is_some_and(|s| !(s > 0.0)) {
        return Err(Failure::BadInput("budget_s must be > 0".into()).into());
    }
    let flag = Arc::new(AtomicBool::new(false));
    let hook_flag = flag.clone();
    let hooks = SearchHooks {
        progress: Some(Arc::new(move |_n, _best| {
            if hook_flag.load(Ordering::SeqCst) {
                resume_unwind(Box::new(Interrupted));
            }
        })),
        interrupt_after_evals: None,
    };
    let opts = RunOptions {
        seed,
        budget_evals,
        budget_s,
        checkpoints: None,
        skip_rechecks: false,
    };
    run_interruptible(py, flag, move || {
        let report = problem.run(&opts, &hooks).map_err(opt_failure)?;
        // what `foxtail simulate recommended.json` gives (the CLI's write_outputs)
        let this_file = if problem.config.environments().first().is_some_and(|e| {
            e.mu_k.is_none() && e.pipe_height_mm.is_none() && e.mass_factor.is_none()
        }) {
            report.evaluation.clone()
        } else {
            let mut ev = (*problem.full).clone();
            ev.environments = vec![Environment {
                name: "scenario as written".into(),
                mu_k: None,
                pipe_height_mm: None,
                mass_factor: None,
            }];
            ev.evaluate_values(&report.values)
        };
        let rec = problem.recommended_scenario(&report, &this_file);
        let rec = serde_json::to_value(&rec).map_err(|e| Failure::Panic(e.to_string()))?;
        if let Some(dir) = &out {
            let dir = Path::new(dir);
            std::fs::create_dir_all(dir)
                .and_then(|_| {
                    std::fs::write(
                        dir.join("recommended.json"),
                        serde_json::to_string_pretty(&rec).unwrap_or_default(),
                    )
                })
                .map_err(|e| {
                    Failure::BadInput(format!(
                        "out {}: writing recommended.json: {e}",
                        dir.display()
                    ))
                })?;
        }
        Ok(json!({"report": report, "recommended": rec}).to_string())
    })
}

/// The CLI's `evaluate_cmd`, from a file or from JSON text (`origin` names it; a
/// design's `config` path is relative to `dir`).
fn evaluate_design(text: &str, origin: &str, dir: &Path) -> Result<Value, Failure> {
    let bad = Failure::BadInput;
    let v: Value =
        serde_json::from_str(text).map_err(|e| bad(format!("{origin}: invalid JSON: {e}")))?;
    let (problem, values): (OptimizeProblem, BristleValues) = if let Some(design) = v.get("design")
    {
        let cfg_v = design.get("optimize_config").cloned().ok_or_else(|| {
            bad(format!(
                "{origin}: `design.optimize_config` is missing (not written by foxtail optimize?)"
            ))
        })?;
        let mut cfg: OptimizeConfig = serde_json::from_value(cfg_v)
            .map_err(|e| bad(format!("{origin}: design.optimize_config: {e}")))?;
        let sc = foxtail_scenario::load_text(text, origin, &[])
            .map_err(scenario_failure)?
            .scenario;
        cfg.scenario_set.clear(); // already applied in the file
        let p = OptimizeProblem::new(cfg, origin, Path::new(origin), Some(sc.clone()))
            .map_err(opt_failure)?;
        let values = BristleValues {
            length_mm: sc.bristles.iter().map(|b| b.length_mm).collect(),
            theta_ref_deg: sc.bristles.iter().map(|b| b.theta_ref_deg).collect(),
        };
        (p, values)
    } else {
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct DesignFile {
            config: String,
            #[serde(default)]
            parameters: Option<Vec<f64>>,
            #[serde(default)]
            bristles: Option<BristleValues>,
        }
        let d: DesignFile = serde_json::from_value(v).map_err(|e| {
            bad(format!(
                "{origin}: {e} (a design file is {{\"config\": PATH, \"parameters\": [...]}} or {{\"config\": PATH, \"bristles\": {{\"length_mm\": [...], \"theta_ref_deg\": [...]}}}}, or a recommended.json)"
            ))
        })?;
        let p = OptimizeProblem::load(&dir.join(&d.config), &[]).map_err(opt_failure)?;
        let values = match (d.parameters, d.bristles) {
            (Some(x), None) => {
                if x.len() != p.space.dim() {
                    return Err(bad(format!(
                        "{origin}: `parameters` has {} values, the design space has {} ({})",
                        x.len(),
                        p.space.dim(),
                        p.space
                            .parameters
                            .iter()
                            .map(|q| q.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )));
                }
                for (q, v) in p.space.parameters.iter().zip(&x) {
                    if !(*v >= q.min && *v <= q.max) {
                        return Err(bad(format!(
                            "{origin}: parameter {} = {v} is outside its bounds [{}, {}]",
                            q.name, q.min, q.max
                        )));
                    }
                }
                p.space.bristle_values(p.scenario(), &x)
            }
            (None, Some(b)) => {
                let n = p.scenario().bristles.len();
                if b.length_mm.len() != n || b.theta_ref_deg.len() != n {
                    return Err(bad(format!(
                        "{origin}: `bristles` needs {n} lengths and {n} angles (one per scenario bristle)"
                    )));
                }
                b
            }
            _ => {
                return Err(bad(format!(
                    "{origin}: give exactly one of `parameters` and `bristles`"
                )))
            }
        };
        (p, values)
    };
    let e: Evaluation = problem.full.evaluate_values(&values);
    Ok(json!({"objective": e.objective, "evaluation": e, "bristles": values}))
}

/// `foxtail evaluate DESIGN --json`: the JSON text it prints (also for a design that
/// could not be scored: its status and reason say why).
#[pyfunction]
#[pyo3(signature = (design_path, design_json))]
pub fn evaluate(
    py: Python<'_>,
    design_path: Option<String>,
    design_json: Option<String>,
) -> PyResult<String> {
    let flag = Arc::new(AtomicBool::new(false));
    run_interruptible(py, flag, move || {
        let v = match (&design_path, &design_json) {
            (Some(p), _) => {
                let path = Path::new(p);
                let text = std::fs::read_to_string(path)
                    .map_err(|e| Failure::BadInput(format!("reading {}: {e}", path.display())))?;
                let dir = path.parent().unwrap_or(Path::new("."));
                evaluate_design(&text, &path.display().to_string(), dir)?
            }
            (None, Some(t)) => evaluate_design(t, "<dict>", Path::new("."))?,
            (None, None) => {
                return Err(Failure::BadInput(
                    "evaluate: give a design (a path or a dict)".into(),
                ))
            }
        };
        Ok(v.to_string())
    })
}
