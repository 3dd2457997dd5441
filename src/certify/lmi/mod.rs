//! The certificate LMI of `proofs/certify.md`, written once and evaluated two ways: as the
//! columns of a Clarabel SDP (a [`Sink`] that records coefficients per variable) and as a
//! floating-point matrix with a rigorous bound on its rounding error ([`super::verify`]).
//!
//! Coordinates (the paper's (c_x_dyn_et)–(c_y_dyn_et) shifted to the equilibrium):
//! z = (ε_x, ỹ) with ε_x = x − x*, ỹ_ij = y_ij − x*_j, ordered by the *estimated* player j
//! (`N + j N + i`) so that H = L ⊗ I_N + B_0 is block diagonal with blocks H_j;
//! w = P_𝒳(u) − P_𝒳(u*) with u = x − α ∂f/∂x(y); e = (e_x, e_y) the event errors (e_x), (e_y).
//!
//!   ε̇_x = −ε_x + w,   ỹ̇_·j = β a_·j (ε_x,j + e_x,j) − β H_j (ỹ_·j + e_y,·j),
//!   v = u − u* = ε_x − α D ỹ,  (D ỹ)_i = Σ_j M_ij ỹ_ij.
//!
//! Φ_γ is the symmetric matrix of the quadratic form in ξ = (z, w, e)
//!
//!   ξᵀΦ_γξ = 2 zᵀW(ż) + 2γ zᵀWz + 2 Σ_i λ_i w_i (v_i − w_i)
//!            + Σ_i τ_i (σ_i ‖Σ_j a_ij Δ_ij‖² − e_x,i² − ‖e_y,i‖²),
//!
//! the last line (no_trigger_con) only in event mode.

use nalgebra::{DMatrix, DVector};

mod system;
mod terms;

pub use system::{sum_is_exact, LqSystem};
pub(crate) use terms::{
    emit_consensus_square, emit_projection, for_each_estimate_term, he_add, impl_positions,
    laplacian_row, Positions,
};

/// Which entries of W are free. `Star` (the default) couples ε_x with every block ỹ_·j and
/// each block with itself, never two blocks with each other: the LMI then has a chordal
/// sparsity pattern (cliques {ε_x, w, ỹ_·j, e_·j, e_x,j}) that Clarabel decomposes.
/// `Full` is a dense W, affordable for N ≤ 4. `Block` (continuous mode, [`super::block`]) is a
/// W of the star pattern fixed up to N + N(N + 1)/2 numbers (block diagonal in the coordinates
/// ȳ_·j = ỹ_·j − 1 ε_x,j, with the shapes of Lemma 1): its SDP has one cone of size 2N; in
/// periodic mode ([`super::sampled::block`]) a W in the predicted estimates with Stein shapes,
/// cones of size 2N and 3N.
/// `Auto` is resolved by [`WStructure::resolve`] before any problem is built.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, clap::ValueEnum, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum WStructure {
    Star,
    Full,
    Block,
    Auto,
}

impl WStructure {
    pub fn name(self) -> &'static str {
        match self {
            WStructure::Star => "star",
            WStructure::Full => "full",
            WStructure::Block => "block",
            WStructure::Auto => "auto",
        }
    }

    /// From this many players on, `Auto` is `Block` in continuous mode: the star LMI at N = 20
    /// took 380 s and 8.4 GB where the block certificate took 12 s and 0.13 GB
    /// (proofs/certify.md §9), and at N = 10 the star one takes 17 s.
    pub const BLOCK_FROM: usize = 12;

    /// From this many players on, `Auto` is `Block` in periodic mode: at N = 8 (β = 10,
    /// h = 0.005, rate search only) the star LMI over ξ = (z, e) took 191 s and 1.7 GB for rate
    /// 0.0518 where the block certificate took 5.5 s and 93 MB for 0.0481; at N = 10, 751 s and
    /// 4.8 GB against 16 s and 0.2 GB (proofs/certify.md §10).
    pub const BLOCK_FROM_PERIODIC: usize = 8;

    /// From this many players on, `Auto` is `Block` in event mode: on proofs/data/g10.toml
    /// (N = 10, β = 10, h = 0.005, σ_i = 10⁻⁴/d_i) the block certificate of the event law took
    /// 49 s and 0.35 GB for rate 0.0421, the star LMI over ξ = (z, e) 22 minutes and 5.7 GB for
    /// 0.0514; the block one certifies far smaller σ_i (σ scale 3.77 against 736,
    /// proofs/certify.md §11), and its report names the star LMI when it fails.
    pub const BLOCK_FROM_EVENT: usize = 10;

    /// The player count from which `Auto` is `Block` in `mode`.
    pub fn block_from(mode: super::CertifyMode) -> usize {
        match mode {
            super::CertifyMode::Continuous => Self::BLOCK_FROM,
            super::CertifyMode::Periodic => Self::BLOCK_FROM_PERIODIC,
            super::CertifyMode::Event => Self::BLOCK_FROM_EVENT,
        }
    }

    /// `Auto` made concrete: `Block` from [`WStructure::block_from`] players on (continuous
    /// mode §9, the periodic law §10, the event law §11 of proofs/certify.md), else `Star`;
    /// every other structure is kept.
    pub fn resolve(self, n: usize, mode: super::CertifyMode) -> Self {
        match self {
            WStructure::Auto if n >= Self::block_from(mode) => WStructure::Block,
            WStructure::Auto => WStructure::Star,
            other => other,
        }
    }
}

/// Index layout of ξ = (z, w, e_x, e_y).
#[derive(Debug, Clone, Copy)]
pub struct Layout {
    pub n: usize,
    pub event: bool,
}

impl Layout {
    pub fn nz(&self) -> usize {
        self.n + self.n * self.n
    }
    /// dim ξ.
    pub fn dim(&self) -> usize {
        let base = self.nz() + self.n;
        if self.event {
            base + self.nz()
        } else {
            base
        }
    }
    /// ε_x,i.
    pub fn x(&self, i: usize) -> usize {
        i
    }
    /// ỹ_ij (player i's estimate of player j).
    pub fn y(&self, i: usize, j: usize) -> usize {
        self.n + j * self.n + i
    }
    /// w_i.
    pub fn w(&self, i: usize) -> usize {
        self.nz() + i
    }
    /// e_x,i.
    pub fn ex(&self, i: usize) -> usize {
        self.nz() + self.n + i
    }
    /// e_y,ij.
    pub fn ey(&self, i: usize, j: usize) -> usize {
        self.nz() + 2 * self.n + j * self.n + i
    }
    /// Block of a z index: `None` for ε_x, `Some(j)` for ỹ_·j.
    pub fn z_block(&self, p: usize) -> Option<usize> {
        if p < self.n {
            None
        } else {
            Some((p - self.n) / self.n)
        }
    }
}

impl_positions!(Layout);

/// A decision variable of the SDP.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Var {
    /// W_pq = W_qp, p ≤ q, index into [`Variables::w_pairs`].
    W(usize),
    /// λ_i (slope multiplier).
    Lambda(usize),
    /// τ_i (S-procedure multiplier of (no_trigger_con)).
    Tau(usize),
}

/// The free entries of a symmetric d×d matrix variable (W, or every P_k of the sampled LMI).
pub(crate) struct FreeEntries {
    /// (p, q), p ≤ q, in the order q, then p.
    pub pairs: Vec<(usize, usize)>,
    /// index[p·d + q] = index[q·d + p]: the pair of the entry, `usize::MAX` when it is fixed at 0.
    pub index: Vec<usize>,
    /// For each row r, the columns p with entry (r, p) free.
    pub rows: Vec<Vec<usize>>,
}

impl FreeEntries {
    pub(crate) fn new(d: usize, free: impl Fn(usize, usize) -> bool) -> Self {
        let mut pairs = Vec::new();
        let mut index = vec![usize::MAX; d * d];
        for q in 0..d {
            for p in 0..=q {
                if free(p, q) {
                    index[p * d + q] = pairs.len();
                    index[q * d + p] = pairs.len();
                    pairs.push((p, q));
                }
            }
        }
        let rows = (0..d)
            .map(|r| (0..d).filter(|&p| index[r * d + p] != usize::MAX).collect())
            .collect();
        Self { pairs, index, rows }
    }
}

/// The free entries of W and the multipliers, with their positions in the SDP vector.
#[derive(Debug, Clone)]
pub struct Variables {
    pub nz: usize,
    pub n: usize,
    pub event: bool,
    /// Which W this is (its free entries: `Block` has the star pattern).
    pub structure: WStructure,
    /// (p, q), p ≤ q.
    pub w_pairs: Vec<(usize, usize)>,
    /// w_index[p][q] for p ≤ q (and mirrored), `usize::MAX` when the entry is fixed at 0.
    w_index: Vec<usize>,
    /// For each row r of W, the columns p with W_rp free.
    pub w_rows: Vec<Vec<usize>>,
}

impl Variables {
    pub fn new(layout: Layout, structure: WStructure) -> Self {
        let nz = layout.nz();
        let n = layout.n;
        let free = |p: usize, q: usize| match structure {
            WStructure::Full => true,
            // (`Auto` is resolved before; if not, it is the star pattern)
            WStructure::Star | WStructure::Block | WStructure::Auto => {
                match (layout.z_block(p), layout.z_block(q)) {
                    (Some(a), Some(b)) => a == b,
                    _ => true,
                }
            }
        };
        let FreeEntries {
            pairs: w_pairs,
            index: w_index,
            rows: w_rows,
        } = FreeEntries::new(nz, free);
        Self {
            nz,
            n,
            event: layout.event,
            structure,
            w_pairs,
            w_index,
            w_rows,
        }
    }

    /// The variable W_pq, if free.
    pub fn w(&self, p: usize, q: usize) -> Option<Var> {
        let k = self.w_index[p * self.nz + q];
        (k != usize::MAX).then_some(Var::W(k))
    }

    /// Length of the SDP vector: W entries, λ, then τ (event mode).
    pub fn len(&self) -> usize {
        self.w_pairs.len() + self.n + if self.event { self.n } else { 0 }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Position of a variable in the SDP vector.
    pub fn position(&self, v: Var) -> usize {
        match v {
            Var::W(k) => k,
            Var::Lambda(i) => self.w_pairs.len() + i,
            Var::Tau(i) => self.w_pairs.len() + self.n + i,
        }
    }

    /// W as a dense symmetric matrix from an SDP vector.
    pub fn w_matrix(&self, values: &[f64]) -> DMatrix<f64> {
        let mut w = DMatrix::zeros(self.nz, self.nz);
        for (k, &(p, q)) in self.w_pairs.iter().enumerate() {
            w[(p, q)] = values[k];
            w[(q, p)] = values[k];
        }
        w
    }
}

/// Receives the terms of an LMI block: `add(p, q, var, factors)` adds x_var · Π factors to the
/// symmetric entry {p, q}, where `var` is the position of the decision variable in the SDP
/// vector (each unordered entry is described once; the matrix is its symmetric closure).
pub trait Sink {
    fn add(&mut self, p: usize, q: usize, var: usize, factors: &[f64]);
}

/// How w = P_𝒳(u) − P_𝒳(u*) is related to v = u − u*.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ProjectionModel {
    /// Box constraints: per coordinate w_i (v_i − w_i) ≥ 0 (slope in [0, 1]), multiplier λ_i ≥ 0.
    /// This is what `certify` uses: it holds for every trajectory.
    Sector,
    /// No constraint is ever active: w = v, imposed by −μ_i (w_i − v_i)² with μ_i ≥ 0
    /// (Finsler's lemma). For the linear loop only (a reference, and the test that the
    /// certificate then approaches the spectral abscissa).
    Identity,
}

/// The S-procedure data of (no_trigger_con): σ_i of (eq: rho).
#[derive(Debug, Clone)]
pub struct EventData {
    pub sigma: Vec<f64>,
}

/// The nonzeros of A_γ = A + γI (state matrix of z without w, e), as (row, col, factors).
fn a_gamma_entries(sys: &LqSystem, lay: Layout, gamma: f64) -> Vec<(usize, usize, Vec<f64>)> {
    let n = sys.n;
    let mut out = Vec::new();
    for i in 0..n {
        out.push((lay.x(i), lay.x(i), vec![-1.0]));
    }
    for_each_estimate_term(sys, |i, j, input, f| {
        out.push((lay.y(i, j), input.positions(&lay).0, f));
    });
    if gamma != 0.0 {
        for p in 0..lay.nz() {
            out.push((p, p, vec![gamma]));
        }
    }
    out
}

/// The nonzeros of E (event errors into ż), as (row in z, column index in ξ, factors).
fn e_entries(sys: &LqSystem, lay: Layout) -> Vec<(usize, usize, Vec<f64>)> {
    let mut out = Vec::new();
    for_each_estimate_term(sys, |i, j, input, f| {
        out.push((lay.y(i, j), input.positions(&lay).1, f));
    });
    out
}

/// Emits every term of Φ_γ into `sink`. `event` is `None` in continuous mode (e = 0).
pub fn build_phi<S: Sink + ?Sized>(
    sys: &LqSystem,
    vars: &Variables,
    gamma: f64,
    event: Option<&EventData>,
    sink: &mut S,
) {
    build_phi_with(sys, vars, gamma, event, ProjectionModel::Sector, sink)
}

/// [`build_phi`] with a choice of [`ProjectionModel`].
pub fn build_phi_with<S: Sink + ?Sized>(
    sys: &LqSystem,
    vars: &Variables,
    gamma: f64,
    event: Option<&EventData>,
    projection: ProjectionModel,
    sink: &mut S,
) {
    let n = sys.n;
    let lay = Layout {
        n,
        event: event.is_some(),
    };
    // He(W A_γ) on (z, z): X_pq = Σ_r W_pr (A_γ)_rq.
    for (r, q, f) in a_gamma_entries(sys, lay, gamma) {
        for &p in &vars.w_rows[r] {
            if let Some(v) = vars.w(p, r) {
                he_add(sink, p, q, vars.position(v), &f);
            }
        }
    }
    // 2 zᵀ W B w with B = [I_N; 0]: Φ_{z_p, w_i} = W_{p, x_i}.
    for i in 0..n {
        for &p in &vars.w_rows[lay.x(i)] {
            if let Some(v) = vars.w(p, lay.x(i)) {
                sink.add(p, lay.w(i), vars.position(v), &[1.0]);
            }
        }
    }
    // 2 Σ λ_i w_i (v_i − w_i), v_i = ε_x,i − α Σ_j M_ij ỹ_ij.
    for i in 0..n {
        let var = vars.position(Var::Lambda(i));
        emit_projection(sys, &lay, i, projection, var, sink);
    }
    let Some(ev) = event else { return };
    // 2 zᵀ W E e: Φ_{z_p, e_q} = Σ_r W_pr E_rq.
    for (r, q, f) in e_entries(sys, lay) {
        for &p in &vars.w_rows[r] {
            if let Some(v) = vars.w(p, r) {
                sink.add(p, q, vars.position(v), &f);
            }
        }
    }
    // Σ_i τ_i (σ_i Σ_m ((L(ỹ + e_y))_·m)_i² − e_x,i² − Σ_m e_y,im²)   (no_trigger_con)
    for i in 0..n {
        let v = vars.position(Var::Tau(i));
        let row = laplacian_row(sys, i);
        for m in 0..n {
            emit_consensus_square(&lay, &row, m, ev.sigma[i], v, sink);
            sink.add(lay.ey(i, m), lay.ey(i, m), v, &[-1.0]);
        }
        sink.add(lay.ex(i), lay.ex(i), v, &[-1.0]);
    }
}

/// The continuous-mode closed loop with the projection replaced by a fixed slope k_i ∈ [0, 1]:
/// ż = (A + B diag(k) C) z, the matrix whose spectral abscissa bounds every certified rate.
pub fn closed_loop_matrix(sys: &LqSystem, slope: &DVector<f64>) -> DMatrix<f64> {
    let n = sys.n;
    let lay = Layout { n, event: false };
    let nz = lay.nz();
    let mut a = DMatrix::zeros(nz, nz);
    for (r, q, f) in a_gamma_entries(sys, lay, 0.0) {
        a[(r, q)] += f.iter().product::<f64>();
    }
    for i in 0..n {
        a[(lay.x(i), lay.x(i))] += slope[i];
        for j in 0..n {
            a[(lay.x(i), lay.y(i, j))] -= slope[i] * sys.alpha * sys.m[(i, j)];
        }
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::certify::verify::EvalSink;
    use crate::network::Digraph;

    fn ring(n: usize) -> Digraph {
        let a = DMatrix::from_fn(n, n, |i, j| {
            if j == (i + n - 1) % n || (i == 0 && j == 2 % n && n > 2) {
                1.0
            } else {
                0.0
            }
        });
        Digraph::from_adjacency(a).unwrap()
    }

    /// Φ_γ by dense matrix algebra, straight from the quadratic form in the module docs.
    fn dense_phi(
        sys: &LqSystem,
        w: &DMatrix<f64>,
        lambda: &[f64],
        tau: &[f64],
        sigma: &[f64],
        gamma: f64,
    ) -> DMatrix<f64> {
        let n = sys.n;
        let lay = Layout { n, event: true };
        let (nz, d) = (lay.nz(), lay.dim());
        let a = closed_loop_matrix(sys, &DVector::zeros(n));
        let mut bw = DMatrix::<f64>::zeros(nz, n);
        let mut c = DMatrix::<f64>::zeros(n, nz);
        for i in 0..n {
            bw[(i, i)] = 1.0;
            c[(i, lay.x(i))] = 1.0;
            for j in 0..n {
                c[(i, lay.y(i, j))] = -sys.alpha * sys.m[(i, j)];
            }
        }
        let ne = nz;
        let mut e = DMatrix::<f64>::zeros(nz, ne);
        // e columns: e_x,j at j, e_y,ij at n + j n + i
        for j in 0..n {
            for i in 0..n {
                e[(lay.y(i, j), j)] += sys.beta * sys.adjacency[(i, j)];
                for k in 0..n {
                    e[(lay.y(i, j), n + j * n + k)] -= sys.beta * sys.h_blocks[j][(i, k)];
                }
            }
        }
        // Σ_j a_ij Δ_ij as a linear map of (z, e): rows (i, m)
        let mut g = DMatrix::<f64>::zeros(n * n, d);
        for i in 0..n {
            for m in 0..n {
                for k in 0..n {
                    g[(i * n + m, lay.y(k, m))] += sys.laplacian[(i, k)];
                    g[(i * n + m, lay.ey(k, m))] += sys.laplacian[(i, k)];
                }
            }
        }
        let mut phi = DMatrix::<f64>::zeros(d, d);
        let wa = w * &a;
        phi.view_mut((0, 0), (nz, nz))
            .copy_from(&(&wa + wa.transpose() + w * (2.0 * gamma)));
        let lam = DMatrix::from_diagonal(&DVector::from_column_slice(lambda));
        let zw = w * &bw + c.transpose() * &lam;
        phi.view_mut((0, nz), (nz, n)).copy_from(&zw);
        phi.view_mut((nz, 0), (n, nz)).copy_from(&zw.transpose());
        phi.view_mut((nz, nz), (n, n)).copy_from(&(&lam * -2.0));
        let we = w * &e;
        phi.view_mut((0, nz + n), (nz, ne)).copy_from(&we);
        phi.view_mut((nz + n, 0), (ne, nz))
            .copy_from(&we.transpose());
        for i in 0..n {
            for m in 0..n {
                let row = g.row(i * n + m).into_owned();
                phi += row.transpose() * row * (tau[i] * sigma[i]);
                phi[(lay.ey(i, m), lay.ey(i, m))] -= tau[i];
            }
            phi[(lay.ex(i), lay.ex(i))] -= tau[i];
        }
        phi
    }

    #[test]
    fn phi_matches_the_dense_formula() {
        let n = 3;
        let g = ring(n);
        let m = DMatrix::from_row_slice(3, 3, &[2.0, 0.5, -0.3, 0.4, 1.5, 0.2, 0.1, -0.6, 1.8]);
        let sys = LqSystem::new(m, &g, 0.3, 1.7);
        let lay = Layout { n, event: true };
        let vars = Variables::new(lay, WStructure::Full);
        let values: Vec<f64> = (0..vars.len())
            .map(|k| ((k * 37 % 101) as f64) / 50.0 - 0.7)
            .collect();
        let sigma = vec![0.3, 0.5, 0.2];
        let ev = EventData {
            sigma: sigma.clone(),
        };
        let mut sink = EvalSink::new(&values, lay.dim(), 2);
        build_phi(&sys, &vars, 0.25, Some(&ev), &mut sink);
        let (phi, rho) = sink.finish();
        let w = vars.w_matrix(&values);
        let lambda: Vec<f64> = (0..n)
            .map(|i| values[vars.position(Var::Lambda(i))])
            .collect();
        let tau: Vec<f64> = (0..n).map(|i| values[vars.position(Var::Tau(i))]).collect();
        let reference = dense_phi(&sys, &w, &lambda, &tau, &sigma, 0.25);
        let diff = (&phi - &reference).abs().max();
        assert!(diff < 1e-12, "max |Φ − Φ_ref| = {diff}");
        // the rounding bound is small but covers the difference to the reference
        assert!(
            rho > 0.0 && rho < 1e-10 && diff <= rho * 10.0,
            "rho {rho}, diff {diff}"
        );
    }

    #[test]
    fn star_structure_has_no_cross_block_entries() {
        let lay = Layout { n: 4, event: false };
        let v = Variables::new(lay, WStructure::Star);
        assert!(v.w(lay.y(0, 1), lay.y(2, 1)).is_some());
        assert!(v.w(lay.y(0, 1), lay.y(0, 2)).is_none());
        assert!(v.w(lay.x(3), lay.y(0, 2)).is_some());
        // N(N+1)/2 + N·N² + N·N(N+1)/2
        assert_eq!(v.w_pairs.len(), 10 + 64 + 40);
    }
}
