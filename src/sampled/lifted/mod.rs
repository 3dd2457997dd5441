//! The lifted map of a linear loop with held inputs, and the exact check-period limit of the
//! periodic law linearised at an interior Nash equilibrium (`notes/sampled-data.md`, §1).
//!
//! For ż = A z + B z(t_k) on [t_k, t_k + h) (the input B z is held between checks),
//!
//!   z(t_k + h) = Φ(h) z(t_k),   Φ(h) = e^{Ah} + ∫₀ʰ e^{As} ds · B,
//!
//! and both blocks come from one matrix exponential,
//! exp([[A, B], [0, 0]] h) = [[e^{Ah}, ∫₀ʰ e^{As} ds B], [0, I]].
//! The loop is stable at period h iff ρ(Φ(h)) < 1; the first h at which ρ reaches 1 is the exact
//! limit h*. A sound sampled-data certificate never exceeds it.
//!
//! For a linear-quadratic game F(x) = M x + b with an interior NE x*, the periodic law (every
//! player broadcasts at every check, x̂ = x(t_k), ŷ = y(t_k)) of (c_x_dyn_et)–(c_y_dyn_et) is
//! exactly of this form near x*, in z = (x − x*, y − 1 ⊗ x*):
//!
//!   ẋ_i = −α Σ_j M_ij (y_ij − x*_j)        (c_x_dyn_et): continuous, the projection inactive,
//!   ẏ   = −β H (ŷ − 1 ⊗ x̂)                 (c_y_dyn_et): held, H = L ⊗ I_N + B_0,
//!
//! so A (the x rows) = [[0, −αG], [0, 0]] with (G ỹ)_i = Σ_j M_ij ỹ_ij and B (the y rows) =
//! [[0, 0], [βH(1 ⊗ ·), −βH]]. A² = 0, hence Φ(h) = I + h(A + B) + (h²/2) AB exactly
//! ([`GameLoop::lifted_map`]).

// `!(x < 1.0)` on purpose throughout: a NaN must fail every check, never pass one.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::certify::linear::complex_eigenvalues;
use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;

mod game;

pub use game::{h_linearised, GameLoop, LinearisedLimit, MAX_LIFTED_DIM};

/// Φ(h) = e^{Ah} + ∫₀ʰ e^{As} ds · B for ż = A z + B z(t_k), from the one matrix exponential
/// exp([[A, B], [0, 0]] h) (nalgebra's scaling and squaring with Padé approximants, after
/// Al-Mohy and Higham): Φ(h) is the sum of its top-left and top-right blocks.
///
/// `None` when A is not square, B is not of A's size, h is negative, or an entry (or h) is not
/// finite.
pub fn lifted_map(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    if a.ncols() != n || b.shape() != (n, n) || !(h >= 0.0 && h.is_finite()) {
        return None;
    }
    if !a.iter().chain(b.iter()).all(|v| v.is_finite()) {
        // non-finite entries would send the scaling step of the exponential into a hang
        return None;
    }
    let mut augmented = DMatrix::<f64>::zeros(2 * n, 2 * n);
    augmented.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    augmented.view_mut((0, n), (n, n)).copy_from(&(b * h));
    let e = augmented.exp();
    // Φ = e^{Ah} + (∫₀ʰ e^{As} ds) B
    let phi = e.view((0, 0), (n, n)) + e.view((0, n), (n, n));
    phi.iter().all(|v| v.is_finite()).then_some(phi)
}

/// e^X − I, without forming e^X: for a small ‖X‖ (the flow of a short check period) e^X = I + O(X)
/// and subtracting I afterwards loses the decay of a slow mode in the rounding of 1. Scaling and
/// squaring on D = e^X − I itself: Y = X/2^s with ‖Y‖₁ ≤ 1/64, D(Y) by its Taylor polynomial of
/// degree 8 (Horner; the remainder is below 3e-22‖Y‖, relative), then s times
/// D(2Y) = (I + D)² − I = 2D + D². `None` when an entry of X is not finite.
pub fn expm1(x: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    if !x.iter().all(|v| v.is_finite()) || !x.is_square() {
        return None;
    }
    let n = x.nrows();
    let norm1 = (0..n)
        .map(|c| x.column(c).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let squarings = if norm1 > 1.0 / 64.0 {
        (norm1 * 64.0).log2().ceil() as i32
    } else {
        0
    };
    if squarings > 1000 {
        return None;
    }
    let y = x * 2f64.powi(-squarings);
    const DEGREE: usize = 8;
    // T = I + Y/2 (I + Y/3 (… (I + Y/DEGREE))), D = Y T
    let mut t = DMatrix::<f64>::identity(n, n) + &y * (1.0 / DEGREE as f64);
    for k in (2..DEGREE).rev() {
        t = &y * &t * (1.0 / k as f64);
        for p in 0..n {
            t[(p, p)] += 1.0;
        }
    }
    let mut d = &y * &t;
    for _ in 0..squarings {
        d = &d * 2.0 + &d * &d;
    }
    d.iter().all(|v| v.is_finite()).then_some(d)
}

/// ρ(I + D) − 1 without cancellation: the eigenvalues of I + D are 1 + ν (ν those of D), and
/// |1 + ν| − 1 = (2 Re ν + |ν|²)/(|1 + ν| + 1). `None` when the eigenvalues of D are not computed.
pub fn identity_plus_excess(d: &DMatrix<f64>) -> Option<f64> {
    let nu = complex_eigenvalues(d)?;
    Some(
        nu.iter()
            .map(|v| {
                let one_plus = ((1.0 + v.re).powi(2) + v.im.powi(2)).sqrt();
                (2.0 * v.re + v.norm_sqr()) / (one_plus + 1.0)
            })
            .fold(f64::NEG_INFINITY, f64::max),
    )
}

/// ρ(Φ) = max |λ(Φ)|, by the real Schur form. `None` when the QR iteration does not converge or
/// an entry is not finite.
pub fn spectral_radius(m: &DMatrix<f64>) -> Option<f64> {
    let ev = complex_eigenvalues(m)?;
    Some(ev.iter().map(|c| c.norm()).fold(0.0, f64::max))
}

/// Where [`first_unstable_period`] looks: the geometric grid h_min·ratio^k up to h_max, then
/// bisection of the first crossing of ρ(Φ(h)) = 1 to `rel_tol`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct PeriodScan {
    pub h_min: f64,
    /// The cap: no crossing at or below it means "no limit found".
    pub h_max: f64,
    /// Grid ratio, > 1. A window of instability narrower than the grid step can be missed.
    pub ratio: f64,
    /// Relative width of the final bracket.
    pub rel_tol: f64,
}

impl PeriodScan {
    /// The grid of the note: ratio 1.05, bracket to relative 1e-4.
    pub fn new(h_min: f64, h_max: f64) -> Self {
        Self {
            h_min,
            h_max,
            ratio: 1.05,
            rel_tol: 1e-4,
        }
    }
}

/// Why [`first_unstable_period`] found no limit.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PeriodSearchError {
    #[error("the scan needs 0 < h_min < h_max, ratio > 1 and 0 < rel_tol < 1 (all finite): {0}")]
    BadScan(String),
    #[error("ρ(Φ(h)) = {rho:.6} ≥ 1 already at the smallest period scanned, h = {h:.3e}: the continuous loop is not exponentially stable, or its limit lies below h")]
    UnstableAtStart { h: f64, rho: f64 },
    #[error("ρ(Φ(h)) < 1 at every scanned h up to the cap {h_max:.6e} (there ρ = {rho:.6}): no limit below the cap")]
    StableUpToCap { h_max: f64, rho: f64 },
    #[error("Φ(h) or its eigenvalues could not be computed at h = {h:.6e}")]
    NotComputed { h: f64 },
}

/// Largest grid [`first_unstable_period`] accepts.
const MAX_GRID: usize = 100_000;

/// The first h > 0 at which ρ(Φ(h)) reaches 1: ρ is evaluated on the grid of `scan`; the first
/// grid interval where it goes from < 1 to ≥ 1 is bisected until its width is at most
/// `rel_tol` times its left end, and the midpoint is returned (so the true crossing is within
/// `rel_tol`/2 relative, unless a window narrower than the grid step was stepped over).
///
/// `phi(h)` is Φ(h), e.g. `|h| lifted_map(&a, &b, h)`. The grid is evaluated in chunks of one
/// point per rayon thread; the answer is the first crossing in grid order, the same for any
/// number of threads.
pub fn first_unstable_period(
    phi: impl Fn(f64) -> Option<DMatrix<f64>> + Sync,
    scan: &PeriodScan,
) -> Result<f64, PeriodSearchError> {
    first_unstable_period_by(
        |h| phi(h).as_ref().and_then(spectral_radius).map(|r| r - 1.0),
        scan,
    )
}

/// [`first_unstable_period`] with ρ(Φ(h)) − 1 given directly by `excess` (so that a caller can
/// compute it without the cancellation of forming Φ(h) = I + O(h) first).
pub fn first_unstable_period_by(
    excess: impl Fn(f64) -> Option<f64> + Sync,
    scan: &PeriodScan,
) -> Result<f64, PeriodSearchError> {
    let PeriodScan {
        h_min,
        h_max,
        ratio,
        rel_tol,
    } = *scan;
    let valid = h_min > 0.0
        && h_max > h_min
        && h_max.is_finite()
        && ratio > 1.0
        && ratio.is_finite()
        && rel_tol > 0.0
        && rel_tol < 1.0;
    if !valid {
        return Err(PeriodSearchError::BadScan(format!("{scan:?}")));
    }
    // h_k = h_min ratio^k below h_max, then h_max itself
    let steps = ((h_max / h_min).ln() / ratio.ln()).ceil();
    if !(steps < MAX_GRID as f64) {
        return Err(PeriodSearchError::BadScan(format!(
            "{scan:?} needs more than {MAX_GRID} grid points"
        )));
    }
    let steps = steps as usize;
    let grid: Vec<f64> = (0..=steps)
        .map(|k| (h_min * ratio.powi(k as i32)).min(h_max))
        .collect();
    let rho = |h: f64| {
        excess(h)
            .map(|e| 1.0 + e)
            .ok_or(PeriodSearchError::NotComputed { h })
    };
    let threads = rayon::current_num_threads().max(1);
    let mut last_stable: Option<(f64, f64)> = None;
    let mut bracket = None;
    'scan: for chunk in grid.chunks(threads) {
        let rhos: Vec<_> = chunk.par_iter().map(|&h| rho(h)).collect();
        for (&h, r) in chunk.iter().zip(rhos) {
            let r = r?;
            if !(r < 1.0) {
                match last_stable {
                    None => return Err(PeriodSearchError::UnstableAtStart { h, rho: r }),
                    Some((lo, _)) => {
                        bracket = Some((lo, h));
                        break 'scan;
                    }
                }
            }
            last_stable = Some((h, r));
        }
    }
    let Some((mut lo, mut hi)) = bracket else {
        let rho = last_stable.map_or(f64::NAN, |(_, r)| r);
        return Err(PeriodSearchError::StableUpToCap { h_max, rho });
    };
    // ρ(Φ(lo)) < 1 ≤ ρ(Φ(hi))
    while hi - lo > rel_tol * lo {
        let mid = 0.5 * (lo + hi);
        if rho(mid)? < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ẋ = A x + B K x(t_k), A = [[0, 1], [0, −0.1]], B = [[0], [0.1]], K = −[3.75, 11.5].
    fn benchmark() -> (DMatrix<f64>, DMatrix<f64>) {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, -0.1]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 0.1]);
        let k = DMatrix::from_row_slice(1, 2, &[-3.75, -11.5]);
        (a, b * k)
    }

    #[test]
    fn sampled_benchmark_limit_is_1_7295() {
        let (a, b) = benchmark();
        let h =
            first_unstable_period(|h| lifted_map(&a, &b, h), &PeriodScan::new(1e-3, 10.0)).unwrap();
        assert!((h - 1.7295).abs() < 1e-3, "h* = {h}");
        // stable just below, unstable just above
        let rho = |h: f64| spectral_radius(&lifted_map(&a, &b, h).unwrap()).unwrap();
        assert!(rho(0.999 * h) < 1.0 && rho(1.001 * h) > 1.0);
    }

    #[test]
    fn sampled_lifted_map_of_a_scalar_loop() {
        // ẋ = a x + b x(t_k): Φ = e^{ah} + (e^{ah} − 1) b / a
        let (a, b, h) = (-0.7, -1.3, 0.9);
        let phi = lifted_map(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            h,
        )
        .unwrap();
        let e = (a * h).exp();
        assert!((phi[(0, 0)] - (e + (e - 1.0) * b / a)).abs() < 1e-14);
        // ẋ = −x(t_k): Φ = 1 − h, ρ reaches 1 at h = 2
        let phi = |h: f64| {
            lifted_map(
                &DMatrix::from_element(1, 1, 0.0),
                &DMatrix::from_element(1, 1, -1.0),
                h,
            )
        };
        let h = first_unstable_period(phi, &PeriodScan::new(1e-3, 100.0)).unwrap();
        assert!((h - 2.0).abs() < 2e-4, "{h}");
    }

    #[test]
    fn sampled_scan_reports_its_failures_as_data() {
        let one = |v: f64| DMatrix::from_element(1, 1, v);
        // ẋ = +x(t_k): unstable for every h
        let e = first_unstable_period(
            |h| lifted_map(&one(0.0), &one(1.0), h),
            &PeriodScan::new(1e-3, 1.0),
        );
        assert!(
            matches!(e, Err(PeriodSearchError::UnstableAtStart { .. })),
            "{e:?}"
        );
        // ẋ = −x (continuous): stable for every h
        let e = first_unstable_period(
            |h| lifted_map(&one(-1.0), &one(0.0), h),
            &PeriodScan::new(1e-3, 1.0),
        );
        assert!(
            matches!(e, Err(PeriodSearchError::StableUpToCap { .. })),
            "{e:?}"
        );
        let e = first_unstable_period(
            |h| lifted_map(&one(-1.0), &one(0.0), h),
            &PeriodScan::new(1.0, 0.5),
        );
        assert!(matches!(e, Err(PeriodSearchError::BadScan(_))), "{e:?}");
        assert!(lifted_map(&one(f64::NAN), &one(0.0), 1.0).is_none());
        assert!(lifted_map(&one(1.0), &DMatrix::zeros(2, 2), 1.0).is_none());
        assert!(spectral_radius(&one(f64::INFINITY)).is_none());
    }
}
