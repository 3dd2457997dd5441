//! The text of `robust` (a table of the cases, the critical links, the answer first) and of
//! `tune` (the chosen point and its TOML, the Pareto table).

use super::fmt_num;
use crate::audit::explore::robust::{RobustCase, RobustReport};
use crate::audit::explore::tune::{Certificate, TuneReport};
use crate::audit::explore::Assessment;
use std::fmt::Write;

fn opt(x: Option<f64>) -> String {
    x.map(fmt_num).unwrap_or_else(|| "—".into())
}

fn links(l: &[[usize; 2]]) -> String {
    if l.is_empty() {
        "—".into()
    } else {
        l.iter()
            .map(|[f, t]| format!("{f}→{t}"))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

fn verdict(a: &Assessment) -> &'static str {
    match a.verdict {
        Some(v) => v.name(),
        None => "—",
    }
}

/// One line of the table of cases.
fn row(cols: [&str; 8]) -> String {
    format!(
        "{:<18} {:>9} {:>8} {:>12} {:>10} {:>9} {:>11}  {}\n",
        cols[0], cols[1], cols[2], cols[3], cols[4], cols[5], cols[6], cols[7]
    )
}

/// The text report of `nse-check robust`.
pub fn render_robust(r: &RobustReport) -> String {
    let mut out = String::new();
    let holding = r.cases.iter().filter(|c| c.assessment.holds()).count();
    let _ = writeln!(
        out,
        "nse-check robust: {} — {} of {} digraphs keep the guarantee{}",
        if r.robust { "ROBUST" } else { "NOT ROBUST" },
        holding,
        r.cases.len(),
        if r.file.holds() {
            String::new()
        } else {
            " (the file's own digraph has none: fix the file first, see nse-check bounds)".into()
        }
    );
    if !r.critical_links.is_empty() {
        let _ = writeln!(
            out,
            "  critical links (losing one alone breaks the guarantee): {}",
            links(&r.critical_links)
        );
    }
    let _ = writeln!(
        out,
        "  the file: verdict {}, certified rate {}, h_max {}, Γ {}",
        verdict(&r.file),
        opt(r.file.certified_rate),
        opt(r.file.h_max),
        opt(r.file.communication_rate)
    );
    out.push('\n');
    out.push_str(&row([
        "removed",
        "connected",
        "verdict",
        "rate k_v(h)",
        "h_max",
        "Γ",
        "final error",
        "simulation",
    ]));
    for c in &r.cases {
        let RobustCase {
            removed,
            edges,
            strongly_connected,
            assessment: a,
        } = c;
        let what = match edges {
            Some(e) => format!("{} links", e.len()),
            None => links(removed),
        };
        out.push_str(&row([
            &what,
            if *strongly_connected { "yes" } else { "no" },
            verdict(a),
            &opt(a.certified_rate),
            &opt(a.h_max),
            &opt(a.communication_rate),
            &opt(a.final_error),
            a.simulation.map(|s| s.name()).unwrap_or("—"),
        ]));
    }
    let reasons: Vec<&RobustCase> = r
        .cases
        .iter()
        .filter(|c| !c.assessment.holds() && c.assessment.reason.is_some())
        .collect();
    if !reasons.is_empty() {
        let _ = writeln!(out, "\nwhy a case fails (first reason):");
        for c in reasons {
            let _ = writeln!(
                out,
                "  {}: {}",
                links(&c.removed),
                c.assessment.reason.as_deref().unwrap_or_default()
            );
        }
    }
    if let Some(f) = r.certified_fraction {
        let _ = writeln!(out, "\ncertified fraction {}", fmt_num(f));
    }
    out
}

/// The text report of `nse-check tune`: the answer first, its TOML, then the Pareto table.
pub fn render_tune(r: &TuneReport) -> String {
    let mut out = String::new();
    let h = format!(
        "checks every {} ({})",
        fmt_num(r.check_period),
        r.check_period_source
    );
    let floor = match r.min_rate {
        Some(m) => format!("certified rate ≥ {}", fmt_num(m)),
        None => "any positive certified rate".into(),
    };
    match (&r.parameters, r.certificate) {
        (Some(p), Some(c)) if r.certified => {
            let _ = writeln!(
                out,
                "nse-check tune: CERTIFIED ({}) — least communication Γ = {} with {floor}, {h}",
                match c {
                    Certificate::Theorem => "Theorem 1 corrected, sampled at the check period",
                    Certificate::Lmi => "certify: verified LMI, event mode at the check period",
                },
                opt(r.communication_rate)
            );
            let _ = writeln!(
                out,
                "  rate {}   final error {}   simulation {}   σ family {}",
                opt(r.rate),
                opt(r.final_error),
                r.simulation.map(|s| s.name()).unwrap_or("—"),
                r.family.as_deref().unwrap_or("—")
            );
            let sigma: Vec<String> = p.sigma.iter().map(|s| fmt_num(*s)).collect();
            let _ = writeln!(
                out,
                "  alpha = {}  beta = {}  sigma = [{}]",
                fmt_num(p.alpha),
                fmt_num(p.beta),
                sigma.join(", ")
            );
            if let Some(t) = &r.toml {
                let _ = writeln!(out, "\n{t}");
            }
        }
        _ => {
            let _ = writeln!(
                out,
                "nse-check tune: NOT CERTIFIED — no point found with {floor}, {h}"
            );
            if let Some(why) = &r.reason {
                let _ = writeln!(out, "  {why}");
            }
            out.push('\n');
        }
    }
    let _ = writeln!(
        out,
        "the file as written: verdict {}, certified rate {}, h_max {}, Γ {}",
        verdict(&r.file),
        opt(r.file.certified_rate),
        opt(r.file.h_max),
        opt(r.file.communication_rate)
    );
    if let Some(c) = &r.file_certify {
        let _ = writeln!(
            out,
            "the file as written, by certify (event mode, checks every {}): {}; largest certified σ scale {}",
            fmt_num(c.check_period),
            if c.verified { "VERIFIED" } else { "NOT VERIFIED" },
            opt(c.sigma_scale_max)
        );
    }
    let _ = writeln!(
        out,
        "searched {} (β, α, σ family) cells, audited {} points in full",
        r.evaluated, r.audited
    );
    if !r.pareto.is_empty() {
        let _ = writeln!(out, "\nPareto table: certified rate against Γ");
        let _ = writeln!(
            out,
            "{:>12} {:>10} {:>10} {:>10} {:>12}  {:<8} family",
            "rate", "Γ", "alpha", "beta", "max sigma", "cert"
        );
        for p in &r.pareto {
            let q = &p.parameters;
            let _ = writeln!(
                out,
                "{:>12} {:>10} {:>10} {:>10} {:>12}  {:<8} {}",
                fmt_num(p.rate),
                opt(p.communication_rate),
                fmt_num(q.alpha),
                fmt_num(q.beta),
                fmt_num(q.sigma.iter().cloned().fold(0.0, f64::max)),
                p.certificate.name(),
                p.family
            );
        }
    }
    if let Some(w) = &r.written {
        let check = match r.certificate {
            Some(Certificate::Theorem) => "bounds holds on it",
            _ => "it validates to the certified point",
        };
        let _ = writeln!(out, "\nwrote {w} ({check})");
    }
    out
}
