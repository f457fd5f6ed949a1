//! Linear sum assignment with scipy's exact algorithm (and so its tie-breaking), via the `lsap` crate,
//! and the connected components that split a sparse assignment into small ones.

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
        debug_assert_eq!(self.neg.len(), nr * nc);
        // Every matrix built here is finite and complete, so the solver cannot fail; an empty answer
        // would only under-count matches, never panic.
        lsap::solve(nr, nc, &self.neg, false).unwrap_or_default()
    }
}

/// The largest total weight of one-to-one matches among the pairs `ends` (gt id in `0..ng`, tracker
/// id in `0..nt`) weighted by `weight`: an exact assignment per connected component of the pairs.
pub fn max_matched(ng: usize, nt: usize, ends: &[(usize, usize)], weight: &[f64]) -> f64 {
    max_matching(ng, nt, ends, weight).0
}

/// [`max_matched`]'s total, and the indices into `ends` of the pairs that one optimal matching
/// takes (ascending within each component).
pub fn max_matching(
    ng: usize,
    nt: usize,
    ends: &[(usize, usize)],
    weight: &[f64],
) -> (f64, Vec<usize>) {
    let mut assigner = Assigner::default();
    let mut score = Vec::new();
    let mut total = 0.0;
    let mut chosen = Vec::new();
    // The edge at each cell of a component's matrix (a component holds each pair once), to name
    // the chosen ones.
    let mut edge_at = Vec::new();
    for c in components(ng, nt, ends) {
        if let [k] = c.edges[..] {
            total += weight[k];
            chosen.push(k);
            continue;
        }
        let nc = c.right.len();
        score.clear();
        score.resize(c.left.len() * nc, 0.0);
        edge_at.clear();
        edge_at.resize(c.left.len() * nc, usize::MAX);
        for (&k, &(r, col)) in c.edges.iter().zip(&c.local) {
            score[r * nc + col] = weight[k];
            edge_at[r * nc + col] = k;
        }
        let (rows, cols) = assigner.maximize(c.left.len(), nc, &score);
        for (&r, &col) in rows.iter().zip(&cols) {
            total += score[r * nc + col];
            if edge_at[r * nc + col] != usize::MAX {
                chosen.push(edge_at[r * nc + col]);
            }
        }
    }
    (total, chosen)
}

/// One connected component of a bipartite graph, with its nodes numbered locally.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Component {
    /// Indices of its edges in the input, ascending.
    pub edges: Vec<usize>,
    /// Its left nodes, in order of first appearance among `edges`.
    pub left: Vec<usize>,
    /// Its right nodes, in order of first appearance among `edges`.
    pub right: Vec<usize>,
    /// Each edge's (position in `left`, position in `right`), parallel to `edges`.
    pub local: Vec<(usize, usize)>,
}

/// Splits the bipartite graph of `edges` (left node < `nl`, right node < `nr`) into its connected
/// components, ordered by their smallest left node, so that each can be one small assignment.
pub fn components(nl: usize, nr: usize, edges: &[(usize, usize)]) -> Vec<Component> {
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    // Left node l is node l, right node r is node nl + r; a root is its component's smallest node,
    // which is always a left one.
    let mut parent: Vec<usize> = (0..nl + nr).collect();
    for &(l, r) in edges {
        let (a, b) = (root(&mut parent, l), root(&mut parent, nl + r));
        if a != b {
            parent[a.max(b)] = a.min(b);
        }
    }
    let mut slot = vec![usize::MAX; nl];
    let mut out: Vec<Component> = Vec::new();
    let (mut at_left, mut at_right) = (vec![usize::MAX; nl], vec![usize::MAX; nr]);
    let mut order: Vec<(usize, usize)> = edges
        .iter()
        .enumerate()
        .map(|(k, &(l, _))| (root(&mut parent, l), k))
        .collect();
    order.sort_unstable();
    for (rt, k) in order {
        if slot[rt] == usize::MAX {
            slot[rt] = out.len();
            out.push(Component::default());
        }
        let c = &mut out[slot[rt]];
        let (l, r) = edges[k];
        if at_left[l] == usize::MAX {
            at_left[l] = c.left.len();
            c.left.push(l);
        }
        if at_right[r] == usize::MAX {
            at_right[r] = c.right.len();
            c.right.push(r);
        }
        c.edges.push(k);
        c.local.push((at_left[l], at_right[r]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_split_and_number_locally() {
        // Left 0-1 share right 1; left 2 alone with right 0; left 3 has no edge.
        let c = components(4, 3, &[(1, 1), (2, 0), (0, 1), (0, 2)]);
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].edges, vec![0, 2, 3]);
        assert_eq!(c[0].left, vec![1, 0]);
        assert_eq!(c[0].right, vec![1, 2]);
        assert_eq!(c[0].local, vec![(0, 0), (1, 0), (1, 1)]);
        assert_eq!((c[1].edges.clone(), c[1].left.clone()), (vec![1], vec![2]));
    }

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
