//! Text form of the `simulate` and `compare` reports (Table 1 layout).

use super::{fmt_num, fmt_opt};
use crate::audit::{CompareReport, SimReport};
use std::fmt::Write;

fn row(out: &mut String, label: &str, values: impl Iterator<Item = String>) {
    let _ = write!(out, "  {label:<22}");
    for v in values {
        let _ = write!(out, " {v:>12}");
    }
    out.push('\n');
}

fn table(out: &mut String, r: &SimReport) {
    row(
        out,
        "player",
        r.players.iter().map(|p| p.player.to_string()),
    );
    row(
        out,
        "broadcasts (mean)",
        r.players.iter().map(|p| format!("{:.1}", p.broadcasts)),
    );
    row(
        out,
        "broadcasts (sd)",
        r.players
            .iter()
            .map(|p| format!("{:.1}", p.spread.broadcasts)),
    );
    row(
        out,
        "max interval",
        r.players.iter().map(|p| fmt_opt(p.interval_max)),
    );
    row(
        out,
        "mean interval",
        r.players.iter().map(|p| fmt_opt(p.interval_mean)),
    );
    row(
        out,
        "min interval",
        r.players.iter().map(|p| fmt_opt(p.interval_min)),
    );
}

/// The verdict of one law in one line: its status, final error and Γ(T).
pub(super) fn verdict_word(r: &SimReport) -> String {
    let mut w = if r.exit_code() == 0 {
        "CONVERGED".to_string()
    } else {
        r.verdict.status.name().to_uppercase()
    };
    if let Some(t) = r.envelope.first_violation {
        w.push_str(&format!(", ENVELOPE VIOLATED at t = {}", fmt_num(t)));
    }
    w
}

/// Names the two error numbers: the final error (mean over runs) and the largest error over
/// the last quarter (worst run), beside the criterion.
fn verdict_detail(r: &SimReport) -> String {
    let v = &r.verdict;
    format!(
        "final error {} (mean over runs), last-quarter max {} (worst run); converged needs the worst run's error at T <= tolerance {} × initial error {} = {} while still decaying",
        fmt_opt(r.final_error),
        fmt_opt(v.tail_error),
        fmt_num(v.tolerance),
        fmt_num(v.initial_error),
        fmt_num(v.tolerance * v.initial_error)
    )
}

/// Says in plain words when ξ decided no broadcast (the stochastic law then is the
/// deterministic one, run by run).
fn xi_plain(r: &SimReport) -> Option<String> {
    let x = r.xi.as_ref()?;
    (x.decisive_checks == 0.0).then(|| {
        "ξ never decided a broadcast in any run: the stochastic law behaved exactly as the deterministic law, run by run".to_string()
    })
}

fn summary(out: &mut String, r: &SimReport, seen: &mut Vec<(String, String)>) {
    let _ = writeln!(
        out,
        "  communication rate Γ(T) {}   final error {}   fitted rate {}",
        fmt_opt(r.communication_rate),
        fmt_opt(r.final_error),
        fmt_opt(r.rate)
    );
    let _ = writeln!(
        out,
        "  verdict: {} ({})",
        r.verdict.status.name(),
        verdict_detail(r)
    );
    let v = &r.verdict;
    if let Some(o) = &v.oscillation {
        let _ = writeln!(
            out,
            "  did not converge: sustained oscillation from t ≈ {} with amplitude {} ({} peaks)",
            fmt_num(o.onset),
            fmt_num(o.amplitude),
            o.peaks
        );
    }
    if let Some(f) = &v.failure {
        let what = if f.cause == "bound" {
            format!(
                "is farther than {} from x* (10^12 × the problem's size)",
                fmt_num(f.threshold)
            )
        } else {
            "is not finite".to_string()
        };
        let _ = writeln!(
            out,
            "  diverged: run {} stopped at t = {}: {} of player {} {}",
            f.run,
            fmt_num(f.time),
            f.quantity,
            f.player,
            what
        );
    }
    for (key, reason) in &r.null_reasons {
        let _ = writeln!(out, "  {key}: none — {reason}");
    }
    let e = &r.envelope;
    match e.k_v {
        Some(k) => {
            let _ = writeln!(
                out,
                "  envelope ({}): k_v = {}  max V/(V(0)e^(-k_v t)) = {}  first violation {}  runs violating {}",
                e.source.name(),
                fmt_num(k),
                fmt_opt(e.max_ratio),
                e.first_violation.map_or("none".into(), fmt_num),
                e.runs_violating.map_or("—".into(), |n| n.to_string())
            );
        }
        None => {
            let _ = writeln!(
                out,
                "  envelope ({}): none — {}",
                e.source.name(),
                once(seen, r, e.reason.as_deref().unwrap_or(""))
            );
        }
    }
    let _ = writeln!(
        out,
        "    published Theorem 1's k_v, for comparison: {}",
        fmt_opt(e.published_k_v)
    );
    if let Some(reason) = e.reason.as_deref().filter(|_| e.k_v.is_some()) {
        let _ = writeln!(out, "    {reason}");
    }
    let z = &r.zeno;
    let _ = writeln!(
        out,
        "  shortest inter-event time {} (player {}, at t = {}); Theorem 2's h0: none (see JSON zeno.h0_reason); a-posteriori bound {}",
        fmt_opt(z.shortest_interval),
        z.player.map_or("—".into(), |p| p.to_string()),
        fmt_opt(z.at_time),
        fmt_opt(z.a_posteriori_bound)
    );
    if let Some(x) = &r.xi {
        let _ = writeln!(
            out,
            "  ξ decides only when {}: {} checks per run, last at t = {}; smallest c_i ρ_i/δ_i > 0 seen {} (window ({}, {}))",
            x.criterion,
            fmt_num(x.decisive_checks),
            fmt_opt(x.last_decisive_time),
            fmt_opt(x.smallest_scaled_rho),
            fmt_num(x.window[0]),
            fmt_num(x.window[1])
        );
    }
}

/// `text`, or where it was printed already for another law, a pointer to it.
fn once(seen: &mut Vec<(String, String)>, r: &SimReport, text: &str) -> String {
    match seen.iter().find(|(t, _)| t == text) {
        Some((_, law)) if law != r.law.name() => format!("as for {law} above"),
        _ => {
            seen.push((text.to_string(), r.law.name().to_string()));
            text.to_string()
        }
    }
}

/// The `simulate` report.
pub fn render_simulate(r: &SimReport) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "nse-check simulate: {} ({} law, {} run(s)): final error {}, Γ(T) = {}",
        verdict_word(r),
        r.law.name(),
        r.runs,
        fmt_opt(r.final_error),
        fmt_opt(r.communication_rate)
    );
    if let Some(x) = xi_plain(r) {
        let _ = writeln!(out, "  {x}");
    }
    let _ = writeln!(
        out,
        "\n{} law, {} run(s), horizon {}, check period {}, step {}",
        r.law.name(),
        r.runs,
        fmt_num(r.grid.horizon),
        fmt_num(r.grid.check_period),
        fmt_num(r.grid.step)
    );
    sampled_lines(&mut out, r, &mut Vec::new());
    table(&mut out, r);
    summary(&mut out, r, &mut Vec::new());
    out
}

/// The check period against the sampled theorem, and the warning when no theorem covers it.
fn sampled_lines(out: &mut String, r: &SimReport, seen: &mut Vec<(String, String)>) {
    let s = &r.sampled;
    if s.check_period_source != "file" || s.step_source != "file" {
        let _ = writeln!(
            out,
            "  the file gives no {}: check period {} ({}), step {} ({})",
            match (s.check_period_source == "file", s.step_source == "file") {
                (false, false) => "check_period and step",
                (false, true) => "check_period",
                _ => "step",
            },
            fmt_num(s.check_period),
            s.check_period_source.replace('_', " "),
            fmt_num(s.step),
            s.step_source.replace('_', " ")
        );
    }
    let _ = writeln!(
        out,
        "  checks every h = {}: h_max = {}, k_v(h) = {}",
        fmt_num(s.check_period),
        fmt_opt(s.h_max),
        fmt_opt(s.k_v)
    );
    if let Some(w) = &s.warning {
        let _ = writeln!(out, "  WARNING: {}", once(seen, r, w));
    }
}

/// The `compare` report: the configured law's verdict, Table 1 (law by law: Γ(T), final
/// error, verdict; then metric by law by player), then one block per law.
pub fn render_compare(c: &CompareReport) -> String {
    let mut out = String::new();
    match c.configured() {
        Some(r) => {
            let _ = writeln!(
                out,
                "nse-check compare: {} for the configured law {} (the exit code follows it; the other laws are reported below)",
                verdict_word(r),
                r.law.name()
            );
        }
        None => {
            let _ = writeln!(
                out,
                "nse-check compare: the configured law {} is not compared: the exit code is the worst of the laws'",
                c.configured_law.name()
            );
        }
    }
    if let Some(x) = c
        .laws
        .iter()
        .find(|r| r.law == crate::config::TriggerKind::Stochastic)
        .and_then(xi_plain)
    {
        let _ = writeln!(out, "  {x}");
    }
    if let Some(first) = c.laws.first() {
        let _ = writeln!(out, "\nTable 1: means over runs");
        let _ = writeln!(
            out,
            "  {:<22} {:>12} {:>12}  verdict",
            "law", "Γ(T)", "final error"
        );
        for r in &c.laws {
            let _ = writeln!(
                out,
                "  {:<22} {:>12} {:>12}  {}{}",
                r.law.name(),
                fmt_opt(r.communication_rate),
                fmt_opt(r.final_error),
                verdict_word(r).to_lowercase(),
                if r.law == c.configured_law {
                    "  (configured)"
                } else {
                    ""
                }
            );
        }
        row(
            &mut out,
            "player",
            first.players.iter().map(|p| p.player.to_string()),
        );
        type Metric = fn(&crate::sim::metrics::PlayerStats) -> String;
        let metrics: [(&str, Metric); 4] = [
            ("trigger count", |p| format!("{:.1}", p.broadcasts)),
            ("max interval", |p| fmt_opt(p.interval_max)),
            ("mean interval", |p| fmt_opt(p.interval_mean)),
            ("min interval", |p| fmt_opt(p.interval_min)),
        ];
        for (name, f) in metrics {
            let _ = writeln!(out, "  {name}");
            for r in &c.laws {
                row(
                    &mut out,
                    &format!("  {}", r.law.name()),
                    r.players.iter().map(f),
                );
            }
        }
    }
    let mut seen = Vec::new();
    for r in &c.laws {
        let _ = writeln!(out, "\n{} ({} run(s))", r.law.name(), r.runs);
        sampled_lines(&mut out, r, &mut seen);
        table(&mut out, r);
        summary(&mut out, r, &mut seen);
    }
    let _ = writeln!(out);
    match c.xi_randomness_ends {
        Some(t) => {
            let _ = writeln!(
                out,
                "ξ changed no decision of the stochastic law after t = {} (it can only when \
                 (δ_i/c_i) ln κ < ρ_i < (δ_i/c_i) ln(κ/a)); later savings come from the rule, not from ξ",
                fmt_num(t)
            );
        }
        None => {
            let _ = writeln!(
                out,
                "ξ changed no decision of the stochastic law in any run"
            );
        }
    }
    out
}
