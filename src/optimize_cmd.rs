//! `foxtail optimize` and `foxtail evaluate`: the design optimizer's commands. The
//! search, the objective and the export geometry live in `foxtail-optimize`; this
//! module parses, shows progress and writes the files.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use foxtail_dynamics::model::Side;
use foxtail_dynamics::scenario::Scenario;
use foxtail_optimize::design::{evaluation_json, load_design};
use foxtail_optimize::objective::{Evaluation, Status};
use foxtail_optimize::print::{self, BristleSpec, PlateSpec, PrintModel};
use foxtail_optimize::problem::{OptimizeProblem, OptimizeReport, RunOptions};
use foxtail_optimize::search::SearchHooks;
use foxtail_optimize::OptimizeError;
use indicatif::{ProgressBar, ProgressStyle};
use plotters::style::RGBColor;
use serde_json::{json, Value};

use crate::output::{write_atomic, write_figure, write_json};
use crate::plot::animation::{self, Frame};
use crate::plot::robot::{panels_svg, Panel};
use crate::plot::{self, series_color, Series};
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
    /// Seed.
    pub seed: Option<u64>,
    /// Config overrides.
    pub sets: &'a [String],
}

/// `foxtail optimize`.
pub fn optimize_cmd(a: &OptimizeArgs) -> anyhow::Result<()> {
    let config = a
        .config
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(DEFAULT_CONFIG));
    let problem = OptimizeProblem::load(&config, a.sets).map_err(opt_error)?;
    if a.budget_evals == Some(0) {
        return Err(UsageError("--budget-evals 0: give at least 1".into()).into());
    }
    if a.budget_s.is_some_and(|s| !(s > 0.0)) {
        return Err(UsageError("--budget-s must be > 0".into()).into());
    }
    let ckpt = a.out.join("checkpoint");
    let run_key = json!({
        "config": problem.config_json,
        "seed": a.seed,
        "budget_evals": a.budget_evals,
        "budget_s": a.budget_s,
    });
    let key_file = ckpt.join("run.json");
    if a.resume {
        match std::fs::read_to_string(&key_file) {
            Ok(t) => {
                let stored: Value = serde_json::from_str(&t).unwrap_or(Value::Null);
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

    let s = &problem.config.search;
    let planned = a
        .budget_evals
        .or(s.budget_evals)
        .unwrap_or(2 + s.population * (s.iterations + 1) + s.polish_evals);
    let bar = ProgressBar::new(planned as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "optimize [{bar:30}] {pos}/{len} designs, {msg} ({elapsed} elapsed, eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let b2 = bar.clone();
    let fresh = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let f2 = fresh.clone();
    let hooks = SearchHooks {
        progress: Some(Arc::new(move |n, best| {
            f2.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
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
        checkpoints: Some(ckpt),
        skip_rechecks: false,
    };
    let t0 = std::time::Instant::now();
    let report = problem.run(&opts, &hooks).map_err(opt_error)?;
    bar.finish_and_clear();
    write_outputs(&problem, &report, a.out)?;
    let wall = t0.elapsed().as_secs_f64();
    print_summary(
        &problem,
        &report,
        fresh.load(std::sync::atomic::Ordering::Relaxed),
        wall,
        a.out,
    );
    Ok(())
}

fn fmt_obj(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.4}")).unwrap_or_else(|| "-".into())
}

fn print_summary(
    problem: &OptimizeProblem,
    r: &OptimizeReport,
    fresh: usize,
    wall_s: f64,
    out: &Path,
) {
    let n = r.search.history.len();
    let rate = if fresh > 0 {
        format!(
            "{fresh} evaluated in this run, {:.2} designs/s",
            fresh as f64 / r.search.wall_time_s.max(1e-9)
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
    eprintln!("  wrote {}/", out.display());
}

/// Every output of an optimisation run.
fn write_outputs(problem: &OptimizeProblem, r: &OptimizeReport, dir: &Path) -> anyhow::Result<()> {
    // What `foxtail simulate recommended.json` will give: the scenario as written.
    let design_sc = problem.design_scenario(&r.values);
    let this_file =
        if problem.config.environments().first().is_some_and(|e| {
            e.mu_k.is_none() && e.pipe_height_mm.is_none() && e.mass_factor.is_none()
        }) {
            r.evaluation.clone()
        } else {
            let mut ev = (*problem.full).clone();
            ev.environments = vec![foxtail_optimize::config::Environment {
                name: "scenario as written".into(),
                mu_k: None,
                pipe_height_mm: None,
                mass_factor: None,
            }];
            ev.evaluate_values(&r.values)
        };
    let rec = problem.recommended_scenario(r, &this_file);
    write_json(&dir.join("recommended.json"), &rec)?;

    let mut csv = String::from("bristle,side,position,x_mm,length_mm,theta_ref_deg,n_links,wall_gap_mm,force_ratio,buckling_margin_mm,note\n");
    for b in &r.bristles {
        let _ = writeln!(
            csv,
            "{},{},{},{:.4},{:.4},{:.4},{},{:.4},{},{},{}",
            b.name,
            b.side,
            b.position,
            b.x_mm,
            b.length_mm,
            b.theta_ref_deg,
            b.n_links,
            b.wall_gap_mm,
            b.force_ratio.map(|x| format!("{x:.3}")).unwrap_or_default(),
            b.buckling_margin_mm
                .map(|x| format!("{x:.4}"))
                .unwrap_or_default(),
            b.note.replace(',', ";")
        );
    }
    write_atomic(&dir.join("recommended.csv"), csv.as_bytes())?;

    let names: Vec<String> = problem
        .space
        .parameters
        .iter()
        .map(|p| p.name.clone())
        .collect();
    let mut h = format!(
        "index,stage,iteration,{},objective,status,reason,evaluator,wall_time_s\n",
        names.join(",")
    );
    for rec in &r.search.history {
        let p = problem.space.to_physical(&rec.unit);
        let e = &rec.evaluation;
        let _ = writeln!(
            h,
            "{},{},{},{},{},{},{},{},{:.3}",
            rec.index,
            rec.stage,
            rec.iteration,
            p.iter()
                .map(|v| format!("{v:.6}"))
                .collect::<Vec<_>>()
                .join(","),
            e.objective.map(|v| format!("{v:.9}")).unwrap_or_default(),
            status_name(e.status),
            e.reason
                .clone()
                .unwrap_or_default()
                .replace([',', '\n'], ";"),
            e.evaluator,
            e.wall_time_s
        );
    }
    write_atomic(&dir.join("history.csv"), h.as_bytes())?;
    write_convergence(r, &dir.join("convergence.svg"))?;
    write_robot_figure(problem, r, &dir.join("robot.svg"))?;
    let model = print_model(&design_sc)?;
    let title = format!("foxtail recommended bristle set ({})", problem.origin);
    write_atomic(
        &dir.join("bristles.scad"),
        model
            .to_openscad(&title)
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .as_bytes(),
    )?;
    write_atomic(
        &dir.join("bristles.stl"),
        model
            .to_stl("foxtail_bristles")
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .as_bytes(),
    )?;
    Ok(())
}

fn status_name(s: Status) -> &'static str {
    match s {
        Status::Ok => "ok",
        Status::Violation => "violation",
        Status::Failed => "failed",
    }
}

/// Best and every evaluated design's objective against evaluations, with the
/// baselines as horizontal lines.
fn write_convergence(r: &OptimizeReport, path: &Path) -> anyhow::Result<()> {
    let n = r.search.history.len() as f64;
    let mut each = Vec::new();
    let mut best = Vec::new();
    let mut best_so_far = f64::NEG_INFINITY;
    for rec in &r.search.history {
        let x = rec.index as f64 + 1.0;
        if let (Status::Ok, Some(v)) = (rec.evaluation.status, rec.evaluation.objective) {
            // each design as a short tick (the line plot's only mark)
            each.push((x - 0.3, v));
            each.push((x + 0.3, v));
            each.push((f64::NAN, f64::NAN));
            if rec.evaluation.evaluator == "full" && v > best_so_far {
                best_so_far = v;
            }
        }
        if best_so_far.is_finite() {
            best.push((x, best_so_far));
        }
    }
    let failed = r
        .search
        .history
        .iter()
        .filter(|h| h.evaluation.status != Status::Ok)
        .count();
    let mut series = vec![
        Series {
            label: format!("each design ({failed} failed or violating, not shown)"),
            points: each,
            color: RGBColor(150, 150, 150),
            dashed: false,
        },
        Series {
            label: "best so far (full dynamics)".into(),
            points: best,
            color: RGBColor(0, 0, 0),
            dashed: false,
        },
    ];
    for (k, (b, e)) in r.baselines.iter().enumerate() {
        if let Some(v) = e.objective {
            series.push(Series {
                label: format!("baseline {} ({v:.3})", b.name),
                points: vec![(0.0, v), (n + 1.0, v)],
                color: series_color(k + 1),
                dashed: true,
            });
        }
    }
    // headroom above the data for the legend (an unlabelled point draws nothing)
    let top = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|y| y.is_finite())
        .fold(0.0, f64::max);
    series.push(Series {
        label: String::new(),
        points: vec![(0.0, 1.5 * top)],
        color: RGBColor(255, 255, 255),
        dashed: false,
    });
    write_figure(path, |p| {
        plot::line_svg(
            p,
            "Design search: steady travel per cycle",
            "designs evaluated",
            "objective (mm per cycle)",
            &series,
        )
    })
}

/// The robot of `sc` at t = 0 as a figure frame.
fn frame_of(sc: &Scenario) -> anyhow::Result<(Frame, Vec<bool>)> {
    let r = foxtail_scenario::resolve(sc).map_err(crate::dynamics_cmd::scenario_error)?;
    let model = &r.built.model;
    let poses = model.segment_states(0.0, &r.y0);
    let frame = animation::frame_at(model, 0.0, &r.y0, &poses);
    let upper_side = animation::upper_sides(model);
    Ok((frame, upper_side))
}

fn write_robot_figure(
    problem: &OptimizeProblem,
    r: &OptimizeReport,
    path: &Path,
) -> anyhow::Result<()> {
    let mut panels = Vec::new();
    let rec_sc = problem.design_scenario(&r.values);
    let (frame, upper_side) = frame_of(&rec_sc)?;
    panels.push(Panel {
        label: format!(
            "recommended: {} mm per cycle",
            fmt_obj(r.evaluation.objective)
        ),
        frame,
        upper_side,
    });
    if let Some((b, e)) = r.baselines.iter().find(|(b, _)| b.name == "paper_graded") {
        let (frame, upper_side) = frame_of(&problem.design_scenario(&b.values))?;
        panels.push(Panel {
            label: format!(
                "the paper's graded set: {} mm per cycle",
                fmt_obj(e.objective)
            ),
            frame,
            upper_side,
        });
    }
    let svg = panels_svg(
        "Bristle sets in the pipe at t = 0 (static neutral starts)",
        &panels,
    );
    write_atomic(path, svg.as_bytes())
}

/// The printable model of a scenario's robot at t = 0: each segment a plate, each
/// bristle straight at its reference angle.
pub fn print_model(sc: &Scenario) -> anyhow::Result<PrintModel> {
    let built = sc.build(Some(0.0)).map_err(|e| UsageError(e.to_string()))?;
    let model = &built.model;
    let y0 = foxtail_dynamics::sim::initial_state(model, &built.q0);
    let poses = model.segment_states(0.0, &y0);
    let plates = model
        .segments
        .iter()
        .zip(&poses)
        .zip(&sc.segments)
        .map(|((g, p), c)| PlateSpec {
            name: g.name.clone(),
            center_mm: [p[0] * 1e3, p[1] * 1e3],
            angle_rad: p[2],
            width_mm: g.width_m * 1e3,
            height_mm: g.height_m * 1e3,
            thickness_mm: c.thickness_mm,
        })
        .collect();
    let bristles = sc
        .bristles
        .iter()
        .zip(&model.bristles)
        .zip(&built.bristle_names)
        .map(|((c, b), name)| BristleSpec {
            name: name.clone(),
            segment: b.segment,
            side: if b.side == Side::Upper {
                print::Side::Upper
            } else {
                print::Side::Lower
            },
            anchor_mm: c.anchor_mm,
            length_mm: c.length_mm,
            theta_ref_rad: c.theta_ref_deg.to_radians(),
            thickness_mm: c.thickness_mm,
            width_mm: c.width_mm,
        })
        .collect();
    let m = PrintModel { plates, bristles };
    m.validate()
        .map_err(|e| anyhow::anyhow!("printable model: {e}"))?;
    Ok(m)
}

/// `foxtail evaluate`: the objective of one design.
pub fn evaluate_cmd(file: &Path, json_out: bool) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let dir = file.parent().unwrap_or(Path::new("."));
    let (problem, values) =
        load_design(&text, &file.display().to_string(), dir).map_err(opt_error)?;
    let e: Evaluation = problem.full.evaluate_values(&values);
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
    let mut marks = Vec::new();
    let span = pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max)
        - pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let d = 0.01 * span.max(1e-6);
    for (x, y) in &pts {
        marks.extend([(x - d, *y), (x + d, *y), (f64::NAN, f64::NAN)]);
    }
    let lo = pts
        .iter()
        .map(|p| p.0.min(p.1))
        .fold(f64::INFINITY, f64::min);
    let hi = pts
        .iter()
        .map(|p| p.0.max(p.1))
        .fold(f64::NEG_INFINITY, f64::max);
    let (xl, yl) = match kind {
        "cycles" => (
            format!("objective over {long_cycles} cycles (mm per cycle)"),
            format!("objective over {} cycles", problem.config.objective.cycles),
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
    let series = [
        Series {
            label: "designs".into(),
            points: marks,
            color: series_color(0),
            dashed: false,
        },
        Series {
            label: "y = x".into(),
            points: vec![(lo, lo), (hi, hi)],
            color: RGBColor(120, 120, 120),
            dashed: true,
        },
    ];
    write_figure(&out.join(format!("{kind}.svg")), |p| {
        plot::line_svg(p, &title, &xl, &yl, &series)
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
