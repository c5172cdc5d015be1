//! The Clarabel path (module docs, "Solvers" and "Scaling"): the QP in Clarabel's CSC
//! form, its settings, the solver built once and updated in place, the reference solve
//! of the cross-checks, and which of Clarabel's results are used.

use std::fmt;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus as QpStatus,
    SupportedConeT,
};

use super::SolverStatus;
use super::condensed::QpData;
use super::rows::ConstraintSink;
use super::super::qp::DenseQp;

/// Largest constraint violation (bar on the pressure rows, σ_u on the speed rows) of a
/// point Clarabel reports as (almost) solved that is still used: at reduced accuracy
/// it has been seen to return points 2–17 bar outside the hard bounds of infeasible
/// QPs.
const CLARABEL_VIOLATION_LIMIT: f64 = 1e-3;

/// Why Clarabel gave no usable solution, or could not be set up.
#[derive(Clone, Debug, PartialEq)]
pub enum ClarabelError {
    /// Clarabel refused the settings (its message).
    Settings(String),
    /// Clarabel refused the QP's data when the solver was built (its message).
    Build(String),
    /// Clarabel found the QP (primal or dual) infeasible, possibly at reduced accuracy.
    Infeasible(QpStatus),
    /// Clarabel stopped without a solution: iteration or time limit, numerical
    /// trouble, insufficient progress.
    Unsolved(QpStatus),
    /// Clarabel reported the QP (almost) solved, but its point breaks a row by more
    /// than the limit this module accepts.
    Violated { status: QpStatus, violation: f64 },
}

impl fmt::Display for ClarabelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Settings(e) => write!(f, "solver settings: {e}"),
            Self::Build(e) => write!(f, "building the QP solver: {e}"),
            Self::Infeasible(status) | Self::Unsolved(status) => write!(f, "Clarabel: {status:?}"),
            Self::Violated { status, violation } => {
                write!(f, "Clarabel: {status:?}, but a row is violated by {violation}")
            }
        }
    }
}

impl std::error::Error for ClarabelError {}

/// Clarabel's settings for this QP: quiet, presolve off and structural zeros kept (both
/// needed for in-place updates), the given iteration limit, and its own equilibration
/// off because the QP is scaled by fixed factors instead (module docs).
fn settings(max_iterations: u32) -> Result<DefaultSettings<f64>, ClarabelError> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .max_iter(max_iterations)
        .equilibrate_enable(false)
        .build()
        .map_err(|e| ClarabelError::Settings(e.to_string()))
}

/// [`settings`] with tolerances a thousand times tighter than Clarabel's defaults and
/// room for the extra iterations, for the reference solution of cross-checks.
fn reference_settings() -> Result<DefaultSettings<f64>, ClarabelError> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .equilibrate_enable(false)
        .max_iter(200)
        .tol_gap_abs(1e-11)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-11)
        .tol_ktratio(1e-9)
        .build()
        .map_err(|e| ClarabelError::Settings(e.to_string()))
}

/// Whether a Clarabel result may be used: (almost) solved, and a point that does not
/// break the constraints (`CLARABEL_VIOLATION_LIMIT`); why not, otherwise.
fn accepted(status: QpStatus, x: &[f64], qp: &DenseQp) -> Result<SolverStatus, ClarabelError> {
    let ours = match status {
        QpStatus::Solved => SolverStatus::Solved,
        QpStatus::AlmostSolved => SolverStatus::AlmostSolved,
        QpStatus::PrimalInfeasible
        | QpStatus::DualInfeasible
        | QpStatus::AlmostPrimalInfeasible
        | QpStatus::AlmostDualInfeasible => return Err(ClarabelError::Infeasible(status)),
        other => return Err(ClarabelError::Unsolved(other)),
    };
    // A point that says solved but breaks the constraints is not used.
    let violation = qp.max_violation(x);
    if violation > CLARABEL_VIOLATION_LIMIT {
        return Err(ClarabelError::Violated { status, violation });
    }
    Ok(ours)
}

/// A CSC matrix being built from [`Rows::walk`](super::rows::Rows::walk), which visits
/// its entries in CSC order.
struct CscBuilder {
    colptr: Vec<usize>,
    rowval: Vec<usize>,
    values: Vec<f64>,
    /// The last entry's `(col, row)`, to check the order.
    last: Option<(usize, usize)>,
}

impl ConstraintSink for CscBuilder {
    fn entry(&mut self, row: usize, col: usize, value: f64) {
        debug_assert!(self.last.is_none_or(|last| last < (col, row)), "entry ({row}, {col}) out of CSC order");
        self.last = Some((col, row));
        self.rowval.push(row);
        self.values.push(value);
        self.colptr[col + 1] += 1;
    }
}

/// The CSC values alone, in the pattern's order, for in-place updates.
struct CscValues<'a>(&'a mut Vec<f64>);

impl ConstraintSink for CscValues<'_> {
    fn entry(&mut self, _row: usize, _col: usize, value: f64) {
        self.0.push(value);
    }
}

/// The upper triangle of P as a CSC matrix with the current values.
pub(super) fn p_matrix(data: &QpData) -> CscMatrix<f64> {
    let hc = data.hc();
    let n = data.rows.variables();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(data.p_vals.len());
    colptr.push(0);
    for l in 0..hc {
        rowval.extend(0..=l);
        colptr.push(rowval.len());
    }
    // The two slacks have diagonal weights only.
    for l in hc..n {
        rowval.push(l);
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, data.p_vals.clone())
}

/// A as a CSC matrix with the current values, built by the rows' walk from the step
/// response (as the dense copy is).
pub(super) fn a_matrix(data: &QpData) -> CscMatrix<f64> {
    let n = data.rows.variables();
    let mut csc = CscBuilder { colptr: vec![0; n + 1], rowval: Vec::new(), values: Vec::new(), last: None };
    data.rows.walk(&data.step, data.speed_scale, &mut csc);
    for c in 0..n {
        csc.colptr[c + 1] += csc.colptr[c];
    }
    CscMatrix::new(data.rows.total, n, csc.colptr, csc.rowval, csc.values)
}

/// A Clarabel solver for `data` with the given settings.
fn build(data: &QpData, settings: DefaultSettings<f64>) -> Result<DefaultSolver<f64>, ClarabelError> {
    let cones = [SupportedConeT::NonnegativeConeT(data.rows.total)];
    DefaultSolver::new(&p_matrix(data), &data.dense.c, &a_matrix(data), &data.dense.b, &cones, settings)
        .map_err(|e| ClarabelError::Build(e.to_string()))
}

/// The interior-point solver of the MPC, built once and updated in place.
pub(super) struct Clarabel {
    solver: DefaultSolver<f64>,
    /// CSC values of A, refreshed only when Clarabel is called (the active-set solver
    /// needs only the dense copy).
    a_vals: Vec<f64>,
}

impl Clarabel {
    /// Builds the solver on the QP `data` holds.
    pub fn new(data: &QpData, max_iterations: u32) -> Result<Self, ClarabelError> {
        let a_count = a_matrix(data).nnz();
        let solver = build(data, settings(max_iterations)?)?;
        Ok(Self { solver, a_vals: Vec::with_capacity(a_count) })
    }

    /// Hands the QP `data` holds to the solver, in place (no allocation): A's values by
    /// the rows' walk, P's, q and b as they are. Whether the solver took them.
    fn update(&mut self, data: &QpData) -> bool {
        self.a_vals.clear();
        data.rows.walk(&data.step, data.speed_scale, &mut CscValues(&mut self.a_vals));
        self.solver.update_P(&data.p_vals).is_ok()
            && self.solver.update_A(&self.a_vals).is_ok()
            && self.solver.update_q(&data.dense.c).is_ok()
            && self.solver.update_b(&data.dense.b).is_ok()
    }

    /// Updates the solver to the QP `data` holds and solves it: its status and
    /// iterations, or the iterations when it failed.
    pub fn solve(&mut self, data: &QpData) -> Result<(SolverStatus, u32), u32> {
        if !self.update(data) {
            return Err(0);
        }
        self.solver.solve();
        let sol = &self.solver.solution;
        accepted(sol.status, &sol.x, &data.dense).map(|status| (status, sol.iterations)).map_err(|_| sol.iterations)
    }

    /// The point of the last solve.
    pub fn solution(&self) -> &[f64] {
        &self.solver.solution.x
    }

    /// The CSC values of A an update hands to the solver, after updating it to `data`
    /// (for the tests that compare them with the dense copy).
    #[cfg(test)]
    pub fn updated_a_values(&mut self, data: &QpData) -> &[f64] {
        assert!(self.update(data), "Clarabel refused the update");
        &self.a_vals
    }

    /// Clarabel's own status of the last solve.
    pub fn status(&self) -> QpStatus {
        self.solver.solution.status
    }
}

/// Solves the QP `data` holds with a Clarabel solver built afresh for it, at tight
/// tolerances: the reference of the cross-checks. Allocates.
pub(super) fn reference_solution(data: &QpData) -> Result<Vec<f64>, ClarabelError> {
    let mut solver = build(data, reference_settings()?)?;
    solver.solve();
    let sol = &solver.solution;
    accepted(sol.status, &sol.x, &data.dense).map(|_| sol.x.clone())
}
