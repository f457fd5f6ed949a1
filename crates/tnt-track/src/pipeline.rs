//! One sequence, end to end: filter detections, link tracklets, build the graph, score every edge once,
//! cluster, and write trajectories.

use std::time::Instant;

use tnt_mot::{Detection, TrackRecord};

use crate::cluster::{cluster, ClusterStats};
use crate::config::TrackerConfig;
use crate::cost::EdgeScorer;
use crate::detections::prepare;
use crate::egomotion::{CameraPath, Compensated, EgoOptions};
use crate::graph::build;
use crate::motion::MotionModel;
use crate::tracklet::{generate, AppearanceSim, Tracklet};

/// Sizes and stage timings of one run.
#[derive(Debug, Clone, Default)]
pub struct RunStats {
    /// Frames tracked.
    pub frames: u32,
    /// Detections kept after filtering.
    pub detections: usize,
    /// Tracklets.
    pub tracklets: usize,
    /// Graph edges scored.
    pub edges: usize,
    /// Output trajectories.
    pub trajectories: usize,
    /// Clustering statistics.
    pub clustering: ClusterStats,
    /// Seconds in tracklet generation.
    pub t_tracklets: f64,
    /// Seconds building the graph.
    pub t_graph: f64,
    /// Seconds scoring edges.
    pub t_costs: f64,
    /// Seconds clustering.
    pub t_cluster: f64,
}

/// Inputs that stay fixed for one sequence.
pub struct Sequence<'a> {
    /// All detections of the sequence (original frame numbers).
    pub detections: &'a [Detection],
    /// First frame to track (1-based, original numbering).
    pub first: u32,
    /// Last frame to track.
    pub last: u32,
    /// Image size, for clipping and for normalising TrackletNet features (1920x1080 assumed when absent).
    pub image: Option<(f64, f64)>,
}

/// The result of tracking one sequence.
pub struct TrackOutput {
    /// Output boxes in the original frame numbering, trajectory by trajectory (`write_tracks` sorts them).
    pub records: Vec<TrackRecord>,
    /// The tracklets (frames renumbered from 1 at `first`).
    pub tracklets: Vec<Tracklet>,
    /// Sizes and timings.
    pub stats: RunStats,
}

/// Detections of frames `first..=last`, renumbered so that `first` becomes frame 1.
pub fn local_detections(dets: &[Detection], first: u32, last: u32) -> Vec<Detection> {
    dets.iter()
        .filter(|d| d.frame >= first && d.frame <= last)
        .map(|d| Detection {
            frame: d.frame - (first - 1),
            ..*d
        })
        .collect()
}

/// What the tracklet stage produces.
pub struct TrackletStage {
    /// Detections kept after filtering.
    pub detections: usize,
    /// Tracklets, in image coordinates.
    pub tracklets: Vec<Tracklet>,
    /// The camera path (the identity unless `ego_motion` found the camera moving).
    pub path: CameraPath,
}

/// The tracklet stage on renumbered detections of frames `1..=len`: filtering, frame-to-frame
/// linking and, with `cfg.ego_motion`, camera motion estimated from a first pass followed by a
/// second pass that predicts in the stabilised frame (and a re-estimate from its better tracklets).
pub fn tracklet_stage(
    local: &[Detection],
    len: u32,
    image: Option<(f64, f64)>,
    cfg: &TrackerConfig,
    motion: &dyn MotionModel,
    appearance: &dyn AppearanceSim,
) -> TrackletStage {
    let (dets, off) = prepare(local, len, cfg.det_thresh, cfg.merge_iou, image);
    let mut tracklets = generate(&dets, &off, len, motion, appearance, cfg);
    let mut path = CameraPath::identity(len);
    if cfg.ego_motion {
        let ego = EgoOptions::from_config(cfg);
        let first = CameraPath::estimate(&tracklets, len, &ego);
        if !first.is_identity() {
            let comp = Compensated {
                inner: motion,
                path: &first,
            };
            tracklets = generate(&dets, &off, len, &comp, appearance, cfg);
            path = CameraPath::estimate(&tracklets, len, &ego);
        }
    }
    TrackletStage {
        detections: dets.len(),
        tracklets,
        path,
    }
}

/// Tracks frames `first..=last` of a sequence as if it began at `first`.
pub fn track(
    seq: &Sequence,
    cfg: &TrackerConfig,
    scorer: &dyn EdgeScorer,
    motion: &dyn MotionModel,
    appearance: &dyn AppearanceSim,
) -> Result<TrackOutput, String> {
    let len = seq.last + 1 - seq.first;
    let shift = seq.first - 1;
    let local = local_detections(seq.detections, seq.first, seq.last);
    let mut stats = RunStats {
        frames: len,
        ..Default::default()
    };
    let t0 = Instant::now();
    let stage = tracklet_stage(&local, len, seq.image, cfg, motion, appearance);
    stats.detections = stage.detections;
    stats.tracklets = stage.tracklets.len();
    let (tracklets, path) = (stage.tracklets, stage.path);
    let work = path.working(&tracklets);
    let work: &[Tracklet] = &work;
    let t1 = Instant::now();
    let graph = build(work, cfg);
    stats.edges = graph.edges.len();
    let t2 = Instant::now();
    let mut costs = scorer.costs(work, &graph, seq.image.unwrap_or((1920.0, 1080.0)))?;
    if cfg.edge_offset != 0.0 {
        costs.iter_mut().for_each(|c| *c += cfg.edge_offset);
    }
    let t3 = Instant::now();
    let (clusters, cstats) = cluster(work, &graph, &costs, cfg);
    let t4 = Instant::now();
    let mut records = crate::trajectory::trajectories(work, &clusters, cfg, shift);
    if !path.is_identity() {
        for r in &mut records {
            r.bbox = path.to_image(r.frame - shift, &r.bbox);
        }
    }
    stats.trajectories = clusters.len();
    stats.clustering = cstats;
    stats.t_tracklets = (t1 - t0).as_secs_f64();
    stats.t_graph = (t2 - t1).as_secs_f64();
    stats.t_costs = (t3 - t2).as_secs_f64();
    stats.t_cluster = (t4 - t3).as_secs_f64();
    Ok(TrackOutput {
        records,
        tracklets,
        stats,
    })
}
