//! `certify --structure block` (issue #14, proofs/certify.md §9): the continuous-mode
//! certificate whose SDP has one 2N × 2N cone. The tests that solve SDPs need `--features sdp`.

#![cfg(feature = "sdp")]

use nalgebra::{DMatrix, DVector};
use nse_check::audit::certify::{certify, CertifyOptions};
use nse_check::certify::linear::lq_equilibrium;
use nse_check::certify::lmi::{LqSystem, WStructure};
use nse_check::certify::{best_rate, CertProblem, CertifyMode};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::process::Command;

mod common;
use common::continuous::{assert_under_envelope, lq_game};

/// A game file: N players, M = diag(1 + U(0, 0.5)) + symmetric U(−1, 1)·0.3/√N, a ring with
/// random chords (probability 2/N), boxes [−10, 10].
fn game_file(n: usize, seed: u64, alpha: f64, beta: f64) -> String {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    let mut m = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        for j in i + 1..n {
            let v = (2.0 * r.random::<f64>() - 1.0) * 0.3 / (n as f64).sqrt();
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
        m[(i, i)] = 1.0 + 0.5 * r.random::<f64>();
    }
    let mut edges: Vec<(usize, usize)> = (0..n).map(|i| (i + 1, (i + 1) % n + 1)).collect();
    for i in 0..n {
        for j in 0..n {
            if i != j && !edges.contains(&(i + 1, j + 1)) && r.random::<f64>() < 2.0 / n as f64 {
                edges.push((i + 1, j + 1));
            }
        }
    }
    let row = |v: &[f64]| {
        format!(
            "[{}]",
            v.iter()
                .map(|x| format!("{x:?}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let offset: Vec<f64> = (0..n).map(|_| 2.0 * r.random::<f64>() - 1.0).collect();
    let x0: Vec<f64> = (0..n).map(|_| 10.0 * r.random::<f64>() - 5.0).collect();
    format!(
        "[game]\nlower = -10.0\nupper = 10.0\n[game.cost]\nmodel = \"linear_quadratic\"\n\
         matrix = [{}]\noffset = {}\n[graph]\nedges = [{}]\n\
         [algorithm]\nalpha = {alpha}\nbeta = {beta}\nsigma = \"0.1/d_in\"\neta = 1.0\n\
         kappa = 1.1\nc = 1.0\na = 0.1\n[simulation]\nx0 = {}\nhorizon = 20.0\nruns = 2\nseed = 1\n",
        m.row_iter()
            .map(|r| row(&r.iter().copied().collect::<Vec<_>>()))
            .collect::<Vec<_>>()
            .join(", "),
        row(&offset),
        edges
            .iter()
            .map(|(a, b)| format!("[{a}, {b}]"))
            .collect::<Vec<_>>()
            .join(", "),
        row(&x0),
    )
}

/// `certify --mode continuous --structure block` without the comparison simulations.
fn continuous_block(p: &nse_check::config::Problem) -> nse_check::audit::certify::CertifyReport {
    let opts = CertifyOptions {
        mode: CertifyMode::Continuous,
        structure: WStructure::Block,
        simulations: false,
        ..Default::default()
    };
    certify(p, &opts).unwrap()
}

/// Soundness on 32 random games with 2 to 8 players (digraphs of every shape from
/// `nse_check::testing`): a verified block rate never exceeds the rate of the slope-0 and
/// slope-1 linear loops (an upper bound of any certificate), never exceeds the star
/// certificate's rate (the block W is a star-pattern W; checked where the star LMI is cheap),
/// and RK4 trajectories of the continuous-mode algorithm stay under the certified envelope
/// ‖z(t)‖ ≤ √(‖W‖/λ_min(W)) ‖z(0)‖ e^{−γt}.
#[test]
fn block_certificates_are_sound_on_random_games() {
    use proptest::strategy::{Strategy, ValueTree};
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[14; 32]),
    );
    let k_delta = |n: usize| vec![1.0; n];
    let (mut verified, mut compared) = (0, 0);
    for case in 0..32 {
        let n = 2 + case % 7;
        let m = common::generators::diagonally_dominant_matrix(n, &mut rng);
        let target = DVector::from_fn(n, |_, _| -2.0 + 14.0 * rng.random::<f64>());
        let b = -(&m * &target);
        let alpha = 0.05 + 0.3 * rng.random::<f64>();
        let beta = 2.0 + 30.0 * rng.random::<f64>();
        let g = nse_check::testing::strongly_connected_digraphs(n..=n)
            .new_tree(&mut runner)
            .expect("a digraph")
            .current();
        let sys = LqSystem::new(m.clone(), &g, alpha, beta);
        let cp = CertProblem::new(sys.clone(), WStructure::Block, None, 10.0, k_delta(n));
        let r = best_rate(&cp, 6).unwrap();
        let Some(rate) = r.rate else { continue };
        verified += 1;
        let ub = cp.rate_upper_bound();
        assert!(
            rate <= ub,
            "case {case}: block rate {rate} > linear loops' {ub}"
        );
        if n <= 4 {
            let star = CertProblem::new(sys.clone(), WStructure::Star, None, 10.0, k_delta(n));
            let s = best_rate(&star, 8).unwrap().rate.unwrap_or(0.0);
            // both searches stop within ub/2^steps of the boundary their solver sees
            assert!(
                rate <= s + ub / 64.0,
                "case {case}: block {rate} > star {s}"
            );
            compared += 1;
        }
        let ev = r.evidence.unwrap();
        let envelope = nse_check::certify::decay_constant(&cp, &ev, rate, 0.0).unwrap();
        let game = lq_game(&m, &b, 0.0, 10.0);
        let (x_star, _) = lq_equilibrium(&game, &m, &b).unwrap();
        let horizon = (10.0 / rate).min(300.0);
        assert_under_envelope(
            &game,
            &sys,
            &b,
            &x_star,
            (rate, envelope),
            horizon,
            2,
            &mut rng,
            case,
        );
    }
    assert!(verified >= 16, "only {verified} of 32 cases certified");
    assert!(
        compared >= 4,
        "only {compared} cases compared with the star LMI"
    );
}

/// The corrected Theorem 1 against the block certificate where both exist (issue #14): on
/// random games at parameters the corrected theorem admits (β = 2β_min, α = α_max/2 at that β,
/// σ_i tiny), the certified rate γ of ‖z(t)‖ is never below the theorem's k_v/2 (k_v is the
/// rate of V ≥ φ₂‖ε_x‖², so k_v/2 is its rate for a norm). Measured when written (printed with
/// `--nocapture`): γ is 9, 37, 35 and 19 times k_v/2 for N = 3, 4, 5, 6.
#[test]
fn the_block_rate_is_never_below_the_corrected_theorems() {
    use nse_check::audit::{bounds, BoundsOptions};
    use nse_check::config::Problem;
    use nse_check::lyapunov::PStrategy;
    let theorem = |text: &str| {
        let p = Problem::from_toml_str(text).unwrap();
        bounds(&p, &BoundsOptions::new(PStrategy::Lyap, 1e-3).unwrap())
            .unwrap()
            .corrected
    };
    let set = |text: &str, key: &str, value: f64| {
        text.lines()
            .map(|l| {
                if l.starts_with(&format!("{key} = ")) {
                    format!("{key} = {value:?}")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    let mut compared = 0;
    for (n, seed) in [(3usize, 1u64), (4, 2), (5, 3), (6, 2)] {
        let text = game_file(n, seed, 0.01, 1000.0).replace("0.1/d_in", "1e-6/d_in");
        let beta_min = theorem(&text).beta_min.expect("β_min exists");
        let text = set(&text, "beta", 2.0 * beta_min);
        let alpha_max = theorem(&text).alpha_max.expect("α_max at 2β_min");
        let text = set(&text, "alpha", 0.5 * alpha_max);
        let t = theorem(&text);
        assert!(t.admissible, "n = {n}: the corrected theorem does not hold");
        let k_v = t.k_v.unwrap();
        let p = Problem::from_toml_str(&text).unwrap();
        let r = continuous_block(&p);
        let Some(rate) = r.rate.filter(|_| r.verified) else {
            continue;
        };
        assert!(
            rate >= 0.5 * k_v,
            "n = {n}: block rate {rate} below the corrected theorem's k_v/2 = {}",
            0.5 * k_v
        );
        eprintln!(
            "n = {n}: block rate {rate:.4e}, corrected k_v/2 = {:.4e}, ratio {:.1}",
            0.5 * k_v,
            rate / (0.5 * k_v)
        );
        compared += 1;
    }
    assert!(compared >= 3, "only {compared} of 4 games certified");
}

/// The example's game scaled to 20 players (`proofs/data/sa20.toml`, from `gen_sa.py`), at the
/// α, β, σ_i and check period `bounds` suggests for it (at the example's own α = 0.14, β = 1.5
/// the corrected theorem fails and has no k_v): the corrected theorem holds there, and the
/// block certificate's rate γ of ‖z(t)‖ is at least 10 times the theorem's k_v (issue #14; k_v
/// is V's rate, so this is 20 times its rate k_v/2 for a norm), below the slope-0/1 loops'
/// bound. Measured when written: γ = 9.90e-5, k_v = 7.55e-7 (131 k_v), bound 1.1e-4.
#[test]
fn the_example_scaled_to_twenty_players_beats_the_corrected_theorem_tenfold() {
    use nse_check::audit::{bounds, BoundsOptions};
    use nse_check::config::Problem;
    use nse_check::lyapunov::PStrategy;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("proofs/data/sa20.toml");
    let p = Problem::from_path(&path).unwrap();
    assert_eq!(p.players(), 20);
    let b = bounds(&p, &BoundsOptions::new(PStrategy::Lyap, 1e-3).unwrap()).unwrap();
    assert!(
        b.corrected.admissible,
        "the corrected theorem fails on sa20"
    );
    let k_v = b.corrected.k_v.unwrap();
    let r = continuous_block(&p);
    assert!(r.verified, "{:?}", r.rate_result.evidence);
    let rate = r.rate.unwrap();
    let ub = r.rate_result.rate_upper_bound;
    assert!(rate <= ub * (1.0 + 1e-9), "rate {rate} > bound {ub}");
    eprintln!(
        "sa20: block rate {rate:.4e}, corrected k_v {k_v:.4e}, ratio {:.1}, bound {ub:.4e}",
        rate / k_v
    );
    assert!(
        rate >= 10.0 * k_v,
        "block rate {rate} below 10 × the corrected theorem's k_v = {k_v}"
    );
    // the report puts the theorem's rate for ‖z‖ beside the certificate's
    assert_eq!(r.comparison.theorem1_corrected_rate, Some(0.5 * k_v));
    assert_eq!(r.comparison.theorem1_corrected_reason, None);
    // and, for the loop as run (event law, checks every 4e-7), the sampled theorem's k_v(h)/2:
    // the guarantee that holds there when the sampled SDPs do not solve (proofs/certify.md §11)
    let k_v_h = b.sampled.k_v.unwrap();
    assert!(b.sampled.holds && k_v_h > 0.0);
    // with the comparison simulations: the continuous-mode ODE at the comparison's step (0.025)
    // cannot follow β = 9900, and the report says why its rate is missing instead of a bare null
    let opts = CertifyOptions {
        mode: CertifyMode::Continuous,
        structure: WStructure::Block,
        bisection_steps: 0,
        ..Default::default()
    };
    let with_sims = certify(&p, &opts).unwrap();
    assert_eq!(with_sims.comparison.simulated_continuous_rate, None);
    let notes = with_sims.comparison.notes.join("\n");
    assert!(
        notes.contains("no rate, the own RK4 run left the finite range"),
        "{notes}"
    );
}

/// `certify --mode continuous` on 20 players picks the block certificate by itself (`auto`):
/// verified, below the linearised rate, and not far from it (0.0895 against 0.1203 when this
/// test was written, where the star LMI needs 380 s and 8.4 GB, proofs/certify.md §9).
#[test]
fn twenty_players_are_certified_by_the_block_certificate() {
    let p = nse_check::config::Problem::from_toml_str(&game_file(20, 1, 0.14, 50.0)).unwrap();
    let opts = CertifyOptions {
        mode: CertifyMode::Continuous,
        ..Default::default()
    };
    assert_eq!(opts.structure, WStructure::Auto);
    let r = certify(&p, &opts).unwrap();
    assert_eq!(r.structure, WStructure::Block);
    assert!(r.verified, "{:?}", r.rate_result.evidence);
    let rate = r.rate.unwrap();
    let lin = r.comparison.linearised_rate.unwrap();
    assert!(rate <= lin * (1.0 + 1e-9), "rate {rate} > linearised {lin}");
    assert!(rate >= 0.5 * lin, "rate {rate} against linearised {lin}");
    let text = nse_check::report::render_certify(&r);
    assert!(text.contains("W structure block"), "{text}");
    assert_eq!(r.exit_code(), 0);
}

/// `--structure block` covers every mode (§9, §10, §11 of proofs/certify.md): in event mode on
/// the example (β = 1.5, where the block certificates are weak) it runs, says NOT VERIFIED and
/// names the star LMI, exit 1; `auto` picks it from `WStructure::block_from(mode)` players on.
#[test]
fn block_structure_in_every_mode_and_where_auto_picks_it() {
    let out = Command::new(env!("CARGO_BIN_EXE_nse-check"))
        .args([
            "certify",
            "examples/spectrum_access.toml",
            "--structure",
            "block",
            "--mode",
            "event",
            "--no-period-search",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("NOT VERIFIED (event mode)"), "{text}");
    assert!(text.contains("--structure star"), "{text}");
    for (n, mode, want) in [
        (9, CertifyMode::Event, WStructure::Star),
        (10, CertifyMode::Event, WStructure::Block),
        (11, CertifyMode::Continuous, WStructure::Star),
        (12, CertifyMode::Continuous, WStructure::Block),
        (7, CertifyMode::Periodic, WStructure::Star),
        (8, CertifyMode::Periodic, WStructure::Block),
    ] {
        assert_eq!(
            WStructure::Auto.resolve(n, mode),
            want,
            "{n} players, {mode:?}"
        );
    }
}

/// The evidence summary ("proved W >= m I" / "W > 0 NOT proved", the same for −Φ) says of each
/// claim what its own block lines say: W ≻ 0 may be proved while Φ_γ ≺ 0 is not.
fn summary_agrees_with_blocks(text: &str) {
    let summary = text
        .lines()
        .find(|l| l.contains("lambda_min(W) ~"))
        .unwrap();
    let block = |claim: &str| {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(claim))
            .unwrap_or_else(|| panic!("no block line {claim}: {text}"));
        !line.contains("NOT proved")
    };
    assert_eq!(summary.contains("proved W >= "), block("W ≻ 0"), "{text}");
    assert_eq!(
        summary.contains("proved -Phi >= "),
        block("Φ_γ ≺ 0"),
        "{text}"
    );
}

/// A 10-player game with β = 5 (tests/data/block_n10_beta5.toml), which the block certificate
/// does not certify (the star LMI does, at 0.0705): the solver's last point there has W ≻ 0
/// proved and Φ_γ ≺ 0 not, and the summary must not call W unproved.
#[test]
fn the_evidence_summary_says_each_claim_as_its_block_does() {
    let out = Command::new(env!("CARGO_BIN_EXE_nse-check"))
        .args([
            "certify",
            "tests/data/block_n10_beta5.toml",
            "--mode",
            "continuous",
            "--structure",
            "block",
            "--steps",
            "2",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("W structure block"), "{text}");
    summary_agrees_with_blocks(&text);
}

/// Where the block certificate proves nothing (the example's α = 0.14, β = 1.5, which the star
/// LMI certifies at 0.0374), the report says that the star LMI may, and exits 1.
#[test]
fn a_failed_block_certificate_points_to_the_star_lmi() {
    let run = |structure: &str| {
        Command::new(env!("CARGO_BIN_EXE_nse-check"))
            .args([
                "certify",
                "examples/spectrum_access.toml",
                "--mode",
                "continuous",
                "--structure",
                structure,
            ])
            .output()
            .unwrap()
    };
    let block = run("block");
    assert_eq!(block.status.code(), Some(1));
    let text = String::from_utf8_lossy(&block.stdout);
    assert!(text.contains("NOT VERIFIED"), "{text}");
    assert!(text.contains("--structure star may certify this"), "{text}");
    summary_agrees_with_blocks(&text);
    let star = run("star");
    assert_eq!(star.status.code(), Some(0));
    let text = String::from_utf8_lossy(&star.stdout);
    assert!(text.contains("VERIFIED (continuous"), "{text}");
    assert!(
        !text.contains("--structure star may certify this"),
        "{text}"
    );
}
