//! The bristle statics of the paper's section 3.1 and figure 6: the linkage-spring
//! model against beam theory, and the force ratio FR = N_backward / N_forward (the
//! paper's measure of frictional anisotropy) against body height, link count,
//! length, stiffness, reference angle and friction coefficient, with the critical
//! points located by bisection (`foxtail-statics`).

use foxtail_model::BristleSetupConfig;
use foxtail_statics::newton::{newton_solve, NewtonSettings};
use foxtail_statics::sweep::{linspace, sweep_1d, HeightSpec, SweepParam, SweepReport};
use foxtail_statics::system::{EquilibriumSystem, NormalMode, TangentialMode};
use foxtail_statics::{
    critical_height_m, force_ratio_at_height, reference_height_m, Branch, Ground, NewtonWorkspace,
    StaticsSettings,
};
use serde_json::json;

use crate::check::{fmt, monotone_fraction, Check};
use crate::config::{
    CantileverStudy, HeightSweepStudy, LandmarksStudy, LinkCountStudy, ParamSweepsStudy,
};
use crate::figure::{FigureSpec, LineSpec, PanelSpec, ShapesSpec, Table};
use crate::{PaperError, StudyOutput};

fn statics_err(what: &str) -> impl Fn(foxtail_statics::StaticsError) -> PaperError + '_ {
    move |source| PaperError::Statics {
        what: what.to_string(),
        source,
    }
}

fn ground_name(g: Ground) -> &'static str {
    match g {
        Ground::Penalty => "compliant",
        Ground::Rigid => "rigid",
    }
}

/// Figure 6: under the same small tip shear force P, the linkage-spring bristle
/// (eq. 3, 4) against the Euler-Bernoulli cantilever w(s) = P s^2 (3L - s) / (6 E I).
/// The bristle is Table 1's at theta_ref = 45 deg with gravity off, loaded by a dead
/// force normal to its rest axis; shapes are drawn in the beam's frame, normalised by
/// the beam's tip deflection P L^3 / (3 E I).
pub fn cantilever(
    s: &CantileverStudy,
    tick: &(dyn Fn() + Sync),
) -> Result<StudyOutput, PaperError> {
    let mut out = StudyOutput::default();
    let mut lines = Vec::new();
    let mut rows = Vec::new();
    let mut deviations = Vec::new();
    let settings = NewtonSettings {
        tolerance: 1e-13,
        max_iterations: 200,
        ..NewtonSettings::default()
    };
    // unit vectors of the beam frame: along the rest axis (root to tip) and along the load
    let axis = (-(0.5f64).sqrt(), -(0.5f64).sqrt());
    let load = (-(0.5f64).sqrt(), (0.5f64).sqrt());
    for &n in &s.link_counts {
        let mut c = BristleSetupConfig::table1();
        c.bristle.n_links = n as i64;
        c.bristle.theta_ref_deg = 45.0;
        c.environment.gravity_m_s2 = 0.0;
        let setup = c.resolve()?;
        let ei = setup.linkage.bending_stiffness_n_m2;
        let l = setup.geometry.length_m;
        let p = 3.0 * ei * s.tip_deflection_over_length / (l * l);
        let w_tip_beam = p * l.powi(3) / (3.0 * ei);
        // the dead load P along `load` has vertical part P / sqrt 2 and horizontal
        // part -P / sqrt 2 = -1 x the vertical (TangentialMode::Ratio(-1))
        let sys = EquilibriumSystem::new(
            &setup,
            NormalMode::Dead {
                normal_force_n: p / 2f64.sqrt(),
            },
            TangentialMode::Ratio(-1.0),
        )
        // a cantilever in free space: no wall for its joints to meet
        .with_joint_wall_contact(false);
        let mut z = vec![setup.geometry.theta_ref_rad; n];
        let mut ws = NewtonWorkspace::default();
        let rep = newton_solve(&sys, &mut z, &mut ws, &settings);
        if !rep.converged {
            return Err(PaperError::Missing(format!(
                "cantilever with {n} links: Newton did not converge (residual {:e})",
                rep.residual
            )));
        }
        let joints = setup.linkage.joint_positions_m(&z);
        let beam_w = |sv: f64| p * sv * sv * (3.0 * l - sv) / (6.0 * ei);
        let mut pts = Vec::new();
        for (k, (x, y)) in joints.iter().enumerate() {
            let sv = x * axis.0 + y * axis.1;
            let w = x * load.0 + y * load.1;
            pts.push((sv / l, w / w_tip_beam));
            rows.push(vec![
                n.to_string(),
                k.to_string(),
                format!("{:.9e}", sv / l),
                format!("{:.9e}", w / w_tip_beam),
                format!("{:.9e}", beam_w(sv) / w_tip_beam),
            ]);
        }
        // the largest gap between the chain (straight links between the joints) and
        // the beam's curve, anywhere along the length, over the beam's tip deflection
        let mut dev: f64 = 0.0;
        for i in 0..=400 {
            let u = i as f64 / 400.0;
            let k = pts.partition_point(|p| p.0 < u).clamp(1, pts.len() - 1);
            let (a, b) = (pts[k - 1], pts[k]);
            let w = a.1 + (b.1 - a.1) * ((u - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
            dev = dev.max((w - beam_w(u * l) / w_tip_beam).abs());
        }
        let tip_w = pts.last().map(|p| p.1).unwrap_or(f64::NAN);
        out.checks.push(Check::within(
            &format!("tip deflection / (P L^3 / 3EI), {n} links"),
            tip_w,
            1.0,
            s.tip_tolerance_rel,
            "",
        ));
        out.number(&format!("shape_deviation_{n}_links"), dev);
        deviations.push((n, dev));
        lines.push(LineSpec::solid(
            if n == 1 {
                "1 link".to_string()
            } else {
                format!("{n} links")
            },
            pts,
        ));
        tick();
    }
    let beam: Vec<(f64, f64)> = (0..=100)
        .map(|i| {
            let x = i as f64 / 100.0;
            (x, x * x * (3.0 - x) / 2.0)
        })
        .collect();
    lines.push(LineSpec::dashed("cantilever beam", beam));
    let falling = deviations.windows(2).all(|w| w[1].1 <= w[0].1);
    out.checks.push(Check::holds(
        "largest gap between the links and the beam's curve / beam tip deflection, by link count",
        falling,
        deviations
            .iter()
            .map(|(n, d)| format!("{n}: {:.2} %", 100.0 * d))
            .collect::<Vec<_>>()
            .join(", "),
        "the shapes approach the beam's as links are added",
        "falls as the link count rises",
    ));
    out.figures.push(FigureSpec {
        name: "deflection".into(),
        title: "Linkage-spring bristles against the cantilever beam under the same tip shear force"
            .into(),
        x_label: "position along the bristle s / L".into(),
        panels: vec![PanelSpec {
            title: "Transverse deflection, normalised by the beam's tip deflection P L^3 / 3EI"
                .into(),
            y_label: "w / w_tip,beam".into(),
            log_y: false,
            lines,
        }],
        markers: vec![],
    });
    out.tables.push(Table {
        name: "joints".into(),
        header: [
            "n_links",
            "joint",
            "s_over_l",
            "w_over_w_tip_beam",
            "beam_w_over_w_tip_beam",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    });
    Ok(out)
}

/// N_forward, N_backward and FR panels of one or more sweeps, one line per sweep.
fn force_panels(sweeps: &[(String, &SweepReport, bool)]) -> Vec<PanelSpec> {
    let mut normal = Vec::new();
    let mut ratio = Vec::new();
    for (label, r, dashed) in sweeps {
        let pts =
            |f: &dyn Fn(&foxtail_statics::sweep::SweepPoint) -> Option<f64>| -> Vec<(f64, f64)> {
                r.points
                    .iter()
                    .map(|p| (p.value, f(p).unwrap_or(f64::NAN)))
                    .collect()
            };
        let mk = |l: String, p: Vec<(f64, f64)>| LineSpec {
            label: l,
            points: p,
            dashed: *dashed,
        };
        normal.push(mk(
            format!("N backward, {label}"),
            pts(&|p| p.normal_force_backward_n),
        ));
        normal.push(mk(
            format!("N forward, {label}"),
            pts(&|p| p.normal_force_forward_n),
        ));
        ratio.push(mk(format!("FR, {label}"), pts(&|p| p.force_ratio)));
    }
    vec![
        PanelSpec {
            title: "Normal force when sliding".into(),
            y_label: "normal force N (N)".into(),
            log_y: false,
            lines: normal,
        },
        PanelSpec {
            title: "Force ratio FR = N_backward / N_forward".into(),
            y_label: "FR".into(),
            log_y: true,
            lines: ratio,
        },
    ]
}

fn sweep_table(name: &str, sweeps: &[(String, &SweepReport)]) -> Table {
    let mut rows = Vec::new();
    let o = |v: Option<f64>| v.map(|x| format!("{x:.9e}")).unwrap_or_default();
    let b = |v: Option<Branch>| {
        v.map(|x| {
            serde_json::to_value(x)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default()
        })
        .unwrap_or_default()
    };
    for (label, r) in sweeps {
        for p in &r.points {
            rows.push(vec![
                label.clone(),
                format!("{}", p.value),
                o(p.height_mm),
                o(p.normal_force_neutral_n),
                o(p.normal_force_forward_n),
                o(p.normal_force_backward_n),
                o(p.force_ratio),
                b(p.forward_branch),
                b(p.backward_branch),
                p.error.clone().unwrap_or_default(),
            ]);
        }
    }
    Table {
        name: name.into(),
        header: [
            "case",
            "value",
            "height_mm",
            "normal_neutral_n",
            "normal_forward_n",
            "normal_backward_n",
            "force_ratio",
            "forward_branch",
            "backward_branch",
            "error",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    }
}

/// The first located change of the backward branch into or out of `Buckled`.
fn buckling_change(r: &SweepReport) -> Option<f64> {
    r.critical
        .iter()
        .find(|c| c.from_branch == Branch::Buckled || c.to_branch == Branch::Buckled)
        .map(|c| c.value)
}

/// Figure 8: normal forces and FR against a fixed body height, on the compliant and
/// the rigid ground, with the critical height where backward sliding buckles.
pub fn height_sweep(
    s: &HeightSweepStudy,
    tick: &(dyn Fn() + Sync),
) -> Result<StudyOutput, PaperError> {
    let base = BristleSetupConfig::table1();
    let setup = base.resolve()?;
    let settings = StaticsSettings::default();
    let values = linspace(s.from_mm, s.to_mm, s.steps);
    let grounds = [Ground::Penalty, Ground::Rigid];
    let reports: Vec<SweepReport> = grounds
        .iter()
        .map(|&g| {
            sweep_1d(
                &base,
                SweepParam::HeightMm,
                &values,
                HeightSpec::FixedMm(s.from_mm),
                g,
                &settings,
                tick,
            )
        })
        .collect();
    let mut out = StudyOutput::default();
    let mut markers = Vec::new();
    let mut ws = NewtonWorkspace::default();
    for (g, r) in grounds.iter().zip(&reports) {
        let name = ground_name(*g);
        let crit = buckling_change(r).ok_or_else(|| {
            PaperError::Missing(format!(
                "{name} ground: the backward path does not change to the buckled branch between {} and {} mm",
                s.from_mm, s.to_mm
            ))
        })?;
        markers.push((crit, format!("critical, {name}: {crit:.3} mm")));
        out.number(&format!("critical_height_mm_{name}"), crit);
        let href = reference_height_m(&setup, *g, s.reference_force_n, &settings, &mut ws)
            .map_err(statics_err("reference height"))?
            * 1e3;
        out.number(&format!("reference_height_mm_{name}"), href);
        // the jump of the backward normal force across the critical height
        let below = r
            .points
            .iter()
            .rev()
            .find(|p| p.value < crit)
            .and_then(|p| p.normal_force_backward_n);
        let above = r
            .points
            .iter()
            .find(|p| p.value > crit)
            .and_then(|p| p.normal_force_backward_n);
        if let (Some(b), Some(a)) = (below, above) {
            out.checks.push(Check::at_least(
                &format!("N backward just below / just above the critical height, {name} ground"),
                b / a,
                s.min_normal_jump,
                "",
                "abrupt change of the normal force at the critical height (buckling)",
            ));
        }
        if *g == Ground::Rigid {
            out.checks.push(Check::within(
                "critical height, rigid ground",
                crit,
                s.paper_critical_height_mm,
                s.critical_tolerance_mm,
                "mm",
            ));
        } else {
            out.checks.push(Check::within(
                &format!(
                    "reference height (neutral N = {} N), compliant ground",
                    s.reference_force_n
                ),
                href,
                s.paper_reference_height_mm,
                s.reference_tolerance_mm,
                "mm",
            ));
        }
    }
    let labelled: Vec<(String, &SweepReport, bool)> = grounds
        .iter()
        .zip(&reports)
        .map(|(g, r)| {
            (
                format!("{} ground", ground_name(*g)),
                r,
                *g == Ground::Rigid,
            )
        })
        .collect();
    out.figures.push(FigureSpec {
        name: "forces".into(),
        title: "Normal forces and force ratio against body height (Table 1, 10 links)".into(),
        x_label: "body height y_B (mm)".into(),
        panels: force_panels(&labelled),
        markers,
    });
    out.tables.push(sweep_table(
        "sweep",
        &labelled
            .iter()
            .map(|(l, r, _)| (l.clone(), *r))
            .collect::<Vec<_>>(),
    ));
    branch_figures(s, &setup, &values, &settings, &mut out)?;
    Ok(out)
}

/// Figure 8b and 8c: the backward-sliding equilibria on the buckled and the
/// unbuckled branch (every one the branch search finds, the lowest-energy one of
/// each kind) with their normal force and total potential energy against height;
/// and the neutral, forward and backward shapes at the paper's 13.99 mm.
fn branch_figures(
    s: &HeightSweepStudy,
    setup: &foxtail_model::BristleSetup,
    values: &[f64],
    settings: &StaticsSettings,
    out: &mut StudyOutput,
) -> Result<(), PaperError> {
    use foxtail_statics::{equilibrium_report, LoadCase};
    let mut ws = NewtonWorkspace::default();
    let kinds = [
        (Branch::Unbuckled, "unbuckled"),
        (Branch::Buckled, "buckled (C)"),
    ];
    let mut normal: Vec<Vec<(f64, f64)>> = vec![Vec::new(); 2];
    let mut energy: Vec<Vec<(f64, f64)>> = vec![Vec::new(); 2];
    for &h in values {
        let rep = equilibrium_report(setup, Ground::Penalty, h * 1e-3, settings, &mut ws)
            .map_err(statics_err("branch search"))?;
        for (k, (b, _)) in kinds.iter().enumerate() {
            let best = rep
                .branches
                .iter()
                .filter(|e| e.case == LoadCase::Backward && e.branch == *b)
                .min_by(|x, y| x.energy_j.total_cmp(&y.energy_j));
            normal[k].push((h, best.map_or(f64::NAN, |e| e.normal_force_n)));
            energy[k].push((h, best.map_or(f64::NAN, |e| e.energy_j * 1e6)));
        }
    }
    let line = |k: usize, pts: &[(f64, f64)]| LineSpec::solid(kinds[k].1, pts.to_vec());
    out.figures.push(FigureSpec {
        name: "branches".into(),
        title: "Backward sliding on the buckled and the unbuckled branch (figure 8b)".into(),
        x_label: "body height y_B (mm)".into(),
        panels: vec![
            PanelSpec {
                title: "Normal force of each branch, compliant ground".into(),
                y_label: "normal force N (N)".into(),
                log_y: false,
                lines: (0..2).map(|k| line(k, &normal[k])).collect(),
            },
            PanelSpec {
                title: "Total potential energy of each branch".into(),
                y_label: "energy (uJ)".into(),
                log_y: false,
                lines: (0..2).map(|k| line(k, &energy[k])).collect(),
            },
        ],
        markers: vec![],
    });
    // figure 8c: the three shapes at the paper's height
    let h_m = s.paper_critical_height_mm * 1e-3;
    let fr = force_ratio_at_height(setup, Ground::Penalty, h_m, None, settings, &mut ws)
        .map_err(statics_err("shapes at the paper's critical height"))?;
    let mut shapes = Vec::new();
    for (label, eq) in [
        ("no movement", Some(&fr.neutral)),
        ("forward movement", fr.forward.equilibrium.as_ref()),
        ("backward movement", fr.backward.equilibrium.as_ref()),
    ] {
        if let Some(e) = eq {
            let pts = setup
                .linkage
                .joint_positions_m(&e.angles_rad)
                .iter()
                .map(|(x, y)| (x * 1e3, (h_m + y) * 1e3))
                .collect();
            shapes.push((format!("{label} ({})", branch_label(e.branch)), pts));
        }
    }
    out.shapes.push(ShapesSpec {
        name: "shapes".into(),
        title: format!(
            "Bristle shapes at y_B = {} mm, compliant ground (figure 8c)",
            s.paper_critical_height_mm
        ),
        shapes,
        ground_mm: setup.ground_height_m * 1e3,
    });
    Ok(())
}

fn branch_label(b: Branch) -> &'static str {
    match b {
        Branch::Unbuckled => "unbuckled",
        Branch::SShape => "S shape",
        Branch::Buckled => "buckled",
        Branch::NoContact => "no contact",
    }
}

/// Figure 9: FR against the number of links, at the heights where the neutral state
/// carries each reference force.
pub fn link_count(s: &LinkCountStudy, tick: &(dyn Fn() + Sync)) -> Result<StudyOutput, PaperError> {
    let base = BristleSetupConfig::table1();
    let settings = StaticsSettings::default();
    let values: Vec<f64> = (1..=s.max_links).map(|n| n as f64).collect();
    let reports: Vec<SweepReport> = s
        .reference_forces_n
        .iter()
        .map(|&f| {
            sweep_1d(
                &base,
                SweepParam::NLinks,
                &values,
                HeightSpec::ReferenceForceN(f),
                Ground::Penalty,
                &settings,
                tick,
            )
        })
        .collect();
    let mut out = StudyOutput::default();
    for (f, r) in s.reference_forces_n.iter().zip(&reports) {
        let fr = |n: usize| r.points.get(n - 1).and_then(|p| p.force_ratio);
        let last = fr(s.max_links).ok_or_else(|| {
            PaperError::Missing(format!(
                "FR with {} links at F_y = -{f} N did not converge",
                s.max_links
            ))
        })?;
        let mut worst: f64 = 0.0;
        for n in s.flat_from..=s.max_links {
            let v = fr(n).ok_or_else(|| {
                PaperError::Missing(format!(
                    "FR with {n} links at F_y = -{f} N did not converge"
                ))
            })?;
            worst = worst.max((v / last - 1.0).abs());
        }
        out.checks.push(Check::at_most(
            &format!(
                "largest |FR(n) / FR({}) - 1| for n >= {}, F_y = -{f} N",
                s.max_links, s.flat_from
            ),
            worst,
            s.flatness_limit,
            "",
            &format!("FR relatively constant from {} links on", s.flat_from),
        ));
        if let Some(one) = fr(1) {
            out.checks.push(Check::at_least(
                &format!("FR(1) / FR({}), F_y = -{f} N", s.max_links),
                one / last,
                1.0,
                "",
                "higher FR for the single-link bristle",
            ));
        }
        out.number(&format!("flatness_fy_{f}"), worst);
        out.number(&format!("fr_{}_links_fy_{f}", s.max_links), last);
    }
    let labelled: Vec<(String, &SweepReport, bool)> = s
        .reference_forces_n
        .iter()
        .zip(&reports)
        .enumerate()
        .map(|(i, (f, r))| (format!("F_y = -{f} N"), r, i > 0))
        .collect();
    out.figures.push(FigureSpec {
        name: "links".into(),
        title: "Normal forces and force ratio against the number of links".into(),
        x_label: "number of links n".into(),
        panels: force_panels(&labelled),
        markers: vec![],
    });
    out.tables.push(sweep_table(
        "sweep",
        &labelled
            .iter()
            .map(|(l, r, _)| (l.clone(), *r))
            .collect::<Vec<_>>(),
    ));
    Ok(out)
}

/// Figures 10 and 11: FR against length, stiffness ratio, reference angle and
/// friction coefficient, one at a time, each point at its reference height; the
/// critical angle is set against atan mu_k and the critical friction coefficient
/// against tan theta_ref (eq. 8).
pub fn param_sweeps(
    s: &ParamSweepsStudy,
    tick: &(dyn Fn() + Sync),
) -> Result<StudyOutput, PaperError> {
    let base = BristleSetupConfig::table1();
    let settings = StaticsSettings::default();
    let mut out = StudyOutput::default();
    for sw in &s.sweeps {
        let param = SweepParam::parse(&sw.param)
            .ok_or_else(|| PaperError::Missing(format!("unknown parameter {}", sw.param)))?;
        let values = linspace(sw.from, sw.to, sw.steps);
        let r = sweep_1d(
            &base,
            param,
            &values,
            HeightSpec::ReferenceForceN(s.reference_force_n),
            Ground::Penalty,
            &settings,
            tick,
        );
        let label = param.label();
        if let Some(trend) = &sw.fr_trend {
            let frs: Vec<f64> = r.points.iter().filter_map(|p| p.force_ratio).collect();
            let sign = if trend == "rising" { 1.0 } else { -1.0 };
            let frac = monotone_fraction(&frs, sign, 0.0);
            out.checks.push(Check::at_least(
                &format!("fraction of steps along which FR is {trend}, against {label}"),
                frac,
                sw.min_trend_fraction,
                "",
                &format!(
                    "FR {} as {} grows",
                    if sign > 0.0 { "rises" } else { "falls" },
                    label
                ),
            ));
            if let (Some(a), Some(b)) = (frs.first(), frs.last()) {
                out.number(&format!("fr_first_{}", sw.param), *a);
                out.number(&format!("fr_last_{}", sw.param), *b);
            }
        }
        let mut markers = Vec::new();
        if let Some(c) = &sw.critical {
            let found = buckling_change(&r).ok_or_else(|| {
                PaperError::Missing(format!(
                    "no change of the backward branch into or out of buckling between {} and {} ({label})",
                    sw.from, sw.to
                ))
            })?;
            let (target, what, unit) = if c == "atan_mu_k" {
                (
                    base.contact.mu_k.atan().to_degrees(),
                    "critical reference angle (paper: atan mu_k)",
                    "deg",
                )
            } else {
                (
                    base.bristle.theta_ref_deg.to_radians().tan(),
                    "critical friction coefficient (paper: tan theta_ref)",
                    "",
                )
            };
            out.checks.push(Check::within(
                what,
                found,
                target,
                sw.critical_tolerance,
                unit,
            ));
            out.number(&format!("critical_{}", sw.param), found);
            markers.push((found, format!("critical: {}", fmt(found, unit))));
        }
        out.figures.push(FigureSpec {
            name: sw.param.clone(),
            title: format!("Normal forces and force ratio against {label}"),
            x_label: label.to_string(),
            panels: force_panels(&[("Table 1".to_string(), &r, false)]),
            markers,
        });
        out.tables
            .push(sweep_table(&sw.param, &[("Table 1".to_string(), &r)]));
    }
    Ok(out)
}

/// The landmarks on the rigid and the compliant ground, side by side: reference
/// height, critical height, FR at the reference height, critical angle and critical
/// friction coefficient.
pub fn landmarks(s: &LandmarksStudy, tick: &(dyn Fn() + Sync)) -> Result<StudyOutput, PaperError> {
    let base = BristleSetupConfig::table1();
    let setup = base.resolve()?;
    let settings = StaticsSettings::default();
    let mut out = StudyOutput::default();
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for g in [Ground::Rigid, Ground::Penalty] {
        let mut ws = NewtonWorkspace::default();
        let href = reference_height_m(&setup, g, s.reference_force_n, &settings, &mut ws)
            .map_err(statics_err("reference height"))?;
        let fr = force_ratio_at_height(&setup, g, href, None, &settings, &mut ws)
            .map_err(statics_err("force ratio at the reference height"))?;
        let crit = critical_height_m(
            &setup,
            g,
            s.height_bracket_mm[0] * 1e-3,
            s.height_bracket_mm[1] * 1e-3,
            &settings,
            &mut ws,
        )
        .map_err(statics_err("critical height"))?
        .ok_or_else(|| PaperError::Missing("no critical height in the bracket".into()))?;
        let one = |param: SweepParam, br: [f64; 2]| -> Result<f64, PaperError> {
            let r = sweep_1d(
                &base,
                param,
                &br,
                HeightSpec::ReferenceForceN(s.reference_force_n),
                g,
                &settings,
                &|| {},
            );
            buckling_change(&r).ok_or_else(|| {
                PaperError::Missing(format!(
                    "no buckling change of {} in {:?}",
                    param.name(),
                    br
                ))
            })
        };
        let angle = one(SweepParam::ThetaRefDeg, s.theta_bracket_deg)?;
        let mu = one(SweepParam::MuK, s.mu_bracket)?;
        cols.push(vec![
            href * 1e3,
            crit.value * 1e3,
            fr.force_ratio.unwrap_or(f64::NAN),
            fr.backward.normal_force_n(),
            fr.forward.normal_force_n(),
            angle,
            mu,
        ]);
        let name = ground_name(g);
        for (k, v) in [
            "reference_height_mm",
            "critical_height_mm",
            "fr_at_reference",
            "normal_backward_n",
            "normal_forward_n",
            "critical_angle_deg",
            "critical_mu_k",
        ]
        .iter()
        .zip(cols.last().into_iter().flatten())
        {
            out.number(&format!("{k}_{name}"), *v);
        }
        tick();
    }
    let atan_mu = base.contact.mu_k.atan().to_degrees();
    let tan_theta = base.bristle.theta_ref_deg.to_radians().tan();
    out.checks.push(Check::within(
        "critical height, rigid ground",
        cols[0][1],
        s.paper_critical_height_mm,
        s.critical_tolerance_mm,
        "mm",
    ));
    out.checks.push(Check::within(
        "critical reference angle, rigid ground",
        cols[0][5],
        atan_mu,
        s.angle_tolerance_deg,
        "deg",
    ));
    out.checks.push(Check::within(
        "critical reference angle, compliant ground",
        cols[1][5],
        atan_mu,
        s.angle_tolerance_deg,
        "deg",
    ));
    out.checks.push(Check::within(
        "critical mu_k, rigid ground",
        cols[0][6],
        tan_theta,
        s.mu_tolerance,
        "",
    ));
    out.checks.push(Check::within(
        "critical mu_k, compliant ground",
        cols[1][6],
        tan_theta,
        s.mu_tolerance,
        "",
    ));
    let paper = [
        "about 14.5 mm".to_string(),
        format!("{} mm", s.paper_critical_height_mm),
        "high when buckled".into(),
        String::new(),
        String::new(),
        format!("atan {} = {atan_mu:.2} deg", base.contact.mu_k),
        format!("tan {} deg = {tan_theta:.4}", base.bristle.theta_ref_deg),
    ];
    let names = [
        ("reference height (neutral N = 0.001 N)", "mm"),
        ("critical height for backward buckling", "mm"),
        ("FR at the reference height", ""),
        ("N backward at the reference height", "N"),
        ("N forward at the reference height", "N"),
        ("critical reference angle (mu_k = 0.4)", "deg"),
        ("critical mu_k (theta_ref = 15 deg)", ""),
    ];
    out.tables.push(Table {
        name: "landmarks".into(),
        header: [
            "quantity",
            "rigid ground",
            "compliant ground (K_G = 1e4 N/m)",
            "paper",
        ]
        .map(String::from)
        .to_vec(),
        rows: names
            .iter()
            .enumerate()
            .map(|(i, (n, u))| {
                vec![
                    n.to_string(),
                    fmt(cols[0][i], u),
                    fmt(cols[1][i], u),
                    paper[i].clone(),
                ]
            })
            .collect(),
    });
    out.number("table", json!(out.tables[0].rows));
    Ok(out)
}
