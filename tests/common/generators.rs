//! Seeded random generators: strongly connected (and arbitrary) digraphs, strongly monotone
//! linear-quadratic games on boxes, and a reference solver for their Nash equilibrium.

use nalgebra::{DMatrix, DVector};
use nse_check::game::{CostModel, Game, LinearQuadratic};
use nse_check::network::Digraph;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A random strongly connected digraph on n nodes: a directed cycle through a random permutation
/// (which makes it strongly connected) plus each other edge with probability `density`, weights
/// uniform in [0.2, 2].
pub fn strongly_connected_digraph(n: usize, density: f64, seed: u64) -> Digraph {
    let mut r = rng(seed);
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = r.random_range(0..=i);
        order.swap(i, j);
    }
    let mut a = DMatrix::zeros(n, n);
    for k in 0..n {
        let from = order[k];
        let to = order[(k + 1) % n];
        a[(to, from)] = r.random_range(0.2..2.0);
    }
    for i in 0..n {
        for j in 0..n {
            if i != j && a[(i, j)] == 0.0 && r.random_bool(density) {
                a[(i, j)] = r.random_range(0.2..2.0);
            }
        }
    }
    Digraph::from_adjacency(a).expect("valid weights")
}

/// A random digraph that may or may not be strongly connected (each edge with probability p).
pub fn random_digraph(n: usize, p: f64, seed: u64) -> Digraph {
    let mut r = rng(seed);
    let a = DMatrix::from_fn(n, n, |i, j| {
        if i != j && r.random_bool(p) {
            r.random_range(0.2..2.0)
        } else {
            0.0
        }
    });
    Digraph::from_adjacency(a).expect("valid weights")
}

/// M with diagonal 0.8 + U(0, 1) and off-diagonal U(−½, ½)/n: strictly diagonally dominant,
/// so M + Mᵀ ≻ 0 (a strongly monotone LQ game), not symmetric.
pub fn diagonally_dominant_matrix(n: usize, r: &mut ChaCha8Rng) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            0.8 + r.random::<f64>()
        } else {
            (r.random::<f64>() - 0.5) / n as f64
        }
    })
}

/// M = G Gᵀ/n + m0 I + s (K − Kᵀ): sym(M) ⪰ m0 I, so μ ≥ m0 > 0.
pub fn strongly_monotone_matrix(n: usize, m0: f64, skew: f64, r: &mut ChaCha8Rng) -> DMatrix<f64> {
    let g = DMatrix::from_fn(n, n, |_, _| r.random_range(-1.0..1.0));
    let k = DMatrix::from_fn(n, n, |_, _| r.random_range(-1.0..1.0));
    &g * g.transpose() / n as f64 + DMatrix::identity(n, n) * m0 + (&k - k.transpose()) * skew
}

/// A strongly monotone linear-quadratic game on a box that cuts the unconstrained solution in
/// some coordinates, so that some bounds are active at x*.
pub fn monotone_lq_game(n: usize, seed: u64) -> Game {
    let mut r = rng(seed);
    let m = strongly_monotone_matrix(
        n,
        r.random_range(0.3..1.5),
        r.random_range(0.0..0.5),
        &mut r,
    );
    let b = DVector::from_fn(n, |_, _| r.random_range(-5.0..5.0));
    let unconstrained = m.clone().lu().solve(&(-&b)).expect("M is non-singular");
    let mut lower = DVector::zeros(n);
    let mut upper = DVector::zeros(n);
    for i in 0..n {
        let u = unconstrained[i];
        match r.random_range(0..4) {
            // the bound cuts through the unconstrained solution
            0 => {
                lower[i] = u + r.random_range(0.1..1.0);
                upper[i] = lower[i] + r.random_range(0.5..3.0);
            }
            1 => {
                upper[i] = u - r.random_range(0.1..1.0);
                lower[i] = upper[i] - r.random_range(0.5..3.0);
            }
            _ => {
                lower[i] = u - r.random_range(0.5..3.0);
                upper[i] = u + r.random_range(0.5..3.0);
            }
        }
    }
    Game {
        lower,
        upper,
        cost: CostModel::LinearQuadratic(LinearQuadratic {
            matrix: m,
            offset: b,
        }),
    }
}

/// The projected fixed-point iteration x ← P_𝒳(x − γ F(x)) with γ = μ/L², a contraction for
/// μ-strongly monotone, L-Lipschitz F; run until the step is below `tol`.
pub fn projected_fixed_point(game: &Game, mu: f64, lipschitz: f64, tol: f64) -> DVector<f64> {
    use nse_check::game::PseudoGradient;
    let gamma = mu / (lipschitz * lipschitz);
    let mut x = (&game.lower + &game.upper) * 0.5;
    for _ in 0..2_000_000 {
        let f = game.cost.pseudo_gradient(&x);
        let next = game.project(&(&x - f * gamma));
        let step = (&next - &x).norm();
        x = next;
        if step < tol {
            break;
        }
    }
    x
}
