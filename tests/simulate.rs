//! The event-triggered simulator (issue #4): exact y integration, thread-count independence,
//! metrics recomputed from the recorded events, the convergence verdict, the linearised decay
//! rate, and the example of the paper.

mod common;

use nalgebra::{DMatrix, DVector};
use nse_check::audit::SimReport;
use nse_check::config::{Problem, TriggerKind};
use nse_check::game::PseudoGradient;
use nse_check::report::to_json;
use nse_check::sim::{
    self, dynamics, metrics, trigger, OwnEstimate, Record, RunOutput, SimOptions,
};
use nse_check::theorem::Theorems;

const EXAMPLE: &str = include_str!("../examples/spectrum_access.toml");
const OSCILLATION: &str = include_str!("data/oscillation.toml");

fn problem(text: &str) -> Problem {
    Problem::from_toml_str(text).unwrap()
}

fn prerequisites(p: &Problem) -> (DVector<f64>, Theorems) {
    nse_check::audit::prerequisites(p).unwrap()
}

fn simulate(p: &Problem, law: TriggerKind, options: &SimOptions) -> (SimReport, Vec<RunOutput>) {
    let (x, t) = prerequisites(p);
    nse_check::audit::simulate(p, Some(law), &x, &t, options).unwrap()
}

/// Runs 0..runs of `law` one by one, outside the Monte Carlo, with their broadcast times.
fn each_run(p: &Problem, law: TriggerKind, runs: usize) -> Vec<RunOutput> {
    let (x, t) = prerequisites(p);
    let law0 = p.simulation.as_ref().unwrap().trigger;
    let setup = sim::setup(p, &x, &t, OwnEstimate::Ode, law0, true).unwrap();
    let seed = p.simulation.as_ref().unwrap().seed;
    (0..runs)
        .map(|r| {
            let mut l = trigger::law_for(law, &p.algorithm, p.players());
            let mut rng = sim::run_rng(seed, r as u64);
            let record = Record {
                events: true,
                trajectory: false,
            };
            dynamics::run(&setup, l.as_mut(), &mut rng, record)
        })
        .collect()
}

/// A three-player game for the reference tests, with `cost` and `extra` spliced in.
fn three_player(cost: &str, algorithm_extra: &str, sim_extra: &str) -> String {
    format!(
        r#"
[game]
lower = -10.0
upper = 10.0
[game.cost]
{cost}
[graph]
edges = [[1, 2], [2, 3], [3, 1], [2, 1]]
[algorithm]
alpha = 0.3
beta = 2.0
sigma = 0.2
eta = 10.0
kappa = 1.075
c = 1.0
a = 0.05
{algorithm_extra}
[simulation]
x0 = [1.0, -2.0, 3.0]
y0 = [[0.5, -1.0, 2.0], [1.5, -2.5, 2.0], [0.0, 0.0, 0.0]]
{sim_extra}
"#
    )
}

const LQ: &str = r#"model = "linear_quadratic"
matrix = [[2.0, 0.5, 0.3], [0.4, 1.5, -0.2], [0.1, 0.3, 1.8]]
offset = [-1.0, 0.5, -2.0]"#;

const SPECTRUM_NONLINEAR: &str = r#"model = "spectrum_access"
m = [5.7, 10.7, 10.3]
q = [0.11, 0.12, 0.13]
r = 20.0
snr_db = [12.0, 14.0, 15.0]
ber_target = 1e-4
tau = 1.5"#;

/// Reference: the whole state (x, y) integrated by RK4 at `substeps` sub-steps per simulator
/// step, with the N²×N² matrix H = L ⊗ I_N + B_0 formed densely and ẏ = −βH(ŷ − 1⊗x̂)
/// re-evaluated at every stage, the periodic schedule applied at the same check instants.
/// Returns x(t_k), y(t_k) at every check.
fn dense_reference(p: &Problem, period: f64, substeps: usize) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let n = p.players();
    let s = p.simulation.as_ref().unwrap();
    let g = &p.network;
    let l = g.laplacian();
    let mut h = DMatrix::<f64>::zeros(n * n, n * n);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                h[(i * n + j, k * n + j)] += l[(i, k)];
            }
            h[(i * n + j, i * n + j)] += g.weight(i, j);
        }
    }
    let (alpha, beta) = (p.algorithm.alpha, p.algorithm.beta);
    let (checks, steps) = sim::grid(s.horizon, s.step, s.check_period);
    let h_step = s.check_period / (steps * substeps) as f64;
    let mut x = DVector::from_vec(s.x0.clone());
    let mut y = DVector::from_vec(s.y0.iter().flatten().cloned().collect());
    let mut x_hat = x.clone();
    let mut y_hat = y.clone();
    let mut last = vec![0.0; n];
    let rhs = |x: &DVector<f64>, y: &DVector<f64>, x_hat: &DVector<f64>, y_hat: &DVector<f64>| {
        let xdot = DVector::from_fn(n, |i, _| {
            let yi: Vec<f64> = (0..n).map(|j| y[i * n + j]).collect();
            let gi = p.game.cost.partial_gradient(i, &yi);
            p.game.project_coordinate(i, x[i] - alpha * gi) - x[i]
        });
        let stacked = DVector::from_fn(n * n, |r, _| y_hat[r] - x_hat[r % n]);
        let ydot = -beta * (&h * stacked);
        (xdot, ydot)
    };
    let mut xs = vec![x.iter().cloned().collect::<Vec<_>>()];
    let mut ys = vec![y.iter().cloned().collect::<Vec<_>>()];
    for k in 1..=checks {
        for _ in 0..steps * substeps {
            let (k1x, k1y) = rhs(&x, &y, &x_hat, &y_hat);
            let (k2x, k2y) = rhs(
                &(&x + 0.5 * h_step * &k1x),
                &(&y + 0.5 * h_step * &k1y),
                &x_hat,
                &y_hat,
            );
            let (k3x, k3y) = rhs(
                &(&x + 0.5 * h_step * &k2x),
                &(&y + 0.5 * h_step * &k2y),
                &x_hat,
                &y_hat,
            );
            let (k4x, k4y) = rhs(&(&x + h_step * &k3x), &(&y + h_step * &k3y), &x_hat, &y_hat);
            x += h_step / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            y += h_step / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y);
        }
        let t = k as f64 * s.check_period;
        for i in 0..n {
            if t - last[i] >= period * (1.0 - 1e-9) {
                x_hat[i] = x[i];
                for j in 0..n {
                    y_hat[i * n + j] = y[i * n + j];
                }
                last[i] = t;
            }
        }
        xs.push(x.iter().cloned().collect());
        ys.push(y.iter().cloned().collect());
    }
    (xs, ys)
}

fn assert_matches_reference(cost: &str) {
    let text = three_player(
        cost,
        "[algorithm.periodic]\nperiod = 0.1",
        "horizon = 3.0\nstep = 0.005\ncheck_period = 0.025\nruns = 1\nseed = 1\ntrigger = \"periodic\"",
    );
    let text = if cost.contains("spectrum_access") {
        text.replace("lower = -10.0", "lower = 0.0")
            // a box no trajectory reaches: a kink of the projection would cost RK4 its order
            .replace("upper = 10.0", "upper = 100.0")
            .replace("x0 = [1.0, -2.0, 3.0]", "x0 = [8.0, 10.0, 12.0]")
            // S^{1/2} has an unbounded derivative at S = 0: keep every estimate's sum away
            .replace(
                "y0 = [[0.5, -1.0, 2.0], [1.5, -2.5, 2.0], [0.0, 0.0, 0.0]]",
                "y0 = [[7.5, 9.0, 12.0], [8.5, 10.5, 13.0], [9.0, 11.0, 11.0]]",
            )
    } else {
        text
    };
    let p = problem(&text);
    assert_eq!(
        p.game.cost.affine().is_some(),
        cost.contains("linear_quadratic")
    );
    let (x_star, theorem) = prerequisites(&p);
    let setup = sim::setup(
        &p,
        &x_star,
        &theorem,
        OwnEstimate::Ode,
        p.simulation.as_ref().unwrap().trigger,
        true,
    )
    .unwrap();
    let mut law = trigger::law_for(TriggerKind::Periodic, &p.algorithm, p.players());
    let mut rng = sim::run_rng(1, 0);
    let record = Record {
        events: true,
        trajectory: true,
    };
    let out = dynamics::run(&setup, law.as_mut(), &mut rng, record);
    let traj = out.trajectory.unwrap();
    let (xs, ys) = (traj.x, traj.y);
    let (rx, ry) = dense_reference(&p, 0.1, 20);
    assert_eq!(xs.len(), rx.len());
    let mut worst_y: f64 = 0.0;
    let mut worst_x: f64 = 0.0;
    for k in 0..xs.len() {
        for (a, b) in ys[k].iter().zip(&ry[k]) {
            worst_y = worst_y.max((a - b).abs());
        }
        for (a, b) in xs[k].iter().zip(&rx[k]) {
            worst_x = worst_x.max((a - b).abs());
        }
    }
    // y is exact between events (RK4 on a constant right-hand side is exact too, so only
    // rounding separates them); x differs by RK4's O(h⁴) error at step 0.005
    assert!(
        worst_y < 1e-11,
        "y differs from the reference by {worst_y:e}"
    );
    assert!(
        worst_x < 1e-9,
        "x differs from the reference by {worst_x:e}"
    );
}

#[test]
fn exact_y_integration_matches_a_fine_step_dense_reference_affine_model() {
    assert_matches_reference(LQ);
}

#[test]
fn exact_y_integration_matches_a_fine_step_dense_reference_nonlinear_model() {
    assert_matches_reference(SPECTRUM_NONLINEAR);
}

/// A variant of the example in which ξ decides events (σ small), so the runs differ.
fn random_example() -> Problem {
    let text = EXAMPLE
        .replace("sigma = \"0.8/d_in\"", "sigma = 0.001")
        .replace("horizon = 35.0", "horizon = 5.0")
        .replace("runs = 100", "runs = 12");
    problem(&text)
}

#[test]
fn json_is_identical_with_one_and_two_threads() {
    let p = random_example();
    let (x, t) = prerequisites(&p);
    let options = SimOptions::default();
    let run_with = |k: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(k)
            .build()
            .unwrap()
            .install(|| {
                let (r, _) = nse_check::audit::simulate(&p, None, &x, &t, &options).unwrap();
                let (c, _) = nse_check::audit::compare(
                    &p,
                    &[TriggerKind::Stochastic, TriggerKind::Static],
                    &x,
                    &t,
                    &options,
                )
                .unwrap();
                (to_json(&r).unwrap(), to_json(&c).unwrap())
            })
    };
    let one = run_with(1);
    let two = run_with(2);
    assert_eq!(one.0, two.0);
    assert_eq!(one.1, two.1);
    // and the runs really are random: the spread of some broadcast count is not zero
    let (r, _) = nse_check::audit::simulate(&p, None, &x, &t, &options).unwrap();
    assert!(r.players.iter().any(|pl| pl.spread.broadcasts > 0.0));
}

#[test]
fn gamma_and_interval_statistics_recomputed_from_events() {
    // the Monte Carlo reduces its runs as they finish; here each run is simulated on its own,
    // with every broadcast time kept, and the statistics are recomputed from the events
    let p = random_example();
    let (r, first) = simulate(&p, TriggerKind::Stochastic, &SimOptions::default());
    let n = p.players();
    assert_eq!(r.runs, 12);
    assert_eq!(first.len(), 1, "only run 0 is kept");
    let runs = each_run(&p, TriggerKind::Stochastic, 12);
    assert_eq!(first[0].events, runs[0].events);
    assert!(runs.iter().all(|o| o.events_complete));
    let cp = r.grid.check_period;
    for i in 0..n {
        let mut counts = Vec::new();
        let (mut mins, mut means, mut maxs) = (Vec::new(), Vec::new(), Vec::new());
        for o in &runs {
            let ev = &o.events[i];
            counts.push(ev.len() as f64);
            let mut times = vec![0.0];
            times.extend(ev.iter().cloned());
            let iv: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
            if !iv.is_empty() {
                mins.push(iv.iter().cloned().fold(f64::INFINITY, f64::min));
                maxs.push(iv.iter().cloned().fold(0.0, f64::max));
                means.push(iv.iter().sum::<f64>() / iv.len() as f64);
            }
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let pl = &r.players[i];
        assert!((pl.broadcasts - mean(&counts)).abs() < 1e-12);
        let sd = (counts
            .iter()
            .map(|c| (c - mean(&counts)).powi(2))
            .sum::<f64>()
            / counts.len() as f64)
            .sqrt();
        assert!((pl.spread.broadcasts - sd).abs() < 1e-12);
        assert!((pl.interval_min.unwrap() - mean(&mins)).abs() < 1e-12);
        assert!((pl.interval_mean.unwrap() - mean(&means)).abs() < 1e-12);
        assert!((pl.interval_max.unwrap() - mean(&maxs)).abs() < 1e-12);
    }
    // Γ(t_k): broadcasts in (0, t_k] over N·k, mean over runs
    for k in [1, 7, r.grid.checks / 2, r.grid.checks] {
        let t = k as f64 * cp;
        let g: f64 = runs
            .iter()
            .map(|o| {
                let c: usize = o
                    .events
                    .iter()
                    .map(|ev| ev.iter().filter(|&&e| e <= t + 1e-9).count())
                    .sum();
                c as f64 / (n * k) as f64
            })
            .sum::<f64>()
            / runs.len() as f64;
        assert!((r.series.gamma[k] - g).abs() < 1e-12, "Γ({t}) {g}");
    }
    assert!((r.communication_rate.unwrap() - r.series.gamma[r.grid.checks]).abs() < 1e-15);
    // every event lies on the check grid
    for o in &runs {
        for ev in &o.events {
            for &t in ev {
                assert!(((t / cp).round() * cp - t).abs() < 1e-9);
            }
        }
    }
}

/// The Jacobian of the linearised closed loop under continuous communication (ŷ = y, x̂ = x),
/// no active constraint, for an affine F(x) = Mx + b, ordered (x, y) with y_ij at N + iN + j:
/// ẋ_i = −α Σ_j M_ij y_ij, ẏ_ij = −β[Σ_k a_ik (y_ij − y_kj) + a_ij (y_ij − x_j)].
fn linear_closed_loop(p: &Problem, m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = p.players();
    let g = &p.network;
    let (alpha, beta) = (p.algorithm.alpha, p.algorithm.beta);
    let dim = n + n * n;
    let mut a = DMatrix::<f64>::zeros(dim, dim);
    for i in 0..n {
        for j in 0..n {
            a[(i, n + i * n + j)] = -alpha * m[(i, j)];
        }
    }
    for i in 0..n {
        for j in 0..n {
            let row = n + i * n + j;
            for k in 0..n {
                let w = g.weight(i, k);
                a[(row, row)] -= beta * w;
                a[(row, n + k * n + j)] += beta * w;
            }
            a[(row, row)] -= beta * g.weight(i, j);
            a[(row, j)] += beta * g.weight(i, j);
        }
    }
    a
}

fn spectral_abscissa(a: &DMatrix<f64>) -> f64 {
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn continuous_law_with_small_alpha_matches_the_linearised_decay_rate() {
    // symmetric positive definite M: the slow modes are real; α small: they are the x modes
    let text = three_player(
        r#"model = "linear_quadratic"
matrix = [[2.0, 0.5, 0.3], [0.5, 1.5, -0.2], [0.3, -0.2, 1.8]]
offset = [-1.0, 0.5, -2.0]"#,
        "",
        "horizon = 120.0\nstep = 0.005\ncheck_period = 0.005\nruns = 1\nseed = 1\ntrigger = \"continuous\"",
    )
    .replace("alpha = 0.3", "alpha = 0.1");
    let p = problem(&text);
    let (m, _) = p.game.cost.affine().unwrap();
    let (r, _) = simulate(&p, TriggerKind::Continuous, &SimOptions::default());
    // x* is interior, so no constraint is active near it
    assert!(r
        .x_star
        .iter()
        .all(|&v| v > p.game.lower[0] + 1.0 && v < p.game.upper[0] - 1.0));
    let abscissa = spectral_abscissa(&linear_closed_loop(&p, &m));
    assert!(abscissa < 0.0);
    let rate = r.rate.unwrap();
    assert!(
        (rate + abscissa).abs() < 0.01 * abscissa.abs(),
        "fitted rate {rate} vs spectral abscissa {abscissa}"
    );
    assert!(r.converged, "{:?}", r.verdict);
}

#[test]
fn sustained_oscillation_is_detected_as_not_converged() {
    let p = problem(OSCILLATION);
    // the justification of the test case: x* = 0 is interior and linearly unstable
    let (m, b) = p.game.cost.affine().unwrap();
    assert_eq!(b, DVector::zeros(2));
    let abscissa = spectral_abscissa(&linear_closed_loop(&p, &m));
    assert!(abscissa > 0.0, "x* is stable: {abscissa}");
    let (r, _) = simulate(&p, TriggerKind::Continuous, &SimOptions::default());
    assert!(!r.converged);
    assert_eq!(r.verdict.status.name(), "oscillating");
    let osc = r.verdict.oscillation.as_ref().unwrap();
    assert!(osc.amplitude > 0.1, "{osc:?}");
    assert!(osc.onset < 0.75 * r.grid.horizon, "{osc:?}");
    assert_eq!(r.exit_code(), 1);
    // and the same game with α = 0.5 (x* linearly stable) is not called oscillating
    let stable = problem(&OSCILLATION.replace("alpha = 2.0", "alpha = 0.5"));
    let abscissa = spectral_abscissa(&linear_closed_loop(&stable, &m));
    assert!(abscissa < 0.0);
    let (r, _) = simulate(&stable, TriggerKind::Continuous, &SimOptions::default());
    assert_ne!(r.verdict.status.name(), "oscillating");
}

#[test]
fn the_example_converges_to_x_star_within_its_horizon() {
    let p = problem(EXAMPLE);
    let (r, _) = simulate(&p, TriggerKind::Stochastic, &SimOptions::default());
    assert_eq!(r.runs, 100);
    assert!(r.converged, "{:?}", r.verdict);
    assert!(r.final_error.unwrap() < 0.01 * r.verdict.initial_error);
    assert!(r.null_reasons.is_empty(), "{:?}", r.null_reasons);
    // x* is the paper's [2.000, 3.987, 6.011, 8.018, 9.990]
    let paper = [2.000, 3.987, 6.011, 8.018, 9.990];
    for (a, b) in r.x_star.iter().zip(paper) {
        assert!((a - b).abs() < 5e-4, "{:?}", r.x_star);
    }
}

#[test]
fn on_the_example_stochastic_broadcasts_no_more_than_deterministic() {
    let p = problem(EXAMPLE);
    let (x, t) = prerequisites(&p);
    let (c, _) = nse_check::audit::compare(
        &p,
        &[TriggerKind::Stochastic, TriggerKind::Deterministic],
        &x,
        &t,
        &SimOptions::default(),
    )
    .unwrap();
    let (s, d) = (&c.laws[0], &c.laws[1]);
    assert_eq!(s.runs, 100);
    for (a, b) in s.players.iter().zip(&d.players) {
        assert!(a.broadcasts <= b.broadcasts, "player {}", a.player);
    }
    assert!(s.communication_rate.unwrap() <= d.communication_rate.unwrap());
}

#[test]
fn a_diverging_state_stops_the_run_and_reports_time_and_player() {
    // β·check_period = 100: the held ẏ overshoots by a factor ≈ 100 per check; the run stops
    // as soon as y is 10¹² times the problem's size away from 1 ⊗ x*, long before it overflows
    let text = common::files::TWO_PLAYER
        .replace("beta = 100.0", "beta = 1000.0")
        .replace("check_period = 0.01", "check_period = 0.1")
        .replace("horizon = 5.0", "horizon = 40.0")
        .replace("step = 0.001", "step = 0.01");
    let p = problem(&text);
    let (r, runs) = simulate(&p, TriggerKind::Continuous, &SimOptions::default());
    let f = r.verdict.failure.as_ref().expect("a failure");
    assert_eq!(r.verdict.status.name(), "diverged");
    assert_eq!((f.run, f.quantity, f.cause), (0, "y", "bound"));
    assert!(!r.converged);
    assert_eq!(r.exit_code(), 1);
    assert!(f.time > 0.0 && f.time < 40.0);
    assert!(f.player == 1 || f.player == 2);
    assert!(f.threshold >= 1e12 && f.threshold.is_finite());
    assert_eq!(runs[0].failure.as_ref().unwrap().time, f.time);
    // the recorded series stop where the run stopped, below the bound
    assert!(runs[0].times.last().unwrap() < &f.time);
    assert!(runs[0].estimate_error_max.iter().all(|e| e.is_finite()));
    assert!(r
        .series
        .estimate_error_max
        .iter()
        .all(|e| *e <= 4.0 * f.threshold));
    // what cannot be computed is null with a reason
    assert!(r.final_error.is_none() && r.rate.is_none() && r.communication_rate.is_none());
    for key in ["final_error", "rate", "communication_rate"] {
        assert!(
            r.null_reasons.contains_key(key),
            "{key}: {:?}",
            r.null_reasons
        );
    }
    assert!(to_json(&r).is_ok());
}

/// [`common::files::TWO_PLAYER`] with checks (and steps) every 2·10⁻⁴, below the sampled theorem's
/// h_max ≈ 2.86·10⁻⁴ (the file's 0.01 is far above it), on a 1 s horizon.
fn two_player_fast() -> String {
    common::files::TWO_PLAYER
        .replace("check_period = 0.01", "check_period = 0.0002")
        .replace("step = 0.001", "step = 0.0002")
        .replace("horizon = 5.0", "horizon = 1.0")
}

#[test]
fn an_overflowing_state_is_diverged_non_finite() {
    // β = 10³⁰⁸: ẏ itself overflows at t = 0
    let p = problem(
        &common::files::TWO_PLAYER
            .replace("beta = 100.0", "beta = 1e308")
            .replace("y0 = [[1.0, 0.5]", "y0 = [[100.0, 0.5]"),
    );
    let (r, _) = simulate(&p, TriggerKind::Continuous, &SimOptions::default());
    assert_eq!(r.verdict.status.name(), "diverged");
    let f = r.verdict.failure.as_ref().unwrap();
    assert_eq!(f.cause, "non_finite", "{f:?}");
    assert!(f.time <= r.grid.check_period);
    assert_eq!(r.exit_code(), 1);
    let json = to_json(&r).unwrap();
    assert!(!json.contains("NaN") && !json.contains("inf"), "{json}");
}

#[test]
fn estimates_growing_is_detected_while_a_one_point_box_pins_x_at_x_star() {
    // x_i ∈ [5, 5]: ‖x − x*‖ ≡ 0, yet ẏ held over checks of 0.025 s with β = 23.8 makes the
    // estimates grow by ~1 % per check (10³ over the horizon, not yet the divergence bound)
    let text = EXAMPLE
        .replace("lower = 0.0", "lower = 5.0")
        .replace("upper = 16.0", "upper = 5.0")
        .replace(
            "x0 = [14.0, 12.0, 10.0, 4.0, 2.0]",
            "x0 = [5.0, 5.0, 5.0, 5.0, 5.0]",
        )
        .replace("beta = 1.5", "beta = 23.8");
    let p = problem(&text);
    let (r, _) = simulate(&p, TriggerKind::Continuous, &SimOptions::default());
    assert_eq!(r.verdict.initial_error, 0.0);
    assert_eq!(r.verdict.tail_error, Some(0.0));
    assert_eq!(
        r.verdict.status.name(),
        "estimates_growing",
        "{:?}",
        r.verdict
    );
    assert!(r.verdict.failure.is_none());
    assert!(!r.converged);
    assert_eq!(r.exit_code(), 1);
    let eps = &r.series.estimate_error_max;
    assert!(eps.last().unwrap() > &(100.0 * eps[0]));
}

#[test]
fn envelope_is_checked_when_the_sampled_theorem_gives_k_v() {
    let p = problem(&two_player_fast());
    let (r, _) = simulate(&p, TriggerKind::Stochastic, &SimOptions::default());
    assert!(r.sampled.warning.is_none(), "{:?}", r.sampled.warning);
    let e = &r.envelope;
    assert_eq!(e.source.name(), "sampled");
    let k_v = e.k_v.expect("k_v");
    assert!(k_v > 0.0);
    assert_eq!(Some(k_v), r.sampled.k_v);
    let max_ratio = e.max_ratio.unwrap();
    // recompute the ratio from V_0 = φ2V1 + φ1V2 of each run (sim::setup records it without
    // the δ term) and V_h = V_0 + ζ_h N δ0 e^{−ηt}
    let runs = each_run(&p, TriggerKind::Stochastic, r.runs);
    let zeta = r.sampled.zeta.unwrap();
    let v_h = |v0: f64, t: f64| v0 + zeta * 2.0 * (-10.0 * t).exp();
    let mut worst: f64 = 0.0;
    for o in &runs {
        let v = o.lyapunov.as_ref().unwrap();
        for (k, vk) in v.iter().enumerate() {
            let t = k as f64 * r.grid.check_period;
            worst = worst.max(v_h(*vk, t) / (v_h(v[0], 0.0) * (-k_v * t).exp()));
        }
    }
    assert!((worst - max_ratio).abs() <= 1e-12 * worst);
    assert_eq!(e.first_violation, None);
    assert!(max_ratio <= 1.0 + 1e-9);
}

#[test]
fn the_paper_example_has_no_sampled_k_v_and_says_why() {
    let p = problem(EXAMPLE);
    let (r, _) = simulate(
        &p,
        TriggerKind::Deterministic,
        &SimOptions {
            runs: Some(1),
            ..SimOptions::default()
        },
    );
    assert!(r.envelope.k_v.is_none());
    assert!(r.envelope.max_ratio.is_none() && r.envelope.first_violation.is_none());
    // α = 0.14 ≥ 2μ/C1²: ω1 ≤ 0, the sampled theorem does not apply
    let why = r.envelope.reason.as_deref().unwrap();
    assert!(why.contains("ω1"), "{why}");
    assert_eq!(r.sampled.warning.as_deref(), Some(why));
}

#[test]
fn xi_decides_only_inside_its_window_and_stops_early() {
    let p = random_example();
    let (r, _) = simulate(&p, TriggerKind::Stochastic, &SimOptions::default());
    let xi = r.xi.as_ref().unwrap();
    assert!(xi.decisive_checks > 0.0);
    // window width (δ0/c) ln(1/a) e^{−ηt}: by t = 4 it is 3·e^{−40} ≈ 10⁻¹⁷
    assert!(xi.last_decisive_time.unwrap() < 4.0);
}

#[test]
fn verdict_on_synthetic_errors() {
    let times: Vec<f64> = (0..=400).map(|k| k as f64 * 0.1).collect();
    let decay: Vec<f64> = times.iter().map(|t| (-0.5 * t).exp()).collect();
    assert_eq!(
        metrics::verdict(&times, &decay, 1e-2, 40.0).status.name(),
        "converged"
    );
    let slow: Vec<f64> = times.iter().map(|t| (-0.05 * t).exp()).collect();
    assert_eq!(
        metrics::verdict(&times, &slow, 1e-2, 40.0).status.name(),
        "still_decaying"
    );
    let cycle: Vec<f64> = times.iter().map(|t| 1.0 + 0.5 * (2.0 * t).sin()).collect();
    let v = metrics::verdict(&times, &cycle, 1e-2, 40.0);
    assert_eq!(v.status.name(), "oscillating");
    assert!((v.oscillation.unwrap().amplitude - 1.5).abs() < 0.01);
    let flat = vec![1.0; times.len()];
    assert_eq!(
        metrics::verdict(&times, &flat, 1e-2, 40.0).status.name(),
        "stalled"
    );
    let grow: Vec<f64> = times.iter().map(|t| (0.1 * t).exp()).collect();
    assert_eq!(
        metrics::verdict(&times, &grow, 1e-2, 40.0).status.name(),
        "growing"
    );
}

#[test]
fn fitted_rate_of_an_exponential() {
    let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.1).collect();
    let e: Vec<f64> = times.iter().map(|t| 3.0 * (-0.7 * t).exp()).collect();
    let rate = metrics::fitted_rate(&times, &[e], 3.0).unwrap();
    assert!((rate - 0.7).abs() < 1e-12);
}

#[test]
fn on_the_example_xi_never_decides_so_stochastic_equals_deterministic() {
    // a witness for the report: on the example every positive c_i ρ_i/δ_i seen at a check lies
    // above ln(κ/a), so no ξ ∈ (a, 1) could change any decision and every run of the stochastic
    // law is the deterministic run
    let p = problem(EXAMPLE);
    let (x, t) = prerequisites(&p);
    let options = SimOptions {
        runs: Some(20),
        ..SimOptions::default()
    };
    let (c, runs) = nse_check::audit::compare(
        &p,
        &[TriggerKind::Stochastic, TriggerKind::Deterministic],
        &x,
        &t,
        &options,
    )
    .unwrap();
    let xi = c.laws[0].xi.as_ref().unwrap();
    assert_eq!(xi.decisive_checks, 0.0);
    assert!(xi.smallest_scaled_rho.unwrap() > xi.window[1]);
    assert!(c.xi_randomness_ends.is_none());
    assert_eq!(c.laws[0].runs, 20);
    for o in each_run(&p, TriggerKind::Stochastic, 20) {
        assert_eq!(o.events, runs[1][0].events);
    }
    for (s, d) in c.laws[0].players.iter().zip(&c.laws[1].players) {
        assert_eq!(s.broadcasts, d.broadcasts);
        assert_eq!(s.spread.broadcasts, 0.0);
    }
}

#[test]
fn the_default_period_is_at_least_one_check() {
    let text = common::files::TWO_PLAYER.replace("check_period = 0.01", "check_period = 0.2");
    let p = problem(&text);
    assert_eq!(p.algorithm.period, 0.2);
    let p = problem(common::files::TWO_PLAYER);
    assert_eq!(p.algorithm.period, 0.1);
}

#[test]
fn theorem_1_holds_yet_slow_checks_are_not_covered_and_diverge() {
    // witness: the two-player file satisfies Theorem 1, published and corrected (β = 100), but
    // events are checked every 0.01 s; between checks ẏ is held, and for the continuous law the
    // estimate of j evolves by y⁺ = y − hβ H_j (y − 1x_j), unstable once hβ λ_max(H_j) > 2
    let p = problem(common::files::TWO_PLAYER);
    let (_, theorem) = prerequisites(&p);
    for t in [&theorem.corrected, &theorem.published] {
        assert!(t.admissible, "{}: {:?}", t.variant, t.conditions);
    }
    let s = p.simulation.as_ref().unwrap();
    let h_beta = s.check_period * p.algorithm.beta;
    let lambda_max = (0..2)
        .map(|j| {
            p.network
                .estimate_block(j)
                .complex_eigenvalues()
                .iter()
                .map(|z| z.norm())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(h_beta * lambda_max > 2.0, "{h_beta} · {lambda_max}");
    let (r, _) = simulate(&p, TriggerKind::Continuous, &SimOptions::default());
    // the sampled theorem does not cover checks every 0.01: no envelope is claimed, and the
    // report says why instead of blaming Theorem 1
    let h_max = r.sampled.h_max.unwrap();
    assert!(h_max < s.check_period);
    let warning = r.sampled.warning.as_deref().unwrap();
    assert!(warning.contains("h_max") && warning.contains("not a counterexample"));
    assert_eq!(r.envelope.source.name(), "sampled");
    assert!(r.envelope.k_v.is_none() && r.envelope.first_violation.is_none());
    assert!(!r.converged);
    assert_eq!(r.exit_code(), 1);
    // with checks below h_max, V_h stays under V_h(0)e^{−k_v(h) t} for every covered law, and
    // the laws no theorem covers get no envelope
    let fast = problem(&two_player_fast());
    let (x, t) = prerequisites(&fast);
    let (c, _) = nse_check::audit::compare(
        &fast,
        &[
            TriggerKind::Stochastic,
            TriggerKind::Deterministic,
            TriggerKind::Static,
            TriggerKind::Dynamic,
            TriggerKind::Continuous,
        ],
        &x,
        &t,
        &SimOptions::default(),
    )
    .unwrap();
    for law in &c.laws {
        let covered = !matches!(law.law, TriggerKind::Static | TriggerKind::Dynamic);
        assert_eq!(law.envelope.k_v.is_some(), covered, "{:?}", law.law);
        assert!(law.envelope.first_violation.is_none(), "{:?}", law.law);
        if covered {
            assert!(
                law.envelope.max_ratio.unwrap() <= 1.0 + 1e-9,
                "{:?}",
                law.law
            );
        }
    }
}

/// The two-player file with checks every 0.001 s (which converges, see
/// `theorem_1_holds_yet_slow_checks_break_its_envelope`) under `law` with `horizon`.
fn fast_two_player(horizon: f64) -> String {
    common::files::TWO_PLAYER
        .replace("check_period = 0.01", "check_period = 0.001")
        .replace("horizon = 5.0", &format!("horizon = {horizon:?}"))
}

/// One run of [`fast_two_player`].
fn two_player_run(horizon: f64, law: TriggerKind, record: Record) -> RunOutput {
    let text = fast_two_player(horizon);
    let p = problem(&text);
    let (x, t) = prerequisites(&p);
    let mut setup =
        sim::setup(&p, &x, &t, OwnEstimate::Ode, TriggerKind::Stochastic, true).unwrap();
    // `run_law` puts the sampled theorem's k_v(h) here; these tests exercise the run's own
    // bookkeeping of the ratio, so any rate does
    setup.envelope_k_v = Some(0.1);
    let mut l = trigger::law_for(law, &p.algorithm, p.players());
    dynamics::run(&setup, l.as_mut(), &mut sim::run_rng(7, 0), record)
}

#[test]
fn decimated_series_keep_each_bins_worst_check() {
    // 1999 checks: every check is a point; 5997 checks: bins of 3 checks, the first 1999 of
    // them the same checks as the short run (the same law, seed and state)
    let short = two_player_run(1.999, TriggerKind::Stochastic, Record::default());
    let long = two_player_run(5.997, TriggerKind::Stochastic, Record::default());
    assert!(short.failure.is_none() && long.failure.is_none());
    assert_eq!(short.times.len(), 2000);
    assert_eq!(short.error, short.error_max);
    assert!(long.times.len() <= dynamics::MAX_SERIES_POINTS);
    assert_eq!(long.times.len(), 2000);
    assert!((long.times.last().unwrap() - 5.997).abs() < 1e-9);
    for b in 1..=666 {
        let checks = 3 * b - 2..=3 * b;
        let worst = checks
            .clone()
            .map(|k| short.error[k])
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(long.error_max[b], worst, "bin {b}");
        assert_eq!(
            long.error[b],
            short.error[3 * b],
            "bin {b}: the value at its last check"
        );
        assert_eq!(long.times[b], short.times[3 * b]);
        let worst_eps = checks
            .map(|k| short.estimate_error_max[k])
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(long.estimate_error_max[b], worst_eps, "bin {b}");
        // the envelope ratio likewise
        let (ls, ss) = (
            long.envelope.as_ref().unwrap(),
            short.envelope.as_ref().unwrap(),
        );
        let worst_ratio = (3 * b - 2..=3 * b)
            .map(|k| ss.ratio_max[k])
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(ls.ratio_max[b], worst_ratio, "bin {b}");
    }
}

#[test]
fn a_run_keeps_bounded_series_events_and_trajectory_whatever_the_horizon() {
    // the continuous law broadcasts at every check: 2 × 60000 broadcasts over 60 s
    let record = Record {
        events: true,
        trajectory: true,
    };
    let o = two_player_run(60.0, TriggerKind::Continuous, record);
    assert!(o.failure.is_none());
    assert_eq!(o.players[0].broadcasts, 60_000);
    assert!(o.times.len() <= dynamics::MAX_SERIES_POINTS);
    assert!((o.times.last().unwrap() - 60.0).abs() < 1e-9);
    let kept: usize = o.events.iter().map(|e| e.len()).sum();
    assert_eq!(kept, dynamics::MAX_RECORDED_EVENTS);
    assert!(!o.events_complete);
    let traj = o.trajectory.as_ref().unwrap();
    assert_eq!(traj.times, o.times);
    assert_eq!(traj.x.len(), traj.times.len());
    // the report's series too
    let p = problem(&fast_two_player(60.0));
    let (r, first) = simulate(&p, TriggerKind::Continuous, &SimOptions::default());
    assert_eq!(r.series.times.len(), o.times.len());
    assert_eq!(r.players[0].broadcasts, 60_000.0);
    assert!((r.communication_rate.unwrap() - 1.0).abs() < 1e-12);
    assert_eq!(first[0].events, o.events);
}

#[test]
fn the_verdict_on_a_decimated_grid_is_the_same_on_the_example() {
    // horizon 70 (2800 checks, bins of 2): still converged, and the worst error at the horizon is
    // at least that of the undecimated run's last check
    let p = problem(&EXAMPLE.replace("horizon = 35.0", "horizon = 70.0"));
    let options = SimOptions {
        runs: Some(2),
        ..SimOptions::default()
    };
    let (r, _) = simulate(&p, TriggerKind::Stochastic, &options);
    assert_eq!(r.series.times.len(), 1401);
    assert!(r.converged, "{:?}", r.verdict);
    assert_eq!(r.exit_code(), 0);
}

/// `SimOptions::lyapunov = false` (the suggestion's short simulation) drops V and the envelope
/// and nothing else: the broadcasts, the communication rate and the errors are those of the
/// run with V, to the bit (V is read, never fed back).
#[test]
fn a_simulation_without_v_differs_only_in_v() {
    let p = random_example();
    let (with, with_runs) = simulate(&p, TriggerKind::Stochastic, &SimOptions::default());
    let (without, without_runs) = simulate(
        &p,
        TriggerKind::Stochastic,
        &SimOptions {
            lyapunov: false,
            ..SimOptions::default()
        },
    );
    assert!(with_runs.iter().all(|r| r.lyapunov.is_some()));
    assert!(without_runs.iter().all(|r| r.lyapunov.is_none()));
    assert!(without.envelope.max_ratio.is_none());
    assert_eq!(with.communication_rate, without.communication_rate);
    assert!(with.communication_rate.is_some_and(|g| g > 0.0));
    assert_eq!(with.final_error, without.final_error);
    let broadcasts = |r: &SimReport| r.players.iter().map(|pl| pl.broadcasts).collect::<Vec<_>>();
    assert_eq!(broadcasts(&with), broadcasts(&without));
    for (a, b) in with_runs.iter().zip(&without_runs) {
        assert_eq!(a.error, b.error);
    }
}
