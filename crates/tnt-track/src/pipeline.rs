//! One sequence, end to end: filter detections, link tracklets, build the graph, score every edge once,
//! cluster, and write trajectories.

use std::time::Instant;

use tnt_mot::{Detection, TrackRecord};

use crate::appearance::{
    app_features, stacked_cost, track_appearance, Embeddings, TrackAppearance,
};
use crate::camera::{camera_moves, stabilised_path, CameraModel, MotionMode};
use crate::cluster::{join, ClusterStats};
use crate::config::{AppStack, Linking, TrackerConfig};
use crate::cost::EdgeScorer;
use crate::detections::prepare;
use crate::egomotion::{CameraPath, Compensated, EgoOptions};
use crate::error::TrackError;
use crate::graph::build;
use crate::linear::LinearModel;
use crate::motion::{ConstantVelocity, MotionModel};
use crate::tracklet::{generate, AppearanceSim, NoAppearance, Tracklet};
use tnt_geom::predict::EpipolarOptions;
use tnt_geom::PairMotion;

/// The frame size assumed when `seqinfo.ini` gives none (for normalising features and the camera path).
pub const ASSUMED_IMAGE: (f64, f64) = (1920.0, 1080.0);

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
    /// Where camera-motion compensation came from.
    pub camera: CameraSource,
}

impl RunStats {
    /// Adds the sizes and timings of another window of the same sequence (the frame count stays:
    /// it is the whole run's). The camera source is the strongest of the two: frames, then
    /// tracklets, then static.
    fn add_window(&mut self, b: &RunStats) {
        self.detections += b.detections;
        self.tracklets += b.tracklets;
        self.edges += b.edges;
        self.trajectories += b.trajectories;
        let (c, d) = (&mut self.clustering, &b.clustering);
        c.passes = c.passes.max(d.passes);
        c.splits += d.splits;
        c.assigns += d.assigns;
        c.merges += d.merges;
        c.switches += d.switches;
        c.breaks += d.breaks;
        c.cost += d.cost;
        self.t_tracklets += b.t_tracklets;
        self.t_graph += b.t_graph;
        self.t_costs += b.t_costs;
        self.t_cluster += b.t_cluster;
        self.camera = match (self.camera, b.camera) {
            (CameraSource::Frames, _) | (_, CameraSource::Frames) => CameraSource::Frames,
            (CameraSource::Tracklets, _) | (_, CameraSource::Tracklets) => CameraSource::Tracklets,
            _ => CameraSource::Static,
        };
    }
}

/// Where a sequence's camera-motion compensation came from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum CameraSource {
    /// None: a static camera, no frames and `ego_motion` off, or `motion = "velocity"`.
    #[default]
    Static,
    /// The frame images (feature matches, homographies, F).
    Frames,
    /// The tracklets themselves (`ego_motion`).
    Tracklets,
}

impl CameraSource {
    /// A short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            CameraSource::Static => "static",
            CameraSource::Frames => "frames",
            CameraSource::Tracklets => "tracklets",
        }
    }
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
    /// One appearance embedding per entry of `detections`, when the sequence has images.
    pub embeddings: Option<&'a Embeddings>,
    /// Camera motion from the frames: entry `k` is original frame `k + 1` to `k + 2`.
    pub camera: Option<&'a [PairMotion]>,
}

/// The result of tracking one sequence.
pub struct TrackOutput {
    /// Output boxes in the original frame numbering, trajectory by trajectory (`write_tracks` sorts them).
    pub records: Vec<TrackRecord>,
    /// The first tracked frame, in the sequence's numbering (frame 1 of `tracklets`).
    pub first: u32,
    /// The tracklets (frames renumbered from 1 at `first`).
    pub tracklets: Vec<Tracklet>,
    /// The tracklet graph's edges (indices into `tracklets`).
    pub edges: Vec<(usize, usize)>,
    /// The cost of every edge, in the order of `edges`.
    pub costs: Vec<f64>,
    /// The tracklets of every trajectory, in the order the trajectories were built.
    pub clusters: Vec<Vec<usize>>,
    /// Sizes and timings.
    pub stats: RunStats,
}

impl TrackOutput {
    /// The tracklet graph as text, in the sequence's frame numbering: `T tracklet frame x y w h`
    /// per tracklet box, `E tracklet tracklet cost` per edge and `C trajectory tracklet...` per
    /// trajectory (the chosen links), after a `#` header line.
    pub fn graph_text(&self) -> String {
        use std::fmt::Write as _;
        let shift = self.first - 1;
        let mut o = String::from(
            "# tnt tracklet graph: T tracklet frame x y w h | E tracklet tracklet cost | C trajectory tracklets\n",
        );
        for (k, t) in self.tracklets.iter().enumerate() {
            for (f, b) in (t.start + shift..).zip(&t.boxes) {
                let _ = writeln!(o, "T {k} {f} {:.2} {:.2} {:.2} {:.2}", b.x, b.y, b.w, b.h);
            }
        }
        for (&(i, j), c) in self.edges.iter().zip(&self.costs) {
            let _ = writeln!(o, "E {i} {j} {c:.6}");
        }
        for (k, c) in self.clusters.iter().enumerate() {
            let _ = write!(o, "C {k}");
            for t in c {
                let _ = write!(o, " {t}");
            }
            o.push('\n');
        }
        o
    }
}

/// Detections of frames `first..=last`, renumbered so that `first` becomes frame 1, with each one's
/// index into `dets` (for its embedding).
pub fn local_window(dets: &[Detection], first: u32, last: u32) -> (Vec<usize>, Vec<Detection>) {
    dets.iter()
        .enumerate()
        .filter(|(_, d)| d.frame >= first && d.frame <= last)
        .map(|(i, d)| {
            let local = Detection {
                frame: d.frame - (first - 1),
                ..*d
            };
            (i, local)
        })
        .unzip()
}

/// Which of `dets` the tracker reads the embeddings of when it tracks frames `first..=last` with
/// `cfg` (image size `image`, as in [`Sequence`]): the detections of those frames that pass
/// [`prepare`]'s filtering (score threshold, containment suppression, clipping), which works frame
/// by frame, so the windows [`track`] splits the frames into keep the same ones. No other
/// detection's embedding is looked at, so only these need computing.
pub fn used_detections(
    dets: &[Detection],
    first: u32,
    last: u32,
    image: Option<(f64, f64)>,
    cfg: &TrackerConfig,
) -> Vec<bool> {
    let mut used = vec![false; dets.len()];
    if first > last {
        return used;
    }
    let (idx, local) = local_window(dets, first, last);
    let (kept, _) = prepare(
        &local,
        last + 1 - first,
        cfg.det_thresh,
        cfg.merge_iou,
        image,
    );
    for d in kept {
        used[idx[d.source]] = true;
    }
    used
}

/// Replaces each edge's location cost by the appearance model's stacked cost (the edge's first
/// tracklet is the one that ends first).
pub fn stack_appearance(
    tracklets: &[Tracklet],
    graph: &crate::graph::Graph,
    emb: &Embeddings,
    model: &LinearModel,
    costs: &mut [f64],
) {
    use rayon::prelude::*;
    let app: Vec<TrackAppearance> = tracklets
        .par_iter()
        .map(|t| track_appearance(t, emb))
        .collect();
    costs.par_iter_mut().zip(&graph.edges).for_each(|(c, &e)| {
        let (a, b) = crate::graph::window_order(tracklets, e);
        *c = stacked_cost(model, *c, app_features(&app[a], &app[b]));
    });
}

/// What the tracklet stage produces.
pub struct TrackletStage {
    /// Detections kept after filtering.
    pub detections: usize,
    /// Tracklets, in image coordinates.
    pub tracklets: Vec<Tracklet>,
    /// The camera path (the identity unless `ego_motion` found the camera moving).
    pub path: CameraPath,
    /// Where the compensation came from.
    pub source: CameraSource,
}

/// The tracklet stage on renumbered detections of frames `1..=len`: filtering, frame-to-frame
/// linking and camera motion. With image-based `camera` steps (`camera[k]`: local frame `k + 1` to
/// `k + 2`) and `cfg.motion` other than `velocity`, prediction is compensated by them and the
/// stabilised frame comes from their homographies; otherwise, with `cfg.ego_motion` and `cfg.motion`
/// other than `velocity`, camera motion
/// is estimated from a first pass of tracklets, followed by a second pass that predicts in the
/// stabilised frame (and a re-estimate from its better tracklets).
pub fn tracklet_stage(
    local: &[Detection],
    len: u32,
    image: Option<(f64, f64)>,
    cfg: &TrackerConfig,
    motion: &dyn MotionModel,
    appearance: &dyn AppearanceSim,
    camera: Option<&[PairMotion]>,
) -> TrackletStage {
    let (dets, off) = prepare(local, len, cfg.det_thresh, cfg.merge_iou, image);
    if let (Some(steps), true) = (camera, cfg.motion != MotionMode::Velocity) {
        let model = CameraModel {
            steps,
            mode: cfg.motion,
            velocity: ConstantVelocity {
                frames: cfg.linear_pred_frames,
            },
            epipolar: EpipolarOptions::default(),
        };
        let tracklets = generate(&dets, &off, len, &model, appearance, cfg);
        let moves = camera_moves(steps);
        let path = if cfg.camera_stabilise && moves {
            stabilised_path(steps, len, image.unwrap_or(ASSUMED_IMAGE))
        } else {
            CameraPath::identity(len)
        };
        return TrackletStage {
            detections: dets.len(),
            tracklets,
            path,
            source: if moves {
                CameraSource::Frames
            } else {
                CameraSource::Static
            },
        };
    }
    let mut tracklets = generate(&dets, &off, len, motion, appearance, cfg);
    let mut path = CameraPath::identity(len);
    if cfg.ego_motion && cfg.motion != MotionMode::Velocity {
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
    let source = if path.is_identity() {
        CameraSource::Static
    } else {
        CameraSource::Tracklets
    };
    TrackletStage {
        detections: dets.len(),
        tracklets,
        path,
        source,
    }
}

/// The image-based steps of the window of frames `first..=last` of a sequence whose steps are
/// `steps` (`steps[k]`: frame `k + 1` to `k + 2`), renumbered like the window's frames: only the
/// steps between its own frames, so that nothing outside the window (a camera that moves only
/// later, say) changes how it is tracked.
pub fn window_steps(steps: &[PairMotion], first: u32, last: u32) -> &[PairMotion] {
    let a = (first.saturating_sub(1) as usize).min(steps.len());
    let b = (last.saturating_sub(1) as usize).clamp(a, steps.len());
    &steps[a..b]
}

/// Tracks frames `first..=last` of a sequence as if it began at `first`. With embeddings in `seq`,
/// frame-to-frame links are gated by `cfg.appearance_gate`, and `app_model` (if given) stacks
/// appearance similarities on the scorer's edge costs.
///
/// Stretches of frames without detections that no link, reunion, end extension or hold can span
/// ([`segments`]) split the frames into windows that are tracked one by one, so that memory
/// follows the detections, not the frame count. Each window gets its own camera path.
pub fn track(
    seq: &Sequence,
    cfg: &TrackerConfig,
    scorer: &dyn EdgeScorer,
    motion: &dyn MotionModel,
    app_model: Option<&LinearModel>,
) -> Result<TrackOutput, TrackError> {
    cfg.validate()?;
    if let Some(e) = seq.embeddings {
        if e.len() != seq.detections.len() {
            return Err(TrackError::EmbeddingCount {
                embeddings: e.len(),
                detections: seq.detections.len(),
            });
        }
    }
    let windows = segments(seq.detections, seq.first, seq.last, cfg);
    if windows.len() <= 1 {
        return track_window(seq, cfg, scorer, motion, app_model);
    }
    let mut out = TrackOutput {
        records: Vec::new(),
        first: seq.first,
        tracklets: Vec::new(),
        edges: Vec::new(),
        costs: Vec::new(),
        clusters: Vec::new(),
        stats: RunStats {
            frames: seq.last + 1 - seq.first,
            ..Default::default()
        },
    };
    let mut next_id = 0;
    for ((first, last), idx) in window_members(seq.detections, windows) {
        let dets: Vec<Detection> = idx.iter().map(|&i| seq.detections[i]).collect();
        let emb = seq.embeddings.map(|e| e.select(&idx));
        let part = track_window(
            &Sequence {
                detections: &dets,
                first,
                last,
                embeddings: emb.as_ref(),
                ..*seq
            },
            cfg,
            scorer,
            motion,
            app_model,
        )?;
        let tracklets = out.tracklets.len();
        let ids = part.records.iter().map(|r| r.id).max().unwrap_or(0);
        out.records
            .extend(part.records.into_iter().map(|r| TrackRecord {
                id: r.id + next_id,
                ..r
            }));
        next_id += ids;
        let shift = first - seq.first;
        out.tracklets
            .extend(part.tracklets.into_iter().map(|t| Tracklet {
                start: t.start + shift,
                ..t
            }));
        out.edges.extend(
            part.edges
                .iter()
                .map(|&(i, j)| (i + tracklets, j + tracklets)),
        );
        out.costs.extend(part.costs);
        out.clusters.extend(
            part.clusters
                .into_iter()
                .map(|c| c.into_iter().map(|k| k + tracklets).collect()),
        );
        out.stats.add_window(&part.stats);
    }
    Ok(out)
}

/// Each window with the indices of its detections (into `dets`), in one pass: the windows are
/// sorted and disjoint, so a detection's window is the last one starting at or before its frame.
fn window_members(dets: &[Detection], windows: Vec<(u32, u32)>) -> Vec<((u32, u32), Vec<usize>)> {
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); windows.len()];
    for (i, d) in dets.iter().enumerate() {
        let w = windows.partition_point(|&(a, _)| a <= d.frame);
        if w > 0 && d.frame <= windows[w - 1].1 {
            members[w - 1].push(i);
        }
    }
    windows.into_iter().zip(members).collect()
}

/// Which of `seq.detections` the tracker's output depends on the embeddings of, when [`track`]
/// runs on `seq` with the same `cfg`, `scorer`, `motion` and `app_model` (`seq.embeddings` is not
/// read). With `appearance_gate` on, every detection [`used_detections`] names (the gate compares
/// candidate matches frame to frame). Otherwise embeddings enter only the edge costs, and neither
/// the tracklets nor the graph depend on them, so only tracklets with a graph edge count: every
/// box of theirs when the scorer reads appearance rows (TrackletNet with appearance), else the
/// boxes the stacked cosines read ([`read_positions`](crate::appearance::read_positions)), and
/// none when nothing reads embeddings. This runs the tracklet and graph stages once more, without
/// embeddings (milliseconds), so that only those rows need computing. Fails, as [`track`] does,
/// when `cfg` is invalid.
pub fn read_embeddings(
    seq: &Sequence,
    cfg: &TrackerConfig,
    scorer: &dyn EdgeScorer,
    motion: &dyn MotionModel,
    app_model: Option<&LinearModel>,
) -> Result<Vec<bool>, TrackError> {
    cfg.validate()?;
    if cfg.appearance_gate > 0.0 {
        return Ok(used_detections(
            seq.detections,
            seq.first,
            seq.last,
            seq.image,
            cfg,
        ));
    }
    let rows = scorer.reads_appearance(true);
    let cosines = app_model.is_some() && stacks(cfg, scorer, true);
    let mut read = vec![false; seq.detections.len()];
    if seq.first > seq.last || !(rows || cosines) {
        return Ok(read);
    }
    let windows = segments(seq.detections, seq.first, seq.last, cfg);
    for ((first, last), idx) in window_members(seq.detections, windows) {
        let dets: Vec<Detection> = idx.iter().map(|&i| seq.detections[i]).collect();
        let (local_idx, local) = local_window(&dets, first, last);
        let camera = seq.camera.map(|c| window_steps(c, first, last));
        let len = last + 1 - first;
        let stage = tracklet_stage(&local, len, seq.image, cfg, motion, &NoAppearance, camera);
        let work = stage.path.working(&stage.tracklets);
        let graph = build(&work, cfg);
        let mut has_edge = vec![false; work.len()];
        for &(i, j) in &graph.edges {
            has_edge[i] = true;
            has_edge[j] = true;
        }
        for (t, _) in work.iter().zip(has_edge).filter(|(_, e)| *e) {
            let n = t.sources.len();
            let positions = if rows {
                (0..n).collect()
            } else {
                crate::appearance::read_positions(n)
            };
            for p in positions {
                read[idx[local_idx[t.sources[p]]]] = true;
            }
        }
    }
    Ok(read)
}

/// Windows of frames `first..=last` that can be tracked apart: a window ends where the next
/// detection lies more than `max(max_gap, reunite_gap) + 2 * max(extend, hold) + 1` frames after
/// the last one, a stretch that no link, reunion, end extension or hold crosses. Each window runs
/// from its first detection to its last, widened by `max(extend, hold)` frames on each side
/// within `first..=last`; the first starts at `first` and the last ends at `last`. One window
/// when the detections leave no such stretch (or there are none).
pub fn segments(dets: &[Detection], first: u32, last: u32, cfg: &TrackerConfig) -> Vec<(u32, u32)> {
    let mut frames: Vec<u32> = dets
        .iter()
        .map(|d| d.frame)
        .filter(|f| (first..=last).contains(f))
        .collect();
    frames.sort_unstable();
    frames.dedup();
    let margin = cfg.extend.max(cfg.hold);
    let span = cfg
        .max_gap
        .max(cfg.reunite_gap)
        .saturating_add(margin.saturating_mul(2))
        .saturating_add(1);
    let mut out = vec![(first, last)];
    for w in frames.windows(2) {
        if w[1] - w[0] > span {
            let cur = out.last_mut().expect("one window");
            cur.1 = w[0].saturating_add(margin).min(last);
            out.push((w[1].saturating_sub(margin).max(first), last));
        }
    }
    out
}

/// Whether an appearance model (when one is given) is stacked on `scorer`'s costs
/// (`cfg.app_stack`; `auto`: when the scorer does not read appearance itself).
fn stacks(cfg: &TrackerConfig, scorer: &dyn EdgeScorer, with_embeddings: bool) -> bool {
    match cfg.app_stack {
        AppStack::Auto => !scorer.reads_appearance(with_embeddings),
        AppStack::On => true,
        AppStack::Off => false,
    }
}

/// [`track`] on one window, whatever its empty stretches (`seq`'s embeddings, if any, already
/// checked: one per detection).
fn track_window(
    seq: &Sequence,
    cfg: &TrackerConfig,
    scorer: &dyn EdgeScorer,
    motion: &dyn MotionModel,
    app_model: Option<&LinearModel>,
) -> Result<TrackOutput, TrackError> {
    let len = seq.last + 1 - seq.first;
    let shift = seq.first - 1;
    let (idx, local) = local_window(seq.detections, seq.first, seq.last);
    let emb = seq.embeddings.map(|e| {
        let e = e.select(&idx);
        if cfg.appearance_noise > 0.0 {
            e.into_noisy(cfg.appearance_noise, &mut crate::rng::Rng::new(0))
        } else {
            e
        }
    });
    let appearance = crate::appearance::sim(emb.as_ref());
    let mut stats = RunStats {
        frames: len,
        ..Default::default()
    };
    let t0 = Instant::now();
    let camera = seq.camera.map(|c| window_steps(c, seq.first, seq.last));
    let stage = tracklet_stage(&local, len, seq.image, cfg, motion, appearance, camera);
    stats.detections = stage.detections;
    stats.tracklets = stage.tracklets.len();
    stats.camera = stage.source;
    let (tracklets, path) = (stage.tracklets, stage.path);
    let work = path.working(&tracklets);
    let work: &[Tracklet] = &work;
    let t1 = Instant::now();
    let graph = build(work, cfg);
    stats.edges = graph.edges.len();
    let t2 = Instant::now();
    let mut costs = scorer.costs(
        work,
        &graph,
        seq.image.unwrap_or(ASSUMED_IMAGE),
        emb.as_ref(),
    )?;
    if let (Some(e), Some(m), true) = (&emb, app_model, stacks(cfg, scorer, emb.is_some())) {
        stack_appearance(work, &graph, e, m, &mut costs);
    }
    if cfg.edge_offset != 0.0 {
        costs.iter_mut().for_each(|c| *c += cfg.edge_offset);
    }
    let t3 = Instant::now();
    let (mut clusters, cstats) = join(work, &graph, &costs, cfg);
    if path.is_identity() && cfg.linking != Linking::None {
        let image = seq.image.unwrap_or(ASSUMED_IMAGE);
        clusters = crate::reunite::reunite(work, clusters, image, cfg);
    }
    let t4 = Instant::now();
    let mut records = crate::trajectory::trajectories(work, &clusters, cfg, shift, len);
    if !path.is_identity() {
        for r in &mut records {
            r.bbox = path.to_image(r.frame - shift, &r.bbox);
        }
    }
    if let (Some(image), true) = (seq.image, cfg.border_window > 0) {
        crate::trajectory::complete_at_border(&mut records, image, cfg.border_window);
    }
    if path.is_identity() && cfg.hold > 0 {
        let width = seq.image.unwrap_or(ASSUMED_IMAGE).0;
        records = crate::trajectory::hold_still(records, width, (1 + shift, len + shift), cfg);
    }
    stats.trajectories = clusters.len();
    stats.clustering = cstats;
    stats.t_tracklets = (t1 - t0).as_secs_f64();
    stats.t_graph = (t2 - t1).as_secs_f64();
    stats.t_costs = (t3 - t2).as_secs_f64();
    stats.t_cluster = (t4 - t3).as_secs_f64();
    Ok(TrackOutput {
        records,
        first: seq.first,
        tracklets,
        edges: graph.edges,
        costs,
        clusters,
        stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use tnt_mot::BBox;

    fn at(frames: &[u32]) -> Vec<Detection> {
        frames
            .iter()
            .map(|&frame| Detection {
                frame,
                bbox: BBox::new(0.0, 0.0, 10.0, 20.0),
                score: 1.0,
            })
            .collect()
    }

    /// Two sets of random embedding rows, to mix row by row.
    struct Mixer {
        dim: usize,
        base: Vec<f32>,
        other: Vec<f32>,
    }

    impl Mixer {
        fn new(n: usize, dim: usize, seed: u64) -> Mixer {
            let mut rng = crate::rng::Rng::new(seed);
            let mut random = || -> Vec<f32> { (0..n * dim).map(|_| rng.normal() as f32).collect() };
            let base = random();
            let other = random();
            Mixer { dim, base, other }
        }

        /// Row i from the first set where `keep(i)`, else from the second.
        fn mix(&self, keep: &dyn Fn(usize) -> bool) -> crate::appearance::Embeddings {
            let d = self.dim;
            let mut v = self.base.clone();
            for i in (0..v.len() / d).filter(|&i| !keep(i)) {
                v[i * d..(i + 1) * d].copy_from_slice(&self.other[i * d..(i + 1) * d]);
            }
            crate::appearance::Embeddings::new(d, v).unwrap()
        }
    }

    /// A scorer that says it reads appearance rows (as TrackletNet with appearance does).
    struct RowsScorer<'a>(&'a dyn EdgeScorer);

    impl EdgeScorer for RowsScorer<'_> {
        fn costs(
            &self,
            tracklets: &[Tracklet],
            graph: &crate::graph::Graph,
            image: (f64, f64),
            emb: Option<&crate::appearance::Embeddings>,
        ) -> Result<Vec<f64>, TrackError> {
            self.0.costs(tracklets, graph, image, emb)
        }

        fn reads_appearance(&self, with_embeddings: bool) -> bool {
            with_embeddings
        }
    }

    /// An appearance model that weighs both cosines strongly.
    fn stacking_model() -> LinearModel {
        LinearModel {
            mean: vec![0.0; 3],
            std: vec![1.0; 3],
            weights: vec![1.0, 3.0, 3.0],
            bias: 0.0,
            jitter_power: 0.0,
        }
    }

    #[test]
    fn the_output_depends_only_on_the_embeddings_read_embeddings_names() {
        use crate::appearance::Embeddings;
        use crate::synthetic::{generate, SceneSpec};
        let scene = generate(&SceneSpec {
            frames: 200,
            objects: 12,
            ..Default::default()
        });
        // The scene twice, 800 frames apart, so that `track` splits the frames into two windows.
        let mut dets = scene.dets.clone();
        dets.extend(scene.dets.iter().map(|d| Detection {
            frame: d.frame + 800,
            ..*d
        }));
        let cfg = TrackerConfig::default();
        let (first, last) = (1, 1000);
        assert_eq!(segments(&dets, first, last, &cfg).len(), 2);
        let image = Some((1280.0, 720.0));
        let motion = crate::motion::ConstantVelocity { frames: 5 };
        let plain = Sequence {
            detections: &dets,
            first,
            last,
            image,
            embeddings: None,
            camera: None,
        };
        let scorer = crate::cost::MotionCost { cfg: cfg.clone() };
        let app_model = stacking_model();
        let read = read_embeddings(&plain, &cfg, &scorer, &motion, Some(&app_model)).unwrap();
        let rows = read_embeddings(&plain, &cfg, &RowsScorer(&scorer), &motion, None).unwrap();
        let used = used_detections(&dets, first, last, image, &cfg);
        let count = |m: &[bool]| m.iter().filter(|&&b| b).count();
        // Stacked cosines read a subset of the boxes TrackletNet's rows would (fewer: some
        // tracklets are longer than MEAN_BOXES + 2 * END_BOXES), and those a subset of the
        // filtered detections.
        assert!(read.iter().zip(&rows).all(|(&r, &a)| !r || a));
        assert!(rows.iter().zip(&used).all(|(&r, &u)| !r || u));
        assert!(
            count(&read) < count(&rows) && count(&rows) <= count(&used),
            "{} / {} / {} rows",
            count(&read),
            count(&rows),
            count(&used)
        );
        // With the gate on, every filtered detection is read.
        let gated = TrackerConfig {
            appearance_gate: 0.1,
            ..cfg.clone()
        };
        assert_eq!(
            read_embeddings(&plain, &gated, &scorer, &motion, Some(&app_model)).unwrap(),
            used
        );
        // An invalid setting is an error, as in `track`.
        let bad = TrackerConfig {
            appearance_gate: 5.0,
            ..cfg.clone()
        };
        assert!(read_embeddings(&plain, &bad, &scorer, &motion, None).is_err());
        // Nothing reads embeddings without an appearance model, or with stacking off.
        let off = TrackerConfig {
            app_stack: AppStack::Off,
            ..cfg.clone()
        };
        for (c, m) in [(&cfg, None), (&off, Some(&app_model))] {
            assert!(read_embeddings(&plain, c, &scorer, &motion, m)
                .unwrap()
                .iter()
                .all(|&r| !r));
        }

        let mixer = Mixer::new(dets.len(), 8, 5);
        let run = |emb: &Embeddings| {
            let seq = Sequence {
                embeddings: Some(emb),
                ..plain
            };
            let out = track(&seq, &cfg, &scorer, &motion, Some(&app_model)).unwrap();
            (out.records, out.costs)
        };
        let all = run(&mixer.mix(&|_| true));
        // Other values in the unread rows change nothing, not even an edge cost...
        assert_eq!(all, run(&mixer.mix(&|i| read[i])));
        // ...while other values in the read rows change the costs.
        assert_ne!(all.1, run(&mixer.mix(&|i| !read[i])).1);
    }

    #[test]
    fn only_the_used_detections_embeddings_are_read() {
        use crate::appearance::Embeddings;
        use crate::synthetic::{generate, SceneSpec};
        let scene = generate(&SceneSpec {
            frames: 300,
            objects: 20,
            ..Default::default()
        });
        let mut dets = scene.dets.clone();
        // Detections the filtering drops: low scores, boxes inside others, boxes off the image.
        let extra: Vec<Detection> = dets
            .iter()
            .step_by(7)
            .enumerate()
            .map(|(k, d)| match k % 3 {
                0 => Detection { score: 0.1, ..*d },
                1 => Detection {
                    bbox: BBox::new(
                        d.bbox.x + 2.0,
                        d.bbox.y + 2.0,
                        d.bbox.w * 0.6,
                        d.bbox.h * 0.6,
                    ),
                    score: d.score * 0.5,
                    ..*d
                },
                _ => Detection {
                    bbox: BBox::new(5000.0, 100.0, 40.0, 90.0),
                    ..*d
                },
            })
            .collect();
        dets.extend(extra);
        let cfg = TrackerConfig {
            det_thresh: 0.3,
            appearance_gate: 0.1,
            ..TrackerConfig::default()
        };
        let image = Some((1280.0, 720.0));
        let (first, last) = (51, 250);
        let used = used_detections(&dets, first, last, image, &cfg);
        let in_window = |d: &Detection| (first..=last).contains(&d.frame);
        assert!(dets.iter().zip(&used).all(|(d, &u)| !u || in_window(d)));
        let dropped = dets
            .iter()
            .zip(&used)
            .filter(|(d, &u)| in_window(d) && !u)
            .count();
        assert!(
            dropped > 100,
            "{dropped} detections of the window filtered out"
        );

        let mixer = Mixer::new(dets.len(), 16, 3);
        let app_model = stacking_model();
        let scorer = crate::cost::MotionCost { cfg: cfg.clone() };
        let motion = crate::motion::ConstantVelocity { frames: 5 };
        let run = |emb: &Embeddings| {
            track(
                &Sequence {
                    detections: &dets,
                    first,
                    last,
                    image,
                    embeddings: Some(emb),
                    camera: None,
                },
                &cfg,
                &scorer,
                &motion,
                Some(&app_model),
            )
            .unwrap()
            .records
        };
        let all = run(&mixer.mix(&|_| true));
        // Other values in the rows that are not used change nothing...
        assert_eq!(all, run(&mixer.mix(&|i| used[i])));
        // ...while other values in the used rows change the result.
        assert_ne!(all, run(&mixer.mix(&|i| !used[i])));
    }

    #[test]
    fn a_window_sees_only_the_camera_steps_between_its_own_frames() {
        // Steps of a 10-frame sequence: frame 1 -> 2 is steps[0], ..., frame 9 -> 10 is steps[8].
        let steps: Vec<PairMotion> = (0..9)
            .map(|k| PairMotion::translation(k as f64, 0.0))
            .collect();
        let dx = |s: &[PairMotion]| -> Vec<f64> { s.iter().map(|m| m.h[(0, 2)]).collect() };
        // Frames 3..=6: the steps 3 -> 4, 4 -> 5 and 5 -> 6.
        assert_eq!(dx(window_steps(&steps, 3, 6)), vec![2.0, 3.0, 4.0]);
        assert_eq!(dx(window_steps(&steps, 1, 10)).len(), 9);
        assert!(window_steps(&steps, 7, 7).is_empty());
        assert!(window_steps(&steps, 12, 15).is_empty());
        // A static first half is tracked as static even if the camera moves after it.
        let still = PairMotion {
            kind: tnt_geom::MotionKind::Static,
            ..PairMotion::translation(0.0, 0.0)
        };
        let mut later = vec![still; 9];
        later[7] = PairMotion::translation(5.0, 0.0);
        assert!(!crate::camera::camera_moves(window_steps(&later, 1, 5)));
        assert!(crate::camera::camera_moves(window_steps(&later, 1, 10)));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
        /// Whatever the detections (people walking in lines, clutter, boxes off the image or a
        /// pixel wide, scores from 0 to 1) and whichever joining, the run ends with trajectories
        /// whose boxes are finite, inside the tracked frames and one per identity a frame, and
        /// the same detections give the same output.
        #[test]
        fn any_detections_track_to_well_formed_trajectories(
            len in 1u32..90,
            walkers in proptest::collection::vec(
                (0.0f64..1300.0, 0.0f64..700.0, -8.0f64..8.0, -3.0f64..3.0, 20.0f64..300.0,
                 0u32..60, 1u32..60, 0u32..6),
                0..6,
            ),
            clutter in proptest::collection::vec(
                (1u32..90, -200.0f64..1500.0, -200.0f64..900.0, 0.5f64..500.0, 0.5f64..700.0,
                 0.0f64..1.0),
                0..120,
            ),
            kind in 0usize..5,
            image in proptest::bool::ANY,
        ) {
            let mut dets: Vec<Detection> = Vec::new();
            for &(x, y, vx, vy, h, start, span, skip) in &walkers {
                for k in 0..span {
                    let frame = start + k + 1;
                    // Every `skip`-th frame missed (none when 0): gaps for the linking.
                    if frame > len || (skip > 1 && k % skip == 0) {
                        continue;
                    }
                    let t = k as f64;
                    dets.push(Detection {
                        frame,
                        bbox: BBox::new(x + vx * t, y + vy * t, 0.4 * h, h),
                        score: 0.9,
                    });
                }
            }
            dets.extend(clutter.iter().filter(|c| c.0 <= len).map(|&(frame, x, y, w, h, score)| {
                Detection { frame, bbox: BBox::new(x, y, w, h), score }
            }));
            dets.sort_by_key(|d| d.frame);
            let base = TrackerConfig::default();
            let cfg = match kind {
                0 => base,
                1 => TrackerConfig { iou_thresh: 0.6, hold: 15, ..base },
                2 => TrackerConfig { linking: Linking::Search, ..base },
                3 => TrackerConfig { linking: Linking::LinksSearch, extend: 6, min_len: 1, ..base },
                _ => TrackerConfig { linking: Linking::None, smooth: 0, ..base },
            };
            let seq = Sequence {
                detections: &dets,
                first: 1,
                last: len,
                image: image.then_some((1280.0, 720.0)),
                embeddings: None,
                camera: None,
            };
            let motion = crate::motion::ConstantVelocity { frames: 5 };
            let linear = crate::linear::LinearCost {
                model: LinearModel {
                    mean: vec![0.0; crate::linear::N_FEATURES],
                    std: vec![1.0; crate::linear::N_FEATURES],
                    weights: (0..crate::linear::N_FEATURES)
                        .map(|k| if k % 3 == 0 { -1.0 } else { 0.2 })
                        .collect(),
                    bias: 1.0,
                    jitter_power: 0.5,
                },
                cfg: cfg.clone(),
            };
            let out = track(&seq, &cfg, &linear, &motion, None).unwrap();
            let mut keys = std::collections::HashSet::new();
            for r in &out.records {
                let b = r.bbox;
                proptest::prop_assert!((1..=len).contains(&r.frame), "frame {}", r.frame);
                proptest::prop_assert!(
                    [b.x, b.y, b.w, b.h, r.score].iter().all(|v| v.is_finite()) && b.w > 0.0 && b.h > 0.0,
                    "{r:?}"
                );
                proptest::prop_assert!(keys.insert((r.frame, r.id)), "two boxes of {} in frame {}", r.id, r.frame);
            }
            let again = track(&seq, &cfg, &linear, &motion, None).unwrap();
            proptest::prop_assert_eq!(&out.records, &again.records);
            let motion_cost = crate::cost::MotionCost { cfg: cfg.clone() };
            proptest::prop_assert!(track(&seq, &cfg, &motion_cost, &motion, None).is_ok());
        }
    }

    #[test]
    fn long_empty_stretches_split_the_frames_into_windows() {
        // max(max_gap 90, reunite_gap 450) + 2 x max(extend 2, hold 15) + 1 = 481.
        let cfg = TrackerConfig {
            hold: 15,
            ..TrackerConfig::default()
        };
        let dets = at(&[5, 3, 100, 581, 1100, 1101, 5000]);
        assert_eq!(
            segments(&dets, 1, 6000, &cfg),
            vec![(1, 596), (1085, 1116), (4985, 6000)]
        );
        // A stretch of exactly 481 frames does not split; frames outside the run do not count.
        assert_eq!(segments(&dets, 1, 1000, &cfg), vec![(1, 1000)]);
        assert_eq!(segments(&at(&[1, 482]), 1, 482, &cfg), vec![(1, 482)]);
        assert_eq!(
            segments(&at(&[1, 483]), 1, 483, &cfg),
            vec![(1, 16), (468, 483)]
        );
        assert_eq!(segments(&[], 7, 9, &cfg), vec![(7, 9)]);
    }
}
