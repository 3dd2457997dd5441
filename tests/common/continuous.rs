//! The continuous-mode algorithm of `certify` on LQ games: the game on a box and the check that
//! RK4 trajectories stay under a certified envelope.

use nalgebra::{DMatrix, DVector};
use nse_check::certify::linear::simulate_continuous;
use nse_check::certify::lmi::LqSystem;
use nse_check::game::{CostModel, Game, LinearQuadratic};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The LQ game F(x) = M x + b on the box [lower, upper]^N.
pub fn lq_game(m: &DMatrix<f64>, b: &DVector<f64>, lower: f64, upper: f64) -> Game {
    let n = b.len();
    Game {
        lower: DVector::from_element(n, lower),
        upper: DVector::from_element(n, upper),
        cost: CostModel::LinearQuadratic(LinearQuadratic {
            matrix: m.clone(),
            offset: b.clone(),
        }),
    }
}

/// RK4 trajectories (step 0.01) of the continuous-mode algorithm from `starts` random
/// (x0 ∈ [0, 10]^N, y0 ∈ [−5, 15]^{N²}) stay under ‖z(t)‖ ≤ `envelope`·‖z(0)‖ e^{−`rate` t} on
/// [0, `horizon`] (RK4 error ~1e-9 relative; the 1e-9‖z(0)‖ floor covers the rounding near
/// zero). Returns the trajectories (t, ‖z(t)‖).
#[allow(clippy::too_many_arguments)]
pub fn assert_under_envelope(
    game: &Game,
    sys: &LqSystem,
    b: &DVector<f64>,
    x_star: &DVector<f64>,
    (rate, envelope): (f64, f64),
    horizon: f64,
    starts: usize,
    rng: &mut ChaCha8Rng,
    case: usize,
) -> Vec<Vec<(f64, f64)>> {
    let n = b.len();
    (0..starts)
        .map(|_| {
            let x0: Vec<f64> = (0..n).map(|_| 10.0 * rng.random::<f64>()).collect();
            let y0: Vec<Vec<f64>> = (0..n)
                .map(|_| (0..n).map(|_| -5.0 + 20.0 * rng.random::<f64>()).collect())
                .collect();
            let traj = simulate_continuous(game, sys, b, x_star, &x0, &y0, horizon, 0.01);
            let z0 = traj[0].1;
            for &(t, e) in &traj {
                let bound = envelope * z0 * (-rate * t).exp() * (1.0 + 1e-6) + 1e-9 * z0;
                assert!(e <= bound, "case {case}: ‖z({t})‖ = {e} > envelope {bound}");
            }
            traj
        })
        .collect()
}
