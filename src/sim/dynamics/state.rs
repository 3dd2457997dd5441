//! The state of one run between checks and the quantities read from it: ẏ from the graph
//! (c_y_dyn_et), the gradients ∂f_i/∂x_i(y_i(t)) (exact along the straight line of y), the
//! event errors and consensus terms of (ET_law), V and the divergence test.

use super::{norm2, LyapunovWeights, OwnEstimate, RunSetup};
use crate::game::{Game, PseudoGradient};

pub(super) struct State {
    pub(super) n: usize,
    pub(super) x: Vec<f64>,
    /// y at the start of the current check interval.
    pub(super) y_base: Vec<f64>,
    /// y at the current time.
    pub(super) y: Vec<f64>,
    pub(super) x_hat: Vec<f64>,
    pub(super) y_hat: Vec<f64>,
    pub(super) y_dot: Vec<f64>,
    /// F(x) = M x + b (row-major M, b) when the cost model is affine: then
    /// ∂f_i/∂x_i(y_i(t_base + τ)) = g_base_i + τ g_slope_i exactly, O(1) per evaluation.
    pub(super) affine: Option<(Vec<f64>, Vec<f64>)>,
    pub(super) g_base: Vec<f64>,
    pub(super) g_slope: Vec<f64>,
}

impl State {
    /// ẏ of (c_y_dyn_et) from the graph: O(|E|·N).
    pub(super) fn compute_y_dot(&mut self, setup: &RunSetup) {
        let n = self.n;
        let beta = setup.beta;
        for i in 0..n {
            let row = &mut self.y_dot[i * n..(i + 1) * n];
            row.fill(0.0);
            let yi = &self.y_hat[i * n..(i + 1) * n];
            for &(k, a) in &setup.in_neighbours[i] {
                let yk = &self.y_hat[k * n..(k + 1) * n];
                for j in 0..n {
                    row[j] += a * (yi[j] - yk[j]);
                }
                // pinning term a_ij (ŷ_ij − x̂_j) of B_0 for the estimate of j = k
                row[k] += a * (yi[k] - self.x_hat[k]);
            }
            for v in row.iter_mut() {
                *v *= -beta;
            }
            if setup.own_estimate == OwnEstimate::Action {
                row[i] = 0.0;
            }
        }
    }

    /// ∂f_i/∂x_i at y_i(t_base + τ) with the own entry replaced by `own`.
    pub(super) fn gradient_with_own(
        &self,
        game: &Game,
        i: usize,
        tau: f64,
        own: f64,
        point: &mut [f64],
    ) -> f64 {
        let n = self.n;
        if let Some((m, _)) = self.affine.as_ref() {
            let yii = self.y_base[i * n + i] + tau * self.y_dot[i * n + i];
            return self.g_base[i] + tau * self.g_slope[i] + m[i * n + i] * (own - yii);
        }
        for j in 0..n {
            point[j] = self.y_base[i * n + j] + tau * self.y_dot[i * n + j];
        }
        point[i] = own;
        game.cost.partial_gradient(i, point)
    }

    /// g_base_i = M_i·y_i(t_base) + b_i and g_slope_i = M_i·ẏ_i (affine models only); called
    /// whenever y_base or ẏ changes.
    pub(super) fn refresh_affine(&mut self) {
        let n = self.n;
        if let Some((m, b)) = self.affine.as_ref() {
            for i in 0..n {
                let row = &m[i * n..(i + 1) * n];
                let yb = &self.y_base[i * n..(i + 1) * n];
                let yd = &self.y_dot[i * n..(i + 1) * n];
                let mut gb = b[i];
                let mut gs = 0.0;
                for j in 0..n {
                    gb += row[j] * yb[j];
                    gs += row[j] * yd[j];
                }
                self.g_base[i] = gb;
                self.g_slope[i] = gs;
            }
        }
    }

    /// e_{x_i}² + ‖e_{y_i}‖².
    pub(super) fn event_error2(&self, i: usize) -> f64 {
        let n = self.n;
        let ex = self.x_hat[i] - self.x[i];
        let ey: f64 = (0..n)
            .map(|j| {
                let d = self.y_hat[i * n + j] - self.y[i * n + j];
                d * d
            })
            .sum();
        ex * ex + ey
    }

    /// ‖Σ_j a_ij Δ_ij‖², Δ_ij = ŷ_i − ŷ_j.
    pub(super) fn consensus2(&self, i: usize, setup: &RunSetup, scratch: &mut [f64]) -> f64 {
        let n = self.n;
        scratch.fill(0.0);
        let yi = &self.y_hat[i * n..(i + 1) * n];
        for &(k, a) in &setup.in_neighbours[i] {
            let yk = &self.y_hat[k * n..(k + 1) * n];
            for j in 0..n {
                scratch[j] += a * (yi[j] - yk[j]);
            }
        }
        scratch.iter().map(|v| v * v).sum()
    }

    /// g_i = ∂f_i/∂x_i(y_i(t_base + τ)) for every i.
    pub(super) fn gradients(&self, game: &Game, tau: f64, point: &mut [f64], out: &mut [f64]) {
        let n = self.n;
        if self.affine.is_some() {
            for i in 0..n {
                out[i] = self.g_base[i] + tau * self.g_slope[i];
            }
            return;
        }
        for i in 0..n {
            for j in 0..n {
                point[j] = self.y_base[i * n + j] + tau * self.y_dot[i * n + j];
            }
            out[i] = game.cost.partial_gradient(i, point);
        }
    }

    pub(super) fn lyapunov(
        &self,
        setup: &RunSetup,
        w: &LyapunovWeights,
        t: f64,
        e: &mut [f64],
    ) -> f64 {
        let n = self.n;
        let v1: f64 = (0..n).map(|i| (self.x[i] - setup.x_star[i]).powi(2)).sum();
        let mut v2 = 0.0;
        for (j, p) in w.p_blocks.iter().enumerate() {
            for i in 0..n {
                e[i] = self.y[i * n + j] - self.x[j];
            }
            // eᵀ P e = Σ_i e_i (column i of P)·e: the columns are contiguous (column-major),
            // so each product streams through memory (the rows, at a stride of N, made V the
            // cost of a check from about 30 players on)
            let ev = nalgebra::DVectorView::from_slice(&e[..n], n);
            for i in 0..n {
                v2 += e[i] * p.column(i).dot(&ev);
            }
        }
        let delta_sum = n as f64 * setup.delta0 * (-setup.eta * t).exp();
        w.phi2 * v1 + w.phi1 * v2 + w.zeta * delta_sum
    }

    /// ‖ε_y‖ = ‖y − 1_N ⊗ x‖, the estimation error of the proof of Theorem 1.
    pub(super) fn estimate_error(&self) -> f64 {
        let n = self.n;
        norm2((0..n * n).map(|r| self.y[r] - self.x[r % n]))
    }

    pub(super) fn error(&self, x_star: &[f64]) -> f64 {
        norm2(self.x.iter().zip(x_star).map(|(a, b)| a - b))
    }

    /// The first entry of x, then of y (row by row), that is not finite or lies farther than
    /// `bound` from x*: (1-based player, quantity, cause).
    pub(super) fn divergence(
        &self,
        x_star: &[f64],
        bound: f64,
    ) -> Option<(usize, &'static str, &'static str)> {
        let n = self.n;
        let judge = |v: f64, centre: f64| {
            if !v.is_finite() {
                Some("non_finite")
            } else if (v - centre).abs() > bound {
                Some("bound")
            } else {
                None
            }
        };
        for i in 0..n {
            if let Some(cause) = judge(self.x[i], x_star[i]) {
                return Some((i + 1, "x", cause));
            }
        }
        for r in 0..n * n {
            if let Some(cause) = judge(self.y[r], x_star[r % n]) {
                return Some((r / n + 1, "y", cause));
            }
        }
        None
    }
}
