//! A block certificate of the periodic law as run (proofs/certify.md §10, issue #14;
//! `--structure block --mode periodic`): the SDP keeps PSD cones of size 2N and 3N only,
//! instead of the cliques of size 4N + 1 of the star LMI over ξ = (z, e) (§8.5).
//!
//! **Coordinates.** Under the periodic law every player broadcasts at every check, so on
//! [t_k, t_{k+1}) the held consensus input of block j, u_j = ŷ_·j − 1 x̂_j (shifted by the
//! equilibrium), is ȳ_·j(t_k) with ȳ_·j = ỹ_·j − 1 ε_x,j, and e_x = x̂ − x. With (1) and L1 = 0,
//!
//!   ε̇_x = −ε_x + w,   ė_x = ε_x − w,   u̇_j = 0,   ȳ_·j(t) = G_j(s) u_j + 1 e_x,j,
//!   G_j(s) = I − β s H_j,   s = t − t_k,
//!   v(s) = (I − αM) ε_x − α Σ_j diag(M_·j) (G_j(s) u_j + 1 e_x,j),
//!
//! and at the check (s: h → 0) ε_x⁺ = ε_x, e_x⁺ = 0, u_j⁺ = ȳ_·j(h). The state ζ = (ε_x, e_x, u)
//! has dimension 2N + N². The predicted estimate p_j = G_j u_j + 1 e_x,j (G_j = G_j(h): where
//! ȳ_·j lands at the next check) moves only with the x-loop, ṗ_j = 1 (ε_x,j − w_j), and the
//! check maps it by the held consensus map alone, p_j⁺ = G_j p_j⁻.
//!
//! **Certificate.** W(ζ, s) = Xᵀ P_X(s) X + Σ_j θ_j p_jᵀ S_j(s) p_j with X = (ε_x, e_x), P_X(s)
//! linear on each of K clock segments (nodes s_k = k h/K),
//! θ_j > 0, slope multipliers λ constant on each segment, and the fixed shapes
//! S_j(s) = S_j − (s/h)(1 − c) I with G_jᵀ S_j G_j − S_j = −I (Stein; needs ρ(G_j) < 1) and
//! c = [`JUMP_SHARE`]: the flow dissipates θ_j (1 − c)/h ‖p_j‖² and the jump keeps θ_j c ‖p_j‖².
//! Blocks: P_X(s_k) ≻ 0 and θ_j S_j(s_k) ≻ 0 at every node; the flow form at both ends of every
//! segment (in (ζ, w); affine in s there); the jump W(ζ⁻, h) − W(ζ⁺, 0), block diagonal in
//! (X, p). `certify`'s verification checks them in full (dimensions 3N + N² and 2N + N²;
//! W(·, s_k) as forms in ζ);
//! the SDP ([`solve`]) works on the flow forms Schur-complemented over every p_j.

use crate::certify::lmi::{he_add, LqSystem, Sink};
use crate::certify::verify::EvalSink;
use nalgebra::DMatrix;

/// Index layout: the argument ζ = (ε_x, e_x, u) of W, and w after it in the flow blocks.
#[derive(Debug, Clone, Copy)]
pub struct BlockLayout {
    pub n: usize,
}

impl BlockLayout {
    pub fn eps(&self, i: usize) -> usize {
        i
    }
    pub fn ex(&self, i: usize) -> usize {
        self.n + i
    }
    /// u_ij: the held input of estimate y_ij (block j).
    pub fn u(&self, i: usize, j: usize) -> usize {
        2 * self.n + j * self.n + i
    }
    pub fn w(&self, i: usize) -> usize {
        2 * self.n + self.n * self.n + i
    }
    /// dim ζ = 2N + N².
    pub fn state_dim(&self) -> usize {
        2 * self.n + self.n * self.n
    }
    /// dim (ζ, w).
    pub fn flow_dim(&self) -> usize {
        3 * self.n + self.n * self.n
    }
}

/// c of the shape profile S_j(s) = S_j − (s/h)(1 − c) I: the jump keeps θ_j c I of margin, the
/// flow dissipates θ_j (1 − c)/h ‖p_j‖². Dyadic, so every factor built from it is exact.
pub const JUMP_SHARE: f64 = 1.0 / 16.0;

/// The block certificate of the periodic loop at one check period: layout, shapes and the
/// positions of the certificate's numbers (P_X at every node in svec order, θ_j, λ on every
/// segment).
#[derive(Debug, Clone)]
pub struct BlockSampledLmi {
    pub lay: BlockLayout,
    pub h: f64,
    /// K.
    pub segments: usize,
    /// S_j (Stein: G_jᵀ S_j G_j − S_j = −I, G_j = I − β h H_j).
    pub shapes: Vec<DMatrix<f64>>,
}

/// svec position of (a, b) in an upper triangle.
pub(super) fn tri(a: usize, b: usize) -> usize {
    let (a, b) = (a.min(b), a.max(b));
    b * (b + 1) / 2 + a
}

/// A linear form's terms: (position, factors).
pub(super) type Terms = Vec<(usize, Vec<f64>)>;

/// Where a block certificate keeps P_X(s) = P_X on X = (ε_x, e_x) (indices 0..2N of its state)
/// and w in its flow blocks.
pub(super) struct ClockX<'a> {
    pub n: usize,
    /// K.
    pub segments: usize,
    pub h: f64,
    /// Position of P_X(s_node)_ab.
    pub p: &'a dyn Fn(usize, usize, usize) -> usize,
    /// Index of w_i.
    pub w: &'a dyn Fn(usize) -> usize,
}

/// The SDP objective of both block certificates on a certificate vector of `len` numbers: the
/// traces of P_X(s_k) (`diag(node, a)` the position of P_X(s_node)_aa, 2N entries at each of
/// `nodes` nodes) over 2N·nodes, and the numbers of `nonnegative` over N. The LMI is
/// homogeneous; this keeps the point bounded (free multipliers get 0).
pub(super) fn clock_objective(
    len: usize,
    n: usize,
    nodes: usize,
    diag: impl Fn(usize, usize) -> usize,
    nonnegative: std::ops::Range<usize>,
) -> Vec<f64> {
    let mut c = vec![0.0; len];
    for node in 0..nodes {
        for a in 0..2 * n {
            c[diag(node, a)] = 1.0 / (2 * n * nodes) as f64;
        }
    }
    for v in nonnegative {
        c[v] = 1.0 / n as f64;
    }
    c
}

/// The flow of X = (ε_x, e_x) on `segment` at `node`: Xᵀ Ṗ_X X + 2 Xᵀ P_X Ẋ + 2γ Xᵀ P_X X,
/// Ẋ = (−ε_x + w, ε_x − w) (both block certificates: ė_x = −ẋ since x̂ is held).
pub(super) fn emit_x_flow(
    c: &ClockX,
    segment: usize,
    node: usize,
    gamma: f64,
    sink: &mut dyn Sink,
) {
    let n = c.n;
    let rate = c.segments as f64 / c.h;
    for b in 0..2 * n {
        for a in 0..=b {
            sink.add(a, b, (c.p)(segment + 1, a, b), &[rate]);
            sink.add(a, b, (c.p)(segment, a, b), &[-rate]);
            if gamma != 0.0 {
                sink.add(a, b, (c.p)(node, a, b), &[2.0, gamma]);
            }
        }
    }
    for r in 0..2 * n {
        let i = r % n;
        let sign = if r < n { 1.0 } else { -1.0 };
        for (col, k) in [(i, -sign), ((c.w)(i), sign)] {
            for q in 0..2 * n {
                he_add(sink, q, col, (c.p)(node, q, r), &[k]);
            }
        }
    }
}

impl BlockSampledLmi {
    /// With no shapes when some held consensus map G_j = I − βhH_j does not contract (then
    /// W has no p part, no block can be proved and [`solve`] reports infeasibility).
    pub fn new(sys: &LqSystem, h: f64, segments: usize) -> Self {
        Self {
            lay: BlockLayout { n: sys.n },
            h,
            segments: segments.max(1),
            shapes: if h > 0.0 {
                shapes(sys, h).unwrap_or_default()
            } else {
                Vec::new()
            },
        }
    }

    /// Every G_j contracts (the shapes exist).
    pub fn has_shapes(&self) -> bool {
        self.shapes.len() == self.lay.n
    }

    fn np(&self) -> usize {
        let d = 2 * self.lay.n;
        d * (d + 1) / 2
    }
    pub fn nodes(&self) -> usize {
        self.segments + 1
    }
    /// Position of P_X(s_node)_ab.
    pub fn p(&self, node: usize, a: usize, b: usize) -> usize {
        node * self.np() + tri(a, b)
    }
    /// Position of θ_j.
    pub fn theta(&self, j: usize) -> usize {
        self.nodes() * self.np() + j
    }
    /// Position of λ_i on `segment`.
    pub fn lambda(&self, segment: usize, i: usize) -> usize {
        self.nodes() * self.np() + self.lay.n + segment * self.lay.n + i
    }
    pub fn len(&self) -> usize {
        self.nodes() * self.np() + self.lay.n * (1 + self.segments)
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// θ and λ: the numbers that must be ≥ 0.
    pub fn nonnegative(&self) -> std::ops::Range<usize> {
        self.nodes() * self.np()..self.len()
    }
    /// s_node / h = fl(node/K) (one rounding, none for K a power of two: a derived data value
    /// inside the verification's allowance, like s_node and (s/h)(1 − c), which have two).
    pub fn clock(&self, node: usize) -> f64 {
        node as f64 / self.segments as f64
    }
    /// s at `node`.
    pub fn s(&self, node: usize) -> f64 {
        self.h * self.clock(node)
    }
    /// (s/h)(1 − c): how much of I the shape has lost at `node`.
    fn lost(&self, node: usize) -> f64 {
        self.clock(node) * (1.0 - JUMP_SHARE)
    }

    /// The SDP's objective on the certificate vector: the traces of the P_X(s_k) over 2N(K + 1)
    /// and θ, λ over N (the LMI is homogeneous; this keeps the point bounded).
    pub fn objective(&self) -> Vec<f64> {
        clock_objective(
            self.len(),
            self.lay.n,
            self.nodes(),
            |node, a| self.p(node, a, a),
            self.nonnegative(),
        )
    }

    /// P_X at `node` from a certificate vector.
    pub fn p_matrix(&self, node: usize, x: &[f64]) -> DMatrix<f64> {
        let d = 2 * self.lay.n;
        DMatrix::from_fn(d, d, |a, b| x[self.p(node, a, b)])
    }

    /// S_j(s_node) = S_j − (s/h)(1 − c) I (float).
    pub fn shape_at(&self, j: usize, node: usize) -> DMatrix<f64> {
        let n = self.lay.n;
        &self.shapes[j] - DMatrix::<f64>::identity(n, n) * self.lost(node)
    }

    /// P_X(s_node) ≻ 0: the certificate's own numbers (exact).
    pub fn emit_lyapunov_x(&self, node: usize, sink: &mut dyn Sink) {
        for b in 0..2 * self.lay.n {
            for a in 0..=b {
                sink.add(a, b, self.p(node, a, b), &[1.0]);
            }
        }
    }

    /// The terms of p_j,a = u_aj − β h Σ_l H_j(a, l) u_lj + e_x,j in ζ.
    fn p_terms(&self, sys: &LqSystem, j: usize, a: usize) -> Terms {
        let lay = self.lay;
        let hj = &sys.h_blocks[j];
        let mut t = vec![(lay.u(a, j), vec![]), (lay.ex(j), vec![])];
        for l in 0..self.lay.n {
            if hj[(a, l)] != 0.0 {
                t.push((lay.u(l, j), vec![-sys.beta, self.h, hj[(a, l)]]));
            }
        }
        t
    }

    /// θ_j p_jᵀ C p_j in ζ, C_ab = Σ of the factor lists `coeff(a, b)` (ordered pairs of terms;
    /// off the diagonal each carries ½, the sink's entry {p, q} counting twice in the form).
    fn emit_p_form(
        &self,
        sys: &LqSystem,
        j: usize,
        coeff: &dyn Fn(usize, usize) -> Vec<Vec<f64>>,
        sink: &mut dyn Sink,
    ) {
        let n = self.lay.n;
        let all: Vec<Terms> = (0..n).map(|a| self.p_terms(sys, j, a)).collect();
        let var = self.theta(j);
        for a in 0..n {
            for b in 0..n {
                for c in coeff(a, b) {
                    for (p, f) in &all[a] {
                        for (q, g) in &all[b] {
                            let mut fac = c.clone();
                            fac.extend_from_slice(f);
                            fac.extend_from_slice(g);
                            if p != q {
                                fac.push(0.5);
                            }
                            sink.add(*p, *q, var, &fac);
                        }
                    }
                }
            }
        }
    }

    /// The entries of S_j(s_node) as factor lists.
    fn shape_coeff(&self, j: usize, node: usize) -> impl Fn(usize, usize) -> Vec<Vec<f64>> + '_ {
        let lost = self.lost(node);
        move |a, b| {
            let mut c = Vec::new();
            let s = self.shapes[j][(a, b)];
            if s != 0.0 {
                c.push(vec![s]);
            }
            if a == b && lost != 0.0 {
                c.push(vec![-lost]);
            }
            c
        }
    }

    /// W(ζ, s_node) in ζ = (ε_x, e_x, u): Xᵀ P_X X + Σ_j θ_j p_jᵀ S_j(s) p_j (float use only: the
    /// γ slope of the flow).
    pub fn emit_w(&self, sys: &LqSystem, node: usize, sink: &mut dyn Sink) {
        self.emit_lyapunov_x(node, sink);
        for j in 0..self.shapes.len() {
            self.emit_p_form(sys, j, &self.shape_coeff(j, node), sink);
        }
    }

    /// The flow of X = (ε_x, e_x) on `segment` at `node`.
    pub fn emit_x_flow(&self, segment: usize, node: usize, gamma: f64, sink: &mut dyn Sink) {
        let lay = self.lay;
        let clock = ClockX {
            n: lay.n,
            segments: self.segments,
            h: self.h,
            p: &|node, a, b| self.p(node, a, b),
            w: &|i| lay.w(i),
        };
        emit_x_flow(&clock, segment, node, gamma, sink);
    }

    /// The flow form on `segment` at its node `node` (segment or segment + 1), in (ζ, w):
    ///
    ///   d/dt W + 2γW + 2 Σ_i λ_i w_i (v_i(s) − w_i),   s = s_node,
    ///   d/dt W = (X part) + Σ_j θ_j (p_jᵀ Ṡ_j p_j + 2 p_jᵀ S_j(s) 1 (ε_x,j − w_j)),
    ///
    /// Ṡ_j = −(1 − c)/h I, v(s) = (I − αM) ε_x − α Σ_j diag(M_·j) (G_j(s) u_j + 1 e_x,j).
    pub fn emit_flow(
        &self,
        sys: &LqSystem,
        segment: usize,
        node: usize,
        gamma: f64,
        sink: &mut dyn Sink,
    ) {
        let lay = self.lay;
        let n = lay.n;
        self.emit_x_flow(segment, node, gamma, sink);
        let lost = self.lost(node);
        let inv_h = 1.0 / self.h;
        for j in 0..self.shapes.len() {
            // θ_j p_jᵀ (Ṡ + 2γ S_j(s)) p_j
            let coeff = |a: usize, b: usize| {
                let mut c = Vec::new();
                let s = self.shapes[j][(a, b)];
                if gamma != 0.0 && s != 0.0 {
                    c.push(vec![2.0, gamma, s]);
                }
                if a == b {
                    c.push(vec![-(1.0 - JUMP_SHARE), inv_h]);
                    if gamma != 0.0 && lost != 0.0 {
                        c.push(vec![-2.0, gamma, lost]);
                    }
                }
                c
            };
            self.emit_p_form(sys, j, &coeff, sink);
            // 2 θ_j p_jᵀ S_j(s) 1 (ε_x,j − w_j)
            let var = self.theta(j);
            for a in 0..n {
                let mut row: Vec<f64> = (0..n)
                    .map(|b| self.shapes[j][(a, b)])
                    .filter(|&s| s != 0.0)
                    .collect();
                if lost != 0.0 {
                    row.push(-lost);
                }
                for (q, f) in self.p_terms(sys, j, a) {
                    for &s in &row {
                        for (col, sign) in [(lay.eps(j), 1.0), (lay.w(j), -1.0)] {
                            let mut fac = vec![sign, s];
                            fac.extend_from_slice(&f);
                            sink.add(q, col, var, &fac);
                        }
                    }
                }
            }
        }
        // 2 λ_i w_i (v_i(s) − w_i)
        let s = self.s(node);
        let (alpha, beta) = (sys.alpha, sys.beta);
        for i in 0..n {
            let var = self.lambda(segment, i);
            let w = lay.w(i);
            sink.add(lay.eps(i), w, var, &[1.0]);
            for k in 0..n {
                let m = sys.m[(i, k)];
                if m != 0.0 {
                    sink.add(lay.eps(k), w, var, &[-alpha, m]);
                    sink.add(lay.ex(k), w, var, &[-alpha, m]);
                    // −α M_ik [G_k(s) u_k]_i = −α M_ik u_ik + α β s M_ik Σ_l H_k(i, l) u_lk
                    sink.add(lay.u(i, k), w, var, &[-alpha, m]);
                    if s != 0.0 {
                        let hk = &sys.h_blocks[k];
                        for l in 0..n {
                            if hk[(i, l)] != 0.0 {
                                sink.add(lay.u(l, k), w, var, &[alpha, beta, s, m, hk[(i, l)]]);
                            }
                        }
                    }
                }
            }
            sink.add(w, w, var, &[-2.0]);
        }
    }

    /// The jump block (required ≻ 0) in (ε_x, e_x, p) with p_j = G_j u_j + 1 e_x,j before the
    /// check: W(ζ⁻, h) − W(ζ⁺, 0), where ζ⁺ = (ε_x, 0, u⁺ = p⁻) so p⁺ = G_j p⁻. It is
    /// block diagonal: P_X(h) − diag(P_X(0)_εε, 0) on X and θ_j (S_j(h) − G_jᵀ S_j G_j) on p_j.
    /// Every pre-check state has such coordinates, so the block ≻ 0 gives the jump inequality.
    pub fn emit_jump(&self, sys: &LqSystem, sink: &mut dyn Sink) {
        let lay = self.lay;
        let n = lay.n;
        let last = self.segments;
        for b in 0..2 * n {
            for a in 0..=b {
                sink.add(a, b, self.p(last, a, b), &[1.0]);
                if b < n {
                    sink.add(a, b, self.p(0, a, b), &[-1.0]);
                }
            }
        }
        let (beta, h) = (sys.beta, self.h);
        for (j, s) in self.shapes.iter().enumerate() {
            let var = self.theta(j);
            // p_j index a ↦ ζ's u_aj slot
            let at = |a: usize| lay.u(a, j);
            for b in 0..n {
                for a in 0..=b {
                    if s[(a, b)] != 0.0 {
                        sink.add(at(a), at(b), var, &[s[(a, b)]]);
                    }
                }
                sink.add(at(b), at(b), var, &[-self.lost(last)]);
            }
            // −(G_jᵀ S_j G_j)_ab = −Σ_{c,d} G_ca S_cd G_db, G_ca = δ_ca − β h H_j(c, a)
            let hj = &sys.h_blocks[j];
            let column: Vec<Terms> = (0..n)
                .map(|c| {
                    let mut t = vec![(c, vec![])];
                    for a in 0..n {
                        if hj[(c, a)] != 0.0 {
                            t.push((a, vec![-beta, h, hj[(c, a)]]));
                        }
                    }
                    t
                })
                .collect();
            for c in 0..n {
                for d in 0..n {
                    let scd = s[(c, d)];
                    if scd == 0.0 {
                        continue;
                    }
                    for (a, f) in &column[c] {
                        for (b, g) in &column[d] {
                            let mut fac = vec![-1.0, scd];
                            fac.extend_from_slice(f);
                            fac.extend_from_slice(g);
                            if a != b {
                                fac.push(0.5);
                            }
                            sink.add(at(*a), at(*b), var, &fac);
                        }
                    }
                }
            }
        }
    }

    /// c = c_in c_out with ‖z(t)‖² ≤ c_out ‖ζ(t)‖² on every [t_k, t_{k+1}) and
    /// ‖ζ(0⁺)‖² ≤ c_in ‖z(0)‖², so the envelope is ‖z(t)‖ ≤ √(c λ_max(W(0)) / λ_min(W)) ‖z(0)‖
    /// e^{−γt}. z = (ε_x, ỹ), ỹ_·j = G_j(s) u_j + 1 (ε_x,j + e_x,j): ‖z‖ ≤ (1 + √N)‖ε_x‖ +
    /// √N ‖e_x‖ + g ‖u‖ with g ≥ ‖G_j(s)‖ (1 + βh‖H_j‖_F), so c_out = (1 + √N)² + N + g²; at
    /// t = 0⁺, e_x = 0 and u_j = ỹ_·j − 1 ε_x,j, so ‖ζ‖ ≤ ‖z‖ + √N ‖ε_x‖ and c_in = (1 + √N)².
    /// Rounded up.
    pub fn envelope_gain(&self, sys: &LqSystem) -> f64 {
        let n = sys.n as f64;
        let g = sys
            .h_blocks
            .iter()
            .map(|h| 1.0 + sys.beta * self.h * h.norm())
            .fold(1.0, f64::max);
        let root = 1.0 + n.sqrt();
        (root * root + n + g * g) * root * root * (1.0 + 1e-9)
    }

    /// D with Flow(γ + d) = Flow(γ) + d·D: 2·(W(·, s_node) in ζ) ⊕ 0 on w (float).
    pub fn gamma_slope(&self, sys: &LqSystem, node: usize, x: &[f64]) -> DMatrix<f64> {
        let mut sink = EvalSink::new(x, self.lay.flow_dim(), sys.data_units);
        self.emit_w(sys, node, &mut sink);
        sink.finish().0 * 2.0
    }
}

/// S_j with G_jᵀ S_j G_j − S_j = −I, G_j = I − β h H_j, by the doubling of the Smith iteration
/// (S = Σ_k (G_jᵀ)^k G_j^k, converging when ρ(G_j) < 1). `None` when some G_j does not contract.
pub fn shapes(sys: &LqSystem, h: f64) -> Option<Vec<DMatrix<f64>>> {
    let n = sys.n;
    let eye = DMatrix::<f64>::identity(n, n);
    sys.h_blocks
        .iter()
        .map(|hj| stein_shape(&(&eye - hj * (sys.beta * h))))
        .collect()
}

fn stein_shape(g: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = g.nrows();
    let mut s = DMatrix::<f64>::identity(n, n);
    let mut a = g.clone();
    for _ in 0..64 {
        s = &s + a.transpose() * &s * &a;
        a = &a * &a;
        let size = a.norm();
        if !(size.is_finite() && s.iter().all(|v| v.is_finite())) || size > 1e100 {
            return None;
        }
        if size < 1e-12 {
            return Some((&s + s.transpose()) * 0.5);
        }
    }
    None
}

/// Data of the reduced (Schur-complemented over p_j) flow at one node for block j.
#[cfg_attr(not(feature = "sdp"), allow(dead_code))]
pub(crate) struct ReducedFlow {
    /// a_j = (S(s)1)ᵀ D̂⁻¹ S(s)1: the coefficient of θ_j (ε_x,j − w_j)².
    pub(crate) total: f64,
    /// g_i = (B D̂⁻¹ S(s) 1)_i, B = G_j(s) G_j⁻¹: 2 (ε_x,j − w_j) Σ_i g_i b_i.
    pub(crate) cross: Vec<f64>,
    /// (i, ρ_ij) for M_ij ≠ 0: Σ_{l: M_lj ≠ 0} |R_il|, R = B D̂⁻¹ Bᵀ (bᵀRb ≤ Σ_i ρ_ij b_i²).
    pub(crate) rho: Vec<(usize, f64)>,
    /// 1 − (B 1)_i: the coefficient of e_x,j in ȳ_ij(s) beside B p_j.
    pub(crate) e_coeff: Vec<f64>,
    /// λ_min(D̂) (> 0, else no reduced form).
    pub(crate) d_min: f64,
}

/// The reduced flow data of every block at `node`, with D̂ = (1 − c)/h I − 2γ S_j(s) ≻ 0; `None`
/// when some D̂ is not positive definite (γ beyond block j's own rate) or G_j is singular.
#[cfg_attr(not(feature = "sdp"), allow(dead_code))]
pub(crate) fn reduced_flow(
    sys: &LqSystem,
    lmi: &BlockSampledLmi,
    node: usize,
    gamma: f64,
) -> Option<Vec<ReducedFlow>> {
    let n = sys.n;
    let eye = DMatrix::<f64>::identity(n, n);
    let ones = nalgebra::DVector::<f64>::from_element(n, 1.0);
    (0..n)
        .map(|j| {
            let hj = &sys.h_blocks[j];
            let g = &eye - hj * (sys.beta * lmi.h);
            let gs = &eye - hj * (sys.beta * lmi.s(node));
            // B = G_j(s) G_j⁻¹ (exactly I at s = h)
            let b = if node == lmi.segments {
                eye.clone()
            } else {
                gs * g.lu().try_inverse()?
            };
            let sj = lmi.shape_at(j, node);
            let dhat = &eye * ((1.0 - JUMP_SHARE) / lmi.h) - &sj * (2.0 * gamma);
            let d_min = dhat.clone().symmetric_eigen().eigenvalues.min();
            if !(d_min > 0.0) {
                return None;
            }
            let dinv = dhat.cholesky()?.inverse();
            let s1 = &sj * &ones;
            let ds1 = &dinv * &s1;
            let cross = &b * &ds1;
            let r = &b * &dinv * b.transpose();
            let support: Vec<usize> = (0..n).filter(|&i| sys.m[(i, j)] != 0.0).collect();
            let b1 = &b * &ones;
            Some(ReducedFlow {
                total: s1.dot(&ds1),
                cross: cross.iter().copied().collect(),
                rho: support
                    .iter()
                    .map(|&i| (i, support.iter().map(|&l| r[(i, l)].abs()).sum()))
                    .collect(),
                e_coeff: b1.iter().map(|v| 1.0 - v).collect(),
                d_min,
            })
        })
        .collect()
}

#[cfg(feature = "sdp")]
pub use solve::solve;

#[cfg(feature = "sdp")]
mod solve {
    use super::{reduced_flow, BlockSampledLmi};
    use crate::certify::lmi::{LqSystem, Sink};
    use crate::certify::sdp::{self, SdpOutcome, SolveDepth};
    use crate::certify::CertifyError;

    /// Collects a form's terms on (ε_x, e_x, w), dropping every term on u (or p), with w_i moved
    /// to 2N + i.
    struct Hub<'a> {
        n: usize,
        out: &'a mut Vec<(usize, usize, usize, f64)>,
    }

    impl Sink for Hub<'_> {
        fn add(&mut self, p: usize, q: usize, var: usize, factors: &[f64]) {
            let n = self.n;
            let map = |p: usize| {
                if p < 2 * n {
                    Some(p)
                } else if p >= 2 * n + n * n {
                    Some(p - n * n)
                } else {
                    None
                }
            };
            if let (Some(a), Some(b)) = (map(p), map(q)) {
                self.out.push((a, b, var, factors.iter().product()));
            }
        }
    }

    /// The reduced SDP of the block certificate at rate γ (proofs/certify.md §10): the flow
    /// blocks Schur-complemented over every p_j (one 3N cone per node and segment), the jump's X
    /// part (one 2N cone; its p part is θ_j c I), P_X(s_k) ⪰ I. The point returned is the
    /// certificate vector of `lmi` (P_X, θ, λ), verified by the caller on the full blocks.
    pub fn solve(
        sys: &LqSystem,
        lmi: &BlockSampledLmi,
        gamma: f64,
        depth: SolveDepth,
        threads: usize,
        posing: sdp::Posing,
    ) -> Result<SdpOutcome, CertifyError> {
        let n = sys.n;
        let k = lmi.segments;
        let len = lmi.len();
        let infeasible = || SdpOutcome::infeasible(len);
        if !lmi.has_shapes() {
            return Ok(infeasible());
        }
        let mut red = Vec::new();
        for node in 0..=k {
            match reduced_flow(sys, lmi, node, gamma) {
                Some(r) => red.push(r),
                None => return Ok(infeasible()),
            }
        }
        let mut bld = sdp::ConeBuilder::new(vec![1.0; len]);
        let mut next = len;
        let mut cones = Vec::new();
        let mut linear = Vec::new();
        // θ_j D̂_j(s) ⪰ I at every node: the p_j block of every flow form is ⪯ −I
        for j in 0..n {
            let d_min = (0..=k)
                .map(|node| red[node][j].d_min)
                .fold(f64::INFINITY, f64::min);
            linear.push((vec![(lmi.theta(j), d_min)], 1.0));
            bld.vars.scale[lmi.theta(j)] = 1.0 / d_min;
        }
        if posing.variables == sdp::SolverVariables::Clock {
            let first = |node| lmi.p(node, 0, 0);
            bld.vars.clock(first(1), k, lmi.h, first);
        }
        for node in 0..=k {
            bld.psd_matrix_floor(2 * n, |a, b| lmi.p(node, a, b));
        }
        let (alpha, w) = (sys.alpha, |i: usize| 2 * n + i);
        for seg in 0..k {
            for node in [seg, seg + 1] {
                let rf = &red[node];
                let mut t = Vec::new();
                lmi.emit_x_flow(seg, node, gamma, &mut Hub { n, out: &mut t });
                for i in 0..n {
                    let v = lmi.lambda(seg, i);
                    t.push((i, w(i), v, 1.0));
                    for kk in 0..n {
                        let m = sys.m[(i, kk)];
                        if m != 0.0 {
                            t.push((kk, w(i), v, -alpha * m));
                            t.push((n + kk, w(i), v, -alpha * m * rf[kk].e_coeff[i]));
                        }
                    }
                    t.push((w(i), w(i), v, -2.0));
                }
                for (j, b) in rf.iter().enumerate() {
                    let th = lmi.theta(j);
                    t.push((j, j, th, b.total));
                    t.push((w(j), w(j), th, b.total));
                    t.push((j, w(j), th, -b.total));
                    for &(i, rho) in &b.rho {
                        let c = -alpha * sys.m[(i, j)] * b.cross[i];
                        let v = lmi.lambda(seg, i);
                        t.push((j, w(i), v, c));
                        if i == j {
                            t.push((w(j), w(j), v, -2.0 * c));
                        } else {
                            t.push((w(j), w(i), v, -c));
                        }
                        if rho > 0.0 {
                            // s ≥ α² M_ij² ρ_ij λ_i² / θ_j on (w_i, w_i)
                            let s = next;
                            next += 1;
                            t.push((w(i), w(i), s, 1.0));
                            cones.push((
                                s,
                                th,
                                v,
                                alpha * sys.m[(i, j)].abs() * (2.0 * rho).sqrt(),
                            ));
                        }
                    }
                }
                let t: Vec<_> = t
                    .into_iter()
                    .map(|(p, q, v, c)| (p, q, v, c * lmi.h))
                    .collect();
                bld.psd(3 * n, -1.0, &t);
            }
        }
        let mut t = Vec::new();
        lmi.emit_jump(sys, &mut Hub { n, out: &mut t });
        bld.psd(2 * n, 1.0, &sdp::scaled(t, posing.jump_scale));
        for v in lmi.nonnegative() {
            linear.push((vec![(v, 1.0)], 0.0));
        }
        bld.nonneg(&linear);
        for &(s, th, v, c) in &cones {
            bld.rotated(s, th, v, c);
        }
        let nvar = next;
        let amat = bld.matrix(nvar);
        let mut c = lmi.objective();
        c.resize(nvar, 1.0 / (n * n) as f64);
        let c = bld.vars.solver_cost(&c, nvar);
        let solver = sdp::run(&c, &amat, &bld.b, &bld.cones, depth, threads)?;
        let sol = &solver.solution;
        Ok(SdpOutcome::of(sol, bld.vars.certificate(&sol.x, len)))
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures;
    use super::*;
    use nalgebra::DVector;

    const K: usize = 2;
    const H: f64 = 0.1;

    /// A certificate vector with generic entries: P_X(s_k) = B_kB_kᵀ + I, θ, λ > 0.
    fn point(lmi: &BlockSampledLmi) -> Vec<f64> {
        let n = lmi.lay.n;
        let mut x = fixtures::values(lmi.len());
        for node in 0..lmi.nodes() {
            let b = DMatrix::from_fn(2 * n, 2 * n, |a, c| ((a * 5 + c * 3 + node) as f64).sin());
            let p = &b * b.transpose() + DMatrix::identity(2 * n, 2 * n);
            for c in 0..2 * n {
                for a in 0..=c {
                    x[lmi.p(node, a, c)] = p[(a, c)];
                }
            }
        }
        for k in lmi.nonnegative() {
            x[k] = x[k].abs() + 0.1;
        }
        x
    }

    /// ζ = (ε_x, e_x, u) and w with generic entries.
    fn state(n: usize) -> (DVector<f64>, DVector<f64>) {
        let z = DVector::from_fn(2 * n + n * n, |k, _| ((k * 7 + 1) as f64).cos());
        let w = DVector::from_fn(n, |k, _| ((k * 11 + 2) as f64).sin());
        (z, w)
    }

    /// p_j = G_j u_j + 1 e_x,j of ζ.
    fn p_of(sys: &LqSystem, lmi: &BlockSampledLmi, z: &DVector<f64>, j: usize) -> DVector<f64> {
        let n = sys.n;
        let u = DVector::from_fn(n, |i, _| z[lmi.lay.u(i, j)]);
        let g = DMatrix::<f64>::identity(n, n) - &sys.h_blocks[j] * (sys.beta * lmi.h);
        g * u + DVector::from_element(n, z[lmi.lay.ex(j)])
    }

    /// W(ζ, s) from its definition, independently of the emitters.
    fn w_direct(sys: &LqSystem, lmi: &BlockSampledLmi, x: &[f64], z: &DVector<f64>, s: f64) -> f64 {
        let n = sys.n;
        let t = s / lmi.h * K as f64;
        let g = (t.floor() as usize).min(K - 1);
        let f = t - g as f64;
        let px = lmi.p_matrix(g, x) * (1.0 - f) + lmi.p_matrix(g + 1, x) * f;
        let xv = z.rows(0, 2 * n).clone_owned();
        let mut w = (xv.transpose() * px * &xv)[0];
        for j in 0..n {
            let sj =
                &lmi.shapes[j] - DMatrix::<f64>::identity(n, n) * (s / lmi.h * (1.0 - JUMP_SHARE));
            let p = p_of(sys, lmi, z, j);
            w += x[lmi.theta(j)] * (p.transpose() * sj * &p)[0];
        }
        w
    }

    fn form(m: &DMatrix<f64>, v: &DVector<f64>) -> f64 {
        (v.transpose() * m * v)[0]
    }

    fn setup() -> (LqSystem, BlockSampledLmi, Vec<f64>) {
        let sys = fixtures::system();
        let lmi = BlockSampledLmi::new(&sys, H, K);
        assert!(lmi.has_shapes(), "the held consensus maps contract");
        let x = point(&lmi);
        (sys, lmi, x)
    }

    #[test]
    fn the_shapes_solve_the_stein_equation() {
        let (sys, lmi, _) = setup();
        let n = sys.n;
        for (j, s) in lmi.shapes.iter().enumerate() {
            let g = DMatrix::<f64>::identity(n, n) - &sys.h_blocks[j] * (sys.beta * H);
            let r = g.transpose() * s * &g - s + DMatrix::<f64>::identity(n, n);
            assert!(
                r.norm() <= 1e-12 * s.norm(),
                "block {j}: residual {}",
                r.norm()
            );
        }
        // a held map that does not contract has no shape
        assert!(!BlockSampledLmi::new(&sys, 10.0, 1).has_shapes());
    }

    #[test]
    fn w_in_the_state_coordinates_is_the_p_form() {
        let (sys, lmi, x) = setup();
        let (z, _) = state(sys.n);
        for node in 0..=K {
            let mut sink = EvalSink::new(&x, lmi.lay.state_dim(), 2);
            lmi.emit_w(&sys, node, &mut sink);
            let want = w_direct(&sys, &lmi, &x, &z, lmi.s(node));
            assert!((form(&sink.finish().0, &z) - want).abs() <= 1e-11 * want.abs());
        }
    }

    /// The emitted flow form, interpolated between the nodes of its segment, is d/dt W + 2γW +
    /// 2 Σ λ_i w_i (v_i − w_i) along ζ̇ = (−ε_x + w, ε_x − w, 0), ṡ = 1, with v(s) of the held
    /// loop computed from ȳ_·j(s) = G_j(s) u_j + 1 e_x,j (central differences: W is quadratic
    /// in ζ and affine in s on a segment). A wrong sign or index in any term fails this.
    #[test]
    fn the_flow_form_is_the_derivative_of_w_along_the_held_loop() {
        let (sys, lmi, x) = setup();
        let n = sys.n;
        let lay = lmi.lay;
        let gamma = 0.37;
        let (z, w) = state(n);
        let mut zdot = DVector::zeros(z.len());
        for i in 0..n {
            zdot[lay.eps(i)] = -z[lay.eps(i)] + w[i];
            zdot[lay.ex(i)] = z[lay.eps(i)] - w[i];
        }
        let mut zw = z.clone().resize_vertically(lay.flow_dim(), 0.0);
        for i in 0..n {
            zw[lay.w(i)] = w[i];
        }
        for seg in 0..K {
            let mut ends = Vec::new();
            for node in [seg, seg + 1] {
                let mut sink = EvalSink::new(&x, lay.flow_dim(), 2);
                lmi.emit_flow(&sys, seg, node, gamma, &mut sink);
                ends.push(form(&sink.finish().0, &zw));
            }
            for frac in [0.25, 0.5, 0.75] {
                let s = lmi.h * (seg as f64 + frac) / K as f64;
                let d = 1e-6 * lmi.h;
                let dw = (w_direct(&sys, &lmi, &x, &(&z + &zdot * d), s + d)
                    - w_direct(&sys, &lmi, &x, &(&z - &zdot * d), s - d))
                    / (2.0 * d);
                let mut sector = 0.0;
                for i in 0..n {
                    let mut v = z[lay.eps(i)];
                    for k in 0..n {
                        let gk = DMatrix::<f64>::identity(n, n) - &sys.h_blocks[k] * (sys.beta * s);
                        let uk = DVector::from_fn(n, |l, _| z[lay.u(l, k)]);
                        let ybar = (gk * uk)[i] + z[lay.ex(k)];
                        v -= sys.alpha * sys.m[(i, k)] * (z[lay.eps(k)] + ybar);
                    }
                    sector += 2.0 * x[lmi.lambda(seg, i)] * w[i] * (v - w[i]);
                }
                let want = dw + 2.0 * gamma * w_direct(&sys, &lmi, &x, &z, s) + sector;
                let got = ends[0] * (1.0 - frac) + ends[1] * frac;
                assert!(
                    (got - want).abs() <= 1e-6 * want.abs().max(1.0),
                    "segment {seg} at {frac}: emitted {got}, along the loop {want}"
                );
            }
        }
    }

    /// The jump block at (ε_x, e_x, p⁻) is W(ζ⁻, h) − W(ζ⁺, 0) with ζ⁺ = (ε_x, 0, p⁻): every
    /// player broadcasts, so u⁺ = ȳ(h) = p⁻ and e_x⁺ = 0.
    #[test]
    fn the_jump_block_is_the_decrease_of_w_at_a_check() {
        let (sys, lmi, x) = setup();
        let n = sys.n;
        let lay = lmi.lay;
        let (z, _) = state(n);
        let mut plus = z.clone();
        let mut at_p = z.clone();
        for j in 0..n {
            let p = p_of(&sys, &lmi, &z, j);
            for i in 0..n {
                plus[lay.u(i, j)] = p[i];
                at_p[lay.u(i, j)] = p[i];
            }
            plus[lay.ex(j)] = 0.0;
        }
        let want = w_direct(&sys, &lmi, &x, &z, H) - w_direct(&sys, &lmi, &x, &plus, 0.0);
        let mut sink = EvalSink::new(&x, lay.state_dim(), 2);
        lmi.emit_jump(&sys, &mut sink);
        let got = form(&sink.finish().0, &at_p);
        assert!(
            (got - want).abs() <= 1e-10 * want.abs().max(1.0),
            "{got} against {want}"
        );
    }

    /// The example's game at β = 10: the reduced SDP's point passes the full verification at a
    /// check period well inside the limit, and no point is verified above the periodic loops'
    /// rate bound (an upper bound of every certificate, proofs/certify.md §8.3).
    #[cfg(feature = "sdp")]
    #[test]
    fn reduced_sdp_points_pass_the_full_verification() {
        use crate::certify::sdp::SolveDepth;
        let h = 0.005;
        let (sys, cp) = fixtures::example_block(h);
        let lmi = BlockSampledLmi::new(&sys, h, 1);
        let ub = [0.0, 1.0]
            .iter()
            .filter_map(|&k| {
                crate::certify::sampled::periodic_rate(&sys, &DVector::from_element(sys.n, k), h)
            })
            .fold(f64::INFINITY, f64::min);
        // on P_X's node values and on the clock variables, with the jump form ⪰ I and scaled
        use crate::certify::sdp::{Posing, SolverVariables};
        for variables in [SolverVariables::Nodes, SolverVariables::Clock] {
            for jump_scale in [1.0, 1e2, 1e4] {
                let posing = Posing {
                    variables,
                    jump_scale,
                };
                for gamma in [0.0, 0.02] {
                    let out = solve(&sys, &lmi, gamma, SolveDepth::Converged, 1, posing).unwrap();
                    let ev = crate::certify::verify_solution(&cp, &out.x, gamma);
                    assert!(ev.verified, "{posing:?}, γ = {gamma}: {:?}", ev.failure);
                }
                let out = solve(&sys, &lmi, 1.05 * ub, SolveDepth::Converged, 1, posing).unwrap();
                assert!(!crate::certify::verify_solution(&cp, &out.x, 1.05 * ub).verified);
            }
        }
    }
}
