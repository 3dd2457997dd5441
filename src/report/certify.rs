//! Text form of the `certify` report.

use super::{fmt_num, fmt_opt};
use crate::audit::certify::{CertifyReport, GridCell, GRID_FACTORS};
use crate::certify::{BlockRole, SolverStatus};
use std::fmt::Write;

/// The readable report of `nse-check certify`.
pub fn render_certify(r: &CertifyReport) -> String {
    let mut out = String::new();
    lead(&mut out, r);
    let _ = writeln!(
        out,
        "\nEvidence: N = {} players, mode {}, W structure {}",
        r.players,
        r.mode.name(),
        r.structure.name()
    );
    let _ = writeln!(
        out,
        "  alpha = {}  beta = {}  eta = {}   dim of W's argument = {}   LMI dim = {}   SDP variables = {}",
        fmt_num(r.alpha),
        fmt_num(r.beta),
        fmt_num(r.eta),
        r.state_dim,
        r.lmi_dim,
        r.variables
    );
    let rr = &r.rate_result;
    let _ = writeln!(out, "\nCertificate (proofs/certify.md)");
    let scope = verified_scope(r);
    match (r.verified, rr.rate) {
        (true, Some(rate)) => {
            let _ = writeln!(
                out,
                "  VERIFIED ({scope}): ||z(t)|| <= C exp(-{} t), z = (x - x*, y - 1(x)x*)",
                fmt_num(rate)
            );
            let _ = writeln!(
                out,
                "  C = {} (for ||z(0)|| = 1); time to ||z|| <= {}: {}",
                fmt_opt(r.constant),
                fmt_num(r.epsilon),
                fmt_opt(r.time_to_epsilon)
            );
        }
        _ => {
            let _ = writeln!(out, "  NOT VERIFIED ({scope}): no rate could be certified");
            if r.structure == crate::certify::lmi::WStructure::Block {
                let _ = writeln!(
                    out,
                    "  note: the block certificate (W fixed up to P_0 and one scale per block) is weaker than the star LMI, most where beta is small against alpha; --structure star may certify this, at minutes and gigabytes from N = 12 on (proofs/certify.md §9, §10)"
                );
                if r.mode == crate::certify::CertifyMode::Event {
                    let _ = writeln!(
                        out,
                        "  note: in event mode the block certificate holds only for small sigma_i (about 1e-4 on the cases measured; see the largest certified scale below); --structure star certifies larger sigma_i, at ten minutes and gigabytes from N = 10 on (proofs/certify.md §11)"
                    );
                }
            }
        }
    }
    let _ = writeln!(out, "  covers: {}", r.covers);
    if let Some(k) = r.clock_segments {
        let plural = if k == 1 { "" } else { "s" };
        if r.structure == crate::certify::lmi::WStructure::Block
            && r.mode == crate::certify::CertifyMode::Event
        {
            let _ = writeln!(
                out,
                "  Lyapunov function W(zeta, s) = X' P_X(s) X + sum_j theta_j p_j' S_j(s) p_j + sum_j phi_j (1 - s/(2h)) |u_j|^2, zeta = (x - x*, e_x, p, u), X = (x - x*, e_x), u_j the held consensus inputs, p_j = ybar_j - beta (h - s) H_j u_j the predicted estimates, S_j Stein shapes of G_j = I - beta h H_j, P_X(s) linear on {k} clock segment{plural} of [0, h], S-procedure for the trigger at the checks (proofs/certify.md §11); C includes the gains between z and zeta"
            );
        } else if r.structure == crate::certify::lmi::WStructure::Block {
            let _ = writeln!(
                out,
                "  Lyapunov function W(zeta, s) = X' P_X(s) X + sum_j theta_j p_j' S_j(s) p_j, zeta = (x - x*, e_x, held consensus inputs u), X = (x - x*, e_x), p_j = G_j u_j + 1 e_x,j the predicted estimates, S_j Stein shapes of G_j = I - beta h H_j, P_X(s) linear on {k} clock segment{plural} of [0, h] (proofs/certify.md §10); C includes the gains between z and zeta"
            );
        } else {
            let _ = writeln!(
                out,
                "  Lyapunov function W(xi, s) = xi' P(s) xi, xi = (z, e), P(s) linear on {k} clock segment{plural} of [0, h]"
            );
        }
    }
    let _ = writeln!(
        out,
        "  upper bound of any certificate ({}slope-0/1 loops{}): {}",
        if r.mode.is_sampled() { "periodic " } else { "" },
        if r.mode == crate::certify::CertifyMode::Event {
            ", eta/2"
        } else {
            ""
        },
        fmt_num(rr.rate_upper_bound)
    );
    let at_once = crate::certify::at_once_words(
        crate::certify::workload(r.mode, r.structure, r.clock_segments).solves_at_once(r.players),
    );
    let _ = match r.sigma_scale_solves {
        Some(k) => writeln!(
            out,
            "  SDP solves: {} for the rate, {} for the sigma scale ({at_once}; solver time {:.1} s + {:.1} s)",
            rr.sdp_solves,
            k,
            rr.solver_seconds,
            r.sigma_scale_solver_seconds.unwrap_or(0.0)
        ),
        None => writeln!(
            out,
            "  SDP solves: {} ({at_once}; solver time {:.1} s)",
            rr.sdp_solves, rr.solver_seconds
        ),
    };
    if let Some(ev) = &rr.evidence {
        let _ = writeln!(
            out,
            "  evidence at gamma = {}: {} solver run{} ({} iterations, {:.2} s)",
            fmt_num(ev.gamma),
            ev.solver_runs,
            if ev.solver_runs == 1 { "" } else { "s" },
            ev.solver_iterations,
            ev.solver_seconds
        );
        let _ = writeln!(
            out,
            "    solver: {}",
            solver_status_words(ev.solver_status, ev.solver_runs)
        );
        if ev.solved_at_gamma != ev.gamma {
            let _ = writeln!(
                out,
                "    (SDP solved at gamma = {}; the same W, lambda, tau re-checked at gamma = {})",
                fmt_num(ev.solved_at_gamma),
                fmt_num(ev.gamma)
            );
        }
        // each claim by its own blocks: W ≻ 0 can be proved while Φ_γ ≺ 0 is not
        let role_proved = |lyapunov: bool| {
            let mut of_role = ev
                .blocks
                .iter()
                .filter(|b| (b.role == BlockRole::Lyapunov) == lyapunov)
                .peekable();
            of_role.peek().is_some() && of_role.all(|b| b.verified)
        };
        let _ = writeln!(
            out,
            "    lambda_min(W) ~ {}  {};  lambda_min(-Phi) ~ {}  {}",
            fmt_num(ev.lambda_min_w),
            proved("W", ev.w_margin_proved, role_proved(true)),
            fmt_num(ev.lambda_min_neg_phi),
            proved("-Phi", ev.phi_margin_proved, role_proved(false))
        );
        let _ = writeln!(
            out,
            "    rounding bound of forming Phi: {}   Cholesky shift: {}   ||W|| <= {}",
            fmt_num(ev.phi_forming_error),
            fmt_num(ev.phi_cholesky_shift),
            fmt_num(ev.lambda_max_w_bound)
        );
        if let Some(z) = ev.zeta {
            let _ = writeln!(out, "    zeta (delta part of V) = {}", fmt_num(z));
        }
        if ev.blocks.len() > 2 || !ev.verified {
            for b in &ev.blocks {
                let _ = writeln!(
                    out,
                    "    {:<58} {}  {} {}  rounding {}",
                    b.claim,
                    if b.verified {
                        "proved    "
                    } else {
                        "NOT proved"
                    },
                    if b.verified {
                        "proved margin"
                    } else {
                        "margin (not proved)"
                    },
                    fmt_num(b.proved_margin),
                    fmt_num(b.forming_error)
                );
            }
        }
        if ev.data_rounding_units > 2 {
            let _ = writeln!(
                out,
                "    data rounding allowance: {} u per data value (an in-degree sum is not exact in binary64)",
                ev.data_rounding_units
            );
        }
        if let Some(f) = &ev.failure {
            let _ = writeln!(out, "    failed: {f}");
        }
    }
    if let Some(ok) = r.sigma_configured_certified {
        let _ = writeln!(out, "\nEvent trigger thresholds");
        let s: Vec<String> = r.sigma.iter().map(|v| fmt_num(*v)).collect();
        let _ = writeln!(
            out,
            "  configured sigma_i = [{}]: {}",
            s.join(", "),
            if ok { "certified" } else { "NOT certified" }
        );
        match r.sigma_scale_max {
            Some(smax) => {
                let s: Vec<String> = r.sigma.iter().map(|v| fmt_num(v * smax)).collect();
                let _ = writeln!(
                    out,
                    "  largest certified common scale s = {} (sigma_i * s = [{}])",
                    fmt_num(smax),
                    s.join(", ")
                );
            }
            None => {
                let _ = writeln!(out, "  no scale s >= 1e-4 of sigma_i is certified");
            }
        }
    }
    if let Some(sd) = &r.sampled {
        let _ = writeln!(out, "\nCheck period ({} law)", sd.law.name());
        let _ = writeln!(
            out,
            "  check_period h = {}: {}",
            fmt_num(sd.check_period),
            if sd.verified_at_check_period {
                "verified"
            } else {
                "NOT verified"
            }
        );
        let reason = |key: &str| {
            sd.null_reasons
                .get(key)
                .map(|r| format!("none ({r})"))
                .unwrap_or_else(|| "-".to_string())
        };
        let _ = writeln!(
            out,
            "  h_max (largest verified h, search to {:.0} %): {}   [{} SDP solves, {:.1} s]",
            crate::certify::PERIOD_RTOL * 100.0,
            sd.h_max.map(fmt_num).unwrap_or_else(|| reason("h_max")),
            sd.h_search_solves,
            sd.h_search_solver_seconds
        );
        if let Some(rate) = sd.h_max_rate {
            let _ = writeln!(
                out,
                "  at h_max: VERIFIED, rate {} ({} clock segments; every block proved, see h_max_evidence in --json)",
                fmt_num(rate),
                sd.h_search_clock_segments
            );
        }
        let _ = writeln!(
            out,
            "  h_linearised (exact limit of the periodic law linearised at x*): {}",
            sd.h_linearised
                .map(fmt_num)
                .unwrap_or_else(|| reason("h_linearised"))
        );
        if let Some(u) = sd.h_search_upper_bound {
            let _ = writeln!(
                out,
                "  top of the search (first unstable h of the slope-0/1 periodic loops): {}",
                fmt_num(u)
            );
        }
        let _ = writeln!(
            out,
            "  (a certificate at exactly h_max was verified; smaller h are not claimed)"
        );
    }
    let c = &r.comparison;
    let _ = writeln!(out, "\nComparison");
    if let Some(x) = &c.x_star {
        let xs: Vec<String> = x.iter().map(|v| fmt_num(*v)).collect();
        let _ = writeln!(
            out,
            "  NE x* = [{}]  (residual {})",
            xs.join(", "),
            fmt_opt(c.x_star_residual)
        );
    }
    let _ = writeln!(out, "  certified rate              {}", fmt_opt(r.rate));
    let _ = writeln!(
        out,
        "  linearised closed loop      {}   (-spectral abscissa, continuous mode)",
        fmt_opt(c.linearised_rate)
    );
    let _ = writeln!(
        out,
        "  simulated (continuous)      {}   (fitted decay of ||z||)",
        fmt_opt(c.simulated_continuous_rate)
    );
    let _ = writeln!(
        out,
        "  simulator, law continuous   {}   (nse-check simulate, ||x - x*||, file's horizon)",
        fmt_opt(c.simulator_rate_continuous_law)
    );
    if let Some(law) = c.simulator_configured_law {
        let _ = writeln!(
            out,
            "  simulator, law {:<12} {}   (the file's runs)",
            law.name(),
            fmt_opt(c.simulator_rate_configured_law)
        );
    }
    let _ = writeln!(
        out,
        "  corrected Theorem 1         {}   (k_v/2: its rate for ||z|| on this loop{})",
        fmt_opt(c.theorem1_corrected_rate),
        match (&c.theorem1_corrected_reason, r.mode.is_sampled()) {
            (Some(why), _) => format!("; none: {why}"),
            (None, true) => ", the sampled theorem at this check period".to_string(),
            (None, false) => ", continuous monitoring".to_string(),
        }
    );
    if let Some(t) = c.theorem1_admissible {
        let _ = writeln!(
            out,
            "  Theorem 1 (published) covers these parameters: {}",
            if t { "yes" } else { "no" }
        );
    }
    for n in &c.notes {
        let _ = writeln!(out, "  note: {n}");
    }
    if let Some(grid) = &r.grid {
        grid_table(
            &mut out,
            r,
            grid,
            &format!(
                "Certified rate over the (alpha, beta) grid ({} mode, the configured sigma_i; '-' = not certified)",
                r.mode.name()
            ),
            |c| c.rate,
        );
        if grid.iter().any(|c| c.sigma_scale.is_some()) {
            grid_table(
                &mut out,
                r,
                grid,
                "Largest certified sigma scale s (sigma_i * s, gamma = 0) over the same grid ('-' = none >= 1e-4)",
                |c| c.sigma_scale,
            );
        }
    }
    let _ = writeln!(out, "\n({:.1} s)", r.seconds);
    out
}

/// One number per (α, β) cell of the grid, rows α, columns β.
fn grid_table(
    out: &mut String,
    r: &CertifyReport,
    grid: &[GridCell],
    title: &str,
    value: impl Fn(&GridCell) -> Option<f64>,
) {
    let _ = writeln!(out, "\n{title}");
    let _ = write!(out, "  {:>10} |", "alpha\\beta");
    for fb in GRID_FACTORS {
        let _ = write!(out, " {:>10}", fmt_num(r.beta * fb));
    }
    let _ = writeln!(out);
    for (ia, fa) in GRID_FACTORS.iter().enumerate() {
        let _ = write!(out, "  {:>10} |", fmt_num(r.alpha * fa));
        for ib in 0..GRID_FACTORS.len() {
            let cell = &grid[ia * GRID_FACTORS.len() + ib];
            let _ = write!(
                out,
                " {:>10}",
                value(cell).map(fmt_num).unwrap_or("-".into())
            );
        }
        let _ = writeln!(out);
    }
}

/// The scope of the VERIFIED line: the loop, the check period, the compact form.
fn verified_scope(r: &CertifyReport) -> String {
    use crate::certify::CertifyMode;
    let h = r.sampled.as_ref().map(|s| fmt_num(s.check_period));
    let loop_ = match (r.mode, h) {
        (CertifyMode::Continuous, _) | (_, None) => {
            "continuous idealisation: assumes continuous broadcasting, e = 0, h -> 0".to_string()
        }
        (CertifyMode::Periodic, Some(h)) => format!("periodic law, checks every h = {h}"),
        (CertifyMode::Event, Some(h)) => {
            format!("event law, configured sigma_i, trigger checked every h = {h}")
        }
    };
    format!("{loop_}; compact form: y_ii driven by consensus")
}

/// Clarabel's status (of the last run for this γ) in words. The check below it, not this
/// status, decides whether the certificate holds.
fn solver_status_words(status: SolverStatus, runs: u32) -> String {
    use SolverStatus as S;
    let what = match status {
        S::StoppedAtFeasibleIterate => {
            "stopped early at its first iterate feasible enough to be checked (no need to converge: the check decides)"
        }
        S::Solved => "converged",
        S::AlmostSolved => "converged to reduced accuracy",
        S::PrimalInfeasible => "found the LMI infeasible at this rate",
        S::AlmostPrimalInfeasible => "found the LMI infeasible at this rate (reduced accuracy)",
        S::DualInfeasible | S::AlmostDualInfeasible => "reported the problem unbounded",
        S::MaxIterations => "hit its iteration limit",
        S::MaxTime => "hit its time limit",
        S::NumericalError => "stopped on a numerical error",
        S::InsufficientProgress => "stopped making progress",
        S::NotSolved | S::Unsolved => "did not finish",
    };
    let mut words = format!("Clarabel {what} [{}]", status.name());
    if runs > 1 {
        words.push_str(
            "; the first, early-stopped run's point did not pass the check, so a converged run followed",
        );
    }
    words
}

/// `proved M >= m I` only when the check proved it (every block of that claim verified, m > 0
/// and finite); otherwise the margin is said to be not proved.
fn proved(matrix: &str, margin: f64, verified: bool) -> String {
    if verified && margin > 0.0 && margin.is_finite() {
        format!("proved {matrix} >= {} I", fmt_num(margin))
    } else {
        format!("{matrix} > 0 NOT proved (margin {})", fmt_num(margin))
    }
}

/// The answer first: the verdict with the rate and C, then the largest certified σ scale.
fn lead(out: &mut String, r: &CertifyReport) {
    match (r.verified, r.rate) {
        (true, Some(rate)) => {
            let _ = writeln!(
                out,
                "nse-check certify: VERIFIED ({} mode): ||z(t)|| <= C e^(-gamma t) with gamma = {}, C = {} (||z(0)|| = 1)",
                r.mode.name(),
                fmt_num(rate),
                fmt_opt(r.constant)
            );
        }
        _ => {
            let _ = writeln!(
                out,
                "nse-check certify: NOT VERIFIED ({} mode): no rate could be certified",
                r.mode.name()
            );
        }
    }
    if r.sigma_configured_certified.is_some() {
        let _ = match r.sigma_scale_max {
            Some(s) => writeln!(
                out,
                "  largest certified sigma scale s = {} (sigma_i * s certified; the file's sigma_i are s = 1)",
                fmt_num(s)
            ),
            None => writeln!(out, "  no scale s >= 1e-4 of sigma_i is certified"),
        };
    }
}
