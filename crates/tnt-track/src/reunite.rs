//! Reuniting trajectories of people who stood still while hidden. After the linking, a trajectory
//! that ends and another that starts longer than `max_gap` frames later (up to `reunite_gap`) at
//! nearly the same place, with nearly the same height, both standing (slower than
//! `reunite_speed` box heights per frame at those ends) and both clear of the image's sides, become
//! one. Nearest pairs are joined first, each end and each start once. The graph's window cannot
//! see these gaps, and a person waiting behind others for seconds is common in crowds (MOT17-04).

use tnt_mot::BBox;

use crate::config::TrackerConfig;
use crate::graph::centre;
use crate::tracklet::Tracklet;

/// Largest |ln| ratio of the two heights.
pub const HEIGHT_TOLERANCE: f64 = 0.2;

/// Frames at each end over which the speed is measured (here and in
/// [`crate::trajectory::hold_still`]).
pub(crate) const SPEED_FRAMES: usize = 10;

/// One trajectory's two ends, and whether each is standing clear of the sides.
struct Ends {
    start: u32,
    first: BBox,
    first_standing: bool,
    end: u32,
    last: BBox,
    last_standing: bool,
}

/// Centre speed over the first (`head`) or last [`SPEED_FRAMES`] boxes, in box heights per frame.
fn speed(t: &Tracklet, head: bool) -> f64 {
    let n = t.len().min(SPEED_FRAMES);
    if n < 2 {
        return 0.0;
    }
    let (a, b) = if head {
        (t.boxes[0], t.boxes[n - 1])
    } else {
        (t.boxes[t.len() - n], t.boxes[t.len() - 1])
    };
    centre_speed(&a, &b, (n - 1) as f64, b.h)
}

/// How far the centre moved from `a` to `b` per frame over `frames` frames, in units of `height`.
pub(crate) fn centre_speed(a: &BBox, b: &BBox, frames: f64, height: f64) -> f64 {
    let (p, q) = (centre(a), centre(b));
    (q.0 - p.0).hypot(q.1 - p.1) / frames / height.max(1e-9)
}

/// Whether `b` keeps `margin` box widths from the left and right sides and lies inside the top and
/// bottom of an image of size `image`.
fn clear_of_sides(b: &BBox, image: (f64, f64), margin: f64) -> bool {
    b.x > margin * b.w && b.x2() < image.0 - margin * b.w && b.y > 0.0 && b.y2() < image.1
}

/// Joins the `clusters` of `tr` (see the module docs) for a static camera; `image` is the frame
/// size. Returns the clusters, each joined pair merged in time order. Does nothing when
/// `cfg.reunite_gap <= cfg.max_gap`.
pub fn reunite(
    tr: &[Tracklet],
    clusters: Vec<Vec<usize>>,
    image: (f64, f64),
    cfg: &TrackerConfig,
) -> Vec<Vec<usize>> {
    let (lo, hi) = (cfg.max_gap, cfg.reunite_gap);
    if hi <= lo || clusters.len() < 2 {
        return clusters;
    }
    let standing = |t: &Tracklet, head: bool, b: &BBox| {
        speed(t, head) < cfg.reunite_speed && clear_of_sides(b, image, cfg.reunite_border)
    };
    let ends: Vec<Ends> = clusters
        .iter()
        .map(|c| {
            let f = c.iter().copied().min_by_key(|&m| tr[m].start);
            let l = c.iter().copied().max_by_key(|&m| tr[m].end());
            let (f, l) = (&tr[f.expect("non-empty")], &tr[l.expect("non-empty")]);
            let (first, last) = (f.boxes[0], l.boxes[l.len() - 1]);
            Ends {
                start: f.start,
                first,
                first_standing: standing(f, true, &first),
                end: l.end(),
                last,
                last_standing: standing(l, false, &last),
            }
        })
        .collect();
    // Starts sorted by frame, so each end looks only at the starts inside its window.
    let mut by_start: Vec<usize> = (0..ends.len()).collect();
    by_start.sort_by_key(|&k| (ends[k].start, k));
    let starts: Vec<u32> = by_start.iter().map(|&k| ends[k].start).collect();
    let mut cand = Vec::new();
    for (i, x) in ends.iter().enumerate() {
        if !x.last_standing {
            continue;
        }
        let from = starts.partition_point(|&s| s < x.end + lo);
        let to = starts.partition_point(|&s| s <= x.end + hi);
        for &j in &by_start[from..to] {
            let y = &ends[j];
            if !y.first_standing {
                continue;
            }
            let (p, q) = (centre(&x.last), centre(&y.first));
            let d = (p.0 - q.0).hypot(p.1 - q.1) / x.last.h;
            if d < cfg.reunite_dist && (y.first.h / x.last.h).ln().abs() < HEIGHT_TOLERANCE {
                cand.push((d, i, j));
            }
        }
    }
    cand.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    let n = clusters.len();
    let mut next = vec![None; n];
    let mut has_prev = vec![false; n];
    for &(_, i, j) in &cand {
        // A start lies after its end, so following `next` never returns: no cycles.
        if next[i].is_none() && !has_prev[j] {
            next[i] = Some(j);
            has_prev[j] = true;
        }
    }
    let mut clusters: Vec<Option<Vec<usize>>> = clusters.into_iter().map(Some).collect();
    let mut out = Vec::with_capacity(n);
    for s in (0..n).filter(|&s| !has_prev[s]) {
        let mut merged = Vec::new();
        let mut k = Some(s);
        while let Some(c) = k {
            merged.extend(clusters[c].take().expect("each cluster once"));
            k = next[c];
        }
        out.push(merged);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tracklet from `start` of `n` boxes moving `v` px per frame in x.
    fn t(start: u32, n: usize, x: f64, v: f64) -> Tracklet {
        crate::tracklet::moving(start, n, x, v, (200.0, 40.0, 100.0))
    }

    const IMAGE: (f64, f64) = (1920.0, 1080.0);

    fn run(tr: &[Tracklet]) -> Vec<Vec<usize>> {
        let cfg = TrackerConfig::default();
        let mut c = reunite(tr, (0..tr.len()).map(|k| vec![k]).collect(), IMAGE, &cfg);
        c.iter_mut().for_each(|m| m.sort_unstable());
        c.sort();
        c
    }

    #[test]
    fn a_person_standing_while_hidden_is_one_trajectory_again() {
        // Hidden for 200 frames, back 10 px away: joined.
        let tr = vec![t(1, 30, 500.0, 0.0), t(231, 30, 510.0, 0.0)];
        assert_eq!(run(&tr), vec![vec![0, 1]]);
    }

    #[test]
    fn walkers_far_ends_short_or_long_gaps_and_the_sides_are_left_alone() {
        let cfg = TrackerConfig::default();
        // Walking 4 px per frame (0.04 heights per frame) into hiding.
        let walk = vec![t(1, 30, 500.0, 4.0), t(231, 30, 616.0, 0.0)];
        assert_eq!(run(&walk), vec![vec![0], vec![1]]);
        // Back a box height away.
        let far = vec![t(1, 30, 500.0, 0.0), t(231, 30, 600.0, 0.0)];
        assert_eq!(run(&far), vec![vec![0], vec![1]]);
        // A gap the linking's window covers, and one beyond `reunite_gap`.
        let short = vec![
            t(1, 30, 500.0, 0.0),
            t(30 + cfg.max_gap - 1, 30, 500.0, 0.0),
        ];
        assert_eq!(run(&short), vec![vec![0], vec![1]]);
        let long = vec![
            t(1, 30, 500.0, 0.0),
            t(31 + cfg.reunite_gap, 30, 500.0, 0.0),
        ];
        assert_eq!(run(&long), vec![vec![0], vec![1]]);
        // At the image's left side: someone left, someone else came in.
        let side = vec![t(1, 30, 5.0, 0.0), t(231, 30, 5.0, 0.0)];
        assert_eq!(run(&side), vec![vec![0], vec![1]]);
        // Disabled.
        let off = TrackerConfig {
            reunite_gap: 0,
            ..cfg
        };
        let tr = vec![t(1, 30, 500.0, 0.0), t(231, 30, 510.0, 0.0)];
        let c = reunite(&tr, vec![vec![0], vec![1]], IMAGE, &off);
        assert_eq!(c, vec![vec![0], vec![1]]);
    }

    #[test]
    fn nearest_pairs_first_each_end_once_and_chains_follow_time() {
        // Two ends and two starts: the nearest start takes the end first; chains of three join.
        let tr = vec![
            t(1, 30, 500.0, 0.0),
            t(1, 30, 530.0, 0.0),
            t(231, 30, 528.0, 0.0),
            t(231, 30, 503.0, 0.0),
            t(461, 30, 504.0, 0.0),
        ];
        assert_eq!(run(&tr), vec![vec![0, 3, 4], vec![1, 2]]);
        let merged = reunite(
            &tr,
            (0..tr.len()).map(|k| vec![k]).collect(),
            IMAGE,
            &TrackerConfig::default(),
        );
        assert!(
            merged.contains(&vec![0, 3, 4]),
            "members in time order: {merged:?}"
        );
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Random still and walking tracklets: the output is a partition of the input clusters,
        /// each in time order without overlap, and every join meets the stage's conditions.
        #[test]
        fn output_partitions_the_input_and_every_join_meets_the_conditions(
            spec in proptest::collection::vec(
                (1u32..1500, 2usize..40, 0usize..6, 0.0f64..30.0, 0usize..3),
                1..40,
            )
        ) {
            // Six places (one at the image's left side), so that ends and starts often meet.
            let cfg = TrackerConfig::default();
            let tr: Vec<Tracklet> = spec
                .iter()
                .map(|&(s, n, at, dx, v)| t(s, n, 5.0 + 350.0 * at as f64 + dx, [0.0, 0.5, 4.0][v]))
                .collect();
            let input: Vec<Vec<usize>> = (0..tr.len()).map(|k| vec![k]).collect();
            let out = reunite(&tr, input, IMAGE, &cfg);
            let mut all: Vec<usize> = out.iter().flatten().copied().collect();
            all.sort_unstable();
            proptest::prop_assert_eq!(all, (0..tr.len()).collect::<Vec<_>>());
            for c in &out {
                for w in c.windows(2) {
                    let (a, b) = (&tr[w[0]], &tr[w[1]]);
                    let gap = b.start - a.end();
                    proptest::prop_assert!(gap >= cfg.max_gap && gap <= cfg.reunite_gap, "gap {gap}");
                    proptest::prop_assert!(speed(a, false) < cfg.reunite_speed);
                    proptest::prop_assert!(speed(b, true) < cfg.reunite_speed);
                    let (p, q) = (a.boxes[a.len() - 1], b.boxes[0]);
                    let d = ((p.x + p.w / 2.0) - (q.x + q.w / 2.0)).abs() / p.h;
                    proptest::prop_assert!(d < cfg.reunite_dist);
                    proptest::prop_assert!(clear_of_sides(&p, IMAGE, cfg.reunite_border));
                    proptest::prop_assert!(clear_of_sides(&q, IMAGE, cfg.reunite_border));
                }
            }
        }
    }
}
