//! The bristle and robot dynamics of the paper's sections 3.2 and 4: backward
//! drags (figures 12 to 14), press and release (15 to 19) and the six locomotion
//! mechanisms (21 to 36), run from the bundled scenarios with `foxtail-dynamics`
//! (eq. 5, 6 with the contact law of eq. 1, 2), each checked against what the paper
//! says it shows.

use std::path::Path;

use foxtail_dynamics::scenario::LinearDof;
use foxtail_dynamics::sim::{simulate, travel_per_cycle_m, Sample};
use foxtail_statics::{force_ratio_at_height, Branch, Ground, NewtonWorkspace, StaticsSettings};
use rayon::prelude::*;
use serde_json::json;

use crate::check::{monotone_fraction, Check};
use crate::config::{
    BristleCountStudy, DragStudy, FrictionGroups, GaitCheck, GaitStudy, PressDepthStudy,
    PressReleaseStudy,
};
use crate::figure::{FigureSpec, LineSpec, PanelSpec, ShapesSpec, StripFrame, StripSpec, Table};
use crate::{PaperError, ScenarioRun, StudyOutput};

/// Load `file` (relative to `root`) with `sets`, resolve its static start and run it.
pub fn run_scenario(
    root: &Path,
    file: &str,
    sets: &[String],
    label: &str,
) -> Result<ScenarioRun, PaperError> {
    let scen_err = |source| PaperError::Scenario {
        file: file.to_string(),
        source,
    };
    let loaded = foxtail_scenario::load_file(&root.join(file), sets).map_err(scen_err)?;
    let sc = loaded.scenario;
    let resolved = foxtail_scenario::resolve(&sc).map_err(scen_err)?;
    let run = simulate(&resolved.built.model, &resolved.y0, &sc.simulation, |_| {});
    if let Some(e) = &run.error {
        return Err(PaperError::Simulation {
            file: file.to_string(),
            message: e.to_string(),
        });
    }
    Ok(ScenarioRun {
        label: label.to_string(),
        file: file.to_string(),
        scenario: sc,
        built: resolved.built,
        reference_root_height_m: resolved.reference_root_height_m,
        run,
    })
}

/// Run several scenarios in parallel, ticking after each.
fn run_all(
    root: &Path,
    jobs: &[(String, Vec<String>, String)],
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<ScenarioRun>, PaperError> {
    jobs.par_iter()
        .map(|(file, sets, label)| {
            let r = run_scenario(root, file, sets, label);
            tick();
            r
        })
        .collect()
}

/// The index of the sample nearest to `t_s`.
fn sample_at(samples: &[Sample], t_s: f64) -> usize {
    let k = samples.partition_point(|s| s.t_s < t_s);
    if k == 0 {
        0
    } else if k >= samples.len() {
        samples.len() - 1
    } else if (samples[k].t_s - t_s).abs() < (t_s - samples[k - 1].t_s).abs() {
        k
    } else {
        k - 1
    }
}

/// Mean travel per cycle over the cycles after the first (the first carries the
/// start transient), or the only cycle's; m.
pub fn steady_travel_m(per_cycle: &[f64]) -> Option<f64> {
    match per_cycle.len() {
        0 => None,
        1 => Some(per_cycle[0]),
        n => Some(per_cycle[1..].iter().sum::<f64>() / (n - 1) as f64),
    }
}

/// The link angles of a lower bristle from its joints (the statics' convention:
/// theta > 0 leans backward, link i runs from joint i to i + 1).
fn link_angles(joints: &[[f64; 2]]) -> Vec<f64> {
    joints
        .windows(2)
        .map(|w| (-(w[1][0] - w[0][0])).atan2(-(w[1][1] - w[0][1])))
        .collect()
}

fn branch_name(b: Branch) -> String {
    serde_json::to_value(b)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default()
}

fn per_bristle_lines(
    r: &ScenarioRun,
    f: &dyn Fn(&Sample, usize) -> f64,
    dashed: bool,
) -> Vec<LineSpec> {
    r.built
        .bristle_names
        .iter()
        .enumerate()
        .map(|(b, name)| LineSpec {
            label: name.clone(),
            points: r.run.samples.iter().map(|s| (s.t_s, f(s, b))).collect(),
            dashed,
        })
        .collect()
}

fn body_x_line(r: &ScenarioRun) -> LineSpec {
    LineSpec::solid(
        "x_B",
        r.run
            .samples
            .iter()
            .map(|s| (s.t_s, s.segments[0][0] * 1e3))
            .collect(),
    )
}

/// Shapes of every bristle at `n` evenly spaced samples.
fn shapes_of(r: &ScenarioRun, n: usize) -> Vec<(String, Vec<(f64, f64)>)> {
    let samples = &r.run.samples;
    let mut out = Vec::new();
    if samples.is_empty() {
        return out;
    }
    let n = n.min(samples.len());
    for k in 0..n {
        let idx = if n == 1 {
            0
        } else {
            k * (samples.len() - 1) / (n - 1)
        };
        let Some(y) = r.run.states.get(idx) else {
            continue;
        };
        for (b, pts) in r
            .built
            .model
            .bristle_shapes(samples[idx].t_s, y)
            .iter()
            .enumerate()
        {
            out.push((
                format!("t = {:.2} s {}", samples[idx].t_s, r.built.bristle_names[b]),
                pts.iter().map(|p| (p[0] * 1e3, p[1] * 1e3)).collect(),
            ));
        }
    }
    out
}

/// Figures 12 to 14: the body dragged backward at a fixed height. The sliding
/// normal force is set against the statics' backward sliding equilibrium at the same
/// height, and the bristle's shape (from its link angles) against the paper's: the
/// branch it slides on, and for figure 13 an S shape that snaps to a C.
pub fn drag(
    s: &DragStudy,
    root: &Path,
    tick: &(dyn Fn() + Sync),
) -> Result<StudyOutput, PaperError> {
    let r = run_scenario(root, &s.scenario, &[], "drag")?;
    tick();
    let mut out = StudyOutput::default();
    let samples = &r.run.samples;
    let last = samples
        .last()
        .ok_or_else(|| PaperError::Missing(format!("{}: no samples", s.scenario)))?;
    // the statics at the same height (the scenario's root height above the wall)
    let setup = r.scenario.bristle_setup_config(0).resolve()?;
    let h = r.reference_root_height_m.unwrap_or(r.built.q0[1]);
    let mut ws = NewtonWorkspace::default();
    let settings = StaticsSettings::default();
    let fr = force_ratio_at_height(&setup, Ground::Penalty, h, None, &settings, &mut ws).map_err(
        |source| PaperError::Statics {
            what: "backward sliding at the drag's height".into(),
            source,
        },
    )?;
    let n_dyn = last.tips[0].normal_force_n;
    let n_static = fr.backward.normal_force_n();
    out.checks.push(Check::within(
        "sliding normal force / statics' backward sliding normal force",
        n_dyn / n_static,
        1.0,
        s.normal_force_tolerance_rel,
        "",
    ));
    out.number("height_mm", h * 1e3);
    out.number("sliding_normal_force_n", n_dyn);
    out.number("statics_normal_force_n", n_static);
    // the shape along the run
    let branches: Vec<Branch> = samples
        .iter()
        .zip(&r.run.states)
        .map(|(smp, y)| {
            let shapes = r.built.model.bristle_shapes(smp.t_s, y);
            Branch::classify(&link_angles(&shapes[0]), 0.0, smp.tips[0].normal_force_n)
        })
        .collect();
    let final_branch = *branches.last().unwrap_or(&Branch::NoContact);
    let want = if s.sliding_branch == "buckled" {
        Branch::Buckled
    } else {
        Branch::Unbuckled
    };
    out.checks.push(Check::holds(
        "shape while sliding",
        final_branch == want,
        branch_name(final_branch),
        &s.sliding_branch,
        "the same branch",
    ));
    let first_c = branches.iter().position(|b| *b == Branch::Buckled);
    if s.s_to_c_snap {
        let first_s = branches.iter().position(|b| *b == Branch::SShape);
        let ok = matches!((first_s, first_c), (Some(a), Some(b)) if a < b);
        let ours = match (first_s, first_c) {
            (Some(a), Some(b)) => format!(
                "S from {:.2} s, C from {:.2} s",
                samples[a].t_s, samples[b].t_s
            ),
            (None, Some(b)) => format!("no S; C from {:.2} s", samples[b].t_s),
            _ => "no S to C change".into(),
        };
        out.checks.push(Check::holds(
            "the fold: S shape first, then C",
            ok,
            ours,
            "folds from its middle (S), then snaps to a C",
            "an S shape precedes the C",
        ));
        if let (Some(c), Some(snap)) = (first_c, fr.backward.snaps.first()) {
            // the statics' snap happens after `travel_m` of body travel
            let x0 = samples[0].segments[0][0];
            if let Some(k) = samples
                .iter()
                .position(|p| (p.segments[0][0] - x0).abs() >= snap.travel_m)
            {
                out.number("snap_time_s", samples[c].t_s);
                out.number("statics_snap_time_s", samples[k].t_s);
                out.checks.push(Check::within(
                    "time of the snap to C / the statics' (body travel at the fold)",
                    samples[c].t_s / samples[k].t_s,
                    1.0,
                    0.02,
                    "",
                ));
            }
        }
    }
    if let (Some(lim), Some(c)) = (s.tip_still_mm, first_c) {
        let x0 = samples[0].tips[0].tip_x_m;
        let moved = samples[..c]
            .iter()
            .map(|p| (p.tips[0].tip_x_m - x0).abs())
            .fold(0.0, f64::max)
            * 1e3;
        out.checks.push(Check::at_most(
            "tip travel before the bristle has folded over",
            moved,
            lim,
            "mm",
            "the bristle end remains stationary until complete buckling",
        ));
        out.number("tip_travel_before_fold_mm", moved);
        out.number("fold_time_s", samples[c].t_s);
    }
    // figures: forces, friction coefficient, positions (figure 12b)
    let t_series = |f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
        samples.iter().map(|p| (p.t_s, f(p))).collect()
    };
    out.figures.push(FigureSpec {
        name: "drag".into(),
        title: format!("Backward drag at y_B = {:.2} mm", h * 1e3),
        x_label: "time (s)".into(),
        panels: vec![
            PanelSpec {
                title: "Forces on the tip".into(),
                y_label: "force (N)".into(),
                log_y: false,
                lines: vec![
                    LineSpec::solid("normal force N", t_series(&|p| p.tips[0].normal_force_n)),
                    LineSpec::solid(
                        "friction force F_R",
                        t_series(&|p| p.tips[0].friction_force_n),
                    ),
                    LineSpec::dashed(
                        "statics: N backward sliding",
                        vec![(0.0, n_static), (last.t_s, n_static)],
                    ),
                ],
            },
            PanelSpec {
                title: "Friction coefficient".into(),
                y_label: "F_R / N".into(),
                log_y: false,
                lines: vec![LineSpec::solid(
                    "F_R / N",
                    t_series(&|p| {
                        if p.tips[0].normal_force_n > 1e-9 {
                            p.tips[0].friction_force_n / p.tips[0].normal_force_n
                        } else {
                            f64::NAN
                        }
                    }),
                )],
            },
            PanelSpec {
                title: "Body and tip x".into(),
                y_label: "x (mm)".into(),
                log_y: false,
                lines: vec![
                    LineSpec::solid("x_B", t_series(&|p| p.segments[0][0] * 1e3)),
                    LineSpec::solid("x_E", t_series(&|p| p.tips[0].tip_x_m * 1e3)),
                ],
            },
        ],
        markers: first_c
            .map(|c| vec![(samples[c].t_s, "C shape".to_string())])
            .unwrap_or_default(),
    });
    out.shapes.push(ShapesSpec {
        name: "shapes".into(),
        title: "Bristle shapes at evenly spaced times".into(),
        shapes: shapes_of(&r, 8),
        ground_mm: r.scenario.walls.lower_mm.eval(0.0).value,
    });
    out.number("steps", r.run.report.steps);
    out.number("wall_time_s", r.run.report.wall_time_s);
    out.number("simulated_s", r.run.report.t_end_s);
    out.runs.push(r);
    Ok(out)
}

fn net_x_m(samples: &[Sample]) -> f64 {
    match (samples.first(), samples.last()) {
        (Some(a), Some(b)) => b.segments[0][0] - a.segments[0][0],
        _ => f64::NAN,
    }
}

fn lengths_mm(r: &ScenarioRun) -> Vec<f64> {
    (0..r.built.bristle_names.len())
        .map(|b| r.scenario.bristle_setup_config(b).bristle.length_mm)
        .collect()
}

/// Figures 15 to 17: three bristles of 13, 15 and 17 mm pressed and released; the
/// paper's controls (identical bristles, one bristle) barely move.
pub fn press_release(
    s: &PressReleaseStudy,
    root: &Path,
    tick: &(dyn Fn() + Sync),
) -> Result<StudyOutput, PaperError> {
    let mut jobs = vec![(s.scenario.clone(), vec![], "graded".to_string())];
    for c in &s.controls {
        let label = Path::new(c)
            .file_stem()
            .map(|x| x.to_string_lossy().to_string())
            .unwrap_or_else(|| c.clone());
        jobs.push((c.clone(), vec![], label));
    }
    let runs = run_all(root, &jobs, tick)?;
    let mut out = StudyOutput::default();
    let g = &runs[0];
    let travel = net_x_m(&g.run.samples) * 1e3;
    out.checks.push(Check::at_least(
        "net forward travel of the graded bristles",
        travel,
        0.0,
        "mm",
        "the body moves forward",
    ));
    out.number("graded_travel_mm", travel);
    if let Some(p) = g.scenario.simulation.gait_period_s {
        let per: Vec<f64> = travel_per_cycle_m(&g.run.samples, p)
            .iter()
            .map(|v| v * 1e3)
            .collect();
        out.number("graded_travel_per_cycle_mm", json!(per));
    }
    for c in &runs[1..] {
        let t = net_x_m(&c.run.samples) * 1e3;
        out.checks.push(Check::at_most(
            &format!("|travel| of {} / graded travel", c.label),
            t.abs() / travel,
            s.control_max_fraction,
            "",
            "minimal translational motion of the body",
        ));
        out.number(&format!("{}_travel_mm", c.label), t);
    }
    // touch-down order (figure 15a): longest first
    let lens = lengths_mm(g);
    let mut touch: Vec<(f64, f64)> = Vec::new();
    for (b, &l) in lens.iter().enumerate() {
        let start_in_contact = g.run.samples[0].tips[b].normal_force_n > 0.0;
        let t = g
            .run
            .samples
            .iter()
            .position(|p| p.tips[b].normal_force_n > 0.0)
            .map(|k| g.run.samples[k].t_s);
        if let (Some(t), false) = (t, start_in_contact) {
            touch.push((l, t));
        }
    }
    let mut by_time = touch.clone();
    by_time.sort_by(|a, b| a.1.total_cmp(&b.1));
    let order_ok = by_time.len() == lens.len() && by_time.windows(2).all(|w| w[0].0 > w[1].0);
    out.checks.push(Check::holds(
        "order in which the tips touch down",
        order_ok,
        by_time
            .iter()
            .map(|(l, t)| format!("{l} mm at {t:.3} s"))
            .collect::<Vec<_>>()
            .join(", "),
        "the longest first, then the medium, then the shortest",
        "longest to shortest",
    ));
    // figures 16 and 17
    let press: Vec<(f64, f64)> = match &g.scenario.root.y {
        LinearDof::ForceN(p) => g
            .run
            .samples
            .iter()
            .map(|s| (s.t_s, p.eval(s.t_s).value))
            .collect(),
        _ => vec![],
    };
    let label_len = |mut v: Vec<LineSpec>| {
        for (l, len) in v.iter_mut().zip(&lens) {
            l.label = format!("{len} mm");
        }
        v
    };
    // tips first, so each length keeps its colour from the panels above
    let mut pos = label_len(per_bristle_lines(g, &|s, b| s.tips[b].tip_x_m * 1e3, true));
    pos.push(body_x_line(g));
    out.figures.push(FigureSpec {
        name: "press_release".into(),
        title: "Press and release of 13, 15 and 17 mm bristles (figures 16 and 17)".into(),
        x_label: "time (s)".into(),
        panels: vec![
            PanelSpec {
                title: "Pressing force".into(),
                y_label: "F_y (N)".into(),
                log_y: false,
                lines: vec![LineSpec::solid("F_y", press)],
            },
            PanelSpec {
                title: "Normal force on each tip".into(),
                y_label: "N (N)".into(),
                log_y: false,
                lines: label_len(per_bristle_lines(
                    g,
                    &|s, b| s.tips[b].normal_force_n,
                    false,
                )),
            },
            PanelSpec {
                title: "Friction force on each tip".into(),
                y_label: "F_R (N)".into(),
                log_y: false,
                lines: label_len(per_bristle_lines(
                    g,
                    &|s, b| s.tips[b].friction_force_n,
                    false,
                )),
            },
            PanelSpec {
                title: "Body height".into(),
                y_label: "y_B (mm)".into(),
                log_y: false,
                lines: vec![LineSpec::solid(
                    "y_B",
                    g.run
                        .samples
                        .iter()
                        .map(|s| (s.t_s, s.segments[0][1] * 1e3))
                        .collect(),
                )],
            },
            PanelSpec {
                title: "Body and tip x".into(),
                y_label: "x (mm)".into(),
                log_y: false,
                lines: pos,
            },
        ],
        markers: vec![],
    });
    out.strips.push(StripSpec::of_run(
        "strip",
        "Figure 15: pressing, then release".into(),
        0,
        &s.strip,
    ));
    out.runs = runs;
    Ok(out)
}

/// Figure 18: one bristle of each length pressed to several depths; the body's net
/// travel against the press depth.
pub fn press_depth(
    s: &PressDepthStudy,
    root: &Path,
    tick: &(dyn Fn() + Sync),
) -> Result<StudyOutput, PaperError> {
    let base = foxtail_scenario::load_file(&root.join(&s.scenario), &[])
        .map_err(|source| PaperError::Scenario {
            file: s.scenario.clone(),
            source,
        })?
        .scenario;
    let theta = base
        .bristle_setup_config(0)
        .bristle
        .theta_ref_deg
        .to_radians();
    let mut jobs = Vec::new();
    for &l in &s.lengths_mm {
        // the tip starts `start_gap_mm` above the ground
        let y = s.root_offset_mm + l * theta.cos() + s.start_gap_mm;
        for &f in &s.peak_forces_n {
            jobs.push((
                s.scenario.clone(),
                vec![
                    format!("bristles.0.length_mm={l}"),
                    format!("root.initial_y_mm={y:.3}"),
                    format!("simulation.duration_s={}", s.duration_s),
                    format!("root.y.force_n.pulse.peak={f}"),
                ],
                format!("L{l}_F{f}"),
            ));
        }
    }
    let runs = run_all(root, &jobs, tick)?;
    let mut out = StudyOutput::default();
    let mut lines = Vec::new();
    let mut rows = Vec::new();
    for (i, &l) in s.lengths_mm.iter().enumerate() {
        let mut pts = Vec::new();
        for (j, &f) in s.peak_forces_n.iter().enumerate() {
            let r = &runs[i * s.peak_forces_n.len() + j];
            let smp = &r.run.samples;
            let y0 = smp[0].segments[0][1];
            let lo = smp
                .iter()
                .map(|p| p.segments[0][1])
                .fold(f64::INFINITY, f64::min);
            let depth = (y0 - lo) * 1e3;
            let dx = net_x_m(smp) * 1e3;
            pts.push((depth, dx));
            rows.push(vec![
                format!("{l}"),
                format!("{f}"),
                format!("{depth:.6}"),
                format!("{dx:.6}"),
            ]);
        }
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let slopes: Vec<f64> = pts
            .windows(2)
            .map(|w| (w[1].1 - w[0].1) / (w[1].0 - w[0].0))
            .collect();
        let sign_change = slopes.windows(2).any(|w| w[0] * w[1] < 0.0);
        let mags: Vec<f64> = slopes.iter().map(|k| k.abs()).collect();
        let ratio = mags.iter().cloned().fold(0.0, f64::max)
            / mags
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min)
                .max(1e-300);
        out.checks.push(Check::holds(
            &format!("nonlinearity of travel against depth, {l} mm"),
            sign_change || ratio >= s.min_slope_ratio,
            if sign_change {
                "the slope changes sign".to_string()
            } else {
                format!("largest / smallest chord slope {ratio:.2}")
            },
            "nonlinear; the slope varies with depth",
            &format!(
                "slope changes sign, or varies by at least {}x",
                s.min_slope_ratio
            ),
        ));
        out.number(&format!("curve_{l}mm"), json!(pts));
        lines.push(LineSpec::solid(format!("{l} mm"), pts));
    }
    out.figures.push(FigureSpec {
        name: "depth".into(),
        title: "Body travel against press depth, one bristle (figure 18b)".into(),
        x_label: "press depth delta y_B (mm)".into(),
        panels: vec![PanelSpec {
            title: "Net body travel in one press-and-release".into(),
            y_label: "delta x_B (mm)".into(),
            log_y: false,
            lines,
        }],
        markers: vec![],
    });
    out.tables.push(Table {
        name: "runs".into(),
        header: ["length_mm", "peak_force_n", "press_depth_mm", "travel_mm"]
            .map(String::from)
            .to_vec(),
        rows,
    });
    // figure 18a: one bristle at rest and at the deepest point of each press, from
    // the same runs (the frames share one window, so the body's shift shows)
    let li = s.strip_length_index().unwrap_or(0);
    let nf = s.peak_forces_n.len();
    let kept: Vec<ScenarioRun> = runs.into_iter().skip(li * nf).take(nf).collect();
    let mut frames = Vec::new();
    for (j, (r, f)) in kept.iter().zip(&s.peak_forces_n).enumerate() {
        let smp = &r.run.samples;
        let Some(first) = smp.first() else { continue };
        if j == 0 {
            frames.push(StripFrame {
                run: j,
                t_s: first.t_s,
                caption: "at rest".into(),
            });
        }
        let deepest = smp
            .iter()
            .min_by(|a, b| a.segments[0][1].total_cmp(&b.segments[0][1]))
            .unwrap_or(first);
        frames.push(StripFrame {
            run: j,
            t_s: deepest.t_s,
            caption: format!(
                "{:.2} N: delta y_B {:.2} mm, delta x_B {:.2} mm",
                f.abs(),
                (first.segments[0][1] - deepest.segments[0][1]) * 1e3,
                (deepest.segments[0][0] - first.segments[0][0]) * 1e3
            ),
        });
    }
    out.strips.push(StripSpec {
        name: "strip".into(),
        title: format!(
            "Figure 18a: the {} mm bristle at the deepest point of each press (delta x_B so far; \
             the net travel after release is figure 18b)",
            s.lengths_mm[li]
        ),
        frames,
    });
    out.runs = kept;
    Ok(out)
}

/// Figure 19: 1 to 5 bristles from 13 to 17 mm, pressed and released once; the
/// forward travel of the longest bristle's tip.
pub fn bristle_count(
    s: &BristleCountStudy,
    root: &Path,
    tick: &(dyn Fn() + Sync),
) -> Result<StudyOutput, PaperError> {
    let jobs: Vec<_> = s
        .scenarios
        .iter()
        .enumerate()
        .map(|(i, f)| {
            (
                f.clone(),
                vec![format!("simulation.duration_s={}", s.duration_s)],
                format!("n{}", i + 1),
            )
        })
        .collect();
    let runs = run_all(root, &jobs, tick)?;
    let mut out = StudyOutput::default();
    let mut travel = Vec::new();
    let mut depth = Vec::new();
    let mut rows = Vec::new();
    for r in &runs {
        let lens = lengths_mm(r);
        let longest = (0..lens.len())
            .max_by(|a, b| lens[*a].total_cmp(&lens[*b]))
            .unwrap_or(0);
        let smp = &r.run.samples;
        let n = lens.len() as f64;
        let dx_e = (smp
            .last()
            .map(|p| p.tips[longest].tip_x_m)
            .unwrap_or(f64::NAN)
            - smp[0].tips[longest].tip_x_m)
            * 1e3;
        let lo = smp
            .iter()
            .map(|p| p.segments[0][1])
            .fold(f64::INFINITY, f64::min);
        let d = (smp[0].segments[0][1] - lo) * 1e3;
        travel.push((n, dx_e));
        depth.push((n, d));
        rows.push(vec![
            format!("{n}"),
            format!("{d:.6}"),
            format!("{dx_e:.6}"),
            format!("{:.6}", net_x_m(smp) * 1e3),
        ]);
    }
    let from_two: Vec<f64> = travel.iter().skip(1).map(|p| p.1).collect();
    let rising = monotone_fraction(&from_two, 1.0, 0.0);
    out.checks.push(Check::holds(
        "forward travel of the longest tip, 2 to 5 bristles",
        rising == 1.0,
        from_two
            .iter()
            .map(|v| format!("{v:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
            + " mm",
        "increases with the number of bristles",
        "rises at every step",
    ));
    let top = travel.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    out.checks.push(Check::at_most(
        "single-bristle travel / the largest travel",
        travel[0].1.abs() / top,
        s.single_max_fraction,
        "",
        "the single bristle shows no forward motion",
    ));
    out.number(
        "tip_travel_mm",
        json!(travel.iter().map(|p| p.1).collect::<Vec<_>>()),
    );
    out.number(
        "press_depth_mm",
        json!(depth.iter().map(|p| p.1).collect::<Vec<_>>()),
    );
    out.figures.push(FigureSpec {
        name: "count".into(),
        title: "Press depth and forward travel of the longest tip against the bristle count (figure 19)".into(),
        x_label: "number of bristles n_B".into(),
        panels: vec![PanelSpec {
            title: "One press and release".into(),
            y_label: "mm".into(),
            log_y: false,
            lines: vec![
                LineSpec::solid("forward travel of the longest tip x_E", travel),
                LineSpec::dashed("press depth", depth),
            ],
        }],
        markers: vec![],
    });
    out.tables.push(Table {
        name: "runs".into(),
        header: [
            "n_bristles",
            "press_depth_mm",
            "longest_tip_travel_mm",
            "body_travel_mm",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    });
    Ok(out)
}

/// The x of `what` in sample `s`: `body` (the first segment), a segment's name, or
/// `tip:<bristle name>`; m.
fn x_of(r: &ScenarioRun, what: &str, s: &Sample) -> Result<f64, PaperError> {
    if what == "body" {
        return Ok(s.segments[0][0]);
    }
    if let Some(name) = what.strip_prefix("tip:") {
        let b = r
            .built
            .bristle_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| PaperError::Missing(format!("{}: no bristle named `{name}`", r.file)))?;
        return Ok(s.tips[b].tip_x_m);
    }
    let i = r
        .built
        .model
        .segments
        .iter()
        .position(|g| g.name == what)
        .ok_or_else(|| {
            PaperError::Missing(format!(
                "{}: no segment named `{what}` (nor `body`, `tip:NAME`)",
                r.file
            ))
        })?;
    Ok(s.segments[i][0])
}

/// The summed tip friction of the named bristles at every sample, (t s, N).
fn group_friction(r: &ScenarioRun, names: &[String]) -> Result<Vec<(f64, f64)>, PaperError> {
    let idx = names
        .iter()
        .map(|n| {
            r.built
                .bristle_names
                .iter()
                .position(|b| b == n)
                .ok_or_else(|| PaperError::Missing(format!("{}: no bristle named `{n}`", r.file)))
        })
        .collect::<Result<Vec<usize>, PaperError>>()?;
    Ok(r.run
        .samples
        .iter()
        .map(|s| (s.t_s, idx.iter().map(|&b| s.tips[b].friction_force_n).sum()))
        .collect())
}

/// The time-mean of `pts` over `[t0, t1]` (trapezoids over the samples inside).
fn window_mean(pts: &[(f64, f64)], t0: f64, t1: f64) -> f64 {
    let inside: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|p| p.0 >= t0 - 1e-12 && p.0 <= t1 + 1e-12)
        .collect();
    let span = match (inside.first(), inside.last()) {
        (Some(a), Some(b)) if b.0 > a.0 => b.0 - a.0,
        _ => return f64::NAN,
    };
    inside
        .windows(2)
        .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
        .sum::<f64>()
        / span
}

/// Pearson's correlation coefficient of two equally sampled series.
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()) as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// Sign changes of `v`, each counted once the value passes `band` on the other
/// side of zero (so round-off near zero does not count).
fn sign_changes(v: &[f64], band: f64) -> usize {
    let mut sign = 0i8;
    let mut n = 0;
    for &x in v {
        let s = if x > band {
            1
        } else if x < -band {
            -1
        } else {
            0
        };
        if s != 0 {
            if sign != 0 && s != sign {
                n += 1;
            }
            sign = s;
        }
    }
    n
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// The section 4 robots: each run's travel per cycle and the paper's claims about
/// it (directions, ratios, which parts advance in which phase).
pub fn gait(
    s: &GaitStudy,
    root: &Path,
    tick: &(dyn Fn() + Sync),
) -> Result<StudyOutput, PaperError> {
    // the runs, then (with `compare_law`) each again under the other law, in the same
    // order: run i's comparison is compared[i]
    let mut jobs: Vec<_> = s
        .runs
        .iter()
        .map(|r| (r.scenario.clone(), vec![], r.label.clone()))
        .collect();
    if let Some(c) = &s.compare_law {
        jobs.extend(
            s.runs
                .iter()
                .map(|r| (r.scenario.clone(), c.sets.clone(), r.label.clone())),
        );
    }
    let mut runs = run_all(root, &jobs, tick)?;
    let compared: Vec<ScenarioRun> = runs.split_off(s.runs.len());
    let mut out = StudyOutput::default();
    let find = |l: &str| {
        runs.iter()
            .find(|r| r.label == l)
            .expect("validated run label")
    };
    let period = |r: &ScenarioRun| {
        r.scenario.simulation.gait_period_s.ok_or_else(|| {
            PaperError::Missing(format!(
                "{}: the scenario sets no simulation.gait_period_s",
                r.file
            ))
        })
    };
    let steady_mm = |r: &ScenarioRun| -> Result<f64, PaperError> {
        let per = travel_per_cycle_m(&r.run.samples, period(r)?);
        steady_travel_m(&per)
            .map(|v| v * 1e3)
            .ok_or_else(|| PaperError::Missing(format!("{}: no whole cycle", r.file)))
    };
    for (i, r) in runs.iter().enumerate() {
        let per: Vec<f64> = travel_per_cycle_m(&r.run.samples, period(r)?)
            .iter()
            .map(|v| v * 1e3)
            .collect();
        let rep = &r.run.report;
        let other = compared.get(i);
        let other_steady = other.map(steady_mm).transpose()?;
        out.number(
            &r.label,
            json!({
                "scenario": r.file,
                "travel_per_cycle_mm": per,
                "steady_travel_per_cycle_mm": steady_mm(r)?,
                "compare_law": s.compare_law.as_ref().map(|c| json!({
                    "label": c.label,
                    "sets": c.sets,
                    "steady_travel_per_cycle_mm": other_steady,
                    "wall_time_s": other.map(|o| o.run.report.wall_time_s),
                })),
                "contact_events": rep.contact_events,
                "steps": rep.steps,
                "wall_time_s": rep.wall_time_s,
                "simulated_s": rep.t_end_s,
                "mean_speed_mm_s": foxtail_dynamics::sim::mean_speed_m_s(&r.run.samples).map(|v| v * 1e3),
                "deepest_penetration_mm": foxtail_dynamics::sim::deepest_penetration_m(
                    &r.built.model,
                    &r.run.samples,
                    &r.run.states,
                )
                .into_iter()
                .fold(f64::NEG_INFINITY, f64::max)
                    * 1e3,
            }),
        );
    }
    for c in &s.checks {
        match c {
            GaitCheck::Travels { run, min_mm, paper } => {
                let r = find(run);
                out.checks.push(Check::at_least(
                    &format!("steady travel per cycle, {run}"),
                    steady_mm(r)?,
                    *min_mm,
                    "mm",
                    paper,
                ));
            }
            GaitCheck::TravelRatio {
                run,
                reference,
                lo,
                hi,
                paper,
            } => {
                let a = steady_mm(find(run))?;
                let b = steady_mm(find(reference))?;
                out.checks.push(Check::between(
                    &format!("|steady travel of {run}| / steady travel of {reference}"),
                    a.abs() / b,
                    *lo,
                    *hi,
                    "",
                    paper,
                ));
            }
            GaitCheck::Window {
                run,
                what,
                from_s,
                to_s,
                expect,
                threshold_mm,
                paper,
            } => {
                let r = find(run);
                let smp = &r.run.samples;
                let a = x_of(r, what, &smp[sample_at(smp, *from_s)])?;
                let b = x_of(r, what, &smp[sample_at(smp, *to_s)])?;
                let d = (b - a) * 1e3;
                let q = format!("x of {what} from {from_s} to {to_s} s, {run}");
                out.checks.push(match expect.as_str() {
                    "advances" => Check::at_least(&q, d, *threshold_mm, "mm", paper),
                    "retreats" => Check::at_most(&q, d, -threshold_mm, "mm", paper),
                    _ => Check::between(&q, d, -threshold_mm, *threshold_mm, "mm", paper),
                });
            }
            GaitCheck::RetreatFraction {
                run,
                cycle,
                t0_s,
                t1_s,
                t2_s,
                max_fraction,
                paper,
            } => {
                let r = find(run);
                let smp = &r.run.samples;
                let c0 = smp[0].t_s + *cycle as f64 * period(r)?;
                let x = |t: f64| smp[sample_at(smp, c0 + t)].segments[0][0];
                let adv = x(*t1_s) - x(*t0_s);
                let ret = x(*t1_s) - x(*t2_s);
                out.number(&format!("{run}_advance_mm"), adv * 1e3);
                out.number(&format!("{run}_retreat_mm"), ret * 1e3);
                out.checks.push(Check::at_most(
                    &format!(
                        "retreat {t1_s} to {t2_s} s / advance {t0_s} to {t1_s} s, cycle {}, {run}",
                        cycle + 1
                    ),
                    ret / adv,
                    *max_fraction,
                    "",
                    paper,
                ));
            }
            GaitCheck::Continuous {
                run,
                max_fraction,
                paper,
            } => {
                let r = find(run);
                let p = period(r)?;
                let smp = &r.run.samples;
                let t0 = smp[0].t_s;
                let mut worst: f64 = 0.0;
                let mut k = 1usize;
                while t0 + (k + 1) as f64 * p <= smp.last().map(|s| s.t_s).unwrap_or(0.0) + 1e-9 {
                    let a = sample_at(smp, t0 + k as f64 * p);
                    let b = sample_at(smp, t0 + (k + 1) as f64 * p);
                    let mut peak = f64::NEG_INFINITY;
                    for s in &smp[a..=b] {
                        peak = peak.max(s.segments[0][0]);
                        worst = worst.max(peak - s.segments[0][0]);
                    }
                    k += 1;
                }
                let steady = steady_mm(r)?;
                out.checks.push(Check::at_most(
                    &format!("largest backward excursion within a steady cycle / travel per cycle, {run}"),
                    worst * 1e3 / steady,
                    *max_fraction,
                    "",
                    paper,
                ));
            }
            GaitCheck::FrictionSign {
                run,
                group,
                from_s,
                to_s,
                expect,
                min_abs_n,
                paper,
            } => {
                let pts = group_friction(find(run), group_names(s, group))?;
                let m = window_mean(&pts, *from_s, *to_s);
                let q = format!("mean tip friction of {group} from {from_s} to {to_s} s, {run}");
                out.checks.push(if expect == "positive" {
                    Check::at_least(&q, m, *min_abs_n, "N", paper)
                } else {
                    Check::at_most(&q, m, -min_abs_n, "N", paper)
                });
            }
            GaitCheck::FrictionCorrelation {
                run,
                a,
                b,
                max_correlation,
                paper,
            } => {
                let r = find(run);
                let t_steady = r.run.samples[0].t_s + period(r)?;
                let steady = |g: &str| -> Result<Vec<f64>, PaperError> {
                    Ok(group_friction(r, group_names(s, g))?
                        .into_iter()
                        .filter(|p| p.0 >= t_steady)
                        .map(|p| p.1)
                        .collect())
                };
                out.checks.push(Check::at_most(
                    &format!(
                        "correlation of the tip friction of {a} and of {b}, steady cycles, {run}"
                    ),
                    correlation(&steady(a)?, &steady(b)?),
                    *max_correlation,
                    "",
                    paper,
                ));
            }
            GaitCheck::FrictionSignChanges {
                run,
                group,
                min_per_cycle,
                paper,
            } => {
                let r = find(run);
                let p = period(r)?;
                let t0 = r.run.samples[0].t_s;
                let t_end = r.run.samples.last().map(|x| x.t_s).unwrap_or(t0);
                let cycles = ((t_end - t0) / p + 1e-9).floor() - 1.0;
                let v: Vec<f64> = group_friction(r, group_names(s, group))?
                    .into_iter()
                    .filter(|x| x.0 >= t0 + p && x.0 <= t0 + (cycles + 1.0) * p + 1e-9)
                    .map(|x| x.1)
                    .collect();
                let peak = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                out.checks.push(Check::at_least(
                    &format!("sign changes of the tip friction of {group} per steady cycle, {run}"),
                    sign_changes(&v, 0.1 * peak) as f64 / cycles,
                    *min_per_cycle,
                    "",
                    paper,
                ));
            }
        }
    }
    if let Some(fg) = &s.friction_groups {
        friction_groups_figure(fg, find(&fg.run), period(find(&fg.run))?, &mut out)?;
    }
    if let Some(st) = &s.strip {
        let idx = runs.iter().position(|r| r.label == st.run).unwrap_or(0);
        out.strips.push(StripSpec::of_run(
            "strip",
            format!("Figure {}: the phases, from the same run", st.figure),
            idx,
            &st.frames,
        ));
    }
    out.runs = runs;
    Ok(out)
}

/// The bristles of friction group `label` (validated at load).
fn group_names<'a>(s: &'a GaitStudy, label: &str) -> &'a [String] {
    s.friction_groups
        .as_ref()
        .and_then(|fg| fg.groups.iter().find(|g| g.label == label))
        .map(|g| g.bristles.as_slice())
        .unwrap_or(&[])
}

/// Figures 31 and 34: the tip friction of each group against time, with the sum
/// over every tip (dashed) and the groups' steady-cycle mean and rms as numbers.
fn friction_groups_figure(
    fg: &FrictionGroups,
    r: &ScenarioRun,
    period_s: f64,
    out: &mut StudyOutput,
) -> Result<(), PaperError> {
    let t_steady = r.run.samples.first().map(|x| x.t_s).unwrap_or(0.0) + period_s;
    let steady = |pts: &[(f64, f64)]| -> Vec<f64> {
        pts.iter()
            .filter(|p| p.0 >= t_steady)
            .map(|p| p.1)
            .collect()
    };
    // drawn over the steady cycles the checks read (the first carries the start)
    let steady_pts = |pts: &[(f64, f64)]| -> Vec<(f64, f64)> {
        pts.iter().copied().filter(|p| p.0 >= t_steady).collect()
    };
    let mut lines = Vec::new();
    let mut numbers = serde_json::Map::new();
    let mut rows = Vec::new();
    for g in &fg.groups {
        let pts = group_friction(r, &g.bristles)?;
        let v = steady(&pts);
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        numbers.insert(
            g.label.clone(),
            json!({ "bristles": g.bristles, "steady_mean_n": mean, "steady_rms_n": rms(&v) }),
        );
        rows.push(vec![
            g.label.clone(),
            g.bristles.join(" "),
            format!("{mean:.6e}"),
            format!("{:.6e}", rms(&v)),
        ]);
        lines.push(LineSpec::solid(g.label.clone(), steady_pts(&pts)));
    }
    let all: Vec<String> = r.built.bristle_names.clone();
    let total = group_friction(r, &all)?;
    let tv = steady(&total);
    let group_rms: f64 = fg
        .groups
        .iter()
        .filter_map(|g| numbers.get(&g.label)?.get("steady_rms_n")?.as_f64())
        .sum();
    numbers.insert("all_tips_steady_rms_n".into(), json!(rms(&tv)));
    // the body's horizontal balance ties the groups together: with no other
    // horizontal load, their sum is the robot's inertia and its joints' friction
    numbers.insert(
        "all_tips_rms_over_sum_of_group_rms".into(),
        json!(rms(&tv) / group_rms),
    );
    rows.push(vec![
        "all tips".into(),
        all.join(" "),
        format!("{:.6e}", tv.iter().sum::<f64>() / tv.len().max(1) as f64),
        format!("{:.6e}", rms(&tv)),
    ]);
    lines.push(LineSpec::dashed("all tips (sum)", steady_pts(&total)));
    out.number("friction_groups", serde_json::Value::Object(numbers));
    out.figures.push(FigureSpec {
        name: "friction_groups".into(),
        title: format!(
            "Figure {}: tip friction by bristle index, upper and lower summed, steady cycles \
             of run {}",
            fg.figure, r.label
        ),
        x_label: "time (s)".into(),
        panels: vec![
            PanelSpec {
                title: format!(
                    "Figure {}: tip friction by bristle index, upper and lower summed",
                    fg.figure
                ),
                y_label: "F_R (N)".into(),
                log_y: false,
                lines,
            },
            PanelSpec {
                title: "Body x".into(),
                y_label: "x (mm)".into(),
                log_y: false,
                lines: vec![LineSpec {
                    points: steady_pts(&body_x_line(r).points),
                    ..body_x_line(r)
                }],
            },
        ],
        markers: vec![],
    });
    out.tables.push(Table {
        name: "friction_groups_steady".into(),
        header: ["group", "bristles", "steady_mean_n", "steady_rms_n"]
            .map(String::from)
            .to_vec(),
        rows,
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// sin over `cycles` periods of 2 s, `n` samples per period.
    fn sine(cycles: usize, n: usize, phase: f64) -> Vec<(f64, f64)> {
        (0..=cycles * n)
            .map(|k| {
                let t = 2.0 * k as f64 / n as f64;
                (t, (std::f64::consts::PI * t + phase).sin())
            })
            .collect()
    }

    #[test]
    fn window_mean_is_the_time_mean() {
        // mean of t over [1, 3] is 2; of sin(pi t) over half a period, 2 / pi
        let ramp: Vec<(f64, f64)> = (0..=400)
            .map(|k| (k as f64 * 0.01, k as f64 * 0.01))
            .collect();
        assert!((window_mean(&ramp, 1.0, 3.0) - 2.0).abs() < 1e-12);
        let s = sine(2, 2000, 0.0);
        assert!((window_mean(&s, 0.0, 1.0) - 2.0 / std::f64::consts::PI).abs() < 1e-6);
        assert!((window_mean(&s, 1.0, 2.0) + 2.0 / std::f64::consts::PI).abs() < 1e-6);
        assert!(window_mean(&s, 10.0, 11.0).is_nan());
    }

    #[test]
    fn correlation_of_opposite_and_quarter_shifted_sines() {
        let a: Vec<f64> = sine(3, 400, 0.0).iter().map(|p| p.1).collect();
        let b: Vec<f64> = a.iter().map(|x| -0.3 * x).collect();
        let c: Vec<f64> = sine(3, 400, std::f64::consts::FRAC_PI_2)
            .iter()
            .map(|p| p.1)
            .collect();
        assert!((correlation(&a, &b) + 1.0).abs() < 1e-12);
        assert!((correlation(&a, &a) - 1.0).abs() < 1e-12);
        assert!(correlation(&a, &c).abs() < 1e-2);
    }

    #[test]
    fn sign_changes_count_crossings_past_the_band() {
        // sin(pi t) from 0 to 6 s crosses zero at 1, 2, 3, 4, 5 s
        let v: Vec<f64> = sine(3, 400, 0.01).iter().map(|p| p.1).collect();
        assert_eq!(sign_changes(&v, 0.1), 5);
        // round-off chatter inside the band does not count
        let chatter: Vec<f64> = (0..100)
            .map(|k| if k % 2 == 0 { 1e-9 } else { -1e-9 })
            .collect();
        assert_eq!(sign_changes(&chatter, 1e-6), 0);
        assert_eq!(sign_changes(&chatter, 0.0), 99);
    }
}
