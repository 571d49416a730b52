//! The assignment step of py-motmetrics: minimum total cost over the pairs allowed, with as
//! many pairs as possible.

/// Pairs `(row, column)` of a minimum-cost assignment on the `rows x cols` row-major `costs`,
/// where NaN or infinite entries are pairs that may not be matched. Like py-motmetrics'
/// `lap.linear_sum_assignment` with SciPy: forbidden pairs get a cost so large that the
/// solver uses as many allowed pairs as it can, then they are dropped from the result.
/// Rows come out in increasing order.
pub fn match_min_cost(rows: usize, cols: usize, costs: &[f64]) -> Vec<(usize, usize)> {
    assert_eq!(costs.len(), rows * cols, "cost matrix is not rows x cols");
    if rows == 0 || cols == 0 {
        return Vec::new();
    }
    let mut max_abs: Option<f64> = None;
    let mut all_valid = true;
    for &c in costs {
        if c.is_finite() {
            max_abs = Some(max_abs.map_or(c.abs(), |m: f64| m.max(c.abs())));
        } else {
            all_valid = false;
        }
    }
    let Some(max_abs) = max_abs else {
        return Vec::new();
    };
    let solved = if all_valid {
        lsap::solve(rows, cols, &costs.to_vec(), false)
    } else {
        // py-motmetrics' add_expensive_edges: l = 2 r c + 1 with c = max|valid| + 1, so that one
        // forbidden pair costs more than any assignment of allowed pairs could.
        let large = 2.0 * rows.min(cols) as f64 * (max_abs + 1.0) + 1.0;
        let finite: Vec<f64> = costs.iter().map(|&c| if c.is_finite() { c } else { large }).collect();
        lsap::solve(rows, cols, &finite, false)
    };
    let (r, c) = solved.expect("a finite cost matrix always has an assignment");
    r.into_iter()
        .zip(c)
        .filter(|&(i, j)| costs[i * cols + j].is_finite())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: f64 = f64::NAN;

    #[test]
    fn picks_the_cheapest_assignment() {
        assert_eq!(match_min_cost(2, 2, &[0.1, 0.2, 0.3, 0.9]), vec![(0, 1), (1, 0)]);
    }

    #[test]
    fn prefers_more_pairs_over_cheaper_ones() {
        // Pairing (0,0) alone costs 0.0 but leaves row 1 unmatched; two pairs win.
        assert_eq!(match_min_cost(2, 2, &[0.0, 0.4, 0.4, N]), vec![(0, 1), (1, 0)]);
    }

    #[test]
    fn forbidden_pairs_never_match() {
        assert_eq!(match_min_cost(2, 3, &[N, N, 0.5, N, N, N]), vec![(0, 2)]);
        assert!(match_min_cost(2, 2, &[N, N, N, N]).is_empty());
        assert!(match_min_cost(0, 3, &[]).is_empty());
        // Tall matrices work too; rows come out sorted.
        assert_eq!(match_min_cost(3, 1, &[0.9, 0.1, 0.5]), vec![(1, 0)]);
    }
}
