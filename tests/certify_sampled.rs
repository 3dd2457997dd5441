//! `nse-check certify --mode periodic|event`: certificates of the loop as it is run, the
//! trigger checked every h (proofs/certify.md §8). Needs `--features sdp`.
#![cfg(feature = "sdp")]

use nalgebra::{DMatrix, DVector};
use nse_check::audit::certify::{certify, CertifyOptions, CertifyReport};
use nse_check::certify::lmi::{LqSystem, WStructure};
use nse_check::certify::sampled::SampledLaw;
use nse_check::certify::{attempt, CertProblem, CertifyMode};
use nse_check::config::Problem;
use nse_check::game::PseudoGradient;
use nse_check::sampled::spectral_radius;
use std::path::Path;

mod common;

/// A small LQ game with an interior NE x* = (3, 5, 7) in [0, 10]³ on the ring 1 → 2 → 3 → 1
/// with the chord 1 → 3; `check_period` and `trigger` for the simulator.
fn small_game(check_period: f64, trigger: &str) -> Problem {
    small_game_with(check_period, trigger, 2.0)
}

fn small_game_with(check_period: f64, trigger: &str, beta: f64) -> Problem {
    small_game_sigma(check_period, trigger, beta, 0.01)
}

fn small_game_sigma(check_period: f64, trigger: &str, beta: f64, sigma: f64) -> Problem {
    let m = [[2.0, 0.5, 0.3], [0.4, 1.8, -0.2], [0.3, 0.2, 1.6]];
    let x_star = [3.0, 5.0, 7.0];
    let b: Vec<String> = (0..3)
        .map(|i| format!("{}", -(0..3).map(|j| m[i][j] * x_star[j]).sum::<f64>()))
        .collect();
    let rows: Vec<String> = m
        .iter()
        .map(|r| format!("[{}, {}, {}]", r[0], r[1], r[2]))
        .collect();
    // a whole number of checks in the horizon and of steps in a check (the file is refused
    // otherwise)
    let horizon = check_period * (120.0 / check_period).ceil();
    let step = check_period / (check_period / 0.01).ceil();
    let text = format!(
        "[game]\nlower = 0.0\nupper = 10.0\n[game.cost]\nmodel = \"linear_quadratic\"\nmatrix = [{}]\noffset = [{}]\n\
         [graph]\nedges = [[1, 2], [2, 3], [3, 1], [1, 3]]\n\
         [algorithm]\nalpha = 0.2\nbeta = {beta:?}\nsigma = {sigma:?}\neta = 10.0\nkappa = 1.075\nc = 1.0\na = 0.05\n\
         [algorithm.periodic]\nperiod = {check_period}\n\
         [simulation]\nx0 = [10.0, 0.0, 1.0]\nhorizon = {horizon:?}\nstep = {step:?}\ncheck_period = {check_period:?}\nruns = 1\nseed = 1\ntrigger = \"{trigger}\"\n",
        rows.join(", "),
        b.join(", ")
    );
    Problem::from_toml_str(&text).expect("the small game is valid")
}

/// One simulated run of the game `p` whose Nash equilibrium is `x_star`, the trigger checked
/// every `check_period`: the number of checks, the broadcasts over them, and
/// ‖z‖ = ‖(x − x*, y − 1⊗x*)‖ at the recorded times (decimated; the last point is the last check).
struct Run {
    checks: u64,
    broadcasts: u64,
    times: Vec<f64>,
    z: Vec<f64>,
}

fn run_game(p: &Problem, x_star: &DVector<f64>, check_period: f64) -> Run {
    use nse_check::sim::{self, OwnEstimate};
    let n = x_star.len();
    let theorems = nse_check::audit::theorems(p).unwrap();
    let kind = p.simulation.as_ref().unwrap().trigger;
    let setup = sim::setup(p, x_star, &theorems, OwnEstimate::Ode, kind, true).unwrap();
    let mut law = sim::trigger::law_for(kind, &p.algorithm, n);
    let record = sim::dynamics::Record {
        events: false,
        trajectory: true,
    };
    let out = sim::dynamics::run(&setup, law.as_mut(), &mut sim::run_rng(1, 0), record);
    assert!(out.failure.is_none());
    let last = out.times.len() - 1;
    let traj = out.trajectory.unwrap();
    let z = (0..traj.times.len())
        .map(|k| {
            let mut e: f64 = 0.0;
            for i in 0..n {
                e += (traj.x[k][i] - x_star[i]).powi(2);
                for j in 0..n {
                    e += (traj.y[k][i * n + j] - x_star[j]).powi(2);
                }
            }
            e.sqrt()
        })
        .collect();
    Run {
        checks: (out.times[last] / check_period).round() as u64,
        broadcasts: out.cumulative_broadcasts[last],
        times: traj.times,
        z,
    }
}

/// [`run_game`] on the small game (x* = (3, 5, 7)).
fn run_small_game(p: &Problem, check_period: f64) -> Run {
    run_game(p, &DVector::from_vec(vec![3.0, 5.0, 7.0]), check_period)
}

fn example() -> Problem {
    Problem::from_path(Path::new("examples/spectrum_access.toml")).unwrap()
}

/// The verified rate of `r`, asserted to lie in [`rate_min`, the bound of any certificate].
fn verified_rate(r: &CertifyReport, rate_min: f64, case: &str) -> f64 {
    assert!(r.verified, "{case}: {:?}", r.rate_result.evidence);
    let (rate, bound) = (r.rate.unwrap(), r.rate_result.rate_upper_bound);
    assert!(
        rate_min <= rate && rate <= bound * (1.0 + 1e-9),
        "{case}: rate {rate}, floor {rate_min}, bound {bound}"
    );
    rate
}

/// The example with α, β and σ_i = 3.8e-5 (what `bounds` suggests for it), written into its
/// file and validated.
fn example_at(alpha: f64, beta: f64) -> Problem {
    let text = std::fs::read_to_string("examples/spectrum_access.toml").unwrap();
    let edited = text
        .replacen("alpha = 0.14", &format!("alpha = {alpha:?}"), 1)
        .replacen("beta = 1.5", &format!("beta = {beta:?}"), 1)
        .replacen("sigma = \"0.8/d_in\"", "sigma = 3.8e-5", 1);
    let p = Problem::from_toml_str(&edited).unwrap();
    assert_eq!((p.algorithm.alpha, p.algorithm.beta), (alpha, beta));
    p
}

fn system(p: &Problem) -> LqSystem {
    let (m, _) = p.game.cost.affine().unwrap();
    LqSystem::new(m, &p.network, p.algorithm.alpha, p.algorithm.beta)
}

/// The exact limit of the periodic law linearised at an interior x*, computed here on its own
/// (a local copy of what the lifted-map engine computes): with every slope 1, ε̇_x = −α D ỹ
/// depends on the current ỹ (A) and ỹ̇ on the held values (B); A² = 0, so the lifted map is
/// Φ(h) = I + h(A + B) + h²/2·AB, and h_linearised is the first h with ρ(Φ(h)) = 1 (a scan
/// in steps of 0.5 %, then bisection).
fn h_linearised_closed_form(sys: &LqSystem) -> f64 {
    let n = sys.n;
    let nz = n + n * n;
    let full = nse_check::certify::lmi::closed_loop_matrix(sys, &DVector::from_element(n, 1.0));
    let mut a = DMatrix::zeros(nz, nz);
    let mut b = DMatrix::zeros(nz, nz);
    for r in 0..nz {
        for c in 0..nz {
            if r < n {
                a[(r, c)] = full[(r, c)];
            } else {
                b[(r, c)] = full[(r, c)];
            }
        }
    }
    let rho = |h: f64| {
        let phi = DMatrix::identity(nz, nz) + (&a + &b) * h + &a * &b * (h * h / 2.0);
        spectral_radius(&phi).unwrap()
    };
    let mut h = 1e-3;
    while rho(h) < 1.0 {
        h *= 1.005;
        assert!(h < 1e3, "stable at every h");
    }
    let (mut lo, mut hi) = (h / 1.005, h);
    while hi - lo > 1e-9 * hi {
        let mid = 0.5 * (lo + hi);
        if rho(mid) < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

fn k_delta(n: usize) -> Vec<f64> {
    vec![1.075f64.ln() - 0.05f64.ln(); n]
}

/// A periodic certificate verifies at a small h; above the exact limit of the linearised loop
/// nothing verifies, with any number of clock segments, nor in event mode (whose admissible
/// behaviours include broadcasting at every check).
#[test]
fn periodic_certificates_verify_at_small_h_and_never_above_h_linearised() {
    for p in [small_game(0.05, "continuous"), example()] {
        let sys = system(&p);
        let n = sys.n;
        let h_lin = h_linearised_closed_form(&sys);
        let small = CertProblem::sampled(
            sys.clone(),
            WStructure::Star,
            h_lin / 16.0,
            SampledLaw::Periodic,
            10.0,
            k_delta(n),
        );
        let ev = attempt(&small, 0.0).unwrap();
        assert!(ev.verified, "h = {}: {:?}", h_lin / 16.0, ev.failure);
        assert!(ev.blocks.iter().all(|b| b.verified));
        for h in [1.02 * h_lin, 1.5 * h_lin] {
            for segments in [1, 3] {
                let cp = CertProblem::sampled_with_segments(
                    sys.clone(),
                    WStructure::Star,
                    h,
                    SampledLaw::Periodic,
                    10.0,
                    k_delta(n),
                    segments,
                );
                let ev = attempt(&cp, 0.0).unwrap();
                assert!(!ev.verified, "periodic, h = {h} > h_lin = {h_lin} verified");
                assert!(cp.rate_upper_bound() <= 0.0, "h = {h}");
            }
            let ev_cp = CertProblem::sampled(
                sys.clone(),
                WStructure::Star,
                h,
                SampledLaw::Event(nse_check::certify::lmi::EventData {
                    sigma: vec![1e-4; n],
                }),
                10.0,
                k_delta(n),
            );
            assert!(!attempt(&ev_cp, 0.0).unwrap().verified, "event, h = {h}");
        }
    }
}

/// The whole `certify --mode periodic`: the h_max it reports is verified and stays below the
/// exact limit (the local closed form, and the report's h_linearised once it is computed);
/// on the example it is at least half of it (proofs/certify.md §8.6).
#[test]
fn h_max_is_verified_and_below_h_linearised() {
    for (p, name) in [
        (small_game(0.05, "continuous"), "small"),
        (example(), "example"),
    ] {
        let r = certify(
            &p,
            &CertifyOptions {
                mode: CertifyMode::Periodic,
                bisection_steps: 3,
                ..Default::default()
            },
        )
        .unwrap();
        let s = r.sampled.as_ref().unwrap();
        assert!(s.verified_at_check_period, "{name}");
        let h_max = s.h_max.expect("some h verifies");
        let h_lin = h_linearised_closed_form(&system(&p));
        assert!(h_max <= h_lin, "{name}: h_max {h_max} > h_lin {h_lin}");
        if let Some(reported) = s.h_linearised {
            assert!(
                h_max <= reported,
                "{name}: h_max {h_max} > reported {reported}"
            );
            assert!(
                (reported - h_lin).abs() <= 1e-3 * h_lin,
                "{name}: {reported} vs {h_lin}"
            );
        } else {
            assert!(!s.null_reasons.get("h_linearised").unwrap().is_empty());
        }
        let ev = s
            .h_max_evidence
            .as_ref()
            .expect("h_max is above the check period");
        assert!(ev.verified && ev.check_period == Some(h_max));
        if name == "example" {
            assert!(h_max >= 0.5 * h_lin, "h_max / h_lin = {}", h_max / h_lin);
        }
    }
}

/// Event mode at the example's check period (0.025): the configured σ_i = 0.8/d_i do not
/// verify; σ_i = 0.04/d_i do, with a rate below the periodic upper bound and every block
/// (both clock ends, the jump with its S-procedure) proved.
#[test]
fn event_mode_at_the_examples_check_period() {
    let text = std::fs::read_to_string("examples/spectrum_access.toml")
        .unwrap()
        .replace("sigma = \"0.8/d_in\"", "sigma = \"0.04/d_in\"");
    let p = Problem::from_toml_str(&text).unwrap();
    let opts = CertifyOptions {
        bisection_steps: 3,
        sigma_scale: false,
        period_search: false,
        ..Default::default()
    };
    let r = certify(&p, &opts).unwrap();
    assert!(r.verified, "{:?}", r.rate_result.evidence);
    let s = r.sampled.as_ref().unwrap();
    assert_eq!((s.law.name(), s.check_period), ("event", 0.025));
    assert!(s.verified_at_check_period);
    let rate = r.rate.unwrap();
    assert!(rate > 0.0 && rate <= r.rate_result.rate_upper_bound);
    let ev = r.rate_result.evidence.as_ref().unwrap();
    assert!(ev.blocks.iter().all(|b| b.verified));
    assert!(ev.blocks.iter().any(|b| b.claim.starts_with("jump")));
    assert!(ev.zeta.is_some() && ev.tau_k_max.unwrap() > 0.0);
    assert!(r.covers.contains("every h = 0.025") && r.covers.contains("y_ii driven by consensus"));
    let configured = certify(&example(), &opts).unwrap();
    assert!(!configured.verified);
    assert_eq!(configured.exit_code(), 1);
}

/// The simulator (periodic law: `continuous` broadcasts at every check, `periodic` with
/// period = check_period) run at the verified h_max of the small game stays under the certified
/// envelope ‖z(t)‖ ≤ √(λ_max(P(0))/λ_min(P)) ‖z(0)‖ e^{−γt} at every check, and converges.
#[test]
fn simulation_at_h_max_stays_under_the_certified_envelope() {
    let r = certify(
        &small_game(0.05, "continuous"),
        &CertifyOptions {
            mode: CertifyMode::Periodic,
            bisection_steps: 2,
            ..Default::default()
        },
    )
    .unwrap();
    let s = r.sampled.unwrap();
    let h_max = s.h_max.unwrap();
    let ev = s.h_max_evidence.unwrap();
    let rate = s.h_max_rate.unwrap();
    assert!(rate > 0.0);
    // and at h_max/2 the best rate the search verifies (a sharper envelope)
    let half = h_max / 2.0;
    let p = small_game(half, "continuous");
    let cp = CertProblem::sampled(
        system(&p),
        WStructure::Star,
        half,
        SampledLaw::Periodic,
        10.0,
        k_delta(3),
    );
    let best = nse_check::certify::best_rate(&cp, 6).unwrap();
    let cases = [
        (h_max, ev, rate),
        (half, best.evidence.unwrap(), best.rate.unwrap()),
    ];
    for (h, ev, rate) in cases {
        simulate_under_envelope(h, &ev, rate, 1.0, 2.0);
    }
}

/// The block certificate of the periodic law (proofs/certify.md §10, `--structure block`) on
/// the small game at β = 10: verified at h = 0.004 and at its own h_max, with rates below the
/// periodic loops' bound, and the simulator (periodic law) stays under its envelope
/// ‖z(t)‖ ≤ √(c λ_max(W(0))/λ_min(W)) ‖z(0)‖ e^{−γt} (c the gain between z and the block
/// certificate's state ζ) at every check.
#[test]
fn block_certificate_of_the_periodic_law_holds_along_simulations() {
    let beta = 10.0;
    let h = 0.004;
    let r = certify(
        &small_game_with(h, "continuous", beta),
        &CertifyOptions {
            mode: CertifyMode::Periodic,
            structure: WStructure::Block,
            bisection_steps: 4,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(r.structure, WStructure::Block);
    assert!(r.verified, "{:?}", r.rate_result.evidence);
    let rate = r.rate.unwrap();
    assert!(rate <= r.rate_result.rate_upper_bound * (1.0 + 1e-9));
    let s = r.sampled.as_ref().unwrap();
    let (h_max, h_lin) = (s.h_max.unwrap(), s.h_linearised.unwrap());
    assert!(
        h <= h_max && h_max <= h_lin,
        "h_max {h_max}, h_linearised {h_lin}"
    );
    let p = small_game_with(h, "continuous", beta);
    let (m, _) = p.game.cost.affine().unwrap();
    let sys = LqSystem::new(m, &p.network, 0.2, beta);
    let cp = CertProblem::sampled_block(sys, h, 1, 10.0, k_delta(3));
    let ev = r.rate_result.evidence.clone().unwrap();
    simulate_under_envelope(h, &ev, rate, cp.envelope_gain(), beta);
    let cp_max = CertProblem::sampled_block(
        system(&small_game_with(h_max, "continuous", beta)),
        h_max,
        2,
        10.0,
        k_delta(3),
    );
    simulate_under_envelope(
        h_max,
        &s.h_max_evidence.clone().unwrap(),
        s.h_max_rate.unwrap(),
        cp_max.envelope_gain(),
        beta,
    );
}

/// The block certificates at large β and short check periods (proofs/certify.md §10, "Clock
/// variables"): on the example with β = 9900, α = 0.01 and checks every 4e-7, with β = 100,
/// α = 1e-4 every 4e-5, and with β = 10, α = 1e-4 every 4e-4, the periodic block certificate
/// verifies a rate within the periodic loops' bound. On the node values of P_X alone (before
/// the clock variables) the first two ended NOT VERIFIED: Clarabel stopped with NumericalError
/// at γ = 0.
#[test]
fn block_certificates_at_short_check_periods_and_large_beta_verify() {
    // (on the node values the third gave 9.62e-5, against 1.11e-4 on the clock variables,
    // taken first there: α·h = 4e-8 < CLOCK_VARIABLES_BELOW). With the jump cones posed once
    // more at J = 1e4, 1e6 and 1e2 (α·h < JUMP_RESCALE_BELOW): 0.011073 (0.01002 with J = 1 alone),
    // 1.1235e-4 (9.42e-5), 1.1240e-4 (1.111e-4), and the last two rows, NOT VERIFIED with
    // J = 1 alone, 1.0878e-4 and 1.0872e-4 (the loops' bound is 1.131e-4 at α = 1e-4)
    for (beta, alpha, h, rate_min) in [
        (9900.0, 0.01, 4e-7, 0.0105),
        (100.0, 1e-4, 4e-5, 1.1e-4),
        (10.0, 1e-4, 4e-4, 1.1e-4),
        (300.0, 1e-4, 4e-6, 1.05e-4),
        (9900.0, 1e-4, 4e-7, 1.05e-4),
    ] {
        let p = example_at(alpha, beta);
        let r = certify(
            &p,
            &CertifyOptions {
                mode: CertifyMode::Periodic,
                structure: WStructure::Block,
                bisection_steps: 4,
                check_period: Some(h),
                period_search: false,
                simulations: false,
                ..Default::default()
            },
        )
        .unwrap();
        verified_rate(&r, rate_min, &format!("β = {beta}, h = {h}"));
    }
}

/// The event block certificate at β = 100, α = 1e-4, h = 4e-5, σ_i = 3.8e-5 (α·h = 4e-9):
/// rate 1.0524e-4 and σ scale 9.34 measured with `--steps 4` (5.95e-5 and 1.64 with the jump
/// cones at J = 1 alone), below the periodic loops' bound 1.131e-4.
#[test]
fn the_event_block_certificate_at_a_tiny_alpha_h() {
    let p = example_at(1e-4, 100.0);
    let r = certify(
        &p,
        &CertifyOptions {
            mode: CertifyMode::Event,
            structure: WStructure::Block,
            bisection_steps: 4,
            check_period: Some(4e-5),
            period_search: false,
            simulations: false,
            ..Default::default()
        },
    )
    .unwrap();
    verified_rate(&r, 1e-4, "event, β = 100");
    let scale = r.sigma_scale_max.unwrap();
    assert!(scale >= 5.0, "σ scale {scale}");
}

/// The corrected theorem's own parameters on the example (what `bounds` suggests for it: β =
/// 9900, α = 1e-4, σ_i = 3.8e-5, checks every 4e-7), α·h = 4e-11: the periodic block certificate
/// verifies (before the jump cones' rescaling, `CertProblem::jump_scales`, Clarabel stopped at
/// γ = 0 with AlmostPrimalInfeasible or a numerical error and nothing was certified), at the
/// sampled theorem's rate for ‖z‖ to within 5 % (measured 1.0872e-4 against 1.0889e-4, upper
/// bound 1.131e-4), and the configured h is inside the verified periods (h_max ≥ h: a
/// certificate of a γ > 0 probe counts at γ = 0 when that probe failed).
#[test]
fn the_corrected_theorem_s_own_parameters_get_a_periodic_block_certificate() {
    let p = example_at(1e-4, 9900.0);
    let h = 4e-7;
    let r = certify(
        &p,
        &CertifyOptions {
            mode: CertifyMode::Periodic,
            structure: WStructure::Block,
            check_period: Some(h),
            simulations: false,
            ..Default::default()
        },
    )
    .unwrap();
    let theorem = r.comparison.theorem1_corrected_rate.unwrap();
    verified_rate(
        &r,
        0.95 * theorem,
        &format!("corrected theorem's rate {theorem}"),
    );
    let sampled = r.sampled.unwrap();
    assert!(sampled.verified_at_check_period);
    let h_max = sampled.h_max.unwrap();
    assert!(
        h_max >= h,
        "h_max {h_max} below the verified check period {h}"
    );
}

/// The block certificate of the event law (proofs/certify.md §11, `--structure block --mode
/// event`) on the small game at β = 10, h = 0.004 and σ_i = 10⁻⁴: verified, below the periodic
/// loops' bound, and the simulator's event laws (`stochastic`, `static`, checked every h) stay
/// under its envelope ‖z(t)‖² ≤ c (λ_max(W(0)) ‖z(0)‖² + ζ_h Σ δ_i(0)) / λ_min(W) · e^{−2γt} at
/// every check while they stay silent at some checks (so the S-procedure's case is exercised).
#[test]
fn block_certificate_of_the_event_law_holds_along_simulations() {
    let (beta, h, sigma) = (10.0, 0.004, 1e-4);
    let p = small_game_sigma(h, "stochastic", beta, sigma);
    let r = certify(
        &p,
        &CertifyOptions {
            mode: CertifyMode::Event,
            structure: WStructure::Block,
            bisection_steps: 4,
            period_search: false,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(r.structure, WStructure::Block);
    assert!(r.verified, "{:?}", r.rate_result.evidence);
    let rate = r.rate.unwrap();
    assert!(rate > 0.0 && rate <= r.rate_result.rate_upper_bound * (1.0 + 1e-9));
    let ev = r.rate_result.evidence.clone().unwrap();
    assert!(ev.verified && ev.check_period == Some(h));
    assert!(ev.blocks.iter().all(|b| b.verified));
    let cp = CertProblem::sampled_block_event(system(&p), h, 1, vec![sigma; 3], 10.0, k_delta(3));
    let zeta = cp.zeta_at(ev.tau_k_max, rate).unwrap();
    assert!(zeta > 0.0);
    let delta_sum0 = 3.0 * p.algorithm.delta0;
    for trigger in ["stochastic", "static"] {
        let run = run_small_game(&small_game_sigma(h, trigger, beta, sigma), h);
        let (checks, sent, z) = (run.checks, run.broadcasts, &run.z);
        assert!(sent < 3 * checks, "{trigger}: silent at no check");
        let z0 = z[0];
        let v0 = cp.envelope_gain() * (ev.lambda_max_w_bound * z0 * z0 + zeta * delta_sum0);
        let mut worst: f64 = 0.0;
        for (k, &t) in run.times.iter().enumerate() {
            let bound = (v0 / ev.w_margin_proved).sqrt() * (-rate * t).exp() * (1.0 + 1e-6);
            assert!(z[k] <= bound, "{trigger}: ‖z({t})‖ = {} > {bound}", z[k]);
            worst = worst.max(z[k] / bound);
        }
        eprintln!(
            "{trigger}: rate {rate}, broadcasts {sent} of {}, max ‖z‖/bound {worst}",
            3 * checks
        );
        let end = z.len() - 1;
        assert!(z[end] < 1e-2 * z0, "{trigger}: ‖z(T)‖ = {}", z[end]);
    }
}

fn simulate_under_envelope(
    h_max: f64,
    ev: &nse_check::certify::Evidence,
    rate: f64,
    gain: f64,
    beta: f64,
) {
    assert!(ev.verified && ev.check_period == Some(h_max));
    let envelope = (gain * ev.lambda_max_w_bound / ev.w_margin_proved).sqrt();
    for trigger in ["continuous", "periodic"] {
        let run = run_small_game(&small_game_with(h_max, trigger, beta), h_max);
        // every player broadcasts at every check
        assert_eq!(run.broadcasts, 3 * run.checks, "{trigger}");
        let z = &run.z;
        let z0 = z[0];
        let mut worst: f64 = 0.0;
        for (k, &t) in run.times.iter().enumerate() {
            let bound = envelope * z0 * (-rate * t).exp() * (1.0 + 1e-6) + 1e-9 * z0;
            assert!(z[k] <= bound, "{trigger}: ‖z({t})‖ = {} > {bound}", z[k]);
            worst = worst.max(z[k] / bound);
        }
        eprintln!(
            "{trigger}: h {h_max}, rate {rate}, envelope constant {envelope}, max ‖z‖/bound {worst}"
        );
        let end = z.len() - 1;
        assert!(z[end] < 1e-2 * z0, "{trigger}: ‖z(T)‖ = {}", z[end]);
    }
}

/// Measurement for proofs/certify.md §8.6 (not a check; run with
/// `cargo test --release --features sdp --test certify_sampled -- --ignored --nocapture`):
/// h_max / h_linearised of `certify --mode periodic` on the example's game over five digraphs.
#[test]
#[ignore]
fn measure_h_max_against_h_linearised_on_five_graphs() {
    let graphs = [
        (
            "example (ring + 3 chords)",
            "[[1, 2], [2, 3], [3, 4], [4, 5], [5, 1], [2, 1], [4, 2], [5, 3]]",
        ),
        (
            "hub and spokes (1 <-> every other)",
            "[[1, 2], [2, 1], [1, 3], [3, 1], [1, 4], [4, 1], [1, 5], [5, 1]]",
        ),
        // not certified in any mode, not even the continuous idealisation (star W)
        ("directed ring", "[[1, 2], [2, 3], [3, 4], [4, 5], [5, 1]]"),
        (
            "bidirectional ring",
            "[[1, 2], [2, 3], [3, 4], [4, 5], [5, 1], [2, 1], [3, 2], [4, 3], [5, 4], [1, 5]]",
        ),
        (
            "complete digraph",
            "[[1, 2], [1, 3], [1, 4], [1, 5], [2, 1], [2, 3], [2, 4], [2, 5], [3, 1], [3, 2], [3, 4], [3, 5], [4, 1], [4, 2], [4, 3], [4, 5], [5, 1], [5, 2], [5, 3], [5, 4]]",
        ),
    ];
    let base = std::fs::read_to_string("examples/spectrum_access.toml").unwrap();
    let example_edges = "edges = [[1, 2], [2, 3], [3, 4], [4, 5], [5, 1], [2, 1], [4, 2], [5, 3]]";
    for (name, edges) in graphs {
        let text = base.replace(example_edges, &format!("edges = {edges}"));
        let p = Problem::from_toml_str(&text).unwrap();
        let h_lin = h_linearised_closed_form(&system(&p));
        let started = std::time::Instant::now();
        let r = certify(
            &p,
            &CertifyOptions {
                mode: CertifyMode::Periodic,
                ..Default::default()
            },
        )
        .unwrap();
        let s = r.sampled.unwrap();
        let h_max = s.h_max.unwrap_or(0.0);
        eprintln!(
            "{name}: rate at h = 0.025 {:?}, h_max {h_max:.4}, h_linearised {h_lin:.4}, ratio {:.3}, search top {:?}, {:.1} s",
            r.rate,
            h_max / h_lin,
            s.h_search_upper_bound,
            started.elapsed().as_secs_f64()
        );
    }
}

/// The text of an event-law game: F(x) = M(x − x*) on the box [−20, 20]ᴺ (x* interior), the
/// digraph `g`, η = 10, κ = 1.075, a = 0.05, and one simulated run of `trigger` checked every
/// `h` (step h) over `horizon`.
#[allow(clippy::too_many_arguments)]
fn event_game_text(
    m: &DMatrix<f64>,
    x_star: &DVector<f64>,
    g: &nse_check::network::Digraph,
    (alpha, beta, sigma): (f64, f64, f64),
    x0: &DVector<f64>,
    h: f64,
    horizon: f64,
    trigger: &str,
) -> String {
    let list = |v: &[f64]| {
        let items: Vec<String> = v.iter().map(|x| format!("{x:e}")).collect();
        format!("[{}]", items.join(", "))
    };
    let rows = |a: &DMatrix<f64>| {
        let r: Vec<String> = a
            .row_iter()
            .map(|r| list(&r.iter().copied().collect::<Vec<_>>()))
            .collect();
        format!("[{}]", r.join(", "))
    };
    let b = -(m * x_star);
    let checks = (horizon / h).ceil();
    format!(
        "[game]\nlower = -20.0\nupper = 20.0\n[game.cost]\nmodel = \"linear_quadratic\"\n\
         matrix = {}\noffset = {}\n[graph]\nadjacency = {}\n\
         [algorithm]\nalpha = {alpha:e}\nbeta = {beta:e}\nsigma = {sigma:e}\neta = 10.0\n\
         kappa = 1.075\nc = 1.0\na = 0.05\n\
         [simulation]\nx0 = {}\nhorizon = {:e}\nstep = {h:e}\ncheck_period = {h:e}\nruns = 1\n\
         seed = 1\ntrigger = \"{trigger}\"\n",
        rows(m),
        list(b.as_slice()),
        rows(g.adjacency()),
        list(x0.as_slice()),
        checks * h,
    )
}

/// Soundness of the event law's block certificate (issue #14, proofs/certify.md §11) on 32
/// random games with 2 to 8 players: strongly monotone LQ games with an interior x*, digraphs of
/// every shape from `nse_check::testing`, α ∈ [0.05, 0.35], β ∈ [5, 20], checks every h with
/// βh(2d_max + 1) ∈ [0.05, 0.2] and σ_i ∈ [10⁻⁵, 10⁻⁴]. Where `certify --structure block`
/// verifies, its rate never exceeds the periodic linear loops' rate (slopes 0 and 1, an upper
/// bound of any certificate of the event law, whose admissible behaviours include broadcasting
/// at every check), every block is proved, and the simulator's `stochastic` and `static` laws,
/// checked every h, stay under the certified envelope
/// ‖z(t)‖² ≤ c (λ_max(W(0)) ‖z(0)‖² + ζ_h Σ δ_i(0)) / λ_min(W) · e^{−2γt} at every recorded
/// point. Enough cases must verify, and enough runs must stay silent at some checks, for the
/// property to say something about the S-procedure's case.
#[test]
fn event_block_certificates_are_sound_on_random_games() {
    use proptest::strategy::{Strategy, ValueTree};
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1411);
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[11; 32]),
    );
    let (mut verified, mut runs, mut silent_runs) = (0, 0, 0);
    let mut worst: f64 = 0.0;
    for case in 0..32 {
        let n = 2 + case % 7;
        let m = common::generators::diagonally_dominant_matrix(n, &mut rng);
        let x_star = DVector::from_fn(n, |_, _| 10.0 * rng.random::<f64>() - 5.0);
        let x0 = DVector::from_fn(n, |_, _| 20.0 * rng.random::<f64>() - 10.0);
        let alpha = 0.05 + 0.3 * rng.random::<f64>();
        let beta = 5.0 + 15.0 * rng.random::<f64>();
        let sigma = 10f64.powf(-5.0 + rng.random::<f64>());
        let g = nse_check::testing::strongly_connected_digraphs(n..=n)
            .new_tree(&mut runner)
            .expect("a digraph")
            .current();
        let d_max = g.in_degree().into_iter().fold(0.0, f64::max);
        let h = (0.05 + 0.15 * rng.random::<f64>()) / (beta * (2.0 * d_max + 1.0));
        let params = (alpha, beta, sigma);
        let text = |horizon: f64, trigger: &str| {
            event_game_text(&m, &x_star, &g, params, &x0, h, horizon, trigger)
        };
        let p = Problem::from_toml_str(&text(1.0, "stochastic")).expect("a valid game file");
        let r = certify(
            &p,
            &CertifyOptions {
                mode: CertifyMode::Event,
                structure: WStructure::Block,
                bisection_steps: 4,
                sigma_scale: false,
                period_search: false,
                simulations: false,
                ..Default::default()
            },
        )
        .unwrap();
        let Some(rate) = r.rate else { continue };
        verified += 1;
        let ub = r.rate_result.rate_upper_bound;
        assert!(
            rate > 0.0 && rate <= ub * (1.0 + 1e-9),
            "case {case}: rate {rate} above the periodic loops' {ub}"
        );
        let ev = r.rate_result.evidence.clone().unwrap();
        assert!(ev.verified && ev.check_period == Some(h), "case {case}");
        assert!(ev.blocks.iter().all(|b| b.verified), "case {case}");
        let segments = r.clock_segments.unwrap();
        let cp = CertProblem::sampled_block_event(
            system(&p),
            h,
            segments,
            vec![sigma; n],
            10.0,
            k_delta(n),
        );
        let zeta = cp.zeta_at(ev.tau_k_max, rate).unwrap();
        let delta_sum0 = n as f64 * p.algorithm.delta0;
        // run until the envelope itself is down to 10⁻⁴‖z(0)‖ (‖z(0)‖ ≥ ‖x(0) − x*‖), so that
        // it bites: a rate overstated by 3× leaves runs above it
        let z0_low = (&x0 - &x_star).norm();
        let c_env = (cp.envelope_gain()
            * (ev.lambda_max_w_bound + zeta * delta_sum0 / (z0_low * z0_low))
            / ev.w_margin_proved)
            .sqrt();
        let horizon = ((c_env.ln() + 4.0 * 10f64.ln()) / rate).min(300.0);
        for trigger in ["stochastic", "static"] {
            let run = run_game(
                &Problem::from_toml_str(&text(horizon, trigger)).unwrap(),
                &x_star,
                h,
            );
            runs += 1;
            if run.broadcasts < n as u64 * run.checks {
                silent_runs += 1;
            }
            let z0 = run.z[0];
            let v0 = cp.envelope_gain() * (ev.lambda_max_w_bound * z0 * z0 + zeta * delta_sum0);
            for (k, &t) in run.times.iter().enumerate() {
                let bound = (v0 / ev.w_margin_proved).sqrt() * (-rate * t).exp() * (1.0 + 1e-6);
                assert!(
                    run.z[k] <= bound,
                    "case {case} (N = {n}), {trigger}: ‖z({t})‖ = {} > {bound}",
                    run.z[k]
                );
                worst = worst.max(run.z[k] / bound);
            }
        }
        eprintln!("case {case}: N = {n}, β = {beta:.1}, h = {h:.2e}, σ = {sigma:.1e}: rate {rate:.4} (bound {ub:.4})");
    }
    eprintln!("{verified} of 32 verified; {silent_runs} of {runs} runs silent at some check; max ‖z‖/bound {worst}");
    assert!(verified >= 16, "only {verified} of 32 cases verified");
    assert!(
        2 * silent_runs >= runs,
        "only {silent_runs} of {runs} runs were silent at some check"
    );
}

/// The sampled-data witness of issue #10 (`common::files::SAMPLED_WITNESS`, β = 50,
/// σ_i = 1e-6/d_in) checked every 5e-4, where the corrected theorem with checks every h holds
/// (h_max = 6.25e-4): `certify` in event mode puts the sampled theorem's k_v(h)/2 (its rate for
/// ‖z‖ on the same loop, the same number `bounds` reports as `sampled.k_v`) beside its own
/// rate, and the certified rate is not below it (issue #14: measured 9.76e-4 against 2.73e-4).
#[test]
fn the_corrected_theorem_checked_every_h_is_compared_on_the_same_loop() {
    use nse_check::audit::{bounds, BoundsOptions};
    use nse_check::lyapunov::PStrategy;
    let text = common::files::SAMPLED_WITNESS.replace(
        "seed = 1\n",
        "seed = 1\ncheck_period = 0.0005\nstep = 0.0005\n",
    );
    let p = Problem::from_toml_str(&text).unwrap();
    let b = bounds(&p, &BoundsOptions::new(PStrategy::Lyap, 1e-3).unwrap()).unwrap();
    assert!(b.sampled.holds, "{:?}", b.sampled.reason);
    let k_v_h = b.sampled.k_v.unwrap();
    let r = certify(
        &p,
        &CertifyOptions {
            mode: CertifyMode::Event,
            bisection_steps: 2,
            sigma_scale: false,
            period_search: false,
            simulations: false,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(r.verified, "{:?}", r.rate_result.evidence);
    let theorem = r.comparison.theorem1_corrected_rate.unwrap();
    assert!(
        (theorem - 0.5 * k_v_h).abs() <= 1e-12 * k_v_h,
        "{theorem} against k_v(h)/2 = {}",
        0.5 * k_v_h
    );
    let rate = r.rate.unwrap();
    assert!(
        rate >= theorem,
        "certified {rate} below the theorem's {theorem}"
    );
    // at a check period above the sampled theorem's h_max the comparison says why it is empty
    let slow = certify(
        &Problem::from_toml_str(&text.replace("0.0005", "0.0025")).unwrap(),
        &CertifyOptions {
            mode: CertifyMode::Event,
            bisection_steps: 0,
            sigma_scale: false,
            period_search: false,
            simulations: false,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(slow.comparison.theorem1_corrected_rate, None);
    let why = slow.comparison.theorem1_corrected_reason.unwrap();
    assert!(why.contains("above h_max"), "{why}");
}
