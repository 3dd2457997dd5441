//! The game instance of the lifted map: the periodic law of a linear-quadratic game linearised
//! at an interior Nash equilibrium ([`GameLoop`], Φ(h) = I + h(A + B) + (h²/2) AB, module docs
//! of [`super`]), and its exact check-period limit h_linearised.

// `!(x < 1.0)` on purpose throughout: a NaN must fail every check, never pass one.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{first_unstable_period_by, PeriodScan};
use crate::certify::linear::complex_eigenvalues;
use crate::certify::lmi::{closed_loop_matrix, Layout, LqSystem};
use crate::game::{Game, PseudoGradient};
use crate::network::Digraph;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// The periodic law of an LQ game linearised at an interior x*, ż = A z + B z(t_k)
/// (module docs), with z ordered as [`Layout`]: ε_x,i at i, then ỹ_ij = y_ij − x*_j at
/// N + j·N + i (by estimated player j, so H is block diagonal). A reordering of z leaves the
/// spectrum of Φ(h) unchanged.
///
/// A + B is the continuous-mode closed loop of [`closed_loop_matrix`] with every projection
/// slope 1 (interior): its x rows are A (x follows the current y), its y rows are B (ẏ is held).
#[derive(Debug, Clone)]
pub struct GameLoop {
    /// N.
    pub players: usize,
    /// A + B.
    sum: DMatrix<f64>,
    /// AB (nonzero in the x rows only).
    product: DMatrix<f64>,
}

impl GameLoop {
    /// From M of F(x) = M x + b, the digraph and the step sizes of (c_x_dyn_et), (c_y_dyn_et).
    /// `None` when M is not N×N, N = `network.players()`.
    pub fn new(m: &DMatrix<f64>, network: &Digraph, alpha: f64, beta: f64) -> Option<Self> {
        let n = network.players();
        if m.shape() != (n, n) {
            return None;
        }
        let sys = LqSystem::new(m.clone(), network, alpha, beta);
        let sum = closed_loop_matrix(&sys, &DVector::from_element(n, 1.0));
        let dim = sum.nrows();
        // AB: A is the x rows of A + B, B the y rows
        let mut product = DMatrix::zeros(dim, dim);
        product
            .rows_mut(0, n)
            .copy_from(&(sum.rows(0, n).columns(n, dim - n) * sum.rows(n, dim - n)));
        Some(Self {
            players: n,
            sum,
            product,
        })
    }

    /// A: the x rows of the continuous loop, [0, −αG].
    pub fn a(&self) -> DMatrix<f64> {
        let mut a = self.sum.clone();
        a.rows_mut(self.players, self.dim() - self.players)
            .fill(0.0);
        a
    }

    /// B: the y rows of the continuous loop, [βH(1 ⊗ ·), −βH].
    pub fn b(&self) -> DMatrix<f64> {
        let mut b = self.sum.clone();
        b.rows_mut(0, self.players).fill(0.0);
        b
    }

    /// dim z = N + N².
    pub fn dim(&self) -> usize {
        self.sum.nrows()
    }

    /// A + B: the continuous-mode loop (every player broadcasting at every instant).
    pub fn continuous(&self) -> &DMatrix<f64> {
        &self.sum
    }

    /// Φ(h) = I + h(A + B) + (h²/2) AB, exact because A² = 0 (no matrix exponential needed).
    pub fn lifted_map(&self, h: f64) -> DMatrix<f64> {
        let dim = self.dim();
        let mut phi = &self.sum * h + &self.product * (0.5 * h * h);
        for p in 0..dim {
            phi[(p, p)] += 1.0;
        }
        phi
    }

    /// ρ(Φ(h)) − 1 without cancellation: Φ(h) = I + hK(h) with K(h) = (A + B) + (h/2)AB, so
    /// its eigenvalues are 1 + hμ_i (μ_i those of K(h)) and
    /// |1 + hμ| − 1 = h(2 Re μ + h|μ|²)/(|1 + hμ| + 1). Forming Φ(h) first loses the decay
    /// h|Re μ| of a slow mode in the rounding of 1 (seen: a spurious crossing at h ≈ 1e-8 with
    /// β‖H‖ ≈ 1e6).
    pub fn spectral_radius_excess(&self, h: f64) -> Option<f64> {
        let k = (&self.sum + &self.product * (0.5 * h)) * h;
        super::identity_plus_excess(&k)
    }

    /// The layout of z.
    pub fn layout(&self) -> Layout {
        Layout {
            n: self.players,
            event: false,
        }
    }
}

/// Largest N + N² [`h_linearised`] computes: each scanned h costs a dense nonsymmetric
/// eigenvalue problem of that size.
pub const MAX_LIFTED_DIM: usize = 2000;

/// The exact check-period limit of the periodic law linearised at x*, or why there is none.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct LinearisedLimit {
    /// h*_lin: the first check period at which ρ(Φ(h)) reaches 1 (relative accuracy 1e-4).
    pub h_linearised: Option<f64>,
    /// Why `h_linearised` is `null`.
    pub reason: Option<String>,
    /// max Re λ(A + B) of the continuous-mode linearised loop, when computed.
    pub spectral_abscissa_continuous: Option<f64>,
}

impl LinearisedLimit {
    fn none(reason: impl Into<String>, abscissa: Option<f64>) -> Self {
        Self {
            h_linearised: None,
            reason: Some(reason.into()),
            spectral_abscissa_continuous: abscissa,
        }
    }
}

/// x within a relative 1e-9 of `bound`.
fn near(x: f64, bound: f64) -> bool {
    (x - bound).abs() <= 1e-9 * bound.abs().max(1.0)
}

/// h*_lin of the periodic law (every player broadcasts at every check) of (c_x_dyn_et)–
/// (c_y_dyn_et), with y_ii an estimate like any other (the compact form), linearised at the
/// interior NE `x_star` of the linear-quadratic `game`: the first h with ρ(Φ(h)) = 1,
/// Φ(h) = I + h(A + B) + (h²/2)AB ([`GameLoop`]), found by [`super::first_unstable_period`].
///
/// The scan starts at 1/100 of the smallest per-mode Euler limit 2|Re λ|/|λ|² of the
/// continuous loop A + B (where ρ(Φ(h)) ≈ |1 + hλ| is still < 1) and is capped at 100 time
/// constants 100/|max Re λ| of its slowest mode.
///
/// `null` with a reason when: the game is not linear-quadratic (F not affine), x* has the wrong
/// length, is not an equilibrium or lies at a bound (the projection is then not linear near x*),
/// N + N² > [`MAX_LIFTED_DIM`], the continuous loop is not exponentially stable, or no crossing
/// is found below the cap.
pub fn h_linearised(
    game: &Game,
    network: &Digraph,
    alpha: f64,
    beta: f64,
    x_star: &[f64],
) -> LinearisedLimit {
    let n = game.players();
    if network.players() != n {
        return LinearisedLimit::none(
            format!(
                "the network has {} players but the game has {n}",
                network.players()
            ),
            None,
        );
    }
    if x_star.len() != n {
        return LinearisedLimit::none(
            format!(
                "x* has {} entries but the game has {n} players",
                x_star.len()
            ),
            None,
        );
    }
    if !(alpha > 0.0 && alpha.is_finite() && beta > 0.0 && beta.is_finite()) {
        return LinearisedLimit::none(
            format!("α = {alpha} and β = {beta} must be finite and > 0"),
            None,
        );
    }
    let Some((m, b)) = game.cost.affine() else {
        return LinearisedLimit::none(
            format!(
                "the {} cost is not linear-quadratic (F is not affine{}): the loop is not linear",
                game.cost.name(),
                if game.cost.name() == "spectrum_access" {
                    ", τ ≠ 1"
                } else {
                    ""
                }
            ),
            None,
        );
    };
    if !x_star.iter().all(|v| v.is_finite()) {
        return LinearisedLimit::none("x* has a non-finite entry", None);
    }
    let at_bound: Vec<String> = (0..n)
        .filter(|&i| near(x_star[i], game.lower[i]) || near(x_star[i], game.upper[i]))
        .map(|i| (i + 1).to_string())
        .collect();
    if !at_bound.is_empty() {
        return LinearisedLimit::none(
            format!(
                "x* is at a bound for players {}: the loop is not linear near x*",
                at_bound.join(", ")
            ),
            None,
        );
    }
    let x = DVector::from_column_slice(x_star);
    // at an interior NE, F(x*) = 0 (eq: NE_property)
    let f = &m * &x + &b;
    let scale = 1.0 + b.amax() + m.amax() * x.amax();
    if !(f.amax() <= 1e-6 * scale) {
        return LinearisedLimit::none(
            format!(
                "x* is not an interior equilibrium: max_i |F_i(x*)| = {:.3e} (an interior NE has F(x*) = 0)",
                f.amax()
            ),
            None,
        );
    }
    let dim = n + n * n;
    if dim > MAX_LIFTED_DIM {
        return LinearisedLimit::none(
            format!(
                "N + N² = {dim} exceeds {MAX_LIFTED_DIM}: every scanned h would cost a dense \
                 eigenvalue problem of that size; not computed"
            ),
            None,
        );
    }
    let Some(lifted) = GameLoop::new(&m, network, alpha, beta) else {
        return LinearisedLimit::none("M of F(x) = M x + b is not N×N", None);
    };
    let Some(eigenvalues) = complex_eigenvalues(lifted.continuous()) else {
        return LinearisedLimit::none(
            "the eigenvalues of the continuous loop A + B could not be computed",
            None,
        );
    };
    let abscissa = eigenvalues
        .iter()
        .map(|c| c.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let modulus = eigenvalues.iter().map(|c| c.norm()).fold(0.0, f64::max);
    if !(abscissa < -1e-10 * modulus) {
        return LinearisedLimit::none(
            format!(
                "the continuous loop is not exponentially stable: max Re λ(A + B) = {abscissa:.3e}"
            ),
            Some(abscissa),
        );
    }
    // per-mode Euler limit: |1 + hλ| < 1 ⇔ h < 2|Re λ|/|λ|²
    let euler = eigenvalues
        .iter()
        .map(|c| 2.0 * c.re.abs() / c.norm_sqr())
        .fold(f64::INFINITY, f64::min);
    let scan = PeriodScan::new(1e-2 * euler, 100.0 / abscissa.abs());
    match first_unstable_period_by(|h| lifted.spectral_radius_excess(h), &scan) {
        Ok(h) => LinearisedLimit {
            h_linearised: Some(h),
            reason: None,
            spectral_abscissa_continuous: Some(abscissa),
        },
        Err(e) => LinearisedLimit::none(e.to_string(), Some(abscissa)),
    }
}

#[cfg(test)]
mod tests {
    use super::super::{lifted_map, spectral_radius};
    use super::*;
    use crate::game::{CostModel, LinearQuadratic};

    fn ring(n: usize) -> Digraph {
        let a = DMatrix::from_fn(n, n, |i, j| if j == (i + n - 1) % n { 1.0 } else { 0.0 });
        Digraph::from_adjacency(a).unwrap()
    }

    fn lq(m: DMatrix<f64>, x_star: &[f64], bound: f64) -> Game {
        let n = m.nrows();
        let b = -(&m * DVector::from_column_slice(x_star));
        Game {
            lower: DVector::from_element(n, -bound),
            upper: DVector::from_element(n, bound),
            cost: CostModel::LinearQuadratic(LinearQuadratic {
                matrix: m,
                offset: b,
            }),
        }
    }

    /// A and B straight from the formulas, z ordered with y_ij at N + i·N + j as in
    /// `sim::dynamics`: ẋ_i = −α Σ_j M_ij ỹ_ij, (Hv)_ij = Σ_k a_ik (v_ij − v_kj) + a_ij v_ij.
    fn by_formula(
        m: &DMatrix<f64>,
        g: &Digraph,
        alpha: f64,
        beta: f64,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = g.players();
        let dim = n + n * n;
        let y = |i: usize, j: usize| n + i * n + j;
        let mut a = DMatrix::zeros(dim, dim);
        let mut b = DMatrix::zeros(dim, dim);
        for i in 0..n {
            for j in 0..n {
                a[(i, y(i, j))] = -alpha * m[(i, j)];
                // ẏ_ij = −β [Σ_k a_ik (ŷ_ij − ŷ_kj) + a_ij (ŷ_ij − x̂_j)]
                for k in g.in_neighbours(i) {
                    let w = g.weight(i, k);
                    b[(y(i, j), y(i, j))] -= beta * w;
                    b[(y(i, j), y(k, j))] += beta * w;
                }
                b[(y(i, j), y(i, j))] -= beta * g.weight(i, j);
                b[(y(i, j), j)] += beta * g.weight(i, j);
            }
        }
        (a, b)
    }

    #[test]
    fn sampled_game_loop_is_the_formula_reordered() {
        let n = 3;
        let mut adjacency = ring(n).adjacency().clone();
        adjacency[(0, 1)] = 0.7;
        let g = Digraph::from_adjacency(adjacency).unwrap();
        let m = DMatrix::from_row_slice(3, 3, &[2.0, 0.3, -0.2, 0.1, 1.7, 0.4, -0.3, 0.2, 2.2]);
        let (alpha, beta) = (0.4, 1.3);
        let lp = GameLoop::new(&m, &g, alpha, beta).unwrap();
        let (a, b) = by_formula(&m, &g, alpha, beta);
        // permutation: formula index (y_ij at n + i n + j) → layout index
        let lay = lp.layout();
        let mut perm = vec![0; n + n * n];
        for i in 0..n {
            perm[i] = lay.x(i);
            for j in 0..n {
                perm[n + i * n + j] = lay.y(i, j);
            }
        }
        for p in 0..perm.len() {
            for q in 0..perm.len() {
                assert_eq!(a[(p, q)], lp.a()[(perm[p], perm[q])], "A at {p},{q}");
                assert!(
                    (b[(p, q)] - lp.b()[(perm[p], perm[q])]).abs() < 1e-15,
                    "B at {p},{q}"
                );
            }
        }
        assert_eq!((lp.a() * lp.a()).amax(), 0.0);
    }

    #[test]
    fn sampled_closed_form_equals_the_matrix_exponential() {
        let g = ring(3);
        let m = DMatrix::from_row_slice(3, 3, &[2.0, 0.3, -0.2, 0.1, 1.7, 0.4, -0.3, 0.2, 2.2]);
        let lp = GameLoop::new(&m, &g, 0.4, 1.3).unwrap();
        for h in [0.01, 0.3, 1.0, 2.5] {
            let closed = lp.lifted_map(h);
            let expm = lifted_map(&lp.a(), &lp.b(), h).unwrap();
            let err = (&closed - &expm).amax();
            assert!(err < 1e-12 * (1.0 + closed.amax()), "h = {h}: {err:e}");
        }
    }

    #[test]
    fn sampled_h_linearised_of_a_small_game_and_its_reasons() {
        let m = DMatrix::from_row_slice(3, 3, &[2.0, 0.3, -0.2, 0.3, 1.7, 0.4, -0.2, 0.4, 2.2]);
        let g = ring(3);
        let x_star = [0.5, -1.0, 1.5];
        let game = lq(m.clone(), &x_star, 5.0);
        let r = h_linearised(&game, &g, 0.4, 1.3, &x_star);
        let h = r.h_linearised.unwrap_or_else(|| panic!("{r:?}"));
        assert!(r.reason.is_none());
        assert!(r.spectral_abscissa_continuous.unwrap() < 0.0);
        let lp = GameLoop::new(&m, &g, 0.4, 1.3).unwrap();
        let rho = |h: f64| spectral_radius(&lp.lifted_map(h)).unwrap();
        assert!(rho(0.999 * h) < 1.0 && rho(1.001 * h) > 1.0, "{h}");

        // x* at a bound
        let at_bound = [0.5, -1.0, 5.0];
        let r = h_linearised(&lq(m.clone(), &at_bound, 5.0), &g, 0.4, 1.3, &at_bound);
        assert!(r.h_linearised.is_none());
        assert!(r.reason.unwrap().contains("at a bound for players 3"));
        // not an equilibrium
        let r = h_linearised(&game, &g, 0.4, 1.3, &[0.0, 0.0, 0.0]);
        assert!(r.reason.unwrap().contains("not an interior equilibrium"));
        // wrong length
        let r = h_linearised(&game, &g, 0.4, 1.3, &[0.0, 0.0]);
        assert!(r.reason.unwrap().contains("2 entries"));
        // an unstable continuous loop: M with a negative eigenvalue
        let bad = DMatrix::from_row_slice(3, 3, &[-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
        let r = h_linearised(&lq(bad, &x_star, 5.0), &g, 0.4, 1.3, &x_star);
        assert!(
            r.reason
                .as_deref()
                .unwrap_or("")
                .contains("not exponentially stable"),
            "{r:?}"
        );
        assert!(r.spectral_abscissa_continuous.unwrap() > 0.0);
    }

    #[test]
    fn sampled_size_cap_is_checked_before_any_work() {
        let n = 45; // 45 + 45² = 2070 > 2000
        let x_star = vec![0.0; n];
        let game = lq(DMatrix::identity(n, n), &x_star, 1.0);
        let r = h_linearised(&game, &ring(n), 0.1, 1.0, &x_star);
        assert!(r.reason.unwrap().contains("2070 exceeds 2000"));
    }
}
