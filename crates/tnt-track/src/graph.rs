//! The tracklet graph (reference section 7): neighbour pairs (edges, which get a cost) and conflict pairs
//! (never in one trajectory), found by a sweep over tracklets sorted by start frame, not an O(N^2) loop.

use crate::config::TrackerConfig;
use crate::motion::line_fit_at;
use crate::tracklet::Tracklet;

/// How two tracklets relate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Relation {
    /// May be one object: an edge of the graph.
    Neighbour,
    /// Cannot be one object.
    Conflict,
    /// Neither (too far apart in time or space).
    None,
}

/// The graph: per tracklet, sorted neighbour ids and sorted conflict ids.
#[derive(Debug, Clone, Default)]
pub struct Graph {
    /// Neighbour pairs `(i, j)` with `i < j`, the edges to score.
    pub edges: Vec<(usize, usize)>,
    /// Per tracklet, `(neighbour, edge index)` sorted by neighbour.
    pub adj: Vec<Vec<(usize, usize)>>,
    /// Per tracklet, conflicting tracklets, sorted.
    pub conflicts: Vec<Vec<usize>>,
}

impl Graph {
    /// Edge index of `(i, j)`, if they are neighbours.
    pub fn edge(&self, i: usize, j: usize) -> Option<usize> {
        let a = &self.adj[i];
        a.binary_search_by_key(&j, |e| e.0).ok().map(|k| a[k].1)
    }
    /// Whether `i` and `j` conflict.
    pub fn conflict(&self, i: usize, j: usize) -> bool {
        self.conflicts[i].binary_search(&j).is_ok()
    }
}

/// The centre `(x, y)` of `b`.
pub(crate) fn centre(b: &tnt_mot::BBox) -> (f64, f64) {
    (b.x + b.w / 2.0, b.y + b.h / 2.0)
}

/// Classifies the pair `(a, b)` with the original rules.
pub fn relate(a: &Tracklet, b: &Tracklet, cfg: &TrackerConfig) -> Relation {
    let (s1, e1, s2, e2) = (
        a.start as i64,
        a.end() as i64,
        b.start as i64,
        b.end() as i64,
    );
    let overlap = e1.min(e2) - s1.max(s2) + 1;
    if overlap > 0 {
        let (l1, l2) = ((e1 - s1 + 1) as f64, (e2 - s2 + 1) as f64);
        let tiou = overlap as f64 / (l1 + l2 - overlap as f64);
        let contains = (s1 <= s2 && e2 <= e1) || (s2 <= s1 && e1 <= e2);
        if tiou > cfg.overlap_tiou || contains || overlap > cfg.max_overlap as i64 {
            return Relation::Conflict;
        }
        // Small overlap: boxes must nearly coincide in some overlapping frame, per axis.
        let from = s1.max(s2) as u32;
        let to = e1.min(e2) as u32;
        let mut m = f64::INFINITY;
        let (mut dx, mut dy) = (f64::INFINITY, f64::INFINITY);
        for f in from..=to {
            let (ba, bb) = (a.at(f).expect("overlap"), b.at(f).expect("overlap"));
            m = m.min(ba.w).min(ba.h).min(bb.w).min(bb.h);
            let (ca, cb) = (centre(ba), centre(bb));
            dx = dx.min((ca.0 - cb.0).abs());
            dy = dy.min((ca.1 - cb.1).abs());
        }
        return if dx / m < cfg.search_radius && dy / m < cfg.search_radius {
            Relation::Neighbour
        } else {
            Relation::None
        };
    }
    let (first, second) = if e1 < s2 { (a, b) } else { (b, a) };
    let gap = second.start as i64 - first.end() as i64;
    if gap >= cfg.max_gap as i64 {
        return Relation::None;
    }
    let (ex, ey, m) = gap_error(first, second, cfg.gate_fit_frames);
    if ex / m < cfg.search_radius && ey / m < cfg.search_radius {
        Relation::Neighbour
    } else {
        Relation::None
    }
}

/// Per-axis centre extrapolation error across the gap from `first` to `second` (the smaller of the
/// forward and backward extrapolations) and the normaliser m (smallest side at the two boundaries).
pub fn gap_error(first: &Tracklet, second: &Tracklet, fit: usize) -> (f64, f64, f64) {
    let k1 = first.len().min(fit);
    let k2 = second.len().min(fit);
    let tail = &first.boxes[first.len() - k1..];
    let head = &second.boxes[..k2];
    let gap = (second.start - first.end()) as f64;
    let mut xs = [0.0f64; 64];
    let mut ys = [0.0f64; 64];
    let mut fwd = (0.0, 0.0);
    let mut bwd = (0.0, 0.0);
    {
        for (i, b) in tail.iter().enumerate().take(64) {
            let c = centre(b);
            xs[i] = c.0;
            ys[i] = c.1;
        }
        let n = k1.min(64);
        let at = (n - 1) as f64 + gap;
        fwd.0 = line_fit_at(&xs[..n], at);
        fwd.1 = line_fit_at(&ys[..n], at);
    }
    {
        for (i, b) in head.iter().enumerate().take(64) {
            let c = centre(b);
            xs[i] = c.0;
            ys[i] = c.1;
        }
        let n = k2.min(64);
        bwd.0 = line_fit_at(&xs[..n], -gap);
        bwd.1 = line_fit_at(&ys[..n], -gap);
    }
    let (b1, b2) = (first.boxes[first.len() - 1], second.boxes[0]);
    let (c1, c2) = (centre(&b1), centre(&b2));
    let ex = (fwd.0 - c2.0).abs().min((bwd.0 - c1.0).abs());
    let ey = (fwd.1 - c2.1).abs().min((bwd.1 - c1.1).abs());
    let m = b1.w.min(b1.h).min(b2.w).min(b2.h).max(1e-9);
    (ex, ey, m)
}

/// An edge's two tracklets in window order: the one ending first (the lower index on a tie). This is
/// the order every edge scorer and every training window uses.
pub fn window_order(tracklets: &[Tracklet], (i, j): (usize, usize)) -> (usize, usize) {
    if (tracklets[i].end(), i) <= (tracklets[j].end(), j) {
        (i, j)
    } else {
        (j, i)
    }
}

/// Centre error at the boundary of `first` and `second` (`first` ends no later): across a gap, the
/// extrapolation error of [`gap_error`]; when they overlap, the distance between their boxes in the
/// first shared frame. Returns `(ex, ey, m, gap)`, m the smallest box side, gap 0 when overlapping.
pub fn boundary_error(first: &Tracklet, second: &Tracklet, fit: usize) -> (f64, f64, f64, f64) {
    if second.start > first.end() {
        let (ex, ey, m) = gap_error(first, second, fit);
        return (ex, ey, m, (second.start - first.end()) as f64);
    }
    let p = first
        .at(second.start)
        .copied()
        .unwrap_or(first.boxes[first.len() - 1]);
    let q = second.boxes[0];
    let m = p.w.min(p.h).min(q.w).min(q.h).max(1e-9);
    let (cp, cq) = (centre(&p), centre(&q));
    ((cp.0 - cq.0).abs(), (cp.1 - cq.1).abs(), m, 0.0)
}

/// Builds the graph of `tracklets` (sorted by start frame) with a sweep: each tracklet is compared only
/// with those starting before its end plus the maximum gap.
pub fn build(tracklets: &[Tracklet], cfg: &TrackerConfig) -> Graph {
    let n = tracklets.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| (tracklets[i].start, i));
    let mut edges = Vec::new();
    let mut conflicts: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (pos, &i) in order.iter().enumerate() {
        let horizon = tracklets[i].end() as u64 + cfg.max_gap as u64;
        for &j in &order[pos + 1..] {
            if tracklets[j].start as u64 >= horizon {
                break;
            }
            match relate(&tracklets[i], &tracklets[j], cfg) {
                Relation::Neighbour => edges.push((i.min(j), i.max(j))),
                Relation::Conflict => {
                    conflicts[i].push(j);
                    conflicts[j].push(i);
                }
                Relation::None => {}
            }
        }
    }
    edges.sort_unstable();
    let mut adj: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
    for (k, &(i, j)) in edges.iter().enumerate() {
        adj[i].push((j, k));
        adj[j].push((i, k));
    }
    for a in &mut adj {
        a.sort_unstable();
    }
    for c in &mut conflicts {
        c.sort_unstable();
    }
    Graph {
        edges,
        adj,
        conflicts,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tr(start: u32, n: usize, x0: f64, vx: f64) -> Tracklet {
        crate::tracklet::moving(start, n, x0, vx, (0.0, 20.0, 40.0))
    }

    #[test]
    fn relations() {
        let cfg = TrackerConfig {
            max_gap: 45,
            ..Default::default()
        };
        let a = tr(1, 10, 0.0, 2.0);
        // Continues a's motion after a 5-frame gap: neighbour.
        let b = tr(16, 10, 30.0, 2.0);
        assert_eq!(relate(&a, &b, &cfg), Relation::Neighbour);
        // Same timing but far away: none.
        assert_eq!(relate(&a, &tr(16, 10, 500.0, 2.0), &cfg), Relation::None);
        // Gap of 45 frames is too long (strict <).
        assert_eq!(relate(&a, &tr(55, 10, 0.0, 0.0), &cfg), Relation::None);
        // Long overlap: conflict; containment: conflict.
        assert_eq!(relate(&a, &tr(3, 10, 0.0, 2.0), &cfg), Relation::Conflict);
        assert_eq!(relate(&a, &tr(3, 2, 0.0, 2.0), &cfg), Relation::Conflict);
        // One-frame overlap with a coinciding box: neighbour.
        let c = tr(10, 20, 18.0, 2.0);
        assert_eq!(relate(&a, &c, &cfg), Relation::Neighbour);
    }

    #[test]
    fn sweep_equals_all_pairs() {
        let cfg = TrackerConfig::default();
        let mut ts = Vec::new();
        for k in 0..40u32 {
            ts.push(tr(
                1 + (k * 7) % 90,
                3 + (k as usize * 5) % 17,
                (k % 5) as f64 * 15.0,
                1.0,
            ));
        }
        let g = build(&ts, &cfg);
        let mut brute = Vec::new();
        for i in 0..ts.len() {
            for j in i + 1..ts.len() {
                match relate(&ts[i], &ts[j], &cfg) {
                    Relation::Neighbour => brute.push((i, j)),
                    Relation::Conflict => assert!(g.conflict(i, j) && g.conflict(j, i)),
                    Relation::None => assert!(!g.conflict(i, j)),
                }
            }
        }
        assert_eq!(g.edges, brute);
        assert!(!g.edges.is_empty());
    }
}
