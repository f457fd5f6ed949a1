//! TrackletNet training pairs from ground truth (reference sections 3-4): trajectories cut into tracklets
//! with box jitter, visibility-based drops and random breaks; positives from one object, negatives from
//! two co-existing objects, chosen with the gap-weighted rule; balanced classes.

use tnt_mot::{BBox, GtRecord};

use crate::rng::Rng;
use crate::tracklet::Tracklet;
use crate::window::{track_rows, AppearanceRows, Placement, TrackFeatures, WindowBatch};

/// One ground-truth trajectory (a contiguous run of frames of one object).
#[derive(Debug, Clone)]
pub struct GtTrack {
    /// Which sequence it comes from.
    pub seq: usize,
    /// Object id.
    pub id: i64,
    /// First frame.
    pub start: u32,
    /// Boxes of consecutive frames.
    pub boxes: Vec<BBox>,
    /// Visibility per frame, recomputed as 1 - max IoU with any other gt box in the frame.
    pub vis: Vec<f64>,
    /// Index of each frame's record in the gt slice the track was built from (for appearance).
    pub sources: Vec<usize>,
}

impl GtTrack {
    /// Last frame.
    pub fn end(&self) -> u32 {
        self.start + self.boxes.len() as u32 - 1
    }
}

/// Ground truth of one sequence prepared for sampling.
#[derive(Debug, Clone)]
pub struct TrainSeq {
    /// Image size (for normalising and clipping).
    pub image: (f64, f64),
    /// Its trajectories.
    pub tracks: Vec<GtTrack>,
    /// TrackletNet appearance rows of every gt record (indexed like the gt slice): none, or one
    /// or more variants (e.g. clean and noisy), one drawn per window.
    pub appearance: Vec<AppearanceRows>,
}

/// Builds trajectories from gt records restricted to frames `first..=last` (pedestrians with consider=1).
pub fn train_seq(
    seq: usize,
    gt: &[GtRecord],
    first: u32,
    last: u32,
    image: (f64, f64),
) -> TrainSeq {
    let kept: Vec<usize> = (0..gt.len())
        .filter(|&i| (first..=last).contains(&gt[i].frame) && gt[i].is_target())
        .collect();
    let keep: Vec<&GtRecord> = kept.iter().map(|&i| &gt[i]).collect();
    // Recomputed visibility, per frame.
    let mut vis = vec![1.0f64; keep.len()];
    let mut by_frame: std::collections::BTreeMap<u32, Vec<usize>> = Default::default();
    for (i, r) in keep.iter().enumerate() {
        by_frame.entry(r.frame).or_default().push(i);
    }
    for idx in by_frame.values() {
        for &a in idx {
            let mut m: f64 = 0.0;
            for &b in idx {
                if a != b {
                    m = m.max(keep[a].bbox.iou(&keep[b].bbox));
                }
            }
            vis[a] = 1.0 - m;
        }
    }
    let mut order: Vec<usize> = (0..keep.len()).collect();
    order.sort_by_key(|&i| (keep[i].id, keep[i].frame));
    let mut tracks: Vec<GtTrack> = Vec::new();
    for i in order {
        let r = keep[i];
        match tracks.last_mut() {
            Some(t) if t.id == r.id && t.end() + 1 == r.frame => {
                t.boxes.push(r.bbox);
                t.vis.push(vis[i]);
                t.sources.push(kept[i]);
            }
            _ => tracks.push(GtTrack {
                seq,
                id: r.id,
                start: r.frame,
                boxes: vec![r.bbox],
                vis: vec![vis[i]],
                sources: vec![kept[i]],
            }),
        }
    }
    tracks.retain(|t| t.boxes.len() >= 2);
    TrainSeq {
        image,
        tracks,
        appearance: Vec::new(),
    }
}

impl TrainSeq {
    /// The same sequence with one more variant of appearance rows for its gt records.
    pub fn with_appearance(mut self, rows: AppearanceRows) -> TrainSeq {
        self.appearance.push(rows);
        self
    }
}

/// Sampling parameters (the original code's values by default).
#[derive(Debug, Clone)]
pub struct SamplerConfig {
    /// Window length T.
    pub window: usize,
    /// Jitter standard deviation (fraction of the box size).
    pub jitter: f64,
    /// Jitter truncation.
    pub jitter_max: f64,
    /// Frames below this visibility are dropped (they close the current tracklet).
    pub min_vis: f64,
    /// Range of the per-block keep probability c ~ U(lo, hi); the break probability is 1 - c.
    pub connect: (f64, f64),
    /// Probability of choosing a pair with weight exp(-gap^2/100) instead of uniformly.
    pub gap_weighted: f64,
    /// Add the original's noise to interpolated gap frames.
    pub gap_noise: bool,
    /// Fraction of negatives that must pass the tracker's neighbour gate (hard negatives, like the
    /// edges the network scores at tracking time). 0 = the original's co-existence rule only.
    pub hard_negatives: f64,
    /// The tracker settings whose neighbour gate defines hard negatives.
    pub gate: crate::config::TrackerConfig,
    /// Appearance rows per window (0: location only). Sequences without appearance rows are not
    /// sampled when this is positive.
    pub appearance_rows: usize,
    /// Windows with relative location rows (the network's `relative_rows`).
    pub relative_rows: bool,
}

impl Default for SamplerConfig {
    fn default() -> Self {
        SamplerConfig {
            window: 64,
            jitter: 0.05,
            jitter_max: 0.15,
            min_vis: 0.5,
            connect: (0.6, 1.0),
            gap_weighted: 0.7,
            gap_noise: true,
            hard_negatives: 0.0,
            gate: crate::config::TrackerConfig::default(),
            appearance_rows: 0,
            relative_rows: false,
        }
    }
}

/// Draws balanced batches of training windows.
pub struct PairSampler {
    seqs: Vec<TrainSeq>,
    cfg: SamplerConfig,
    rng: Rng,
    /// Per sequence: pairs of co-existing track indices.
    coexist: Vec<Vec<(usize, usize)>>,
    seq_weights: Vec<f64>,
    /// Tracker edges mixed into every batch, with the fraction of windows drawn from them.
    edges: Option<(crate::edges::EdgePool, f64)>,
}

impl PairSampler {
    /// A sampler over sequences, seeded.
    pub fn new(seqs: Vec<TrainSeq>, cfg: SamplerConfig, seed: u64) -> PairSampler {
        let coexist = seqs
            .iter()
            .map(|s| {
                let mut v = Vec::new();
                for i in 0..s.tracks.len() {
                    for j in i + 1..s.tracks.len() {
                        let (a, b) = (&s.tracks[i], &s.tracks[j]);
                        if a.start.max(b.start) < a.end().min(b.end()) {
                            v.push((i, j));
                        }
                    }
                }
                v
            })
            .collect();
        let seq_weights = seqs
            .iter()
            .map(|s| {
                let usable = cfg.appearance_rows == 0
                    || (!s.appearance.is_empty()
                        && s.appearance.iter().all(|a| a.d == cfg.appearance_rows));
                if usable {
                    s.tracks.iter().map(|t| t.boxes.len() as f64).sum()
                } else {
                    0.0
                }
            })
            .collect();
        PairSampler {
            seqs,
            cfg,
            rng: Rng::new(seed),
            coexist,
            seq_weights,
            edges: None,
        }
    }

    /// Draws a fraction `frac` of every batch's windows from labelled tracker edges instead of gt cuts.
    pub fn with_edges(mut self, pool: crate::edges::EdgePool, frac: f64) -> PairSampler {
        self.edges = Some((pool, frac));
        self
    }

    /// Cuts a trajectory into jittered tracklets (reference 4.2).
    fn split(&mut self, s: usize, t: usize, c: f64) -> Vec<Tracklet> {
        let (w, h) = self.seqs[s].image;
        let track = &self.seqs[s].tracks[t];
        let use_vis = self.rng.chance(0.5);
        let mut out: Vec<Tracklet> = Vec::new();
        let mut cur: Option<Tracklet> = None;
        for (k, b) in track.boxes.iter().enumerate() {
            let f = track.start + k as u32;
            let v = track.vis[k];
            if v < self.cfg.min_vis {
                out.extend(cur.take());
                continue;
            }
            let mut a = [0.0f64; 4];
            for x in &mut a {
                loop {
                    *x = self.rng.normal() * self.cfg.jitter;
                    if x.abs() < self.cfg.jitter_max {
                        break;
                    }
                }
            }
            let x0 = (b.x + a[0] * b.w).max(0.0);
            let y0 = (b.y + a[1] * b.h).max(0.0);
            let x1 = (b.x + a[0] * b.w + b.w * (1.0 + a[2])).min(w);
            let y1 = (b.y + a[1] * b.h + b.h * (1.0 + a[3])).min(h);
            let jb = BBox::new(x0, y0, (x1 - x0).max(1.0), (y1 - y0).max(1.0));
            let keep = if use_vis { c * v.sqrt() } else { c };
            match cur.as_mut() {
                Some(tr) if tr.end() + 1 == f && self.rng.uniform() < keep => {
                    tr.boxes.push(jb);
                    tr.scores.push(1.0);
                    tr.sources.push(track.sources[k]);
                }
                _ => {
                    out.extend(cur.take());
                    cur = Some(Tracklet {
                        start: f,
                        boxes: vec![jb],
                        scores: vec![1.0],
                        sources: vec![track.sources[k]],
                    });
                }
            }
        }
        out.extend(cur);
        out
    }

    fn choose(&mut self, cands: &[(usize, usize, i64)]) -> Option<(usize, usize)> {
        if cands.is_empty() {
            return None;
        }
        let k = if self.rng.chance(self.cfg.gap_weighted) {
            let w: Vec<f64> = cands
                .iter()
                .map(|c| (-(c.2 * c.2) as f64 / 100.0).exp())
                .collect();
            if w.iter().sum::<f64>() > 0.0 {
                self.rng.weighted(&w)
            } else {
                self.rng.below(cands.len())
            }
        } else {
            self.rng.below(cands.len())
        };
        Some((cands[k].0, cands[k].1))
    }

    fn pairs(&self, a: &[Tracklet], b: &[Tracklet], same: bool) -> Vec<(usize, usize, i64)> {
        let t = self.cfg.window as u32;
        let mut v = Vec::new();
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                if (same && j <= i) || y.start <= x.end() || y.start >= x.start + t {
                    continue;
                }
                v.push((i, j, y.start as i64 - x.end() as i64));
            }
        }
        v
    }

    /// One balanced batch of `n` windows (n/2 positives, labelled 0; n/2 negatives, labelled 1).
    pub fn batch(&mut self, n: usize) -> WindowBatch {
        let mut out = WindowBatch::with_relative(
            4 + self.cfg.appearance_rows,
            self.cfg.window,
            self.cfg.relative_rows,
        );
        let c = self.rng.range(self.cfg.connect.0, self.cfg.connect.1);
        let total: f64 = self.seq_weights.iter().sum();
        if total <= 0.0 {
            return out;
        }
        let mut want = [n / 2, n - n / 2];
        let mut guard = 0;
        while (want[0] > 0 || want[1] > 0) && guard < 200 * n {
            guard += 1;
            let s = self.rng.weighted(&self.seq_weights);
            let image = self.seqs[s].image;
            let label = if want[0] > 0 && (want[1] == 0 || self.rng.chance(0.5)) {
                0
            } else {
                1
            };
            if let Some((pool, frac)) = &self.edges {
                if self.rng.chance(*frac) {
                    if pool.push(label, &mut self.rng, self.cfg.gap_noise, &mut out) {
                        want[label as usize] -= 1;
                    }
                    continue;
                }
            }
            let (x, y) = if label == 0 {
                let t = self.rng.below(self.seqs[s].tracks.len());
                let parts = self.split(s, t, c);
                let cands = self.pairs(&parts, &parts, true);
                match self.choose(&cands) {
                    Some((i, j)) => (parts[i].clone(), parts[j].clone()),
                    None => continue,
                }
            } else {
                if self.coexist[s].is_empty() {
                    continue;
                }
                let (ta, tb) = self.coexist[s][self.rng.below(self.coexist[s].len())];
                let pa = self.split(s, ta, c);
                let pb = self.split(s, tb, c);
                let mut cands = self.pairs(&pa, &pb, false);
                if self.cfg.hard_negatives > 0.0 && self.rng.chance(self.cfg.hard_negatives) {
                    let gate = &self.cfg.gate;
                    cands.retain(|&(i, j, _)| {
                        crate::graph::relate(&pa[i], &pb[j], gate)
                            == crate::graph::Relation::Neighbour
                    });
                }
                match self.choose(&cands) {
                    Some((i, j)) => (pa[i].clone(), pb[j].clone()),
                    None => continue,
                }
            };
            let variants = self.seqs[s].appearance.len();
            // One variant draws nothing, so clean-only training keeps its random stream.
            let rows = match variants {
                0 => None,
                1 => self.seqs[s].appearance.first(),
                n => self.seqs[s].appearance.get(self.rng.below(n)),
            };
            let fa: TrackFeatures = track_rows(&x, image, rows);
            let fb: TrackFeatures = track_rows(&y, image, rows);
            let noise = self.cfg.gap_noise;
            let mut r = Rng::new(self.rng.next_u64());
            out.push(
                &fa,
                &fb,
                Placement::Inference,
                if noise { Some(&mut r) } else { None },
            );
            out.labels.push(label);
            want[label as usize] -= 1;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gt() -> Vec<GtRecord> {
        let mut v = Vec::new();
        for f in 1..=200u32 {
            for id in 1..=4i64 {
                let x = 50.0 + 3.0 * f as f64 + 150.0 * id as f64;
                v.push(GtRecord {
                    frame: f,
                    id,
                    bbox: BBox::new(x % 1800.0, 100.0 * id as f64, 40.0, 100.0),
                    mark: 1.0,
                    class: 1,
                    visibility: 1.0,
                });
            }
        }
        v
    }

    #[test]
    fn balanced_seeded_batches() {
        let s = train_seq(0, &gt(), 1, 100, (1920.0, 1080.0));
        assert_eq!(s.tracks.len(), 4);
        let mut a = PairSampler::new(vec![s.clone()], SamplerConfig::default(), 3);
        let mut b = PairSampler::new(vec![s], SamplerConfig::default(), 3);
        let x = a.batch(32);
        let y = b.batch(32);
        assert_eq!(x.len(), 32);
        assert_eq!(x.labels.iter().filter(|&&l| l == 0).count(), 16);
        assert_eq!(x.features, y.features, "same seed, same batch");
        assert!(x.masks.iter().any(|&m| m > 0.0));
    }
}
