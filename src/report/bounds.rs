//! Text form of the `bounds` report.

use super::{fmt_num, fmt_opt};
use crate::audit::bounds::{BoundsReport, BoundsVerdict, StrategyOutcome};
use crate::config::fmt_exact;
use crate::game::ConstantsScope;
use crate::theorem::sampled::{CheckedLaw, SampledReport};
use crate::theorem::TheoremReport;
use std::fmt::Write;

fn theorem_section(out: &mut String, t: &TheoremReport, title: &str) {
    let _ = writeln!(out, "\n{title}");
    let _ = writeln!(
        out,
        "  C1 = {}  C2 = {}  C3 = {}  C4 = {}  C5 = {}",
        fmt_num(t.c1),
        fmt_num(t.c2),
        fmt_num(t.c3),
        fmt_num(t.c4),
        fmt_num(t.c5)
    );
    let _ = writeln!(out, "  beta_min  (beta_b)          {}", fmt_opt(t.beta_min));
    let _ = writeln!(
        out,
        "  alpha_max (alpha_b) at beta {}",
        fmt_opt(t.alpha_max)
    );
    if t.beta_min.is_some() {
        let _ = writeln!(
            out,
            "  alpha sup over beta         {}",
            fmt_opt(t.alpha_sup)
        );
    }
    let _ = writeln!(
        out,
        "  sigma_max                   {}",
        fmt_opt(t.sigma_max)
    );
    let _ = writeln!(
        out,
        "  omega1 = {}  omega2 = {}  phi1 = {}  phi2 = {}",
        fmt_num(t.omega1),
        fmt_num(t.omega2),
        fmt_num(t.phi1),
        fmt_num(t.phi2)
    );
    let _ = writeln!(
        out,
        "  Theta* = {}  k_v = {}  zeta = {}",
        fmt_opt(t.theta),
        fmt_opt(t.k_v),
        fmt_opt(t.zeta)
    );
    let _ = writeln!(
        out,
        "  {:<24} {:>14} {:>14} {:>14}  verdict",
        "condition", "value", "bound", "margin"
    );
    for c in &t.conditions {
        let _ = writeln!(
            out,
            "  {:<24} {:>14} {:>14} {:>14}  {}",
            c.name,
            fmt_num(c.value),
            fmt_opt(c.bound),
            fmt_opt(c.margin),
            if c.holds { "holds" } else { "FAILS" }
        );
    }
    for note in &t.notes {
        let _ = writeln!(out, "  differs: {note}");
    }
    for (key, why) in &t.null_reasons {
        let _ = writeln!(out, "  note: {key} is not defined: {why}");
    }
    let _ = writeln!(
        out,
        "  => {}",
        if t.admissible {
            "admissible: every condition holds"
        } else {
            "not admissible"
        }
    );
}

fn sampled_section(out: &mut String, s: &SampledReport) {
    let law = match s.law {
        CheckedLaw::EventTriggered => "(ET_law) decided at every check".to_string(),
        CheckedLaw::Periodic { period: None } => "every player broadcasts at every check".into(),
        CheckedLaw::Periodic { period: Some(p) } => format!(
            "periodic, every {} (= every {} with these checks)",
            fmt_num(p),
            fmt_num(s.interval)
        ),
    };
    let _ = writeln!(
        out,
        "\nTheorem 1 for checks every h (proofs/sampled.md; the verdict needs it)"
    );
    let _ = writeln!(
        out,
        "  check period h = {} ({})   law: {law}",
        fmt_num(s.check_period),
        s.check_period_source.replace('_', " ")
    );
    let _ = writeln!(
        out,
        "  h_max = {}   k_v(h) = {}   zeta_h = {}   h_linearised = {}",
        fmt_opt(s.h_max),
        fmt_opt(s.k_v),
        fmt_opt(s.zeta),
        fmt_opt(s.h_linearised)
    );
    if let Some(c) = &s.certificate {
        let _ = writeln!(
            out,
            "  certificate: a = {}  theta = {}  max eigenvalue of M(0), M(h) = {}",
            fmt_num(c.a),
            fmt_num(c.theta),
            fmt_num(c.lambda_max)
        );
    }
    for (key, why) in &s.null_reasons {
        let _ = writeln!(out, "  note: {key} is not defined: {why}");
    }
    let _ = writeln!(
        out,
        "  => {}",
        if s.holds {
            "holds at this check period".to_string()
        } else {
            format!("FAILS: {}", s.reason.as_deref().unwrap_or(""))
        }
    );
}

/// The readable report of `nse-check bounds`.
pub fn render_bounds(r: &BoundsReport) -> String {
    let mut out = String::new();
    verdict_line(&mut out, r);
    what_to_change(&mut out, r);
    let _ = writeln!(
        out,
        "\nEvidence: N = {} players, model {}",
        r.players, r.model
    );
    let _ = writeln!(out, "\nGraph");
    let _ = writeln!(
        out,
        "  strongly connected: {}   edges: {}   Laplacian ||L|| = {}   H = L(x)I + B0 non-singular M-matrix: {}",
        r.graph.strongly_connected,
        r.graph.edges,
        fmt_num(r.graph.laplacian_norm),
        r.graph.m_matrix
    );
    let degrees: Vec<String> = r.graph.in_degree.iter().map(|d| fmt_num(*d)).collect();
    let _ = writeln!(out, "  in-degrees: [{}]", degrees.join(", "));
    let _ = writeln!(out, "\nLemma 1 (H^T P + P H = Q), per strategy");
    let _ = writeln!(
        out,
        "  {:<9} {:>13} {:>13} {:>13} {:>13} {:>13} {:>11}",
        "strategy", "lambda_min(Q)", "lambda_min(P)", "lambda_M(P)", "||P||", "||PH||", "residual"
    );
    for s in &r.strategies {
        match s {
            StrategyOutcome::Solved(l) => {
                let mark = if l.strategy == r.lyapunov.strategy {
                    "*"
                } else {
                    " "
                };
                let _ = writeln!(
                    out,
                    " {mark}{:<9} {:>13} {:>13} {:>13} {:>13} {:>13} {:>11}",
                    l.strategy.name(),
                    fmt_num(l.lambda_min_q),
                    fmt_num(l.lambda_min_p),
                    fmt_num(l.lambda_max_p),
                    fmt_num(l.norm_p),
                    fmt_num(l.norm_ph),
                    fmt_num(l.relative_residual)
                );
            }
            StrategyOutcome::Failed { strategy, error } => {
                let _ = writeln!(out, "  {:<9} failed: {error}", strategy.name());
            }
        }
    }
    let _ = writeln!(
        out,
        "  (* feeds the theorem; Gershgorin bound of lambda_min(Q): {})",
        fmt_num(r.lyapunov.gershgorin_lower_bound_q)
    );
    let _ = writeln!(out, "\nGame (Assumptions 1 and 2)");
    let scope = match &r.game.scope {
        ConstantsScope::Global => "exact, on all of R^N".to_string(),
        ConstantsScope::ActionBox { .. } => {
            "certified bounds on the action box only: Theorem 1's global assumptions are not met"
                .to_string()
        }
    };
    let _ = writeln!(out, "  mu = {}   ({scope})", fmt_num(r.game.mu));
    if !r.game.assumption_2_holds {
        let _ = writeln!(out, "  Assumption 2 fails: mu <= 0");
    }
    let l: Vec<String> = r.game.lipschitz.iter().map(|v| fmt_num(*v)).collect();
    let _ = writeln!(out, "  Lipschitz l_i = [{}]", l.join(", "));
    let _ = writeln!(
        out,
        "\nParameters: alpha = {}  beta = {}  eta = {}  kappa = {}  a = {}",
        fmt_num(r.parameters.alpha),
        fmt_num(r.parameters.beta),
        fmt_num(r.parameters.eta),
        fmt_num(r.parameters.kappa),
        fmt_num(r.parameters.a)
    );
    theorem_section(
        &mut out,
        &r.published,
        "Theorem 1 as published (its proof drops a factor beta: proofs/ERRATA.md)",
    );
    theorem_section(
        &mut out,
        &r.corrected,
        "Theorem 1 corrected (sound for continuous monitoring)",
    );
    sampled_section(&mut out, &r.sampled);
    let _ = writeln!(out, "\nNash equilibrium");
    match (&r.equilibrium, &r.equilibrium_error) {
        (Some(e), _) => {
            let xs: Vec<String> = e.x.iter().map(|v| fmt_num(*v)).collect();
            let _ = writeln!(
                out,
                "  x* = [{}]   residual {}   error bound {}   {}",
                xs.join(", "),
                fmt_num(e.residual),
                fmt_opt(e.error_bound),
                if e.certified {
                    "certified"
                } else {
                    "UNCERTIFIED"
                }
            );
        }
        (None, Some(err)) => {
            let _ = writeln!(out, "  not computed: {err}");
        }
        (None, None) => {}
    }
    let g = &r.guarantee;
    match g.time {
        Some(t) => {
            let _ = writeln!(
                out,
                "  guaranteed ||x(t) - x*|| <= {} for t >= {} (V(0) = {})",
                fmt_num(g.epsilon),
                fmt_num(t),
                fmt_opt(g.v0)
            );
        }
        None => {
            let _ = writeln!(
                out,
                "  time to ||x(t) - x*|| <= {}: none ({})",
                fmt_num(g.epsilon),
                g.reason.as_deref().unwrap_or("not computed")
            );
        }
    }
    out
}

/// The verdict in one line, then why it fails.
fn verdict_line(out: &mut String, r: &BoundsReport) {
    match r.verdict {
        BoundsVerdict::Holds => {
            let g = &r.guarantee;
            let when = match g.time {
                Some(t) => format!(
                    "||x(t) - x*|| <= {} for t >= {}",
                    fmt_num(g.epsilon),
                    fmt_num(t)
                ),
                None => "every condition holds".into(),
            };
            let _ = writeln!(
                out,
                "nse-check bounds: HOLDS: {when} (Theorem 1 corrected, checks every {}, rate k_v(h) = {})",
                fmt_num(r.sampled.check_period),
                fmt_opt(r.sampled.k_v)
            );
            if let Some(c) = &r.communication {
                communication_line(out, c, "the file's configuration");
            }
        }
        BoundsVerdict::Fails => {
            let _ = writeln!(
                out,
                "nse-check bounds: FAILS: {} of Theorem 1's conditions fail{}",
                r.verdict_reasons.len(),
                if r.suggestion.is_some() {
                    "; what to change follows"
                } else {
                    ""
                }
            );
            for why in &r.verdict_reasons {
                let _ = writeln!(out, "  - {why}");
            }
        }
    }
}

/// The nearest configuration that holds, as TOML and `--set` arguments, with its Γ(T).
fn what_to_change(out: &mut String, r: &BoundsReport) {
    let Some(s) = &r.suggestion else {
        if r.verdict == BoundsVerdict::Fails {
            let _ = writeln!(
                out,
                "\nWhat to change: no configuration found ({})",
                r.suggestion_reason.as_deref().unwrap_or("not searched")
            );
        }
        return;
    };
    let _ = writeln!(
        out,
        "\nWhat to change (bounds HOLDS on this; met in this order, each bound at the values above it):"
    );
    for (k, c) in s.changes.iter().enumerate() {
        let _ = writeln!(
            out,
            "  {}. {:<28} bound {:<12} {} -> {}",
            k + 1,
            c.condition,
            fmt_num(c.bound),
            c.was,
            fmt_exact(c.value),
        );
    }
    let _ = writeln!(out, "\nReplace these keys of the game file:\n");
    for line in s.toml.lines() {
        let _ = writeln!(out, "{line}");
    }
    let sets: Vec<String> = s.set.iter().map(|a| format!("--set {a}")).collect();
    let _ = writeln!(out, "\nor run with: {}", sets.join(" "));
    match &s.communication {
        Some(c) => {
            out.push('\n');
            communication_line(out, c, "the suggestion");
        }
        None => {
            let _ = writeln!(
                out,
                "\nCommunication of the suggestion: not simulated ({})",
                s.communication_reason.as_deref().unwrap_or("")
            );
        }
    }
}

/// Γ(T) of a short simulation of `what`, with the warning when it is high.
fn communication_line(out: &mut String, c: &crate::audit::suggest::Communication, what: &str) {
    let _ = writeln!(
        out,
        "Communication of {what}: Gamma(T) = {} (short simulation: {} runs of the {} law, seed {}, horizon {}){}",
        fmt_opt(c.rate),
        c.runs,
        c.law.name(),
        c.seed,
        fmt_num(c.horizon),
        if c.high {
            "\n  warning: players broadcast at most checks; event triggering saves little"
        } else {
            ""
        }
    );
}
