//! A dense dual active-set solver for small, strictly convex quadratic programs
//!
//! ```text
//! minimize ½ zᵀ H z + cᵀ z   subject to   A z ≤ b
//! ```
//!
//! with `H` symmetric positive definite, after Goldfarb and Idnani (1983). The MPC's
//! condensed QP has only H_c + 1 = 6 variables but 140 rows, of which at most a few are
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
//! MPC (n = 6, m = 140) a solve of a few steps is a few microseconds. Nothing is
//! allocated after construction.

/// Relative size below which the primal step `Δz` counts as zero (row p is linearly
/// dependent on the active rows): `‖d₂‖² ≤ DEPENDENT · ‖d‖²`.
const DEPENDENT: f64 = 1e-14;

/// A row counts as violated when its slack is below `−FEASIBILITY (1 + |b_i|)`.
const FEASIBILITY: f64 = 1e-9;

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

/// The QP's data, dense and row-major, sized once for `n` variables and `m` rows.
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
    /// Constraint matrix `A` (m × n).
    pub a: Vec<f64>,
    /// Right-hand side `b` (m).
    pub b: Vec<f64>,
}

impl DenseQp {
    /// A QP of `n` variables and `m` rows with all data zero.
    pub fn zeros(n: usize, m: usize) -> Self {
        Self { n, m, h: vec![0.0; n * n], c: vec![0.0; n], a: vec![0.0; m * n], b: vec![0.0; m] }
    }

    /// Row `i` of A.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.a[i * self.n..(i + 1) * self.n]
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

    /// The largest violation `max(0, a_iᵀ z − b_i)` over all rows.
    pub fn max_violation(&self, z: &[f64]) -> f64 {
        (0..self.m).map(|i| dot(self.row(i), z) - self.b[i]).fold(0.0, f64::max)
    }
}

fn dot(x: &[f64], y: &[f64]) -> f64 {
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
    /// Norms of A's rows (for picking the most violated one).
    row_norm: Vec<f64>,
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
            row_norm: vec![0.0; m],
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

    /// Solves `qp`, which must have the size the workspace was built for.
    pub fn solve(&mut self, qp: &DenseQp) -> Result<(), QpFailure> {
        assert!(qp.n == self.n && qp.m == self.m, "QP of size {}×{} given to a {}×{} workspace", qp.m, qp.n, self.m, self.n);
        self.steps = 0;
        self.active.clear();
        self.multipliers.clear();
        self.is_active.fill(false);
        self.factor(&qp.h)?;
        self.unconstrained_minimum(&qp.c);
        for i in 0..self.m {
            self.row_norm[i] = dot(qp.row(i), qp.row(i)).sqrt();
        }
        if !self.z.iter().chain(&qp.a).chain(&qp.b).all(|v| v.is_finite()) {
            return Err(QpFailure::NonFinite);
        }
        while let Some(p) = self.most_violated(qp)? {
            self.satisfy(qp, p)?;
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
                    if !(s > 0.0 && s.is_finite()) {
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

    /// The inactive row with the most negative slack per row norm, if any is violated.
    fn most_violated(&self, qp: &DenseQp) -> Result<Option<usize>, QpFailure> {
        let mut worst = 0.0;
        let mut pick = None;
        for i in 0..self.m {
            if self.is_active[i] {
                continue;
            }
            let slack = qp.b[i] - dot(qp.row(i), &self.z);
            if slack >= -FEASIBILITY * (1.0 + qp.b[i].abs()) {
                continue;
            }
            if self.row_norm[i] == 0.0 {
                return Err(QpFailure::Infeasible);
            }
            let scaled = slack / self.row_norm[i];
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
        // Constraint p as nᵀ z ≥ −b_p with normal n = −a_p; its multiplier so far.
        let normal = qp.row(p);
        let mut own = 0.0;
        loop {
            self.steps += 1;
            if self.steps > self.max_steps {
                return Err(QpFailure::IterationLimit);
            }
            let q = self.active.len();
            // d = Jᵀ n.
            for k in 0..n {
                self.d[k] = -(0..n).map(|i| self.j[i * n + k] * normal[i]).sum::<f64>();
            }
            // Primal step Δz = J₂ d₂ and its effect on row p, ‖d₂‖².
            let d2: f64 = self.d[q..].iter().map(|v| v * v).sum();
            let dd: f64 = self.d.iter().map(|v| v * v).sum();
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
            let slack = qp.b[p] - dot(normal, &self.z);
            let full = if d2 > DEPENDENT * dd { (-slack).max(0.0) / d2 } else { f64::INFINITY };
            let t = full.min(partial);
            if !t.is_finite() {
                return Err(if t.is_nan() { QpFailure::NonFinite } else { QpFailure::Infeasible });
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
