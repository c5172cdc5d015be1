//! The condensed QP of one sample (module docs, "Prediction" and "Cost"): the step and
//! free responses, P and q, and through [`Rows`] the constraints, all scaled as the
//! solvers see them (module docs, "Scaling"). Allocated once, overwritten every sample.

use super::super::model::{ModelParams, PA_PER_BAR, discretize};
use super::super::qp::{DenseQp, dot};
use super::params::MpcParams;
use super::rows::{Rhs, Rows};

/// Smallest slack weight used: ρ = 0 would leave ε without cost and the QP without a
/// unique solution.
const MIN_RHO: f64 = 1e-6;

/// An input that has passed the finiteness checks, with the previous command clamped.
#[derive(Clone, Copy, Debug)]
pub(super) struct Checked {
    pub x_p: f64,
    pub v_p: f64,
    pub p_l: f64,
    pub disturbance: f64,
    pub u_prev: f64,
    pub acceleration: f64,
    pub p_ref: f64,
    pub in_band: bool,
    /// What the S term pulls toward, rpm.
    pub target: f64,
}

/// The QP's numbers for one sample, in the solvers' layout, plus the scratch they are
/// computed from.
#[derive(Clone, Debug)]
pub(super) struct QpData {
    /// Constraint row layout (and the horizons).
    pub rows: Rows,
    /// Upper-triangular CSC values of P (Clarabel's; `dense.h` is copied from them).
    pub p_vals: Vec<f64>,
    /// Step response s_n, bar per rpm, n = 0 … H_p (s_0 = 0).
    pub step: Vec<f64>,
    /// Free response f_i, bar, i = 0 … H_p (f_0 = the starting pressure).
    pub free: Vec<f64>,
    /// Reference at each predicted point, bar (index i − 1 for point i), written by
    /// [`Mpc::solve`](super::Mpc::solve) and [`Mpc::solve_previewed`](super::Mpc::solve_previewed).
    pub reference: Vec<f64>,
    /// Speed scale σ_u of the increments in the QP, rpm per unit (the rate limit).
    pub speed_scale: f64,
    /// Cost scale c_J: the QP's cost is J / c_J.
    pub cost_scale: f64,
    /// The QP, dense, for the active-set solver; its `c` and `b` are Clarabel's too.
    pub dense: DenseQp,
}

impl QpData {
    pub fn new(hp: usize, hc: usize, speed_scale: f64) -> Self {
        let rows = Rows::new(hp, hc);
        Self {
            rows,
            p_vals: Vec::with_capacity(hc * (hc + 1) / 2 + 2),
            step: vec![0.0; hp + 1],
            free: vec![0.0; hp + 1],
            reference: vec![0.0; hp],
            speed_scale,
            cost_scale: 1.0,
            dense: DenseQp::zeros(rows.variables(), rows.total),
        }
    }

    /// Control horizon H_c.
    pub fn hc(&self) -> usize {
        self.rows.hc
    }

    /// Computes prediction, cost and constraints for one sample (module docs).
    pub fn fill(&mut self, prm: &MpcParams, model: &ModelParams, ts: f64, s: &Checked) {
        let (hp, hc) = (self.rows.hp, self.rows.hc);
        let dm = discretize(model, s.x_p, ts);

        // Step response to one rpm, and free response with u held at u_{−1}.
        let mut w = dm.b / PA_PER_BAR;
        self.step[0] = 0.0;
        for n in 1..=hp {
            self.step[n] = self.step[n - 1] + w[2];
            w = dm.a * w;
        }
        // A constant acceleration a adds [T²/2, T, k T²/2] per sample (the pressure term
        // to first order in the leakage pole, whose a_l T is below 1e-3).
        let half_t2 = 0.5 * ts * ts;
        let accel = nalgebra::Vector3::new(half_t2, ts, dm.a[(2, 1)] / ts * half_t2) * s.acceleration;
        let mut x = nalgebra::Vector3::new(s.x_p, s.v_p, s.p_l);
        self.free[0] = s.p_l / PA_PER_BAR;
        for i in 1..=hp {
            x = dm.a * x + dm.b * s.u_prev + dm.e * s.disturbance + accel;
            self.free[i] = x[2] / PA_PER_BAR;
        }
        let reference = &self.reference;
        let step = &self.step;
        let free = &self.free;

        // Cost: P (upper triangle, column by column) and q, scaled (module docs).
        let (wq, wr, ws) = (prm.weight_q, prm.weight_r, prm.weight_s);
        let su = self.speed_scale;
        let cj = self.cost_scale;
        self.p_vals.clear();
        for l in 0..hc {
            for j in 0..=l {
                // Σ_{i=l+1}^{Hp} s_{i−j} s_{i−l}, over slices (no index checks in the loop).
                let acc = dot(&step[l + 1 - j..=hp - j], &step[1..=hp - l]);
                let mut v = wq * acc + ws * (hc - l) as f64;
                if j == l {
                    v += wr;
                }
                self.p_vals.push(v * su * su / cj);
            }
        }
        // Both slacks: the quadratic ρ (at least MIN_RHO, for a unique solution) and the
        // exact L1 weights on the linear term (module docs, "Soft output bounds").
        let rho = prm.weight_rho.max(MIN_RHO);
        self.p_vals.push(rho / cj);
        self.p_vals.push(rho / cj);
        for j in 0..hc {
            // Σ_{i=j+1}^{Hp} s_{i−j} (f_i − r_i).
            let acc: f64 = step[1..=hp - j]
                .iter()
                .zip(&free[j + 1..=hp])
                .zip(&reference[j..hp])
                .map(|((a, f), r)| a * (f - r))
                .sum();
            self.dense.c[j] = (wq * acc + ws * (hc - j) as f64 * (s.u_prev - s.target)) * su / cj;
        }
        self.dense.c[hc] = 0.5 * prm.weight_band_l1 / cj;
        self.dense.c[hc + 1] = 0.5 * prm.weight_hard / cj;

        // The dense copy of P (both triangles).
        let n = hc + 2;
        let dense = &mut self.dense;
        let mut at = 0;
        for l in 0..hc {
            for j in 0..=l {
                dense.h[j * n + l] = self.p_vals[at];
                dense.h[l * n + j] = self.p_vals[at];
                at += 1;
            }
        }
        dense.h[hc * n + hc] = self.p_vals[at];
        dense.h[(hc + 1) * n + hc + 1] = self.p_vals[at + 1];

        // Constraints: A by the one walk of the rows (Clarabel's CSC copy comes from the
        // same walk), then the right-hand sides.
        let rows = self.rows;
        rows.walk(step, su, dense);
        let rhs = Rhs {
            step,
            free,
            reference,
            speed_scale: su,
            u_prev: s.u_prev,
            p_now: s.p_ref / PA_PER_BAR,
            in_band: s.in_band,
        };
        rows.fill_rhs(prm, &rhs, &mut dense.b);
    }
}
