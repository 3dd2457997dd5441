//! The LMI side of `tune` (`--certificate lmi|auto`): at the file's α and at β and 2β, for each
//! σ family, `certify` in event mode at the check period finds the largest verified σ scale
//! (its own bisection, each step verified a posteriori), and the point at that scale is then
//! certified once more exactly as it will be written. A point is kept only when that last
//! certificate is VERIFIED with a rate ≥ `--min-rate`; its Γ(T) comes from the same short
//! simulation as the theorem's points.

use super::tune::TuneOptions;
use super::tune::{
    lmi_point, set, Audited, Certificate, Family, FileCertificate, ParetoPoint, TunedParameters,
};
use super::{assess, AssessOptions};
use crate::audit::certify::{certify, CertifyOptions};
use crate::certify::CertifyMode;
use crate::config::overrides::Override;
use crate::config::{Problem, Workload};

/// Points `certify` verifies on its small grid (errors of the whole search, such as a build
/// without `sdp` or a game `certify` does not cover, are returned), and the file as written by
/// `certify`: the scan of the family that reproduces the file's σ_i, at the file's β, is exactly
/// that run.
pub(super) fn search(
    text: &str,
    sets: &[Override],
    problem: &Problem,
    families: &[Family],
    options: &TuneOptions,
    check_period: f64,
) -> Result<(Vec<Audited>, Option<FileCertificate>), crate::Error> {
    if !cfg!(feature = "sdp") {
        return Err(crate::certify::sdp_missing().into());
    }
    let d = problem.network.in_degree();
    let alpha = problem.algorithm.alpha;
    let sigma_file = problem.algorithm.sigma.iter().cloned().fold(0.0, f64::max);
    // the scan needs only the σ scale (γ = 0); the point is then certified with a rate search
    // of 5 halvings; neither runs `certify`'s comparison simulations (the point's own short
    // simulation measures Γ)
    let certify_at = |all: &[Override], scale: bool| {
        let p = Problem::from_toml_str_with_sets(
            text,
            all,
            &options.limits,
            &Workload::Certify(crate::certify::workload(
                CertifyMode::Event,
                crate::certify::lmi::WStructure::Star,
                None,
            )),
        )?;
        certify(
            &p,
            &CertifyOptions {
                mode: CertifyMode::Event,
                sigma_scale: scale,
                bisection_steps: if scale { 0 } else { 5 },
                check_period: Some(check_period),
                period_search: false,
                simulations: false,
                ..CertifyOptions::default()
            },
        )
    };
    let mut out = Vec::new();
    let mut file_certificate = None;
    let mut first_error = None;
    for beta in [problem.algorithm.beta, 2.0 * problem.algorithm.beta] {
        for f in families {
            let wmax = f.weights.iter().cloned().fold(0.0, f64::max);
            let k0 = sigma_file / wmax;
            let mut all = sets.to_vec();
            all.push(set(&["algorithm", "beta"], format!("{beta:?}")));
            all.push(f.set(k0, &d));
            let scan = match certify_at(&all, true) {
                Ok(r) => r,
                Err(e) => {
                    first_error.get_or_insert(e);
                    continue;
                }
            };
            // the scan's σ'_i are the file's up to the rounding of k0 = σ_max/w_max; a
            // certificate for σ' ≥ σ is one for σ (the LMI is monotone in σ, proofs/certify.md
            // §2), so only σ' ≥ σ counts as the file as written
            let as_written = f
                .sigma(k0, &d)
                .iter()
                .zip(&problem.algorithm.sigma)
                .all(|(a, b)| a >= b && *a <= b * (1.0 + 1e-12));
            if beta == problem.algorithm.beta && as_written && file_certificate.is_none() {
                file_certificate = Some(FileCertificate {
                    verified: scan.verified,
                    sigma_scale_max: scan.sigma_scale_max,
                    check_period,
                });
            }
            let Some(s) = scan.sigma_scale_max.filter(|s| *s > 0.0) else {
                continue;
            };
            let k = k0 * s;
            let point_sets = vec![
                set(&["algorithm", "alpha"], format!("{alpha:?}")),
                set(&["algorithm", "beta"], format!("{beta:?}")),
                f.set(k, &d),
            ];
            let mut all = sets.to_vec();
            all.extend(point_sets.iter().cloned());
            let Ok(check) = certify_at(&all, false) else {
                continue;
            };
            let Some(rate) = check.rate.filter(|_| check.verified) else {
                continue;
            };
            if options.min_rate.is_some_and(|m| rate < m) || rate <= 0.0 {
                continue;
            }
            let a = assess(
                text,
                &all,
                &AssessOptions {
                    simulate: problem.simulation.is_some(),
                    runs: Some(options.runs),
                    limits: options.limits.clone(),
                },
            );
            let point = ParetoPoint {
                rate,
                communication_rate: None,
                parameters: TunedParameters {
                    alpha,
                    beta,
                    sigma: check.sigma.clone(),
                    check_period,
                },
                certificate: Certificate::Lmi,
                family: f.name.to_string(),
            };
            out.push(lmi_point(point, &a, point_sets));
        }
    }
    match first_error {
        Some(e) if out.is_empty() => Err(e),
        _ => Ok((out, file_certificate)),
    }
}
