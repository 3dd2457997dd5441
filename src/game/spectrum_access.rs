//! The spectrum access game of Section 5 (after Niyato and Hossain): player i leases x_i of
//! spectrum at the price p_i(x) = m_i + q_i S^τ with S = Σ_j x_j, earns r_i per unit of the
//! spectral efficiency u_i = log2(1 + 1.5 s_i / ln(0.2 / BER_i)), s_i = 10^(snr_db_i / 10), and pays
//!
//!   f_i(x) = x_i p_i(x) − r_i u_i x_i.
//!
//! Hence ∂f_i/∂x_i = m_i + q_i S^τ + q_i τ x_i S^{τ−1} − r_i u_i. With τ = 1 this is the
//! linear-quadratic game F(x) = M x + b with M_ij = q_i (1 + [i = j]) and b_i = m_i − r_i u_i.

use super::PseudoGradient;
use nalgebra::{DMatrix, DVector};

#[derive(Debug, Clone, PartialEq)]
pub struct SpectrumAccess {
    pub m: DVector<f64>,
    pub q: DVector<f64>,
    pub r: DVector<f64>,
    pub snr_db: DVector<f64>,
    pub ber_target: DVector<f64>,
    pub tau: DVector<f64>,
}

impl SpectrumAccess {
    /// u_i = log2(1 + 1.5 s_i / ln(0.2 / BER_i)).
    pub fn spectral_efficiency(&self, i: usize) -> f64 {
        let snr = 10f64.powf(self.snr_db[i] / 10.0);
        (1.0 + 1.5 * snr / (0.2 / self.ber_target[i]).ln()).log2()
    }

    fn is_linear(&self) -> bool {
        self.tau.iter().all(|&t| t == 1.0)
    }
}

/// S^p for S ≥ 0, with 0^p = 0 for p > 0 and 0^0 = 1.
fn pow_nonneg(s: f64, p: f64) -> f64 {
    if p == 0.0 {
        1.0
    } else {
        s.max(0.0).powf(p)
    }
}

impl PseudoGradient for SpectrumAccess {
    fn players(&self) -> usize {
        self.m.len()
    }

    fn partial_gradient(&self, i: usize, point: &[f64]) -> f64 {
        let s: f64 = point.iter().sum();
        let tau = self.tau[i];
        self.m[i]
            + self.q[i] * pow_nonneg(s, tau)
            + self.q[i] * tau * point[i] * pow_nonneg(s, tau - 1.0)
            - self.r[i] * self.spectral_efficiency(i)
    }

    /// ∂F_i/∂x_j = q_i τ S^{τ−1} (1 + [i = j]) + q_i τ (τ−1) x_i S^{τ−2}.
    fn jacobian(&self, x: &DVector<f64>) -> DMatrix<f64> {
        let n = self.players();
        let s: f64 = x.sum();
        DMatrix::from_fn(n, n, |i, j| {
            let tau = self.tau[i];
            let g = tau * pow_nonneg(s, tau - 1.0);
            let curvature = if tau == 1.0 || s <= 0.0 {
                0.0
            } else {
                tau * (tau - 1.0) * x[i] * s.powf(tau - 2.0)
            };
            self.q[i] * (g * if i == j { 2.0 } else { 1.0 } + curvature)
        })
    }

    /// Over a box with lower ≥ 0 (validated), S ∈ [S_lo, S_hi] and 0 ≤ x_i/S ≤ 1, so with
    /// g(S) = τ S^{τ−1} increasing for τ ≥ 1:
    /// J_ij ∈ [q_i g(S_lo)(1 + [i=j]), q_i g(S_hi)(1 + [i=j] + (τ − 1))].
    fn jacobian_enclosure(
        &self,
        lower: &DVector<f64>,
        upper: &DVector<f64>,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.players();
        let s_lo: f64 = lower.sum().max(0.0);
        let s_hi: f64 = upper.sum().max(0.0);
        let lo = DMatrix::from_fn(n, n, |i, j| {
            let tau = self.tau[i];
            let diag = if i == j { 2.0 } else { 1.0 };
            self.q[i] * tau * pow_nonneg(s_lo, tau - 1.0) * diag
        });
        let hi = DMatrix::from_fn(n, n, |i, j| {
            let tau = self.tau[i];
            let diag = if i == j { 2.0 } else { 1.0 };
            self.q[i] * tau * pow_nonneg(s_hi, tau - 1.0) * (diag + (tau - 1.0))
        });
        (lo, hi)
    }

    fn affine(&self) -> Option<(DMatrix<f64>, DVector<f64>)> {
        if !self.is_linear() {
            return None;
        }
        let n = self.players();
        let m = DMatrix::from_fn(n, n, |i, j| self.q[i] * if i == j { 2.0 } else { 1.0 });
        let b = DVector::from_fn(n, |i, _| {
            self.m[i] - self.r[i] * self.spectral_efficiency(i)
        });
        Some((m, b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example(tau: f64) -> SpectrumAccess {
        SpectrumAccess {
            m: DVector::from_vec(vec![5.7, 10.7]),
            q: DVector::from_vec(vec![1.1, 1.2]),
            r: DVector::from_vec(vec![20.0, 20.0]),
            snr_db: DVector::from_vec(vec![12.0, 14.0]),
            ber_target: DVector::from_vec(vec![1e-4, 1e-4]),
            tau: DVector::from_vec(vec![tau, tau]),
        }
    }

    #[test]
    fn spectral_efficiency_by_hand() {
        // s = 10^1.2 = 15.8489, ln(2000) = 7.6009, 1 + 1.5 s / ln = 4.12770, log2 = 2.04535
        let u = example(1.0).spectral_efficiency(0);
        assert!((u - 2.045_35).abs() < 1e-4, "{u}");
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        for tau in [1.0, 1.5, 2.0] {
            let g = example(tau);
            let x = DVector::from_vec(vec![3.0, 5.0]);
            let j = g.jacobian(&x);
            let h = 1e-6;
            for c in 0..2 {
                let mut xp = x.clone();
                xp[c] += h;
                let mut xm = x.clone();
                xm[c] -= h;
                let fd = (g.pseudo_gradient(&xp) - g.pseudo_gradient(&xm)) / (2.0 * h);
                for r in 0..2 {
                    assert!((fd[r] - j[(r, c)]).abs() < 1e-6, "tau {tau}: {fd} vs {j}");
                }
            }
        }
    }

    #[test]
    fn linear_case_is_affine_and_consistent() {
        let g = example(1.0);
        let (m, b) = g.affine().unwrap();
        let x = DVector::from_vec(vec![1.0, 2.0]);
        assert!((&m * &x + b - g.pseudo_gradient(&x)).norm() < 1e-12);
        assert!(example(1.5).affine().is_none());
    }
}
