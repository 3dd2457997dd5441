//! Text form of the `ne` report.

use super::{fmt_num, fmt_opt};
use crate::audit::NeReport;
use crate::equilibrium::Bound;
use crate::equilibrium::ViBackend;
use std::fmt::Write;

/// The readable report of `nse-check ne`.
pub fn render_ne(r: &NeReport) -> String {
    let e = &r.equilibrium;
    let mut out = String::new();
    let xs: Vec<String> = e.x.iter().map(|v| fmt_num(*v)).collect();
    let _ = writeln!(
        out,
        "nse-check ne: {}: x* = [{}], error bound {} (Nash equilibrium as the solution of VI(X, F), {})",
        if e.certified {
            "CERTIFIED"
        } else {
            "UNCERTIFIED"
        },
        xs.join(", "),
        fmt_opt(e.error_bound),
        e.method.name()
    );
    let _ = writeln!(out, "\n  player  x*");
    for (i, x) in e.x.iter().enumerate() {
        let mark = match e.active.iter().position(|&p| p == i + 1) {
            Some(k) => match e.active_bounds[k] {
                Bound::Lower => "  (at lower bound)",
                Bound::Upper => "  (at upper bound)",
            },
            None => "",
        };
        let _ = writeln!(out, "  {:>6}  {}{mark}", i + 1, fmt_num(*x));
    }
    let _ = writeln!(out, "\nCertificate");
    let _ = writeln!(
        out,
        "  natural residual ||x - P_X(x - F(x))||  {}",
        fmt_num(e.residual)
    );
    let _ = writeln!(
        out,
        "  error bound (1 + L_F)/mu * r            {}",
        fmt_opt(e.error_bound)
    );
    let _ = writeln!(
        out,
        "  mu = {}   Lipschitz L_F = {}",
        fmt_num(e.mu),
        fmt_num(e.lipschitz)
    );
    let _ = writeln!(
        out,
        "  {}: {} after {} interior-point iterations{}",
        match e.solver {
            ViBackend::DenseIpm => "dense interior-point method",
            ViBackend::Clarabel => "Clarabel",
        },
        e.status,
        e.iterations,
        if e.newton_iterations > 0 {
            format!(" over {} Josephy-Newton steps", e.newton_iterations)
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        out,
        "  => {}",
        if e.certified {
            "certified".to_string()
        } else {
            format!(
                "UNCERTIFIED: {}",
                e.uncertified_reason.as_deref().unwrap_or("no error bound")
            )
        }
    );
    out
}
