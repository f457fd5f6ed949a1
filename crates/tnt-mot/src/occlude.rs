//! Simulated occlusion: copies of a sequence's detections in which each ground-truth person loses
//! their detections over random runs of frames, as if hidden. `tnt tune --occlude` tracks such
//! copies beside the real detections, a second check on settings chosen on few sequences.

use crate::metrics::assign::Assigner;
use crate::records::{Detection, GtRecord};
use crate::rng::Rng;

/// How the runs of hidden frames are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Occlusion {
    /// Mean number of runs per 100 frames of a person's span (first to last detected frame).
    pub rate: f64,
    /// Shortest and longest run, in frames (inclusive).
    pub frames: (u32, u32),
}

impl Default for Occlusion {
    fn default() -> Self {
        Occlusion {
            rate: 1.0,
            frames: (5, 40),
        }
    }
}

/// The detection matched to each gt target (`is_target`) one to one per frame (largest total IoU,
/// pairs of IoU >= 0.5), as a gt identity per detection (`None`: matched to no target).
pub fn owners(dets: &[Detection], gt: &[GtRecord]) -> Vec<Option<i64>> {
    let mut owner = vec![None; dets.len()];
    let mut by_frame: Vec<usize> = (0..dets.len()).collect();
    by_frame.sort_by_key(|&i| dets[i].frame);
    let mut targets: Vec<&GtRecord> = gt.iter().filter(|r| r.is_target()).collect();
    targets.sort_by_key(|r| r.frame);
    let mut assigner = Assigner::default();
    let mut score = Vec::new();
    let (mut d0, mut g0) = (0, 0);
    while d0 < by_frame.len() {
        let frame = dets[by_frame[d0]].frame;
        let d1 = d0 + by_frame[d0..].partition_point(|&i| dets[i].frame == frame);
        while g0 < targets.len() && targets[g0].frame < frame {
            g0 += 1;
        }
        let g1 = g0 + targets[g0..].partition_point(|r| r.frame == frame);
        let (ds, gs) = (&by_frame[d0..d1], &targets[g0..g1]);
        if !gs.is_empty() {
            score.clear();
            score.extend(
                ds.iter()
                    .flat_map(|&i| gs.iter().map(move |g| dets[i].bbox.iou(&g.bbox))),
            );
            let (rows, cols) = assigner.maximize(ds.len(), gs.len(), &score);
            for (r, c) in rows.into_iter().zip(cols) {
                if score[r * gs.len() + c] >= 0.5 {
                    owner[ds[r]] = Some(gs[c].id);
                }
            }
        }
        d0 = d1;
    }
    owner
}

/// Which detections an occluded copy keeps (`true`: kept), for seed `seed`. Every gt identity
/// that owns detections ([`owners`]) draws a Poisson number of runs (mean `occ.rate` per 100
/// frames of its span), each starting uniformly in the span with a length uniform in
/// `occ.frames`; its detections inside a run are dropped. Detections of no gt target (false
/// positives, other classes) are always kept. The same inputs and seed give the same copy.
pub fn keep_mask(
    dets: &[Detection],
    owner: &[Option<i64>],
    occ: &Occlusion,
    seed: u64,
) -> Vec<bool> {
    let mut keep = vec![true; dets.len()];
    // Each identity's detections, identities in ascending order (so the draws do not depend on
    // the file's line order).
    let mut mine: Vec<(i64, u32, usize)> = owner
        .iter()
        .enumerate()
        .filter_map(|(i, o)| o.map(|id| (id, dets[i].frame, i)))
        .collect();
    mine.sort_unstable();
    let mut rng = Rng::new(seed);
    let (lo, hi) = (
        occ.frames.0.min(occ.frames.1),
        occ.frames.0.max(occ.frames.1),
    );
    let mut a = 0;
    while a < mine.len() {
        let id = mine[a].0;
        let b = a + mine[a..].partition_point(|m| m.0 == id);
        let (f0, f1) = (mine[a].1, mine[b - 1].1);
        let span = (f1 - f0 + 1) as f64;
        for _ in 0..poisson(&mut rng, occ.rate.max(0.0) * span / 100.0) {
            let start = rng.range(f0 as f64, f1 as f64 + 1.0).floor() as u32;
            let len = lo + rng.below((hi - lo + 1) as usize) as u32;
            let end = start.saturating_add(len);
            // The identity's detections are sorted by frame: the run's lie in one stretch.
            let person = &mine[a..b];
            let from = person.partition_point(|m| m.1 < start);
            let to = person.partition_point(|m| m.1 < end);
            for m in &person[from..to] {
                keep[m.2] = false;
            }
        }
        a = b;
    }
    keep
}

/// `n` occluded copies of the detections of the sequence named `name` (copy `k` in `1..=n`
/// seeded by [`copy_seed`]`(seed, name, k)`), each in the detections' order.
pub fn copies(
    dets: &[Detection],
    gt: &[GtRecord],
    occ: &Occlusion,
    seed: u64,
    name: &str,
    n: usize,
) -> Vec<Vec<Detection>> {
    if n == 0 {
        return Vec::new();
    }
    let owner = owners(dets, gt);
    (1..=n)
        .map(|k| {
            let keep = keep_mask(dets, &owner, occ, copy_seed(seed, name, k));
            dets.iter()
                .zip(keep)
                .filter(|(_, k)| *k)
                .map(|(d, _)| *d)
                .collect()
        })
        .collect()
}

/// A Poisson draw of mean `mean` (Knuth's method; the means here are small).
fn poisson(rng: &mut Rng, mean: f64) -> u32 {
    if mean <= 0.0 {
        return 0;
    }
    // Large means (a person spanning many thousand frames) are drawn in pieces of at most 50.
    let mut left = mean;
    let mut n = 0;
    while left > 0.0 {
        let m = left.min(50.0);
        left -= m;
        let limit = (-m).exp();
        let mut p = rng.uniform();
        while p > limit {
            n += 1;
            p *= rng.uniform();
        }
    }
    n
}

/// The seed of copy `copy` of the sequence named `name` under base seed `seed`: a hash of the
/// three, so each copy of each sequence draws its own runs.
pub fn copy_seed(seed: u64, name: &str, copy: usize) -> u64 {
    // FNV-1a over the name, then mixed with the seed and the copy number.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    Rng::new(h ^ seed.rotate_left(17) ^ (copy as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
        .next_u64()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::{BBox, PEDESTRIAN};

    fn person(id: i64, frames: std::ops::RangeInclusive<u32>, x: f64) -> Vec<GtRecord> {
        frames
            .map(|f| GtRecord {
                frame: f,
                id,
                bbox: BBox::new(x + f as f64, 100.0, 40.0, 100.0),
                mark: 1.0,
                class: PEDESTRIAN,
                visibility: 1.0,
            })
            .collect()
    }

    fn scene() -> (Vec<Detection>, Vec<GtRecord>) {
        let mut gt = person(3, 1..=400, 0.0);
        gt.extend(person(9, 1..=400, 500.0));
        // A non-target (consider 0) under a detection of its own, and false positives.
        gt.extend(
            person(11, 1..=400, 1000.0)
                .into_iter()
                .map(|r| GtRecord { mark: 0.0, ..r }),
        );
        let mut dets: Vec<Detection> = gt
            .iter()
            .map(|r| Detection {
                frame: r.frame,
                bbox: BBox::new(r.bbox.x + 1.0, r.bbox.y, r.bbox.w, r.bbox.h),
                score: 0.9,
            })
            .collect();
        dets.extend((1..=400).map(|f| Detection {
            frame: f,
            bbox: BBox::new(1500.0, 50.0, 30.0, 60.0),
            score: 0.4,
        }));
        (dets, gt)
    }

    #[test]
    fn owners_are_the_matched_targets_only() {
        let (dets, gt) = scene();
        let o = owners(&dets, &gt);
        assert_eq!(o[0], Some(3));
        assert_eq!(o[400], Some(9));
        assert_eq!(o[800], None, "a consider-0 box is no target");
        assert_eq!(o[1200], None, "a false positive");
    }

    #[test]
    fn only_targets_lose_detections_in_runs_and_a_seed_gives_one_copy() {
        let (dets, gt) = scene();
        let o = owners(&dets, &gt);
        let occ = Occlusion {
            rate: 2.0,
            frames: (5, 10),
        };
        let keep = keep_mask(&dets, &o, &occ, 7);
        assert_eq!(keep, keep_mask(&dets, &o, &occ, 7));
        assert_ne!(keep, keep_mask(&dets, &o, &occ, 8));
        assert!(
            keep[800..].iter().all(|&k| k),
            "non-targets and false positives stay"
        );
        for id in [0usize, 1] {
            let person = &keep[id * 400..(id + 1) * 400];
            let dropped = person.iter().filter(|&&k| !k).count();
            // 8 runs expected over 400 frames, each 5-10 frames long (runs may overlap).
            assert!((5..=200).contains(&dropped), "person {id} lost {dropped}");
            // Every run of dropped frames is at least the shortest run long, unless cut by the span.
            let mut f = 0;
            while f < 400 {
                if person[f] {
                    f += 1;
                    continue;
                }
                let run = person[f..].iter().take_while(|&&k| !k).count();
                assert!(
                    run >= 5 || f + run == 400,
                    "a run of {run} at frame {}",
                    f + 1
                );
                f += run;
            }
        }
        let none = Occlusion { rate: 0.0, ..occ };
        assert!(keep_mask(&dets, &o, &none, 7).iter().all(|&k| k));
    }

    #[test]
    fn copies_of_a_sequence_have_their_own_seeds() {
        assert_ne!(copy_seed(0, "MOT17-02", 1), copy_seed(0, "MOT17-02", 2));
        assert_ne!(copy_seed(0, "MOT17-02", 1), copy_seed(0, "MOT17-04", 1));
        assert_ne!(copy_seed(0, "MOT17-02", 1), copy_seed(1, "MOT17-02", 1));
        assert_eq!(copy_seed(5, "a", 3), copy_seed(5, "a", 3));
    }

    #[test]
    fn poisson_draws_have_the_right_mean() {
        let mut rng = Rng::new(1);
        for mean in [0.5, 4.0, 120.0] {
            let n = 4000;
            let total: u64 = (0..n).map(|_| poisson(&mut rng, mean) as u64).sum();
            let got = total as f64 / n as f64;
            assert!(
                (got - mean).abs() < 0.05 * mean + 0.05,
                "mean {mean}: {got}"
            );
        }
    }
}
