//! Shared generators for the integration and property tests: random strongly connected digraphs,
//! random strongly monotone linear-quadratic games, and small game files.
#![allow(dead_code)]
#![allow(clippy::needless_range_loop)] // numerical code indexes by the paper's subscripts

use nalgebra::{DMatrix, DVector};
use nse_check::game::{CostModel, Game, LinearQuadratic};
use nse_check::lyapunov::{lemma1, solve_lyapunov, LyapunovSummary, PStrategy};
use nse_check::network::{spectral_norm, Digraph};
use nse_check::theorem::TheoremInputs;
use proptest::prelude::*;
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

/// The text of a valid two-player game file, with `[algorithm]` and `[simulation]`.
pub const TWO_PLAYER: &str = r#"
[game]
lower = [0.0, 0.0]
upper = [4.0, 4.0]

[game.cost]
model = "linear_quadratic"
matrix = [[2.0, 1.0], [0.0, 3.0]]
offset = [-3.0, -4.0]

[graph]
edges = [[1, 2], [2, 1]]

[algorithm]
alpha = 0.05
beta = 100.0
sigma = 0.01
eta = 10.0
kappa = 1.075
c = 1.0
a = 0.05
delta0 = 1.0

[simulation]
x0 = [1.0, 2.0]
y0 = [[1.0, 0.5], [0.0, 2.0]]
horizon = 5.0
step = 0.001
check_period = 0.01
runs = 4
seed = 7
"#;

// ---------------------------------------------------------------------------------------------
// Proof obligations (tests/obligations.rs): proptest strategies and the exact quantities of the
// proofs of Theorems 1 and 2.
// Shared proptest strategies and the exact quantities of the paper's proofs, evaluated on
// random instances: strongly connected (and arbitrary) digraphs, strongly monotone
// linear-quadratic games with boxes and a known Nash equilibrium, states, event errors that
// satisfy (no_trigger_con), and parameters inside the bounds of a theorem.
//
// Orderings: y and e_y are stacked as in the paper, y = [y_1; …; y_N] with y_i = (y_i1, …, y_iN),
// i.e. y[i·N + j] = y_ij. H = L ⊗ I_N + B_0 and P act block by block on the "estimate of j"
// slices (y_1j, …, y_Nj) through H_j and P_j.

/// Weights of edges.
fn weight() -> impl Strategy<Value = f64> {
    0.1f64..2.0
}

/// A strongly connected digraph on N = 2..=8 players: a directed Hamiltonian cycle through a
/// random permutation (random weights) plus random extra edges.
pub fn arb_strongly_connected_digraph() -> impl Strategy<Value = Digraph> {
    arb_strongly_connected_digraph_on(2..=8)
}

/// [`arb_strongly_connected_digraph`] with N drawn from `players`.
pub fn arb_strongly_connected_digraph_on(
    players: std::ops::RangeInclusive<usize>,
) -> impl Strategy<Value = Digraph> {
    players
        .prop_flat_map(|n| {
            (
                Just((0..n).collect::<Vec<usize>>()).prop_shuffle(),
                proptest::collection::vec(weight(), n),
                proptest::collection::vec(prop_oneof![3 => Just(0.0), 1 => weight()], n * n),
                prop_oneof![3 => Just(false), 1 => Just(true)],
                prop_oneof![Just(0.0), Just(1.0), 0.0f64..1.0],
            )
        })
        .prop_map(|(perm, cycle, extra, uniform, density)| {
            let n = perm.len();
            let mut a = DMatrix::<f64>::zeros(n, n);
            for i in 0..n {
                for j in 0..n {
                    if i != j {
                        a[(i, j)] = extra[i * n + j];
                    }
                }
            }
            for k in 0..n {
                // perm[k] hears perm[k − 1]
                a[(perm[k], perm[(k + n - 1) % n])] = cycle[k];
            }
            if uniform {
                // equal weights (clustered eigenvalues, the hard case for the Schur iteration),
                // on the cycle plus a fraction `density` of the other edges
                for i in 0..n {
                    for j in 0..n {
                        let u = extra[i * n + j] / 2.0; // a number in [0, 1) reused as a coin
                        if a[(i, j)] > 0.0 || (i != j && u < density) {
                            a[(i, j)] = cycle[0];
                        }
                    }
                }
            }
            Digraph::from_adjacency(a).expect("valid weights")
        })
}

/// Any digraph on 2..=8 players (often not strongly connected): each edge present with a
/// random density.
pub fn arb_digraph() -> impl Strategy<Value = Digraph> {
    (2usize..=8, 0.05f64..0.7)
        .prop_flat_map(|(n, density)| {
            (
                Just(n),
                proptest::collection::vec((0.0f64..1.0, weight()), n * n),
                Just(density),
            )
        })
        .prop_map(|(n, entries, density)| {
            let a = DMatrix::from_fn(n, n, |i, j| {
                let (u, w) = entries[i * n + j];
                if i != j && u < density {
                    w
                } else {
                    0.0
                }
            });
            Digraph::from_adjacency(a).expect("valid weights")
        })
}

/// A strongly monotone linear-quadratic game F(x) = Mx + b on a box, with its Nash
/// equilibrium x* constructed first (interior coordinates have F_i(x*) = 0, coordinates at a
/// bound have F_i(x*) of the sign (eq: NE_property) needs), so x* is exact.
#[derive(Debug, Clone)]
pub struct LqGame {
    pub m: DMatrix<f64>,
    pub b: DVector<f64>,
    pub lower: DVector<f64>,
    pub upper: DVector<f64>,
    pub x_star: DVector<f64>,
}

impl LqGame {
    pub fn n(&self) -> usize {
        self.b.len()
    }
    /// F(x) = Mx + b.
    pub fn pseudo_gradient(&self, x: &DVector<f64>) -> DVector<f64> {
        &self.m * x + &self.b
    }
    /// ∂f/∂x(y) = [∂f_i/∂x_i(y_i)]_i, y stacked i-major.
    pub fn estimate_gradient(&self, y: &DVector<f64>) -> DVector<f64> {
        let n = self.n();
        DVector::from_fn(n, |i, _| {
            (0..n).map(|k| self.m[(i, k)] * y[i * n + k]).sum::<f64>() + self.b[i]
        })
    }
    /// P_𝒳(v).
    pub fn project(&self, v: &DVector<f64>) -> DVector<f64> {
        DVector::from_fn(v.len(), |i, _| v[i].clamp(self.lower[i], self.upper[i]))
    }
    /// μ = λ_min((M + Mᵀ)/2).
    pub fn mu(&self) -> f64 {
        let s = (&self.m + self.m.transpose()) * 0.5;
        s.symmetric_eigenvalues().min()
    }
    /// l̄ = max_i ‖row i of M‖.
    pub fn lipschitz_max(&self) -> f64 {
        (0..self.n())
            .map(|i| self.m.row(i).norm())
            .fold(0.0, f64::max)
    }
}

/// A random strongly monotone LQ game on n players.
pub fn arb_lq_game(n: usize) -> impl Strategy<Value = LqGame> {
    (
        proptest::collection::vec(-1.0f64..1.0, n * n),
        proptest::collection::vec(-1.0f64..1.0, n * n),
        0.2f64..2.0,
        proptest::collection::vec((-3.0f64..0.0, 0.5f64..4.0), n),
        proptest::collection::vec((0u8..3, 0.0f64..1.0, 0.0f64..2.0), n),
    )
        .prop_map(move |(g, k, shift, boxes, ne)| {
            let g = DMatrix::from_row_slice(n, n, &g);
            let k = DMatrix::from_row_slice(n, n, &k);
            // sym part = G Gᵀ/n + shift·I ≻ 0, plus a skew part
            let m = &g * g.transpose() / n as f64
                + DMatrix::identity(n, n) * shift
                + (&k - k.transpose());
            let lower = DVector::from_fn(n, |i, _| boxes[i].0);
            let upper = DVector::from_fn(n, |i, _| boxes[i].0 + boxes[i].1);
            let mut x_star = DVector::zeros(n);
            let mut f_star = DVector::zeros(n);
            for i in 0..n {
                let (mode, u, f) = ne[i];
                match mode {
                    0 => x_star[i] = lower[i] + u * (upper[i] - lower[i]),
                    1 => {
                        x_star[i] = lower[i];
                        f_star[i] = f;
                    }
                    _ => {
                        x_star[i] = upper[i];
                        f_star[i] = -f;
                    }
                }
            }
            let b = &f_star - &m * &x_star;
            LqGame {
                m,
                b,
                lower,
                upper,
                x_star,
            }
        })
}

/// A game on a strongly connected digraph with the Lyapunov pair of Lemma 1 (Q = I).
#[derive(Debug, Clone)]
pub struct Instance {
    pub graph: Digraph,
    pub game: LqGame,
    /// H_j, j = 1..N.
    pub h: Vec<DMatrix<f64>>,
    /// P_j with H_jᵀ P_j + P_j H_j = I.
    pub p: Vec<DMatrix<f64>>,
    pub lyapunov: LyapunovSummary,
    pub laplacian_norm: f64,
    pub mu: f64,
    pub lipschitz_max: f64,
}

impl Instance {
    pub fn new(graph: Digraph, game: LqGame) -> Self {
        let n = graph.players();
        let h: Vec<_> = (0..n).map(|j| graph.estimate_block(j)).collect();
        let p: Vec<_> = h
            .iter()
            .map(|hj| {
                solve_lyapunov(hj, &DMatrix::identity(n, n))
                    .expect("strongly connected: H_j is a non-singular M-matrix")
                    .0
            })
            .collect();
        let lyapunov = lemma1(&graph, PStrategy::Lyap).expect("Lemma 1");
        Instance {
            laplacian_norm: graph.laplacian_norm(),
            mu: game.mu(),
            lipschitz_max: game.lipschitz_max(),
            graph,
            game,
            h,
            p,
            lyapunov,
        }
    }

    pub fn n(&self) -> usize {
        self.graph.players()
    }

    /// Applies a block-diagonal (by estimated player) operator to an i-major vector.
    fn blockwise(&self, blocks: &[DMatrix<f64>], v: &DVector<f64>) -> DVector<f64> {
        let n = self.n();
        let mut out = DVector::zeros(n * n);
        for j in 0..n {
            let vj = DVector::from_fn(n, |i, _| v[i * n + j]);
            let wj = &blocks[j] * vj;
            for i in 0..n {
                out[i * n + j] = wj[i];
            }
        }
        out
    }

    /// H v, H = L ⊗ I_N + B_0.
    pub fn apply_h(&self, v: &DVector<f64>) -> DVector<f64> {
        self.blockwise(&self.h, v)
    }
    /// P v.
    pub fn apply_p(&self, v: &DVector<f64>) -> DVector<f64> {
        self.blockwise(&self.p, v)
    }
    /// (PH)ᵀ v = Hᵀ P v.
    pub fn apply_ph_transpose(&self, v: &DVector<f64>) -> DVector<f64> {
        let ht: Vec<_> = self.h.iter().map(|m| m.transpose()).collect();
        self.blockwise(&ht, &self.apply_p(v))
    }
    /// (L ⊗ I_N) v.
    pub fn apply_l_kron(&self, v: &DVector<f64>) -> DVector<f64> {
        let l = self.graph.laplacian();
        let blocks: Vec<_> = (0..self.n()).map(|_| l.clone()).collect();
        self.blockwise(&blocks, v)
    }
    /// 1_N ⊗ v.
    pub fn ones_kron(&self, v: &DVector<f64>) -> DVector<f64> {
        let n = self.n();
        DVector::from_fn(n * n, |k, _| v[k % n])
    }
    /// The block j with the largest ‖P_jH_j‖ and its top singular pair: P_jH_j v = ‖PH‖ u.
    pub fn top_singular_pair_of_ph(&self) -> (usize, DVector<f64>, DVector<f64>) {
        let mut best = (0, f64::NEG_INFINITY, DVector::zeros(0), DVector::zeros(0));
        for j in 0..self.n() {
            let svd = (&self.p[j] * &self.h[j]).svd(true, true);
            let (k, &s) = svd
                .singular_values
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .expect("non-empty");
            if s > best.1 {
                let u = svd.u.as_ref().expect("u").column(k).into_owned();
                let v = svd.v_t.as_ref().expect("v_t").row(k).transpose();
                best = (j, s, u, v);
            }
        }
        (best.0, best.2, best.3)
    }

    /// ‖H‖ = max_j ‖H_j‖.
    pub fn norm_h(&self) -> f64 {
        self.h.iter().map(spectral_norm).fold(0.0, f64::max)
    }

    /// The inputs of Theorem 1 at the given parameters.
    pub fn inputs(&self, p: &Params) -> TheoremInputs {
        TheoremInputs {
            players: self.n(),
            mu: self.mu,
            lipschitz_max: self.lipschitz_max,
            lambda: self.lyapunov.lambda_min_q,
            norm_p: self.lyapunov.norm_p,
            lambda_max_p: self.lyapunov.lambda_max_p,
            norm_ph: self.lyapunov.norm_ph,
            laplacian_norm: self.laplacian_norm,
            alpha: p.alpha,
            beta: p.beta,
            sigma: p.sigma.clone(),
            eta: p.eta,
            kappa: p.kappa,
            a: p.a,
            c_min: p.c.iter().cloned().fold(f64::INFINITY, f64::min),
        }
    }
}

/// A random instance: strongly connected digraph, LQ game, Lyapunov pair.
pub fn arb_instance() -> impl Strategy<Value = Instance> {
    arb_instance_on(2..=8)
}

/// [`arb_instance`] with N drawn from `players`.
pub fn arb_instance_on(
    players: std::ops::RangeInclusive<usize>,
) -> impl Strategy<Value = Instance> {
    arb_strongly_connected_digraph_on(players)
        .prop_flat_map(|g| {
            let n = g.players();
            (Just(g), arb_lq_game(n))
        })
        .prop_map(|(g, game)| Instance::new(g, game))
}

/// The algorithm's parameters.
#[derive(Debug, Clone)]
pub struct Params {
    pub alpha: f64,
    pub beta: f64,
    pub sigma: Vec<f64>,
    pub eta: f64,
    pub kappa: f64,
    pub a: f64,
    pub c: Vec<f64>,
}

/// Where in the admissible set the parameters are drawn: fractions mapped to actual values by
/// [`ParamDraw::published`] or [`ParamDraw::corrected`].
#[derive(Debug, Clone)]
pub struct ParamDraw {
    /// β = β_min (1 + beta_excess).
    pub beta_excess: f64,
    /// α = alpha_fraction · α_max(β).
    pub alpha_fraction: f64,
    /// σ_i = sigma_fraction_i · σ_max.
    pub sigma_fraction: Vec<f64>,
    pub eta: f64,
    pub kappa: f64,
    pub a: f64,
    pub c: Vec<f64>,
}

pub fn arb_params() -> impl Strategy<Value = ParamDraw> {
    (
        prop_oneof![0.001f64..0.1, 0.1f64..10.0],
        prop_oneof![0.001f64..0.05, 0.05f64..0.999],
        proptest::collection::vec(prop_oneof![Just(1.0), 0.01f64..1.0], 8),
        0.01f64..20.0,
        1.001f64..5.0,
        0.01f64..0.99,
        proptest::collection::vec(0.1f64..10.0, 8),
    )
        .prop_map(
            |(beta_excess, alpha_fraction, sigma_fraction, eta, kappa, a, c)| ParamDraw {
                beta_excess,
                alpha_fraction,
                sigma_fraction,
                eta,
                kappa,
                a,
                c,
            },
        )
}

impl ParamDraw {
    fn base(&self, n: usize, sigma_max: f64) -> Params {
        Params {
            alpha: 0.0,
            beta: 0.0,
            sigma: self.sigma_fraction[..n]
                .iter()
                .map(|f| f * sigma_max)
                .collect(),
            eta: self.eta,
            kappa: self.kappa,
            a: self.a,
            c: self.c[..n].to_vec(),
        }
    }

    /// Parameters inside the published bounds (alpha_b), (beta_b), σ ≤ (N−1)/(2N‖L‖²).
    pub fn published(&self, inst: &Instance) -> Params {
        use nse_check::theorem::published as pb;
        let mut p = self.base(
            inst.n(),
            pb::sigma_upper_bound(inst.n(), inst.laplacian_norm),
        );
        let inp = inst.inputs(&p);
        let c = pb::Constants::of(&inp);
        p.beta = pb::beta_lower_bound(&c, inp.mu, inp.lambda) * (1.0 + self.beta_excess);
        p.alpha = self.alpha_fraction * pb::alpha_upper_bound(&c, inp.mu, inp.lambda, p.beta);
        p
    }

    /// Parameters inside the corrected bounds (σ strictly below its bound).
    pub fn corrected(&self, inst: &Instance) -> Params {
        use nse_check::theorem::corrected as cr;
        let sigma_max = cr::sigma_upper_bound(
            inst.n(),
            inst.laplacian_norm,
            inst.lyapunov.lambda_min_q,
            inst.lyapunov.norm_ph,
        );
        let mut p = self.base(inst.n(), sigma_max * 0.999);
        let inp = inst.inputs(&p);
        let c = cr::CorrectedConstants::of(&inp);
        p.beta = cr::beta_lower_bound(&c, inp.mu, inp.lambda) * (1.0 + self.beta_excess);
        p.alpha = self.alpha_fraction * cr::alpha_upper_bound(&c, inp.mu, inp.lambda, p.beta);
        p
    }
}

/// A state (x ∈ 𝒳, arbitrary y) and event errors, as raw draws of the largest size (N = 8).
#[derive(Debug, Clone)]
pub struct StateDraw {
    /// x_i = lower_i + u_i (upper_i − lower_i).
    pub x_fraction: Vec<f64>,
    /// y_ij = x_j + y_scale · y_noise_ij.
    pub y_noise: Vec<f64>,
    pub y_scale: f64,
    pub e_x: Vec<f64>,
    pub e_y: Vec<f64>,
    pub e_scale: f64,
    /// ξ_i ∈ (a, 1) as a fraction of (a, 1).
    pub xi_fraction: Vec<f64>,
    /// δ_i = (1 + slack_i) × the smallest δ_i for which (no_trigger_con) holds.
    pub delta_slack: Vec<f64>,
    /// Adversarial mode: ε_y = r u and e_y = −t v with (u, v) the top singular pair of the block
    /// of PH with the largest norm, e_x = 0, so that the cross term 2βε_yᵀPH(1⊗e_x − e_y) of
    /// (V2_11) equals 2β r t ‖PH‖, its largest value; r = y_scale, t = e_scale.
    pub aligned: bool,
}

pub fn arb_state() -> impl Strategy<Value = StateDraw> {
    let unit = || prop_oneof![1 => Just(0.0), 1 => Just(1.0), 4 => 0.0f64..1.0];
    (
        proptest::collection::vec(unit(), 8),
        proptest::collection::vec(-1.0f64..1.0, 64),
        prop_oneof![Just(0.0), 1e-3f64..0.1, 0.1f64..10.0],
        proptest::collection::vec(-1.0f64..1.0, 8),
        proptest::collection::vec(-1.0f64..1.0, 64),
        prop_oneof![Just(0.0), 1e-3f64..0.1, 0.1f64..10.0],
        proptest::collection::vec(0.001f64..0.999, 8),
        proptest::collection::vec(prop_oneof![Just(0.0), 0.0f64..3.0], 8),
        prop_oneof![2 => Just(false), 1 => Just(true)],
    )
        .prop_map(
            |(
                x_fraction,
                y_noise,
                y_scale,
                e_x,
                e_y,
                e_scale,
                xi_fraction,
                delta_slack,
                aligned,
            )| {
                StateDraw {
                    aligned,
                    x_fraction,
                    y_noise,
                    y_scale,
                    e_x,
                    e_y,
                    e_scale,
                    xi_fraction,
                    delta_slack,
                }
            },
        )
}

/// A state of the closed loop with its event errors and trigger variables.
#[derive(Debug, Clone)]
pub struct State {
    pub x: DVector<f64>,
    pub y: DVector<f64>,
    pub e_x: DVector<f64>,
    pub e_y: DVector<f64>,
    /// ξ_i(t) ∈ (a, 1).
    pub xi: Vec<f64>,
    /// δ_i(t) > 0, chosen so that (no_trigger_con) holds for every i.
    pub delta: Vec<f64>,
}

impl StateDraw {
    pub fn build(&self, inst: &Instance, params: &Params) -> State {
        let n = inst.n();
        let g = &inst.game;
        let x = DVector::from_fn(n, |i, _| {
            g.lower[i] + self.x_fraction[i] * (g.upper[i] - g.lower[i])
        });
        let mut y = DVector::from_fn(n * n, |k, _| x[k % n] + self.y_scale * self.y_noise[k]);
        let mut e_x = DVector::from_fn(n, |i, _| self.e_scale * self.e_x[i]);
        let mut e_y = DVector::from_fn(n * n, |k, _| self.e_scale * self.e_y[k]);
        if self.aligned {
            let (j, u, v) = inst.top_singular_pair_of_ph();
            e_x.fill(0.0);
            for i in 0..n {
                y[i * n + j] = x[j] + self.y_scale * u[i];
                e_y[i * n + j] = -self.e_scale * v[i];
            }
            for l in (0..n).filter(|&l| l != j) {
                for i in 0..n {
                    y[i * n + l] = x[l];
                    e_y[i * n + l] = 0.0;
                }
            }
        }
        let xi: Vec<f64> = (0..n)
            .map(|i| params.a + self.xi_fraction[i] * (1.0 - params.a))
            .collect();
        let mut state = State {
            x,
            y,
            e_x,
            e_y,
            xi,
            delta: vec![0.0; n],
        };
        let rho = trigger_function(inst, params, &state);
        for i in 0..n {
            let room = params.kappa.ln() - state.xi[i].ln();
            // smallest δ_i with ρ_i ≤ (δ_i/c_i)(ln κ − ln ξ_i); a positive floor when ρ_i ≤ 0
            let tight = params.c[i] * rho[i].max(1e-12) / room;
            state.delta[i] = tight * (1.0 + self.delta_slack[i]);
        }
        state
    }
}

/// ρ_i = e_{x_i}² + ‖e_{y_i}‖² − σ_i ‖Σ_j a_ij Δ_ij‖² of (eq: rho), Δ_ij = ŷ_i − ŷ_j.
pub fn trigger_function(inst: &Instance, params: &Params, s: &State) -> Vec<f64> {
    let n = inst.n();
    let consensus = consensus_sums(inst, s);
    (0..n)
        .map(|i| {
            let ey: f64 = (0..n).map(|j| s.e_y[i * n + j].powi(2)).sum();
            s.e_x[i].powi(2) + ey - params.sigma[i] * consensus[i]
        })
        .collect()
}

/// ‖Σ_j a_ij Δ_ij‖² per player, computed from the definition (consensus_e).
pub fn consensus_sums(inst: &Instance, s: &State) -> Vec<f64> {
    let n = inst.n();
    let y_hat = &s.y + &s.e_y;
    (0..n)
        .map(|i| {
            (0..n)
                .map(|k| {
                    (0..n)
                        .map(|j| inst.graph.weight(i, j) * (y_hat[i * n + k] - y_hat[j * n + k]))
                        .sum::<f64>()
                        .powi(2)
                })
                .sum()
        })
        .collect()
}

/// (no_trigger_con) for every player.
pub fn no_trigger_holds(inst: &Instance, params: &Params, s: &State) -> bool {
    let rho = trigger_function(inst, params, s);
    (0..inst.n()).all(|i| {
        rho[i] <= s.delta[i] / params.c[i] * (params.kappa.ln() - s.xi[i].ln()) * (1.0 + 1e-12)
    })
}

/// The exact quantities of the closed loop (c_x_dyn_et), (c_y_dyn_et) at a state.
#[derive(Debug, Clone)]
pub struct Flow {
    pub eps_x: DVector<f64>,
    pub eps_y: DVector<f64>,
    /// ẋ.
    pub x_dot: DVector<f64>,
    /// ẏ = −βH(ŷ − 1⊗x̂).
    pub y_dot: DVector<f64>,
    /// ε̇_y = ẏ − 1⊗ẋ.
    pub eps_y_dot: DVector<f64>,
    /// V̇1 = 2ε_xᵀẋ.
    pub v1_dot: f64,
    /// V̇2 = 2ε_yᵀPε̇_y.
    pub v2_dot: f64,
    pub v1: f64,
    pub v2: f64,
    /// Σ_i (δ_i/c_i)(ln κ − ln ξ_i).
    pub trigger_sum: f64,
}

pub fn flow(inst: &Instance, params: &Params, s: &State) -> Flow {
    let g = &inst.game;
    let n = inst.n();
    let eps_x = &s.x - &g.x_star;
    let eps_y = &s.y - inst.ones_kron(&s.x);
    let x_dot = g.project(&(&s.x - g.estimate_gradient(&s.y) * params.alpha)) - &s.x;
    let y_hat = &s.y + &s.e_y;
    let x_hat = &s.x + &s.e_x;
    let y_dot = -inst.apply_h(&(y_hat - inst.ones_kron(&x_hat))) * params.beta;
    let eps_y_dot = &y_dot - inst.ones_kron(&x_dot);
    let v1_dot = 2.0 * eps_x.dot(&x_dot);
    let v2_dot = 2.0 * eps_y.dot(&inst.apply_p(&eps_y_dot));
    let v1 = eps_x.norm_squared();
    let v2 = eps_y.dot(&inst.apply_p(&eps_y));
    let trigger_sum = (0..n)
        .map(|i| s.delta[i] / params.c[i] * (params.kappa.ln() - s.xi[i].ln()))
        .sum();
    Flow {
        eps_x,
        eps_y,
        x_dot,
        y_dot,
        eps_y_dot,
        v1_dot,
        v2_dot,
        v1,
        v2,
        trigger_sum,
    }
}

/// `lhs ≤ rhs` up to rounding: a relative tolerance on the size of the terms involved.
pub fn leq(lhs: f64, rhs: f64, scale: f64) -> bool {
    lhs <= rhs + 1e-9 * (scale.abs() + lhs.abs() + rhs.abs() + 1e-300)
}

/// A `game.toml` for the instance at the given parameters, with a `[simulation]` table: one run
/// of the stochastic law (ET_law), x(0) = `x0`, y(0) = `y0` (row i = player i's estimates), and
/// the step equal to the check period (the trigger is evaluated at every step).
pub fn game_file(
    inst: &Instance,
    p: &Params,
    x0: &[f64],
    y0: &[f64],
    horizon: f64,
    step: f64,
    seed: u64,
) -> String {
    let n = inst.n();
    let list = |v: &[f64]| {
        let items: Vec<String> = v.iter().map(|x| format!("{x:e}")).collect();
        format!("[{}]", items.join(", "))
    };
    let rows = |m: &DMatrix<f64>| {
        let r: Vec<String> = (0..m.nrows())
            .map(|i| list(&m.row(i).iter().cloned().collect::<Vec<_>>()))
            .collect();
        format!("[{}]", r.join(", "))
    };
    let g = &inst.game;
    let y_rows: Vec<String> = (0..n).map(|i| list(&y0[i * n..(i + 1) * n])).collect();
    format!(
        r#"
[game]
lower = {lower}
upper = {upper}
[game.cost]
model = "linear_quadratic"
matrix = {matrix}
offset = {offset}
[graph]
adjacency = {adjacency}
[algorithm]
alpha = {alpha:e}
beta = {beta:e}
sigma = {sigma}
eta = {eta:e}
kappa = {kappa:e}
c = {c}
a = {a:e}
delta0 = 1.0
[simulation]
x0 = {x0}
y0 = [{y0}]
horizon = {horizon:e}
step = {step:e}
check_period = {step:e}
runs = 1
seed = {seed}
trigger = "stochastic"
"#,
        lower = list(g.lower.as_slice()),
        upper = list(g.upper.as_slice()),
        matrix = rows(&g.m),
        offset = list(g.b.as_slice()),
        adjacency = rows(inst.graph.adjacency()),
        alpha = p.alpha,
        beta = p.beta,
        sigma = list(&p.sigma),
        eta = p.eta,
        kappa = p.kappa,
        c = list(&p.c),
        a = p.a,
        x0 = list(x0),
        y0 = y_rows.join(", "),
    )
}

/// The N²×N² matrix H = L ⊗ I_N + B_0 in the paper's (i-major) order, assembled densely:
/// index (i, j) ↦ i N + j, B_0 = diag(a_11, …, a_1N, a_21, …, a_NN).
pub fn dense_h(g: &Digraph) -> DMatrix<f64> {
    let n = g.players();
    let l = g.laplacian();
    let mut h = l.kronecker(&DMatrix::<f64>::identity(n, n));
    for i in 0..n {
        for j in 0..n {
            h[(i * n + j, i * n + j)] += g.weight(i, j);
        }
    }
    h
}

/// The dense Kronecker solve of Aᵀ X + X A = C: (I ⊗ Aᵀ + Aᵀ ⊗ I) vec X = vec C.
pub fn kronecker_lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let k = eye.kronecker(&a.transpose()) + a.transpose().kronecker(&eye);
    let x = k
        .lu()
        .solve(&DVector::from_column_slice(c.as_slice()))
        .expect("non-singular Lyapunov operator");
    DMatrix::from_column_slice(n, n, x.as_slice())
}

/// The `nse-check` binary.
pub fn nse() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("nse-check").expect("the binary is built")
}

/// A temporary file holding `text`.
pub fn write_file(text: &str) -> tempfile::NamedTempFile {
    use std::io::Write;
    let mut f = tempfile::NamedTempFile::new().expect("a temporary file");
    f.write_all(text.as_bytes()).expect("written");
    f
}

/// [`TWO_PLAYER`] with `from` replaced by `to` (which must occur).
pub fn mutate(from: &str, to: &str) -> String {
    assert!(TWO_PLAYER.contains(from), "{from:?} not in the base file");
    TWO_PLAYER.replacen(from, to, 1)
}

/// `nse-check <command> <file with text> <args>` is refused as bad input: exit 2, exactly one
/// line on stderr naming `needle`, no panic.
pub fn assert_cli_rejected(command: &str, text: &str, args: &[&str], needle: &str) {
    let f = write_file(text);
    let out = nse()
        .arg(command)
        .arg(f.path())
        .args(args)
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains(needle), "{err:?} does not mention {needle:?}");
}
