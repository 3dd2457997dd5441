//! A block certificate of the event law as run (proofs/certify.md §11, issues #10 and #14):
//! checks every h, (ET_law) decided at each check on the pre-update state, x̂ and ŷ held in
//! between. Its SDP keeps PSD cones of size 3N (flow, jump hub) and 3N + 2 (one jump cone per
//! block) instead of the cliques of size 4N + 1 and 4N + 2 of the star LMI over ξ = (z, e) (§8.5).
//!
//! **Coordinates.** ȳ_·j = ỹ_·j − 1 ε_x,j, u_j = ŷ_·j − 1 x̂_j (held: u̇_j = 0, since
//! ẏ_·j = −βH_j u_j and L1 = 0) and the predicted estimate p_j = ȳ_·j − β(h − s) H_j u_j (where
//! ȳ_·j lands at the next check), so between checks
//!
//!   ε̇_x = −ε_x + w,   ė_x = ε_x − w,   ṗ_j = 1 (ε_x,j − w_j),   u̇_j = 0,
//!   v = (I − αM) ε_x − α Σ_j diag(M_·j) (p_j + β(h − s) H_j u_j).
//!
//! The state ζ = (ε_x, e_x, p, u) has dimension 2N + 2N². At a check (s = h, so p_j⁻ = ȳ_·j)
//! with post-check errors e⁺ (e⁺_i = 0 for a broadcaster, e⁺_i = e⁻_i for a silent player):
//!
//!   u_j⁺ = p_j⁻ + e⁺_y,·j − 1 e⁺_x,j,   p_j⁺ = p_j⁻ − βh H_j u_j⁺,   e⁻_y,·j = u_j⁻ − p_j⁻ + 1 e⁻_x,j,
//!
//! and every outcome satisfies ‖e⁺_i‖² ≤ σ_i Σ_j ((L u_j⁻)_i)² + K_i δ_i(t_k) (the consensus
//! term of (no_trigger_con) on the held ŷ, L1 = 0) and e⁺_c (e⁺_c − e⁻_c) = 0 per component.
//!
//! **Certificate.** W(ζ, s) = Xᵀ P_X(s) X + Σ_j θ_j p_jᵀ S_j(s) p_j + Σ_j φ_j (1 − κ s/h) ‖u_j‖²,
//! X = (ε_x, e_x), P_X(s) linear on K clock segments, θ_j, φ_j > 0, λ ≥ 0 constant on each
//! segment, the shapes of §10 with a loss Q_j, S_j(s) = S_j − (s/h)(1 − c) Q_j
//! (G_jᵀ S_j G_j − S_j = −Q_j, Q_j = I by default, c = [`P_JUMP_SHARE`]) and
//! κ = [`U_FLOW_SHARE`]; τ ≥ 0 and μ free for the S-procedure at the jump. Blocks: W(·, s_k) ≻ 0 at every node (in ζ); the flow form at both ends of every
//! segment (in (ζ, w)); the jump form
//!
//!   W(ζ⁻, h) − W(ζ⁺, 0) + Σ_i τ_i (‖e⁺_i‖² − σ_i Σ_j ((L u_j⁻)_i)²) + 2 Σ_c μ_c e⁺_c (e⁺_c − e⁻_c)
//!
//! in χ = (ζ⁻, e⁺_x, e⁺_y) (dim 3N + 3N²), which gives W(t_k⁺) ≤ W(t_k⁻) + Σ_i τ_i K_i δ_i(t_k).

use super::block::{clock_objective, emit_x_flow, shapes, tri, ClockX, Terms};
use crate::certify::lmi::{laplacian_row, LqSystem, Sink};
use crate::certify::verify::EvalSink;
use nalgebra::DMatrix;

/// c of the p shapes S_j(s) = S_j − (s/h)(1 − c) I: the jump keeps θ_j c ‖p_j⁻‖², which pays
/// for φ_j ‖u_j⁺‖² (u_j⁺ = p_j⁻ + e⁺ …). Dyadic, so every factor built from it is exact.
pub const P_JUMP_SHARE: f64 = 1.0 / 4.0;

/// κ of the u weights φ_j (1 − κ s/h): the flow dissipates φ_j κ/h ‖u_j‖², the jump keeps
/// φ_j (1 − κ) ‖u_j⁻‖² against the trigger's σ_i ((L u_j⁻)_i)². Dyadic.
pub const U_FLOW_SHARE: f64 = 1.0 / 2.0;

/// Index layout: ζ = (ε_x, e_x, p, u); w after ζ in the flow blocks; e⁺ = (e⁺_x, e⁺_y) after ζ⁻
/// in the jump block.
#[derive(Debug, Clone, Copy)]
pub struct EventBlockLayout {
    pub n: usize,
}

impl EventBlockLayout {
    pub fn eps(&self, i: usize) -> usize {
        i
    }
    pub fn ex(&self, i: usize) -> usize {
        self.n + i
    }
    /// p_ij (block j).
    pub fn p(&self, i: usize, j: usize) -> usize {
        2 * self.n + j * self.n + i
    }
    /// u_ij (block j).
    pub fn u(&self, i: usize, j: usize) -> usize {
        2 * self.n + self.n * self.n + j * self.n + i
    }
    /// dim ζ = 2N + 2N².
    pub fn state_dim(&self) -> usize {
        2 * self.n + 2 * self.n * self.n
    }
    pub fn w(&self, i: usize) -> usize {
        self.state_dim() + i
    }
    /// dim (ζ, w).
    pub fn flow_dim(&self) -> usize {
        self.state_dim() + self.n
    }
    /// e⁺_x,i in the jump block.
    pub fn ex_plus(&self, i: usize) -> usize {
        self.state_dim() + i
    }
    /// e⁺_y,ij in the jump block.
    pub fn ey_plus(&self, i: usize, j: usize) -> usize {
        self.state_dim() + self.n + j * self.n + i
    }
    /// dim (ζ⁻, e⁺) = 3N + 3N².
    pub fn jump_dim(&self) -> usize {
        3 * self.n + 3 * self.n * self.n
    }
}

/// The block certificate of the event law at one check period: layout, thresholds, shapes and
/// the positions of the certificate's numbers (P_X at every node in svec order, then θ, φ, λ on
/// every segment, τ — the nonnegative ones — then μ_x and μ_y, free).
#[derive(Debug, Clone)]
pub struct BlockEventLmi {
    pub lay: EventBlockLayout,
    pub h: f64,
    /// K.
    pub segments: usize,
    /// σ_i.
    pub sigma: Vec<f64>,
    /// S_j (Stein: G_jᵀ S_j G_j − S_j = −Q_j, G_j = I − β h H_j).
    pub shapes: Vec<DMatrix<f64>>,
    /// Q_j: S_j(s) = S_j − (s/h)(1 − c) Q_j (I for [`BlockEventLmi::new`]'s shapes).
    pub losses: Vec<DMatrix<f64>>,
}

impl BlockEventLmi {
    /// With no shapes when some held consensus map G_j = I − βhH_j does not contract (then no
    /// block can be proved and [`solve`] reports infeasibility).
    pub fn new(sys: &LqSystem, h: f64, segments: usize, sigma: Vec<f64>) -> Self {
        let shapes = if h > 0.0 {
            shapes(sys, h).unwrap_or_default()
        } else {
            Vec::new()
        };
        let eye = DMatrix::<f64>::identity(sys.n, sys.n);
        let losses = vec![eye; shapes.len()];
        Self::with_shapes(sys, h, segments, sigma, shapes, losses)
    }

    /// With given shapes S_j and losses Q_j (the certificate is sound for any; it is useful
    /// when G_jᵀ S_j G_j − S_j = −Q_j with Q_j ≻ 0).
    pub fn with_shapes(
        sys: &LqSystem,
        h: f64,
        segments: usize,
        sigma: Vec<f64>,
        shapes: Vec<DMatrix<f64>>,
        losses: Vec<DMatrix<f64>>,
    ) -> Self {
        Self {
            lay: EventBlockLayout { n: sys.n },
            h,
            segments: segments.max(1),
            sigma,
            shapes,
            losses,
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
    pub fn px(&self, node: usize, a: usize, b: usize) -> usize {
        node * self.np() + tri(a, b)
    }
    fn base(&self) -> usize {
        self.nodes() * self.np()
    }
    /// Position of θ_j.
    pub fn theta(&self, j: usize) -> usize {
        self.base() + j
    }
    /// Position of φ_j.
    pub fn phi(&self, j: usize) -> usize {
        self.base() + self.lay.n + j
    }
    /// Position of λ_i on `segment`.
    pub fn lambda(&self, segment: usize, i: usize) -> usize {
        self.base() + 2 * self.lay.n + segment * self.lay.n + i
    }
    /// Position of τ_i.
    pub fn tau(&self, i: usize) -> usize {
        self.base() + (2 + self.segments) * self.lay.n + i
    }
    /// Position of μ of e⁺_x,i.
    pub fn mu_x(&self, i: usize) -> usize {
        self.base() + (3 + self.segments) * self.lay.n + i
    }
    /// Position of μ of e⁺_y,ij.
    pub fn mu_y(&self, i: usize, j: usize) -> usize {
        self.base() + (4 + self.segments) * self.lay.n + j * self.lay.n + i
    }
    pub fn len(&self) -> usize {
        self.base() + (4 + self.segments) * self.lay.n + self.lay.n * self.lay.n
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// θ, φ, λ, τ: the numbers that must be ≥ 0.
    pub fn nonnegative(&self) -> std::ops::Range<usize> {
        self.base()..self.base() + (3 + self.segments) * self.lay.n
    }
    /// s_node / h = fl(node/K).
    pub fn clock(&self, node: usize) -> f64 {
        node as f64 / self.segments as f64
    }
    /// s at `node`.
    pub fn s(&self, node: usize) -> f64 {
        self.h * self.clock(node)
    }
    /// (h − s_node)/h = fl((K − node)/K).
    fn remaining(&self, node: usize) -> f64 {
        (self.segments - node) as f64 / self.segments as f64
    }
    /// (s/h)(1 − c): how much of Q_j the p shape has lost at `node`.
    fn lost(&self, node: usize) -> f64 {
        self.clock(node) * (1.0 - P_JUMP_SHARE)
    }

    /// The SDP's objective: the traces of the P_X(s_k) over 2N(K + 1) and the nonnegative
    /// multipliers over N (the LMI is homogeneous; this keeps the point bounded; μ is free).
    pub fn objective(&self) -> Vec<f64> {
        clock_objective(
            self.len(),
            self.lay.n,
            self.nodes(),
            |node, a| self.px(node, a, a),
            self.nonnegative(),
        )
    }

    /// θ_j p_jᵀ S_j(s_node) p_j + φ_j (1 − κ s/h) ‖u_j‖² with p_j, u_j at `p_at`, `u_at`.
    fn emit_block_w(
        &self,
        j: usize,
        node: usize,
        p_at: &dyn Fn(usize) -> usize,
        u_at: &dyn Fn(usize) -> usize,
        sink: &mut dyn Sink,
    ) {
        let n = self.lay.n;
        let (s, q) = (&self.shapes[j], &self.losses[j]);
        let (theta, phi) = (self.theta(j), self.phi(j));
        let lost = self.lost(node);
        for b in 0..n {
            for a in 0..=b {
                if s[(a, b)] != 0.0 {
                    sink.add(p_at(a), p_at(b), theta, &[s[(a, b)]]);
                }
                if lost != 0.0 && q[(a, b)] != 0.0 {
                    sink.add(p_at(a), p_at(b), theta, &[-lost, q[(a, b)]]);
                }
            }
            sink.add(u_at(b), u_at(b), phi, &[1.0]);
            if node != 0 {
                sink.add(u_at(b), u_at(b), phi, &[-U_FLOW_SHARE, self.clock(node)]);
            }
        }
    }

    /// W(ζ, s_node) in ζ.
    pub fn emit_w(&self, node: usize, sink: &mut dyn Sink) {
        let n = self.lay.n;
        for b in 0..2 * n {
            for a in 0..=b {
                sink.add(a, b, self.px(node, a, b), &[1.0]);
            }
        }
        let lay = self.lay;
        for j in 0..self.shapes.len() {
            self.emit_block_w(j, node, &|a| lay.p(a, j), &|a| lay.u(a, j), sink);
        }
    }

    /// The flow form on `segment` at its node `node`, in (ζ, w):
    ///
    ///   d/dt W + 2γW + 2 Σ_i λ_i w_i (v_i(s) − w_i),
    ///   d/dt W = (X part) + Σ_j θ_j (−(1 − c)/h ‖p_j‖² + 2 p_jᵀ S_j(s) 1 (ε_x,j − w_j))
    ///            − Σ_j φ_j κ/h ‖u_j‖²,
    ///
    /// v(s) = (I − αM) ε_x − α Σ_j diag(M_·j) (p_j + β(h − s) H_j u_j).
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
        let (px, w) = (|node, a, b| self.px(node, a, b), |i| lay.w(i));
        let clock = ClockX {
            n,
            segments: self.segments,
            h: self.h,
            p: &px,
            w: &w,
        };
        emit_x_flow(&clock, segment, node, gamma, sink);
        let lost = self.lost(node);
        let inv_h = 1.0 / self.h;
        for (j, (s, q)) in self.shapes.iter().zip(&self.losses).enumerate() {
            let (theta, phi) = (self.theta(j), self.phi(j));
            for b in 0..n {
                // θ_j p_jᵀ (Ṡ + 2γ S_j(s)) p_j, Ṡ = −(1 − c)/h Q_j
                for a in 0..=b {
                    let (p, r) = (lay.p(a, j), lay.p(b, j));
                    if gamma != 0.0 && s[(a, b)] != 0.0 {
                        sink.add(p, r, theta, &[2.0, gamma, s[(a, b)]]);
                    }
                    if q[(a, b)] != 0.0 {
                        sink.add(p, r, theta, &[-(1.0 - P_JUMP_SHARE), inv_h, q[(a, b)]]);
                        if gamma != 0.0 && lost != 0.0 {
                            sink.add(p, r, theta, &[-2.0, gamma, lost, q[(a, b)]]);
                        }
                    }
                }
                // 2 θ_j p_jᵀ S_j(s) 1 (ε_x,j − w_j)
                for a in 0..n {
                    let sab = s[(b, a)];
                    if sab != 0.0 {
                        sink.add(lay.p(b, j), lay.eps(j), theta, &[sab]);
                        sink.add(lay.p(b, j), lay.w(j), theta, &[-1.0, sab]);
                    }
                    let qab = q[(b, a)];
                    if lost != 0.0 && qab != 0.0 {
                        sink.add(lay.p(b, j), lay.eps(j), theta, &[-lost, qab]);
                        sink.add(lay.p(b, j), lay.w(j), theta, &[lost, qab]);
                    }
                }
                // φ_j (−κ/h + 2γ (1 − κ s/h)) ‖u_j‖²
                let u = lay.u(b, j);
                sink.add(u, u, phi, &[-U_FLOW_SHARE, inv_h]);
                if gamma != 0.0 {
                    sink.add(u, u, phi, &[2.0, gamma]);
                    if node != 0 {
                        sink.add(u, u, phi, &[-2.0, gamma, U_FLOW_SHARE, self.clock(node)]);
                    }
                }
            }
        }
        // 2 λ_i w_i (v_i(s) − w_i)
        let rem = self.remaining(node);
        let (alpha, beta, h) = (sys.alpha, sys.beta, self.h);
        for i in 0..n {
            let var = self.lambda(segment, i);
            let w = lay.w(i);
            sink.add(lay.eps(i), w, var, &[1.0]);
            for k in 0..n {
                let m = sys.m[(i, k)];
                if m == 0.0 {
                    continue;
                }
                sink.add(lay.eps(k), w, var, &[-alpha, m]);
                sink.add(lay.p(i, k), w, var, &[-alpha, m]);
                // −α M_ik β (h − s) Σ_l H_k(i, l) u_lk
                if rem != 0.0 {
                    let hk = &sys.h_blocks[k];
                    for l in 0..n {
                        if hk[(i, l)] != 0.0 {
                            sink.add(lay.u(l, k), w, var, &[-alpha, m, beta, h, rem, hk[(i, l)]]);
                        }
                    }
                }
            }
            sink.add(w, w, var, &[-2.0]);
        }
    }

    /// The hub part of the jump form, on (ε_x, e⁻_x, e⁺_x): Xᵀ P_X(h) X with X = (ε_x, e⁻_x),
    /// minus X⁺ᵀ P_X(0) X⁺ with X⁺ = (ε_x, e⁺_x), plus τ_i (e⁺_x,i)² + 2 μ_x,i e⁺_x,i (e⁺_x,i −
    /// e⁻_x,i).
    pub fn emit_jump_hub(&self, sink: &mut dyn Sink) {
        let lay = self.lay;
        let n = lay.n;
        let plus = |a: usize| if a < n { a } else { lay.ex_plus(a - n) };
        for b in 0..2 * n {
            for a in 0..=b {
                sink.add(a, b, self.px(self.segments, a, b), &[1.0]);
                let (pa, pb) = (plus(a), plus(b));
                sink.add(pa.min(pb), pa.max(pb), self.px(0, a, b), &[-1.0]);
            }
        }
        for i in 0..n {
            let e = lay.ex_plus(i);
            sink.add(e, e, self.tau(i), &[1.0]);
            sink.add(e, e, self.mu_x(i), &[2.0]);
            sink.add(lay.ex(i), e, self.mu_x(i), &[-1.0]);
        }
    }

    /// The terms of u_j⁺ = p_j⁻ + e⁺_y,·j − 1 e⁺_x,j and of p_j⁺ = ȳ_·j − βh H_j u_j⁺ =
    /// p_j⁻ − βh H_j u_j⁺ in χ.
    fn post_terms(&self, sys: &LqSystem, j: usize) -> (Vec<Terms>, Vec<Terms>) {
        let lay = self.lay;
        let n = lay.n;
        let u: Vec<Terms> = (0..n)
            .map(|a| {
                vec![
                    (lay.p(a, j), vec![]),
                    (lay.ey_plus(a, j), vec![]),
                    (lay.ex_plus(j), vec![-1.0]),
                ]
            })
            .collect();
        let hj = &sys.h_blocks[j];
        let p: Vec<Terms> = (0..n)
            .map(|c| {
                let mut t: Terms = vec![(lay.p(c, j), vec![])];
                for a in 0..n {
                    if hj[(c, a)] != 0.0 {
                        for (q, f) in &u[a] {
                            let mut g = vec![-sys.beta, self.h, hj[(c, a)]];
                            g.extend_from_slice(f);
                            t.push((*q, g));
                        }
                    }
                }
                t
            })
            .collect();
        (u, p)
    }

    /// Block j's part of the jump form, on (p⁻_j, u⁻_j, e⁺_y,·j, e⁻_x,j, e⁺_x,j):
    /// θ_j (p⁻ᵀ S_j(h) p⁻ − p⁺ᵀ S_j p⁺) + φ_j ((1 − κ) ‖u⁻‖² − ‖u⁺‖²)
    /// + Σ_i τ_i ((e⁺_y,ij)² − σ_i ((L u_j⁻)_i)²) + 2 Σ_i μ_y,ij e⁺_y,ij (e⁺_y,ij − e⁻_y,ij).
    pub fn emit_jump_block(&self, sys: &LqSystem, j: usize, sink: &mut dyn Sink) {
        let lay = self.lay;
        let n = lay.n;
        let last = self.segments;
        self.emit_block_w(j, last, &|a| lay.p(a, j), &|a| lay.u(a, j), sink);
        let (u_plus, p_plus) = self.post_terms(sys, j);
        let s = &self.shapes[j];
        let pairs = |x: &[(usize, Vec<f64>)],
                     y: &[(usize, Vec<f64>)],
                     c: &[f64],
                     var: usize,
                     sink: &mut dyn Sink| {
            for (p, f) in x {
                for (q, g) in y {
                    let mut fac = c.to_vec();
                    fac.extend_from_slice(f);
                    fac.extend_from_slice(g);
                    if p != q {
                        fac.push(0.5);
                    }
                    sink.add(*p, *q, var, &fac);
                }
            }
        };
        // −θ_j p⁺ᵀ S_j p⁺ over ordered pairs (c, d)
        for c in 0..n {
            for d in 0..n {
                if s[(c, d)] != 0.0 {
                    pairs(
                        &p_plus[c],
                        &p_plus[d],
                        &[-1.0, s[(c, d)]],
                        self.theta(j),
                        sink,
                    );
                }
            }
        }
        // −φ_j ‖u⁺‖²
        for t in &u_plus {
            pairs(t, t, &[-1.0], self.phi(j), sink);
        }
        for i in 0..n {
            let tau = self.tau(i);
            let e = lay.ey_plus(i, j);
            sink.add(e, e, tau, &[1.0]);
            // −τ_i σ_i (Σ_k L_ik u_kj)²
            let row: Terms = laplacian_row(sys, i)
                .into_iter()
                .map(|(k, l)| (lay.u(k, j), vec![l]))
                .collect();
            if self.sigma[i] != 0.0 {
                pairs(&row, &row, &[-self.sigma[i]], tau, sink);
            }
            // 2 μ e⁺ (e⁺ − e⁻), e⁻_y,ij = u_ij − p_ij + e⁻_x,j
            let mu = self.mu_y(i, j);
            sink.add(e, e, mu, &[2.0]);
            sink.add(lay.u(i, j), e, mu, &[-1.0]);
            sink.add(lay.p(i, j), e, mu, &[1.0]);
            sink.add(lay.ex(j), e, mu, &[-1.0]);
        }
    }

    /// The jump form (required ≻ 0) in χ = (ζ⁻, e⁺_x, e⁺_y): the hub part and every block's.
    pub fn emit_jump(&self, sys: &LqSystem, sink: &mut dyn Sink) {
        self.emit_jump_hub(sink);
        for j in 0..self.shapes.len() {
            self.emit_jump_block(sys, j, sink);
        }
    }

    /// c = c_in c_out with ‖z(t)‖² ≤ c_out ‖ζ(t)‖² and ‖ζ(0⁺)‖² ≤ c_in ‖z(0)‖². z = (ε_x, ỹ),
    /// ỹ_·j = p_j + β(h − s) H_j u_j + 1 ε_x,j: ‖z‖ ≤ (1 + √N)‖ε_x‖ + ‖p‖ + g ‖u‖ with
    /// g = max_j βh‖H_j‖_F, so c_out = (1 + √N)² + 1 + g². At t = 0⁺ every player has broadcast
    /// (e = 0): u_j = ȳ_·j = ỹ_·j − 1 ε_x,j and p_j = G_j u_j, ‖G_j‖ ≤ 1 + g, so ‖ζ‖² ≤ ‖ε_x‖² +
    /// (1 + (1 + g)²) ‖ȳ‖² with ‖ȳ‖² ≤ (1 + N) ‖z‖²: c_in = 1 + (1 + (1 + g)²)(1 + N). Rounded up.
    pub fn envelope_gain(&self, sys: &LqSystem) -> f64 {
        let n = sys.n as f64;
        let g = sys
            .h_blocks
            .iter()
            .map(|h| sys.beta * self.h * h.norm())
            .fold(0.0, f64::max);
        let root = 1.0 + n.sqrt();
        let c_out = root * root + 1.0 + g * g;
        let c_in = 1.0 + (1.0 + (1.0 + g) * (1.0 + g)) * (1.0 + n);
        c_out * c_in * (1.0 + 1e-9)
    }

    /// D with Flow(γ + d) = Flow(γ) + d·D: 2·(W(·, s_node) in ζ) ⊕ 0 on w (float).
    pub fn gamma_slope(&self, sys: &LqSystem, node: usize, x: &[f64]) -> DMatrix<f64> {
        let mut sink = EvalSink::new(x, self.lay.flow_dim(), sys.data_units);
        self.emit_w(node, &mut sink);
        sink.finish().0 * 2.0
    }
}

/// Data of the reduced flow of block j at one node: the (p_j, u_j) block of the flow form is
/// −diag(θ_j D̂_p, φ_j d_u I), D̂_p = (1 − c)/h I − 2γ S_j(s), d_u = κ/h − 2γ (1 − κ s/h).
#[cfg_attr(not(feature = "sdp"), allow(dead_code))]
pub(crate) struct ReducedEventFlow {
    /// a_j = (S(s)1)ᵀ D̂_p⁻¹ S(s)1: the coefficient of θ_j (ε_x,j − w_j)².
    pub(crate) total: f64,
    /// g = D̂_p⁻¹ S(s) 1: 2 (ε_x,j − w_j) Σ_i g_i b_i, b_i = −α M_ij λ_i w_i.
    pub(crate) cross: Vec<f64>,
    /// (i, ρ_ij) for M_ij ≠ 0: the row sums of |D̂_p⁻¹| on M_·j's support (bᵀ D̂_p⁻¹ b / θ_j).
    pub(crate) rho_p: Vec<(usize, f64)>,
    /// The same for R_u = β²(h − s)² H_j H_jᵀ / d_u (the u_j coupling, bᵀ R_u b / φ_j).
    pub(crate) rho_u: Vec<(usize, f64)>,
    /// λ_min(D̂_p).
    pub(crate) d_p: f64,
    pub(crate) d_u: f64,
}

/// The reduced flow data of every block at `node`; `None` when D̂_p or d_u is not positive
/// (γ beyond a block's own rate).
#[cfg_attr(not(feature = "sdp"), allow(dead_code))]
pub(crate) fn reduced_event_flow(
    sys: &LqSystem,
    lmi: &BlockEventLmi,
    node: usize,
    gamma: f64,
) -> Option<Vec<ReducedEventFlow>> {
    let n = sys.n;
    let ones = nalgebra::DVector::<f64>::from_element(n, 1.0);
    let d_u = U_FLOW_SHARE / lmi.h - 2.0 * gamma * (1.0 - U_FLOW_SHARE * lmi.clock(node));
    if !(d_u > 0.0) {
        return None;
    }
    let hs = sys.beta * (lmi.h - lmi.s(node));
    (0..n)
        .map(|j| {
            let q = &lmi.losses[j];
            let sj = &lmi.shapes[j] - q * lmi.lost(node);
            let dhat = q * ((1.0 - P_JUMP_SHARE) / lmi.h) - &sj * (2.0 * gamma);
            let d_p = dhat.clone().symmetric_eigen().eigenvalues.min();
            if !(d_p > 0.0) {
                return None;
            }
            let dinv = dhat.cholesky()?.inverse();
            let s1 = &sj * &ones;
            let g = &dinv * &s1;
            let hj = &sys.h_blocks[j];
            let ru = hj * hj.transpose() * (hs * hs / d_u);
            let support: Vec<usize> = (0..n).filter(|&i| sys.m[(i, j)] != 0.0).collect();
            let rows = |r: &DMatrix<f64>| -> Vec<(usize, f64)> {
                support
                    .iter()
                    .map(|&i| (i, support.iter().map(|&l| r[(i, l)].abs()).sum()))
                    .collect()
            };
            Some(ReducedEventFlow {
                total: s1.dot(&g),
                cross: g.iter().copied().collect(),
                rho_p: rows(&dinv),
                rho_u: rows(&ru),
                d_p,
                d_u,
            })
        })
        .collect()
}

#[cfg(feature = "sdp")]
pub use solve::solve;
#[cfg(all(test, feature = "sdp"))]
use solve::{block_slot, hub_slot, jump_block_terms, jump_hub_terms};

#[cfg(feature = "sdp")]
mod solve {
    use super::{reduced_event_flow, BlockEventLmi, EventBlockLayout};
    use crate::certify::lmi::{LqSystem, Sink};
    use crate::certify::sdp::{self, SdpOutcome, SolveDepth};
    use crate::certify::CertifyError;

    /// Collects a form's terms whose two indices both map into a cone (others dropped), as
    /// (a, b, var, coefficient).
    struct Route<'a, F: Fn(usize) -> Option<usize>> {
        map: F,
        out: &'a mut Vec<(usize, usize, usize, f64)>,
        /// A term with one index in the cone and one outside (a structure the decomposition
        /// does not expect).
        stray: bool,
    }

    impl<F: Fn(usize) -> Option<usize>> Sink for Route<'_, F> {
        fn add(&mut self, p: usize, q: usize, var: usize, factors: &[f64]) {
            match ((self.map)(p), (self.map)(q)) {
                (Some(a), Some(b)) => self.out.push((a, b, var, factors.iter().product())),
                (None, None) => {}
                _ => self.stray = true,
            }
        }
    }

    /// (a, b, var, coefficient) terms of a form.
    pub(super) type ConeTerms = Vec<(usize, usize, usize, f64)>;

    /// Slot of a jump index in the hub cone (ε_x, e⁻_x, e⁺_x).
    pub(super) fn hub_slot(lay: EventBlockLayout, p: usize) -> Option<usize> {
        let n = lay.n;
        if p < 2 * n {
            Some(p)
        } else if (lay.ex_plus(0)..lay.ex_plus(0) + n).contains(&p) {
            Some(p - lay.ex_plus(0) + 2 * n)
        } else {
            None
        }
    }

    /// Slot of a jump index in block j's cone (p⁻_j, u⁻_j, e⁺_y,·j, e⁻_x,j, e⁺_x,j).
    pub(super) fn block_slot(lay: EventBlockLayout, j: usize, p: usize) -> Option<usize> {
        let n = lay.n;
        let nn = n * n;
        let local = |start: usize| {
            (p >= start && p < start + nn && (p - start) / n == j).then(|| (p - start) % n)
        };
        if p == lay.ex(j) {
            Some(3 * n)
        } else if p == lay.ex_plus(j) {
            Some(3 * n + 1)
        } else if let Some(a) = local(lay.p(0, 0)) {
            Some(a)
        } else if let Some(a) = local(lay.u(0, 0)) {
            Some(n + a)
        } else {
            local(lay.ey_plus(0, 0)).map(|a| 2 * n + a)
        }
    }

    /// The hub part of the jump form on its cone's slots, and whether a term fell outside.
    pub(super) fn jump_hub_terms(lmi: &BlockEventLmi) -> (ConeTerms, bool) {
        let lay = lmi.lay;
        let mut t = Vec::new();
        let mut route = Route {
            map: |p| hub_slot(lay, p),
            out: &mut t,
            stray: false,
        };
        lmi.emit_jump_hub(&mut route);
        let stray = route.stray;
        (t, stray)
    }

    /// Block j's part of the jump form on its cone's slots, and whether a term fell outside.
    pub(super) fn jump_block_terms(
        sys: &LqSystem,
        lmi: &BlockEventLmi,
        j: usize,
    ) -> (ConeTerms, bool) {
        let lay = lmi.lay;
        let mut t = Vec::new();
        let mut route = Route {
            map: |p| block_slot(lay, j, p),
            out: &mut t,
            stray: false,
        };
        lmi.emit_jump_block(sys, j, &mut route);
        let stray = route.stray;
        (t, stray)
    }

    /// The reduced SDP of the event block certificate at rate γ (proofs/certify.md §11): the
    /// flow blocks Schur-complemented over every (p_j, u_j) (one 3N cone per node and segment);
    /// the jump block, whose blocks touch the hub only at (e⁻_x,j, e⁺_x,j), split exactly into
    /// one hub cone (3N) and one cone per block (3N + 2) linked by free 2 × 2 matrices Z_j;
    /// P_X(s_k) ⪰ I. The point returned is the certificate vector of `lmi`, verified by the
    /// caller on the full blocks.
    pub fn solve(
        sys: &LqSystem,
        lmi: &BlockEventLmi,
        gamma: f64,
        depth: SolveDepth,
        threads: usize,
        posing: sdp::Posing,
    ) -> Result<SdpOutcome, CertifyError> {
        let n = sys.n;
        let lay = lmi.lay;
        let k = lmi.segments;
        let len = lmi.len();
        let infeasible = || SdpOutcome::infeasible(len);
        if !lmi.has_shapes() {
            return Ok(infeasible());
        }
        let mut red = Vec::new();
        for node in 0..=k {
            match reduced_event_flow(sys, lmi, node, gamma) {
                Some(r) => red.push(r),
                None => return Ok(infeasible()),
            }
        }
        let mut bld = sdp::ConeBuilder::new(vec![1.0; len]);
        let mut next = len;
        let mut cones = Vec::new();
        let mut linear = Vec::new();
        // θ_j D̂_p ⪰ I and φ_j d_u ≥ 1 at every node: the (p_j, u_j) block of every flow form
        // is ⪯ −I
        for j in 0..n {
            let d_p = (0..=k)
                .map(|node| red[node][j].d_p)
                .fold(f64::INFINITY, f64::min);
            let d_u = (0..=k)
                .map(|node| red[node][j].d_u)
                .fold(f64::INFINITY, f64::min);
            linear.push((vec![(lmi.theta(j), d_p)], 1.0));
            linear.push((vec![(lmi.phi(j), d_u)], 1.0));
            bld.vars.scale[lmi.theta(j)] = 1.0 / d_p;
            bld.vars.scale[lmi.phi(j)] = 1.0 / d_u;
        }
        if posing.variables == sdp::SolverVariables::Clock {
            let first = |node| lmi.px(node, 0, 0);
            bld.vars.clock(first(1), k, lmi.h, first);
        }
        for node in 0..=k {
            bld.psd_matrix_floor(2 * n, |a, b| lmi.px(node, a, b));
        }
        let alpha = sys.alpha;
        let w = |i: usize| 2 * n + i;
        for seg in 0..k {
            for node in [seg, seg + 1] {
                let rf = &red[node];
                let mut t = Vec::new();
                // the hub part of the flow form: every term on (ε_x, e_x, w)
                let mut hub = Route {
                    map: |p: usize| {
                        if p < 2 * n {
                            Some(p)
                        } else if p >= lay.state_dim() {
                            Some(p - lay.state_dim() + 2 * n)
                        } else {
                            None
                        }
                    },
                    out: &mut t,
                    stray: false,
                };
                lmi.emit_flow(sys, seg, node, gamma, &mut hub);
                // (p, u) × hub terms are what the Schur complement replaces
                for (j, b) in rf.iter().enumerate() {
                    let th = lmi.theta(j);
                    t.push((j, j, th, b.total));
                    t.push((w(j), w(j), th, b.total));
                    t.push((j, w(j), th, -b.total));
                    for (&(i, rho_p), &(_, rho_u)) in b.rho_p.iter().zip(&b.rho_u) {
                        let c = -alpha * sys.m[(i, j)] * b.cross[i];
                        let v = lmi.lambda(seg, i);
                        t.push((j, w(i), v, c));
                        if i == j {
                            t.push((w(j), w(j), v, -2.0 * c));
                        } else {
                            t.push((w(j), w(i), v, -c));
                        }
                        // s ≥ α² M_ij² ρ λ_i² / θ_j (or / φ_j) on (w_i, w_i)
                        for (rho, den) in [(rho_p, th), (rho_u, lmi.phi(j))] {
                            if rho > 0.0 {
                                let s = next;
                                next += 1;
                                t.push((w(i), w(i), s, 1.0));
                                cones.push((
                                    s,
                                    den,
                                    v,
                                    alpha * sys.m[(i, j)].abs() * (2.0 * rho).sqrt(),
                                ));
                            }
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
        // the jump: hub (ε_x, e⁻_x, e⁺_x) − Σ_j Z_j, and block j + Z_j on (e⁻_x,j, e⁺_x,j)
        let z = |j: usize, e: usize| next + 3 * j + e;
        let (mut t, mut stray) = jump_hub_terms(lmi);
        for j in 0..n {
            t.push((n + j, n + j, z(j, 0), -1.0));
            t.push((n + j, 2 * n + j, z(j, 1), -1.0));
            t.push((2 * n + j, 2 * n + j, z(j, 2), -1.0));
        }
        bld.psd(3 * n, 1.0, &sdp::scaled(t, posing.jump_scale));
        for j in 0..n {
            let (mut t, out) = jump_block_terms(sys, lmi, j);
            stray |= out;
            t.push((3 * n, 3 * n, z(j, 0), 1.0));
            t.push((3 * n, 3 * n + 1, z(j, 1), 1.0));
            t.push((3 * n + 1, 3 * n + 1, z(j, 2), 1.0));
            bld.psd(3 * n + 2, 1.0, &sdp::scaled(t, posing.jump_scale));
        }
        if stray {
            // the decomposition would drop terms: never hand Clarabel a different problem
            return Err(CertifyError::Inconsistent(
                "the event block jump form has a term outside its cones".into(),
            ));
        }
        let slack_end = next;
        next += 3 * n;
        for v in lmi.nonnegative() {
            linear.push((vec![(v, 1.0)], 0.0));
        }
        bld.nonneg(&linear);
        for &(s, d, v, c) in &cones {
            bld.rotated(s, d, v, c);
        }
        let amat = bld.matrix(next);
        let mut c = lmi.objective();
        c.resize(slack_end, 1.0 / (n * n) as f64);
        c.resize(next, 0.0);
        let c = bld.vars.solver_cost(&c, next);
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
    const SIGMA: [f64; 3] = [0.3, 0.7, 0.2];

    /// A certificate vector with generic entries: P_X(s_k) = B_kB_kᵀ + I, θ, φ, λ, τ > 0, μ of
    /// both signs.
    fn point(lmi: &BlockEventLmi) -> Vec<f64> {
        let n = lmi.lay.n;
        let mut x = fixtures::values(lmi.len());
        for node in 0..lmi.nodes() {
            let b = DMatrix::from_fn(2 * n, 2 * n, |a, c| ((a * 5 + c * 3 + node) as f64).sin());
            let p = &b * b.transpose() + DMatrix::identity(2 * n, 2 * n);
            for c in 0..2 * n {
                for a in 0..=c {
                    x[lmi.px(node, a, c)] = p[(a, c)];
                }
            }
        }
        for k in lmi.nonnegative() {
            x[k] = x[k].abs() + 0.1;
        }
        x
    }

    /// The forms are identities in any shapes: generic S_j and Q_j (dense, not I) exercise every
    /// term of the shape losses.
    fn setup() -> (LqSystem, BlockEventLmi, Vec<f64>) {
        let sys = fixtures::system();
        let stein = BlockEventLmi::new(&sys, H, K, SIGMA.to_vec());
        assert!(stein.has_shapes(), "the held consensus maps contract");
        let n = sys.n;
        let generic = |k: f64| {
            let b = DMatrix::from_fn(n, n, |a, c| ((a * 3 + c * 7) as f64 + k).sin());
            &b * b.transpose() * 0.2 + DMatrix::<f64>::identity(n, n)
        };
        let shapes = stein.shapes.iter().map(|s| s + generic(1.0)).collect();
        let losses = (0..n).map(|j| generic(j as f64 + 2.0)).collect();
        let lmi = BlockEventLmi::with_shapes(&sys, H, K, SIGMA.to_vec(), shapes, losses);
        let x = point(&lmi);
        (sys, lmi, x)
    }

    /// The loop's variables, not the certificate's coordinates: x (x* = 0), y (y[i][j] = y_ij),
    /// x̂, ŷ.
    struct Physical {
        x: DVector<f64>,
        y: DMatrix<f64>,
        xh: DVector<f64>,
        yh: DMatrix<f64>,
    }

    fn physical(n: usize, seed: usize) -> Physical {
        let f = |k: usize| ((k * 7 + seed * 13 + 1) as f64).cos();
        Physical {
            x: DVector::from_fn(n, |i, _| f(i)),
            y: DMatrix::from_fn(n, n, |i, j| f(10 + i * n + j)),
            xh: DVector::from_fn(n, |i, _| f(50 + i)),
            yh: DMatrix::from_fn(n, n, |i, j| f(60 + i * n + j)),
        }
    }

    /// ζ = (ε_x, e_x, p, u) of a physical state at clock s, from the definitions: ȳ_ij = y_ij −
    /// x_j, u_ij = ŷ_ij − x̂_j, p_·j = ȳ_·j − β (h − s) H_j u_j.
    fn zeta(sys: &LqSystem, lmi: &BlockEventLmi, st: &Physical, s: f64) -> DVector<f64> {
        let n = sys.n;
        let lay = lmi.lay;
        let mut z = DVector::zeros(lay.state_dim());
        for j in 0..n {
            z[lay.eps(j)] = st.x[j];
            z[lay.ex(j)] = st.xh[j] - st.x[j];
            let u = DVector::from_fn(n, |i, _| st.yh[(i, j)] - st.xh[j]);
            let ybar = DVector::from_fn(n, |i, _| st.y[(i, j)] - st.x[j]);
            let p = ybar - &sys.h_blocks[j] * &u * (sys.beta * (lmi.h - s));
            for i in 0..n {
                z[lay.p(i, j)] = p[i];
                z[lay.u(i, j)] = u[i];
            }
        }
        z
    }

    /// W(ζ, s) from its definition, independently of the emitters.
    fn w_direct(lmi: &BlockEventLmi, x: &[f64], z: &DVector<f64>, s: f64) -> f64 {
        let n = lmi.lay.n;
        let lay = lmi.lay;
        let t = s / lmi.h * K as f64;
        let g = (t.floor() as usize).min(K - 1);
        let f = t - g as f64;
        let pm = |node: usize| DMatrix::from_fn(2 * n, 2 * n, |a, b| x[lmi.px(node, a, b)]);
        let px = pm(g) * (1.0 - f) + pm(g + 1) * f;
        let xv = z.rows(0, 2 * n).clone_owned();
        let mut w = (xv.transpose() * px * &xv)[0];
        for j in 0..n {
            let sj = &lmi.shapes[j] - &lmi.losses[j] * (s / lmi.h * (1.0 - P_JUMP_SHARE));
            let p = DVector::from_fn(n, |i, _| z[lay.p(i, j)]);
            let u = DVector::from_fn(n, |i, _| z[lay.u(i, j)]);
            w += x[lmi.theta(j)] * (p.transpose() * sj * &p)[0]
                + x[lmi.phi(j)] * (1.0 - U_FLOW_SHARE * s / lmi.h) * u.norm_squared();
        }
        w
    }

    fn form(m: &DMatrix<f64>, v: &DVector<f64>) -> f64 {
        (v.transpose() * m * v)[0]
    }

    #[test]
    fn w_in_the_state_coordinates_is_its_definition() {
        let (sys, lmi, x) = setup();
        let z = zeta(&sys, &lmi, &physical(sys.n, 1), 0.3 * H);
        for node in 0..=K {
            let mut sink = EvalSink::new(&x, lmi.lay.state_dim(), 2);
            lmi.emit_w(node, &mut sink);
            let want = w_direct(&lmi, &x, &z, lmi.s(node));
            assert!((form(&sink.finish().0, &z) - want).abs() <= 1e-11 * want.abs());
        }
    }

    /// The emitted flow form, interpolated inside its segment, is d/dt W + 2γW + 2 Σ λ_i w_i
    /// (v_i − w_i) along the held loop, integrated in the loop's own variables: ẋ = −x + w
    /// (x* = 0), ẏ_·j = −β H_j (ŷ_·j − 1 x̂_j), x̂, ŷ constant, and v_i = x_i − α Σ_k M_ik y_ik
    /// (the estimates player i uses, y_ii included), with W read through the coordinates ζ of
    /// [`zeta`] at each clock (central differences). A wrong sign or index in any term fails it.
    #[test]
    fn the_flow_form_is_the_derivative_of_w_along_the_held_loop() {
        let (sys, lmi, x) = setup();
        let n = sys.n;
        let lay = lmi.lay;
        let gamma = 0.37;
        let st = physical(n, 2);
        let w = DVector::from_fn(n, |k, _| ((k * 11 + 2) as f64).sin());
        let moved = |d: f64| {
            let mut y = st.y.clone();
            for j in 0..n {
                let u = DVector::from_fn(n, |i, _| st.yh[(i, j)] - st.xh[j]);
                let ydot = -(&sys.h_blocks[j] * u) * sys.beta;
                for i in 0..n {
                    y[(i, j)] += d * ydot[i];
                }
            }
            Physical {
                x: &st.x + (-&st.x + &w) * d,
                y,
                xh: st.xh.clone(),
                yh: st.yh.clone(),
            }
        };
        for seg in 0..K {
            let mut ends = Vec::new();
            for node in [seg, seg + 1] {
                let mut sink = EvalSink::new(&x, lay.flow_dim(), 2);
                lmi.emit_flow(&sys, seg, node, gamma, &mut sink);
                ends.push(sink.finish().0);
            }
            for frac in [0.25, 0.5, 0.75] {
                let s = lmi.h * (seg as f64 + frac) / K as f64;
                let d = 1e-6 * lmi.h;
                let dw = (w_direct(&lmi, &x, &zeta(&sys, &lmi, &moved(d), s + d), s + d)
                    - w_direct(&lmi, &x, &zeta(&sys, &lmi, &moved(-d), s - d), s - d))
                    / (2.0 * d);
                let z = zeta(&sys, &lmi, &st, s);
                let mut sector = 0.0;
                for i in 0..n {
                    let v = st.x[i]
                        - sys.alpha * (0..n).map(|k| sys.m[(i, k)] * st.y[(i, k)]).sum::<f64>();
                    sector += 2.0 * x[lmi.lambda(seg, i)] * w[i] * (v - w[i]);
                }
                let want = dw + 2.0 * gamma * w_direct(&lmi, &x, &z, s) + sector;
                let mut zw = z.clone().resize_vertically(lay.flow_dim(), 0.0);
                for i in 0..n {
                    zw[lay.w(i)] = w[i];
                }
                let got = form(&ends[0], &zw) * (1.0 - frac) + form(&ends[1], &zw) * frac;
                assert!(
                    (got - want).abs() <= 1e-6 * want.abs().max(1.0),
                    "segment {seg} at {frac}: emitted {got}, along the loop {want}"
                );
            }
        }
    }

    /// The jump form at χ = (ζ⁻, e⁺) is W(ζ⁻, h) − W(ζ⁺, 0) + Σ_i τ_i (‖e⁺_i‖² − σ_i
    /// ‖Σ_k L_ik ŷ_k·‖²) + 2 Σ_c μ_c e⁺_c (e⁺_c − e⁻_c), all computed from the loop's variables:
    /// before the check (x, y, x̂, ŷ), after it x̂⁺ = x + e⁺_x, ŷ⁺ = y + e⁺_y (any e⁺: the form
    /// must hold as an identity, the admissible outcomes being where the S-procedure terms
    /// have their signs).
    #[test]
    fn the_jump_form_is_the_change_of_w_at_a_check_with_the_s_procedure() {
        let (sys, lmi, x) = setup();
        let n = sys.n;
        let lay = lmi.lay;
        let st = physical(n, 3);
        let ex_plus = DVector::from_fn(n, |i, _| ((i * 3 + 5) as f64).sin());
        let ey_plus = DMatrix::from_fn(n, n, |i, j| ((i * 5 + j * 2 + 7) as f64).cos());
        let after = Physical {
            x: st.x.clone(),
            y: st.y.clone(),
            xh: &st.x + &ex_plus,
            yh: &st.y + &ey_plus,
        };
        let minus = zeta(&sys, &lmi, &st, H);
        let plus = zeta(&sys, &lmi, &after, 0.0);
        let mut want = w_direct(&lmi, &x, &minus, H) - w_direct(&lmi, &x, &plus, 0.0);
        for i in 0..n {
            let mut consensus = 0.0;
            for j in 0..n {
                let c: f64 = (0..n).map(|k| sys.laplacian[(i, k)] * st.yh[(k, j)]).sum();
                consensus += c * c;
            }
            let e2 = ex_plus[i].powi(2) + (0..n).map(|j| ey_plus[(i, j)].powi(2)).sum::<f64>();
            want += x[lmi.tau(i)] * (e2 - SIGMA[i] * consensus);
            let ex_minus = st.xh[i] - st.x[i];
            want += 2.0 * x[lmi.mu_x(i)] * ex_plus[i] * (ex_plus[i] - ex_minus);
            for j in 0..n {
                let ey_minus = st.yh[(i, j)] - st.y[(i, j)];
                want += 2.0 * x[lmi.mu_y(i, j)] * ey_plus[(i, j)] * (ey_plus[(i, j)] - ey_minus);
            }
        }
        let mut chi = minus.resize_vertically(lay.jump_dim(), 0.0);
        for i in 0..n {
            chi[lay.ex_plus(i)] = ex_plus[i];
            for j in 0..n {
                chi[lay.ey_plus(i, j)] = ey_plus[(i, j)];
            }
        }
        let mut sink = EvalSink::new(&x, lay.jump_dim(), 2);
        lmi.emit_jump(&sys, &mut sink);
        let got = form(&sink.finish().0, &chi);
        assert!(
            (got - want).abs() <= 1e-10 * want.abs().max(1.0),
            "{got} against {want}"
        );
    }

    /// The reduced SDP's jump cones (hub and blocks, Z_j = 0) add up to the full jump form.
    #[cfg(feature = "sdp")]
    #[test]
    fn the_jump_cones_add_up_to_the_jump_form() {
        let (sys, lmi, x) = setup();
        let n = sys.n;
        let lay = lmi.lay;
        let mut sink = EvalSink::new(&x, lay.jump_dim(), 2);
        lmi.emit_jump(&sys, &mut sink);
        let full = sink.finish().0;
        let mut sum = DMatrix::<f64>::zeros(lay.jump_dim(), lay.jump_dim());
        let mut add = |terms: &[(usize, usize, usize, f64)], slot: &dyn Fn(usize) -> usize| {
            for &(a, b, v, c) in terms {
                let (p, q) = (slot(a), slot(b));
                sum[(p, q)] += c * x[v];
                if p != q {
                    sum[(q, p)] += c * x[v];
                }
            }
        };
        let inverse = |slots: &dyn Fn(usize) -> Option<usize>, dim: usize| -> Vec<usize> {
            let mut back = vec![usize::MAX; dim];
            for p in 0..lay.jump_dim() {
                if let Some(s) = slots(p) {
                    back[s] = p;
                }
            }
            back
        };
        let (t, stray) = jump_hub_terms(&lmi);
        assert!(!stray);
        let back = inverse(&|p| hub_slot(lay, p), 3 * n);
        add(&t, &|s| back[s]);
        for j in 0..n {
            let (t, stray) = jump_block_terms(&sys, &lmi, j);
            assert!(!stray, "block {j}");
            let back = inverse(&|p| block_slot(lay, j, p), 3 * n + 2);
            add(&t, &|s| back[s]);
        }
        assert!(
            (&sum - &full).norm() <= 1e-12 * full.norm(),
            "difference {}",
            (&sum - &full).norm()
        );
    }
}
