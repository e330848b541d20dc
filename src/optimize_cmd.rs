//! `foxtail optimize` and `foxtail evaluate`: the design optimizer's commands. The
//! search, the objective and the export geometry live in `foxtail-optimize`; this
//! module parses, shows progress and writes the files.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use foxtail_optimize::cluster::{
    batch_dir, read_results, run_slurm_batch, write_batch, SlurmProgress, EXIT_BATCH_WRITTEN,
};
use foxtail_optimize::design::{design_scorer, evaluation_json, load_design};
use foxtail_optimize::objective::{Evaluation, Status};
use foxtail_optimize::output::{fmt_obj, recommended, status_name, write_outputs};
use foxtail_optimize::problem::{OptimizeProblem, OptimizeReport, RunOptions};
use foxtail_optimize::search::{
    run_local, write_atomic, Ask, Batch, Scorer, SearchHooks, SearchMachine, SearchReport,
};
use foxtail_optimize::OptimizeError;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{json, Value};

use crate::output::{write_figure, write_json};
use crate::plot;
use crate::UsageError;

/// The bundled default optimisation config.
pub const DEFAULT_CONFIG: &str = "configs/optimize/default.json";

fn opt_error(e: OptimizeError) -> anyhow::Error {
    if e.is_bad_input() {
        UsageError(e.to_string()).into()
    } else {
        anyhow::anyhow!("{e}")
    }
}

/// Options of `foxtail optimize`.
pub struct OptimizeArgs<'a> {
    /// The config.
    pub config: Option<&'a Path>,
    /// Output folder.
    pub out: &'a Path,
    /// Continue an interrupted run in `out`.
    pub resume: bool,
    /// Budget in evaluations.
    pub budget_evals: Option<usize>,
    /// Budget in seconds.
    pub budget_s: Option<f64>,
    /// Workers the batches are sized for (`search.workers`).
    pub workers: Option<usize>,
    /// Seed.
    pub seed: Option<u64>,
    /// Config overrides.
    pub sets: &'a [String],
    /// Where the designs are evaluated: `local` (default), `slurm` or `external`;
    /// on `--resume`, the run's own executor unless given.
    pub executor: Option<&'a str>,
}

/// `foxtail optimize --executor external` wrote a batch and waits for its results:
/// exits with [`EXIT_BATCH_WRITTEN`] (3).
#[derive(Debug)]
pub struct BatchWritten(pub String);

impl std::fmt::Display for BatchWritten {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BatchWritten {}

/// Where a run's designs are evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ExecutorKind {
    Local,
    Slurm,
    External,
}

impl ExecutorKind {
    fn parse(s: &str) -> Result<Self, UsageError> {
        match s {
            "local" => Ok(ExecutorKind::Local),
            "slurm" => Ok(ExecutorKind::Slurm),
            "external" => Ok(ExecutorKind::External),
            other => Err(UsageError(format!(
                "--executor `{other}`: use local, slurm or external"
            ))),
        }
    }

    fn name(self) -> &'static str {
        match self {
            ExecutorKind::Local => "local",
            ExecutorKind::Slurm => "slurm",
            ExecutorKind::External => "external",
        }
    }
}

/// `foxtail optimize`.
pub fn optimize_cmd(a: &OptimizeArgs) -> anyhow::Result<()> {
    let config = a
        .config
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(DEFAULT_CONFIG));
    let mut sets = a.sets.to_vec();
    if let Some(w) = a.workers {
        if w == 0 {
            return Err(UsageError("--workers 0: give at least 1".into()).into());
        }
        sets.push(format!("search.workers={w}"));
    }
    let problem = OptimizeProblem::load(&config, &sets).map_err(opt_error)?;
    if a.budget_evals == Some(0) {
        return Err(UsageError("--budget-evals 0: give at least 1".into()).into());
    }
    if a.budget_s.is_some_and(|s| !(s > 0.0)) {
        return Err(UsageError("--budget-s must be > 0".into()).into());
    }
    let ckpt = a.out.join("checkpoint");
    // what decides the search's answer: the re-checks run after it, so a changed
    // `recheck` section resumes the search and re-runs only the re-checks
    let search_key = |key: &mut Value| {
        if let Some(c) = key.get_mut("config").and_then(Value::as_object_mut) {
            c.remove("recheck");
            c.remove("cluster");
        }
    };
    let mut run_key = json!({
        "config": problem.config_json,
        "seed": a.seed,
        "budget_evals": a.budget_evals,
        "budget_s": a.budget_s,
    });
    search_key(&mut run_key);
    let key_file = ckpt.join("run.json");
    if a.resume {
        match std::fs::read_to_string(&key_file) {
            Ok(t) => {
                let mut stored: Value = serde_json::from_str(&t).unwrap_or(Value::Null);
                search_key(&mut stored);
                if stored != run_key {
                    return Err(UsageError(format!(
                        "--resume {}: the checkpoint there is of another config, seed or budget; rerun without --resume to start over",
                        a.out.display()
                    ))
                    .into());
                }
                eprintln!("optimize: resuming from {}", ckpt.display());
            }
            Err(_) => eprintln!(
                "optimize: no checkpoint in {}, starting from the beginning",
                ckpt.display()
            ),
        }
    } else if ckpt.exists() {
        std::fs::remove_dir_all(&ckpt)
            .with_context(|| format!("removing old {}", ckpt.display()))?;
    }
    std::fs::create_dir_all(&ckpt).with_context(|| format!("creating {}", ckpt.display()))?;
    write_json(&key_file, &run_key)?;
    let executor_file = ckpt.join("executor.txt");
    let executor = match a.executor {
        Some(e) => ExecutorKind::parse(e)?,
        None if a.resume => std::fs::read_to_string(&executor_file)
            .ok()
            .and_then(|t| ExecutorKind::parse(t.trim()).ok())
            .unwrap_or(ExecutorKind::Local),
        None => ExecutorKind::Local,
    };
    if executor != ExecutorKind::Local
        && problem.statistic() != foxtail_optimize::config::Statistic::Nominal
    {
        return Err(UsageError(format!(
            "--executor {}: objective.statistic {:?} runs only with --executor local (foxtail evaluate scores the nominal design)",
            executor.name(),
            problem.statistic()
        ))
        .into());
    }
    crate::output::write_atomic(&executor_file, executor.name().as_bytes())?;

    let s = &problem.config.search;
    let planned = a
        .budget_evals
        .or(s.budget_evals)
        .unwrap_or(2 + s.population * (s.iterations + 1) + s.polish_evals);
    // a time budget alone leaves the count open: the bar's length is the config's
    let bar = ProgressBar::new(planned as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "optimize [{bar:30}] {pos}/{len} designs, {prefix}{msg} ({elapsed} elapsed, eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let b2 = bar.clone();
    let hooks = SearchHooks {
        progress: Some(Arc::new(move |n, best| {
            b2.set_position(n as u64);
            if best < 1e5 {
                b2.set_message(format!("best {:.4} mm/cycle", -best));
            }
        })),
        interrupt_after_evals: None,
    };
    let opts = RunOptions {
        seed: a.seed,
        budget_evals: a.budget_evals,
        budget_s: a.budget_s,
        workers: None,
        checkpoints: Some(ckpt.clone()),
        skip_rechecks: false,
    };
    let t0 = std::time::Instant::now();
    let (mut machine, swarm, full) = problem.prepare(&opts).map_err(opt_error)?;
    let told_before = machine.evaluations_told();
    bar.set_position(told_before as u64);
    let search = match executor {
        ExecutorKind::Local => run_local(&mut machine, swarm.as_ref(), full.as_ref(), &hooks),
        ExecutorKind::External | ExecutorKind::Slurm => {
            let drive = Drive {
                problem: &problem,
                state_dir: &ckpt,
                config: &write_task_config(&problem, &ckpt)?,
                resume_hint: format!(
                    "foxtail optimize {} --out {} --resume",
                    config.display(),
                    a.out.display()
                ),
            };
            if executor == ExecutorKind::External {
                match drive.external(&mut machine) {
                    Ok(Some(r)) => Ok(r),
                    Ok(None) => {
                        bar.finish_and_clear();
                        return Err(BatchWritten(drive.pending_message(&machine)).into());
                    }
                    Err(e) => Err(e),
                }
            } else {
                drive.slurm(&mut machine, &bar)
            }
        }
    }
    .map_err(opt_error)?;
    let fresh = machine.evaluations_told() - told_before;
    let report = problem.finish(search, &opts);
    bar.finish_and_clear();
    let rec = recommended(&problem, &report);
    write_outputs(&problem, &report, &rec, a.out).map_err(opt_error)?;
    let wall = t0.elapsed().as_secs_f64();
    print_summary(&problem, &report, fresh, wall, a.out);
    Ok(())
}

/// The resolved config (overrides applied, its scenario an absolute path) that the
/// batches' design files name: `STATE/config.json`.
fn write_task_config(problem: &OptimizeProblem, state_dir: &Path) -> anyhow::Result<PathBuf> {
    let mut cfg = problem.config.clone();
    let scenario = std::fs::canonicalize(&problem.scenario_path)
        .with_context(|| format!("resolving {}", problem.scenario_path.display()))?;
    cfg.scenario = scenario.display().to_string();
    let path = std::fs::canonicalize(state_dir)
        .with_context(|| format!("resolving {}", state_dir.display()))?
        .join("config.json");
    write_json(&path, &serde_json::to_value(&cfg)?)?;
    Ok(path)
}

/// A run driven by batches written to files (`--executor external|slurm`).
struct Drive<'a> {
    problem: &'a OptimizeProblem,
    state_dir: &'a Path,
    config: &'a Path,
    resume_hint: String,
}

impl Drive<'_> {
    /// The batch's folder, written once.
    fn batch_dir(&self, b: &Batch) -> Result<PathBuf, OptimizeError> {
        let dir = batch_dir(self.state_dir, b.number);
        if !dir.join("manifest.json").exists() {
            write_batch(&dir, b, self.config, &self.resume_hint)?;
        }
        Ok(dir)
    }

    /// Tell every result file there is, batch after batch; `None` when a batch still
    /// waits for results.
    fn external(&self, m: &mut SearchMachine) -> Result<Option<SearchReport>, OptimizeError> {
        loop {
            let b = match m.ask()? {
                Ask::Done(r) => return Ok(Some(r)),
                Ask::Evaluate(b) => b,
            };
            let dir = self.batch_dir(&b)?;
            let mut good = Vec::new();
            for (t, r) in read_results(&dir, &b) {
                match r {
                    Ok(e) => good.push((t, e)),
                    Err(why) => eprintln!(
                        "optimize: {}: {why}; evaluate task-{t}.json again",
                        dir.join(format!("result-{t}.json")).display()
                    ),
                }
            }
            if good.is_empty() {
                // what is still to do, for a shell loop
                let lines: String = b
                    .tasks
                    .iter()
                    .map(|t| format!("task-{0}.json result-{0}.json\n", t.index))
                    .collect();
                write_atomic(&dir.join("tasks.txt"), lines.as_bytes())?;
                return Ok(None);
            }
            m.tell(good)?;
        }
    }

    fn pending_message(&self, m: &SearchMachine) -> String {
        match m.pending() {
            Some(b) => format!(
                "optimize: batch {} ({}, {} designs) waits in {}: evaluate each line `DESIGN RESULT` of its tasks.txt there with `foxtail evaluate DESIGN --json > RESULT`, then run `{}` (exit code {EXIT_BATCH_WRITTEN}: a batch is written, not an error)",
                b.number,
                b.stage,
                b.tasks.len(),
                batch_dir(self.state_dir, b.number).display(),
                self.resume_hint
            ),
            None => "optimize: no batch pending".into(),
        }
    }

    /// Every batch as Slurm array jobs, until the search is over.
    fn slurm(
        &self,
        m: &mut SearchMachine,
        bar: &ProgressBar,
    ) -> Result<SearchReport, OptimizeError> {
        let cluster = &self.problem.config.cluster;
        let binary = match &cluster.binary {
            Some(b) => PathBuf::from(b),
            None => std::env::current_exe()
                .and_then(std::fs::canonicalize)
                .map_err(|e| OptimizeError::Cluster {
                    command: "finding the running foxtail binary".into(),
                    message: format!("{e}; set cluster.binary"),
                })?,
        };
        // job names unique to this run's folder, so squeue finds its own jobs
        let tag = {
            let s = self.state_dir.display().to_string();
            let h = s.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
                (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
            });
            format!("{:08x}", h as u32)
        };
        loop {
            let b = match m.ask()? {
                Ask::Done(r) => return Ok(r),
                Ask::Evaluate(b) => b,
            };
            let dir = self.batch_dir(&b)?;
            let name = format!("foxtail-{tag}-{:04}", b.number);
            let number = b.number;
            let b2 = bar.clone();
            run_slurm_batch(
                &dir,
                &b,
                &name,
                cluster,
                &binary,
                &mut |r| {
                    m.tell(r)?;
                    bar.set_position(m.evaluations_told() as u64);
                    let best = m.best_cost_told();
                    if best < 1e5 {
                        bar.set_prefix(format!("best {:.4} mm/cycle, ", -best));
                    }
                    Ok(())
                },
                &move |p: SlurmProgress| {
                    b2.set_message(format!(
                        "batch {number}: {}/{} told, {} in the queue, {} submissions",
                        p.done, p.total, p.queued, p.submissions
                    ))
                },
            )?;
        }
    }
}

fn print_summary(
    problem: &OptimizeProblem,
    r: &OptimizeReport,
    fresh: usize,
    wall_s: f64,
    out: &Path,
) {
    let n = r.search.history.len();
    // two rates: this run's designs over its whole wall time (the re-checks, the
    // print-tolerance analysis and the files included), and all the history's designs
    // over the search's wall time (summed over the processes that drove it, so a
    // resumed run counts the same), which is what a change to the dynamics or the
    // search moves; the analysis' prints are not designs
    let rate = if fresh > 0 {
        format!(
            "{fresh} evaluated in this run, {:.2} designs/s; {:.2} designs/s of search",
            fresh as f64 / wall_s.max(1e-9),
            n as f64 / r.search.wall_time_s.max(1e-9)
        )
    } else {
        "all answered from the checkpoints".into()
    };
    eprintln!(
        "optimize {}: {n} designs in {wall_s:.1} s wall ({rate}, search {:.1} s); stops: {}",
        problem.origin,
        r.search.wall_time_s,
        r.search.stops.join("; ")
    );
    if let Some(b) = &r.search.budget {
        eprintln!(
            "  budget: {}{}; spent {} (baselines {}, swarm {}{}, polish {} over {} simplex(es)){}; re-checks and the tolerance analysis not counted",
            b.budget_evals.map(|n| format!("{n} evaluations")).unwrap_or_else(|| "no evaluation limit".into()),
            b.budget_s.map(|t| format!(", {t} s")).unwrap_or_default(),
            b.spent,
            b.spent_baselines,
            b.spent_swarm,
            if b.spent_swarm_best_full > 0 { format!(", swarm's best at full fidelity {}", b.spent_swarm_best_full) } else { String::new() },
            b.spent_polish,
            b.polish_starts,
            match (b.swarm_allowed, b.polish_reserved, b.unspent) {
                (Some(sw), Some(p), Some(u)) => format!(
                    "; split: swarm up to {sw}, polish reserve {p} (share {}), unspent {u}",
                    b.polish_share
                ),
                _ => String::new(),
            }
        );
    }
    eprintln!(
        "  recommended: objective {} ({})",
        fmt_obj(r.evaluation.objective),
        r.evaluation.evaluator
    );
    for (b, e) in &r.baselines {
        let by = match (r.evaluation.objective, e.objective) {
            (Some(a), Some(c)) if c.abs() > 1e-3 => {
                format!(
                    "beaten by {:.4}, {:+.1} %",
                    a - c,
                    100.0 * (a - c) / c.abs()
                )
            }
            (Some(a), Some(c)) => format!("beaten by {:.4}", a - c),
            _ => "not comparable".into(),
        };
        eprintln!("  baseline {}: {} ({by})", b.name, fmt_obj(e.objective));
    }
    if let Some(t) = &r.tolerance {
        eprintln!(
            "  print tolerance (+-{} mm, +-{} deg, {} prints, seed {}): mean {:.4}, 5th percentile {:.4}, worst {:.4}, std {:.4}; {} failed (counted as 0); {:.1} s of runs, not counted in the budget",
            t.tolerance.length_mm,
            t.tolerance.angle_deg,
            t.samples.len(),
            t.tolerance.seed,
            t.mean,
            t.p5,
            t.worst,
            t.std,
            t.failed,
            t.run_time_s
        );
    }
    for c in &r.rechecks {
        eprintln!(
            "  re-check {}: {} (change {})",
            c.name,
            fmt_obj(c.evaluation.objective),
            c.relative_change
                .map(|x| format!("{:+.3} %", 100.0 * x))
                .unwrap_or_else(|| "-".into())
        );
    }
    for c in &r.rejected {
        let why: Vec<String> = c
            .rechecks
            .iter()
            .map(|k| match (&k.evaluation.reason, k.relative_change) {
                (Some(reason), _) => format!("{}: {reason}", k.name),
                (None, Some(x)) => format!("{}: {:+.3} %", k.name, 100.0 * x),
                (None, None) => format!("{}: not comparable", k.name),
            })
            .collect();
        eprintln!(
            "  passed over {} (not confirmed: {})",
            fmt_obj(c.objective),
            why.join("; ")
        );
    }
    if !r.confirmed {
        eprintln!(
            "  warning: the re-checks do not confirm the recommendation (nor any of the {} next-best designs); see `design.rechecks` in recommended.json",
            r.rejected.len().saturating_sub(1)
        );
    }
    eprintln!("  wrote {}/", out.display());
}

/// `foxtail evaluate`: the objective of one design.
pub fn evaluate_cmd(file: &Path, json_out: bool) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let dir = file.parent().unwrap_or(Path::new("."));
    let (problem, values) =
        load_design(&text, &file.display().to_string(), dir).map_err(opt_error)?;
    let e: Evaluation = match design_scorer(&text) {
        Scorer::Full => problem.full.evaluate_values(&values),
        Scorer::Screening => problem
            .screening
            .as_ref()
            .ok_or_else(|| {
                UsageError(format!(
                    "{}: `\"fidelity\": \"screening\"`, but its config has no `screening` section: add one, or leave `fidelity` out for the full dynamics",
                    file.display()
                ))
            })?
            .evaluate_values(&values),
    };
    if json_out {
        println!(
            "{}",
            serde_json::to_string_pretty(&evaluation_json(&e, &values))?
        );
    } else {
        println!(
            "objective {} ({}); status {}{}",
            fmt_obj(e.objective),
            e.evaluator,
            status_name(e.status),
            e.reason
                .as_ref()
                .map(|r| format!(": {r}"))
                .unwrap_or_default()
        );
        for env in &e.environments {
            println!(
                "  {}: {} (cycles: {})",
                env.name,
                fmt_obj(env.value),
                env.travel_per_cycle_mm
                    .iter()
                    .map(|t| format!("{t:.4}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    if e.status != Status::Ok {
        anyhow::bail!(
            "the design could not be scored: {}",
            e.reason.unwrap_or_default()
        );
    }
    Ok(())
}

/// `foxtail optimize-study`: the cycle-count or the screening-fidelity study.
pub fn study_cmd(
    config: Option<&Path>,
    kind: &str,
    designs: usize,
    long_cycles: usize,
    seed: u64,
    sets: &[String],
    out: &Path,
) -> anyhow::Result<()> {
    use foxtail_optimize::objective::Fidelity;
    use foxtail_optimize::study::{cycle_study, screening_study};
    let config = config
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(DEFAULT_CONFIG));
    let problem = OptimizeProblem::load(&config, sets).map_err(opt_error)?;
    if designs < 3 {
        return Err(UsageError("--designs: at least 3 for a rank correlation".into()).into());
    }
    let bar = ProgressBar::new_spinner();
    bar.set_message(format!("optimize-study {kind}: {designs} designs"));
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let report = match kind {
        "cycles" => {
            if long_cycles <= problem.config.objective.cycles {
                return Err(UsageError(format!(
                    "--long-cycles {long_cycles}: must exceed the objective's {} cycles",
                    problem.config.objective.cycles
                ))
                .into());
            }
            cycle_study(&problem, designs, long_cycles, seed)
        }
        "screening" => {
            let s = problem.config.screening.as_ref().ok_or_else(|| {
                UsageError("the config has no `screening` section: add one, or --set screening='{\"n_links\": 3, \"cycles\": 2}'".into())
            })?;
            screening_study(
                &problem,
                &Fidelity::screening(&problem.config.objective, s),
                designs,
                seed,
            )
        }
        other => {
            return Err(UsageError(format!("--kind `{other}`: use cycles or screening")).into())
        }
    };
    bar.finish_and_clear();
    write_json(&out.join(format!("{kind}.json")), &report)?;
    let pts: Vec<(f64, f64)> = report
        .designs
        .iter()
        .filter_map(|d| match kind {
            "cycles" => Some((d.objective_long?, d.objective_by_config?)),
            _ => Some((d.reference.objective?, d.cheap.as_ref()?.objective?)),
        })
        .collect();
    let (xl, yl) = match kind {
        "cycles" => (
            format!("objective over {long_cycles} cycles (mm per cycle)"),
            format!(
                "objective over {} cycles (mm per cycle)",
                problem.config.objective.cycles
            ),
        ),
        _ => (
            "full dynamics (mm per cycle)".to_string(),
            "screening (mm per cycle)".to_string(),
        ),
    };
    let title = format!(
        "{kind} study: Spearman {} on {} designs{}",
        report
            .spearman
            .map(|r| format!("{r:.3}"))
            .unwrap_or_else(|| "-".into()),
        report.scored,
        report
            .speedup
            .map(|s| format!(", {s:.1}x cheaper"))
            .unwrap_or_default()
    );
    write_figure(&out.join(format!("{kind}.svg")), |p| {
        plot::parity_svg(
            p,
            &title,
            &xl,
            &yl,
            &pts,
            &format!("designs ({})", pts.len()),
        )
    })?;
    eprintln!(
        "optimize-study {kind}: Spearman {} on {} scored of {designs} designs; mean wall {:.2} s (reference) and {:.2} s ({}){}; wrote {}/{kind}.{{json,svg}}",
        report.spearman.map(|r| format!("{r:.4}")).unwrap_or_else(|| "-".into()),
        report.scored,
        report.mean_wall_s.0,
        report.mean_wall_s.1,
        if kind == "cycles" {
            "the configured cycles, scaled from the long run"
        } else {
            "screening, measured"
        },
        report.speedup.map(|s| format!(", speed-up {s:.2}x")).unwrap_or_default(),
        out.display()
    );
    Ok(())
}

/// Options of `foxtail design-map`.
pub struct DesignMapArgs<'a> {
    /// The optimisation config.
    pub config: Option<&'a Path>,
    /// x axis, `NAME:A:B:K`.
    pub x: &'a str,
    /// y axis, `NAME:A:B:K`.
    pub y: &'a str,
    /// The design the other parameters are held at (physical values, one per
    /// parameter); default the paper's graded baseline when the space holds it.
    pub at: &'a [f64],
    /// A recommended.json to mark on the map.
    pub recommended: Option<&'a Path>,
    /// `local`, `slurm` or `external`.
    pub executor: Option<&'a str>,
    /// Output folder.
    pub out: &'a Path,
    /// Config overrides.
    pub sets: &'a [String],
}

/// `foxtail design-map`: the objective over a grid of two design parameters.
pub fn design_map_cmd(a: &DesignMapArgs) -> anyhow::Result<()> {
    use foxtail_optimize::map::{grid_designs, write_map_figures, DesignMap, MapAxis};
    use foxtail_optimize::search::{Scorer, Task};
    let config = a
        .config
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(DEFAULT_CONFIG));
    let problem = OptimizeProblem::load(&config, a.sets).map_err(opt_error)?;
    let executor = ExecutorKind::parse(a.executor.unwrap_or("local"))?;
    let space = &problem.space;
    let x = MapAxis::parse(a.x, space, "--x").map_err(opt_error)?;
    let y = MapAxis::parse(a.y, space, "--y").map_err(opt_error)?;
    if x.param == y.param {
        return Err(UsageError(format!(
            "--x and --y both map {}: give two parameters",
            x.name
        ))
        .into());
    }
    let baselines = problem.baselines();
    let at: Vec<f64> = if a.at.is_empty() {
        baselines
            .iter()
            .find(|b| b.name == "paper_graded")
            .or_else(|| baselines.iter().find(|b| b.parameters.is_some()))
            .and_then(|b| b.parameters.clone())
            .unwrap_or_else(|| space.to_physical(&vec![0.5; space.dim()]))
    } else {
        if a.at.len() != space.dim() {
            return Err(UsageError(format!(
                "--at has {} values, the design space has {} ({})",
                a.at.len(),
                space.dim(),
                space
                    .parameters
                    .iter()
                    .map(|q| q.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
            .into());
        }
        for (q, v) in space.parameters.iter().zip(a.at) {
            if !(*v >= q.min && *v <= q.max) {
                return Err(UsageError(format!(
                    "--at: {} = {v} is outside its bounds [{}, {}]",
                    q.name, q.min, q.max
                ))
                .into());
            }
        }
        a.at.to_vec()
    };
    let designs = grid_designs(&x, &y, &at);
    std::fs::create_dir_all(a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let t0 = std::time::Instant::now();
    let evaluations: Vec<Evaluation> = match executor {
        ExecutorKind::Local => {
            use rayon::prelude::*;
            let bar = ProgressBar::new(designs.len() as u64);
            bar.set_style(
                ProgressStyle::with_template(
                    "design-map [{bar:30}] {pos}/{len} designs ({elapsed} elapsed, eta {eta})",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            let e = designs
                .par_iter()
                .map(|p| {
                    let e =
                        foxtail_optimize::objective::Evaluate::evaluate(problem.full.as_ref(), p);
                    bar.inc(1);
                    e
                })
                .collect();
            bar.finish_and_clear();
            e
        }
        ExecutorKind::External | ExecutorKind::Slurm => {
            let batch = Batch {
                number: 0,
                stage: "design-map".into(),
                tasks: designs
                    .iter()
                    .enumerate()
                    .map(|(index, p)| Task {
                        index,
                        scorer: Scorer::Full,
                        unit: space.to_unit(p),
                        parameters: p.clone(),
                    })
                    .collect(),
            };
            let dir = a.out.join("batches").join("0000");
            if !dir.join("manifest.json").exists() {
                let cfg = write_task_config(&problem, a.out)?;
                let hint = format!(
                    "foxtail design-map {} --x {} --y {} --out {} --executor {}",
                    config.display(),
                    a.x,
                    a.y,
                    a.out.display(),
                    executor.name()
                );
                write_batch(&dir, &batch, &cfg, &hint).map_err(opt_error)?;
            }
            let mut got: Vec<Option<Evaluation>> = vec![None; designs.len()];
            if executor == ExecutorKind::External {
                for (t, r) in read_results(&dir, &batch) {
                    match r {
                        Ok(e) => got[t] = Some(e),
                        Err(why) => eprintln!(
                            "design-map: result-{t}.json: {why}; evaluate task-{t}.json again"
                        ),
                    }
                }
                let missing = got.iter().filter(|g| g.is_none()).count();
                if missing > 0 {
                    let lines: String = got
                        .iter()
                        .enumerate()
                        .filter(|(_, g)| g.is_none())
                        .map(|(t, _)| format!("task-{t}.json result-{t}.json\n"))
                        .collect();
                    write_atomic(&dir.join("tasks.txt"), lines.as_bytes()).map_err(opt_error)?;
                    return Err(BatchWritten(format!(
                        "design-map: {missing} of {} designs wait in {}: evaluate each line `DESIGN RESULT` of its tasks.txt with `foxtail evaluate DESIGN --json > RESULT`, then run the same command again (exit code {EXIT_BATCH_WRITTEN})",
                        designs.len(),
                        dir.display()
                    ))
                    .into());
                }
            } else {
                let bar = ProgressBar::new(designs.len() as u64);
                let b2 = bar.clone();
                let binary = match &problem.config.cluster.binary {
                    Some(b) => PathBuf::from(b),
                    None => std::env::current_exe()?.canonicalize()?,
                };
                let name = format!("foxtail-map-{}", std::process::id());
                run_slurm_batch(
                    &dir,
                    &batch,
                    &name,
                    &problem.config.cluster,
                    &binary,
                    &mut |r| {
                        for (t, e) in r {
                            got[t] = Some(e);
                        }
                        bar.set_position(got.iter().filter(|g| g.is_some()).count() as u64);
                        Ok(())
                    },
                    &move |p: SlurmProgress| b2.set_message(format!("{} in the queue", p.queued)),
                )
                .map_err(opt_error)?;
                bar.finish_and_clear();
            }
            got.into_iter()
                .map(|g| {
                    g.unwrap_or_else(|| {
                        foxtail_optimize::cluster::failed_evaluation("no result".into())
                    })
                })
                .collect()
        }
    };
    let wall = t0.elapsed().as_secs_f64();
    let map = DesignMap {
        x: x.clone(),
        y: y.clone(),
        at: at.clone(),
        evaluations,
    };
    write_json(&a.out.join("map.json"), &map)?;
    let mut csv = format!("{},{},objective,status,reason\n", x.name, y.name);
    for (p, e) in designs.iter().zip(&map.evaluations) {
        csv.push_str(&format!(
            "{},{},{},{},\"{}\"\n",
            p[x.param],
            p[y.param],
            e.objective.map(|v| v.to_string()).unwrap_or_default(),
            status_name(e.status),
            e.reason.clone().unwrap_or_default().replace('"', "'")
        ));
    }
    write_atomic(&a.out.join("map.csv"), csv.as_bytes()).map_err(opt_error)?;
    let mut marks = Vec::new();
    for b in &baselines {
        if let Some(p) = &b.parameters {
            marks.push((format!("baseline {}", b.name), p[x.param], p[y.param]));
        }
    }
    if let Some(r) = a.recommended {
        let v: Value = serde_json::from_slice(
            &std::fs::read(r).with_context(|| format!("reading {}", r.display()))?,
        )
        .with_context(|| format!("{}: not JSON", r.display()))?;
        let get = |name: &str| {
            v["design"]["parameters"]
                .as_array()
                .and_then(|ps| ps.iter().find(|q| q["name"] == name))
                .and_then(|q| q["value"].as_f64())
        };
        match (get(&x.name), get(&y.name)) {
            (Some(px), Some(py)) => {
                let others_differ = space.parameters.iter().enumerate().any(|(i, q)| {
                    i != x.param && i != y.param && get(&q.name).is_some_and(|v| v != at[i])
                });
                let label = if others_differ {
                    "recommended (its other parameters differ from the map's)"
                } else {
                    "recommended"
                };
                marks.push((label.to_string(), px, py))
            }
            _ => {
                return Err(UsageError(format!(
                    "--recommended {}: no design.parameters {} and {} in it (a recommended.json of this config?)",
                    r.display(),
                    x.name,
                    y.name
                ))
                .into())
            }
        }
    }
    let held: Vec<String> = space
        .parameters
        .iter()
        .zip(&at)
        .enumerate()
        .filter(|(i, _)| *i != x.param && *i != y.param)
        .map(|(_, (q, v))| format!("{} {v:.3}", q.name))
        .collect();
    let failed = map
        .evaluations
        .iter()
        .filter(|e| e.status != Status::Ok)
        .count();
    let title = format!(
        "Objective over {} x {} designs ({failed} failed, grey)",
        x.steps, y.steps
    );
    write_map_figures(
        &a.out.join("map.svg"),
        &a.out.join("map.png"),
        &map,
        &title,
        "travel per cycle (mm)",
        &marks,
    )
    .map_err(opt_error)?;
    eprintln!(
        "design-map {} x {}: {} designs ({failed} failed) in {wall:.1} s, others held at {}; wrote {}/map.{{json,csv,svg,png}}",
        x.name,
        y.name,
        designs.len(),
        held.join(", "),
        a.out.display()
    );
    Ok(())
}
