//! Training pairs from the tracker's own graph: tracklets generated from (augmented) public detections,
//! every neighbour edge labelled by ground truth. These are the pairs TrackletNet scores at tracking
//! time (real detection noise, real breaks, false-positive tracklets), unlike gt-cut pairs.

use tnt_mot::{BBox, Detection, GtRecord};

use crate::appearance::{track_appearance, Embeddings, TrackAppearance};
use crate::config::{Matcher, TrackerConfig};
use crate::graph::{build, window_order};
use crate::motion::ConstantVelocity;
use crate::pipeline::{local_window, tracklet_stage, window_steps};
use crate::rng::Rng;
use crate::tracklet::{associate, Tracklet};
use crate::window::{track_rows, AppearanceRows, Placement, TrackFeatures, WindowBatch};

/// What ground truth says a tracklet is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Identity {
    /// Most of its boxes match this pedestrian.
    Object(i64),
    /// None of its boxes match any ground-truth box: a false positive.
    Background,
    /// Mixed, or mostly matching ignored ground truth: its edges teach nothing reliable.
    Unknown,
}

/// Detection augmentation applied before each generation round.
#[derive(Debug, Clone)]
pub struct EdgeAugment {
    /// Generation rounds per sequence (round 0 is always the unaugmented detections).
    pub rounds: usize,
    /// Largest fraction of detections dropped in a round (drawn uniformly from 0..this).
    pub max_drop: f64,
    /// Box jitter standard deviation, fraction of the box size.
    pub jitter: f64,
}

impl Default for EdgeAugment {
    fn default() -> Self {
        EdgeAugment {
            rounds: 16,
            max_drop: 0.03,
            jitter: 0.01,
        }
    }
}

/// Labels each tracklet: per frame, detections are matched to ground-truth boxes (Hungarian, IoU >= 0.5,
/// all gt rows including ignored ones); a tracklet is the object that at least half its boxes match.
pub fn identities(tracklets: &[Tracklet], gt: &[GtRecord]) -> Vec<Identity> {
    let mut by_frame: std::collections::HashMap<u32, Vec<&GtRecord>> = Default::default();
    for r in gt {
        by_frame.entry(r.frame).or_default().push(r);
    }
    // Boxes of all tracklets per frame: (tracklet, box).
    let mut boxes: std::collections::BTreeMap<u32, Vec<(usize, BBox)>> = Default::default();
    for (i, t) in tracklets.iter().enumerate() {
        for (k, b) in t.boxes.iter().enumerate() {
            boxes.entry(t.start + k as u32).or_default().push((i, *b));
        }
    }
    // Per tracklet: matched gt (id, considered) per box.
    let mut hits: Vec<Vec<(i64, bool)>> = vec![Vec::new(); tracklets.len()];
    let mut scores = Vec::new();
    for (f, tb) in &boxes {
        let Some(g) = by_frame.get(f) else { continue };
        scores.clear();
        for (_, b) in tb {
            scores.extend(g.iter().map(|r| b.iou(&r.bbox)));
        }
        for (ti, gi) in associate(&scores, tb.len(), g.len(), 0.5, Matcher::Hungarian) {
            let r = g[gi];
            hits[tb[ti].0].push((r.id, r.is_target()));
        }
    }
    tracklets
        .iter()
        .zip(hits)
        .map(|(t, mut h)| {
            if h.is_empty() {
                return Identity::Background;
            }
            // The most frequent (id, considered) match; the smallest on a tie.
            h.sort_unstable();
            let (mut best, mut best_n) = (h[0], 0usize);
            for run in h.chunk_by(|x, y| x == y) {
                if run.len() > best_n {
                    (best, best_n) = (run[0], run.len());
                }
            }
            if best.1 && 2 * best_n >= t.len() {
                Identity::Object(best.0)
            } else {
                Identity::Unknown
            }
        })
        .collect()
}

/// Whether an edge between two labelled tracklets is the same object (`Some(0)`), two objects
/// (`Some(1)`), or unreliable (`None`). Labels follow TrackletNet's: 0 = same.
pub fn edge_label(a: Identity, b: Identity) -> Option<u8> {
    match (a, b) {
        (Identity::Object(x), Identity::Object(y)) => Some(u8::from(x != y)),
        (Identity::Unknown, _) | (_, Identity::Unknown) => None,
        _ => Some(1),
    }
}

/// One round's tracklets and its labelled edges `(first, second, label)`, `first` ending first.
#[derive(Debug, Clone, Default)]
pub struct EdgeRound {
    /// Image size of the sequence (the features' normaliser).
    pub image: (f64, f64),
    /// The round's tracklets.
    pub tracklets: Vec<Tracklet>,
    /// Window features of every tracklet.
    pub features: Vec<TrackFeatures>,
    /// Labelled edges.
    pub edges: Vec<(usize, usize, u8)>,
    /// Appearance of every tracklet (empty without embeddings).
    pub appearance: Vec<TrackAppearance>,
    /// The round's [`crate::linear::jitter`].
    pub jitter: f64,
}

/// The detections of frames `first..=last` that edge round `round` works on, in frame numbers
/// local to the window (its first frame is 1), with their indices into `dets`: round 0 takes them
/// all as they are; a later one drops a random fraction (up to `aug.max_drop`) and jitters the
/// rest by `aug.jitter` of their size. All of [`edge_round`]'s randomness is drawn here.
pub fn round_detections(
    dets: &[Detection],
    (first, last): (u32, u32),
    aug: &EdgeAugment,
    rng: &mut Rng,
    round: usize,
) -> (Vec<usize>, Vec<Detection>) {
    let drop = if round == 0 {
        0.0
    } else {
        rng.range(0.0, aug.max_drop)
    };
    let jitter = if round == 0 { 0.0 } else { aug.jitter };
    let mut idx = Vec::new();
    let mut local = Vec::new();
    let (all_idx, all) = local_window(dets, first, last);
    for (i, mut d) in all_idx.into_iter().zip(all) {
        if drop > 0.0 && rng.chance(drop) {
            continue;
        }
        if jitter > 0.0 {
            let b = d.bbox;
            d.bbox = BBox::new(
                b.x + rng.normal() * jitter * b.w,
                b.y + rng.normal() * jitter * b.h,
                (b.w * (1.0 + rng.normal() * jitter)).max(1.0),
                (b.h * (1.0 + rng.normal() * jitter)).max(1.0),
            );
        }
        idx.push(i);
        local.push(d);
    }
    (idx, local)
}

/// Which of `dets` the edge rounds `0..aug.rounds` (at least one) of frames `first..=last` read
/// the embeddings of, when [`edge_round`] makes them one after another with `rng` as it is
/// here: in each round, the detections that pass `tnt track`'s filtering
/// ([`crate::pipeline::used_detections`]) as that round drops and jitters them. No other
/// detection's embedding is looked at, so only these need computing.
pub fn rounds_used_detections(
    dets: &[Detection],
    (first, last): (u32, u32),
    image: (f64, f64),
    cfg: &TrackerConfig,
    aug: &EdgeAugment,
    rng: &mut Rng,
) -> Vec<bool> {
    let mut used = vec![false; dets.len()];
    if first > last {
        return used;
    }
    for round in 0..aug.rounds.max(1) {
        let (idx, local) = round_detections(dets, (first, last), aug, rng, round);
        let kept = crate::pipeline::used_detections(&local, 1, last + 1 - first, Some(image), cfg);
        for (i, k) in idx.into_iter().zip(kept) {
            used[i] |= k;
        }
    }
    used
}

/// Generates tracklets from `dets` (frames `first..=last`, renumbered from 1) with `cfg`, after the
/// round's augmentation, builds the graph and labels its edges with `gt` (same frames). With
/// `emb` (one row per entry of `dets`) the frame-to-frame links are gated by appearance as in
/// tracking and every tracklet's appearance is kept; with `rows` (TrackletNet appearance rows,
/// one per entry of `dets`) the windows carry them after the location rows. With `camera` (the
/// image-based motion of the whole sequence's frame pairs, entry `k`: frame `k + 1` to `k + 2`)
/// the tracklets are compensated and stabilised exactly as in tracking.
#[allow(clippy::too_many_arguments)]
pub fn edge_round(
    dets: &[Detection],
    emb: Option<&Embeddings>,
    rows: Option<&AppearanceRows>,
    camera: Option<&[tnt_geom::PairMotion]>,
    gt: &[GtRecord],
    (first, last): (u32, u32),
    image: (f64, f64),
    cfg: &TrackerConfig,
    aug: &EdgeAugment,
    rng: &mut Rng,
    round: usize,
) -> EdgeRound {
    let len = last + 1 - first;
    let (idx, local) = round_detections(dets, (first, last), aug, rng, round);
    let local_gt = tnt_mot::records::gt_window(gt, first, last);
    let motion = ConstantVelocity {
        frames: cfg.linear_pred_frames,
    };
    let emb = emb.map(|e| e.select(&idx));
    let sim = crate::appearance::sim(emb.as_ref());
    let camera = camera.map(|c| window_steps(c, first, last));
    let stage = tracklet_stage(&local, len, Some(image), cfg, &motion, sim, camera);
    let ids = identities(&stage.tracklets, &local_gt);
    // Edges and windows exactly as the tracker sees them (in the stabilised frame if the camera moves).
    let tracklets = stage.path.working(&stage.tracklets).into_owned();
    let graph = build(&tracklets, cfg);
    let rows = rows.map(|r| r.select(&idx));
    let features = tracklets
        .iter()
        .map(|t| track_rows(t, image, rows.as_ref()))
        .collect();
    let edges = graph
        .edges
        .iter()
        .filter_map(|&e| {
            let (a, b) = window_order(&tracklets, e);
            edge_label(ids[a], ids[b]).map(|l| (a, b, l))
        })
        .collect();
    let appearance = match &emb {
        Some(e) => tracklets.iter().map(|t| track_appearance(t, e)).collect(),
        None => Vec::new(),
    };
    EdgeRound {
        image,
        jitter: crate::linear::jitter(&tracklets),
        tracklets,
        features,
        edges,
        appearance,
    }
}

/// A pool of labelled tracker edges from which balanced batches are drawn.
#[derive(Debug, Clone, Default)]
pub struct EdgePool {
    rounds: Vec<EdgeRound>,
    /// `(round, edge)` of every same-object edge.
    same: Vec<(usize, usize)>,
    /// `(round, edge)` of every two-object edge.
    diff: Vec<(usize, usize)>,
}

impl EdgePool {
    /// Pools the rounds' edges.
    pub fn new(rounds: Vec<EdgeRound>) -> EdgePool {
        let mut same = Vec::new();
        let mut diff = Vec::new();
        for (r, round) in rounds.iter().enumerate() {
            for (e, &(_, _, l)) in round.edges.iter().enumerate() {
                if l == 0 { &mut same } else { &mut diff }.push((r, e));
            }
        }
        EdgePool { rounds, same, diff }
    }
    /// Same-object and two-object edge counts.
    pub fn counts(&self) -> (usize, usize) {
        (self.same.len(), self.diff.len())
    }
    /// Appends one edge's window (`label` 0 or 1, drawn uniformly within its class) to `out`;
    /// false when that class is empty.
    pub fn push(&self, label: u8, rng: &mut Rng, gap_noise: bool, out: &mut WindowBatch) -> bool {
        let pool = if label == 0 { &self.same } else { &self.diff };
        if pool.is_empty() {
            return false;
        }
        let (r, e) = pool[rng.below(pool.len())];
        let round = &self.rounds[r];
        let (a, b, l) = round.edges[e];
        let mut noise = Rng::new(rng.next_u64());
        out.push(
            &round.features[a],
            &round.features[b],
            Placement::Inference,
            if gap_noise { Some(&mut noise) } else { None },
        );
        out.labels.push(l);
        true
    }
    /// The rounds.
    pub fn rounds(&self) -> &[EdgeRound] {
        &self.rounds
    }
    /// All edges in order, as one batch (for validation).
    pub fn all(&self, rows: usize, t: usize, relative: bool) -> WindowBatch {
        let mut out = WindowBatch::with_relative(rows, t, relative);
        for round in &self.rounds {
            for &(a, b, l) in &round.edges {
                out.push(
                    &round.features[a],
                    &round.features[b],
                    Placement::Inference,
                    None,
                );
                out.labels.push(l);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gt(id: i64, frames: std::ops::RangeInclusive<u32>, x: f64) -> Vec<GtRecord> {
        frames
            .map(|f| GtRecord {
                frame: f,
                id,
                bbox: BBox::new(x + 2.0 * f as f64, 100.0, 40.0, 100.0),
                mark: 1.0,
                class: tnt_mot::records::PEDESTRIAN,
                visibility: 1.0,
            })
            .collect()
    }

    fn det(r: &GtRecord) -> Detection {
        Detection {
            frame: r.frame,
            bbox: r.bbox,
            score: 1.0,
        }
    }

    #[test]
    fn rounds_read_only_the_embeddings_their_mask_names() {
        // Six walkers, a box nested in each (containment suppression), low scores, and boxes
        // half a pixel inside the right border that jitter may pull in or push out.
        let (w, h) = (640.0, 480.0);
        let mut rng = Rng::new(11);
        let mut dets = Vec::new();
        let mut gt_rows = Vec::new();
        for f in 1..=80u32 {
            for p in 0..6 {
                let b = BBox::new(20.0 + 90.0 * p as f64 + 1.5 * f as f64, 150.0, 40.0, 100.0);
                gt_rows.push(GtRecord {
                    frame: f,
                    id: p as i64,
                    bbox: b,
                    mark: 1.0,
                    class: tnt_mot::records::PEDESTRIAN,
                    visibility: 1.0,
                });
                if rng.chance(0.9) {
                    let score = if p == 5 { rng.range(0.0, 1.0) } else { 1.0 };
                    dets.push(Detection {
                        frame: f,
                        bbox: b,
                        score,
                    });
                }
                if p == 2 {
                    let inner = BBox::new(b.x + 4.0, b.y + 10.0, 30.0, 40.0);
                    dets.push(Detection {
                        frame: f,
                        bbox: inner,
                        score: 0.9,
                    });
                }
            }
            let edge = BBox::new(w - 0.5 - rng.range(0.0, 0.5), 300.0, 40.0, 90.0);
            dets.push(Detection {
                frame: f,
                bbox: edge,
                score: 1.0,
            });
        }
        let dim = 8;
        let emb: Vec<f32> = (0..dets.len() * dim).map(|_| rng.normal() as f32).collect();
        let full = Embeddings::new(dim, emb.clone()).unwrap();
        let cfg = TrackerConfig {
            appearance_gate: 0.2,
            det_thresh: 0.3,
            ..Default::default()
        };
        let aug = EdgeAugment {
            rounds: 6,
            jitter: 0.02,
            ..Default::default()
        };
        let (range, seed) = ((5, 75), 3);
        let mask = rounds_used_detections(&dets, range, (w, h), &cfg, &aug, &mut Rng::new(seed));
        let clean = crate::pipeline::used_detections(&dets, range.0, range.1, Some((w, h)), &cfg);
        // Jitter lets some border boxes in that pass in no unjittered frame, and the mask leaves
        // out the nested, low-scored and outside boxes.
        assert!(clean.iter().zip(&mask).all(|(c, m)| !c || *m));
        assert!(mask.iter().zip(&clean).any(|(m, c)| *m && !c));
        let kept = mask.iter().filter(|&&m| m).count();
        assert!(kept < dets.len() * 9 / 10, "{kept} of {}", dets.len());
        // Rows outside the mask zeroed: every round comes out the same.
        let zeroed: Vec<f32> = emb
            .chunks(dim)
            .zip(&mask)
            .flat_map(|(r, &m)| r.iter().map(move |&x| if m { x } else { 0.0 }))
            .collect();
        let zeroed = Embeddings::new(dim, zeroed).unwrap();
        let rounds = |e: &Embeddings| {
            let mut rng = Rng::new(seed);
            (0..aug.rounds)
                .map(|r| {
                    let er = edge_round(
                        &dets,
                        Some(e),
                        None,
                        None,
                        &gt_rows,
                        range,
                        (w, h),
                        &cfg,
                        &aug,
                        &mut rng,
                        r,
                    );
                    (er.tracklets, er.edges, er.appearance)
                })
                .collect::<Vec<_>>()
        };
        let (a, b) = (rounds(&full), rounds(&zeroed));
        assert!(a.iter().map(|r| r.0.len()).sum::<usize>() > 6 * aug.rounds);
        assert_eq!(a, b);
    }

    #[test]
    fn broken_track_gives_a_same_edge_and_a_false_positive_a_different_one() {
        let g = gt(7, 1..=60, 100.0);
        // Object 7 detected in frames 1..=20 and 26..=60 (a gap), plus a false positive near its path.
        let mut dets: Vec<Detection> = g
            .iter()
            .filter(|r| r.frame <= 20 || r.frame >= 26)
            .map(det)
            .collect();
        for f in 22..=30u32 {
            dets.push(Detection {
                frame: f,
                bbox: BBox::new(100.0 + 2.0 * f as f64 + 60.0, 100.0, 40.0, 100.0),
                score: 1.0,
            });
        }
        let cfg = TrackerConfig {
            search_radius: 3.0,
            ..Default::default()
        };
        let mut rng = Rng::new(1);
        let r = edge_round(
            &dets,
            None,
            None,
            None,
            &g,
            (1, 60),
            (1920.0, 1080.0),
            &cfg,
            &EdgeAugment::default(),
            &mut rng,
            0,
        );
        assert_eq!(r.features.len(), 3);
        let labels: Vec<u8> = r.edges.iter().map(|e| e.2).collect();
        assert!(labels.contains(&0), "{:?}", r.edges);
        assert!(labels.contains(&1), "{:?}", r.edges);
        let pool = EdgePool::new(vec![r]);
        let (s, d) = pool.counts();
        assert_eq!(s, 1);
        assert!(d >= 1);
        let mut b = WindowBatch::new(4, 64);
        assert!(pool.push(0, &mut rng, false, &mut b));
        assert_eq!(b.labels, vec![0]);
    }

    #[test]
    fn image_camera_motion_links_a_shaking_view_from_the_window_start() {
        use tnt_geom::PairMotion;
        // The camera shakes 30 px right then left: frame f's image is shifted by o(f) = 30 px for
        // even f. A person standing still in the scene jumps out of IoU range at every frame.
        let steps: Vec<PairMotion> = (0..59)
            .map(|k| PairMotion::translation(if k % 2 == 0 { 30.0 } else { -30.0 }, 0.0))
            .collect();
        let g: Vec<GtRecord> = (1..=60u32)
            .map(|f| GtRecord {
                frame: f,
                id: 3,
                bbox: BBox::new(
                    500.0 + if f % 2 == 0 { 30.0 } else { 0.0 },
                    100.0,
                    40.0,
                    100.0,
                ),
                mark: 1.0,
                class: tnt_mot::records::PEDESTRIAN,
                visibility: 1.0,
            })
            .collect();
        let dets: Vec<Detection> = g.iter().map(det).collect();
        let cfg = TrackerConfig::default();
        let round = |camera: Option<&[PairMotion]>| {
            let mut rng = Rng::new(1);
            edge_round(
                &dets,
                None,
                None,
                camera,
                &g,
                (12, 60),
                (1920.0, 1080.0),
                &cfg,
                &EdgeAugment::default(),
                &mut rng,
                0,
            )
        };
        // Frames 12..=60 (49 frames) in one tracklet: the steps are read from frame 12 on.
        let with = round(Some(&steps));
        assert_eq!(with.tracklets.len(), 1);
        assert_eq!(with.tracklets[0].len(), 49);
        // Without the camera the person falls apart into one-frame tracklets.
        let without = round(None);
        assert!(without.tracklets.len() > 1);
        assert!(without.tracklets.iter().all(|t| t.len() == 1));
        // Steps read from the sequence's first frame instead would be off by one: no long tracklet.
        let late = round(Some(&steps[1..]));
        assert!(late.tracklets.iter().all(|t| t.len() < 49));
    }

    #[test]
    fn identity_rules() {
        assert_eq!(
            edge_label(Identity::Object(1), Identity::Object(1)),
            Some(0)
        );
        assert_eq!(
            edge_label(Identity::Object(1), Identity::Object(2)),
            Some(1)
        );
        assert_eq!(
            edge_label(Identity::Object(1), Identity::Background),
            Some(1)
        );
        assert_eq!(edge_label(Identity::Unknown, Identity::Object(2)), None);
    }
}
