//! `nse-check certify` (issue #6). The tests that solve SDPs need `--features sdp`.

use nalgebra::{DMatrix, DVector};
use nse_check::certify::linear::{
    linear_rate, lq_equilibrium, simulate_continuous, spectral_abscissa,
};
use nse_check::certify::lmi::LqSystem;
use nse_check::network::Digraph;

mod common;
use common::continuous::lq_game;

/// A strongly connected digraph: the ring i hears i−1, plus i hears i+2 for even i.
#[cfg_attr(not(feature = "sdp"), allow(dead_code))]
fn ring_with_chords(n: usize) -> Digraph {
    let a = DMatrix::from_fn(n, n, |i, j| {
        let ring = j == (i + n - 1) % n;
        let chord = n > 3 && i % 2 == 0 && j == (i + 2) % n && j != i;
        if ring || chord {
            1.0
        } else {
            0.0
        }
    });
    Digraph::from_adjacency(a).unwrap()
}

/// A game whose gradient play is strongly rotational: with α = β = 0.5 the linearised loop
/// has an eigenvalue with Re λ ≈ +0.30; the box keeps the oscillation bounded.
fn oscillating() -> (DMatrix<f64>, DVector<f64>, Digraph, f64, f64) {
    let m = DMatrix::from_row_slice(2, 2, &[0.2, 3.0, -3.0, 0.2]);
    let x_star = DVector::from_element(2, 5.0);
    let b = -(&m * &x_star);
    let g = Digraph::from_adjacency(DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 1.0, 0.0])).unwrap();
    (m, b, g, 0.5, 0.5)
}

#[test]
fn the_oscillating_case_oscillates() {
    let (m, b, g, alpha, beta) = oscillating();
    let sys = LqSystem::new(m.clone(), &g, alpha, beta);
    let rate = linear_rate(&sys, &DVector::from_element(2, 1.0)).unwrap();
    assert!(rate < 0.0, "linearised loop must be unstable, rate {rate}");
    let game = lq_game(&m, &b, 0.0, 10.0);
    let (x_star, res) = lq_equilibrium(&game, &m, &b).unwrap();
    assert!(res < 1e-9);
    let traj = simulate_continuous(
        &game,
        &sys,
        &b,
        &x_star,
        &[6.0, 4.0],
        &[vec![5.0, 5.0], vec![5.0, 5.0]],
        200.0,
        0.005,
    );
    // sustained: in the last quarter the error is still of order one
    let late = traj[traj.len() * 3 / 4..]
        .iter()
        .map(|p| p.1)
        .fold(0.0, f64::max);
    assert!(late > 0.5, "late error {late}");
}

#[test]
fn spectral_abscissa_of_a_known_matrix() {
    let a = DMatrix::from_row_slice(3, 3, &[-1.0, 4.0, 0.0, -4.0, -1.0, 0.0, 0.0, 0.0, -0.2]);
    assert!((spectral_abscissa(&a).unwrap() + 0.2).abs() < 1e-10);
}

#[cfg(feature = "sdp")]
mod with_sdp {
    use super::*;
    use crate::common::continuous::assert_under_envelope;
    use nse_check::audit::certify::{certify, CertifyOptions};
    use nse_check::certify::linear::observed_rate;
    use nse_check::certify::lmi::{ProjectionModel, WStructure};
    use nse_check::certify::{best_rate, CertProblem, CertifyMode};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::path::Path;

    fn example() -> nse_check::config::Problem {
        nse_check::config::Problem::from_path(Path::new("examples/spectrum_access.toml")).unwrap()
    }

    fn k_delta(n: usize) -> Vec<f64> {
        vec![(1.075f64.ln() - 0.05f64.ln()) / 1.0; n]
    }

    /// Acceptance: the paper's α = 0.14, β = 1.5 (outside Theorem 1) certified in continuous
    /// mode, never above the linearised or the simulated rate.
    #[test]
    fn example_continuous_is_certified_where_theorem_1_is_not() {
        let p = example();
        let opts = CertifyOptions {
            mode: CertifyMode::Continuous,
            bisection_steps: 8,
            ..Default::default()
        };
        let r = certify(&p, &opts).unwrap();
        assert!(r.verified, "{:?}", r.rate_result.evidence);
        let rate = r.rate.unwrap();
        let lin = r.comparison.linearised_rate.unwrap();
        let sim = r.comparison.simulated_continuous_rate.unwrap();
        assert!(rate > 0.02, "rate {rate}");
        assert!(rate <= lin * (1.0 + 1e-9), "rate {rate} > linearised {lin}");
        assert!(rate <= sim + 1e-3, "rate {rate} > simulated {sim}");
        assert_eq!(r.comparison.theorem1_admissible, Some(false));
        // nor does the corrected theorem hold there: no rate, and the reason says so
        assert_eq!(r.comparison.theorem1_corrected_rate, None);
        let why = r.comparison.theorem1_corrected_reason.as_deref().unwrap();
        assert!(why.contains("does not hold"), "{why}");
        assert!(r.time_to_epsilon.unwrap() > 0.0);
        assert_eq!(r.exit_code(), 0);
    }

    /// Event mode (the trigger checked every check_period = 0.025): the σ scale is consistent
    /// with the verdict on the configured σ_i.
    #[test]
    fn example_event_mode_reports_a_consistent_sigma_scale() {
        let p = example();
        let r = certify(
            &p,
            &CertifyOptions {
                bisection_steps: 4,
                period_search: false,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(r.sampled.as_ref().unwrap().check_period, 0.025);
        let s = r.sigma_scale_max.expect("some scale of sigma certifies");
        let configured = r.sigma_configured_certified.unwrap();
        assert!(s > 0.0);
        assert_eq!(configured, s >= 1.0, "s_max {s}, configured {configured}");
        assert_eq!(configured, r.verified);
    }

    /// The reported σ scale is a verified certificate itself (lo of the search, never the
    /// failing end of the bracket): solved again from scratch at σ_i · s_max and γ = 0 (the
    /// event law checked every 0.025, the same clock segments), it verifies. (The σ search
    /// reuses best_rate's γ = 0 verdict at s = 1.)
    #[test]
    fn reported_sigma_scale_is_itself_verified() {
        use nse_check::certify::{attempt, cert_problem};
        use nse_check::game::PseudoGradient;
        let p = example();
        let r = certify(
            &p,
            &CertifyOptions {
                bisection_steps: 0,
                period_search: false,
                ..Default::default()
            },
        )
        .unwrap();
        let s = r.sigma_scale_max.expect("some scale of sigma certifies");
        assert!(s < 1.0 && r.sigma_configured_certified == Some(false));
        let (m, _) = p.game.cost.affine().unwrap();
        let alg = &p.algorithm;
        let cp = cert_problem(
            &p,
            &m,
            alg.alpha,
            alg.beta,
            CertifyMode::Event,
            s,
            WStructure::Star,
            0.025,
            r.clock_segments.unwrap(),
        );
        let ev = attempt(&cp, 0.0).unwrap();
        assert!(ev.verified, "{:?}", ev.failure);
        assert!((1..=2).contains(&ev.solver_runs));
    }

    /// The searches run two SDPs at a time, but which probes a round solves depends only on
    /// earlier outcomes: the same certificate comes out with one thread as with two, and twice
    /// in a row (bit for bit). Periodic mode with the h_max search; event mode (σ_i scaled to
    /// be certifiable) with the rate and σ searches.
    #[test]
    fn results_do_not_depend_on_threads_or_timing() {
        let key = |r: &nse_check::audit::CertifyReport| {
            (
                r.rate.map(f64::to_bits),
                r.sigma_scale_max.map(f64::to_bits),
                r.rate_result.sdp_solves,
                r.sigma_scale_solves,
                r.sampled.as_ref().and_then(|s| s.h_max).map(f64::to_bits),
                r.sampled.as_ref().map(|s| s.h_search_solves),
            )
        };
        let periodic = (
            example(),
            CertifyOptions {
                mode: CertifyMode::Periodic,
                bisection_steps: 4,
                ..Default::default()
            },
        );
        let text = std::fs::read_to_string("examples/spectrum_access.toml")
            .unwrap()
            .replace("sigma = \"0.8/d_in\"", "sigma = \"0.04/d_in\"");
        let event = (
            nse_check::config::Problem::from_toml_str(&text).unwrap(),
            CertifyOptions {
                bisection_steps: 3,
                period_search: false,
                ..Default::default()
            },
        );
        for (p, opts) in [periodic, event] {
            let two = certify(&p, &opts).unwrap();
            let again = certify(&p, &opts).unwrap();
            let one = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap()
                .install(|| certify(&p, &opts).unwrap());
            assert_eq!(key(&two), key(&again));
            assert_eq!(key(&two), key(&one));
            assert!(two.verified, "{:?}", two.rate_result.evidence);
            match opts.mode {
                CertifyMode::Periodic => assert!(two.sampled.unwrap().h_search_solves > 0),
                _ => assert!(two.sigma_scale_solves.unwrap() > 0),
            }
        }
    }

    /// An extended certificate is the solver's point re-checked at a larger γ: it verifies
    /// there from scratch, and proves more than the margin of the point at its own γ.
    #[test]
    fn extended_certificate_verifies_at_the_larger_rate() {
        use nse_check::certify::search::extend_rate;
        use nse_check::certify::{attempt_with_point, proved_rate, verify_solution};
        let p = example();
        let (m, _) = nse_check::game::PseudoGradient::affine(&p.game.cost).unwrap();
        let alg = &p.algorithm;
        let sys = LqSystem::new(m, &p.network, alg.alpha, alg.beta);
        let cp = CertProblem::new(sys, WStructure::Star, None, alg.eta, k_delta(5));
        let out = attempt_with_point(&cp, 0.0).unwrap();
        assert!(out.evidence.verified, "{:?}", out.evidence.failure);
        let margin_rate = proved_rate(&cp, &out.evidence);
        let ext = extend_rate(&cp, &out.x, out.evidence.clone());
        assert!(ext.verified);
        assert_eq!(ext.solved_at_gamma, 0.0);
        assert!(ext.gamma > margin_rate, "{} vs {margin_rate}", ext.gamma);
        assert!(verify_solution(&cp, &out.x, ext.gamma).verified);
        // never above what any certificate can reach
        assert!(ext.gamma < cp.rate_upper_bound());
    }

    /// The text report says how many solver runs the certificate took and what Clarabel's
    /// status means.
    #[test]
    fn report_shows_solver_runs_and_status_in_words() {
        let p = example();
        let r = certify(
            &p,
            &CertifyOptions {
                mode: CertifyMode::Continuous,
                bisection_steps: 3,
                ..Default::default()
            },
        )
        .unwrap();
        let text = nse_check::report::render_certify(&r);
        let ev = r.rate_result.evidence.as_ref().unwrap();
        let runs = format!(
            "{} solver run{}",
            ev.solver_runs,
            if ev.solver_runs == 1 { "" } else { "s" }
        );
        assert!(text.contains(&runs), "{text}");
        assert!(text.contains("solver: Clarabel "), "{text}");
        if ev.solver_status.name() == "stopped_at_feasible_iterate" {
            assert!(
                text.contains("first iterate feasible enough to be checked"),
                "{text}"
            );
        }
    }

    /// With no constraint active (w = v) and continuous communication, the certificate is the
    /// Lyapunov inequality of the linear loop, so bisection must approach −(spectral abscissa):
    /// within 2 % with a full W (12 bisection steps resolve 0.025 %).
    #[test]
    fn unconstrained_certified_rate_approaches_the_spectral_abscissa() {
        for (n, seed) in [(2usize, 1u64), (3, 2)] {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let m = DMatrix::from_fn(n, n, |i, j| {
                if i == j {
                    1.0 + rng.random::<f64>()
                } else {
                    0.6 * (rng.random::<f64>() - 0.5)
                }
            });
            let g = ring_with_chords(n);
            let sys = LqSystem::new(m, &g, 0.3, 2.0);
            let lin = linear_rate(&sys, &DVector::from_element(n, 1.0)).unwrap();
            let mut cp = CertProblem::new(sys, WStructure::Full, None, 10.0, k_delta(n));
            cp.projection = ProjectionModel::Identity;
            let r = best_rate(&cp, 12).unwrap();
            let rate = r.rate.expect("the stable linear loop certifies");
            assert!(rate <= lin * (1.0 + 1e-9), "N = {n}: {rate} > {lin}");
            assert!(rate >= 0.98 * lin, "N = {n}: {rate} vs abscissa rate {lin}");
        }
    }

    /// An unstable linearised loop (sustained oscillation) is never certified, in either mode.
    #[test]
    fn sustained_oscillation_never_certifies() {
        let (m, _b, g, alpha, beta) = oscillating();
        for sigma in [None, Some(vec![0.1, 0.1])] {
            for structure in [WStructure::Star, WStructure::Full] {
                let sys = LqSystem::new(m.clone(), &g, alpha, beta);
                let cp = CertProblem::new(sys, structure, sigma.clone(), 10.0, k_delta(2));
                let r = best_rate(&cp, 6).unwrap();
                assert!(r.rate.is_none(), "certified {:?}", r.rate);
                assert!(!r.evidence.unwrap().verified);
            }
        }
    }

    /// On random small games with box constraints a verified rate never exceeds the decay seen
    /// in simulation (own RK4 of the continuous-mode algorithm; the event-triggered simulator of
    /// issue #4 is not used), and the whole trajectory respects the certified envelope
    /// ‖z(t)‖ ≤ √(λ_max(W)/λ_min(W)) ‖z(0)‖ e^{−γt}. The digraphs are drawn by
    /// [`nse_check::testing::strongly_connected_digraphs`] (every shape, weighted or not), so
    /// digraphs without a Hamiltonian cycle (a bidirectional star on 3 players) are among them.
    #[test]
    fn random_cases_verified_rate_never_exceeds_simulated_decay() {
        use proptest::strategy::{Strategy, ValueTree};
        use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
        let mut rng = ChaCha8Rng::seed_from_u64(2024);
        // a fixed seed: the same 8 digraphs every run, 3 of the 4 on 3 players without a
        // Hamiltonian cycle
        let mut runner = TestRunner::new_with_rng(
            Config::default(),
            TestRng::from_seed(RngAlgorithm::ChaCha, &[5; 32]),
        );
        let mut verified_cases = 0;
        let mut non_hamiltonian = 0;
        for case in 0..8 {
            let n = 2 + case % 2;
            let m = DMatrix::from_fn(n, n, |i, j| {
                if i == j {
                    0.8 + rng.random::<f64>()
                } else {
                    rng.random::<f64>() - 0.5
                }
            });
            // NE near or on the box boundary in some coordinates
            let target = DVector::from_fn(n, |_, _| -2.0 + 14.0 * rng.random::<f64>());
            let b = -(&m * &target);
            let alpha = 0.05 + 0.5 * rng.random::<f64>();
            let beta = 0.5 + 2.5 * rng.random::<f64>();
            let g = nse_check::testing::strongly_connected_digraphs(n..=n)
                .new_tree(&mut runner)
                .expect("a digraph")
                .current();
            if !hamiltonian(&g) {
                non_hamiltonian += 1;
            }
            let game = lq_game(&m, &b, 0.0, 10.0);
            let sys = LqSystem::new(m.clone(), &g, alpha, beta);
            let cp = CertProblem::new(sys.clone(), WStructure::Star, None, 10.0, k_delta(n));
            let r = best_rate(&cp, 8).unwrap();
            let Some(rate) = r.rate else { continue };
            verified_cases += 1;
            let ev = r.evidence.unwrap();
            let envelope = nse_check::certify::decay_constant(&cp, &ev, rate, 0.0).unwrap();
            let (x_star, _) = lq_equilibrium(&game, &m, &b).unwrap();
            let horizon = (30.0 / rate).min(3000.0);
            let trajectories = assert_under_envelope(
                &game,
                &sys,
                &b,
                &x_star,
                (rate, envelope),
                horizon,
                3,
                &mut rng,
                case,
            );
            for traj in trajectories {
                let z0 = traj[0].1;
                if let Some(seen) = observed_rate(&traj, 1e-8 * z0) {
                    assert!(
                        rate <= seen + 1e-3,
                        "case {case}: certified {rate} > simulated {seen}"
                    );
                }
            }
        }
        assert!(
            verified_cases >= 3,
            "only {verified_cases} of 8 cases certified"
        );
        assert!(
            non_hamiltonian >= 1,
            "no digraph without a Hamiltonian cycle among the 8"
        );
    }

    /// `certify --grid` in event mode shows the σ scale of every cell (issue #12): the
    /// configured cell is the headline's certificate (the same numbers), and any other cell is
    /// what `certify` itself reports at that α, β (the same searches, bit for bit), so the grid
    /// is no second, weaker computation. A 2-player game keeps the 25 σ searches short.
    #[test]
    fn event_grid_shows_the_sigma_scale_of_every_cell() {
        let text = |alpha: f64, beta: f64| {
            format!(
                "[game]\nlower = -2.0\nupper = 2.0\n[game.cost]\nmodel = \"linear_quadratic\"\n\
                 matrix = [[2.0, 0.5], [0.5, 2.0]]\noffset = [1.0, -1.0]\n[graph]\n\
                 edges = [[1, 2], [2, 1]]\n[algorithm]\nalpha = {alpha:?}\nbeta = {beta:?}\n\
                 sigma = 0.05\neta = 1.0\nkappa = 1.1\nc = 1.0\na = 0.1\n[simulation]\n\
                 x0 = [1.0, -1.0]\nhorizon = 5.0\nstep = 0.01\ncheck_period = 0.05\nruns = 1\n"
            )
        };
        let opts = |grid: bool| CertifyOptions {
            grid,
            bisection_steps: 3,
            period_search: false,
            simulations: false,
            ..Default::default()
        };
        let problem = |a, b| nse_check::config::Problem::from_toml_str(&text(a, b)).unwrap();
        let r = certify(&problem(0.2, 2.0), &opts(true)).unwrap();
        let grid = r.grid.as_ref().unwrap();
        assert_eq!(grid.len(), 25);
        let centre = &grid[12];
        assert_eq!((centre.alpha, centre.beta), (0.2, 2.0));
        assert_eq!(centre.rate, r.rate);
        assert_eq!(centre.sigma_scale, r.sigma_scale_max);
        assert!(
            grid.iter().filter(|c| c.sigma_scale.is_some()).count() >= 5,
            "{grid:?}"
        );
        // rows α·(1/4 … 4), columns β·(1/4 … 4): cell 7 is (α/2, 2β), cell 16 (2α, β/2)
        for k in [7, 16] {
            let c = &grid[k];
            let alone = certify(&problem(c.alpha, c.beta), &opts(false)).unwrap();
            assert_eq!(c.rate, alone.rate, "cell {k}");
            assert_eq!(c.sigma_scale, alone.sigma_scale_max, "cell {k}");
        }
        let report = nse_check::report::render_certify(&r);
        assert!(report.contains("Largest certified sigma scale"), "{report}");
        // continuous mode has no σ scale
        let c = certify(
            &problem(0.2, 2.0),
            &CertifyOptions {
                mode: CertifyMode::Continuous,
                ..opts(true)
            },
        )
        .unwrap();
        assert!(c.grid.unwrap().iter().all(|c| c.sigma_scale.is_none()));
    }

    /// A directed cycle through every node (brute force over orders: N ≤ 3 here).
    fn hamiltonian(g: &Digraph) -> bool {
        let n = g.players();
        let a = g.adjacency();
        let mut order: Vec<usize> = (0..n).collect();
        let closes = |o: &[usize]| (0..n).all(|k| a[(o[(k + 1) % n], o[k])] > 0.0);
        permutations(&mut order, 1, &closes)
    }

    fn permutations(o: &mut Vec<usize>, k: usize, closes: &dyn Fn(&[usize]) -> bool) -> bool {
        if k == o.len() {
            return closes(o);
        }
        for j in k..o.len() {
            o.swap(k, j);
            if permutations(o, k + 1, closes) {
                return true;
            }
            o.swap(k, j);
        }
        false
    }
}
