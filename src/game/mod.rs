//! The game Γ = {𝒫, 𝒳, f} (Section 2.1): box action sets 𝒳_i = [lower_i, upper_i] and the cost
//! models behind one trait, [`PseudoGradient`], which gives F(x) of Assumption 2, the partial
//! gradients ∂f_i/∂x_i at a player's estimate y_i used by (x_dyn), and the Jacobian.

mod constants;
mod linear_quadratic;
mod spectrum_access;

pub use constants::{game_constants, ConstantsScope, GameConstants};
pub use linear_quadratic::LinearQuadratic;
pub use spectrum_access::SpectrumAccess;

use nalgebra::{DMatrix, DVector};

/// What every cost model provides.
pub trait PseudoGradient: Send + Sync {
    /// N.
    fn players(&self) -> usize;

    /// ∂f_i/∂x_i evaluated at the action profile `point` (length N). In (x_dyn) `point` is
    /// player i's estimate y_i.
    fn partial_gradient(&self, i: usize, point: &[f64]) -> f64;

    /// F(x) = [∂f_1/∂x_1(x), …, ∂f_N/∂x_N(x)]ᵀ (Assumption 2).
    fn pseudo_gradient(&self, x: &DVector<f64>) -> DVector<f64> {
        DVector::from_fn(self.players(), |i, _| {
            self.partial_gradient(i, x.as_slice())
        })
    }

    /// The Jacobian ∂F/∂x at x.
    fn jacobian(&self, x: &DVector<f64>) -> DMatrix<f64>;

    /// Entrywise bounds [J_lo, J_hi] of the Jacobian over the box [lower, upper].
    fn jacobian_enclosure(
        &self,
        lower: &DVector<f64>,
        upper: &DVector<f64>,
    ) -> (DMatrix<f64>, DMatrix<f64>);

    /// `Some((M, b))` when F(x) = M x + b exactly on all of ℝ^N.
    fn affine(&self) -> Option<(DMatrix<f64>, DVector<f64>)>;
}

/// The cost models `game.toml` can name.
#[derive(Debug, Clone, PartialEq)]
pub enum CostModel {
    LinearQuadratic(LinearQuadratic),
    SpectrumAccess(SpectrumAccess),
}

impl CostModel {
    fn inner(&self) -> &dyn PseudoGradient {
        match self {
            CostModel::LinearQuadratic(m) => m,
            CostModel::SpectrumAccess(m) => m,
        }
    }

    /// The name used in `game.toml` (`model = …`).
    pub fn name(&self) -> &'static str {
        match self {
            CostModel::LinearQuadratic(_) => "linear_quadratic",
            CostModel::SpectrumAccess(_) => "spectrum_access",
        }
    }
}

impl PseudoGradient for CostModel {
    fn players(&self) -> usize {
        self.inner().players()
    }
    fn partial_gradient(&self, i: usize, point: &[f64]) -> f64 {
        self.inner().partial_gradient(i, point)
    }
    fn pseudo_gradient(&self, x: &DVector<f64>) -> DVector<f64> {
        self.inner().pseudo_gradient(x)
    }
    fn jacobian(&self, x: &DVector<f64>) -> DMatrix<f64> {
        self.inner().jacobian(x)
    }
    fn jacobian_enclosure(
        &self,
        lower: &DVector<f64>,
        upper: &DVector<f64>,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        self.inner().jacobian_enclosure(lower, upper)
    }
    fn affine(&self) -> Option<(DMatrix<f64>, DVector<f64>)> {
        self.inner().affine()
    }
}

/// A game with box action sets 𝒳_i = [lower_i, upper_i].
#[derive(Debug, Clone, PartialEq)]
pub struct Game {
    pub lower: DVector<f64>,
    pub upper: DVector<f64>,
    pub cost: CostModel,
}

impl Game {
    pub fn players(&self) -> usize {
        self.lower.len()
    }

    /// P_𝒳(v): coordinatewise clamp onto the box.
    pub fn project(&self, v: &DVector<f64>) -> DVector<f64> {
        DVector::from_fn(v.len(), |i, _| self.project_coordinate(i, v[i]))
    }

    /// P_{𝒳_i}(v).
    pub fn project_coordinate(&self, i: usize, v: f64) -> f64 {
        v.clamp(self.lower[i], self.upper[i])
    }

    /// The natural map residual ‖x − P_𝒳(x − F(x))‖, zero exactly at the NE (eq: NE_property).
    ///
    /// Coordinate by coordinate it is F_i(x) where x_i − F_i(x) stays in [lower_i, upper_i] and
    /// x_i minus the bound it is clamped to otherwise; F_i is used directly so that a tiny
    /// residual is not lost to cancellation in x_i − (x_i − F_i).
    pub fn natural_residual(&self, x: &DVector<f64>) -> f64 {
        let f = self.cost.pseudo_gradient(x);
        natural_residual_of(x, &f, &self.lower, &self.upper)
    }
}

/// ‖x − P_[lower, upper](x − f)‖ evaluated without cancellation (see [`Game::natural_residual`]).
pub fn natural_residual_of(
    x: &DVector<f64>,
    f: &DVector<f64>,
    lower: &DVector<f64>,
    upper: &DVector<f64>,
) -> f64 {
    let mut sum = 0.0;
    for i in 0..x.len() {
        let step = x[i] - f[i];
        let r = if step < lower[i] {
            x[i] - lower[i]
        } else if step > upper[i] {
            x[i] - upper[i]
        } else {
            f[i]
        };
        sum += r * r;
    }
    sum.sqrt()
}
