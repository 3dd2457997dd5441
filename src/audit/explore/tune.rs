//! `nse-check tune`: the certified parameters that talk the least. Over σ families
//! (σ_i = K/d_i^in, the file's per-player weights, a common σ), a log grid of β above the
//! corrected β_min and of α below sup α = 2μ/C1², the largest σ scale that the corrected
//! Theorem 1 and its sampled form at the file's check period still certify is found by
//! bisection ([`crate::explore::tune::largest_passing`]; σ feasibility is monotone). The
//! best candidates are refined locally in (β, α), where nothing is monotone, and each one is
//! then audited as a game file with those values set ([`super::assess`]: the full `bounds`
//! verdict, Theorem 1 corrected AND sampled at the check period, and a short simulation of Γ(T)
//! with the file's seed, the same for every point). Only points whose audit holds are reported:
//! the search's own fast evaluation never certifies anything. With `--features sdp`,
//! `--certificate lmi|auto` adds points certified by `certify` (event mode at the check period,
//! verified a posteriori).

use super::{assess, AssessOptions, Assessment};
use crate::audit::bounds::{bounds, sampled_theorem, BoundsOptions};
use crate::config::overrides::Override;
use crate::config::{Limits, Problem};
use crate::explore::tune::{largest_passing, log_grid, pareto_front};
use crate::sim::metrics::VerdictStatus;
use crate::theorem::corrected::corrected;
use crate::theorem::sampled::{certificate, SampledInputs};
use crate::theorem::TheoremInputs;
use rayon::prelude::*;
use serde::Serialize;

/// Which certificates may back a point (`--certificate`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CertificateChoice {
    /// The corrected Theorem 1, sampled at the check period.
    Theorem,
    /// `certify`'s verified LMI, event mode at the check period (needs `--features sdp`).
    Lmi,
    /// Both: the least communication among the points either certifies.
    Auto,
}

impl CertificateChoice {
    /// The default of `--certificate`: both certificates where `certify` is built in
    /// (`--features sdp`), else the theorem alone.
    pub fn for_this_build() -> Self {
        if cfg!(feature = "sdp") {
            CertificateChoice::Auto
        } else {
            CertificateChoice::Theorem
        }
    }
}

/// What backs a reported point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Certificate {
    /// `nse-check bounds` holds: Theorem 1 corrected and sampled at the check period.
    Theorem,
    /// `nse-check certify` verified the event-triggered loop at the check period.
    Lmi,
}

impl Certificate {
    pub fn name(self) -> &'static str {
        match self {
            Certificate::Theorem => "theorem",
            Certificate::Lmi => "lmi",
        }
    }
}

/// The file as written, by `certify` in event mode at the check period (the LMI side of
/// `tune`): its σ_i, α and β, exactly as `certify --mode event --no-period-search` would run.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct FileCertificate {
    /// The configured σ_i verified at γ = 0 (so some rate > 0 is certified).
    pub verified: bool,
    /// The largest verified scale s of the file's σ_i (`null`: none from 1e-4 on).
    pub sigma_scale_max: Option<f64>,
    pub check_period: f64,
}

/// The flags of `tune`.
#[derive(Debug, Clone)]
pub struct TuneOptions {
    /// The certified rate must be at least this (`None`: any positive rate).
    pub min_rate: Option<f64>,
    pub certificate: CertificateChoice,
    /// Monte Carlo runs of each point's simulation.
    pub runs: usize,
    pub limits: Limits,
}

/// The tuned values, as the game file will hold them after validation.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct TunedParameters {
    pub alpha: f64,
    pub beta: f64,
    /// σ_i per player.
    pub sigma: Vec<f64>,
    /// The check period the certificate is for (the file's, or the simulator's default).
    pub check_period: f64,
}

/// One certified point of the Pareto table.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct ParetoPoint {
    /// The certified rate (k_v(h) of the sampled theorem, or the LMI's γ).
    pub rate: f64,
    /// Γ(T), mean over the runs (`null` when the simulation gave none).
    pub communication_rate: Option<f64>,
    pub parameters: TunedParameters,
    pub certificate: Certificate,
    /// The σ family: `K/d_in`, `file weights` or `common`.
    pub family: String,
}

/// A point found by the search and audited.
#[derive(Debug, Clone)]
pub(super) struct Audited {
    point: ParetoPoint,
    final_error: Option<f64>,
    simulation: Option<VerdictStatus>,
    sets: Vec<Override>,
}

/// The report of `tune`.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct TuneReport {
    /// A point was found whose certificate was verified; only then are the keys below set.
    pub certified: bool,
    pub certificate: Option<Certificate>,
    pub parameters: Option<TunedParameters>,
    /// Its certified rate.
    pub rate: Option<f64>,
    /// Its Γ(T) (least among the certified points).
    pub communication_rate: Option<f64>,
    /// Its worst run's ‖x(T) − x*‖.
    pub final_error: Option<f64>,
    /// The simulator's verdict at that point.
    pub simulation: Option<VerdictStatus>,
    /// The σ family of the chosen point.
    pub family: Option<String>,
    /// The chosen values as a TOML snippet for `[algorithm]`.
    pub toml: Option<String>,
    /// Certified rate against Γ(T): the points no other point beats in both.
    pub pareto: Vec<ParetoPoint>,
    /// `--min-rate` (`null`: any positive rate).
    pub min_rate: Option<f64>,
    /// The check period every point was certified at, and where it comes from.
    pub check_period: f64,
    pub check_period_source: String,
    /// The file as written, audited the same way.
    pub file: Assessment,
    /// The file as written, by `certify` (`null` with `--certificate theorem`, or when the
    /// LMI search did not reach the file's own σ family at its β).
    pub file_certify: Option<FileCertificate>,
    /// Points the fast search evaluated, and points audited in full.
    pub evaluated: usize,
    pub audited: usize,
    /// Why nothing was certified (`null` when something was).
    pub reason: Option<String>,
    /// `--write`: the game file written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub written: Option<String>,
    /// The `--set`s that make the file the chosen point (the command line's, then the tuned
    /// values), for `--write`.
    #[serde(skip)]
    pub sets: Vec<Override>,
}

impl TuneReport {
    /// 0 when a certified point was found, 1 when none.
    pub fn exit_code(&self) -> i32 {
        if self.certified {
            0
        } else {
            1
        }
    }
}

/// A σ family: σ_i = K·w_i.
#[derive(Debug, Clone)]
pub(super) struct Family {
    pub(super) name: &'static str,
    pub(super) weights: Vec<f64>,
}

impl Family {
    /// σ at scale `k` as validation would compute it (K/d_in divides, as the file's rule does).
    pub(super) fn sigma(&self, k: f64, in_degree: &[f64]) -> Vec<f64> {
        match self.name {
            "K/d_in" => in_degree.iter().map(|d| k / d).collect(),
            "common" => vec![k; self.weights.len()],
            _ => self.weights.iter().map(|w| k * w).collect(),
        }
    }

    /// The `--set` of σ at scale `k`.
    pub(super) fn set(&self, k: f64, in_degree: &[f64]) -> Override {
        let value = match self.name {
            "K/d_in" => format!("\"{k:?}/d_in\""),
            "common" => format!("{k:?}"),
            _ => {
                let items: Vec<String> = self
                    .sigma(k, in_degree)
                    .iter()
                    .map(|s| format!("{s:?}"))
                    .collect();
                format!("[{}]", items.join(", "))
            }
        };
        set(&["algorithm", "sigma"], value)
    }
}

pub(super) fn set(path: &[&str], value: String) -> Override {
    Override {
        path: path.iter().map(|s| s.to_string()).collect(),
        value,
    }
}

/// The families to search: K/d_in, the file's weights (when not proportional to another), common.
fn families(problem: &Problem) -> Vec<Family> {
    let n = problem.players();
    let d = problem.network.in_degree();
    let inv_d: Vec<f64> = d.iter().map(|d| 1.0 / d).collect();
    let file = &problem.algorithm.sigma;
    let max = file.iter().cloned().fold(0.0, f64::max);
    let file_w: Vec<f64> = file.iter().map(|s| s / max).collect();
    let proportional = |a: &[f64], b: &[f64]| {
        let r = a[0] / b[0];
        a.iter()
            .zip(b)
            .all(|(x, y)| (x / y / r - 1.0).abs() < 1e-12)
    };
    let mut out = vec![Family {
        name: "K/d_in",
        weights: inv_d.clone(),
    }];
    let common = vec![1.0; n];
    if max > 0.0 && !proportional(&file_w, &inv_d) && !proportional(&file_w, &common) {
        out.push(Family {
            name: "file weights",
            weights: file_w,
        });
    }
    if !proportional(&common, &inv_d) {
        out.push(Family {
            name: "common",
            weights: common,
        });
    }
    out
}

/// The fast evaluation of the search (no certificate: every point it proposes is audited):
/// the certified rate k_v(h) when every condition of the corrected Theorem 1 holds and the
/// sampled theorem certifies checks every `h`.
struct Evaluator {
    base: TheoremInputs,
    sampled: SampledInputs,
    h: f64,
    in_degree: Vec<f64>,
    min_rate: Option<f64>,
}

impl Evaluator {
    fn inputs(&self, alpha: f64, beta: f64, sigma: Vec<f64>) -> TheoremInputs {
        TheoremInputs {
            alpha,
            beta,
            sigma,
            ..self.base.clone()
        }
    }

    fn rate(&self, alpha: f64, beta: f64, sigma: Vec<f64>) -> Option<f64> {
        let inp = self.inputs(alpha, beta, sigma);
        if !corrected(&inp).conditions.iter().all(|c| c.holds) {
            return None;
        }
        let rate = certificate(&inp, &self.sampled, self.h)?.gamma;
        let enough = match self.min_rate {
            Some(m) => rate >= m,
            None => rate > 0.0,
        };
        enough.then_some(rate)
    }

    /// The largest σ scale of `family` certified at (α, β), with its rate.
    fn largest_scale(&self, f: &Family, alpha: f64, beta: f64) -> Option<(f64, f64)> {
        let wmax = f.weights.iter().cloned().fold(0.0, f64::max);
        let sigma_max = corrected(&self.inputs(alpha, beta, self.base.sigma.clone())).sigma_max?;
        // σ_i < σ_max for every i: K·w_i < σ_max
        let hi = sigma_max / wmax;
        let k = largest_passing(hi * 1e-10, hi, 1e-3, |k| {
            self.rate(alpha, beta, f.sigma(k, &self.in_degree))
                .is_some()
        })?;
        self.rate(alpha, beta, f.sigma(k, &self.in_degree))
            .map(|r| (k, r))
    }
}

/// One search point: family index, β, α.
type Cell = (usize, f64, f64);

/// The fractions of the largest certified σ scale audited at each chosen cell.
const SCALE_FRACTIONS: [f64; 3] = [1.0, 0.5, 0.1];

/// Runs `tune` on the game file `text` (with `sets` first) whose validated form is `problem`.
pub fn tune(
    text: &str,
    sets: &[Override],
    problem: &Problem,
    options: &TuneOptions,
) -> Result<TuneReport, crate::Error> {
    let base = bounds(problem, &BoundsOptions::default())?;
    let check = sampled_theorem(problem, &base.parameters);
    let assess_options = AssessOptions {
        simulate: problem.simulation.is_some(),
        runs: Some(options.runs),
        limits: options.limits.clone(),
    };
    let file = assess(text, sets, &assess_options);
    let fams = families(problem);
    let eval = Evaluator {
        base: base.parameters.clone(),
        sampled: SampledInputs {
            norm_h: problem.network.estimate_matrix_norm(),
            law: check.law,
        },
        h: check.interval,
        in_degree: problem.network.in_degree(),
        min_rate: options.min_rate,
    };
    let mut report = TuneReport {
        certified: false,
        certificate: None,
        parameters: None,
        rate: None,
        communication_rate: None,
        final_error: None,
        simulation: None,
        family: None,
        toml: None,
        pareto: Vec::new(),
        min_rate: options.min_rate,
        check_period: check.check_period,
        check_period_source: check.check_period_source.to_string(),
        file,
        file_certify: None,
        evaluated: 0,
        audited: 0,
        reason: None,
        written: None,
        sets: Vec::new(),
    };
    let mut audited: Vec<Audited> = Vec::new();
    let mut why: Vec<String> = Vec::new();
    let want_theorem = options.certificate != CertificateChoice::Lmi;
    if want_theorem && !base.game.exact {
        why.push(
            "the theorem needs μ and l_i on all of ℝ^N, and this game has them only on the box"
                .into(),
        );
    } else if want_theorem {
        let (found, evaluated) = theorem_search(text, sets, problem, &eval, &fams, options);
        report.evaluated += evaluated;
        if found.is_empty() {
            why.push(format!(
                "no α, β, σ_i searched is certified by Theorem 1 sampled at checks every {} ({}); \
                 the sampled h_max at the file's own parameters is {}",
                crate::report::fmt_num(check.interval),
                check.check_period_source,
                check
                    .h_max
                    .map(crate::report::fmt_num)
                    .unwrap_or_else(|| "not defined".into())
            ));
        }
        audited.extend(found);
    }
    if options.certificate != CertificateChoice::Theorem {
        match super::tune_lmi::search(text, sets, problem, &fams, options, check.check_period) {
            Ok((found, file_certify)) => {
                report.file_certify = file_certify;
                if found.is_empty() {
                    why.push("certify verified no point of its grid".into());
                }
                audited.extend(found);
            }
            Err(e) if options.certificate == CertificateChoice::Lmi => return Err(e),
            Err(e) => why.push(format!("certify: {e}")),
        }
    }
    report.audited = audited.len();
    choose(&mut report, audited);
    if report.certified {
        // what --write sets: the command line's --set, then the tuned values
        let mut all = sets.to_vec();
        all.append(&mut report.sets);
        report.sets = all;
    } else {
        report.reason = Some(why.join("; "));
    }
    Ok(report)
}

/// The theorem's candidates: the largest certified σ scale on the coarse (β, α) grid of each
/// family, then a refinement around the best simulated one; every candidate audited in full.
fn theorem_search(
    text: &str,
    sets: &[Override],
    problem: &Problem,
    eval: &Evaluator,
    fams: &[Family],
    options: &TuneOptions,
) -> (Vec<Audited>, usize) {
    let tiny = corrected(&eval.inputs(
        problem.algorithm.alpha,
        problem.algorithm.beta,
        vec![f64::MIN_POSITIVE; problem.players()],
    ));
    let (Some(beta0), Some(alpha_sup)) = (tiny.beta_min, tiny.alpha_sup) else {
        return (Vec::new(), 0);
    };
    let mut betas = log_grid(1.05 * beta0, 64.0 * beta0, 8);
    if problem.algorithm.beta > beta0 {
        betas.push(problem.algorithm.beta);
    }
    let mut alphas = log_grid(alpha_sup / 256.0, 0.9 * alpha_sup, 6);
    if problem.algorithm.alpha < alpha_sup {
        alphas.push(problem.algorithm.alpha);
    }
    let cells: Vec<Cell> = (0..fams.len())
        .flat_map(|f| {
            let alphas = alphas.clone();
            betas
                .iter()
                .flat_map(move |&b| alphas.clone().into_iter().map(move |a| (f, b, a)))
        })
        .collect();
    let found = |cells: &[Cell]| -> Vec<(Cell, f64, f64)> {
        cells
            .par_iter()
            .filter_map(|&c| {
                eval.largest_scale(&fams[c.0], c.2, c.1)
                    .map(|(k, r)| (c, k, r))
            })
            .collect()
    };
    let coarse = found(&cells);
    let mut evaluated = cells.len();
    // the candidates to simulate: per family, those no other beats in both σ scale and rate
    let mut pick: Vec<(Cell, f64, f64)> = Vec::new();
    for f in 0..fams.len() {
        let mine: Vec<&(Cell, f64, f64)> = coarse.iter().filter(|c| c.0 .0 == f).collect();
        let pts: Vec<(f64, f64)> = mine.iter().map(|c| (c.2, -c.1)).collect();
        let front = pareto_front(&pts);
        // at most 4 cells per family, evenly over the front, each at its largest σ scale
        // (least communication) and at 1/2 and 1/10 of it (larger certified rates, for the
        // Pareto table)
        let step = front.len().div_ceil(4).max(1);
        for &i in front.iter().step_by(step) {
            let (cell, k, r) = *mine[i];
            pick.extend(SCALE_FRACTIONS.iter().map(|&m| (cell, k * m, r)));
        }
    }
    let audit_all = |pick: &[(Cell, f64, f64)]| -> Vec<Audited> {
        pick.par_iter()
            .filter_map(|&((f, beta, alpha), k, _)| {
                audit_point(text, sets, problem, &fams[f], alpha, beta, k, options)
            })
            .collect()
    };
    let mut out = audit_all(&pick);
    // local refinement around the least communication: β and α by 2^(±1/2), 2^(±1/4)
    if let Some(best) = least(&out) {
        let (f, b, a) = (
            fams.iter()
                .position(|x| x.name == best.point.family)
                .unwrap_or(0),
            best.point.parameters.beta,
            best.point.parameters.alpha,
        );
        let factors = [
            0.5f64.sqrt(),
            0.5f64.powf(0.25),
            2f64.powf(0.25),
            2f64.sqrt(),
        ];
        let mut near: Vec<Cell> = factors.iter().map(|&m| (f, b * m, a)).collect();
        near.extend(
            factors
                .iter()
                .filter(|&&m| a * m < alpha_sup)
                .map(|&m| (f, b, a * m)),
        );
        evaluated += near.len();
        out.extend(audit_all(&found(&near)));
    }
    (out, evaluated)
}

/// The point with the least Γ (a point without Γ comes last).
fn least(points: &[Audited]) -> Option<&Audited> {
    points.iter().min_by(|x, y| {
        let g = |p: &Audited| p.point.communication_rate.unwrap_or(f64::INFINITY);
        g(x).total_cmp(&g(y))
            .then(y.point.rate.total_cmp(&x.point.rate))
    })
}

/// Audits the file with (α, β, σ = family at scale k) set: `None` unless `bounds` holds there.
#[allow(clippy::too_many_arguments)]
fn audit_point(
    text: &str,
    sets: &[Override],
    problem: &Problem,
    family: &Family,
    alpha: f64,
    beta: f64,
    k: f64,
    options: &TuneOptions,
) -> Option<Audited> {
    let d = problem.network.in_degree();
    let mut all = sets.to_vec();
    let point_sets = vec![
        set(&["algorithm", "alpha"], format!("{alpha:?}")),
        set(&["algorithm", "beta"], format!("{beta:?}")),
        family.set(k, &d),
    ];
    all.extend(point_sets.iter().cloned());
    let a = assess(
        text,
        &all,
        &AssessOptions {
            simulate: problem.simulation.is_some(),
            runs: Some(options.runs),
            limits: options.limits.clone(),
        },
    );
    if !a.holds() {
        return None;
    }
    let rate = a.certified_rate?;
    if options.min_rate.is_some_and(|m| rate < m) || rate <= 0.0 {
        return None;
    }
    Some(Audited {
        point: ParetoPoint {
            rate,
            communication_rate: a.communication_rate,
            parameters: TunedParameters {
                alpha,
                beta,
                sigma: family.sigma(k, &d),
                check_period: 0.0,
            },
            certificate: Certificate::Theorem,
            family: family.name.to_string(),
        },
        final_error: a.final_error,
        simulation: a.simulation,
        sets: point_sets,
    })
}

/// Fills the answer: the least Γ among the audited points, and the Pareto table.
fn choose(report: &mut TuneReport, mut points: Vec<Audited>) {
    for p in &mut points {
        p.point.parameters.check_period = report.check_period;
    }
    let pts: Vec<(f64, f64)> = points
        .iter()
        .map(|p| {
            (
                p.point.rate,
                p.point.communication_rate.unwrap_or(f64::INFINITY),
            )
        })
        .collect();
    report.pareto = pareto_front(&pts)
        .into_iter()
        .map(|i| points[i].point.clone())
        .collect();
    let Some(best) = least(&points).cloned() else {
        return;
    };
    report.certified = true;
    report.certificate = Some(best.point.certificate);
    report.rate = Some(best.point.rate);
    report.communication_rate = best.point.communication_rate;
    report.final_error = best.final_error;
    report.simulation = best.simulation;
    report.family = Some(best.point.family.clone());
    report.toml = Some(snippet(&best.sets));
    report.parameters = Some(best.point.parameters.clone());
    report.sets = best.sets;
}

/// The `[algorithm]` lines of `sets`.
fn snippet(sets: &[Override]) -> String {
    let mut s = String::from("[algorithm]\n");
    for o in sets {
        if let Some(key) = o.path.get(1) {
            s.push_str(&format!("{key} = {}\n", o.value));
        }
    }
    s
}

/// The audited form of an LMI point (for [`super::tune_lmi`]).
pub(super) fn lmi_point(
    point: ParetoPoint,
    assessment: &Assessment,
    sets: Vec<Override>,
) -> Audited {
    let mut point = point;
    point.communication_rate = assessment.communication_rate;
    Audited {
        point,
        final_error: assessment.final_error,
        simulation: assessment.simulation,
        sets,
    }
}
