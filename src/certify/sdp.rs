//! The feasibility SDP for a fixed rate γ, solved with Clarabel's semidefinite cones.
//!
//! Clarabel's standard form is A x + s = b, s ∈ 𝒦. A `PSDTriangleConeT(n)` slack is the
//! column-major upper triangle of a symmetric n×n matrix S, off-diagonal entries scaled by √2:
//! s = (S₀₀, √2 S₀₁, S₁₁, √2 S₀₂, S₁₂, S₂₂, …), index of (p, q), p ≤ q: q(q+1)/2 + p
//! (clarabel-0.11.1 `algebra/dense/matrix_math.rs`, `svec_to_mat`). Every block G_b of the
//! certificate ([`super::problem::CertProblem::blocks`]: W and −Φ_γ, or P(0), P(h), the two flow
//! blocks and the jump block) is linear and homogeneous in the variables, so "every G_b ≻ 0" is
//! feasible iff "every G_b ⪰ I" is:
//!
//!   s_b = svec(G_b − I)   ∈ PSD(dim G_b),   one cone per block,
//!   s   = (λ, τ)          ∈ ℝ₊,
//!
//! minimising the traces of the Lyapunov matrices and the sum of the multipliers to keep the
//! solution bounded ([`super::problem::CertProblem::objective`]).

use super::lmi::{Sink, WStructure};
use super::problem::CertProblem;
use super::CertifyError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultInfo, DefaultSettingsBuilder, DefaultSolution, DefaultSolver, IPSolver, SolverStatus,
    SupportedConeT,
};

extern crate openblas_src;

/// svec index of (p, q), p ≤ q.
pub(crate) fn svec_index(p: usize, q: usize) -> usize {
    q * (q + 1) / 2 + p
}

/// Collects a block's coefficients as triplets of the constraint matrix (rows offset into the
/// block's cone). With G = sign · Σ_v x_v C_v and s = svec(G) − svec(I) = b − A x:
/// A[:, v] = −sign · svec(C_v), b = −svec(I).
struct TripletSink<'a> {
    row_offset: usize,
    sign: f64,
    rows: &'a mut Vec<usize>,
    cols: &'a mut Vec<usize>,
    vals: &'a mut Vec<f64>,
}

impl Sink for TripletSink<'_> {
    fn add(&mut self, p: usize, q: usize, var: usize, factors: &[f64]) {
        let (p, q) = (p.min(q), p.max(q));
        let c: f64 = factors.iter().product();
        let scale = if p == q {
            1.0
        } else {
            std::f64::consts::SQRT_2
        };
        self.rows.push(self.row_offset + svec_index(p, q));
        self.cols.push(var);
        self.vals.push(-self.sign * scale * c);
    }
}

/// A linear change of the solver's variables, x = T x̂: x_v = scale_v · x̂_v (columns beyond
/// `scale`: 1), or x_v = Σ t · x̂_u over the terms (u, t) given to [`Substitution::substitute`]
/// for v. Only the conditioning of the solve depends on T (T is invertible), never what is
/// verified: the solver's point is mapped back with [`Substitution::certificate`] and the
/// verification checks that.
pub(crate) struct Substitution {
    pub(crate) scale: Vec<f64>,
    substituted: std::collections::BTreeMap<usize, Vec<(usize, f64)>>,
}

impl Substitution {
    pub(crate) fn new(scale: Vec<f64>) -> Self {
        Self {
            scale,
            substituted: Default::default(),
        }
    }
    /// x_v = Σ t · x̂_u over `terms` (u, t), instead of x_v = scale_v · x̂_v.
    pub(crate) fn substitute(&mut self, v: usize, terms: Vec<(usize, f64)>) {
        self.substituted.insert(v, terms);
    }
    /// Whether some column is substituted (not only scaled).
    pub(crate) fn substitutes(&self) -> bool {
        !self.substituted.is_empty()
    }
    /// The clock variables of P_X(s) in the sampled block certificates (proofs/certify.md §10,
    /// "Clock variables"): P_X linear on each of `segments` = K segments of [0, h], its node
    /// value P_X(s_node) the `entries` columns from `first(node)` on. The solver works on
    /// Π = h P_X(0) (the columns of node 0) and the slopes Δ_k = h Ṗ_X on segment k (the columns
    /// of node k + 1), P_X(s_k) = Π/h + Σ_{i<k} Δ_i/K, so the h-scaled flow form's slope
    /// K(P_X(s_{k+1}) − P_X(s_k)) is Δ_k itself (the node terms cancel exactly): on the node
    /// values it is a difference of numbers a relative ~α·h/K apart, which the interior-point
    /// method loses at short check periods (NumericalError at γ = 0 on the example at β = 9900,
    /// h = 4e-7).
    pub(crate) fn clock(
        &mut self,
        entries: usize,
        segments: usize,
        h: f64,
        first: impl Fn(usize) -> usize,
    ) {
        let slope = 1.0 / segments as f64;
        for e in 0..entries {
            for node in 0..=segments {
                let mut terms = vec![(first(0) + e, 1.0 / h)];
                terms.extend((0..node).map(|i| (first(i + 1) + e, slope)));
                self.substitute(first(node) + e, terms);
            }
        }
    }
    /// The row of T for column v.
    fn column(&self, v: usize) -> Vec<(usize, f64)> {
        match self.substituted.get(&v) {
            Some(terms) => terms.clone(),
            None => vec![(v, self.scale.get(v).copied().unwrap_or(1.0))],
        }
    }
    /// The solver's cost Tᵀ c for the cost c on x (`nvar` solver columns).
    pub(crate) fn solver_cost(&self, c: &[f64], nvar: usize) -> Vec<f64> {
        let mut out = vec![0.0; nvar];
        for (v, &cv) in c.iter().enumerate() {
            if cv != 0.0 {
                for (u, t) in self.column(v) {
                    out[u] += cv * t;
                }
            }
        }
        out
    }
    /// x = T x̂ on the first `len` columns: the certificate of the solver's point.
    pub(crate) fn certificate(&self, xhat: &[f64], len: usize) -> Vec<f64> {
        (0..len)
            .map(|v| {
                self.column(v)
                    .into_iter()
                    .map(|(u, t)| t * xhat.get(u).copied().unwrap_or(0.0))
                    .sum()
            })
            .collect()
    }
    /// The triplets (row, column, value) of a matrix A on x as those of A T on x̂, entries on
    /// the same (row, column) added up in the order given; with substitutions, entries that
    /// cancel exactly are dropped (without, the pattern is as given).
    fn apply(&self, triplets: impl IntoIterator<Item = (usize, usize, f64)>) -> Triplets {
        let mut a = std::collections::BTreeMap::<(usize, usize), f64>::new();
        for (row, col, v) in triplets {
            for (u, t) in self.column(col) {
                *a.entry((row, u)).or_insert(0.0) += v * t;
            }
        }
        let drop_zeros = self.substitutes();
        let mut out = Triplets::default();
        for ((r, c), v) in a {
            if drop_zeros && v == 0.0 {
                continue;
            }
            out.rows.push(r);
            out.cols.push(c);
            out.vals.push(v);
        }
        out
    }
}

#[derive(Default)]
struct Triplets {
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
}

/// A cone's terms (p, q, var, coefficient) with every coefficient multiplied by `factor`
/// (the same terms when `factor` = 1).
pub(crate) fn scaled(
    terms: Vec<(usize, usize, usize, f64)>,
    factor: f64,
) -> Vec<(usize, usize, usize, f64)> {
    if factor == 1.0 {
        return terms;
    }
    terms
        .into_iter()
        .map(|(p, q, v, c)| (p, q, v, c * factor))
        .collect()
}

/// A constraint system s = b − A x, s ∈ 𝒦, built cone by cone (the block certificates' reduced
/// SDPs, whose cones are not [`CertProblem`] blocks). Entries on the same (row, column) add up.
/// The solver works on x̂ with x = T x̂ (`vars`, a [`Substitution`]).
pub(crate) struct ConeBuilder {
    pub(crate) vars: Substitution,
    a: Vec<(usize, usize, f64)>,
    pub(crate) b: Vec<f64>,
    pub(crate) cones: Vec<SupportedConeT<f64>>,
}

impl ConeBuilder {
    pub(crate) fn new(scale: Vec<f64>) -> Self {
        Self {
            vars: Substitution::new(scale),
            a: Vec::new(),
            b: Vec::new(),
            cones: Vec::new(),
        }
    }
    fn add(&mut self, row: usize, col: usize, v: f64) {
        self.a.push((row, col, v));
    }
    /// M − I ∈ PSD(d) for a symmetric matrix M of decision variables, `var(a, b)` the position
    /// of its entry (a, b), a ≤ b (P_X(s_k) ⪰ I in the block certificates).
    pub(crate) fn psd_matrix_floor(&mut self, d: usize, var: impl Fn(usize, usize) -> usize) {
        let terms: Vec<_> = (0..d)
            .flat_map(|b| (0..=b).map(move |a| (a, b)))
            .map(|(a, b)| (a, b, var(a, b), 1.0))
            .collect();
        self.psd(d, 1.0, &terms);
    }
    /// sign · G(x) − I ∈ PSD(d), G given by its terms (p, q, var, coefficient) on the symmetric
    /// entry {p, q}.
    pub(crate) fn psd(&mut self, d: usize, sign: f64, terms: &[(usize, usize, usize, f64)]) {
        let offset = self.b.len();
        for &(p, q, v, c) in terms {
            let (p, q) = (p.min(q), p.max(q));
            let scale = if p == q {
                1.0
            } else {
                std::f64::consts::SQRT_2
            };
            self.add(offset + svec_index(p, q), v, -sign * scale * c);
        }
        self.b.resize(offset + d * (d + 1) / 2, 0.0);
        for p in 0..d {
            self.b[offset + svec_index(p, p)] = -1.0;
        }
        self.cones.push(SupportedConeT::PSDTriangleConeT(d));
    }
    /// Σ coefficient · x ≥ rhs, one row per entry: one nonnegative cone.
    pub(crate) fn nonneg(&mut self, rows: &[(Vec<(usize, f64)>, f64)]) {
        for (lin, rhs) in rows {
            let r = self.b.len();
            for &(v, c) in lin {
                self.add(r, v, -c);
            }
            // 0 − rhs: +0 for rhs = 0, as the hand-built constraints had
            self.b.push(0.0 - rhs);
        }
        self.cones
            .push(SupportedConeT::NonnegativeConeT(rows.len()));
    }
    /// 2 x_t x_d ≥ (c x_y)²: the rotated cone as ((x_t + x_d)/√2, (x_t − x_d)/√2, c x_y) ∈ SOC(3).
    pub(crate) fn rotated(&mut self, t: usize, d: usize, y: usize, c: f64) {
        let r = self.b.len();
        let k = 1.0 / std::f64::consts::SQRT_2;
        self.add(r, t, -k);
        self.add(r, d, -k);
        self.add(r + 1, t, -k);
        self.add(r + 1, d, k);
        self.add(r + 2, y, -c);
        self.b.extend([0.0, 0.0, 0.0]);
        self.cones.push(SupportedConeT::SecondOrderConeT(3));
    }
    /// A T with `nvar` columns.
    pub(crate) fn matrix(&self, nvar: usize) -> CscMatrix<f64> {
        let t = self.vars.apply(self.a.iter().copied());
        CscMatrix::new_from_triplets(self.b.len(), nvar, t.rows, t.cols, t.vals)
    }
}

/// What one SDP solve returned.
#[derive(Debug, Clone)]
pub struct SdpOutcome {
    pub status: super::SolverStatus,
    /// The primal vector (the Lyapunov matrices' entries and the multipliers), whatever the status.
    pub x: Vec<f64>,
    pub iterations: u32,
    pub solve_time: f64,
    /// Clarabel's status is `PrimalInfeasible` (full infeasibility tolerances).
    pub primal_infeasible: bool,
}

impl SdpOutcome {
    /// The outcome of a problem known infeasible before any solve (no shape exists, or a block's
    /// own rate limit is passed): `len` zeros, flagged primal infeasible.
    pub(crate) fn infeasible(len: usize) -> Self {
        Self {
            status: super::SolverStatus::Unsolved,
            x: vec![0.0; len],
            iterations: 0,
            solve_time: 0.0,
            primal_infeasible: true,
        }
    }

    /// Clarabel's solution `sol` with the primal vector `x` (of the certificate, mapped back from
    /// the solver's variables by the caller).
    pub(crate) fn of(sol: &DefaultSolution<f64>, x: Vec<f64>) -> Self {
        Self {
            status: status_of(sol.status),
            x,
            iterations: sol.iterations,
            solve_time: sol.solve_time,
            primal_infeasible: sol.status == SolverStatus::PrimalInfeasible,
        }
    }
}

/// How far the interior-point method runs.
///
/// The LMI is homogeneous and normalised to W ⪰ I, −Φ_γ ⪯ −I, so a primal iterate whose
/// residual is small against that margin of 1 is already a certificate; what the objective
/// (tr W + Σλ + Στ) still gains after that is irrelevant, since the a-posteriori check, not the
/// solver, decides. `FirstFeasible` stops there (a termination callback), typically after 60 %
/// of the iterations, and skips Clarabel's iterative refinement of the KKT solves (about 15 %
/// of an iteration; an approximate direction only changes the path, and the check decides).
/// Clarabel's infeasibility test is the same in both: it is evaluated on residuals computed
/// from the iterate itself, with the same tolerances, so a `primal_infeasible` status means the
/// same in both. Every other outcome of `FirstFeasible` that does not verify is re-solved with
/// `Converged` ([`super::attempt`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveDepth {
    /// Stop at the first iterate with relative primal residual below
    /// [`EARLY_STOP_RES_PRIMAL`], relative gap below [`EARLY_STOP_GAP_REL`] and residual
    /// against the cost below [`EARLY_STOP_SCALED_RESIDUAL`]; no iterative refinement.
    FirstFeasible,
    /// Run to Clarabel's own termination (tolerances of `settings`), iterative refinement on.
    Converged,
}

/// Relative primal residual of [`SolveDepth::FirstFeasible`]'s stopping rule.
pub const EARLY_STOP_RES_PRIMAL: f64 = 1e-4;
/// Relative duality gap of [`SolveDepth::FirstFeasible`]'s stopping rule: keeps the rule from
/// firing on the way to a primal-infeasibility certificate, where the gap grows without bound.
pub const EARLY_STOP_GAP_REL: f64 = 0.5;

/// The primal residual of Clarabel's report is relative to the size of the iterate, while the
/// margin that makes an iterate a certificate is an absolute 1 (W ⪰ I, −Φ ⪯ −I): near the
/// boundary of feasibility the iterate is large (cost ≫ 1) and a small relative residual is not
/// yet small against 1. The rule also asks residual × max(1, cost) below this.
pub const EARLY_STOP_SCALED_RESIDUAL: f64 = 0.5;

/// Solver settings: quiet, faer's supernodal LDL, Clarabel's chordal decomposition; iterative
/// refinement only for [`SolveDepth::Converged`].
fn settings(
    depth: SolveDepth,
    threads: usize,
) -> Result<clarabel::solver::DefaultSettings<f64>, String> {
    DefaultSettingsBuilder::<f64>::default()
        .verbose(std::env::var_os("NSE_SDP_VERBOSE").is_some())
        .max_iter(200)
        // the a-posteriori verification, not the solver's tolerance, decides; a normalised
        // margin of 1 (W ⪰ I, −Φ ⪰ I) leaves room for a loose optimality gap
        .tol_gap_abs(1e-5)
        .tol_gap_rel(1e-5)
        .tol_feas(1e-7)
        .iterative_refinement_enable(depth == SolveDepth::Converged)
        .direct_solve_method("faer".to_string())
        // one thread per solve while `certify` runs two solves at once (search::PROBES_PER_ROUND:
        // faer's threads gained nothing on small KKT systems, measured), two for a large SDP
        // solved alone (CertProblem::solves_at_once); a count fixed by the problem, never by
        // the machine, so every solve's arithmetic is the same on any machine
        .max_threads(threads as u32)
        .chordal_decomposition_enable(true)
        .chordal_decomposition_merge_method(
            std::env::var("NSE_CHORDAL_MERGE").unwrap_or_else(|_| "clique_graph".into()),
        )
        .build()
        .map_err(|e| e.to_string())
}

extern "C" {
    /// OpenBLAS (linked by `openblas-src`).
    fn openblas_set_num_threads(num_threads: std::os::raw::c_int);
}

/// One OpenBLAS thread, unless `OPENBLAS_NUM_THREADS` says otherwise. Clarabel's BLAS calls
/// here are on the clique blocks (at most 41×41 at N = 10), far too small to gain from threads,
/// and idle OpenBLAS threads spin in `sched_yield`, taking a core from faer's factorisation.
fn single_threaded_blas() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("OPENBLAS_NUM_THREADS").is_none() {
            // SAFETY: a plain setter of OpenBLAS's global thread count, called once before
            // any BLAS call of this crate.
            unsafe { openblas_set_num_threads(1) }
        }
    });
}

/// Solves the feasibility SDP at rate γ. `Err` only when the problem could not be set up.
pub fn solve(cp: &CertProblem, gamma: f64, depth: SolveDepth) -> Result<SdpOutcome, CertifyError> {
    solve_with(cp, gamma, depth, Posing::DEFAULT)
}

/// How a sampled block certificate's reduced SDP is posed to Clarabel (the other LMIs are posed
/// one way and ignore this). No choice changes what is proved: the point Clarabel returns is
/// verified on the full blocks either way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posing {
    pub variables: SolverVariables,
    /// J of the jump cones' normalisation J · (jump form) ⪰ I (J = 1: the jump form ⪰ I). The
    /// SDP is homogeneous, so J changes only which of its cones binds, and with it the size of
    /// the point Clarabel must reach (proofs/certify.md §10, "Jump normalisation").
    pub jump_scale: f64,
}

impl Posing {
    /// Node values, jump form ⪰ I.
    pub const DEFAULT: Posing = Posing {
        variables: SolverVariables::Nodes,
        jump_scale: 1.0,
    };
}

/// The solver's variables for the clock-dependent P_X(s) of the sampled block certificates
/// (the other LMIs have one parametrisation and ignore this).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverVariables {
    /// P_X's node values, scaled as the certificate stores them.
    Nodes,
    /// `Substitution::clock`: Π = h P_X(0) and the slopes Δ_k = h Ṗ_X (proofs/certify.md §10,
    /// "Clock variables"). Better conditioned where the check period is short against the
    /// loop's time scales; slower and a little weaker elsewhere (`proofs/data/g10.toml` in
    /// event mode: 86.9 s against 62.5 s, rate 0.04187 against 0.04202), so it is tried first
    /// only below `CertProblem::solver_variables`' threshold, and otherwise after the node
    /// values failed without a proof of infeasibility ([`super::attempt`]).
    Clock,
}

/// [`solve`] posed as `posing` says.
pub fn solve_with(
    cp: &CertProblem,
    gamma: f64,
    depth: SolveDepth,
    posing: Posing,
) -> Result<SdpOutcome, CertifyError> {
    let threads = solver_threads(cp);
    if let super::LmiKind::SampledBlock(b) = &cp.lmi {
        return super::sampled::block::solve(&cp.sys, b, gamma, depth, threads, posing);
    }
    if let super::LmiKind::SampledBlockEvent(b) = &cp.lmi {
        return super::sampled::block_event::solve(&cp.sys, b, gamma, depth, threads, posing);
    }
    if cp.structure() == WStructure::Block {
        return super::block::solve(cp, gamma, depth);
    }
    let nvar = cp.num_vars();
    let blocks = cp.blocks();
    let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut cones = Vec::new();
    let mut offset = 0;
    for spec in blocks.iter().filter(|b| b.in_sdp) {
        let mut sink = TripletSink {
            row_offset: offset,
            sign: if spec.negate { -1.0 } else { 1.0 },
            rows: &mut rows,
            cols: &mut cols,
            vals: &mut vals,
        };
        cp.emit(spec.id, gamma, &mut sink);
        let t = spec.dim * (spec.dim + 1) / 2;
        b.resize(offset + t, 0.0);
        for p in 0..spec.dim {
            b[offset + svec_index(p, p)] = -1.0;
        }
        cones.push(SupportedConeT::PSDTriangleConeT(spec.dim));
        offset += t;
    }
    // multipliers ≥ 0: s = x_v
    let nonneg = cp.nonnegative();
    for (k, v) in nonneg.clone().enumerate() {
        rows.push(offset + k);
        cols.push(v);
        vals.push(-1.0);
    }
    let m = offset + nonneg.len();
    b.resize(m, 0.0);
    cones.push(SupportedConeT::NonnegativeConeT(nonneg.len()));
    // (clock variables like those of the block certificates' SDPs (`Substitution::clock`), here
    // P(s_k) = P(0) + (h/K) Σ Δ_i as this flow form is not scaled by h, were tried: on the example they turned NumericalError
    // into PrimalInfeasible at β = 100, α = 1e-4, h = 4e-5 and certified nothing more there or at
    // β = 9900, h = 4e-7, and at β = 10 they certified a little less (event, h = 0.002: rate
    // 0.1898 against 0.1904, σ scale 1069 against 1229; periodic h_max 0.2527 against 0.2536))
    let a = CscMatrix::new_from_triplets(m, nvar, rows, cols, vals);
    let c = cp.objective();
    let solver = run(&c, &a, &b, &cones, depth, threads)?;
    let sol = &solver.solution;
    Ok(SdpOutcome::of(sol, sol.x.clone()))
}

/// Threads of one solve of `cp`: one while two solves run at once, [`search::PROBES_PER_ROUND`]
/// when `cp`'s SDPs are solved one at a time ([`CertProblem::solves_at_once`]).
pub(crate) fn solver_threads(cp: &CertProblem) -> usize {
    super::search::PROBES_PER_ROUND / cp.solves_at_once().max(1)
}

/// Sets up and runs Clarabel on min cᵀx s.t. A x + s = b, s ∈ `cones` (no quadratic term), with
/// the settings and stopping rule of `depth` and `threads` threads for faer's factorisation; a
/// panic inside Clarabel is a solver failure.
pub(crate) fn run(
    c: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    depth: SolveDepth,
    threads: usize,
) -> Result<DefaultSolver<f64>, CertifyError> {
    single_threaded_blas();
    let p = CscMatrix::<f64>::zeros((a.n, a.n));
    let settings = settings(depth, threads.max(1)).map_err(CertifyError::Solver)?;
    let mut solver = DefaultSolver::new(&p, c, a, b, cones, settings)
        .map_err(|e| CertifyError::Solver(e.to_string()))?;
    if depth == SolveDepth::FirstFeasible {
        solver.set_termination_callback(|info: &DefaultInfo<f64>| {
            info.res_primal < EARLY_STOP_RES_PRIMAL
                && info.gap_rel < EARLY_STOP_GAP_REL
                && info.res_primal * info.cost_primal.abs().max(1.0) < EARLY_STOP_SCALED_RESIDUAL
        });
    }
    // Clarabel should not panic on valid data; if it does, that is a solver failure, not a crash.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
        solver.solve();
        solver
    }));
    result.map_err(|_| CertifyError::Solver("Clarabel panicked while solving the SDP".into()))
}

pub(crate) fn status_of(s: SolverStatus) -> super::SolverStatus {
    use super::SolverStatus as S;
    match s {
        SolverStatus::Solved => S::Solved,
        SolverStatus::AlmostSolved => S::AlmostSolved,
        SolverStatus::PrimalInfeasible => S::PrimalInfeasible,
        SolverStatus::AlmostPrimalInfeasible => S::AlmostPrimalInfeasible,
        SolverStatus::DualInfeasible => S::DualInfeasible,
        SolverStatus::AlmostDualInfeasible => S::AlmostDualInfeasible,
        SolverStatus::MaxIterations => S::MaxIterations,
        SolverStatus::MaxTime => S::MaxTime,
        SolverStatus::NumericalError => S::NumericalError,
        SolverStatus::InsufficientProgress => S::InsufficientProgress,
        SolverStatus::CallbackTerminated => S::StoppedAtFeasibleIterate,
        _ => S::Unsolved,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The clock substitution is x = T x̂ with P(s_k) = Π/h + Σ_{i<k} Δ_i/K: the certificate of
    /// a solver point has those node values, the solver's cost is Tᵀc (c·x = (Tᵀc)·x̂), the
    /// constraint matrix is A T, and in the slope K(P(s_1) − P(s_0))/h · h the node terms cancel
    /// exactly, leaving only Δ_0 (its one entry, coefficient fl(fl(K/h)·h)/K).
    #[test]
    fn the_clock_substitution_maps_solver_points_to_node_values() {
        let (d, k, h) = (2usize, 2usize, 4e-7);
        let np = d * (d + 1) / 2;
        let pos = |node: usize, a: usize, b: usize| node * np + b * (b + 1) / 2 + a;
        let len = (k + 1) * np + 1;
        let mut bld = ConeBuilder::new(vec![1.0; len]);
        bld.vars.scale[len - 1] = 3.0;
        bld.vars.clock(np, k, h, |node| node * np);
        let xhat: Vec<f64> = (0..len).map(|v| 1.0 + 0.25 * v as f64).collect();
        let x = bld.vars.certificate(&xhat, len);
        for b in 0..d {
            for a in 0..=b {
                let (pi, d0, d1) = (xhat[pos(0, a, b)], xhat[pos(1, a, b)], xhat[pos(2, a, b)]);
                assert_eq!(x[pos(0, a, b)], pi / h);
                assert_eq!(x[pos(1, a, b)], pi / h + d0 / k as f64);
                assert_eq!(x[pos(2, a, b)], pi / h + d0 / k as f64 + d1 / k as f64);
            }
        }
        assert_eq!(x[len - 1], 3.0 * xhat[len - 1]);
        let c: Vec<f64> = (0..len).map(|v| ((v * 7) % 5) as f64 - 2.0).collect();
        let chat = bld.vars.solver_cost(&c, len);
        let lhs: f64 = c.iter().zip(&x).map(|(a, b)| a * b).sum();
        let rhs: f64 = chat.iter().zip(&xhat).map(|(a, b)| a * b).sum();
        assert!((lhs - rhs).abs() <= 1e-12 * lhs.abs(), "{lhs} {rhs}");
        // one 1×1 cone: h · K/h · (P(s_1)_00 − P(s_0)_00) − 1 ⪰ 0
        let rate = k as f64 / h;
        bld.psd(
            1,
            1.0,
            &[
                (0, 0, pos(1, 0, 0), rate * h),
                (0, 0, pos(0, 0, 0), -rate * h),
            ],
        );
        let a = bld.matrix(len);
        let entries: Vec<(usize, f64)> = (0..len)
            .filter_map(|col| {
                let (lo, hi) = (a.colptr[col], a.colptr[col + 1]);
                (lo < hi).then(|| (col, a.nzval[lo]))
            })
            .collect();
        assert_eq!(entries, vec![(pos(1, 0, 0), -(rate * h) / k as f64)]);
    }
}
