use fmu_controller::control::*;
#[test]
fn dbg_case() {
    let mut mpc = Mpc::new(MpcParams { weight_r: 1.0, weight_s: 0.001, ..MpcParams::default() }, ModelParams::default(), 1e-3).unwrap();
    let cases = [
MpcInput { x_p: 0.022518853717697768, v_p: 0.015486572081253735, p_l: 9672634.735884545, disturbance: 3773758.247077294, u_prev: 487.73850865568244, p_ref: 10000000.0, in_band: false }
    ];
    for inp in cases {
    let out = mpc.solve(&inp);
    eprintln!("{out:?} {:?} plan {:?}", mpc.qp_status(), mpc.plan());
    for i in 1..=30 { eprint!("{:.2} ", mpc.applied_upper_bound(i)/1e5); }
    }
}
