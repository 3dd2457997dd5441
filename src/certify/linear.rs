//! The comparisons a certified rate is printed beside: the spectral abscissa of the linearised
//! continuous-mode closed loop, and a simulation of the continuous-mode algorithm (x_dyn),
//! (y_dyn) itself (RK4 on the nonlinear, projected ODE). Also the LQ equilibrium they need.

use super::lmi::{closed_loop_matrix, LqSystem};
use crate::game::Game;
use nalgebra::{DMatrix, DVector};

/// From this dimension on, [`complex_eigenvalues`] and [`spectral_abscissa`] use faer's
/// multishift QR (with aggressive early deflation) instead of nalgebra's double-shift QR: at
/// dim 420 (N = 20 in continuous mode) nalgebra's took most of a `certify` run, and at dim 110
/// (the lifted map of `h_linearised` at N = 10) most of a `bounds` run.
const FAER_EIGENVALUES_FROM: usize = 64;

/// The eigenvalues by faer (no eigenvectors), for [`FAER_EIGENVALUES_FROM`] rows or more.
fn faer_eigenvalues(a: &DMatrix<f64>) -> Option<DVector<nalgebra::Complex<f64>>> {
    let f = faer::Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)]);
    let ev = f.eigenvalues().ok()?;
    let out = DVector::from_iterator(
        ev.len(),
        ev.iter().map(|c| nalgebra::Complex::new(c.re, c.im)),
    );
    out.iter()
        .all(|c| c.re.is_finite() && c.im.is_finite())
        .then_some(out)
}

/// max Re λ(A), by the real Schur form. `None` when the QR iteration does not converge.
pub fn spectral_abscissa(a: &DMatrix<f64>) -> Option<f64> {
    let ev = complex_eigenvalues_within(a, 1_000_000)?;
    Some(ev.iter().map(|c| c.re).fold(f64::NEG_INFINITY, f64::max))
}

/// The eigenvalues of A by the real Schur form (faer's from `FAER_EIGENVALUES_FROM` = 64 rows on;
/// below, nalgebra's with at most 1000 + 100·dim QR iterations per tolerance). `None` when the
/// QR iteration does not converge or A has a non-finite entry.
pub fn complex_eigenvalues(a: &DMatrix<f64>) -> Option<DVector<nalgebra::Complex<f64>>> {
    complex_eigenvalues_within(a, 1000 + 100 * a.nrows())
}

/// The eigenvalues of A by the real Schur form: faer's from [`FAER_EIGENVALUES_FROM`] rows on,
/// below that nalgebra's with at most `max_iterations` QR iterations per tolerance.
fn complex_eigenvalues_within(
    a: &DMatrix<f64>,
    max_iterations: usize,
) -> Option<DVector<nalgebra::Complex<f64>>> {
    if !a.iter().all(|v| v.is_finite()) {
        return None;
    }
    if a.nrows() >= FAER_EIGENVALUES_FROM {
        return faer_eigenvalues(a);
    }
    // nalgebra's QR iteration can stall with a tolerance at machine epsilon (it then runs to
    // `max_iterations`); relax it stepwise
    for eps in [1e-14, 1e-13, 1e-12, 1e-11] {
        if let Some(schur) = nalgebra::linalg::Schur::try_new(a.clone(), eps, max_iterations) {
            return Some(schur.complex_eigenvalues());
        }
    }
    None
}

/// The NE of an LQ game on a box, x* = P_𝒳(x* − t(M x* + b)) (eq: NE_property), by the
/// projected-gradient iteration with t = μ/‖M‖², a contraction when μ = λ_min(sym M) > 0.
/// Returns `(x*, natural residual)`, or `None` when μ ≤ 0 or it does not converge.
pub fn lq_equilibrium(
    game: &Game,
    m: &DMatrix<f64>,
    b: &DVector<f64>,
) -> Option<(DVector<f64>, f64)> {
    let sym = (m + m.transpose()) * 0.5;
    let mu = sym
        .symmetric_eigenvalues()
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    if !(mu > 0.0) {
        return None;
    }
    let norm2 = crate::network::spectral_norm(m).powi(2);
    let t = mu / norm2;
    let mut x = game.project(&((&game.lower + &game.upper) * 0.5));
    for _ in 0..200_000 {
        let next = game.project(&(&x - (m * &x + b) * t));
        let step = (&next - &x).norm();
        x = next;
        if step <= 1e-14 * (1.0 + x.norm()) {
            break;
        }
    }
    let residual = game.natural_residual(&x);
    residual.is_finite().then_some((x, residual))
}

/// Slopes of the linearisation at the NE: k_i = 1 where u*_i = x*_i − α F_i(x*) lies strictly
/// inside [lower_i, upper_i] (the projection is the identity near u*), 0 where it is strictly
/// outside (locally constant).
pub fn linearisation_slopes(
    game: &Game,
    m: &DMatrix<f64>,
    b: &DVector<f64>,
    x_star: &DVector<f64>,
    alpha: f64,
) -> DVector<f64> {
    let f = m * x_star + b;
    DVector::from_fn(x_star.len(), |i, _| {
        let u = x_star[i] - alpha * f[i];
        if u > game.lower[i] && u < game.upper[i] {
            1.0
        } else {
            0.0
        }
    })
}

/// −(spectral abscissa) of A + B diag(k) C: the decay rate of the linear loop with slopes k.
/// With every slope 0 the loop is block triangular (ε̇_x = −ε_x, ỹ̇_·j = β a_·j ε_x,j −
/// β H_j ỹ_·j), so its spectrum is {−1} and the −β λ(H_j), computed block by block.
pub fn linear_rate(sys: &LqSystem, slope: &DVector<f64>) -> Option<f64> {
    if slope.iter().all(|&k| k == 0.0) {
        let mut rate: f64 = 1.0;
        for h in &sys.h_blocks {
            rate = rate.min(-spectral_abscissa(&(-h * sys.beta))?);
        }
        return Some(rate);
    }
    spectral_abscissa(&closed_loop_matrix(sys, slope)).map(|a| -a)
}

/// A trajectory of the continuous-mode algorithm: (t, ‖z(t)‖) with
/// z = (x − x*, y − 1 ⊗ x*), y_ij evolving by (y_dyn) for every i, j (the compact form
/// (c_y_dyn_et) with ŷ = y, x̂ = x).
#[allow(clippy::too_many_arguments)] // the trajectory's data, named as in the paper
pub fn simulate_continuous(
    game: &Game,
    sys: &LqSystem,
    b: &DVector<f64>,
    x_star: &DVector<f64>,
    x0: &[f64],
    y0: &[Vec<f64>],
    horizon: f64,
    step: f64,
) -> Vec<(f64, f64)> {
    let n = sys.n;
    // in-neighbours (k, a_ik) of each i, in increasing k: the sum below runs over them in the
    // order of a loop over every k with a_ik ≠ 0, so the result is the same to the bit, at
    // N² d operations per evaluation instead of N³ tests (the RK4 runs 2·10⁵ steps: 11 of the
    // 17 s of `certify` at 20 players went here)
    let in_neighbours: Vec<Vec<(usize, f64)>> = (0..n)
        .map(|i| {
            (0..n)
                .filter_map(|k| {
                    let a = sys.adjacency[(i, k)];
                    (a != 0.0).then_some((k, a))
                })
                .collect()
        })
        .collect();
    // state: x (n) then y row-major by estimating player i: y[n + i n + j] = y_ij
    let rhs = |s: &[f64], out: &mut [f64]| {
        for i in 0..n {
            let mut g = b[i];
            for j in 0..n {
                g += sys.m[(i, j)] * s[n + i * n + j];
            }
            out[i] = game.project_coordinate(i, s[i] - sys.alpha * g) - s[i];
        }
        for i in 0..n {
            for j in 0..n {
                let yij = s[n + i * n + j];
                let mut acc = 0.0;
                for &(k, a) in &in_neighbours[i] {
                    acc += a * (yij - s[n + k * n + j]);
                }
                acc += sys.adjacency[(i, j)] * (yij - s[j]);
                out[n + i * n + j] = -sys.beta * acc;
            }
        }
    };
    let dim = n + n * n;
    let mut s = vec![0.0; dim];
    s[..n].copy_from_slice(&x0[..n]);
    for i in 0..n {
        for j in 0..n {
            s[n + i * n + j] = y0[i][j];
        }
    }
    let err = |s: &[f64]| -> f64 {
        let mut e = 0.0;
        for i in 0..n {
            e += (s[i] - x_star[i]).powi(2);
            for j in 0..n {
                e += (s[n + i * n + j] - x_star[j]).powi(2);
            }
        }
        e.sqrt()
    };
    let steps = (horizon / step).ceil().max(1.0) as usize;
    let h = horizon / steps as f64;
    let mut out = Vec::with_capacity(steps + 1);
    out.push((0.0, err(&s)));
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; dim],
        vec![0.0; dim],
        vec![0.0; dim],
        vec![0.0; dim],
        vec![0.0; dim],
    );
    for k in 1..=steps {
        rhs(&s, &mut k1);
        for q in 0..dim {
            tmp[q] = s[q] + 0.5 * h * k1[q];
        }
        rhs(&tmp, &mut k2);
        for q in 0..dim {
            tmp[q] = s[q] + 0.5 * h * k2[q];
        }
        rhs(&tmp, &mut k3);
        for q in 0..dim {
            tmp[q] = s[q] + h * k3[q];
        }
        rhs(&tmp, &mut k4);
        for q in 0..dim {
            s[q] += h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q]);
        }
        out.push((k as f64 * h, err(&s)));
    }
    out
}

/// The decay rate seen in a trajectory: the least-squares slope of −ln‖z‖ over the second half
/// of the samples above `floor` (rounding noise). `None` with fewer than 10 such samples.
pub fn observed_rate(traj: &[(f64, f64)], floor: f64) -> Option<f64> {
    let usable: Vec<(f64, f64)> = traj
        .iter()
        .take_while(|(_, e)| *e > floor && e.is_finite())
        .map(|&(t, e)| (t, e.ln()))
        .collect();
    if usable.len() < 20 {
        return None;
    }
    let tail = &usable[usable.len() / 2..];
    let k = tail.len() as f64;
    let mt = tail.iter().map(|p| p.0).sum::<f64>() / k;
    let ml = tail.iter().map(|p| p.1).sum::<f64>() / k;
    let sxy: f64 = tail.iter().map(|p| (p.0 - mt) * (p.1 - ml)).sum();
    let sxx: f64 = tail.iter().map(|p| (p.0 - mt).powi(2)).sum();
    (sxx > 0.0).then(|| -sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::PseudoGradient;

    #[test]
    fn abscissa_of_a_rotation_and_a_jordan_block() {
        let a = DMatrix::from_row_slice(2, 2, &[-0.5, 2.0, -2.0, -0.5]);
        assert!((spectral_abscissa(&a).unwrap() + 0.5).abs() < 1e-12);
        let j = DMatrix::from_row_slice(2, 2, &[-1.0, 1.0, 0.0, -1.0]);
        assert!((spectral_abscissa(&j).unwrap() + 1.0).abs() < 1e-6);
    }

    #[test]
    fn abscissa_of_the_example_closed_loop() {
        let p = crate::config::Problem::from_path(std::path::Path::new(
            "examples/spectrum_access.toml",
        ))
        .unwrap();
        let (m, _) = p.game.cost.affine().unwrap();
        let sys = LqSystem::new(m, &p.network, 0.14, 1.5);
        for k in [0.0, 1.0] {
            let a = closed_loop_matrix(&sys, &DVector::from_element(5, k));
            let r = spectral_abscissa(&a);
            eprintln!("k = {k}: abscissa {r:?}");
            assert!(r.is_some());
        }
    }
}
