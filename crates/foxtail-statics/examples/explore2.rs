//! exploration
use foxtail_model::config::BristleSetupConfig;
use foxtail_statics::sweep::*;
use foxtail_statics::*;
fn main() {
    let base = BristleSetupConfig::table1();
    let st = StaticsSettings::default();
    let spec = HeightSpec::ReferenceForceN(0.001);
    for (param, vals) in [
        (SweepParam::ThetaRefDeg, linspace(5.0, 40.0, 8)),
        (SweepParam::MuK, linspace(0.1, 0.8, 8)),
        (SweepParam::NLinks, linspace(1.0, 12.0, 12)),
        (SweepParam::LengthMm, linspace(10.0, 20.0, 6)),
        (SweepParam::StiffnessRatio, linspace(0.5, 2.0, 4)),
        (SweepParam::HeightMm, linspace(13.5, 14.45, 5)),
    ] {
        let t = std::time::Instant::now();
        let r = sweep_1d(&base, param, &vals, spec, Ground::Penalty, &st, &|| {});
        println!("{:?} ({:?})", param, t.elapsed());
        for p in &r.points {
            println!(
                "  {:8.4} h={:?} Nf={:?} Nb={:?} FR={:?} {:?} {:?}",
                p.value,
                p.height_mm,
                p.normal_force_forward_n,
                p.normal_force_backward_n,
                p.force_ratio,
                p.backward_branch,
                p.error
            );
        }
        println!("  critical {:?}", r.critical);
    }
    let mut ws = NewtonWorkspace::default();
    let setup = base.resolve().unwrap();
    for g in [Ground::Penalty, Ground::Rigid] {
        let c = critical_height_m(&setup, g, 13.8e-3, 14.2e-3, &st, &mut ws);
        println!("critical {:?}: {:?}", g, c);
        let h = reference_height_m(&setup, g, 0.001, &st, &mut ws).unwrap();
        let r = force_ratio_at_height(&setup, g, h, None, &st, &mut ws).unwrap();
        println!(
            "ref {:?}: {:.5} FR {:?} Nf {} Nb {}",
            g,
            h * 1e3,
            r.force_ratio,
            r.forward.normal_force_n(),
            r.backward.normal_force_n()
        );
    }
}
