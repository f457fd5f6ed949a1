//! Joining tracklets into trajectories. By default ([`link_chains`]) the one-to-one links of least
//! total cost, an assignment problem per group of competing tracklets. The paper's clustering
//! (reference section 9, [`cluster`]): greedy local search over five moves (split, assign,
//! merge, switch, break) under the chain-feasibility rule, first improvement per tracklet in end-frame
//! order, at most `passes` passes. Move costs are incremental: per tracklet, the summed edge cost to
//! each cluster holding one of its neighbours is kept up to date, so no cluster is ever re-summed.

use tnt_mot::metrics::assign::components;

use crate::config::{Linking, Moves, TrackerConfig};
use crate::graph::Graph;
use crate::tracklet::Tracklet;

/// The five moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Move {
    /// The tracklet leaves its cluster as a singleton.
    Split,
    /// The tracklet joins another cluster.
    Assign(usize),
    /// Its cluster and another become one.
    Merge(usize),
    /// Its cluster and another exchange their tails after the tracklet's end.
    Switch(usize),
    /// Its cluster is cut after the tracklet's end.
    Break,
}

/// Counts of accepted moves and the search's progress.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClusterStats {
    /// Passes run.
    pub passes: usize,
    /// Accepted split moves.
    pub splits: usize,
    /// Accepted assign moves.
    pub assigns: usize,
    /// Accepted merge moves.
    pub merges: usize,
    /// Accepted switch moves.
    pub switches: usize,
    /// Accepted break moves.
    pub breaks: usize,
    /// Total cost (sum over clusters of bias + internal edge costs) at the end.
    pub cost: f64,
}

struct State<'a> {
    tr: &'a [Tracklet],
    g: &'a Graph,
    costs: &'a [f64],
    bias: f64,
    members: Vec<Vec<usize>>,
    of: Vec<usize>,
    /// Per tracklet: (cluster, summed cost to its neighbours in that cluster, how many).
    sums: Vec<Vec<(usize, f64, u32)>>,
    free: Vec<usize>,
    tag: Vec<u8>,
}

const EPS: f64 = 1e-9;

impl<'a> State<'a> {
    fn key(&self, t: usize) -> (u32, u32, usize) {
        (self.tr[t].end(), self.tr[t].start, t)
    }

    fn sum(&self, t: usize, c: usize) -> f64 {
        self.sums[t].iter().find(|e| e.0 == c).map_or(0.0, |e| e.1)
    }

    fn add_sum(&mut self, t: usize, c: usize, v: f64, n: i32) {
        let s = &mut self.sums[t];
        if let Some(k) = s.iter().position(|e| e.0 == c) {
            s[k].1 += v;
            s[k].2 = (s[k].2 as i32 + n) as u32;
            if s[k].2 == 0 {
                s.swap_remove(k);
            }
        } else if n > 0 {
            s.push((c, v, n as u32));
        }
    }

    fn new_cluster(&mut self) -> usize {
        while let Some(c) = self.free.pop() {
            if self.members[c].is_empty() {
                return c;
            }
        }
        self.members.push(Vec::new());
        self.members.len() - 1
    }

    /// Moves tracklet `x` to cluster `to`, keeping member lists sorted and neighbour sums current.
    fn relocate(&mut self, x: usize, to: usize) {
        let from = self.of[x];
        if from == to {
            return;
        }
        for k in 0..self.g.adj[x].len() {
            let (y, e) = self.g.adj[x][k];
            let c = self.costs[e];
            self.add_sum(y, from, -c, -1);
            self.add_sum(y, to, c, 1);
        }
        let key = self.key(x);
        let pos = self.members[from]
            .iter()
            .position(|&m| m == x)
            .expect("member");
        self.members[from].remove(pos);
        let tr = self.tr;
        let ins = self.members[to].partition_point(|&m| (tr[m].end(), tr[m].start, m) < key);
        self.members[to].insert(ins, x);
        self.of[x] = to;
        if self.members[from].is_empty() {
            self.free.push(from);
        }
    }

    /// Whether a list sorted by end frame is a chain: every consecutive pair are neighbours.
    fn chain(&self, list: &[usize]) -> bool {
        list.windows(2).all(|w| self.g.edge(w[0], w[1]).is_some())
    }

    /// Whether removing `t` from its cluster keeps it a chain.
    fn removable(&self, t: usize) -> bool {
        let m = &self.members[self.of[t]];
        let p = m.iter().position(|&x| x == t).expect("member");
        p == 0 || p + 1 == m.len() || self.g.edge(m[p - 1], m[p + 1]).is_some()
    }

    /// Whether `t` can join cluster `c`: chain-feasible and conflict-free.
    fn insertable(&self, t: usize, c: usize) -> bool {
        if self.g.conflicts[t].iter().any(|&u| self.of[u] == c) {
            return false;
        }
        let m = &self.members[c];
        let key = self.key(t);
        let tr = self.tr;
        let p = m.partition_point(|&x| (tr[x].end(), tr[x].start, x) < key);
        (p == 0 || self.g.edge(m[p - 1], t).is_some())
            && (p == m.len() || self.g.edge(t, m[p]).is_some())
    }

    /// Whether the union of two disjoint member sets is chain-feasible and conflict-free.
    fn union_ok(&self, a: &[usize], b: &[usize], in_b: impl Fn(usize) -> bool) -> bool {
        for &x in a {
            if self.g.conflicts[x].iter().any(|&u| in_b(u)) {
                return false;
            }
        }
        let mut u: Vec<usize> = a.iter().chain(b).copied().collect();
        u.sort_by_key(|&x| self.key(x));
        self.chain(&u)
    }

    fn total(&self) -> f64 {
        let mut s = 0.0;
        for (k, &(i, j)) in self.g.edges.iter().enumerate() {
            if self.of[i] == self.of[j] {
                s += self.costs[k];
            }
        }
        s + self.bias * self.members.iter().filter(|m| !m.is_empty()).count() as f64
    }

    /// Evaluates the five moves for tracklet `t`; returns the best with its cost change.
    fn best_move(&mut self, t: usize, moves: Moves) -> Option<(f64, Move)> {
        let c1 = self.of[t];
        let n1 = self.members[c1].len();
        let s_t_c1 = self.sum(t, c1);
        let mut best: Option<(f64, Move)> = None;
        let consider = |d: f64, m: Move, best: &mut Option<(f64, Move)>| {
            if d < -EPS && best.is_none_or(|b| d < b.0 - EPS) {
                *best = Some((d, m));
            }
        };
        let removable = n1 == 1 || self.removable(t);

        // Assign: candidates are clusters holding a neighbour of t, best delta first.
        if removable {
            let mut cands: Vec<(f64, usize)> = self.sums[t]
                .iter()
                .filter(|e| e.0 != c1)
                .map(|e| (e.1 - s_t_c1 - if n1 == 1 { self.bias } else { 0.0 }, e.0))
                .collect();
            cands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            for (d, c) in cands {
                if d >= -EPS {
                    break;
                }
                if self.insertable(t, c) {
                    consider(d, Move::Assign(c), &mut best);
                    break;
                }
            }
        }
        if moves == Moves::Assign {
            return best;
        }
        // Split.
        if n1 >= 2 && removable {
            consider(self.bias - s_t_c1, Move::Split, &mut best);
        }
        // Merge: cross sums to every cluster touching C1, in one sweep over C1's members.
        let c1_members = self.members[c1].clone();
        let mut cross: Vec<(usize, f64)> = Vec::new();
        for &x in &c1_members {
            for &(c, s, _) in &self.sums[x] {
                if c == c1 {
                    continue;
                }
                match cross.iter_mut().find(|e| e.0 == c) {
                    Some(e) => e.1 += s,
                    None => cross.push((c, s)),
                }
            }
        }
        cross.sort_by_key(|e| e.0);
        if n1 > 1 {
            let mut cands: Vec<(f64, usize)> = cross
                .iter()
                .filter(|e| self.members[e.0].len() > 1)
                .map(|e| (e.1 - self.bias, e.0))
                .collect();
            cands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            for (d, c) in cands {
                if d >= -EPS || best.is_some_and(|b| d >= b.0 - EPS) {
                    break;
                }
                let of = &self.of;
                if self.union_ok(&c1_members, &self.members[c], |u| of[u] == c) {
                    consider(d, Move::Merge(c), &mut best);
                    break;
                }
            }
        }
        let te = self.tr[t].end();
        let split_at = c1_members.partition_point(|&x| self.tr[x].end() <= te);
        // Break: cut C1 after t's end.
        if n1 >= 3 && split_at >= 2 && split_at < n1 {
            let d = self.bias - self.cross_sets(&c1_members[..split_at], &c1_members[split_at..]);
            consider(d, Move::Break, &mut best);
        }
        // Switch: exchange tails with clusters touching C1.
        if split_at < n1 {
            for &(c, _) in &cross {
                let (s3, s4) = self.switch_parts(c, te);
                let (s1, s2) = (&c1_members[..split_at], &c1_members[split_at..]);
                let d = self.cross_sets(s1, &s4) + self.cross_sets(s2, &s3)
                    - self.cross_sets(s1, s2)
                    - self.cross_sets(&s3, &s4);
                if d >= -EPS || best.is_some_and(|b| d >= b.0 - EPS) {
                    continue;
                }
                if self.sets_ok(s1, &s4) && self.sets_ok(s2, &s3) {
                    consider(d, Move::Switch(c), &mut best);
                }
            }
        }
        best
    }

    /// Splits cluster `c` at frame `te` for a switch: (members ending by `te` or mostly before it, the rest).
    fn switch_parts(&self, c: usize, te: u32) -> (Vec<usize>, Vec<usize>) {
        let mut s3 = Vec::new();
        let mut s4 = Vec::new();
        for &y in &self.members[c] {
            let (s, e) = (self.tr[y].start, self.tr[y].end());
            let before = e <= te || (s <= te && (te - s + 1) > (e - te));
            if before {
                s3.push(y);
            } else {
                s4.push(y);
            }
        }
        (s3, s4)
    }

    /// Sum of edge costs between two disjoint sets.
    fn cross_sets(&mut self, a: &[usize], b: &[usize]) -> f64 {
        if a.is_empty() || b.is_empty() {
            return 0.0;
        }
        for &y in b {
            self.tag[y] = 1;
        }
        let mut s = 0.0;
        for &x in a {
            for &(y, e) in &self.g.adj[x] {
                if self.tag[y] == 1 {
                    s += self.costs[e];
                }
            }
        }
        for &y in b {
            self.tag[y] = 0;
        }
        s
    }

    /// Whether `a ∪ b` is chain-feasible and conflict-free.
    fn sets_ok(&mut self, a: &[usize], b: &[usize]) -> bool {
        if b.is_empty() {
            return self.chain(a);
        }
        if a.is_empty() {
            return self.chain(b);
        }
        for &y in b {
            self.tag[y] = 2;
        }
        let tag = std::mem::take(&mut self.tag);
        let ok = self.union_ok(a, b, |u| tag[u] == 2);
        self.tag = tag;
        for &y in b {
            self.tag[y] = 0;
        }
        ok
    }

    fn apply(&mut self, t: usize, m: Move, stats: &mut ClusterStats) {
        let c1 = self.of[t];
        match m {
            Move::Split => {
                let c = self.new_cluster();
                self.relocate(t, c);
                stats.splits += 1;
            }
            Move::Assign(c) => {
                self.relocate(t, c);
                stats.assigns += 1;
            }
            Move::Merge(c) => {
                let (keep, gone) = if self.members[c].len() > self.members[c1].len() {
                    (c, c1)
                } else {
                    (c1, c)
                };
                for x in self.members[gone].clone() {
                    self.relocate(x, keep);
                }
                stats.merges += 1;
            }
            Move::Switch(c) => {
                let te = self.tr[t].end();
                let (_, s4) = self.switch_parts(c, te);
                let s2: Vec<usize> = self.members[c1]
                    .iter()
                    .copied()
                    .filter(|&x| self.tr[x].end() > te)
                    .collect();
                for x in s4 {
                    self.relocate(x, c1);
                }
                for x in s2 {
                    self.relocate(x, c);
                }
                stats.switches += 1;
            }
            Move::Break => {
                let te = self.tr[t].end();
                let after: Vec<usize> = self.members[c1]
                    .iter()
                    .copied()
                    .filter(|&x| self.tr[x].end() > te)
                    .collect();
                let c = self.new_cluster();
                for x in after {
                    self.relocate(x, c);
                }
                stats.breaks += 1;
            }
        }
    }
}

/// Largest competing group (candidate predecessors x successors) solved as one dense assignment
/// problem; a larger group (a dense crowd over a long time) is linked greedily, cheapest first.
pub const MAX_GROUP_CELLS: usize = 1 << 22;

/// Joins tracklets into trajectories as `cfg.linking` says; returns them like [`cluster`]. Every
/// mode is [`cluster_from`] from a starting partition (singletons or the links' chains), with the
/// search's passes only for `search` and `links-search`.
pub fn join(
    tr: &[Tracklet],
    g: &Graph,
    costs: &[f64],
    cfg: &TrackerConfig,
) -> (Vec<Vec<usize>>, ClusterStats) {
    let init = match cfg.linking {
        Linking::Search | Linking::None => (0..tr.len()).map(|t| vec![t]).collect(),
        Linking::Links | Linking::LinksSearch => link_chains(tr, g, costs, MAX_GROUP_CELLS),
    };
    let search = matches!(cfg.linking, Linking::Search | Linking::LinksSearch);
    let cfg = TrackerConfig {
        passes: if search { cfg.passes } else { 0 },
        ..cfg.clone()
    };
    cluster_from(tr, g, costs, &cfg, init)
}

/// The least-cost one-to-one links: among the edges of negative cost (the earlier-ending tracklet
/// also starting earlier), each tracklet gets at most one successor and one predecessor so that the
/// summed cost is least. Tracklets compete only within connected groups of candidate links, and
/// each group is one assignment problem (greedy, cheapest first, beyond `max_cells` candidate
/// cells). Returns the chains, cut where a member conflicts with an earlier one, every tracklet in
/// exactly one.
pub fn link_chains(tr: &[Tracklet], g: &Graph, costs: &[f64], max_cells: usize) -> Vec<Vec<usize>> {
    let n = tr.len();
    let cand: Vec<(usize, usize, f64)> = g
        .edges
        .iter()
        .zip(costs)
        .filter(|&(_, &c)| c < 0.0)
        .map(|(&e, &c)| {
            let (a, b) = crate::graph::window_order(tr, e);
            (a, b, c)
        })
        .filter(|&(a, b, _)| tr[b].start > tr[a].start)
        .collect();
    let ends: Vec<(usize, usize)> = cand.iter().map(|&(a, b, _)| (a, b)).collect();
    let (mut succ, mut pred) = (vec![usize::MAX; n], vec![usize::MAX; n]);
    for group in components(n, n, &ends) {
        let links = &group.edges;
        let (nr, nc) = (group.left.len(), group.right.len());
        let mut solved = false;
        if nr * nc <= max_cells {
            // Cells without a candidate cost 0, the same as leaving both ends unlinked.
            let mut m = vec![0.0f64; nr * nc];
            for (&k, &(r, c)) in links.iter().zip(&group.local) {
                m[r * nc + c] = cand[k].2;
            }
            if let Ok((ri, ci)) = lsap::solve(nr, nc, &m, false) {
                for (r, c) in ri.into_iter().zip(ci) {
                    if m[r * nc + c] < 0.0 {
                        succ[group.left[r]] = group.right[c];
                        pred[group.right[c]] = group.left[r];
                    }
                }
                solved = true;
            }
        }
        if !solved {
            let mut order = links.clone();
            order.sort_by(|&x, &y| cand[x].2.total_cmp(&cand[y].2).then(x.cmp(&y)));
            for k in order {
                let (a, b, _) = cand[k];
                if succ[a] == usize::MAX && pred[b] == usize::MAX {
                    succ[a] = b;
                    pred[b] = a;
                }
            }
        }
    }
    let mut out = Vec::new();
    for head in (0..n).filter(|&t| pred[t] == usize::MAX) {
        let mut piece: Vec<usize> = Vec::new();
        let mut t = head;
        while t != usize::MAX {
            if piece.iter().any(|&u| g.conflict(u, t)) {
                out.push(std::mem::take(&mut piece));
            }
            piece.push(t);
            t = succ[t];
        }
        out.push(piece);
    }
    out
}

/// Clusters tracklets given the graph and one cost per edge (`costs[k]` for `g.edges[k]`).
/// Returns the clusters (each sorted by end frame) and statistics.
pub fn cluster(
    tr: &[Tracklet],
    g: &Graph,
    costs: &[f64],
    cfg: &TrackerConfig,
) -> (Vec<Vec<usize>>, ClusterStats) {
    let singletons: Vec<Vec<usize>> = (0..tr.len()).map(|i| vec![i]).collect();
    cluster_from(tr, g, costs, cfg, singletons)
}

/// Like [`cluster`], but starting from the given partition (which must cover every tracklet once and
/// consist of feasible chains) instead of singletons.
pub fn cluster_from(
    tr: &[Tracklet],
    g: &Graph,
    costs: &[f64],
    cfg: &TrackerConfig,
    init: Vec<Vec<usize>>,
) -> (Vec<Vec<usize>>, ClusterStats) {
    let n = tr.len();
    let mut of = vec![0usize; n];
    let mut members = init;
    for (c, m) in members.iter_mut().enumerate() {
        m.sort_by_key(|&t| (tr[t].end(), tr[t].start, t));
        for &t in m.iter() {
            of[t] = c;
        }
    }
    let mut st = State {
        tr,
        g,
        costs,
        bias: cfg.cost_bias,
        free: (0..members.len())
            .filter(|&c| members[c].is_empty())
            .collect(),
        members,
        of,
        sums: vec![Vec::new(); n],
        tag: vec![0; n],
    };
    for (k, &(i, j)) in g.edges.iter().enumerate() {
        let (ci, cj) = (st.of[i], st.of[j]);
        st.add_sum(i, cj, costs[k], 1);
        st.add_sum(j, ci, costs[k], 1);
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&t| (tr[t].end(), tr[t].start, t));
    let mut stats = ClusterStats::default();
    for _ in 0..cfg.passes {
        stats.passes += 1;
        let mut changed = false;
        for &t in &order {
            if let Some((_, m)) = st.best_move(t, cfg.moves) {
                st.apply(t, m, &mut stats);
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    stats.cost = st.total();
    let mut out: Vec<Vec<usize>> = st.members.into_iter().filter(|m| !m.is_empty()).collect();
    out.sort_by_key(|m| (tr[m[0]].start, m[0]));
    (out, stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Graph;
    use tnt_mot::BBox;

    fn tr(start: u32, end: u32) -> Tracklet {
        let n = (end - start + 1) as usize;
        Tracklet {
            start,
            boxes: vec![BBox::new(0., 0., 10., 10.); n],
            scores: vec![1.0; n],
            sources: vec![0; n],
        }
    }

    /// A graph from explicit edges (with costs) and conflicts.
    fn graph(
        n: usize,
        edges: &[(usize, usize, f64)],
        conflicts: &[(usize, usize)],
    ) -> (Graph, Vec<f64>) {
        let mut e: Vec<(usize, usize, f64)> = edges
            .iter()
            .map(|&(i, j, c)| (i.min(j), i.max(j), c))
            .collect();
        e.sort_by_key(|a| (a.0, a.1));
        let mut g = Graph {
            edges: e.iter().map(|x| (x.0, x.1)).collect(),
            adj: vec![Vec::new(); n],
            conflicts: vec![Vec::new(); n],
        };
        for (k, &(i, j, _)) in e.iter().enumerate() {
            g.adj[i].push((j, k));
            g.adj[j].push((i, k));
        }
        for a in &mut g.adj {
            a.sort_unstable();
        }
        for &(i, j) in conflicts {
            g.conflicts[i].push(j);
            g.conflicts[j].push(i);
        }
        for c in &mut g.conflicts {
            c.sort_unstable();
        }
        (g, e.iter().map(|x| x.2).collect())
    }

    fn sorted(mut c: Vec<Vec<usize>>) -> Vec<Vec<usize>> {
        for m in &mut c {
            m.sort_unstable();
        }
        c.sort();
        c
    }

    #[test]
    fn links_are_the_least_cost_assignment() {
        // 0 and 1 end together, 2 and 3 start together. Cheapest first would take 0-2 (-3) and
        // leave 1 and 3 alone (-3); the assignment pairs 0-3 and 1-2 (-4.5).
        let t = vec![tr(1, 10), tr(1, 10), tr(15, 25), tr(15, 25)];
        let (g, c) = graph(
            4,
            &[(0, 2, -3.0), (0, 3, -2.0), (1, 2, -2.5), (1, 3, 1.0)],
            &[(0, 1), (2, 3)],
        );
        let links = link_chains(&t, &g, &c, MAX_GROUP_CELLS);
        assert_eq!(sorted(links), vec![vec![0, 3], vec![1, 2]]);
        let greedy = link_chains(&t, &g, &c, 0);
        assert_eq!(sorted(greedy), vec![vec![0, 2], vec![1], vec![3]]);
        let (cl, st) = join(&t, &g, &c, &TrackerConfig::default());
        assert_eq!(sorted(cl), vec![vec![0, 3], vec![1, 2]]);
        assert_eq!(st.cost, -4.5);
        assert_eq!(st.passes, 0);
    }

    #[test]
    fn links_skip_positive_costs_and_cut_conflicting_chains() {
        // 0 -> 1 -> 2 are good links, but 0 and 2 conflict: the chain is cut before 2; the costly
        // 2 -> 3 link is never taken.
        let t = vec![tr(1, 10), tr(8, 12), tr(11, 20), tr(25, 30)];
        let (g, c) = graph(4, &[(0, 1, -2.0), (1, 2, -2.0), (2, 3, 0.5)], &[(0, 2)]);
        let links = link_chains(&t, &g, &c, MAX_GROUP_CELLS);
        assert_eq!(sorted(links), vec![vec![0, 1], vec![2], vec![3]]);
        let none = TrackerConfig {
            linking: Linking::None,
            ..TrackerConfig::default()
        };
        let (cl, _) = join(&t, &g, &c, &none);
        assert_eq!(cl.len(), 4);
    }

    #[test]
    fn assign_joins_singletons() {
        let t = vec![tr(1, 10), tr(15, 25), tr(30, 40)];
        let (g, c) = graph(3, &[(0, 1, -2.0), (1, 2, -1.0)], &[]);
        let (cl, st) = cluster(&t, &g, &c, &TrackerConfig::default());
        assert_eq!(sorted(cl), vec![vec![0, 1, 2]]);
        assert!(st.assigns + st.merges >= 2);
        assert_eq!(st.cost, -3.0);
    }

    #[test]
    fn split_leaves_a_bad_cluster() {
        let t = vec![tr(1, 10), tr(15, 25)];
        let (g, c) = graph(2, &[(0, 1, 3.0)], &[]);
        let (cl, st) = cluster_from(&t, &g, &c, &TrackerConfig::default(), vec![vec![0, 1]]);
        assert_eq!(sorted(cl), vec![vec![0], vec![1]]);
        assert_eq!(st.splits, 1);
    }

    #[test]
    fn merge_joins_two_chains() {
        let t = vec![tr(1, 10), tr(12, 20), tr(22, 30), tr(32, 40)];
        let (g, c) = graph(4, &[(0, 1, -2.0), (1, 2, -3.0), (2, 3, -2.0)], &[]);
        let (cl, st) = cluster_from(
            &t,
            &g,
            &c,
            &TrackerConfig::default(),
            vec![vec![0, 1], vec![2, 3]],
        );
        assert_eq!(sorted(cl), vec![vec![0, 1, 2, 3]]);
        assert_eq!(st.merges, 1);
        assert_eq!(st.cost, -7.0);
    }

    #[test]
    fn switch_untangles_a_crossing() {
        // Objects 1 (A then B) and 2 (C then D) cross; the start pairs A with D and C with B.
        let t = vec![tr(1, 10), tr(15, 25), tr(1, 10), tr(15, 25)];
        let (g, c) = graph(
            4,
            &[(0, 1, -4.0), (2, 3, -4.0), (0, 3, 2.0), (2, 1, 2.0)],
            &[(0, 2), (1, 3)],
        );
        let (cl, st) = cluster_from(
            &t,
            &g,
            &c,
            &TrackerConfig::default(),
            vec![vec![0, 3], vec![2, 1]],
        );
        assert_eq!(sorted(cl), vec![vec![0, 1], vec![2, 3]]);
        assert_eq!(st.switches, 1);
        assert_eq!(st.cost, -8.0);
    }

    #[test]
    fn break_cuts_a_chain() {
        let t = vec![tr(1, 10), tr(12, 20), tr(22, 30)];
        let (g, c) = graph(3, &[(0, 1, -3.0), (1, 2, 5.0)], &[]);
        let (cl, st) = cluster_from(&t, &g, &c, &TrackerConfig::default(), vec![vec![0, 1, 2]]);
        assert_eq!(sorted(cl), vec![vec![0, 1], vec![2]]);
        assert_eq!(st.breaks, 1);
    }

    #[test]
    fn conflicts_and_chains_are_respected() {
        // 0 and 1 overlap (conflict) but both like 2; only one can join it.
        let t = vec![tr(1, 10), tr(1, 10), tr(15, 25)];
        let (g, c) = graph(3, &[(0, 2, -1.0), (1, 2, -2.0)], &[(0, 1)]);
        let (cl, _) = cluster(&t, &g, &c, &TrackerConfig::default());
        assert_eq!(sorted(cl), vec![vec![0], vec![1, 2]]);
        // Non-neighbours never form a chain even with good costs elsewhere.
        let t = vec![tr(1, 10), tr(15, 25), tr(100, 110)];
        let (g, c) = graph(3, &[(0, 1, -1.0)], &[]);
        let (cl, _) = cluster(&t, &g, &c, &TrackerConfig::default());
        assert_eq!(sorted(cl), vec![vec![0, 1], vec![2]]);
    }

    #[test]
    fn assign_only_cannot_untangle() {
        let t = vec![tr(1, 10), tr(15, 25), tr(1, 10), tr(15, 25)];
        let (g, c) = graph(
            4,
            &[(0, 1, -4.0), (2, 3, -4.0), (0, 3, 2.0), (2, 1, 2.0)],
            &[(0, 2), (1, 3)],
        );
        let cfg = TrackerConfig {
            moves: Moves::Assign,
            ..Default::default()
        };
        let (_, st) = cluster_from(&t, &g, &c, &cfg, vec![vec![0, 3], vec![2, 1]]);
        assert_eq!(st.switches, 0);
        assert!(st.cost > -8.0);
    }
}
