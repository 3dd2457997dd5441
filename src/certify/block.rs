//! `--structure block` (issue #14, proofs/certify.md §9): the continuous-time certificate of §2
//! (e = 0) with W fixed up to N + N(N + 1)/2 numbers, so that its SDP has one PSD cone of size
//! 2N instead of cones of size 3N per block.
//!
//! In the coordinates ȳ_·j = ỹ_·j − 1 ε_x,j (the estimate errors of player j's action against
//! the action itself), (c_x_dyn_et)–(c_y_dyn_et) with e = 0 read (H_j 1 = a_·j since L 1 = 0)
//!
//!   ε̇_x = −ε_x + w,   ȳ̇_·j = −β H_j ȳ_·j + 1 (ε_x,j − w_j),
//!   v = (I − αM) ε_x − α Σ_j diag(M_·j) ȳ_·j,
//!
//! and W is taken block diagonal there: V = ε_xᵀ P_0 ε_x + Σ_j θ_j ȳ_·jᵀ P_j ȳ_·j with P_0 free,
//! θ_j ≥ 0 free and the shapes P_j fixed by Lemma 1 shifted by the rate,
//! (H_j − (γ/β) I)ᵀ P_j + P_j (H_j − (γ/β) I) = I, so that the ȳ_·j block of Φ_γ is exactly
//! −θ_j β I. Maximising the quadratic form over each ȳ_·j (a Schur complement) leaves a form in
//! (ε_x, w) only:
//!
//!   Ψ(ε_x, w) = hub(ε_x, w) + Σ_j ‖c_j‖² / (β θ_j),
//!   c_j = θ_j p_j (ε_x,j − w_j) − α diag(M_·j) Λ w,   p_j = P_j 1,
//!
//! where hub collects the flow of ε_x and the slope multipliers, and
//! ‖c_j‖²/(βθ_j) = θ_j ‖p_j‖² (ε_x,j − w_j)²/β + 2 (ε_x,j − w_j) p_jᵀ b_j / β + ‖b_j‖²/(βθ_j)
//! with b_j = −α diag(M_·j) Λ w. The last term, Σ_i w_i² α² λ_i² Σ_j M_ij²/(βθ_j), is jointly
//! convex in (λ, θ): each α² M_ij² λ_i²/(β θ_j) is bounded by a variable s_ij through the rotated
//! second-order cone 2 s_ij θ_j ≥ (2/β) α² M_ij² λ_i². The SDP is then
//!
//!   P_0 ⪰ I,   −Ψ ⪰ I (one 2N × 2N cone),   λ ≥ 0,   θ_j ≥ 1/β,   N² three-dimensional cones,
//!
//! homogeneous in (P_0, λ, θ, s) up to the normalisations, which lose nothing.
//!
//! The solver's point is turned into the W of §2 in the coordinates z = (ε_x, ỹ) (it has the
//! star pattern: W_{ε_j ỹ_·j} = −θ_j p_j, W_{ỹ_·j ỹ_·j} = θ_j P_j,
//! W_{ε ε} = P_0 + diag(θ_j 1ᵀ P_j 1)) and checked by the same a-posteriori verification as
//! every other certificate ([`super::verify_solution`]): nothing of this reduction is trusted,
//! neither the shapes' residuals nor the Schur complement.

use super::lmi::{LqSystem, Var, Variables};
use nalgebra::{DMatrix, DVector};

/// The shapes P_j of the block certificate at rate γ:
/// (H_j − (γ/β) I)ᵀ P_j + P_j (H_j − (γ/β) I) = I, by Bartels–Stewart. `None` when some
/// H_j − (γ/β) I has an eigenvalue with real part ≤ 0 (then no P_j ≻ 0 exists, and the ȳ_·j
/// block of Φ_γ cannot be negative definite with this shape).
pub fn shapes(sys: &LqSystem, gamma: f64) -> Option<Vec<DMatrix<f64>>> {
    let n = sys.n;
    let shift = gamma / sys.beta;
    let eye = DMatrix::<f64>::identity(n, n);
    sys.h_blocks
        .iter()
        .map(|h| {
            let a = h - &eye * shift;
            let (p, real_parts) = crate::lyapunov::solve_lyapunov(&a, &eye)?;
            real_parts
                .iter()
                .all(|&re| re > 0.0)
                .then_some(p)
                .filter(|p| p.iter().all(|v| v.is_finite()))
        })
        .collect()
}

/// The reduced certificate: P_0, θ, λ (the shapes are [`shapes`] at the rate it was solved for).
#[derive(Debug, Clone)]
pub struct BlockPoint {
    pub p0: DMatrix<f64>,
    pub theta: Vec<f64>,
    pub lambda: Vec<f64>,
}

/// The SDP vector of the star-pattern W of §2 (`vars`, whose pattern contains every entry of
/// this W) from a block point: W = Sᵀ diag(P_0, θ_1 P_1, …, θ_N P_N) S with
/// S z = (ε_x, ỹ_·1 − 1 ε_x,1, …, ỹ_·N − 1 ε_x,N).
pub fn star_vector(vars: &Variables, point: &BlockPoint, shapes: &[DMatrix<f64>]) -> Vec<f64> {
    let n = vars.n;
    // p_j = P_j 1 (P_j is symmetric: its column sum is its row sum) and 1ᵀ P_j 1
    let row_sums: Vec<DVector<f64>> = shapes.iter().map(|p| p.column_sum()).collect();
    let totals: Vec<f64> = row_sums.iter().map(|c| c.sum()).collect();
    // index p of z: ε_x,p for p < N, else ỹ_{i j} with p = N + j N + i
    let decode =
        |p: usize| -> Option<(usize, usize)> { (p >= n).then(|| ((p - n) % n, (p - n) / n)) };
    let mut x = vec![0.0; vars.len()];
    for (k, &(p, q)) in vars.w_pairs.iter().enumerate() {
        x[k] = match (decode(p), decode(q)) {
            (None, None) => {
                point.p0[(p, q)]
                    + if p == q {
                        point.theta[p] * totals[p]
                    } else {
                        0.0
                    }
            }
            (None, Some((i, j))) | (Some((i, j)), None) => {
                if p.min(q) == j {
                    -point.theta[j] * row_sums[j][i]
                } else {
                    0.0
                }
            }
            (Some((i, j)), Some((k2, l))) => {
                if j == l {
                    point.theta[j] * shapes[j][(i, k2)]
                } else {
                    0.0
                }
            }
        };
    }
    for (i, &l) in point.lambda.iter().enumerate() {
        x[vars.position(Var::Lambda(i))] = l;
    }
    x
}

/// Positions in the reduced SDP vector: P_0's upper triangle (svec order), λ, θ, s_ij.
#[cfg_attr(not(feature = "sdp"), allow(dead_code))]
pub(crate) struct Reduced {
    pub(crate) n: usize,
    /// (i, j) of every s_ij (M_ij ≠ 0).
    pub(crate) s_pairs: Vec<(usize, usize)>,
}

#[cfg_attr(not(feature = "sdp"), allow(dead_code))]
impl Reduced {
    /// The layout for the game's M: one s_ij per nonzero M_ij.
    pub(crate) fn new(sys: &LqSystem) -> Self {
        let n = sys.n;
        let s_pairs = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .filter(|&(i, j)| sys.m[(i, j)] != 0.0)
            .collect();
        Self { n, s_pairs }
    }
    pub(crate) fn p0(&self, a: usize, b: usize) -> usize {
        let (a, b) = (a.min(b), a.max(b));
        b * (b + 1) / 2 + a
    }
    pub(crate) fn lambda(&self, i: usize) -> usize {
        self.n * (self.n + 1) / 2 + i
    }
    pub(crate) fn theta(&self, j: usize) -> usize {
        self.n * (self.n + 1) / 2 + self.n + j
    }
    pub(crate) fn s(&self, k: usize) -> usize {
        self.n * (self.n + 1) / 2 + 2 * self.n + k
    }
    pub(crate) fn len(&self) -> usize {
        self.s(self.s_pairs.len())
    }
}

/// The quadratic form Ψ in (ε_x, w) (index i for ε_x,i, N + i for w_i) as a list of
/// (entry {p, q}, variable, coefficient): Ψ_pq = Ψ_qp = Σ coefficient · x_variable.
#[cfg_attr(not(feature = "sdp"), allow(dead_code))]
pub(crate) fn psi_terms(
    sys: &LqSystem,
    red: &Reduced,
    shapes: &[DMatrix<f64>],
    gamma: f64,
) -> Vec<(usize, usize, usize, f64)> {
    let n = sys.n;
    let (alpha, beta) = (sys.alpha, sys.beta);
    let w = |i: usize| n + i;
    let mut t = Vec::new();
    // flow of ε_x: εᵀ(−2P_0 + 2γP_0)ε + 2εᵀP_0 w
    for b in 0..n {
        for a in 0..=b {
            let v = red.p0(a, b);
            t.push((a, b, v, -2.0 * (1.0 - gamma)));
            t.push((a, w(b), v, 1.0));
            if a != b {
                t.push((b, w(a), v, 1.0));
            }
        }
    }
    // p_j = P_j 1: block j's input is θ_j P_j 1 (ε_j − w_j)
    let p: Vec<Vec<f64>> = shapes
        .iter()
        .map(|s| s.column_sum().iter().copied().collect())
        .collect();
    // slope multipliers: 2 λ_i w_i ((I − αM) ε)_i − 2 λ_i w_i²
    for i in 0..n {
        let v = red.lambda(i);
        for k in 0..n {
            let c = if i == k { 1.0 } else { 0.0 } - alpha * sys.m[(i, k)];
            if c != 0.0 {
                t.push((k, w(i), v, c));
            }
        }
        t.push((w(i), w(i), v, -2.0));
        // 2 (ε_j − w_j) p_jᵀ b_j / β, b_j,i = −α M_ij λ_i w_i: coefficient ρ of λ_i
        for (j, pj) in p.iter().enumerate() {
            let rho = -alpha * pj[i] * sys.m[(i, j)] / beta;
            if rho == 0.0 {
                continue;
            }
            t.push((j, w(i), v, rho));
            if i == j {
                t.push((w(j), w(j), v, -2.0 * rho));
            } else {
                t.push((w(j), w(i), v, -rho));
            }
        }
    }
    // θ_j ‖p_j‖² (ε_j − w_j)² / β
    for (j, pj) in p.iter().enumerate() {
        let k = pj.iter().map(|v| v * v).sum::<f64>() / beta;
        let v = red.theta(j);
        t.push((j, j, v, k));
        t.push((w(j), w(j), v, k));
        t.push((j, w(j), v, -k));
    }
    // s_ij ≥ α² M_ij² λ_i² / (β θ_j) on the diagonal of w
    for (k, &(i, _)) in red.s_pairs.iter().enumerate() {
        t.push((w(i), w(i), red.s(k), 1.0));
    }
    t
}

#[cfg(feature = "sdp")]
pub use solve::solve;

#[cfg(feature = "sdp")]
mod solve {
    use super::{psi_terms, shapes, star_vector, BlockPoint, Reduced};
    use crate::certify::problem::{CertProblem, LmiKind};
    use crate::certify::sdp::{self, SdpOutcome, SolveDepth};
    use crate::certify::CertifyError;
    use nalgebra::DMatrix;

    /// The block certificate's SDP at rate γ (continuous mode, e = 0); the returned point is the
    /// star-pattern SDP vector of `cp` (see [`super::star_vector`]), verified by the caller.
    pub fn solve(
        cp: &CertProblem,
        gamma: f64,
        depth: SolveDepth,
    ) -> Result<SdpOutcome, CertifyError> {
        let LmiKind::Continuous { vars, event: None } = &cp.lmi else {
            return Err(CertifyError::Solver(
                "the block certificate covers the continuous mode only".into(),
            ));
        };
        let sys = &cp.sys;
        let n = sys.n;
        let Some(shapes) = shapes(sys, gamma) else {
            // γ/β at or above the smallest real part of an eigenvalue of some H_j: no shape
            return Ok(SdpOutcome::infeasible(cp.num_vars()));
        };
        let red = Reduced::new(sys);
        let nvar = red.len();
        let mut bld = sdp::ConeBuilder::new(Vec::new());
        // P_0 − I ∈ PSD(N)
        bld.psd_matrix_floor(n, |p, q| red.p0(p, q));
        // −Ψ − I ∈ PSD(2N)
        bld.psd(2 * n, -1.0, &psi_terms(sys, &red, &shapes, gamma));
        // λ ≥ 0, θ ≥ 1/β
        let mut bounds: Vec<(Vec<(usize, f64)>, f64)> =
            (0..n).map(|i| (vec![(red.lambda(i), 1.0)], 0.0)).collect();
        bounds.extend((0..n).map(|j| (vec![(red.theta(j), 1.0)], 1.0 / sys.beta)));
        bld.nonneg(&bounds);
        // 2 s θ ≥ c² λ_i², c² = 2 α² M_ij² / β
        for (k, &(i, j)) in red.s_pairs.iter().enumerate() {
            let c = sys.alpha * sys.m[(i, j)].abs() * (2.0 / sys.beta).sqrt();
            bld.rotated(red.s(k), red.theta(j), red.lambda(i), c);
        }
        let amat = bld.matrix(nvar);
        // tr P_0 / N + (Σλ + Σθ)/N (+ a small weight on s): bounded, homogeneous otherwise
        let mut c = vec![0.0; nvar];
        for p in 0..n {
            c[red.p0(p, p)] = 1.0 / n as f64;
            c[red.lambda(p)] = 1.0 / n as f64;
            c[red.theta(p)] = 1.0 / n as f64;
        }
        for k in 0..red.s_pairs.len() {
            c[red.s(k)] = 1.0 / (n * n) as f64;
        }
        let solver = sdp::run(
            &c,
            &amat,
            &bld.b,
            &bld.cones,
            depth,
            sdp::solver_threads(cp),
        )?;
        let sol = &solver.solution;
        let xr = &sol.x;
        let p0 = DMatrix::from_fn(n, n, |a, b| xr[red.p0(a, b)]);
        let point = BlockPoint {
            p0,
            theta: (0..n).map(|j| xr[red.theta(j)]).collect(),
            lambda: (0..n).map(|i| xr[red.lambda(i)]).collect(),
        };
        Ok(SdpOutcome::of(sol, star_vector(vars, &point, &shapes)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::certify::lmi::{Layout, WStructure};
    use crate::certify::problem::{BlockId, CertProblem, LmiKind};
    use crate::network::Digraph;

    /// A 4-player game on a digraph with a chord, and a block point with every entry generic.
    fn fixture() -> (CertProblem, BlockPoint, Vec<DMatrix<f64>>, f64) {
        let n = 4;
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n {
            a[((i + 1) % n, i)] = 1.0;
        }
        a[(0, 2)] = 0.5;
        a[(3, 1)] = 1.25;
        let network = Digraph::from_adjacency(a).unwrap();
        let m = DMatrix::from_fn(n, n, |i, k| {
            if i == k {
                2.0 + 0.1 * i as f64
            } else {
                0.3 * ((3 * i + 5 * k) as f64).sin()
            }
        });
        let sys = LqSystem::new(m, &network, 0.2, 3.0);
        let gamma = 0.05;
        let shapes = shapes(&sys, gamma).unwrap();
        let cp = CertProblem::new(sys, WStructure::Block, None, 10.0, vec![1.0; n]);
        let g = DMatrix::from_fn(n, n, |i, k| ((i * 7 + k * 3) as f64).cos());
        let point = BlockPoint {
            p0: &g * g.transpose() + DMatrix::identity(n, n),
            theta: (0..n).map(|j| 0.5 + 0.3 * j as f64).collect(),
            lambda: (0..n).map(|i| 1.0 + 0.2 * i as f64).collect(),
        };
        (cp, point, shapes, gamma)
    }

    /// T with z = T (ε_x, ȳ): ỹ_ij = ȳ_ij + ε_x,j; and w unchanged when `with_w`.
    fn change_of_coordinates(lay: &Layout, with_w: bool) -> DMatrix<f64> {
        let n = lay.n;
        let d = lay.nz() + if with_w { n } else { 0 };
        let mut t = DMatrix::identity(d, d);
        for j in 0..n {
            for i in 0..n {
                t[(lay.y(i, j), lay.x(j))] = 1.0;
            }
        }
        t
    }

    fn vars(cp: &CertProblem) -> &Variables {
        match &cp.lmi {
            LmiKind::Continuous { vars, .. } => vars,
            LmiKind::Sampled(_) | LmiKind::SampledBlock(_) | LmiKind::SampledBlockEvent(_) => {
                unreachable!()
            }
        }
    }

    #[test]
    fn the_star_w_is_the_block_diagonal_form_in_the_estimate_error_coordinates() {
        let (cp, point, shapes, _) = fixture();
        let n = cp.sys.n;
        let x = star_vector(vars(&cp), &point, &shapes);
        let w = vars(&cp).w_matrix(&x);
        let t = change_of_coordinates(&Layout { n, event: false }, false);
        let block = t.transpose() * w * t;
        let mut expected = DMatrix::zeros(n + n * n, n + n * n);
        expected.view_mut((0, 0), (n, n)).copy_from(&point.p0);
        for j in 0..n {
            let s = n + j * n;
            expected
                .view_mut((s, s), (n, n))
                .copy_from(&(&shapes[j] * point.theta[j]));
        }
        assert!((&block - &expected).norm() <= 1e-12 * expected.norm());
        for (k, &l) in point.lambda.iter().enumerate() {
            assert_eq!(x[vars(&cp).position(Var::Lambda(k))], l);
        }
    }

    /// The reduced form Ψ of the SDP is the Schur complement of the full Φ_γ of §2 (formed by
    /// the verification's own evaluation) over the ȳ coordinates, when s_ij takes its least
    /// value α² M_ij² λ_i² / (β θ_j); and the ȳ_·j block of Φ_γ is −θ_j β I.
    #[test]
    fn the_reduced_form_is_the_schur_complement_of_the_full_lmi() {
        let (cp, point, shapes, gamma) = fixture();
        let sys = &cp.sys;
        let n = sys.n;
        let lay = Layout { n, event: false };
        let x = star_vector(vars(&cp), &point, &shapes);
        let spec = cp
            .blocks()
            .into_iter()
            .find(|b| b.id == BlockId::Phi)
            .unwrap();
        let (neg_phi, _) = cp.block_with_rounding(&spec, &x, gamma);
        let t = change_of_coordinates(&lay, true);
        let phi = -(t.transpose() * neg_phi * &t);
        let nz = lay.nz();
        // ȳ–ȳ: −θ_j β I on the diagonal blocks, 0 between blocks
        for j in 0..n {
            for k in 0..n {
                let b = phi.view((n + j * n, n + k * n), (n, n)).clone_owned();
                let want = if j == k {
                    DMatrix::identity(n, n) * (-point.theta[j] * sys.beta)
                } else {
                    DMatrix::zeros(n, n)
                };
                assert!(
                    (&b - &want).norm() <= 1e-9 * sys.beta,
                    "block ({j}, {k}): {b}"
                );
            }
        }
        // Schur complement over ȳ on (ε, w)
        let hub: Vec<usize> = (0..n).chain(nz..nz + n).collect();
        let ybar: Vec<usize> = (n..nz).collect();
        let pick =
            |r: &[usize], c: &[usize]| DMatrix::from_fn(r.len(), c.len(), |a, b| phi[(r[a], c[b])]);
        let (hh, hy, yy) = (pick(&hub, &hub), pick(&hub, &ybar), pick(&ybar, &ybar));
        let full = &hh - &hy * yy.clone().try_inverse().unwrap() * hy.transpose();
        // the reduced form at the same point
        let red = Reduced::new(sys);
        let mut xr = vec![0.0; red.len()];
        for b in 0..n {
            for a in 0..=b {
                xr[red.p0(a, b)] = point.p0[(a, b)];
            }
        }
        for i in 0..n {
            xr[red.lambda(i)] = point.lambda[i];
            xr[red.theta(i)] = point.theta[i];
        }
        for (k, &(i, j)) in red.s_pairs.iter().enumerate() {
            xr[red.s(k)] =
                (sys.alpha * sys.m[(i, j)] * point.lambda[i]).powi(2) / (sys.beta * point.theta[j]);
        }
        let mut reduced = DMatrix::zeros(2 * n, 2 * n);
        for (p, q, v, c) in psi_terms(sys, &red, &shapes, gamma) {
            reduced[(p, q)] += c * xr[v];
            if p != q {
                reduced[(q, p)] += c * xr[v];
            }
        }
        assert!(
            (&full - &reduced).norm() <= 1e-9 * full.norm(),
            "Schur complement\n{full}\nreduced form\n{reduced}"
        );
    }

    #[test]
    fn no_shape_exists_at_or_beyond_the_slowest_mode_of_a_block() {
        let (cp, ..) = fixture();
        let slowest = cp
            .sys
            .h_blocks
            .iter()
            .map(|h| {
                h.clone()
                    .complex_eigenvalues()
                    .iter()
                    .map(|l| l.re)
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::INFINITY, f64::min);
        assert!(shapes(&cp.sys, 0.99 * slowest * cp.sys.beta).is_some());
        assert!(shapes(&cp.sys, 1.01 * slowest * cp.sys.beta).is_none());
    }
}
