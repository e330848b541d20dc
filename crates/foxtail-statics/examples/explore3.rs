//! exploration
use foxtail_model::BristleSetup;
use foxtail_statics::newton::*;
use foxtail_statics::system::*;
use foxtail_statics::*;
fn main() {
    let setup = BristleSetup::table1();
    let st = StaticsSettings::default();
    let mut ws = NewtonWorkspace::default();
    let h = 14.4787e-3;
    let r = force_ratio_at_height(&setup, Ground::Rigid, h, None, &st, &mut ws).unwrap();
    let n = 10;
    let sys = EquilibriumSystem::new(
        &setup,
        NormalMode::Rigid { body_height_m: h },
        TangentialMode::Ratio(-0.4),
    );
    let mut z = r.neutral.angles_rad.clone();
    z.push(r.neutral.normal_force_n);
    let rep = newton_solve(&sys, &mut z, &mut ws, &st.newton);
    println!("{:?} z={:?}", rep, &z[n..]);
    let sysp = EquilibriumSystem::new(
        &setup,
        NormalMode::Penalty { body_height_m: h },
        TangentialMode::Ratio(-0.4),
    );
    let mut z = r.neutral.angles_rad.clone();
    let rep = newton_solve(&sysp, &mut z, &mut ws, &st.newton);
    println!("{:?}", rep);
}
