//! Linear sum assignment with scipy's exact algorithm (and so its tie-breaking), via the `lsap` crate.

/// Reusable buffers for maximum-score assignments.
#[derive(Default)]
pub struct Assigner {
    neg: Vec<f64>,
}

impl Assigner {
    /// Solves `linear_sum_assignment(-score)` for a row-major `nr x nc` matrix, as TrackEval calls scipy.
    /// Returns (rows, cols) sorted by row, `min(nr, nc)` pairs.
    pub fn maximize(&mut self, nr: usize, nc: usize, score: &[f64]) -> (Vec<usize>, Vec<usize>) {
        self.neg.clear();
        self.neg.extend(score.iter().map(|v| -v));
        self.minimize_prepared(nr, nc)
    }

    /// Solves `linear_sum_assignment(cost)` for a row-major `nr x nc` matrix.
    pub fn minimize(&mut self, nr: usize, nc: usize, cost: &[f64]) -> (Vec<usize>, Vec<usize>) {
        self.neg.clear();
        self.neg.extend_from_slice(cost);
        self.minimize_prepared(nr, nc)
    }

    fn minimize_prepared(&mut self, nr: usize, nc: usize) -> (Vec<usize>, Vec<usize>) {
        debug_assert_eq!(self.neg.len(), nr * nc);
        // Every matrix built here is finite and complete, so the solver cannot fail; an empty answer
        // would only under-count matches, never panic.
        lsap::solve(nr, nc, &self.neg, false).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_the_maximum_and_breaks_ties_like_scipy() {
        let mut a = Assigner::default();
        let (r, c) = a.maximize(2, 3, &[0.1, 0.9, 0.0, 0.8, 0.85, 0.0]);
        assert_eq!((r, c), (vec![0, 1], vec![1, 0]));
        // scipy returns the identity for a constant matrix.
        let (r, c) = a.maximize(3, 3, &[1.0; 9]);
        assert_eq!((r, c), (vec![0, 1, 2], vec![0, 1, 2]));
        // Tall matrices are transposed and the answer sorted by row.
        let (r, c) = a.maximize(3, 1, &[0.2, 0.7, 0.1]);
        assert_eq!((r, c), (vec![1], vec![0]));
    }
}
