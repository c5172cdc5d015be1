//! A dense dual active-set solver for small, strictly convex quadratic programs
//!
//! ```text
//! minimize ½ zᵀ H z + cᵀ z   subject to   A z ≤ b
//! ```
//!
//! with `H` symmetric positive definite, after Goldfarb and Idnani (1983). The MPC's
//! condensed QP has only H_c + 2 = 7 variables ([`QP_VARIABLES`]: the increments and two
//! slacks) but 142 rows ([`QP_ROWS`]) at the default horizons, of which at most a few are
//! active; an interior-point method pays for every row on every iteration, this method
//! only for the rows it adds to its working set.
//!
//! **Method.** It starts from the unconstrained minimum `z = −H⁻¹ c` with an empty active
//! set and keeps the iterate optimal for the constraints in the set (dual feasible).
//! Each outer step picks the most violated row `p` (by its slack over its row norm) and
//! moves toward satisfying it, along the direction that keeps the active rows satisfied
//! with equality:
//!
//! ```text
//! H = L Lᵀ,   J = L⁻ᵀ Q   (Q orthogonal),   Jᵀ N = [R; 0]   (N = active rows' normals)
//! d = Jᵀ n_p,   primal step  Δz = J₂ d₂,   dual step  r = R⁻¹ d₁
//! ```
//!
//! (`J₁`, `J₂` are the first `q` and remaining columns of `J`, `q` the active count).
//! Moving by `t` changes `z` by `t Δz`, the active multipliers by `−t r` and row p's own
//! multiplier by `+t`. The step is the smaller of the full step, which makes row p
//! active, and the partial step at which an active multiplier reaches zero, which drops
//! that row instead. If neither bounds the step the QP is infeasible. Adding and dropping
//! rows update `J` and `R` by Givens rotations, so no factorization is repeated.
//!
//! **Cost.** Each step is `O(n²)` plus `O(m n)` to find the next violated row; for the
//! MPC (n = 7, m = 142) a solve of a few steps is a few microseconds. A is stored by
//! columns so that all slacks `b − A z` are computed as n column updates, which the
//! compiler vectorizes (by rows it was a chain of short dot products, 5× the
//! instructions). Nothing is allocated after construction.
//!
//! [`QP_VARIABLES`]: super::mpc::QP_VARIABLES
//! [`QP_ROWS`]: super::mpc::QP_ROWS

/// Relative size below which the primal step `Δz` counts as zero (row p is linearly
/// dependent on the active rows): `‖d₂‖² ≤ DEPENDENT · ‖d‖²`.
const DEPENDENT: f64 = 1e-14;

/// A row counts as violated when its slack is below `−FEASIBILITY (|b_i| + ‖a_i‖ ‖z‖∞)`,
/// relative to the row's own scale, so that scaling a row does not change the answer.
const FEASIBILITY: f64 = 1e-9;

/// A Cholesky pivot below this fraction of its diagonal entry of H means H is too
/// close to singular for this method's accuracy (condition number beyond ≈ 1e11); the
/// solve reports `NotConvex` and leaves the QP to a more careful solver.
const PIVOT_FLOOR: f64 = 1e-11;

/// Why a solve did not return a solution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpFailure {
    /// H is not positive definite (its Cholesky factorization failed).
    NotConvex,
    /// A violated row can be neither reached nor traded for an active one.
    Infeasible,
    /// The step limit was reached (only with badly conditioned data).
    IterationLimit,
    /// The data or an iterate is not finite.
    NonFinite,
}

/// The QP's data, dense, sized once for `n` variables and `m` rows.
#[derive(Clone, Debug)]
pub struct DenseQp {
    /// Number of variables.
    pub n: usize,
    /// Number of inequality rows.
    pub m: usize,
    /// Hessian `H` (n × n, both triangles).
    pub h: Vec<f64>,
    /// Linear cost `c` (n).
    pub c: Vec<f64>,
    /// Constraint matrix `A` (m × n) by columns: `A_ik` is `a[k * m + i]`.
    pub a: Vec<f64>,
    /// Right-hand side `b` (m).
    pub b: Vec<f64>,
}

impl DenseQp {
    /// A QP of `n` variables and `m` rows with all data zero.
    pub fn zeros(n: usize, m: usize) -> Self {
        Self { n, m, h: vec![0.0; n * n], c: vec![0.0; n], a: vec![0.0; m * n], b: vec![0.0; m] }
    }

    /// Sets `A_ik`.
    pub fn set_a(&mut self, i: usize, k: usize, v: f64) {
        self.a[k * self.m + i] = v;
    }

    /// Row `i` of A, written into `out` (length n).
    pub fn row_into(&self, i: usize, out: &mut [f64]) {
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.a[k * self.m + i];
        }
    }

    /// `a_iᵀ z`.
    pub fn row_dot(&self, i: usize, z: &[f64]) -> f64 {
        z.iter().enumerate().map(|(k, zk)| self.a[k * self.m + i] * zk).sum()
    }

    /// The cost `½ zᵀ H z + cᵀ z`.
    pub fn cost(&self, z: &[f64]) -> f64 {
        let n = self.n;
        let mut quad = 0.0;
        for i in 0..n {
            let hz: f64 = (0..n).map(|k| self.h[i * n + k] * z[k]).sum();
            quad += z[i] * hz;
        }
        0.5 * quad + dot(&self.c, z)
    }

    /// The largest violation `max(0, a_iᵀ z − b_i)` over all rows; infinite when a row
    /// cannot be evaluated (a NaN anywhere), so that such a point never passes a check.
    pub fn max_violation(&self, z: &[f64]) -> f64 {
        (0..self.m)
            .map(|i| self.row_dot(i, z) - self.b[i])
            .fold(0.0, |worst, v| if v.is_nan() { f64::INFINITY } else { worst.max(v) })
    }
}

/// `xᵀ y`.
pub fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// A Givens rotation `(c, s)` with `c·x + s·y = hypot(x, y)` and `−s·x + c·y = 0`.
fn givens(x: f64, y: f64) -> (f64, f64, f64) {
    let h = x.hypot(y);
    if h == 0.0 { (1.0, 0.0, 0.0) } else { (x / h, y / h, h) }
}

/// The solver's workspace, allocated once for a problem size.
#[derive(Clone, Debug)]
pub struct ActiveSetSolver {
    n: usize,
    m: usize,
    max_steps: usize,
    /// `J` (n × n, row-major).
    j: Vec<f64>,
    /// `R` (n × n, row-major, upper triangular in its first `q` columns).
    r: Vec<f64>,
    /// The iterate, then the solution.
    z: Vec<f64>,
    /// Active row indices, in the order of R's columns.
    active: Vec<usize>,
    /// Multipliers of the active rows.
    multipliers: Vec<f64>,
    /// Whether each row is active.
    is_active: Vec<bool>,
    /// Slacks `b − A z` of every row at the current iterate.
    slack: Vec<f64>,
    /// Norms of A's rows, computed when first needed in a solve (negative: not yet).
    row_norm: Vec<f64>,
    /// The normal (row of A) of the row being added.
    normal: Vec<f64>,
    d: Vec<f64>,
    step_z: Vec<f64>,
    step_u: Vec<f64>,
    steps: usize,
}

impl ActiveSetSolver {
    /// A workspace for `n` variables and `m` rows; `max_steps` bounds the add/drop steps
    /// of one solve.
    pub fn new(n: usize, m: usize, max_steps: usize) -> Self {
        Self {
            n,
            m,
            max_steps,
            j: vec![0.0; n * n],
            r: vec![0.0; n * n],
            z: vec![0.0; n],
            active: Vec::with_capacity(n),
            multipliers: Vec::with_capacity(n),
            is_active: vec![false; m],
            slack: vec![0.0; m],
            row_norm: vec![0.0; m],
            normal: vec![0.0; n],
            d: vec![0.0; n],
            step_z: vec![0.0; n],
            step_u: vec![0.0; n],
            steps: 0,
        }
    }

    /// The solution of the last successful solve.
    pub fn solution(&self) -> &[f64] {
        &self.z
    }

    /// Add and drop steps taken by the last solve.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The rows active at the solution of the last solve.
    pub fn active_rows(&self) -> &[usize] {
        &self.active
    }

    /// The multipliers `λ ≥ 0` of [`active_rows`](Self::active_rows), in that order:
    /// at the solution `H z + c + Σ λ_i a_i = 0` over the active rows.
    pub fn multipliers(&self) -> &[f64] {
        &self.multipliers
    }

    /// Solves `qp`, which must have the size the workspace was built for.
    pub fn solve(&mut self, qp: &DenseQp) -> Result<(), QpFailure> {
        assert!(qp.n == self.n && qp.m == self.m, "QP of size {}×{} given to a {}×{} workspace", qp.m, qp.n, self.m, self.n);
        self.steps = 0;
        self.active.clear();
        self.multipliers.clear();
        self.is_active.fill(false);
        self.factor(&qp.h)?;
        self.unconstrained_minimum(&qp.c);
        // Non-finite data (H, c, A or b) shows as a non-finite slack in
        // `most_violated`, or, without rows, as a non-finite z below.
        self.row_norm.fill(-1.0);
        while let Some(p) = self.most_violated(qp)? {
            qp.row_into(p, &mut self.normal);
            self.satisfy(qp, p)?;
        }
        if !self.z.iter().all(|x| x.is_finite()) {
            return Err(QpFailure::NonFinite);
        }
        Ok(())
    }

    /// `H = L Lᵀ` and `J = L⁻ᵀ` (upper triangular).
    fn factor(&mut self, h: &[f64]) -> Result<(), QpFailure> {
        let n = self.n;
        // L into `r` as scratch (lower triangle, row-major).
        let l = &mut self.r;
        l.fill(0.0);
        for i in 0..n {
            for k in 0..=i {
                let mut s = h[i * n + k];
                for t in 0..k {
                    s -= l[i * n + t] * l[k * n + t];
                }
                if i == k {
                    if !(s > PIVOT_FLOOR * h[i * n + i] && s.is_finite()) {
                        return Err(QpFailure::NotConvex);
                    }
                    l[i * n + i] = s.sqrt();
                } else {
                    l[i * n + k] = s / l[k * n + k];
                }
            }
        }
        // Column k of L⁻¹ by forward substitution; J = (L⁻¹)ᵀ, so J[k][i] = (L⁻¹)[i][k].
        let j = &mut self.j;
        j.fill(0.0);
        for k in 0..n {
            for i in k..n {
                let mut s = if i == k { 1.0 } else { 0.0 };
                for t in k..i {
                    s -= l[i * n + t] * j[k * n + t];
                }
                j[k * n + i] = s / l[i * n + i];
            }
        }
        l.fill(0.0);
        Ok(())
    }

    /// `z = −J Jᵀ c = −H⁻¹ c`.
    fn unconstrained_minimum(&mut self, c: &[f64]) {
        let n = self.n;
        for k in 0..n {
            self.d[k] = (0..n).map(|i| self.j[i * n + k] * c[i]).sum();
        }
        for i in 0..n {
            self.z[i] = -(0..n).map(|k| self.j[i * n + k] * self.d[k]).sum::<f64>();
        }
    }

    /// `‖a_i‖`, computed once per solve and only for rows that come close to being
    /// violated; a row so small that the sum of squares underflows gets its largest
    /// entry instead.
    fn row_norm(&mut self, qp: &DenseQp, i: usize) -> f64 {
        if self.row_norm[i] < 0.0 {
            let entry = |k: usize| qp.a[k * self.m + i];
            let norm = (0..self.n).map(|k| entry(k) * entry(k)).sum::<f64>().sqrt();
            self.row_norm[i] = if norm > 0.0 { norm } else { (0..self.n).map(|k| entry(k).abs()).fold(0.0, f64::max) };
        }
        self.row_norm[i]
    }

    /// The inactive row with the most negative slack per row norm, if any is violated.
    fn most_violated(&mut self, qp: &DenseQp) -> Result<Option<usize>, QpFailure> {
        if self.m == 0 {
            return Ok(None);
        }
        self.slack.copy_from_slice(&qp.b);
        for (column, &zk) in qp.a.chunks_exact(self.m).zip(&self.z) {
            for (s, a) in self.slack.iter_mut().zip(column) {
                *s -= a * zk;
            }
        }
        let z_max = self.z.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let mut worst = 0.0;
        let mut pick = None;
        for i in 0..self.m {
            let (slack, b) = (self.slack[i], qp.b[i]);
            // Most rows have a positive slack and need no norm. A NaN slack fails the
            // comparison, an infinite one passes it.
            if slack >= 0.0 || self.is_active[i] {
                if slack == f64::INFINITY {
                    return Err(QpFailure::NonFinite);
                }
                continue;
            }
            if slack.is_nan() || slack == f64::NEG_INFINITY {
                return Err(QpFailure::NonFinite);
            }
            let norm = self.row_norm(qp, i);
            if slack >= -FEASIBILITY * (b.abs() + norm * z_max) {
                continue;
            }
            if norm == 0.0 {
                // 0 ≤ b < 0: no z satisfies this row.
                return Err(QpFailure::Infeasible);
            }
            let scaled = slack / norm;
            if scaled < worst {
                worst = scaled;
                pick = Some(i);
            }
        }
        Ok(pick)
    }

    /// Steps until row `p` is active, dropping active rows on the way as needed.
    fn satisfy(&mut self, qp: &DenseQp, p: usize) -> Result<(), QpFailure> {
        let n = self.n;
        // Constraint p as nᵀ z ≥ −b_p with normal n = −a_p (`self.normal` holds a_p);
        // its multiplier so far.
        let mut own = 0.0;
        loop {
            self.steps += 1;
            if self.steps > self.max_steps {
                return Err(QpFailure::IterationLimit);
            }
            let q = self.active.len();
            // d = Jᵀ n.
            for k in 0..n {
                self.d[k] = -(0..n).map(|i| self.j[i * n + k] * self.normal[i]).sum::<f64>();
            }
            // Primal step Δz = J₂ d₂ and its effect on row p, ‖d₂‖².
            let d2: f64 = self.d[q..].iter().map(|v| v * v).sum();
            let dd: f64 = self.d.iter().map(|v| v * v).sum();
            if !dd.is_finite() {
                return Err(QpFailure::NonFinite);
            }
            for i in 0..n {
                self.step_z[i] = (q..n).map(|k| self.j[i * n + k] * self.d[k]).sum();
            }
            // Dual step r = R⁻¹ d₁ (back substitution).
            for i in (0..q).rev() {
                let s: f64 = ((i + 1)..q).map(|k| self.r[i * n + k] * self.step_u[k]).sum();
                self.step_u[i] = (self.d[i] - s) / self.r[i * n + i];
            }
            // Partial step: the first active multiplier to reach zero.
            let mut partial = f64::INFINITY;
            let mut leaving = None;
            for k in 0..q {
                if self.step_u[k] > 0.0 {
                    let t = self.multipliers[k] / self.step_u[k];
                    if t < partial {
                        partial = t;
                        leaving = Some(k);
                    }
                }
            }
            // Full step: row p's slack to zero.
            let slack = qp.b[p] - dot(&self.normal, &self.z);
            let full = if d2 > DEPENDENT * dd { (-slack).max(0.0) / d2 } else { f64::INFINITY };
            let t = full.min(partial);
            // (`min` and `max` never return NaN here: d is finite, checked above.)
            if t == f64::INFINITY {
                return Err(QpFailure::Infeasible);
            }
            if full.is_finite() {
                for i in 0..n {
                    self.z[i] += t * self.step_z[i];
                }
            }
            for k in 0..q {
                self.multipliers[k] -= t * self.step_u[k];
            }
            own += t;
            if full <= partial {
                self.add(p, own);
                return Ok(());
            }
            let k = leaving.expect("a finite partial step has a leaving row");
            self.drop(k);
        }
    }

    /// Makes row `p` active with multiplier `u`, using `d = Jᵀ n_p` from the last step.
    fn add(&mut self, p: usize, u: f64) {
        let n = self.n;
        let q = self.active.len();
        // Rotate d's tail into d[q], applying the same rotations to J's columns.
        for k in ((q + 1)..n).rev() {
            if self.d[k] == 0.0 {
                continue;
            }
            let (c, s, h) = givens(self.d[k - 1], self.d[k]);
            self.d[k - 1] = h;
            self.d[k] = 0.0;
            for i in 0..n {
                let (a, b) = (self.j[i * n + k - 1], self.j[i * n + k]);
                self.j[i * n + k - 1] = c * a + s * b;
                self.j[i * n + k] = -s * a + c * b;
            }
        }
        for i in 0..=q {
            self.r[i * n + q] = self.d[i];
        }
        self.active.push(p);
        self.multipliers.push(u);
        self.is_active[p] = true;
    }

    /// Drops the active row in position `k`, restoring R's triangular form.
    fn drop(&mut self, k: usize) {
        let n = self.n;
        let q = self.active.len();
        self.is_active[self.active[k]] = false;
        self.active.remove(k);
        self.multipliers.remove(k);
        // Shift R's columns k+1.. left; the result is upper Hessenberg from column k on.
        for col in k..(q - 1) {
            for i in 0..=(col + 1) {
                self.r[i * n + col] = self.r[i * n + col + 1];
            }
        }
        for i in 0..q {
            self.r[i * n + q - 1] = 0.0;
        }
        for col in k..(q - 1) {
            let (c, s, h) = givens(self.r[col * n + col], self.r[(col + 1) * n + col]);
            self.r[col * n + col] = h;
            self.r[(col + 1) * n + col] = 0.0;
            for m in (col + 1)..(q - 1) {
                let (a, b) = (self.r[col * n + m], self.r[(col + 1) * n + m]);
                self.r[col * n + m] = c * a + s * b;
                self.r[(col + 1) * n + m] = -s * a + c * b;
            }
            for i in 0..n {
                let (a, b) = (self.j[i * n + col], self.j[i * n + col + 1]);
                self.j[i * n + col] = c * a + s * b;
                self.j[i * n + col + 1] = -s * a + c * b;
            }
        }
        // Row q−1 of R is zero now (it was the sub-diagonal of the last column).
        for m in 0..n {
            self.r[(q - 1) * n + m] = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::mpc::{QP_ROWS, QP_VARIABLES};
    use super::super::test_rng::Rng;
    use super::*;

    /// A random QP: `H = MᵀM + 0.1 I`, rows through the box around a feasible point `z₀`
    /// so that it is feasible, with some rows exactly active at z₀ (degenerate corners).
    fn random_qp(rng: &mut Rng, n: usize, m: usize) -> DenseQp {
        let mut qp = DenseQp::zeros(n, m);
        let mm: Vec<f64> = (0..n * n).map(|_| rng.signed()).collect();
        for i in 0..n {
            for k in 0..n {
                let v: f64 = (0..n).map(|t| mm[t * n + i] * mm[t * n + k]).sum();
                qp.h[i * n + k] = v + if i == k { 0.1 } else { 0.0 };
            }
            qp.c[i] = 10.0 * rng.signed();
        }
        let z0: Vec<f64> = (0..n).map(|_| rng.signed()).collect();
        for r in 0..m {
            for k in 0..n {
                qp.set_a(r, k, rng.signed());
            }
            let at_z0 = qp.row_dot(r, &z0);
            qp.b[r] = if r % 4 == 0 { at_z0 } else { at_z0 + rng.uniform() };
        }
        qp
    }

    /// Checks the KKT conditions of the solver's answer to 1e-8.
    fn assert_kkt(qp: &DenseQp, solver: &ActiveSetSolver) {
        let (n, z) = (qp.n, solver.solution());
        assert!(qp.max_violation(z) <= 1e-8, "primal violation {}", qp.max_violation(z));
        let mut grad: Vec<f64> = (0..n).map(|i| dot(&qp.h[i * n..(i + 1) * n], z) + qp.c[i]).collect();
        for (&row, &lambda) in solver.active_rows().iter().zip(solver.multipliers()) {
            assert!(lambda >= -1e-10, "multiplier {lambda} of row {row}");
            let slack = qp.b[row] - qp.row_dot(row, z);
            assert!(slack.abs() <= 1e-8, "active row {row} has slack {slack}");
            let mut a_row = vec![0.0; n];
            qp.row_into(row, &mut a_row);
            for (g, a) in grad.iter_mut().zip(&a_row) {
                *g += lambda * a;
            }
        }
        let scale = 1.0 + qp.c.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        for g in grad {
            assert!(g.abs() <= 1e-8 * scale, "stationarity residual {g}");
        }
    }

    /// 500 random feasible QPs of the MPC's size at the default horizons
    /// ([`QP_VARIABLES`] = 7 variables, [`QP_ROWS`] = 142 rows) and of a few other
    /// shapes: every answer satisfies the KKT conditions, which for a strictly convex QP
    /// make it the unique solution.
    #[test]
    fn random_feasible_qps_satisfy_kkt() {
        let mut rng = Rng(7);
        for (n, m, count) in [(QP_VARIABLES, QP_ROWS, 200), (2, 5, 100), (1, 3, 50), (10, 40, 150)] {
            let mut solver = ActiveSetSolver::new(n, m, 50 * n + m);
            for case in 0..count {
                let qp = random_qp(&mut rng, n, m);
                solver.solve(&qp).unwrap_or_else(|e| panic!("{n}×{m} case {case}: {e:?}"));
                assert_kkt(&qp, &solver);
            }
        }
    }

    /// Without binding rows the answer is the unconstrained minimum `−H⁻¹ c`; here
    /// `H = diag(2, 4)`, `c = (−2, −8)`, so `z = (1, 2)`.
    #[test]
    fn unconstrained_minimum() {
        let mut qp = DenseQp::zeros(2, 1);
        qp.h = vec![2.0, 0.0, 0.0, 4.0];
        qp.c = vec![-2.0, -8.0];
        qp.a = vec![1.0, 1.0];
        qp.b = vec![10.0];
        let mut solver = ActiveSetSolver::new(2, 1, 10);
        solver.solve(&qp).unwrap();
        assert!((solver.solution()[0] - 1.0).abs() < 1e-14 && (solver.solution()[1] - 2.0).abs() < 1e-14);
        assert!(solver.active_rows().is_empty());
    }

    /// min (z₁ − 2)² + (z₂ − 2)² s.t. z₁ + z₂ ≤ 2: the answer is (1, 1) with λ = 2,
    /// here posed with the row given three times and a fourth row through the same
    /// point (linearly dependent active rows, which the method must not add twice).
    #[test]
    fn dependent_active_rows() {
        let mut qp = DenseQp::zeros(2, 4);
        qp.h = vec![2.0, 0.0, 0.0, 2.0];
        qp.c = vec![-4.0, -4.0];
        // Rows (1, 1), (1, 1), (2, 2), (1, 0), by columns.
        qp.a = vec![1.0, 1.0, 2.0, 1.0, 1.0, 1.0, 2.0, 0.0];
        qp.b = vec![2.0, 2.0, 4.0, 1.0];
        let mut solver = ActiveSetSolver::new(2, 4, 20);
        solver.solve(&qp).unwrap();
        let z = solver.solution();
        assert!((z[0] - 1.0).abs() < 1e-12 && (z[1] - 1.0).abs() < 1e-12, "{z:?}");
        assert_kkt(&qp, &solver);
    }

    /// The answer does not depend on how a row is scaled: min ½z² s.t. z ≤ −1 written
    /// as 1e-10·z ≤ −1e-10 (and as 1e10·z ≤ −1e10) gives z = −1.
    #[test]
    fn row_scaling_does_not_change_the_answer() {
        for scale in [1e-10, 1.0, 1e10] {
            let mut qp = DenseQp::zeros(1, 1);
            qp.h = vec![1.0];
            qp.a = vec![scale];
            qp.b = vec![-scale];
            let mut solver = ActiveSetSolver::new(1, 1, 10);
            solver.solve(&qp).unwrap();
            assert!((solver.solution()[0] + 1.0).abs() < 1e-12, "scale {scale}: z = {}", solver.solution()[0]);
        }
    }

    /// An H too close to singular for this method ([[1, 1−δ], [1−δ, 1]], condition
    /// number ≈ 2/δ, at δ = 1e-13) is left to another solver; at δ = 1e-8 it is
    /// solved. (A badly scaled diagonal is no such case.) A QP without rows is its unconstrained
    /// minimum.
    #[test]
    fn near_singular_hessians_are_refused_and_empty_qps_solved() {
        let mut qp = DenseQp::zeros(2, 1);
        qp.a = vec![1.0, 1.0];
        qp.b = vec![1.0];
        let mut solver = ActiveSetSolver::new(2, 1, 10);
        let near = |delta: f64| vec![1.0, 1.0 - delta, 1.0 - delta, 1.0];
        qp.h = near(1e-13);
        assert_eq!(solver.solve(&qp), Err(QpFailure::NotConvex));
        qp.h = near(1e-8);
        assert_eq!(solver.solve(&qp), Ok(()));
        qp.h = vec![1.0, 0.0, 0.0, 1e-13];
        assert_eq!(solver.solve(&qp), Ok(()));
        let mut empty = DenseQp::zeros(1, 0);
        empty.h = vec![2.0];
        empty.c = vec![-4.0];
        let mut solver = ActiveSetSolver::new(1, 0, 10);
        solver.solve(&empty).unwrap();
        assert!((solver.solution()[0] - 2.0).abs() < 1e-15);
    }

    /// z ≤ −1 and −z ≤ −1 (z ≥ 1) cannot both hold.
    #[test]
    fn contradictory_rows_are_infeasible() {
        let mut qp = DenseQp::zeros(1, 2);
        qp.h = vec![1.0];
        qp.a = vec![1.0, -1.0];
        qp.b = vec![-1.0, -1.0];
        let mut solver = ActiveSetSolver::new(1, 2, 10);
        assert_eq!(solver.solve(&qp), Err(QpFailure::Infeasible));
    }

    /// An indefinite H, a NaN in the data and a step limit too small are each reported.
    #[test]
    fn failures_are_reported() {
        let mut solver = ActiveSetSolver::new(2, 1, 10);
        let mut qp = DenseQp::zeros(2, 1);
        qp.h = vec![1.0, 0.0, 0.0, -1.0];
        assert_eq!(solver.solve(&qp), Err(QpFailure::NotConvex));
        // A NaN point never passes a feasibility check.
        assert_eq!(qp.max_violation(&[f64::NAN, 0.0]), f64::INFINITY);
        assert_eq!(qp.max_violation(&[0.0, 0.0]), 0.0);
        qp.h = vec![1.0, 0.0, 0.0, 1.0];
        qp.b = vec![f64::NAN];
        assert_eq!(solver.solve(&qp), Err(QpFailure::NonFinite));
        let mut rng = Rng(3);
        let qp = random_qp(&mut rng, QP_VARIABLES, QP_ROWS);
        let mut short = ActiveSetSolver::new(QP_VARIABLES, QP_ROWS, 1);
        let mut full = ActiveSetSolver::new(QP_VARIABLES, QP_ROWS, 1000);
        full.solve(&qp).unwrap();
        assert!(full.steps() > 1, "this case needs more than one step");
        assert_eq!(short.solve(&qp), Err(QpFailure::IterationLimit));
    }
}
