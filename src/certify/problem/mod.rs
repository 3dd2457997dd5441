//! One certificate problem: the LMI blocks of a (system, mode), emitted once for Clarabel
//! (`sdp`) and for the a-posteriori verification ([`verify_solution`]).
//!
//! Every block is a symmetric matrix G_b(x) linear in the SDP vector x that the certificate needs
//! positive definite: the Lyapunov matrices (W, or P(0) and P(h)), the decay conditions
//! (−Φ_γ, or −Ψ_γ(0) and −Ψ_γ(h)) and, for the sampled loop, the jump condition.

// `!(x > 0.0)` on purpose throughout: a NaN must fail every check, never pass one.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod evidence;

pub(crate) use evidence::clamped_multipliers;
pub use evidence::{proved_rate, verify_solution, BlockEvidence};

use super::lmi::{
    build_phi_with, EventData, Layout, LqSystem, ProjectionModel, Sink, Var, Variables, WStructure,
};
use super::sampled::block::BlockSampledLmi;
use super::sampled::block_event::BlockEventLmi;
use super::sampled::{self, SampledLaw, SampledLmi};
use super::verify;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// Below this α·h the sampled block certificates' SDPs are solved on the clock variables first
/// (`sdp::SolverVariables::Clock`). P_X is of size 1/(h × the x-loop's rate) and its node
/// values differ by about α·h relatively; measured on the example (proofs/certify.md §10, "Clock
/// variables"): at α·h ≤ 4e-8 only the clock variables certify, around 4e-7 to 4e-6 both give the
/// same rate, and at 7e-5 and 2.5e-4 (event mode) the node values certify a little more, faster.
/// Either way the other choice is tried when the first fails without a proof of infeasibility.
pub const CLOCK_VARIABLES_BELOW: f64 = 1e-5;

/// Below this α·h a sampled block certificate's probe that fails is posed again with its jump
/// cones scaled by 1e4, 1e6, then 1e2 ([`CertProblem::jump_scales`]; the searches start from the
/// last one that verified). There P_X changes by a relative
/// ~α·h over a check, so the jump form (P_X(h) − P_X(0) on ε_x) is that much smaller than P_X,
/// and with J = 1 only points with P_X ~ 1/(α·h) satisfy it: Clarabel, whose infeasibility test
/// rules out only points of moderate size, stopped at γ = 0 with (Almost)PrimalInfeasible or a
/// numerical error on the example at β = 9900, α = 1e-4, h = 4e-7 (now 1.087e-4, with J = 1e4)
/// and β = 300, h = 4e-6 (now 1.088e-4), and on `proofs/data/sa20.toml` (now 1.057e-4, with
/// J = 1e6). No scale is best everywhere (measured, proofs/certify.md §10), hence
/// a fallback, not a new default; above this α·h (`proofs/data/g10.toml`, g20: 2.5e-4) nothing
/// changes.
pub const JUMP_RESCALE_BELOW: f64 = 1e-7;

/// Which LMI a [`CertProblem`] is.
#[derive(Debug, Clone)]
pub enum LmiKind {
    /// proofs/certify.md §2: the continuous-time model; e = 0 (`event` = `None`) or the
    /// no-trigger condition assumed at every instant (`event` = `Some`, continuous monitoring,
    /// not what is run; kept as a library reference, the command line never reports it).
    Continuous {
        vars: Variables,
        event: Option<EventData>,
    },
    /// proofs/certify.md §8: checks every h, x̂ and ŷ held in between.
    Sampled(SampledLmi),
    /// proofs/certify.md §10: the periodic law with checks every h, W fixed up to P_X(s) and
    /// θ_j in the predicted estimates (`--structure block --mode periodic`).
    SampledBlock(BlockSampledLmi),
    /// proofs/certify.md §11: the event law with checks every h, W fixed up to P_X(s), θ_j and
    /// φ_j in the predicted estimates and the held inputs (`--structure block --mode event`).
    SampledBlockEvent(BlockEventLmi),
}

/// What a block proves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BlockRole {
    /// A Lyapunov matrix (its entries are the certificate itself: no rounding in forming it).
    Lyapunov,
    /// A decay condition, depending on γ.
    Decay,
    /// The jump condition at a check.
    Jump,
}

/// The blocks, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BlockId {
    W,
    Phi,
    /// P at a clock node (0: s = 0, K: s = h).
    P(usize),
    /// The flow condition on a clock segment at one of its nodes: (segment, node).
    Flow(usize, usize),
    Jump,
}

/// One block: G ≻ 0 is what the certificate needs, with G = −(emitted form) when `negate`.
#[derive(Debug, Clone)]
pub struct BlockSpec {
    pub id: BlockId,
    /// What G ≻ 0 means, for the report ("Φ_γ ≺ 0", "P(s = h) ≻ 0", …).
    pub claim: String,
    pub dim: usize,
    pub role: BlockRole,
    pub negate: bool,
    /// Part of the SDP. P(h) = P_K ≻ 0 is not: the jump block implies it (P(h) ⪰ J P(0) J +
    /// G_jump with J P(0) J ⪰ 0 in the periodic case, and the same on e⁺ = 0 in the event
    /// case), so Clarabel does not need the cone; the verification still proves it.
    pub in_sdp: bool,
}

/// [`clock_blocks`] of a block certificate (§10, §11): W(·, s_k) ≻ 0 as a form in ζ
/// (dimension `state_dim`) at every node.
fn block_clock_blocks(
    segments: usize,
    state_dim: usize,
    flow_dim: usize,
    jump_claim: &str,
    jump_dim: usize,
) -> Vec<BlockSpec> {
    clock_blocks(
        segments,
        &|node, name| BlockSpec {
            id: BlockId::P(node),
            claim: format!("W(·, {name}) ≻ 0"),
            dim: state_dim,
            role: BlockRole::Lyapunov,
            negate: false,
            in_sdp: true,
        },
        flow_dim,
        jump_claim.to_string(),
        jump_dim,
    )
}

/// The blocks of a clock-dependent certificate with K = `segments`: the Lyapunov matrix at every
/// node (`lyapunov(node, name)`), the flow condition at both ends of every segment, the jump.
fn clock_blocks(
    segments: usize,
    lyapunov: &dyn Fn(usize, &str) -> BlockSpec,
    flow_dim: usize,
    jump_claim: String,
    jump_dim: usize,
) -> Vec<BlockSpec> {
    let k = segments;
    let node_name = |node: usize| match node {
        0 => "s = 0".to_string(),
        n if n == k => "s = h".to_string(),
        1 => format!("s = h/{k}"),
        n => format!("s = {n}h/{k}"),
    };
    let mut blocks: Vec<BlockSpec> = (0..=k)
        .map(|node| lyapunov(node, &node_name(node)))
        .collect();
    for seg in 0..k {
        for node in [seg, seg + 1] {
            blocks.push(BlockSpec {
                id: BlockId::Flow(seg, node),
                claim: format!(
                    "flow on segment {} at {}: Ψ_γ ≺ 0",
                    seg + 1,
                    node_name(node)
                ),
                dim: flow_dim,
                role: BlockRole::Decay,
                negate: true,
                in_sdp: true,
            });
        }
    }
    blocks.push(BlockSpec {
        id: BlockId::Jump,
        claim: jump_claim,
        dim: jump_dim,
        role: BlockRole::Jump,
        negate: false,
        in_sdp: true,
    });
    blocks
}

/// Everything the certificate of one (α, β, σ, mode, h) needs.
#[derive(Debug, Clone)]
pub struct CertProblem {
    pub sys: LqSystem,
    pub lmi: LmiKind,
    /// η of (delta).
    pub eta: f64,
    /// K_i = (ln κ − ln a)/c_i.
    pub k_delta: Vec<f64>,
    /// [`ProjectionModel::Sector`] for every certificate the CLI reports.
    pub projection: ProjectionModel,
}

impl CertProblem {
    /// The continuous-time LMI of §2: e = 0 when `sigma` is `None`, else the no-trigger
    /// condition with thresholds σ_i assumed at every instant.
    pub fn new(
        sys: LqSystem,
        structure: WStructure,
        sigma: Option<Vec<f64>>,
        eta: f64,
        k_delta: Vec<f64>,
    ) -> Self {
        let layout = Layout {
            n: sys.n,
            event: sigma.is_some(),
        };
        Self {
            lmi: LmiKind::Continuous {
                vars: Variables::new(layout, structure),
                event: sigma.map(|sigma| EventData { sigma }),
            },
            sys,
            eta,
            k_delta,
            projection: ProjectionModel::Sector,
        }
    }

    /// The sampled-data LMI of §8: checks every `h` under `law`, P(s) linear on each of
    /// [`sampled::DEFAULT_SEGMENTS`] clock segments.
    pub fn sampled(
        sys: LqSystem,
        structure: WStructure,
        h: f64,
        law: SampledLaw,
        eta: f64,
        k_delta: Vec<f64>,
    ) -> Self {
        Self::sampled_with_segments(
            sys,
            structure,
            h,
            law,
            eta,
            k_delta,
            sampled::DEFAULT_SEGMENTS,
        )
    }

    /// [`CertProblem::sampled`] with `segments` clock segments of P(s).
    pub fn sampled_with_segments(
        sys: LqSystem,
        structure: WStructure,
        h: f64,
        law: SampledLaw,
        eta: f64,
        k_delta: Vec<f64>,
        segments: usize,
    ) -> Self {
        Self {
            lmi: LmiKind::Sampled(SampledLmi::new(sys.n, structure, h, law, segments)),
            sys,
            eta,
            k_delta,
            projection: ProjectionModel::Sector,
        }
    }

    /// The block certificate of the periodic law (§10) at check period `h` with `segments`
    /// clock segments. When some held consensus map G_j = I − βhH_j does not
    /// contract there are no shapes: every solve is then infeasible and nothing verifies.
    pub fn sampled_block(
        sys: LqSystem,
        h: f64,
        segments: usize,
        eta: f64,
        k_delta: Vec<f64>,
    ) -> Self {
        let lmi = BlockSampledLmi::new(&sys, h, segments);
        Self {
            lmi: LmiKind::SampledBlock(lmi),
            sys,
            eta,
            k_delta,
            projection: ProjectionModel::Sector,
        }
    }

    /// The block certificate of the event law (§11) at check period `h` with `segments` clock
    /// segments and thresholds `sigma`. Without shapes (some G_j = I − βhH_j does not
    /// contract) every solve is infeasible and nothing verifies.
    pub fn sampled_block_event(
        sys: LqSystem,
        h: f64,
        segments: usize,
        sigma: Vec<f64>,
        eta: f64,
        k_delta: Vec<f64>,
    ) -> Self {
        let lmi = BlockEventLmi::new(&sys, h, segments, sigma);
        Self {
            lmi: LmiKind::SampledBlockEvent(lmi),
            sys,
            eta,
            k_delta,
            projection: ProjectionModel::Sector,
        }
    }

    /// This problem's size as the memory estimate sees it.
    pub fn workload(&self) -> crate::config::limits::CertifyWork {
        let (mode, segments) = match &self.lmi {
            LmiKind::Continuous { .. } => (super::CertifyMode::Continuous, 1),
            LmiKind::Sampled(s) => (
                if s.law.is_event() {
                    super::CertifyMode::Event
                } else {
                    super::CertifyMode::Periodic
                },
                s.vars.segments,
            ),
            LmiKind::SampledBlock(b) => (super::CertifyMode::Periodic, b.segments),
            LmiKind::SampledBlockEvent(b) => (super::CertifyMode::Event, b.segments),
        };
        super::workload(mode, self.structure(), Some(segments))
    }

    /// SDP solves of this problem run at once (2, or 1 for large SDPs, each then on two solver
    /// threads): [`crate::config::limits::CertifyWork::solves_at_once`].
    pub fn solves_at_once(&self) -> usize {
        self.workload().solves_at_once(self.sys.n)
    }

    /// The pattern of the Lyapunov matrix.
    pub fn structure(&self) -> WStructure {
        match &self.lmi {
            LmiKind::Continuous { vars, .. } => vars.structure,
            LmiKind::Sampled(s) => s.structure,
            LmiKind::SampledBlock(_) | LmiKind::SampledBlockEvent(_) => WStructure::Block,
        }
    }

    /// Whether the SDP has a second choice of solver variables (the clock variables of the
    /// sampled block certificates, `sdp::SolverVariables::Clock`).
    pub fn has_clock_variables(&self) -> bool {
        matches!(
            self.lmi,
            LmiKind::SampledBlock(_) | LmiKind::SampledBlockEvent(_)
        )
    }

    /// The solver variables tried first (`sdp::SolverVariables`): the clock variables where
    /// α·h < [`CLOCK_VARIABLES_BELOW`], P_X's node values otherwise (and for every other LMI).
    #[cfg(feature = "sdp")]
    pub fn solver_variables(&self) -> crate::certify::sdp::SolverVariables {
        use crate::certify::sdp::SolverVariables;
        match self.check_period() {
            Some(h) if self.has_clock_variables() && self.sys.alpha * h < CLOCK_VARIABLES_BELOW => {
                SolverVariables::Clock
            }
            _ => SolverVariables::Nodes,
        }
    }

    /// The jump normalisations a probe is posed with, in order, until one verifies
    /// (`sdp::Posing::jump_scale`): 1, and below [`JUMP_RESCALE_BELOW`] also 1e4, 1e6 and 1e2
    /// for the sampled block certificates.
    pub fn jump_scales(&self) -> &'static [f64] {
        match self.check_period() {
            Some(h) if self.has_clock_variables() && self.sys.alpha * h < JUMP_RESCALE_BELOW => {
                &[1.0, 1e4, 1e6, 1e2]
            }
            _ => &[1.0],
        }
    }

    /// The check period h (sampled LMIs).
    pub fn check_period(&self) -> Option<f64> {
        match &self.lmi {
            LmiKind::Sampled(s) => Some(s.h),
            LmiKind::SampledBlock(b) => Some(b.h),
            LmiKind::SampledBlockEvent(b) => Some(b.h),
            LmiKind::Continuous { .. } => None,
        }
    }

    /// The δ part of V is present (a no-trigger condition with its K_i δ_i slack): 2γ < η.
    pub fn has_delta_term(&self) -> bool {
        match &self.lmi {
            LmiKind::Continuous { event, .. } => event.is_some(),
            LmiKind::Sampled(s) => s.law.is_event(),
            LmiKind::SampledBlock(_) => false,
            LmiKind::SampledBlockEvent(_) => true,
        }
    }

    /// dim of the Lyapunov function's argument: z (continuous) or ξ = (z, e) (sampled).
    pub fn state_dim(&self) -> usize {
        match &self.lmi {
            LmiKind::Continuous { vars, .. } => vars.nz,
            LmiKind::Sampled(s) => s.vars.lay.xi_dim(),
            LmiKind::SampledBlock(b) => b.lay.state_dim(),
            LmiKind::SampledBlockEvent(b) => b.lay.state_dim(),
        }
    }

    /// The largest block.
    pub fn lmi_dim(&self) -> usize {
        self.blocks().iter().map(|b| b.dim).max().unwrap_or(0)
    }

    /// Length of the SDP vector.
    pub fn num_vars(&self) -> usize {
        match &self.lmi {
            LmiKind::Continuous { vars, .. } => vars.len(),
            LmiKind::Sampled(s) => s.vars.len(),
            LmiKind::SampledBlock(b) => b.len(),
            LmiKind::SampledBlockEvent(b) => b.len(),
        }
    }

    /// Positions of the multipliers that must be ≥ 0 (λ, τ; not the free μ of the jump).
    pub fn nonnegative(&self) -> std::ops::Range<usize> {
        match &self.lmi {
            LmiKind::Continuous { vars, .. } => vars.w_pairs.len()..vars.len(),
            LmiKind::Sampled(s) => s.vars.nonnegative(),
            LmiKind::SampledBlock(b) => b.nonnegative(),
            LmiKind::SampledBlockEvent(b) => b.nonnegative(),
        }
    }

    /// The SDP's objective: the traces of the Lyapunov matrices over their dimension plus the
    /// nonnegative multipliers over N (the LMI is homogeneous; this keeps the point bounded).
    pub fn objective(&self) -> Vec<f64> {
        let mut c = vec![0.0; self.num_vars()];
        match &self.lmi {
            LmiKind::Continuous { vars, .. } => {
                for (k, &(p, q)) in vars.w_pairs.iter().enumerate() {
                    if p == q {
                        c[k] = 1.0 / vars.nz as f64;
                    }
                }
            }
            LmiKind::Sampled(s) => {
                let d = s.vars.lay.xi_dim() as f64;
                for (k, &(p, q)) in s.vars.pairs.iter().enumerate() {
                    if p == q {
                        for node in 0..s.vars.nodes() {
                            c[s.vars.p(node, k)] = 1.0 / d;
                        }
                    }
                }
            }
            LmiKind::SampledBlock(b) => c = b.objective(),
            LmiKind::SampledBlockEvent(b) => c = b.objective(),
        }
        for k in self.nonnegative() {
            c[k] = 1.0 / self.sys.n as f64;
        }
        c
    }

    /// The blocks, in a fixed order.
    pub fn blocks(&self) -> Vec<BlockSpec> {
        match &self.lmi {
            LmiKind::Continuous { vars, event } => {
                let dim = Layout {
                    n: self.sys.n,
                    event: event.is_some(),
                }
                .dim();
                vec![
                    BlockSpec {
                        id: BlockId::W,
                        claim: "W ≻ 0".to_string(),
                        dim: vars.nz,
                        role: BlockRole::Lyapunov,
                        negate: false,
                        in_sdp: true,
                    },
                    BlockSpec {
                        id: BlockId::Phi,
                        claim: "Φ_γ ≺ 0".to_string(),
                        dim,
                        role: BlockRole::Decay,
                        negate: true,
                        in_sdp: true,
                    },
                ]
            }
            LmiKind::Sampled(s) => {
                let lay = s.vars.lay;
                let k = s.vars.segments;
                clock_blocks(
                    k,
                    &|node, name| BlockSpec {
                        id: BlockId::P(node),
                        claim: format!("P({name}) ≻ 0"),
                        dim: lay.xi_dim(),
                        role: BlockRole::Lyapunov,
                        negate: false,
                        in_sdp: node < k,
                    },
                    lay.flow_dim(),
                    match s.law {
                        SampledLaw::Periodic => "jump: W(ξ⁺, 0) ≤ W(ξ⁻, h) (e⁺ = 0)".to_string(),
                        SampledLaw::Event(_) => {
                            "jump: W(ξ⁺, 0) ≤ W(ξ⁻, h) + Σ τ_i K_i δ_i (S-procedure)".to_string()
                        }
                    },
                    s.jump_dim(),
                )
            }
            LmiKind::SampledBlock(b) => block_clock_blocks(
                b.segments,
                b.lay.state_dim(),
                b.lay.flow_dim(),
                "jump: W(ζ⁺, 0) ≤ W(ζ⁻, h) (every player broadcasts)",
                b.lay.state_dim(),
            ),
            LmiKind::SampledBlockEvent(b) => block_clock_blocks(
                b.segments,
                b.lay.state_dim(),
                b.lay.flow_dim(),
                "jump: W(ζ⁺, 0) ≤ W(ζ⁻, h) + Σ τ_i K_i δ_i (S-procedure)",
                b.lay.jump_dim(),
            ),
        }
    }

    /// Emits the form of block `id` at rate γ (before the sign of [`BlockSpec::negate`]).
    pub fn emit(&self, id: BlockId, gamma: f64, sink: &mut dyn Sink) {
        match (&self.lmi, id) {
            (LmiKind::Continuous { vars, .. }, BlockId::W) => {
                for (k, &(p, q)) in vars.w_pairs.iter().enumerate() {
                    sink.add(p, q, vars.position(Var::W(k)), &[1.0]);
                }
            }
            (LmiKind::Continuous { vars, event }, BlockId::Phi) => build_phi_with(
                &self.sys,
                vars,
                gamma,
                event.as_ref(),
                self.projection,
                sink,
            ),
            (LmiKind::Sampled(s), BlockId::P(node)) => sampled::emit_lyapunov(&s.vars, node, sink),
            (LmiKind::Sampled(s), BlockId::Flow(seg, node)) => sampled::emit_flow(
                &self.sys,
                &s.vars,
                s.vars.segments as f64 / s.h,
                seg,
                node,
                gamma,
                self.projection,
                sink,
            ),
            (LmiKind::Sampled(s), BlockId::Jump) => {
                sampled::emit_jump(&self.sys, &s.vars, &s.law, sink)
            }
            (LmiKind::SampledBlock(b), BlockId::P(node)) => b.emit_w(&self.sys, node, sink),
            (LmiKind::SampledBlock(b), BlockId::Flow(seg, node)) => {
                b.emit_flow(&self.sys, seg, node, gamma, sink)
            }
            (LmiKind::SampledBlock(b), BlockId::Jump) => b.emit_jump(&self.sys, sink),
            (LmiKind::SampledBlockEvent(b), BlockId::P(node)) => b.emit_w(node, sink),
            (LmiKind::SampledBlockEvent(b), BlockId::Flow(seg, node)) => {
                b.emit_flow(&self.sys, seg, node, gamma, sink)
            }
            (LmiKind::SampledBlockEvent(b), BlockId::Jump) => b.emit_jump(&self.sys, sink),
            _ => unreachable!("block {id:?} is not a block of this LMI"),
        }
    }

    /// G_b at `values` in binary64 with ρ ≥ ‖G_exact − G_computed‖₂ (0 for a Lyapunov block
    /// whose entries are the values themselves, [`verify::EvalSink::finish`]; not for the
    /// periodic block certificate's W, formed from the shapes and the data).
    pub fn block_with_rounding(
        &self,
        spec: &BlockSpec,
        values: &[f64],
        gamma: f64,
    ) -> (DMatrix<f64>, f64) {
        let mut sink = verify::EvalSink::new(values, spec.dim, self.sys.data_units);
        self.emit(spec.id, gamma, &mut sink);
        let (g, rho) = sink.finish();
        // negation is exact
        (if spec.negate { -g } else { g }, rho)
    }

    /// D with G_b(γ + d) = G_b(γ) − d·D for the decay blocks (2·diag(W, 0) or 2·diag(P(end), 0)),
    /// `None` for the blocks that do not depend on γ.
    pub fn gamma_slope(&self, spec: &BlockSpec, values: &[f64]) -> Option<DMatrix<f64>> {
        let (p, dim) = match (&self.lmi, spec.id) {
            (LmiKind::Continuous { vars, .. }, BlockId::Phi) => (vars.w_matrix(values), spec.dim),
            (LmiKind::Sampled(s), BlockId::Flow(_, node)) => {
                (s.vars.p_matrix(node, values), spec.dim)
            }
            (LmiKind::SampledBlock(b), BlockId::Flow(_, node)) => {
                return Some(b.gamma_slope(&self.sys, node, values));
            }
            (LmiKind::SampledBlockEvent(b), BlockId::Flow(_, node)) => {
                return Some(b.gamma_slope(&self.sys, node, values));
            }
            _ => return None,
        };
        let mut d = DMatrix::zeros(dim, dim);
        let k = p.nrows();
        d.view_mut((0, 0), (k, k)).copy_from(&(p * 2.0));
        Some(d)
    }

    /// D with G_b(t − Δ) = G_b(t) − Δ·D along t = 1/h for the flow blocks (K(P_k − P_{k+1}) ⊕ 0
    /// on segment k: Ψ contains (P_{k+1} − P_k) K/h), `None` for the others (which do not
    /// depend on h).
    pub fn period_slope(&self, spec: &BlockSpec, values: &[f64]) -> Option<DMatrix<f64>> {
        let LmiKind::Sampled(s) = &self.lmi else {
            return None;
        };
        let BlockId::Flow(seg, _) = spec.id else {
            return None;
        };
        let diff = (s.vars.p_matrix(seg, values) - s.vars.p_matrix(seg + 1, values))
            * s.vars.segments as f64;
        let mut d = DMatrix::zeros(spec.dim, spec.dim);
        let k = diff.nrows();
        d.view_mut((0, 0), (k, k)).copy_from(&diff);
        Some(d)
    }

    /// Upper bound on any certifiable rate. Continuous: the loops with slope 0 and slope 1 are
    /// both admissible (sector [0, 1]) and e = 0 is admissible in event mode. Sampled: the
    /// periodic loops with slopes 0 and 1 (every player broadcasting at every check is admissible
    /// in event mode too). And γ < η/2 with a δ term.
    pub fn rate_upper_bound(&self) -> f64 {
        let n = self.sys.n;
        let slopes: &[f64] = match self.projection {
            ProjectionModel::Sector => &[0.0, 1.0],
            ProjectionModel::Identity => &[1.0],
        };
        let mut ub = f64::INFINITY;
        for &k in slopes {
            let slope = DVector::from_element(n, k);
            let r = match self.check_period() {
                None => super::linear::linear_rate(&self.sys, &slope),
                Some(h) => sampled::periodic_rate(&self.sys, &slope, h),
            };
            match r {
                Some(r) if r.is_finite() => ub = ub.min(r),
                _ => ub = ub.min(0.0),
            }
        }
        if self.has_delta_term() {
            ub = ub.min(self.eta / 2.0);
        }
        ub
    }

    /// The factor c of the envelope ‖z(t)‖ ≤ √(c λ_max(W(0)) / λ_min(W)) ‖z(0)‖ e^{−γt}
    /// beyond the Lyapunov matrices: 1 when W acts on z (or on ξ ⊇ z); for the block
    /// certificate, whose W acts on ζ = (ε_x, e_x, u), the product of the gains z → ζ at t = 0⁺
    /// and ζ → z after it ([`BlockSampledLmi::envelope_gain`]).
    pub fn envelope_gain(&self) -> f64 {
        match &self.lmi {
            LmiKind::SampledBlock(b) => b.envelope_gain(&self.sys),
            LmiKind::SampledBlockEvent(b) => b.envelope_gain(&self.sys),
            _ => 1.0,
        }
    }

    /// max_i τ_i K_i (the δ slack of the no-trigger condition), `None` without one.
    pub fn tau_k_max(&self, values: &[f64]) -> Option<f64> {
        let tau = |i: usize| match &self.lmi {
            LmiKind::Continuous { vars, .. } => values[vars.position(Var::Tau(i))],
            LmiKind::Sampled(s) => values[s.vars.tau(i)],
            LmiKind::SampledBlock(_) => 0.0,
            LmiKind::SampledBlockEvent(b) => values[b.tau(i)],
        };
        self.has_delta_term().then(|| {
            (0..self.sys.n)
                .map(|i| tau(i) * self.k_delta[i])
                .fold(0.0, f64::max)
        })
    }

    /// ζ, the weight of Σ δ_i(0) in the envelope at rate r: max τ_i K_i/(η − 2r) (continuous
    /// monitoring, V = W + ζ Σ δ_i) or max τ_i K_i/(e^{(η − 2r)h} − 1) (checks every h: the sum
    /// of the slacks of all checks, proofs/certify.md §8.4). 0 without a δ term; `None` when
    /// 2r ≥ η.
    pub fn zeta_at(&self, tau_k_max: Option<f64>, rate: f64) -> Option<f64> {
        let Some(t) = tau_k_max else {
            return Some(0.0);
        };
        if !(2.0 * rate < self.eta) {
            return None;
        }
        let gap = self.eta - 2.0 * rate;
        Some(match self.check_period() {
            None => t / gap,
            // rounded up a little: a report figure, not part of the proof of any block
            Some(h) => t / (gap * h).exp_m1() * (1.0 + 1e-12),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::Digraph;

    /// A value x that makes every block of a continuous and a sampled problem positive
    /// definite is not needed here: the blocks of the two kinds have the announced sizes and
    /// roles, and the sampled objective weights both Lyapunov matrices.
    #[test]
    fn blocks_have_the_announced_shapes() {
        let g =
            Digraph::from_adjacency(DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 1.0, 0.0])).unwrap();
        let sys = LqSystem::new(DMatrix::identity(2, 2), &g, 0.2, 1.0);
        let c = CertProblem::new(sys.clone(), WStructure::Star, None, 10.0, vec![1.0; 2]);
        assert_eq!(c.blocks().len(), 2);
        assert_eq!(c.lmi_dim(), 6 + 2);
        let p = CertProblem::sampled(
            sys.clone(),
            WStructure::Star,
            0.1,
            SampledLaw::Periodic,
            10.0,
            vec![1.0; 2],
        );
        let b = p.blocks();
        // P at 3 nodes, 2 segments × 2 ends of flow, the jump
        assert_eq!(b.len(), 3 + 4 + 1);
        assert_eq!(b[3].dim, 12 + 2);
        assert_eq!(b[7].dim, 12);
        let e = CertProblem::sampled(
            sys,
            WStructure::Star,
            0.1,
            SampledLaw::Event(EventData {
                sigma: vec![0.1; 2],
            }),
            10.0,
            vec![1.0; 2],
        );
        assert_eq!(e.blocks()[7].dim, 18);
        assert!(e.has_delta_term() && !p.has_delta_term());
        let obj = p.objective();
        assert_eq!(obj.iter().filter(|&&v| v > 0.0).count(), 3 * 12 + 3 * 2);
    }

    /// The jump cones are posed three ways only for the sampled block certificates below
    /// `JUMP_RESCALE_BELOW` (α·h); every other problem keeps J = 1 alone, so its solves are
    /// those of before.
    #[test]
    fn jump_normalisations_are_tried_only_where_alpha_h_is_tiny() {
        let g =
            Digraph::from_adjacency(DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 1.0, 0.0])).unwrap();
        let sys = |alpha: f64| LqSystem::new(DMatrix::identity(2, 2), &g, alpha, 100.0);
        let block =
            |alpha: f64, h: f64| CertProblem::sampled_block(sys(alpha), h, 1, 10.0, vec![1.0; 2]);
        let event = |alpha: f64, h: f64| {
            CertProblem::sampled_block_event(sys(alpha), h, 1, vec![1e-5; 2], 10.0, vec![1.0; 2])
        };
        // α·h = 4e-11 and 2e-8 (below), 2e-7 and 2.5e-4 (above)
        assert_eq!(block(1e-4, 4e-7).jump_scales(), &[1.0, 1e4, 1e6, 1e2]);
        assert_eq!(event(1e-4, 2e-4).jump_scales(), &[1.0, 1e4, 1e6, 1e2]);
        assert_eq!(block(1e-3, 2e-4).jump_scales(), &[1.0]);
        assert_eq!(event(0.05, 0.005).jump_scales(), &[1.0]);
        let star = CertProblem::sampled(
            sys(1e-4),
            WStructure::Star,
            4e-7,
            SampledLaw::Periodic,
            10.0,
            vec![1.0; 2],
        );
        assert_eq!(star.jump_scales(), &[1.0]);
        let continuous = CertProblem::new(sys(1e-4), WStructure::Star, None, 10.0, vec![1.0; 2]);
        assert_eq!(continuous.jump_scales(), &[1.0]);
    }
}
