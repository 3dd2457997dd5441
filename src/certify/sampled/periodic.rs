//! The periodic loops with the projection replaced by fixed slopes k_i ∈ [0, 1]: their flow
//! matrix, lifted transition Φ_k(h), decay rate and first unstable check period. Floating-point
//! bounds that guide the searches and the reports (proofs/certify.md §8), never part of a proof.

use super::SampledLayout;
use crate::certify::lmi::LqSystem;
use nalgebra::{DMatrix, DVector};

/// The flow matrix of ξ = (z, e) with the projection replaced by fixed slopes k_i ∈ [0, 1]:
/// ξ̇ = F_k ξ, F_k = [[A_k, E], [−A_k, −E]] with A_k = A + B diag(k) C.
pub fn flow_matrix(sys: &LqSystem, slope: &DVector<f64>) -> DMatrix<f64> {
    let lay = SampledLayout { n: sys.n };
    let nz = lay.nz();
    let a = crate::certify::lmi::closed_loop_matrix(sys, slope);
    let mut f = DMatrix::zeros(2 * nz, 2 * nz);
    f.view_mut((0, 0), (nz, nz)).copy_from(&a);
    let n = sys.n;
    for j in 0..n {
        for i in 0..n {
            let r = lay.y(i, j);
            let a = sys.adjacency[(i, j)];
            f[(r, lay.ex(j))] += sys.beta * a;
            for k in 0..n {
                f[(r, lay.ey(k, j))] -= sys.beta * sys.h_blocks[j][(i, k)];
            }
        }
    }
    let top = f.rows(0, nz).into_owned();
    f.view_mut((nz, 0), (nz, 2 * nz)).copy_from(&(-top));
    f
}

/// Φ_k(h) = [e^{F_k h}]_zz: z(t_{k+1}) = Φ_k(h) z(t_k) for the periodic law with slopes k
/// (e(t_k⁺) = 0).
pub fn periodic_transition(sys: &LqSystem, slope: &DVector<f64>, h: f64) -> DMatrix<f64> {
    let nz = SampledLayout { n: sys.n }.nz();
    let e = (flow_matrix(sys, slope) * h).exp();
    e.view((0, 0), (nz, nz)).into_owned()
}

/// ρ(Φ_k) − 1 from D = e^{F_k h} − I (`e1`, of ξ = (z, e)): Φ_k − I = D_zz, and the excess is
/// taken from the eigenvalues of D_zz, never from Φ_k = I + O(h) (whose rounding of 1 hides the
/// decay h|Re μ| of a slow mode: at β = 9900, h = 4e-7 that gave ρ > 1, a negative "upper
/// bound" of the rate and an unstable h of 4e-10, where the loop decays at 1.3e-4).
fn excess_of(e1: &DMatrix<f64>, nz: usize) -> Option<f64> {
    crate::sampled::lifted::identity_plus_excess(&e1.view((0, 0), (nz, nz)).into_owned())
}

/// The decay rate −ln ρ(Φ_k(h))/h of the periodic loop with slopes k (per unit time), computed
/// as −ln(1 + (ρ − 1))/h with ρ − 1 free of cancellation (from the eigenvalues of D = e^{Fh} − I,
/// [`crate::sampled::lifted::identity_plus_excess`]).
pub fn periodic_rate(sys: &LqSystem, slope: &DVector<f64>, h: f64) -> Option<f64> {
    let nz = SampledLayout { n: sys.n }.nz();
    let d = crate::sampled::lifted::expm1(&(flow_matrix(sys, slope) * h))?;
    excess_of(&d, nz).map(|x| -x.ln_1p() / h)
}

/// The first check period at which the periodic loop with slopes k stops being stable
/// (ρ(Φ_k(h)) ≥ 1), searched on the grid h_0 · 2^(i/4) up to `h_cap` and refined by bisection to
/// 0.1 %: a floating-point estimate (a grid can step over a short unstable window) that only
/// bounds where a search looks. `Some(0)` when ρ ≥ 1 already at h_0 = `h_min`; `None` when
/// stable on the whole grid. Every ρ − 1 is taken from D = e^{F h} − I, never from e^{F h}; the grid
/// doubles h by D(2h) = 2D + D², without forming e^{F h}.
pub fn first_unstable_period(
    sys: &LqSystem,
    slope: &DVector<f64>,
    h_min: f64,
    h_cap: f64,
) -> Option<f64> {
    use crate::sampled::lifted::expm1;
    let nz = SampledLayout { n: sys.n }.nz();
    let f = flow_matrix(sys, slope);
    let unstable_at = |d: Option<&DMatrix<f64>>| -> bool {
        d.and_then(|d| excess_of(d, nz)).is_none_or(|x| !(x < 0.0))
    };
    let unstable = |h: f64| unstable_at(expm1(&(&f * h)).as_ref());
    if unstable(h_min) {
        return Some(0.0);
    }
    // four exponentials, then doubling: D(2h) = 2D(h) + D(h)²
    let mut first: Option<(f64, f64)> = None;
    for q in 0..4 {
        let h0 = h_min * 2f64.powf(q as f64 / 4.0);
        let mut d = expm1(&(&f * h0));
        let mut h = h0;
        let mut prev = h_min;
        while h <= h_cap {
            if unstable_at(d.as_ref()) {
                if first.is_none_or(|(_, hi)| h < hi) {
                    first = Some((prev.max(h / 2.0), h));
                }
                break;
            }
            prev = h;
            d = d.map(|d| &d * 2.0 + &d * &d);
            h *= 2.0;
        }
    }
    let (mut lo, mut hi) = first?;
    // the bracket [h/2, h] of the first grid point found unstable: bisect (lo stable by the
    // finer grids only approximately; the estimate is not a proof)
    while hi - lo > 1e-3 * hi {
        let mid = 0.5 * (lo + hi);
        if unstable(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// The upper bound of any certifiable rate at check period h: the periodic loops with slopes 0
/// and 1 are admissible behaviours of both laws (in event mode every player may broadcast at
/// every check), so no certificate beats min_k −ln ρ(Φ_k(h))/h.
pub fn rate_upper_bound(sys: &LqSystem, h: f64) -> f64 {
    let n = sys.n;
    let mut ub = f64::INFINITY;
    for k in [0.0, 1.0] {
        match periodic_rate(sys, &DVector::from_element(n, k), h) {
            Some(r) if r.is_finite() => ub = ub.min(r),
            _ => ub = ub.min(0.0),
        }
    }
    ub
}

/// The smallest check period at which a slope-0 or slope-1 periodic loop is unstable (a bound
/// of every h_max; floating point, see [`first_unstable_period`]).
pub fn period_upper_bound(sys: &LqSystem, h_min: f64, h_cap: f64) -> Option<f64> {
    let n = sys.n;
    [0.0, 1.0]
        .iter()
        .filter_map(|&k| first_unstable_period(sys, &DVector::from_element(n, k), h_min, h_cap))
        .reduce(f64::min)
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::system;
    use super::*;

    /// At a large β and a short check period (β = 9900, α = 1e-4, h = 4e-7: the values `bounds`
    /// suggests for the example at N = 20) the slow mode's decay per check, h|Re μ| ≈ 5e-11, is
    /// below what forming Φ = I + O(h) keeps. The rate from D = e^{Fh} − I agrees with the exact
    /// closed form of the slope-1 loop (`GameLoop`, Φ = I + h(A + B) + h²/2·AB, its excess taken
    /// from the eigenvalues of h(A + B) + h²/2·AB) to 1e-6 relative, is positive, and the slope-0
    /// and slope-1 loops are stable from h = 1e-9 up to well past h.
    #[test]
    fn short_check_periods_at_large_beta_keep_the_slow_decay() {
        let m = DMatrix::from_row_slice(3, 3, &[2.0, 0.5, -0.3, 0.4, 1.5, 0.2, 0.1, -0.6, 1.8]);
        let (alpha, beta, h) = (1e-4, 9900.0, 4e-7);
        let g = super::super::fixtures::ring3();
        let sys = LqSystem::new(m.clone(), &g, alpha, beta);
        let one = DVector::from_element(3, 1.0);
        let rate = periodic_rate(&sys, &one, h).unwrap();
        let exact = crate::sampled::lifted::GameLoop::new(&m, &g, alpha, beta)
            .unwrap()
            .spectral_radius_excess(h)
            .unwrap();
        let exact = -exact.ln_1p() / h;
        assert!(exact > 0.0, "{exact}");
        assert!(
            (rate - exact).abs() <= 1e-6 * exact,
            "{rate} against {exact}"
        );
        for k in [0.0, 1.0] {
            let slope = DVector::from_element(3, k);
            let top = first_unstable_period(&sys, &slope, 1e-9, 1e-3);
            assert!(
                top.is_none_or(|t| t > 10.0 * h),
                "slope {k}: unstable from {top:?}"
            );
        }
        assert!(rate_upper_bound(&sys, h) > 0.0);
    }

    /// A² = 0 for the loop with slope 1 (ε̇_x = −αDỹ, ỹ̇ held), so the lifted map has the
    /// closed form Φ(h) = I + h(A + B) + h²/2·AB (A: current z, B: held z).
    #[test]
    fn periodic_transition_matches_the_closed_form_at_slope_one() {
        let sys = system();
        let n = 3;
        let nz = SampledLayout { n }.nz();
        let full = crate::certify::lmi::closed_loop_matrix(&sys, &DVector::from_element(n, 1.0));
        // split: A = the ε_x rows (current ỹ), B = the ỹ rows (held)
        let mut a = DMatrix::zeros(nz, nz);
        let mut b = DMatrix::zeros(nz, nz);
        for r in 0..nz {
            for c in 0..nz {
                if r < n {
                    a[(r, c)] = full[(r, c)];
                } else {
                    b[(r, c)] = full[(r, c)];
                }
            }
        }
        assert!((&a * &a).abs().max() < 1e-15);
        let h = 0.3;
        let closed = DMatrix::identity(nz, nz) + (&a + &b) * h + &a * &b * (h * h / 2.0);
        let phi = periodic_transition(&sys, &DVector::from_element(n, 1.0), h);
        assert!((&phi - &closed).abs().max() < 1e-12);
    }
}
