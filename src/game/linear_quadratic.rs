//! Linear-quadratic games: F(x) = M x + b, i.e.
//! f_i(x) = ½ M_ii x_i² + Σ_{j≠i} M_ij x_i x_j + b_i x_i.

use super::PseudoGradient;
use nalgebra::{DMatrix, DVector};

#[derive(Debug, Clone, PartialEq)]
pub struct LinearQuadratic {
    /// M.
    pub matrix: DMatrix<f64>,
    /// b.
    pub offset: DVector<f64>,
}

impl PseudoGradient for LinearQuadratic {
    fn players(&self) -> usize {
        self.offset.len()
    }

    /// ∂f_i/∂x_i(y) = Σ_j M_ij y_j + b_i.
    fn partial_gradient(&self, i: usize, point: &[f64]) -> f64 {
        let row = self.matrix.row(i);
        row.iter().zip(point).map(|(m, y)| m * y).sum::<f64>() + self.offset[i]
    }

    fn pseudo_gradient(&self, x: &DVector<f64>) -> DVector<f64> {
        &self.matrix * x + &self.offset
    }

    fn jacobian(&self, _x: &DVector<f64>) -> DMatrix<f64> {
        self.matrix.clone()
    }

    fn jacobian_enclosure(
        &self,
        _lower: &DVector<f64>,
        _upper: &DVector<f64>,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        (self.matrix.clone(), self.matrix.clone())
    }

    fn affine(&self) -> Option<(DMatrix<f64>, DVector<f64>)> {
        Some((self.matrix.clone(), self.offset.clone()))
    }
}
