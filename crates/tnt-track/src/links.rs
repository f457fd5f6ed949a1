//! The paper's Table 3 protocol: how good the frame-to-frame detection associations of tracklet
//! generation are. Detections are matched to ground truth per frame (Hungarian, IoU >= 0.5); a link
//! between two detections matched to the same object is a true positive, one between two different
//! objects a false positive, and a pair of consecutive detections of one object left unlinked a
//! false negative. Links touching a detection that matches no (considered) object are not counted:
//! they measure the detector, not the association. The minimum-length rule is off, so every link
//! the generator makes is seen.

use std::collections::{HashMap, HashSet};

use tnt_geom::PairMotion;
use tnt_mot::{Detection, GtRecord};

use crate::config::{Matcher, TrackerConfig};
use crate::detections::prepare;
use crate::motion::ConstantVelocity;
use crate::pipeline::tracklet_stage;
use crate::tracklet::associate;

/// Counts of the association errors.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkCounts {
    /// Links between detections of the same object.
    pub tp: usize,
    /// Links between detections of different objects.
    pub fp: usize,
    /// Consecutive detections of one object not linked.
    pub fn_: usize,
}

impl LinkCounts {
    /// False discovery rate FP / (TP + FP).
    pub fn fdr(&self) -> f64 {
        self.fp as f64 / (self.tp + self.fp).max(1) as f64
    }

    /// False negative rate FN / (TP + FN).
    pub fn fnr(&self) -> f64 {
        self.fn_ as f64 / (self.tp + self.fn_).max(1) as f64
    }
}

impl std::ops::Add for LinkCounts {
    type Output = LinkCounts;
    /// The sum of two counts.
    fn add(self, o: LinkCounts) -> LinkCounts {
        LinkCounts {
            tp: self.tp + o.tp,
            fp: self.fp + o.fp,
            fn_: self.fn_ + o.fn_,
        }
    }
}

/// The association errors of tracklet generation on renumbered detections `local` of frames
/// `1..=len` against ground truth `gt` of the same frames, with the given camera steps.
pub fn link_errors(
    local: &[Detection],
    len: u32,
    image: Option<(f64, f64)>,
    cfg: &TrackerConfig,
    camera: Option<&[PairMotion]>,
    gt: &[GtRecord],
) -> LinkCounts {
    let cfg = TrackerConfig {
        min_len: 1,
        ..cfg.clone()
    };
    let velocity = ConstantVelocity {
        frames: cfg.linear_pred_frames,
    };
    let none = crate::appearance::sim(None);
    let stage = tracklet_stage(local, len, image, &cfg, &velocity, none, camera);
    let (dets, off) = prepare(local, len, cfg.det_thresh, cfg.merge_iou, image);
    let mut gt_by_frame: HashMap<u32, Vec<&GtRecord>> = HashMap::new();
    for r in gt {
        gt_by_frame.entry(r.frame).or_default().push(r);
    }
    // Object of each kept detection (by source index), per frame.
    let mut object: HashMap<usize, i64> = HashMap::new();
    let mut per_frame: Vec<Vec<(usize, i64)>> = vec![Vec::new(); len as usize + 2];
    let mut scores = Vec::new();
    for f in 1..=len {
        let cur = &dets[off[f as usize]..off[f as usize + 1]];
        let Some(g) = gt_by_frame.get(&f) else {
            continue;
        };
        scores.clear();
        for d in cur {
            scores.extend(g.iter().map(|r| d.bbox.iou(&r.bbox)));
        }
        for (di, gi) in associate(&scores, cur.len(), g.len(), 0.5, Matcher::Hungarian) {
            let r = g[gi];
            if r.is_target() {
                object.insert(cur[di].source, r.id);
                per_frame[f as usize].push((cur[di].source, r.id));
            }
        }
    }
    let mut counts = LinkCounts::default();
    let mut linked: HashSet<(usize, usize)> = HashSet::new();
    for t in &stage.tracklets {
        for w in t.sources.windows(2) {
            linked.insert((w[0], w[1]));
            match (object.get(&w[0]), object.get(&w[1])) {
                (Some(a), Some(b)) if a == b => counts.tp += 1,
                (Some(_), Some(_)) => counts.fp += 1,
                _ => {}
            }
        }
    }
    for f in 1..len as usize {
        let next: HashMap<i64, usize> = per_frame[f + 1].iter().map(|&(s, id)| (id, s)).collect();
        for &(s, id) in &per_frame[f] {
            if let Some(&n) = next.get(&id) {
                if !linked.contains(&(s, n)) {
                    counts.fn_ += 1;
                }
            }
        }
    }
    counts
}
