//! `nse-check bounds`: the digraph, Lemma 1's P and Q, the game constants μ and l_i, and
//! Theorem 1's bounds with a verdict for the configured α, β and σ_i.

use crate::config::Problem;
use crate::config::TriggerKind;
use crate::equilibrium::{self, Equilibrium};
use crate::game::{game_constants, GameConstants};
use crate::lyapunov::{
    is_nonsingular_m_matrix, lemma1_both_with_blocks, quadratic_form_v2, LyapunovSummary, PStrategy,
};
use crate::theorem::{
    corrected::corrected,
    published::published,
    sampled::{self, CheckPeriod, CheckedLaw, SampledInputs, SampledReport},
    time_to_accuracy, TheoremInputs, TheoremReport,
};
use crate::Error;
use nalgebra::DMatrix;
use serde::Serialize;

/// Options of `nse-check bounds`.
#[derive(Debug, Clone)]
pub struct BoundsOptions {
    /// The P that feeds the theorem.
    pub strategy: PStrategy,
    /// ε of the guaranteed time to ‖x(t) − x*‖ ≤ ε.
    pub epsilon: f64,
    /// When the verdict fails, search the nearest configuration that holds
    /// ([`super::suggest`]; audits it again and runs a short simulation of it).
    pub suggest: bool,
}

impl BoundsOptions {
    pub fn new(strategy: PStrategy, epsilon: f64) -> Result<Self, Error> {
        if !(epsilon.is_finite() && epsilon > 0.0) {
            return Err(Error::Argument(format!(
                "--epsilon must be a finite number > 0, got {}",
                crate::config::fmt_exact(epsilon)
            )));
        }
        Ok(Self {
            strategy,
            epsilon,
            suggest: false,
        })
    }
}

impl Default for BoundsOptions {
    fn default() -> Self {
        Self {
            strategy: PStrategy::Lyap,
            epsilon: 1e-3,
            suggest: false,
        }
    }
}

/// The time after which Theorem 1 (sampled at the check period) guarantees ‖x(t) − x*‖ ≤ ε.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct Guarantee {
    pub epsilon: f64,
    /// V_h(0) = φ2‖x(0) − x*‖² + φ1 ε_y(0)ᵀPε_y(0) + ζ_h N δ0 (`sampled.zeta`), from
    /// `[simulation]` x0, y0.
    pub v0: Option<f64>,
    /// t_ε = ln(V_h(0)/(φ2 ε²))/k_v(h), with k_v(h) = `sampled.k_v`.
    pub time: Option<f64>,
    /// Why `time` is `null`.
    pub reason: Option<String>,
}

#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum StrategyOutcome {
    Solved(LyapunovSummary),
    Failed { strategy: PStrategy, error: String },
}

/// The verdict of `nse-check bounds`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BoundsVerdict {
    /// Every condition of the theorem the verdict follows holds.
    Holds,
    /// Some condition fails (see `verdict_reasons`).
    Fails,
}

impl BoundsVerdict {
    /// The JSON spelling.
    pub fn name(self) -> &'static str {
        match self {
            BoundsVerdict::Holds => "holds",
            BoundsVerdict::Fails => "fails",
        }
    }
}

#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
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
    /// Theorem 1 corrected (`proofs/`), for continuous monitoring.
    pub corrected: TheoremReport,
    /// Theorem 1 for checks every h (`proofs/sampled.md`): the verdict needs it to hold at the
    /// check period, and the guarantee uses its rate.
    pub sampled: SampledReport,
    /// x* (null when it could not be computed, see `equilibrium_error`).
    pub equilibrium: Option<Equilibrium>,
    pub equilibrium_error: Option<String>,
    /// Time to accuracy ε under the theorem the verdict follows.
    pub guarantee: Guarantee,
    /// `holds` when every condition of the theorem the verdict follows holds, else `fails`.
    pub verdict: BoundsVerdict,
    /// Why the verdict fails (empty when it holds).
    pub verdict_reasons: Vec<String>,
    /// What to change: the nearest configuration `bounds` holds on (`null` when the verdict
    /// holds, when none was found or none was asked for: see `suggestion_reason`).
    pub suggestion: Option<super::suggest::Suggestion>,
    pub suggestion_reason: Option<String>,
    /// When the verdict holds: Γ(T) of the file's configuration from a short simulation (a
    /// failing verdict's suggestion carries its own), `null` otherwise.
    pub communication: Option<super::suggest::Communication>,
}

impl BoundsReport {
    /// 0 when the verdict holds, 1 when the audit found a failing condition.
    pub fn exit_code(&self) -> i32 {
        if self.verdict == BoundsVerdict::Holds {
            0
        } else {
            1
        }
    }
}

/// Runs the `bounds` audit.
pub fn bounds(problem: &Problem, options: &BoundsOptions) -> Result<BoundsReport, Error> {
    let lemma = Lemma1::of(problem, options.strategy)?;
    bounds_with(problem, options, &lemma)
}

/// Lemma 1 for both P strategies, as `bounds` reports them: it depends on the digraph alone, so
/// the re-audits of [`super::suggest`] (which change α, β, σ_i and the check period, never the
/// graph) reuse it instead of solving N Lyapunov equations and N diagonal programs again.
pub struct Lemma1 {
    strategies: Vec<StrategyOutcome>,
    /// The summary and the P_j blocks of `options.strategy`.
    selected: (LyapunovSummary, Vec<nalgebra::DMatrix<f64>>),
    strategy: PStrategy,
}

impl Lemma1 {
    pub fn of(problem: &Problem, strategy: PStrategy) -> Result<Self, Error> {
        let mut strategies = Vec::new();
        let mut selected = None;
        for (s, outcome) in lemma1_both_with_blocks(&problem.network) {
            match outcome {
                Ok((summary, blocks)) => {
                    if s == strategy {
                        selected = Some((summary.clone(), blocks));
                    }
                    strategies.push(StrategyOutcome::Solved(summary));
                }
                Err(e) if s == strategy => return Err(super::lemma1_failed(problem, e)),
                Err(e) => strategies.push(StrategyOutcome::Failed {
                    strategy: s,
                    error: e.to_string(),
                }),
            }
        }
        let selected =
            selected.ok_or_else(|| Error::Computation("no Lyapunov pair was computed".into()))?;
        Ok(Self {
            strategies,
            selected,
            strategy,
        })
    }
}

/// [`bounds`] with Lemma 1 already solved for `problem`'s digraph (and `options.strategy`).
pub fn bounds_with(
    problem: &Problem,
    options: &BoundsOptions,
    lemma: &Lemma1,
) -> Result<BoundsReport, Error> {
    if lemma.strategy != options.strategy {
        return Err(Error::Computation(
            "Lemma 1 was solved for another P strategy".into(),
        ));
    }
    let network = &problem.network;
    let graph = GraphReport {
        strongly_connected: network.is_strongly_connected(),
        in_degree: network.in_degree(),
        laplacian_norm: network.laplacian_norm(),
        edges: network.edge_count(),
        m_matrix: is_nonsingular_m_matrix(network),
    };
    let strategies = lemma.strategies.clone();
    let (lyapunov, p_blocks) = (&lemma.selected.0, &lemma.selected.1);
    let lyapunov = lyapunov.clone();
    let game = game_constants(&problem.game);
    let parameters = super::theorem_inputs(problem, &lyapunov, &game);
    let published = published(&parameters);
    let corrected = corrected(&parameters);
    let sampled = sampled_theorem(problem, &parameters);
    let mut verdict_reasons = failed_conditions(&corrected);
    if !sampled.holds {
        verdict_reasons.push(format!(
            "checks every {} ({}): {}",
            crate::report::fmt_num(sampled.check_period),
            sampled.check_period_source,
            sampled
                .reason
                .as_deref()
                .unwrap_or("the sampled theorem does not hold")
        ));
    }
    if !game.exact {
        verdict_reasons.push(
            "μ and l_i hold only on the action box, but Theorem 1 assumes them on all of ℝ^N \
             (estimates y_i leave the box)"
                .into(),
        );
    }
    let verdict = if verdict_reasons.is_empty() {
        BoundsVerdict::Holds
    } else {
        BoundsVerdict::Fails
    };
    let (equilibrium, equilibrium_error) = match equilibrium::solve(&problem.game) {
        Ok(e) => (Some(e), None),
        Err(e) => (None, Some(e.to_string())),
    };
    let mut sampled = sampled;
    attach_h_linearised(&mut sampled, problem, equilibrium.as_ref());
    let guarantee = guarantee(
        problem,
        &corrected,
        &sampled,
        verdict == BoundsVerdict::Holds,
        equilibrium.as_ref(),
        p_blocks,
        options.epsilon,
    );
    let mut report = BoundsReport {
        players: problem.players(),
        model: problem.game.cost.name(),
        graph,
        lyapunov,
        strategies,
        game,
        parameters,
        published,
        corrected,
        sampled,
        equilibrium,
        equilibrium_error,
        guarantee,
        verdict,
        verdict_reasons,
        suggestion: None,
        suggestion_reason: None,
        communication: None,
    };
    if options.suggest && report.verdict == BoundsVerdict::Holds {
        report.communication = super::suggest::short_simulation(problem, &report).ok();
    }
    if options.suggest {
        match super::suggest::suggest(problem, &report, options, lemma) {
            Ok(s) => report.suggestion = Some(s),
            Err(why) => report.suggestion_reason = Some(why),
        }
    } else {
        report.suggestion_reason = Some("not searched".into());
    }
    Ok(report)
}

/// The failing conditions of the corrected Theorem 1, one line each, with the σ_i conditions
/// in one line that lists the players.
fn failed_conditions(t: &TheoremReport) -> Vec<String> {
    let mut out = Vec::new();
    let mut sigma_players = Vec::new();
    for c in t.conditions.iter().filter(|c| !c.holds) {
        match c
            .name
            .strip_prefix("sigma_")
            .and_then(|rest| rest.split_once(' '))
        {
            Some((i, cond)) if i.parse::<usize>().is_ok() => {
                if sigma_players.is_empty() {
                    out.push(format!("sigma_i {cond}"));
                }
                sigma_players.push(i.to_string());
            }
            _ => out.push(format!("{} fails (corrected Theorem 1)", c.name)),
        }
    }
    if let Some(k) = out.iter().position(|l| l.starts_with("sigma_i ")) {
        // one condition per player; a long list is shortened (the JSON has every condition)
        let players = t
            .conditions
            .iter()
            .filter(|c| c.name.starts_with("sigma_"))
            .count();
        let who = match sigma_players.len() {
            1 => format!("player {}", sigma_players[0]),
            m if m == players && m > 10 => format!("all {m} players"),
            m if m > 10 => format!(
                "{m} of {players} players ({}, …)",
                sigma_players[..8].join(", ")
            ),
            _ => format!("players {}", sigma_players.join(", ")),
        };
        out[k] = format!("{} fails for {who} (corrected Theorem 1)", out[k]);
    }
    out
}

/// The sampled theorem for the law of `[simulation] trigger` (the paper's (ET_law) when there
/// is no `[simulation]` table, or for the static and dynamic laws, which no theorem covers: then
/// (ET_law) is what `bounds` audits) at the file's check period or, when it gives none, at the
/// documented default (never at one adapted to the result).
pub(crate) fn sampled_theorem(problem: &Problem, parameters: &TheoremInputs) -> SampledReport {
    let sim = problem.simulation.as_ref();
    let law = match sim.map(|s| s.trigger) {
        Some(TriggerKind::Periodic) => CheckedLaw::Periodic {
            period: Some(problem.algorithm.period),
        },
        Some(TriggerKind::Continuous) => CheckedLaw::Periodic { period: None },
        _ => CheckedLaw::EventTriggered,
    };
    let check = match sim {
        Some(s) if s.check_period_given => CheckPeriod::File(s.check_period),
        _ => CheckPeriod::Default(crate::config::DEFAULT_CHECK_PERIOD),
    };
    let inputs = SampledInputs {
        norm_h: problem.network.estimate_matrix_norm(),
        law,
    };
    sampled::sampled(parameters, &inputs, check)
}

/// Above this many players `h_linearised` is not computed: each ρ(Φ(h)) is a dense
/// eigenvalue problem of size N + N² (about 0.5 s for the whole search at N = 10, 30 s at
/// N = 20 on two cores).
pub const H_LINEARISED_MAX_PLAYERS: usize = 10;

/// The exact limit of the linearised periodic loop beside the sampled theorem's h_max.
pub(crate) fn attach_h_linearised(
    sampled: &mut SampledReport,
    problem: &Problem,
    equilibrium: Option<&Equilibrium>,
) {
    let reason = if problem.players() > H_LINEARISED_MAX_PLAYERS {
        format!(
            "not computed above {H_LINEARISED_MAX_PLAYERS} players (a dense eigenvalue problem \
             of size N + N² per period tried)"
        )
    } else if let Some(eq) = equilibrium {
        let limit = crate::sampled::h_linearised(
            &problem.game,
            &problem.network,
            problem.algorithm.alpha,
            problem.algorithm.beta,
            &eq.x,
        );
        sampled.h_linearised = limit.h_linearised;
        match limit.reason {
            Some(r) => r,
            None => {
                sampled.null_reasons.remove("h_linearised");
                return;
            }
        }
    } else {
        "x* could not be computed".into()
    };
    sampled.null_reasons.insert("h_linearised".into(), reason);
}

/// t_ε from k_v(h) and V_h(0), when the verdict holds and x*, x0 and y0 are known.
fn guarantee(
    problem: &Problem,
    theorem: &TheoremReport,
    sampled: &SampledReport,
    holds: bool,
    equilibrium: Option<&Equilibrium>,
    p_blocks: &[DMatrix<f64>],
    epsilon: f64,
) -> Guarantee {
    let fail = |v0: Option<f64>, reason: &str| Guarantee {
        epsilon,
        v0,
        time: None,
        reason: Some(reason.to_string()),
    };
    let Some(sim) = &problem.simulation else {
        return fail(
            None,
            "no [simulation] table: x(0) and y(0) are needed for V(0)",
        );
    };
    let Some(eq) = equilibrium else {
        return fail(None, "x* could not be computed");
    };
    let v1: f64 = sim.x0.iter().zip(&eq.x).map(|(a, b)| (a - b).powi(2)).sum();
    let v2 = quadratic_form_v2(p_blocks, &sim.y0, &sim.x0);
    let delta_sum = problem.algorithm.delta0 * problem.players() as f64;
    let v0 = sampled.zeta.map(|zeta| {
        sampled::sampled_lyapunov_value(theorem.phi1, theorem.phi2, zeta, v1, v2, delta_sum)
    });
    if !holds {
        return fail(v0, "the verdict fails: Theorem 1 guarantees nothing");
    }
    match (sampled.k_v, v0) {
        (Some(_), Some(v0)) if !v0.is_finite() => fail(
            None,
            "V(0) is not finite in double precision (x0 or y0 too large)",
        ),
        (Some(k_v), Some(v0)) => match time_to_accuracy(k_v, theorem.phi2, v0, epsilon) {
            Some(time) => Guarantee {
                epsilon,
                v0: Some(v0),
                time: Some(time),
                reason: None,
            },
            None => fail(Some(v0), "t_ε is not finite in double precision"),
        },
        _ => fail(v0, "k_v(h) or ζ_h is not defined"),
    }
}
