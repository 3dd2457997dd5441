//! The communication digraph 𝒢 (Section 2.2): adjacency A = \[a_ij\] (a_ij > 0 when player i hears
//! player j), in-degrees d_i^in, the Laplacian L = D − A, strong connectivity, and the blocks of
//! H = L ⊗ I_N + B_0 of Lemma 1.
//!
//! Ordered by player `i` first (the paper's stacking y = [y_1; …; y_N]), H is not block diagonal;
//! ordered by the *estimated* player j it is: the entries y_{1j}, …, y_{Nj} of every player's
//! estimate of j interact only with each other, through H_j = L + diag(a_{1j}, …, a_{Nj}).
//! Everything downstream works on these N blocks of size N and never forms the N²×N² matrix.

use nalgebra::DMatrix;
use petgraph::algo::tarjan_scc;
use petgraph::graph::DiGraph;
use std::sync::OnceLock;
use thiserror::Error;

#[derive(Debug, Error, PartialEq)]
pub enum NetworkError {
    #[error("the adjacency matrix must be square with one row per player ({players}), got {rows}×{cols}")]
    Shape {
        players: usize,
        rows: usize,
        cols: usize,
    },
    #[error("a_{i}{j} = {value}: weights must be finite and ≥ 0", i = .i + 1, j = .j + 1)]
    BadWeight { i: usize, j: usize, value: f64 },
    #[error("player {} hears itself (a self-loop); the paper's graphs have none", .0 + 1)]
    SelfLoop(usize),
}

/// A weighted digraph on players 0..n (printed 1-based). Immutable once built, so the norms
/// that cost O(N³) to O(N⁴) are computed once and kept (`bounds` asks for ‖H‖ once per
/// candidate of its suggestion search, tens of times).
#[derive(Debug, Clone)]
pub struct Digraph {
    adjacency: DMatrix<f64>,
    laplacian_norm: OnceLock<f64>,
    estimate_matrix_norm: OnceLock<f64>,
}

impl PartialEq for Digraph {
    fn eq(&self, other: &Self) -> bool {
        self.adjacency == other.adjacency
    }
}

impl Digraph {
    /// From A with a_ij > 0 when i hears j.
    pub fn from_adjacency(adjacency: DMatrix<f64>) -> Result<Self, NetworkError> {
        let (rows, cols) = adjacency.shape();
        if rows != cols {
            return Err(NetworkError::Shape {
                players: rows,
                rows,
                cols,
            });
        }
        for i in 0..rows {
            for j in 0..cols {
                let value = adjacency[(i, j)];
                if !value.is_finite() || value < 0.0 {
                    return Err(NetworkError::BadWeight { i, j, value });
                }
                if i == j && value != 0.0 {
                    return Err(NetworkError::SelfLoop(i));
                }
            }
        }
        Ok(Self {
            adjacency,
            laplacian_norm: OnceLock::new(),
            estimate_matrix_norm: OnceLock::new(),
        })
    }

    pub fn players(&self) -> usize {
        self.adjacency.nrows()
    }

    /// A = \[a_ij\].
    pub fn adjacency(&self) -> &DMatrix<f64> {
        &self.adjacency
    }

    /// a_ij.
    pub fn weight(&self, i: usize, j: usize) -> f64 {
        self.adjacency[(i, j)]
    }

    /// The players i hears: j with a_ij > 0.
    pub fn in_neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.players()).filter(move |&j| self.adjacency[(i, j)] > 0.0)
    }

    /// Number of edges (pairs with a_ij > 0).
    pub fn edge_count(&self) -> usize {
        self.adjacency.iter().filter(|&&w| w > 0.0).count()
    }

    /// d_i^in = Σ_j a_ij.
    pub fn in_degree(&self) -> Vec<f64> {
        (0..self.players())
            .map(|i| self.adjacency.row(i).sum())
            .collect()
    }

    /// L = D − A.
    pub fn laplacian(&self) -> DMatrix<f64> {
        let n = self.players();
        let degrees = self.in_degree();
        DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                degrees[i]
            } else {
                -self.adjacency[(i, j)]
            }
        })
    }

    /// ‖L‖, the induced 2-norm (largest singular value).
    pub fn laplacian_norm(&self) -> f64 {
        *self
            .laplacian_norm
            .get_or_init(|| spectral_norm(&self.laplacian()))
    }

    /// The strongly connected components, each sorted, players 0-based, in a stable order.
    pub fn strongly_connected_components(&self) -> Vec<Vec<usize>> {
        let n = self.players();
        let mut g = DiGraph::<(), ()>::with_capacity(n, self.edge_count());
        let nodes: Vec<_> = (0..n).map(|_| g.add_node(())).collect();
        for i in 0..n {
            for j in self.in_neighbours(i) {
                // information flows j → i
                g.add_edge(nodes[j], nodes[i], ());
            }
        }
        let mut components: Vec<Vec<usize>> = tarjan_scc(&g)
            .into_iter()
            .map(|c| {
                let mut v: Vec<usize> = c.into_iter().map(|ix| ix.index()).collect();
                v.sort_unstable();
                v
            })
            .collect();
        components.sort();
        components
    }

    /// 𝒢 is strongly connected: a directed path from every node to every other.
    pub fn is_strongly_connected(&self) -> bool {
        self.strongly_connected_components().len() == 1
    }

    /// H_j = L + diag(a_{1j}, …, a_{Nj}): the block of H = L ⊗ I_N + B_0 that acts on every
    /// player's estimate of player j.
    pub fn estimate_block(&self, j: usize) -> DMatrix<f64> {
        self.estimate_block_of(self.laplacian(), j)
    }

    /// [`Self::estimate_block`] from the Laplacian L (computed once by callers that take all N
    /// blocks).
    pub fn estimate_block_of(&self, laplacian: DMatrix<f64>, j: usize) -> DMatrix<f64> {
        let mut h = laplacian;
        for i in 0..self.players() {
            h[(i, i)] += self.adjacency[(i, j)];
        }
        h
    }

    /// An upper bound of ‖H‖ = ‖L ⊗ I_N + B_0‖ = max_j ‖H_j‖ (H is block diagonal by estimated
    /// player): the exact maximum of ‖H_j‖ up to 100 players, the triangle inequality
    /// ‖L‖ + max_ij a_ij beyond (N blocks of N×N norms would cost O(N⁴)).
    pub fn estimate_matrix_norm(&self) -> f64 {
        *self.estimate_matrix_norm.get_or_init(|| {
            let n = self.players();
            let triangle =
                self.laplacian_norm() + self.adjacency.iter().cloned().fold(0.0, f64::max);
            if n > 100 {
                return triangle;
            }
            let exact = (0..n)
                .map(|j| spectral_norm(&self.estimate_block(j)))
                .fold(0.0, f64::max);
            exact.min(triangle)
        })
    }

    /// Players that can reach every other through the pinning of block j, i.e. whether every
    /// node is reachable from the out-neighbours of j. H_j is a non-singular M-matrix exactly
    /// then (a graph fact, independent of the numerics).
    pub fn block_is_pinned_everywhere(&self, j: usize) -> bool {
        let n = self.players();
        let mut seen = vec![false; n];
        let mut stack: Vec<usize> = (0..n).filter(|&i| self.adjacency[(i, j)] > 0.0).collect();
        for &i in &stack {
            seen[i] = true;
        }
        while let Some(k) = stack.pop() {
            for i in 0..n {
                if !seen[i] && self.adjacency[(i, k)] > 0.0 {
                    seen[i] = true;
                    stack.push(i);
                }
            }
        }
        seen.iter().all(|&s| s)
    }
}

/// From this size on [`spectral_norm`] takes the faer kernel of the large Lemma 1 blocks (a
/// blocked product, then a proved upper bound of its top eigenvalue, within a relative
/// 4 (n + 2)² ε √n of it).
const FAER_NORM_MIN: usize = 32;

/// Largest singular value of a dense matrix.
pub fn spectral_norm(m: &DMatrix<f64>) -> f64 {
    // λ_max(MᵀM) through the symmetric eigensolver: only the largest eigenvalue is used, and it
    // is computed to high relative accuracy; cheaper than a full SVD for the sizes used here.
    if m.is_empty() {
        return 0.0;
    }
    if m.nrows().min(m.ncols()) >= FAER_NORM_MIN {
        let f = crate::lyapunov::dense::to_faer(m);
        if let Some(norm) = crate::lyapunov::dense::spectral_norm(f.as_ref()) {
            return norm;
        }
    }
    let gram = m.transpose() * m;
    let top = gram
        .symmetric_eigenvalues()
        .iter()
        .cloned()
        .fold(0.0_f64, f64::max);
    top.max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cycle(n: usize) -> Digraph {
        // i hears i-1
        let a = DMatrix::from_fn(n, n, |i, j| if j == (i + n - 1) % n { 1.0 } else { 0.0 });
        Digraph::from_adjacency(a).unwrap()
    }

    #[test]
    fn laplacian_of_a_cycle() {
        let g = cycle(3);
        let l = g.laplacian();
        assert_eq!(l[(0, 0)], 1.0);
        assert_eq!(l[(0, 2)], -1.0);
        assert_eq!(l.row(1).sum(), 0.0);
        assert_eq!(g.in_degree(), vec![1.0, 1.0, 1.0]);
        // L = I − C with C a cyclic permutation: singular values |1 − ω| with ω^3 = 1, max √3
        assert!((g.laplacian_norm() - 3f64.sqrt()).abs() < 1e-12);
        assert!(g.is_strongly_connected());
    }

    #[test]
    fn path_is_not_strongly_connected() {
        // 2 hears 1, 3 hears 2
        let mut a = DMatrix::zeros(3, 3);
        a[(1, 0)] = 1.0;
        a[(2, 1)] = 1.0;
        let g = Digraph::from_adjacency(a).unwrap();
        assert_eq!(
            g.strongly_connected_components(),
            vec![vec![0], vec![1], vec![2]]
        );
        assert!(!g.is_strongly_connected());
        // block 0: pinned at player 2 (who hears 1) and reaches 3, but not player 1 itself
        assert!(!g.block_is_pinned_everywhere(0));
    }

    #[test]
    fn estimate_block_adds_the_column_of_a() {
        let g = cycle(3);
        let h0 = g.estimate_block(0);
        // player 2 (index 1) hears player 1 (index 0): a_21 = 1 lands on H_1[1,1]
        assert_eq!(h0[(1, 1)], 2.0);
        assert_eq!(h0[(0, 0)], 1.0);
        assert!(g.block_is_pinned_everywhere(0));
    }

    #[test]
    fn rejects_self_loops_and_negative_weights() {
        let mut a = DMatrix::zeros(2, 2);
        a[(0, 0)] = 1.0;
        assert_eq!(Digraph::from_adjacency(a), Err(NetworkError::SelfLoop(0)));
        let mut a = DMatrix::zeros(2, 2);
        a[(0, 1)] = -1.0;
        assert!(matches!(
            Digraph::from_adjacency(a),
            Err(NetworkError::BadWeight { .. })
        ));
    }
}
