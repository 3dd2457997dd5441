//! The search mathematics of `tune`: log-spaced grids, the bisection for the largest value of a
//! monotone predicate (σ feasibility: every condition of the corrected Theorem 1 and of its
//! sampled form at a fixed check period gets harder as σ grows, through
//! c4 = 4‖L‖‖PH‖√(Nσ) in ω2 = β(λ − c4) − 2αC2C3 of (V2_11)), and the Pareto front of
//! certified rate against communication.

/// `n` values from `lo` to `hi` (both included), equally spaced in log scale; `[lo]` for n ≤ 1.
pub fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n <= 1 || lo == hi {
        return vec![lo];
    }
    let (a, b) = (lo.ln(), hi.ln());
    (0..n)
        .map(|k| {
            if k == 0 {
                lo
            } else if k + 1 == n {
                hi
            } else {
                (a + (b - a) * k as f64 / (n - 1) as f64).exp()
            }
        })
        .collect()
}

/// The largest s in [`lo`, `hi`] (0 < lo < hi) at which `passes` holds, found by bisection in
/// log scale, assuming `passes` is monotone (true below a threshold, false above): `hi` when it
/// passes, `None` when `lo` does not, else a value that passed, within the relative resolution
/// `rel` of the threshold (at most 200 halvings). Every value returned was itself tested, so an
/// answer never rests on the monotonicity, only its optimality does.
pub fn largest_passing(
    lo: f64,
    hi: f64,
    rel: f64,
    mut passes: impl FnMut(f64) -> bool,
) -> Option<f64> {
    if !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
        return None;
    }
    if passes(hi) {
        return Some(hi);
    }
    if !passes(lo) {
        return None;
    }
    let (mut good, mut bad) = (lo, hi);
    for _ in 0..200 {
        if bad / good <= 1.0 + rel {
            break;
        }
        let mid = (good * bad).sqrt();
        if passes(mid) {
            good = mid;
        } else {
            bad = mid;
        }
    }
    Some(good)
}

/// The indices of the points (rate, communication) on the Pareto front: no other point has a
/// rate at least as large and a communication at most as large with one of them strictly
/// better. Ordered by increasing rate; ties (equal pairs) keep the first.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let dominated = |i: usize| {
        let (r, g) = points[i];
        points.iter().enumerate().any(|(j, &(rj, gj))| {
            j != i && rj >= r && gj <= g && (rj > r || gj < g || (rj == r && gj == g && j < i))
        })
    };
    let mut front: Vec<usize> = (0..points.len()).filter(|&i| !dominated(i)).collect();
    front.sort_by(|&a, &b| points[a].0.total_cmp(&points[b].0));
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_grid_ends_at_its_bounds() {
        let g = log_grid(1e-3, 1.0, 4);
        assert_eq!(g.len(), 4);
        assert_eq!(g[0], 1e-3);
        assert_eq!(g[3], 1.0);
        assert!((g[1] - 1e-2).abs() < 1e-15);
        assert_eq!(log_grid(2.0, 5.0, 1), vec![2.0]);
    }

    #[test]
    fn bisection_finds_the_threshold_from_below() {
        let t = 0.0123;
        let s = largest_passing(1e-9, 1.0, 1e-6, |s| s < t).unwrap();
        assert!(s < t && s > t * (1.0 - 2e-6), "{s}");
        assert_eq!(largest_passing(1e-9, 1.0, 1e-6, |_| true), Some(1.0));
        assert_eq!(largest_passing(1e-9, 1.0, 1e-6, |_| false), None);
        assert_eq!(largest_passing(0.0, 1.0, 1e-6, |_| true), None);
    }

    #[test]
    fn the_front_keeps_only_undominated_points() {
        let p = [(1.0, 5.0), (2.0, 6.0), (1.5, 7.0), (0.5, 4.0), (2.0, 6.0)];
        assert_eq!(pareto_front(&p), vec![3, 0, 1]);
    }
}
