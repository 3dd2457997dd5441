//! The certificate of the loop as it is run: the trigger is checked every h (`check_period`),
//! x̂, ŷ are held between checks (proofs/certify.md §8).
//!
//! Hybrid model. State ξ = (z, e), z = (ε_x, ỹ) as in [`super::lmi`], e = (e_x, e_y) the event
//! errors, and a timer s ∈ [0, h] since the last check. Between checks ẑ = z + e (the held
//! values, shifted by the equilibrium) is constant, so
//!
//!   ż = A z + B w + E e,   ė = −ż,   ṡ = 1                                  (flow)
//!
//! with A, B, E of (1) and w = P_𝒳(u) − P_𝒳(u*) in the sector w_i (v_i − w_i) ≥ 0; in
//! particular ẏ = −βH(ε_y + e_y − 1 ⊗ e_x)… is constant between checks, exactly. At a check
//! s jumps from h to 0, z does not jump, and every player decides on the pre-update state:
//!
//! - periodic law: e⁺ = 0;
//! - event law: per player i, e_i⁺ = 0 (it broadcasts) or e_i⁺ = e_i⁻ with
//!   ‖e_i⁻‖² ≤ σ_i ‖((L ⊗ I)(ỹ + e_y⁻))_i‖² + K_i δ_i(t_k) (it does not; (no_trigger_con) with the
//!   consensus term of ŷ before anyone's broadcast).
//!
//! Certificate (after Briat, Automatica 49(11), 2013: a clock-dependent Lyapunov function,
//! piecewise linear in the clock): W(ξ, s) = ξᵀ P(s) ξ with P(s) linear between the values
//! P_0, …, P_K at the nodes s_k = k h/K (K = `segments`), and
//!
//! - P_k ≻ 0 at every node (so P(s) ≻ 0 on [0, h]);
//! - flow: on segment k, Ψ_γ(s) = Ṗ_k + He(P(s) [I; −I] [A B E]) + 2γ P(s) + sector(λ(s)) ≺ 0
//!   at both ends s_k and s_{k+1}, with Ṗ_k = (P_{k+1} − P_k) K/h and λ(s) ≥ 0 linear between
//!   its node values: Ψ_γ is affine in s on the segment, so ≺ 0 on all of it;
//! - jump: W(ξ⁺, 0) ≤ W(ξ⁻, h) (+ Σ τ_i K_i δ_i in event mode), P(0) = P_0 and P(h) = P_K, by
//!   the S-procedure below.
//!
//! Every block is emitted once through a [`Sink`](super::lmi::Sink), for Clarabel and for the
//! verification.

use super::lmi::{EventData, FreeEntries, WStructure};
use nalgebra::DMatrix;

pub mod block;
pub mod block_event;
mod blocks;
mod periodic;

pub use blocks::{emit_flow, emit_jump, emit_lyapunov};
pub use periodic::{
    first_unstable_period, flow_matrix, period_upper_bound, periodic_rate, periodic_transition,
    rate_upper_bound,
};

/// What happens at a check t_k = k h.
#[derive(Debug, Clone)]
pub enum SampledLaw {
    /// Every player broadcasts at every check: e(t_k⁺) = 0.
    Periodic,
    /// (ET_law) decided at every check on the pre-update state, thresholds σ_i.
    Event(EventData),
}

impl SampledLaw {
    pub fn is_event(&self) -> bool {
        matches!(self, SampledLaw::Event(_))
    }
}

/// Index layout of the sampled LMIs. ξ = (z, e) (dim 2·nz): z as in
/// [`Layout`](super::lmi::Layout) (ε_x,i at i, ỹ_ij at N + jN + i), e at nz + the same index.
/// The flow block appends w (2·nz + i); the event jump block appends e⁺ (2·nz + the z index),
/// after (z, e⁻).
#[derive(Debug, Clone, Copy)]
pub struct SampledLayout {
    pub n: usize,
}

impl SampledLayout {
    /// dim z = N + N².
    pub fn nz(&self) -> usize {
        self.n + self.n * self.n
    }
    /// dim ξ = dim (z, e).
    pub fn xi_dim(&self) -> usize {
        2 * self.nz()
    }
    /// dim (ξ, w) of the flow blocks.
    pub fn flow_dim(&self) -> usize {
        self.xi_dim() + self.n
    }
    /// dim (z, e⁻, e⁺) of the event jump block.
    pub fn event_jump_dim(&self) -> usize {
        3 * self.nz()
    }
    /// ε_x,i.
    pub fn x(&self, i: usize) -> usize {
        i
    }
    /// ỹ_ij.
    pub fn y(&self, i: usize, j: usize) -> usize {
        self.n + j * self.n + i
    }
    /// e_x,i.
    pub fn ex(&self, i: usize) -> usize {
        self.nz() + self.x(i)
    }
    /// e_y,ij.
    pub fn ey(&self, i: usize, j: usize) -> usize {
        self.nz() + self.y(i, j)
    }
    /// w_i in the flow block.
    pub fn w(&self, i: usize) -> usize {
        self.xi_dim() + i
    }
    /// The block of an index for the free entries of a `star` P: `None` for the hub ε_x,
    /// `Some(j)` for ỹ_·j, e_y,·j and e_x,j.
    pub fn star_block(&self, p: usize) -> Option<usize> {
        let c = p % self.nz();
        if c < self.n {
            (p >= self.nz()).then_some(c)
        } else {
            Some((c - self.n) / self.n)
        }
    }

    /// The group of an index of any of the blocks, by its component c = p mod nz: `None` for
    /// the hub (ε_x, e_x, e⁺_x; the flow's w_i = 2 nz + i reads as c = i, hub too), `Some(j)`
    /// for ỹ_·j, e_y,·j, e⁺_y,·j.
    pub fn group(&self, p: usize) -> Option<usize> {
        let c = p % self.nz();
        if c < self.n {
            None
        } else {
            Some((c - self.n) / self.n)
        }
    }
}

crate::certify::lmi::impl_positions!(SampledLayout);

/// The free entries of every P_k (the same pattern) and the multipliers, with their positions
/// in the SDP vector: P_0 pairs, …, P_K pairs, λ at each node, then in event mode τ (≥ 0) and
/// μ (free).
#[derive(Debug, Clone)]
pub struct SampledVariables {
    pub lay: SampledLayout,
    pub event: bool,
    /// K, the clock segments: nodes 0..=K.
    pub segments: usize,
    /// (p, q), p ≤ q, over ξ.
    pub pairs: Vec<(usize, usize)>,
    /// index[p·dim + q], `usize::MAX` when the entry is fixed at 0.
    index: Vec<usize>,
    /// For each row r of P, the columns p with P_rp free.
    pub rows: Vec<Vec<usize>>,
}

impl SampledVariables {
    pub fn new(lay: SampledLayout, structure: WStructure, event: bool, segments: usize) -> Self {
        let d = lay.xi_dim();
        let free = |p: usize, q: usize| match structure {
            WStructure::Full => true,
            // the hub is ε_x; e_x,j joins block j (it drives only ỹ_·j), which keeps the cliques
            // of every block at 4N + 1 as in the continuous event LMI (and lost nothing on the
            // example against e_x in the hub, proofs/certify.md §8.6)
            // (`Block` has no SDP of its own for the sampled loop: `certify` refuses it there;
            // `Auto` is resolved before)
            WStructure::Star | WStructure::Block | WStructure::Auto => {
                match (lay.star_block(p), lay.star_block(q)) {
                    (Some(a), Some(b)) => a == b,
                    _ => true,
                }
            }
        };
        let FreeEntries { pairs, index, rows } = FreeEntries::new(d, free);
        Self {
            lay,
            event,
            segments: segments.max(1),
            pairs,
            index,
            rows,
        }
    }

    /// The nodes 0..=K.
    pub fn nodes(&self) -> usize {
        self.segments + 1
    }

    /// The pair index of P_pq, if free.
    pub fn pair(&self, p: usize, q: usize) -> Option<usize> {
        let k = self.index[p * self.lay.xi_dim() + q];
        (k != usize::MAX).then_some(k)
    }

    /// Position of the pair k of P at `node` (0: s = 0, K: s = h).
    pub fn p(&self, node: usize, k: usize) -> usize {
        node * self.pairs.len() + k
    }

    /// Position of λ_i at `node`.
    pub fn lambda(&self, node: usize, i: usize) -> usize {
        self.nodes() * self.pairs.len() + node * self.lay.n + i
    }

    /// Position of τ_i (event mode).
    pub fn tau(&self, i: usize) -> usize {
        self.nodes() * (self.pairs.len() + self.lay.n) + i
    }

    /// Position of μ_c, the multiplier of e⁺_c (e⁺_c − e⁻_c) = 0 (event mode; free sign).
    pub fn mu(&self, c: usize) -> usize {
        self.nodes() * (self.pairs.len() + self.lay.n) + self.lay.n + c
    }

    /// Length of the SDP vector.
    pub fn len(&self) -> usize {
        self.nodes() * (self.pairs.len() + self.lay.n)
            + if self.event {
                self.lay.n + self.lay.nz()
            } else {
                0
            }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Positions of the multipliers that must be ≥ 0: λ at every node, τ.
    pub fn nonnegative(&self) -> std::ops::Range<usize> {
        let base = self.nodes() * self.pairs.len();
        base..base + self.nodes() * self.lay.n + if self.event { self.lay.n } else { 0 }
    }

    /// P at `node` as a dense symmetric matrix from an SDP vector.
    pub fn p_matrix(&self, node: usize, values: &[f64]) -> DMatrix<f64> {
        let d = self.lay.xi_dim();
        let mut m = DMatrix::zeros(d, d);
        for (k, &(p, q)) in self.pairs.iter().enumerate() {
            let v = values[self.p(node, k)];
            m[(p, q)] = v;
            m[(q, p)] = v;
        }
        m
    }
}

/// The default number of clock segments of P(s) (proofs/certify.md §8.6: on the example one
/// segment certifies check periods up to 0.49 of the exact limit, two up to 0.65, three up to
/// 0.74, at about 1, 2 and 4 times the cost of a solve).
pub const DEFAULT_SEGMENTS: usize = 2;

/// The clock segments `certify` uses at check period h when none are asked for: one segment
/// while h is at most 1/8 of `h_top` (the first unstable period of the slope-0/1 loops: there
/// a second segment gained nothing on the example, 0.0367 against 0.0370), else
/// [`DEFAULT_SEGMENTS`].
pub fn segments_for(h: f64, h_top: Option<f64>) -> usize {
    match h_top {
        Some(top) if top > 0.0 && h <= top / 8.0 => 1,
        _ => DEFAULT_SEGMENTS,
    }
}

/// The sampled-data LMI of one (system, h, law): its variables and data.
#[derive(Debug, Clone)]
pub struct SampledLmi {
    pub vars: SampledVariables,
    /// The check period h.
    pub h: f64,
    pub law: SampledLaw,
    /// The pattern asked for.
    pub structure: WStructure,
}

impl SampledLmi {
    pub fn new(n: usize, structure: WStructure, h: f64, law: SampledLaw, segments: usize) -> Self {
        let lay = SampledLayout { n };
        Self {
            vars: SampledVariables::new(lay, structure, law.is_event(), segments),
            h,
            law,
            structure,
        }
    }

    pub fn jump_dim(&self) -> usize {
        match self.law {
            SampledLaw::Periodic => self.vars.lay.xi_dim(),
            SampledLaw::Event(_) => self.vars.lay.event_jump_dim(),
        }
    }
}

/// The small system the block and transition tests share.
#[cfg(test)]
pub(crate) mod fixtures {
    use crate::certify::lmi::LqSystem;
    use crate::network::Digraph;
    use nalgebra::DMatrix;

    pub(super) fn ring3() -> Digraph {
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        Digraph::from_adjacency(a).unwrap()
    }

    pub(super) fn system() -> LqSystem {
        let m = DMatrix::from_row_slice(3, 3, &[2.0, 0.5, -0.3, 0.4, 1.5, 0.2, 0.1, -0.6, 1.8]);
        LqSystem::new(m, &ring3(), 0.3, 1.7)
    }

    /// The example's game at β = 10 (α = 0.14) and its periodic block certificate problem with
    /// checks every `h`, one clock segment.
    #[cfg(feature = "sdp")]
    pub(crate) fn example_block(h: f64) -> (LqSystem, crate::certify::CertProblem) {
        let text = include_str!("../../../examples/spectrum_access.toml")
            .replace("beta = 1.5", "beta = 10.0");
        let problem = crate::config::Problem::from_toml_str(&text).unwrap();
        let (m, _) = crate::certify::lq_data(&problem).unwrap();
        let sys = LqSystem::new(m, &problem.network, 0.14, 10.0);
        let cp = crate::certify::CertProblem::sampled_block(sys.clone(), h, 1, 10.0, vec![1.0; 5]);
        (sys, cp)
    }

    pub(super) fn values(len: usize) -> Vec<f64> {
        (0..len)
            .map(|k| ((k * 37 % 101) as f64) / 50.0 - 0.7)
            .collect()
    }
}
