use foxtail_model::BristleSetup;
use foxtail_statics::*;
fn main() {
    let setup = BristleSetup::table1();
    let st = StaticsSettings::default();
    let mut ws = NewtonWorkspace::default();
    let href = reference_height_m(&setup, Ground::Penalty, 0.001, &st, &mut ws).unwrap();
    println!("href = {:.5} mm", href * 1e3);
    for h in [href, 14.2e-3, 14.0e-3, 13.95e-3, 13.9e-3, 13.5e-3] {
        let t = std::time::Instant::now();
        let r = force_ratio_at_height(&setup, Ground::Penalty, h, None, &st, &mut ws).unwrap();
        let el = t.elapsed();
        println!("h={:.4} N0={:.5} fwd: {:?} N={:.5} br={:?} steps={} | bwd: {:?} N={:.5} br={:?} steps={} snaps={:?} travel={:.3}mm FR={:?} [{:?}] its={}",
          h*1e3, r.neutral.normal_force_n, r.forward.status, r.forward.normal_force_n(), r.forward.branch(), r.forward.steps,
          r.backward.status, r.backward.normal_force_n(), r.backward.branch(), r.backward.steps, r.backward.snaps.iter().map(|s| (s.travel_m*1e3, s.from_branch, s.to_branch)).collect::<Vec<_>>(), r.backward.travel_to_slip_m*1e3, r.force_ratio, el, r.forward.newton_iterations + r.backward.newton_iterations);
        if let Some(e) = &r.backward.equilibrium {
            println!(
                "   bwd stab {:?} angles {:?}",
                e.stability,
                e.angles_rad
                    .iter()
                    .map(|a| (a.to_degrees() * 10.0).round() / 10.0)
                    .collect::<Vec<_>>()
            );
        }
    }
}
