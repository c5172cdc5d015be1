use fmu_controller::control::*;
#[test]
fn dbg_case() {
    let mut mpc = Mpc::new(MpcParams { weight_r: 1.0, weight_s: 0.001, ..MpcParams::default() }, ModelParams::default(), 1e-3).unwrap();
    let cases = [
        MpcInput { x_p: 1.4551804423748545e-7, v_p: 0.00014551804423748544, p_l: 1000000.0, disturbance: 0.0, u_prev: 0.0, p_ref: 1000000.0, in_band: true },
        MpcInput { x_p: 4.061829052932805e-6, v_p: 0.00013628176529499326, p_l: 998263.9799691897, disturbance: 50366.310894110116, u_prev: 1.3987714359634523e-8, p_ref: 1000000.0, in_band: true },
    ];
    for inp in cases {
    let out = mpc.solve(&inp);
    eprintln!("{out:?} {:?} plan {:?}", mpc.qp_status(), mpc.plan());
    }
}
