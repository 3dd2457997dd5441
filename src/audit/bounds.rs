//! `nse-check bounds`: the digraph, Lemma 1's P and Q, the game constants μ and l_i, and
//! Theorem 1's bounds with a verdict for the configured α, β and σ_i.

use crate::config::Problem;
use crate::game::{game_constants, GameConstants};
use crate::lyapunov::{is_nonsingular_m_matrix, lemma1, LyapunovSummary, PStrategy};
use crate::theorem::{corrected::corrected, published::published, TheoremInputs, TheoremReport};
use crate::Error;
use serde::Serialize;

/// Options of `nse-check bounds`.
#[derive(Debug, Clone)]
pub struct BoundsOptions {
    /// The P that feeds the theorem.
    pub strategy: PStrategy,
}

impl Default for BoundsOptions {
    fn default() -> Self {
        Self {
            strategy: PStrategy::Lyap,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct GraphReport {
    pub strongly_connected: bool,
    /// d_i^in.
    pub in_degree: Vec<f64>,
    /// ‖L‖.
    pub laplacian_norm: f64,
    pub edges: usize,
    /// H = L ⊗ I_N + B_0 is a non-singular M-matrix (graph test, block by block).
    pub m_matrix: bool,
}

/// A P strategy that was tried beside the selected one.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum StrategyOutcome {
    Solved(LyapunovSummary),
    Failed { strategy: PStrategy, error: String },
}

#[derive(Debug, Clone, Serialize)]
pub struct BoundsReport {
    pub players: usize,
    pub model: &'static str,
    pub graph: GraphReport,
    /// Lemma 1 for the strategy that feeds the theorem.
    pub lyapunov: LyapunovSummary,
    /// Every strategy, side by side.
    pub strategies: Vec<StrategyOutcome>,
    pub game: GameConstants,
    pub parameters: TheoremInputs,
    /// Theorem 1 as printed in the paper (unsound for large β, `proofs/ERRATA.md`).
    pub published: TheoremReport,
    /// Theorem 1 corrected (`proofs/`); the verdict and exit code follow it.
    pub corrected: TheoremReport,
    /// `holds` when every condition of the corrected theorem holds, else `fails`.
    pub verdict: &'static str,
    /// Why the verdict fails (empty when it holds).
    pub verdict_reasons: Vec<String>,
}

impl BoundsReport {
    /// 0 when the verdict holds, 1 when the audit found a failing condition.
    pub fn exit_code(&self) -> i32 {
        if self.verdict == "holds" {
            0
        } else {
            1
        }
    }
}

/// Runs the `bounds` audit.
pub fn bounds(problem: &Problem, options: &BoundsOptions) -> Result<BoundsReport, Error> {
    let network = &problem.network;
    let graph = GraphReport {
        strongly_connected: network.is_strongly_connected(),
        in_degree: network.in_degree(),
        laplacian_norm: network.laplacian_norm(),
        edges: network.edge_count(),
        m_matrix: is_nonsingular_m_matrix(network),
    };
    let mut strategies = Vec::new();
    let mut selected = None;
    for strategy in [PStrategy::Lyap, PStrategy::Diagonal] {
        match lemma1(network, strategy) {
            Ok(summary) => {
                if strategy == options.strategy {
                    selected = Some(summary.clone());
                }
                strategies.push(StrategyOutcome::Solved(summary));
            }
            Err(e) if strategy == options.strategy => return Err(e.into()),
            Err(e) => strategies.push(StrategyOutcome::Failed {
                strategy,
                error: e.to_string(),
            }),
        }
    }
    let lyapunov =
        selected.ok_or_else(|| Error::Computation("no Lyapunov pair was computed".into()))?;
    let game = game_constants(&problem.game);
    let alg = &problem.algorithm;
    let parameters = TheoremInputs {
        players: problem.players(),
        mu: game.mu,
        lipschitz_max: game.lipschitz_max,
        lambda: lyapunov.lambda_min_q,
        norm_p: lyapunov.norm_p,
        lambda_max_p: lyapunov.lambda_max_p,
        norm_ph: lyapunov.norm_ph,
        laplacian_norm: graph.laplacian_norm,
        alpha: alg.alpha,
        beta: alg.beta,
        sigma: alg.sigma.clone(),
        eta: alg.eta,
        kappa: alg.kappa,
        a: alg.a,
        c_min: alg.c.iter().cloned().fold(f64::INFINITY, f64::min),
    };
    let published = published(&parameters);
    let corrected = corrected(&parameters);
    let mut verdict_reasons: Vec<String> = corrected
        .conditions
        .iter()
        .filter(|c| !c.holds)
        .map(|c| format!("{} fails (corrected Theorem 1)", c.name))
        .collect();
    if !game.exact {
        verdict_reasons.push(
            "μ and l_i hold only on the action box, but Theorem 1 assumes them on all of ℝ^N \
             (estimates y_i leave the box)"
                .into(),
        );
    }
    let verdict = if verdict_reasons.is_empty() {
        "holds"
    } else {
        "fails"
    };
    Ok(BoundsReport {
        players: problem.players(),
        model: problem.game.cost.name(),
        graph,
        lyapunov,
        strategies,
        game,
        parameters,
        published,
        corrected,
        verdict,
        verdict_reasons,
    })
}
