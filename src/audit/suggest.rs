//! What to change when `bounds` fails: the nearest configuration the corrected Theorem 1 and
//! its sampled form (`proofs/sampled.md`) certify, in the order its conditions must be met —
//! σ_i < σ_max first (β_min does not exist until σ is admissible, since ω2 = β(λ − c4) − 2αC2C3
//! of (V2_11) needs λ > c4 = 4‖L‖‖PH‖√(Nσ)), then β > β_min at that σ, then α < α_max at that σ
//! and β, then the check period h ≤ h_max at all three. Every suggestion is audited again by
//! [`super::bounds::bounds`] before it is offered; one that does not hold is never printed.
//!
//! The communication cost of the suggestion, Γ(T) (broadcasts over N × checks), comes from a
//! short simulation of the suggested configuration by the audit layer's simulator.

use super::bounds::{bounds_with, BoundsOptions, BoundsReport, BoundsVerdict, Lemma1};
use crate::config::{fmt_exact, fmt_num, Problem, SigmaSpec};
use serde::Serialize;

/// Above this Γ(T) the suggestion says that event triggering saves little.
pub const HIGH_COMMUNICATION: f64 = 0.5;
/// Monte Carlo runs of the short simulation (at most the file's `runs`).
pub const SHORT_RUNS: usize = 2;
/// At most this many checks in the short simulation.
pub const SHORT_CHECKS: f64 = 20_000.0;

/// One value to change, in the order the conditions must be met.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Change {
    /// The key path in the game file (as for `--set`).
    pub key: String,
    /// The suggested value.
    pub value: f64,
    /// The file's value, as the file wrote it.
    pub was: String,
    /// The condition it meets, e.g. `sigma_i < sigma_max`.
    pub condition: String,
    /// The bound of that condition at the values suggested before it.
    pub bound: f64,
}

/// Γ(T) of the suggested configuration, from a short simulation.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Communication {
    pub law: crate::config::TriggerKind,
    pub runs: usize,
    pub seed: u64,
    pub horizon: f64,
    /// Γ(T): broadcasts after t = 0 over N × checks, mean over the runs (`null` when every run
    /// diverged).
    pub rate: Option<f64>,
    /// Γ(T) > [`HIGH_COMMUNICATION`]: players broadcast at most checks.
    pub high: bool,
}

/// The nearest configuration `bounds` holds on.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Suggestion {
    /// The changes, in the order their conditions must be met.
    pub changes: Vec<Change>,
    /// The changes as TOML (one table per section), to replace the keys of the file.
    pub toml: String,
    /// The same changes as `--set KEY=VALUE` arguments.
    pub set: Vec<String>,
    /// Γ(T) of the suggested configuration (`null` when it could not be simulated, see
    /// `communication_reason`).
    pub communication: Option<Communication>,
    pub communication_reason: Option<String>,
}

/// `x` rounded down (`up` false) or up to two significant digits, as the nearest double of
/// that decimal (so that it prints short).
fn two_digits(x: f64, up: bool) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return x;
    }
    let e = x.log10().floor() as i32 - 1;
    let m = x / 10f64.powi(e);
    let m = if up { m.ceil() } else { m.floor().max(1.0) };
    format!("{m}e{e}").parse().unwrap_or(x)
}

/// The smallest k = 2^a 5^b ≥ `need` (h/k is then a short decimal when h is one), up to 10^9.
fn short_count(need: f64) -> Option<f64> {
    let mut k = f64::INFINITY;
    for a in 0..30 {
        for b in 0..13 {
            let c = 2f64.powi(a) * 5f64.powi(b);
            if c >= need && c < k {
                k = c;
            }
        }
    }
    (k <= 1e9).then_some(k)
}

/// `x` with 12 significant digits (h/k computed in binary is not the short decimal it is).
fn twelve_digits(x: f64) -> f64 {
    format!("{x:.11e}").parse().unwrap_or(x)
}

/// The file's σ as written.
fn sigma_was(spec: &SigmaSpec) -> String {
    match spec {
        SigmaSpec::Scalar(s) => fmt_exact(*s),
        SigmaSpec::List(v) => {
            let v: Vec<String> = v.iter().map(|s| fmt_exact(*s)).collect();
            format!("[{}]", v.join(", "))
        }
        SigmaSpec::OverInDegree { numerator } => format!("\"{}/d_in\"", fmt_exact(*numerator)),
    }
}

/// A candidate of [`search`]: σ (`None`: the file's), β, α, their bounds and the sampled
/// theorem's h_max there.
struct Candidate {
    sigma: Option<f64>,
    beta: f64,
    beta_min: f64,
    alpha: f64,
    alpha_max: f64,
    h_max: f64,
}

/// σ, β and α in the order they must be met, each kept when the file's value meets its
/// condition: σ among σ_max/2, σ_max/4, σ_max/8, then β among 1.25, 1.5, 2 and 3 times β_min
/// at that σ, then α among 1/4, 1/2 and 3/4 of α_max at that σ and β; of these, the one with
/// the largest h_max of the sampled theorem (the cheapest checks).
fn search(
    problem: &Problem,
    report: &BoundsReport,
    sigma_max: f64,
    sigma_now: f64,
) -> Option<Candidate> {
    use crate::theorem::corrected::corrected;
    let alg = &problem.algorithm;
    let sigmas: Vec<Option<f64>> = if sigma_now < sigma_max {
        vec![None]
    } else {
        [2.0, 4.0, 8.0]
            .iter()
            .map(|d| Some(two_digits(sigma_max / d, false)))
            .collect()
    };
    let mut best: Option<Candidate> = None;
    for sigma in sigmas {
        let mut inputs = report.parameters.clone();
        if let Some(s) = sigma {
            inputs.sigma = vec![s; problem.players()];
        }
        // β_min at the suggested σ, not at the file's
        let Some(beta_min) = corrected(&inputs).beta_min else {
            continue;
        };
        let betas: Vec<f64> = if alg.beta > beta_min {
            vec![alg.beta]
        } else {
            [1.25, 1.5, 2.0, 3.0]
                .iter()
                .map(|m| two_digits(m * beta_min, true))
                .collect()
        };
        for beta in betas {
            inputs.beta = beta;
            // α_max at the suggested σ and β
            let Some(alpha_max) = corrected(&inputs).alpha_max else {
                continue;
            };
            let alphas: Vec<f64> = if alg.alpha < alpha_max {
                vec![alg.alpha]
            } else {
                [0.25, 0.5, 0.75]
                    .iter()
                    .map(|m| two_digits(m * alpha_max, false))
                    .collect()
            };
            for alpha in alphas {
                inputs.alpha = alpha;
                let h_max = super::bounds::sampled_theorem(problem, &inputs)
                    .h_max
                    .unwrap_or(0.0);
                if best.as_ref().is_none_or(|b| h_max > b.h_max) {
                    best = Some(Candidate {
                        sigma,
                        beta,
                        beta_min,
                        alpha,
                        alpha_max,
                        h_max,
                    });
                }
            }
        }
    }
    best
}

/// `problem` with σ, β, α and the check period (and step, when the check period needs a
/// shorter one) replaced.
fn with_values(problem: &Problem, sigma: Option<f64>, beta: f64, alpha: f64) -> Problem {
    let mut p = problem.clone();
    if let Some(s) = sigma {
        p.algorithm.sigma = vec![s; p.players()];
        p.algorithm.sigma_spec = SigmaSpec::Scalar(s);
    }
    p.algorithm.beta = beta;
    p.algorithm.alpha = alpha;
    p
}

/// A check period h' = h/k ≤ h_max (k the smallest whole number that gets there, so that the
/// horizon stays a whole number of checks) and the step it needs (`None`: the file's divides it).
fn check_period_for(h: f64, step: f64, h_max: f64) -> Option<(f64, Option<f64>)> {
    if !(h_max.is_finite() && h_max > 0.0) {
        return None;
    }
    let k = short_count(h / h_max * (1.0 + 1e-9))?;
    let hp = twelve_digits(h / k);
    let steps = hp / step;
    let step = if steps < 1.0 {
        Some(hp)
    } else if (steps - steps.round()).abs() <= 1e-9 * steps {
        None
    } else {
        Some(twelve_digits(hp / short_count(steps)?))
    };
    Some((hp, step))
}

/// The suggestion for a failing `report` of `problem`, or why there is none.
pub fn suggest(
    problem: &Problem,
    report: &BoundsReport,
    options: &BoundsOptions,
    lemma: &Lemma1,
) -> Result<Suggestion, String> {
    if report.verdict == BoundsVerdict::Holds {
        return Err("the verdict holds: nothing to change".into());
    }
    if !report.game.exact {
        return Err(
            "μ and l_i hold only on the action box: no α, β or σ makes Theorem 1 apply".into(),
        );
    }
    if !report.game.assumption_2_holds {
        return Err("Assumption 2 fails (μ ≤ 0): no α, β or σ makes Theorem 1 apply".into());
    }
    let t = &report.corrected;
    let Some(sigma_max) = t.sigma_max else {
        return Err(t
            .null_reasons
            .get("sigma_max")
            .cloned()
            .unwrap_or_else(|| "σ_max does not exist".into()));
    };
    let alg = &problem.algorithm;
    let sigma_now = alg.sigma.iter().copied().fold(0.0, f64::max);
    let best = search(problem, report, sigma_max, sigma_now).ok_or_else(|| {
        format!(
            "no σ ≤ σ_max/2, β and α of the corrected Theorem 1 found (σ_max = {})",
            fmt_num(sigma_max)
        )
    })?;
    let mut changes = Vec::new();
    if let Some(s) = best.sigma {
        changes.push(Change {
            key: "algorithm.sigma".into(),
            value: s,
            was: sigma_was(&alg.sigma_spec),
            condition: "sigma_i < sigma_max".into(),
            bound: sigma_max,
        });
    }
    if best.beta != alg.beta {
        changes.push(Change {
            key: "algorithm.beta".into(),
            value: best.beta,
            was: fmt_exact(alg.beta),
            condition: "beta > beta_min".into(),
            bound: best.beta_min,
        });
    }
    let (sigma, beta, mut alpha) = (best.sigma, best.beta, best.alpha);
    let alpha_change = if alpha == alg.alpha {
        None
    } else {
        changes.push(Change {
            key: "algorithm.alpha".into(),
            value: alpha,
            was: fmt_exact(alg.alpha),
            condition: "alpha < alpha_max".into(),
            bound: best.alpha_max,
        });
        Some(changes.len() - 1)
    };
    let inner = BoundsOptions {
        suggest: false,
        ..options.clone()
    };
    // the check period once h_max exists at these values; α halved while the sampled theorem
    // still fails (its h_max grows as α shrinks)
    let mut candidate = with_values(problem, sigma, beta, alpha);
    for _ in 0..8 {
        let r = bounds_with(&candidate, &inner, lemma).map_err(|e| e.to_string())?;
        if r.verdict == BoundsVerdict::Holds {
            return Ok(finish(&candidate, &r, changes));
        }
        let s = &r.sampled;
        match (s.h_max, candidate.simulation.as_mut()) {
            (Some(h_max), Some(sim)) if s.check_period > h_max => {
                let (h, step) = check_period_for(sim.check_period, sim.step, h_max)
                    .ok_or_else(|| format!("no check period ≤ h_max = {}", fmt_exact(h_max)))?;
                changes
                    .retain(|c| c.key != "simulation.check_period" && c.key != "simulation.step");
                changes.push(Change {
                    key: "simulation.check_period".into(),
                    value: h,
                    was: if problem
                        .simulation
                        .as_ref()
                        .is_some_and(|s| s.check_period_given)
                    {
                        fmt_exact(problem.simulation.as_ref().map_or(h, |s| s.check_period))
                    } else {
                        "(default)".into()
                    },
                    condition: "check_period <= h_max".into(),
                    bound: h_max,
                });
                if let Some(st) = step {
                    changes.push(Change {
                        key: "simulation.step".into(),
                        value: st,
                        was: fmt_exact(sim.step),
                        condition: "step divides check_period".into(),
                        bound: h,
                    });
                    sim.step = st;
                }
                sim.check_period = h;
                sim.check_period_given = true;
            }
            (Some(h_max), None) if s.check_period > h_max => {
                // the check period lives in [simulation], which needs x0: no `--set` adds it
                let default_step = crate::config::DEFAULT_STEP;
                let (h, step) = check_period_for(s.check_period, default_step, h_max)
                    .unwrap_or((h_max, Some(h_max)));
                return Err(format!(
                    "the file has no [simulation] table, so checks every {} (the default) are \
                     assumed, above h_max = {}; add a [simulation] table with x0, \
                     check_period = {} and step = {}",
                    fmt_num(s.check_period),
                    fmt_num(h_max),
                    fmt_exact(h),
                    fmt_exact(step.unwrap_or(default_step))
                ));
            }
            _ => {
                alpha = two_digits(alpha / 2.0, false);
                candidate.algorithm.alpha = alpha;
                match alpha_change {
                    Some(k) => changes[k].value = alpha,
                    None => {
                        return Err(format!(
                            "at the suggested σ and β the verdict still fails: {}",
                            r.verdict_reasons.join("; ")
                        ))
                    }
                }
            }
        }
    }
    Err("no configuration within a few halvings of α holds".into())
}

/// The suggestion's TOML, `--set` arguments and short simulation (`report`: `bounds` on
/// `candidate`).
fn finish(candidate: &Problem, report: &BoundsReport, changes: Vec<Change>) -> Suggestion {
    let mut toml = String::new();
    for section in ["algorithm", "simulation"] {
        let keys: Vec<&Change> = changes
            .iter()
            .filter(|c| c.key.starts_with(&format!("{section}.")))
            .collect();
        if keys.is_empty() {
            continue;
        }
        toml.push_str(&format!("[{section}]\n"));
        for c in keys {
            let name = &c.key[section.len() + 1..];
            toml.push_str(&format!("{name} = {}\n", fmt_exact(c.value)));
        }
    }
    let set = changes
        .iter()
        .map(|c| format!("{}={}", c.key, fmt_exact(c.value)))
        .collect();
    let (communication, communication_reason) = match short_simulation(candidate, report) {
        Ok(c) => (Some(c), None),
        Err(e) => (None, Some(e)),
    };
    Suggestion {
        changes,
        toml,
        set,
        communication,
        communication_reason,
    }
}

/// Γ(T) of `problem` from [`SHORT_RUNS`] runs of its law at its seed, over its horizon or the
/// first [`SHORT_CHECKS`] checks when that is shorter; `report` is `bounds` on `problem`, whose
/// x* and Theorem 1 the simulation reuses ([`super::simulate::prerequisites_from`]).
pub(crate) fn short_simulation(
    problem: &Problem,
    report: &BoundsReport,
) -> Result<Communication, String> {
    let mut problem = problem.clone();
    let sim = problem
        .simulation
        .as_mut()
        .ok_or("no [simulation] table: x(0) is needed to simulate")?;
    let checks = (sim.horizon / sim.check_period).round();
    if checks > SHORT_CHECKS {
        sim.horizon = SHORT_CHECKS * sim.check_period;
    }
    let sim = sim.clone();
    let problem = &problem;
    let runs = sim.runs.min(SHORT_RUNS);
    // the communication rate is all it reads: no V, no envelope
    let options = crate::sim::SimOptions {
        runs: Some(runs),
        lyapunov: false,
        ..Default::default()
    };
    let (x_star, theorems) =
        super::simulate::prerequisites_from(problem, report).map_err(|e| e.to_string())?;
    let (r, _) = super::simulate::simulate(problem, None, &x_star, &theorems, &options)
        .map_err(|e| e.to_string())?;
    Ok(Communication {
        law: r.law,
        runs: r.runs,
        seed: sim.seed,
        horizon: r.grid.horizon,
        rate: r.communication_rate,
        high: r.communication_rate.is_some_and(|g| g > HIGH_COMMUNICATION),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_digits_rounds_to_short_decimals() {
        assert_eq!(two_digits(0.003888, false), 0.0038);
        assert_eq!(two_digits(185.44, true), 190.0);
        assert_eq!(two_digits(0.0101, false), 0.01);
    }

    #[test]
    fn check_period_divides_the_file_s() {
        let (h, step) = check_period_for(0.025, 0.0025, 0.011).unwrap();
        assert_eq!((h, step), (0.00625, Some(0.0015625)));
        let (h, step) = check_period_for(0.025, 0.0025, 0.013).unwrap();
        assert_eq!((h, step), (0.0125, None));
    }
}
