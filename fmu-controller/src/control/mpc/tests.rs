//! The QP's two copies against each other, and its size against the figures the
//! documentation quotes.

use super::super::{Controller, ControllerParams, Measurements, Strategy, discretize};
use super::clarabel::{a_matrix, p_matrix};
use crate::control::test_rng::Rng;
use super::*;

const TS: f64 = 1e-3;
const BAR: f64 = PA_PER_BAR;

/// The dense QP the active-set solver works on and the CSC matrices Clarabel gets (as
/// built for a fresh solver and as refreshed for an in-place update) hold the same
/// numbers, bit for bit, entry by entry, including the zeros outside the pattern.
fn assert_dense_equals_sparse(mpc: &Mpc, what: &str) {
    let data = &mpc.data;
    let dense = &data.dense;
    let (m, n) = (dense.m, dense.n);
    assert_eq!((m, n), (mpc.constraint_count(), mpc.variable_count()), "{what}");

    let a = a_matrix(data);
    assert_eq!((a.m, a.n), (m, n), "{what}: shape of A");
    let (mut sparse, mut given) = (vec![0.0; m * n], vec![false; m * n]);
    for col in 0..n {
        for k in a.colptr[col]..a.colptr[col + 1] {
            let row = a.rowval[k];
            assert!(!given[col * m + row], "{what}: A[{row}][{col}] given twice");
            given[col * m + row] = true;
            sparse[col * m + row] = a.nzval[k];
        }
    }
    for col in 0..n {
        for row in 0..m {
            let (d, s) = (dense.a[col * m + row], sparse[col * m + row]);
            assert_eq!(d.to_bits(), s.to_bits(), "{what}: A[{row}][{col}] is {d} dense, {s} sparse");
        }
    }
    // What an in-place update hands to Clarabel: the values in the pattern's order.
    let mut probe = Clarabel::new(data, 1).expect("a solver for this QP");
    assert_eq!(probe.updated_a_values(data), &a.nzval[..], "{what}: CSC values of an update");

    let p = p_matrix(data);
    assert_eq!((p.m, p.n), (n, n), "{what}: shape of P");
    let mut upper = vec![0.0; n * n];
    for col in 0..n {
        for k in p.colptr[col]..p.colptr[col + 1] {
            let row = p.rowval[k];
            assert!(row <= col, "{what}: P[{row}][{col}] below the diagonal");
            upper[row * n + col] = p.nzval[k];
        }
    }
    for r in 0..n {
        for c in 0..n {
            let s = upper[r.min(c) * n + r.max(c)];
            let d = dense.h[r * n + c];
            assert_eq!(d.to_bits(), s.to_bits(), "{what}: P[{r}][{c}] is {d} dense, {s} sparse");
        }
    }
}

/// Hand-made states: building from far below, in the band at the level (the hard lower
/// bound active), above the hard bound, an accelerating slide, a ramping reference and a
/// preview that steps within the horizon.
fn hand_made() -> Vec<(MpcInput, Option<Vec<f64>>)> {
    let base = MpcInput {
        x_p: 0.02,
        v_p: 0.02,
        p_l: 10.0 * BAR,
        disturbance: 0.0,
        acceleration: 0.0,
        u_prev: 650.0,
        p_ref: 100.0 * BAR,
        reference_rate: 0.0,
        in_band: false,
    };
    let step_preview: Vec<f64> = (1..=40).map(|i| if i < 12 { 100.0 * BAR } else { 150.0 * BAR }).collect();
    vec![
        (base, None),
        (MpcInput { p_l: 99.0 * BAR, u_prev: 610.0, in_band: true, disturbance: 2.0 * BAR, ..base }, None),
        (MpcInput { p_l: 110.0 * BAR, u_prev: 400.0, in_band: true, ..base }, None),
        (MpcInput { x_p: 0.15, v_p: 0.05, acceleration: -0.8, p_l: 60.0 * BAR, u_prev: 1400.0, ..base }, None),
        (MpcInput { p_l: 80.0 * BAR, reference_rate: 200.0 * BAR, ..base }, None),
        (MpcInput { p_l: 100.0 * BAR, u_prev: 607.0, in_band: true, ..base }, Some(step_preview)),
    ]
}

/// The same QP twice, over a short closed loop of each MPC strategy on the controller's
/// own model (one sample of delay, 0.3 bar of noise; a sinusoidal slide, reference steps
/// up and down, built-in preview on half the samples) and on hand-made states, at the
/// default horizons, at short ones and with Clarabel alone.
#[test]
fn dense_and_sparse_qps_are_equal_entry_by_entry() {
    let variants = [
        ("defaults", MpcParams::default()),
        ("H_p = 12, H_c = 4", MpcParams { prediction_horizon: 12, control_horizon: 4, ..MpcParams::default() }),
        ("H_p = H_c = 1", MpcParams { prediction_horizon: 1, control_horizon: 1, ..MpcParams::default() }),
        (
            "Clarabel alone, R = S = 0",
            MpcParams { qp_solver: QpSolver::Clarabel, weight_r: 0.0, weight_s: 0.0, ..MpcParams::default() },
        ),
    ];
    let mut checked = 0;
    for (name, mpc_params) in &variants {
        for (k, (input, preview)) in hand_made().into_iter().enumerate() {
            let mut mpc = Mpc::new(mpc_params.clone(), ModelParams::default(), TS).unwrap();
            match preview {
                Some(p) => mpc.solve_previewed(&input, &p),
                None => mpc.solve(&input),
            };
            assert_dense_equals_sparse(&mpc, &format!("{name}, hand-made state {k}"));
            checked += 1;
        }
        for strategy in [Strategy::Mpc, Strategy::EsoMpc] {
            let params = ControllerParams { strategy, mpc: mpc_params.clone(), ..ControllerParams::default() };
            let model = params.model.clone();
            let mut ctl = Controller::new(params).unwrap();
            let mut rng = Rng(5);
            let (mut x, mut p, mut u_applied) = (0.01, 10.0 * BAR, 650.0);
            let reference = |t: f64| match t {
                t if t < 0.02 => 10.0 * BAR,
                t if t < 0.2 => 100.0 * BAR,
                _ => 60.0 * BAR,
            };
            let measure = |x: f64, p: f64, u: f64, t: f64, rng: &mut Rng| Measurements {
                pressure_ref: reference(t),
                pressure: p + 0.3 * BAR * rng.normal(),
                position: x + 5e-6 * rng.normal(),
                pump_speed: u,
            };
            ctl.reset(&measure(x, p, u_applied, 0.0, &mut rng), u_applied);
            for k in 0..300 {
                let t = k as f64 * TS;
                let m = measure(x, p, u_applied, t, &mut rng);
                let c = if k % 2 == 0 {
                    let preview: Vec<f64> = (2..=32).map(|i| reference(t + i as f64 * TS)).collect();
                    ctl.sample_previewed(&m, &preview)
                } else {
                    ctl.sample(&m)
                };
                if k % 3 == 0 {
                    let what = format!("{strategy:?} with {name} at sample {k}");
                    assert_dense_equals_sparse(ctl.mpc(), &what);
                    checked += 1;
                }
                // The plant: the model itself, with a moving slide and the command of
                // the previous sample.
                let v = 0.02 + 0.01 * (30.0 * t).sin();
                let dm = discretize(&model, x, TS);
                let next = dm.a * nalgebra::Vector3::new(x, v, p) + dm.b * u_applied;
                (x, p) = (next[0], next[2].max(0.0));
                u_applied = c.pump_speed;
            }
        }
    }
    assert!(checked > 400, "{checked} QPs checked");
}

/// The figures the documentation quotes (this module's docs, `qp.rs`, the README, the
/// FMU's `documentation/index.html`) are these: change them together.
#[test]
fn qp_size_at_the_default_horizons() {
    assert_eq!((QP_VARIABLES, QP_ROWS), (7, 142));
    let mpc = Mpc::new(MpcParams::default(), ModelParams::default(), TS).unwrap();
    assert_eq!((mpc.variable_count(), mpc.constraint_count()), (QP_VARIABLES, QP_ROWS));
    assert_eq!((mpc.qp().n, mpc.qp().m), (QP_VARIABLES, QP_ROWS));
    // Every row has an entry, and every entry is inside the QP.
    let mut per_row = vec![0; QP_ROWS];
    let a = a_matrix(&mpc.data);
    for &row in &a.rowval {
        per_row[row] += 1;
    }
    assert!(per_row.iter().all(|&c| c > 0), "rows without entries: {per_row:?}");
}
