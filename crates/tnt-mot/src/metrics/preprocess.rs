//! TrackEval's `MotChallenge2DBox.get_preprocessed_seq_data`: per-frame IoU, distractor removal,
//! ignored ground truth, and id relabelling, producing the [`SeqData`] every metric reads.

use super::assign::Assigner;
use super::similarity::{iou_xywh, EPS};
use crate::error::{MotError, Result};
use crate::records::{GtRecord, TrackRecord, PEDESTRIAN};

/// Which benchmark's preprocessing rules apply.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Benchmark {
    /// MOT15 / 2D MOT 2015: no classes; only boxes marked 0 are ignored.
    #[serde(rename = "MOT15")]
    Mot15,
    /// MOT16 / MOT17: distractor classes removed, only pedestrians scored.
    #[serde(rename = "MOT17")]
    Mot17,
    /// MOT20: as MOT17, with non-MOT vehicles also distractors.
    #[serde(rename = "MOT20")]
    Mot20,
}

impl Benchmark {
    /// Parses `MOT15`, `MOT16`, `MOT17` or `MOT20` (case-insensitive).
    pub fn parse(s: &str) -> Option<Benchmark> {
        match s.to_ascii_uppercase().as_str() {
            "MOT15" | "2DMOT2015" => Some(Benchmark::Mot15),
            "MOT16" | "MOT17" => Some(Benchmark::Mot17),
            "MOT20" => Some(Benchmark::Mot20),
            _ => None,
        }
    }

    /// Class ids whose matched tracker boxes are removed before scoring.
    pub fn distractor_classes(self) -> &'static [i64] {
        match self {
            Benchmark::Mot15 => &[],
            Benchmark::Mot17 => &[2, 7, 8, 12],
            Benchmark::Mot20 => &[2, 7, 8, 12, 6],
        }
    }
}

/// The most gt x tracker box pairs one frame may have (2 GiB of IoU; a crowded frame of 250 gt
/// and 300 tracker boxes has 75,000).
const MAX_FRAME_PAIRS: usize = 1 << 28;

/// Highest valid MOTChallenge class id (1 pedestrian ... 13 crowd).
const MAX_CLASS: i64 = 13;

/// One sequence after preprocessing, stored flat: per timestep, gt ids, tracker ids and the nonzero
/// entries of their IoU block (so memory follows the overlapping pairs, not gt x tracker boxes).
#[derive(Debug, Clone, Default)]
pub struct SeqData {
    /// Number of frames scored.
    pub num_timesteps: usize,
    /// Distinct gt ids kept (ids are relabelled `0..num_gt_ids` in ascending original order).
    pub num_gt_ids: usize,
    /// Distinct tracker ids kept, relabelled likewise.
    pub num_tracker_ids: usize,
    /// Gt boxes kept.
    pub num_gt_dets: usize,
    /// Tracker boxes kept.
    pub num_tracker_dets: usize,
    gt_off: Vec<usize>,
    trk_off: Vec<usize>,
    nz_off: Vec<usize>,
    gt_ids: Vec<u32>,
    trk_ids: Vec<u32>,
    /// The original id of each relabelled gt id, and of each tracker id.
    gt_labels: Vec<i64>,
    trk_labels: Vec<i64>,
    /// Position `gt * trk_count + trk` in its timestep's block, and IoU, of every nonzero entry.
    nz_pos: Vec<u32>,
    nz_val: Vec<f64>,
}

/// A borrowed view of one timestep of [`SeqData`].
#[derive(Debug, Clone, Copy)]
pub struct Timestep<'a> {
    /// Relabelled gt ids, in file order.
    pub gt_ids: &'a [u32],
    /// Relabelled tracker ids, in file order.
    pub trk_ids: &'a [u32],
    /// IoU, row-major `gt_ids.len() x trk_ids.len()`.
    pub sim: &'a [f64],
}

impl SeqData {
    /// The id in the gt file of relabelled gt id `g`.
    pub fn gt_label(&self, g: usize) -> i64 {
        self.gt_labels[g]
    }

    /// The id in the tracker file of relabelled tracker id `t`.
    pub fn tracker_label(&self, t: usize) -> i64 {
        self.trk_labels[t]
    }

    /// The data of timestep `t` (0-based), its IoU block unpacked into `buf`.
    pub fn timestep<'a>(&'a self, t: usize, buf: &'a mut Vec<f64>) -> Timestep<'a> {
        let gt_ids = &self.gt_ids[self.gt_off[t]..self.gt_off[t + 1]];
        let trk_ids = &self.trk_ids[self.trk_off[t]..self.trk_off[t + 1]];
        buf.clear();
        buf.resize(gt_ids.len() * trk_ids.len(), 0.0);
        let nz = self.nz_off[t]..self.nz_off[t + 1];
        for (&p, &v) in self.nz_pos[nz.clone()].iter().zip(&self.nz_val[nz]) {
            buf[p as usize] = v;
        }
        Timestep {
            gt_ids,
            trk_ids,
            sim: buf,
        }
    }
}

/// Groups frame-sorted records into per-timestep ranges; frames must already lie in `1..=n`.
fn frame_ranges<T>(v: &[T], n: usize, frame: impl Fn(&T) -> u32) -> Vec<usize> {
    let mut off = vec![0usize; n + 1];
    for r in v {
        off[frame(r) as usize + 1] += 1;
    }
    for t in 0..n {
        off[t + 1] += off[t];
    }
    off
}

/// Relabels ids to `0..k` in ascending order of original id; returns the original ids, in order.
fn relabel(raw: &[i64], out: &mut Vec<u32>) -> Vec<i64> {
    let mut uniq: Vec<i64> = raw.to_vec();
    uniq.sort_unstable();
    uniq.dedup();
    out.clear();
    out.extend(
        raw.iter()
            .map(|id| uniq.binary_search(id).unwrap_or(0) as u32),
    );
    uniq
}

/// Preprocesses one sequence. `gt` and `trk` are sorted by frame (file order within a frame) with frames
/// in `1..=num_timesteps`.
pub fn preprocess(
    gt: &[GtRecord],
    trk: &[TrackRecord],
    num_timesteps: usize,
    bench: Benchmark,
) -> Result<SeqData> {
    let goff = frame_ranges(gt, num_timesteps, |r| r.frame - 1);
    let toff = frame_ranges(trk, num_timesteps, |r| r.frame - 1);
    let distractors = bench.distractor_classes();
    let classes_apply = bench != Benchmark::Mot15;

    let mut d = SeqData {
        num_timesteps,
        ..Default::default()
    };
    d.gt_off.push(0);
    d.trk_off.push(0);
    d.nz_off.push(0);
    let mut raw_gt_ids = Vec::with_capacity(gt.len());
    let mut raw_trk_ids = Vec::with_capacity(trk.len());
    let mut sim_full = Vec::new();
    let mut matching = Vec::new();
    let mut assigner = Assigner::default();
    let mut remove = Vec::new();
    let mut keep_gt = Vec::new();

    for t in 0..num_timesteps {
        let g = &gt[goff[t]..goff[t + 1]];
        let k = &trk[toff[t]..toff[t + 1]];
        let (ng, nt) = (g.len(), k.len());
        if ng.saturating_mul(nt) > MAX_FRAME_PAIRS {
            return Err(MotError::Invalid(format!(
                "frame {} holds {ng} gt and {nt} tracker boxes: scoring it needs a {ng} x {nt} \
                 IoU matrix, more than the {MAX_FRAME_PAIRS} pairs one frame may have",
                t + 1
            )));
        }
        sim_full.clear();
        for gr in g {
            for tr in k {
                sim_full.push(iou_xywh(&gr.bbox, &tr.bbox));
            }
        }

        remove.clear();
        remove.resize(nt, false);
        if classes_apply && ng > 0 && nt > 0 {
            if let Some(bad) = g.iter().find(|r| r.class < 1 || r.class > MAX_CLASS) {
                return Err(MotError::Invalid(format!(
                    "ground truth has invalid class {} in frame {} (MOTChallenge classes are 1..=13; \
                     use the MOT15 benchmark for files without classes)",
                    bad.class, bad.frame
                )));
            }
            // Only a distractor can cause a removal, so frames without one skip the assignment.
            if g.iter().any(|r| distractors.contains(&r.class)) {
                matching.clear();
                matching.extend(
                    sim_full
                        .iter()
                        .map(|&s| if s < 0.5 - EPS { 0.0 } else { s }),
                );
                let (rows, cols) = assigner.maximize(ng, nt, &matching);
                for (&r, &c) in rows.iter().zip(&cols) {
                    if matching[r * nt + c] > EPS && distractors.contains(&g[r].class) {
                        remove[c] = true;
                    }
                }
            }
        }

        keep_gt.clear();
        keep_gt.extend(
            g.iter()
                .map(|r| r.consider() && (!classes_apply || r.class == PEDESTRIAN)),
        );
        let kept_trk = remove.iter().filter(|&&r| !r).count();
        let mut row = 0;
        for (gi, gr) in g.iter().enumerate() {
            if keep_gt[gi] {
                raw_gt_ids.push(gr.id);
                let mut col = 0;
                for ti in 0..nt {
                    if !remove[ti] {
                        let v = sim_full[gi * nt + ti];
                        if v != 0.0 {
                            // Below MAX_FRAME_PAIRS, so it fits.
                            d.nz_pos.push((row * kept_trk + col) as u32);
                            d.nz_val.push(v);
                        }
                        col += 1;
                    }
                }
                row += 1;
            }
        }
        for (ti, tr) in k.iter().enumerate() {
            if !remove[ti] {
                raw_trk_ids.push(tr.id);
            }
        }
        d.gt_off.push(raw_gt_ids.len());
        d.trk_off.push(raw_trk_ids.len());
        d.nz_off.push(d.nz_val.len());
    }
    d.num_gt_dets = raw_gt_ids.len();
    d.num_tracker_dets = raw_trk_ids.len();
    d.gt_labels = relabel(&raw_gt_ids, &mut d.gt_ids);
    d.trk_labels = relabel(&raw_trk_ids, &mut d.trk_ids);
    d.num_gt_ids = d.gt_labels.len();
    d.num_tracker_ids = d.trk_labels.len();
    Ok(d)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::records::{BBox, PEDESTRIAN};

    /// A 10 x 20 pedestrian gt box at x (visible, considered).
    pub(crate) fn gt(frame: u32, id: i64, x: f64) -> GtRecord {
        GtRecord {
            frame,
            id,
            bbox: BBox::new(x, 0.0, 10.0, 20.0),
            mark: 1.0,
            class: PEDESTRIAN,
            visibility: 1.0,
        }
    }

    /// A 10 x 20 tracker box at x.
    pub(crate) fn trk(frame: u32, id: i64, x: f64) -> TrackRecord {
        TrackRecord {
            frame,
            id,
            bbox: BBox::new(x, 0.0, 10.0, 20.0),
            score: 1.0,
        }
    }

    #[test]
    fn only_overlapping_pairs_are_stored_and_blocks_unpack_exactly() {
        // Frame 1: gt at x 0 and 100, tracker at 5, 300 and 102; frame 2: tracker only.
        let g = [gt(1, 7, 0.0), gt(1, 9, 100.0)];
        let k = [
            trk(1, 1, 5.0),
            trk(1, 2, 300.0),
            trk(1, 3, 102.0),
            trk(2, 1, 0.0),
        ];
        let d = preprocess(&g, &k, 2, Benchmark::Mot15).unwrap();
        assert_eq!(d.nz_val.len(), 2, "two of six pairs overlap");
        let mut buf = Vec::new();
        let ts = d.timestep(0, &mut buf);
        let dense: Vec<f64> = g
            .iter()
            .flat_map(|a| k[..3].iter().map(|b| iou_xywh(&a.bbox, &b.bbox)))
            .collect();
        assert_eq!(ts.sim, &dense[..]);
        let ts = d.timestep(1, &mut buf);
        assert!(ts.gt_ids.is_empty() && ts.trk_ids.len() == 1 && ts.sim.is_empty());
    }

    #[test]
    fn a_frame_with_too_many_pairs_is_refused_before_allocating() {
        let n = (1usize << 14) + 1;
        let g: Vec<GtRecord> = (0..n).map(|i| gt(1, i as i64, i as f64)).collect();
        let k: Vec<TrackRecord> = (0..n).map(|i| trk(1, i as i64, i as f64)).collect();
        let e = preprocess(&g, &k, 1, Benchmark::Mot15)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("frame 1 holds 16385 gt and 16385 tracker boxes"),
            "{e}"
        );
    }
}
