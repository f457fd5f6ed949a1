//! Every tracker parameter, with the original TNT defaults, loadable from TOML and overridable as `key=value`.

use serde::{Deserialize, Serialize};

/// How frame-to-frame matches are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Matcher {
    /// Repeatedly take the global best IoU (the original code).
    Greedy,
    /// Optimal assignment (Hungarian).
    Hungarian,
}

/// Which edge cost the clustering uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CostKind {
    /// TrackletNet connectivity, log((1-p)/p) (the built-in appearance model when embeddings exist).
    Trackletnet,
    /// A hand-made motion cost (extrapolation error, size change, gap length).
    Motion,
    /// A logistic model over pair features, fitted by `tnt train --arch linear` on tracker edges.
    Linear,
}

/// When the appearance edge model (embedding cosines) is stacked on the edge costs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AppStack {
    /// When there are embeddings and the edge cost does not read appearance itself.
    Auto,
    /// Whenever there are embeddings (also on a TrackletNet that reads appearance rows).
    On,
    /// Never.
    Off,
}

/// How detection scores are brought to a common 0..1 scale before tracking.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScoreNorm {
    /// `rank` when any score of the file exceeds 1 (ACF-style scores), else `none`.
    Auto,
    /// Use the scores as they are.
    None,
    /// Replace each score by its rank quantile among the file's scores (0..1].
    Rank,
}

/// Which clustering moves are enabled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Moves {
    /// Assign, merge, split, switch and break.
    All,
    /// Assign only.
    Assign,
}

/// How tracklets are joined into trajectories.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Linking {
    /// One-to-one links of least total cost: each tracklet gets at most one successor and one
    /// predecessor among its negative-cost edges (an assignment problem, solved exactly).
    Links,
    /// The paper's greedy search with its five moves, from singletons (reference section 9).
    Search,
    /// The five-move search, started from the chains of `links`.
    LinksSearch,
    /// No linking: every tracklet is a trajectory of its own (for diagnostics).
    None,
}

/// Tracker configuration (the `[tracker]` of a TOML file). Defaults follow the original TNT code except
/// where a field's comment says it was tuned (on the MOT17 first halves only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerConfig {
    /// Score scale: `auto` (rank quantiles when a file's scores exceed 1), `none` or `rank`.
    /// `det_thresh` and `min_len_score` apply to the normalised scores.
    pub score_norm: ScoreNorm,
    /// After rank normalisation, scores at or below this quantile become 0 (so `det_thresh` drops
    /// them): the weakest part of a detector whose scores are not probabilities (0.3 tuned on the
    /// PETS09-S2L1 ACF first half).
    pub rank_floor: f64,
    /// Keep detections with score > this.
    pub det_thresh: f64,
    /// Containment suppression: drop the lower-scored box when intersection / area of either exceeds this (>= 1 disables).
    pub merge_iou: f64,
    /// Frame-to-frame association needs IoU >= this.
    pub iou_thresh: f64,
    /// A match with IoU below this (and >= `iou_thresh`) is dropped when another pairing of its
    /// track or detection has IoU >= `contest_iou`, so a weak match in a crowd ends the tracklet and
    /// the linking decides (<= `iou_thresh`, the default, disables it: 0.65 helped the MOT17 first
    /// halves but cost the PETS09 FRCNN first half 5 HOTA; docs/results.md, *Contested matches*).
    pub iou_sure: f64,
    /// Runner-up IoU that makes a weak match contested (see `iou_sure`).
    pub contest_iou: f64,
    /// Greedy (original) or Hungarian frame-to-frame matching.
    pub matcher: Matcher,
    /// Camera-motion compensation from the frames: `auto`, `epipolar`, `homography` or `velocity`
    /// (none; used whenever the sequence has no images).
    pub motion: crate::camera::MotionMode,
    /// With image-based camera motion, build the graph, edge costs and interpolation in the frame
    /// stabilised by the homographies (else in image coordinates).
    pub camera_stabilise: bool,
    /// Frames of history (besides the current one) for constant-velocity prediction.
    pub linear_pred_frames: usize,
    /// Minimum appearance cosine similarity for a frame-to-frame match (used when embeddings exist).
    pub appearance_gate: f64,
    /// When the appearance edge model is stacked on the edge costs (auto, on, off).
    pub app_stack: AppStack,
    /// Gaussian noise (standard deviation per embedding value, seed 0) added to the embeddings
    /// before tracking, for the paper's robustness experiment; 0 = off.
    pub appearance_noise: f64,
    /// Drop tracklets shorter than this ...
    pub min_len: usize,
    /// ... unless their best detection score is at least this.
    pub min_len_score: f64,
    /// Largest gap (frames, strict) between neighbouring tracklets (original: 45; 90 tuned on MOT17 first halves).
    pub max_gap: u32,
    /// Temporal IoU above which overlapping tracklets conflict.
    pub overlap_tiou: f64,
    /// Overlap length (frames) above which tracklets conflict.
    pub max_overlap: u32,
    /// Spatial gate for neighbours, in units of the smaller box side.
    pub search_radius: f64,
    /// Frames per tracklet used to fit the motion line at the gap.
    pub gate_fit_frames: usize,
    /// Edge cost source (default `linear`, the shipped model fitted on MOT17 first-half tracker edges:
    /// it beat `motion` and the shipped TrackletNet on the first halves).
    pub cost: CostKind,
    /// Per-cluster cost bias b.
    pub cost_bias: f64,
    /// Added to every edge cost (negative values favour linking; a prior shift for a model trained on balanced pairs).
    pub edge_offset: f64,
    /// How tracklets are joined: `links` (default: one-to-one links of least total cost; it tied
    /// `search` on the MOT17 first halves and beat it on the held-out sets), `search` (the paper's
    /// five-move clustering), `links-search` (the search started from the links) or `none`.
    pub linking: Linking,
    /// Maximum clustering passes of the five-move search.
    pub passes: usize,
    /// Enabled moves.
    pub moves: Moves,
    /// Interpolate missing frames inside each trajectory.
    pub interpolate: bool,
    /// Largest gap to interpolate (frames).
    pub max_interp_gap: u32,
    /// Moving-average half window for smoothing (0 = off; 2 as in the original).
    pub smooth: usize,
    /// Drop output trajectories with fewer boxes than this.
    pub min_track_len: usize,
    /// Frames to extend every trajectory beyond its first and last box, at constant velocity
    /// (MOT17 ground truth goes on through occlusions; 2 tuned on the MOT17 first halves; 0 = off).
    pub extend: u32,
    /// Frames either side whose uncut boxes give a box cut by the image border its full size,
    /// reaching past the border (MOT ground truth boxes do; detections stop at the edge; 60
    /// measured on the MOT17 first halves; 0 = off; module `trajectory`).
    pub border_window: u32,
    /// Longest gap (frames) over which a static camera's trajectories of a person standing still
    /// while hidden are reunited after the linking (beyond `max_gap`; <= `max_gap` disables it;
    /// 450 tuned on the MOT17 first halves; module `reunite`).
    pub reunite_gap: u32,
    /// Largest distance between the two ends' centres, in box heights, for `reunite_gap`.
    pub reunite_dist: f64,
    /// Largest speed at both ends, in box heights per frame, for `reunite_gap` (standing).
    pub reunite_speed: f64,
    /// Margin, in box widths, that both ends keep from the image's left and right sides (for
    /// `reunite_gap`, and the end held by `hold`).
    pub reunite_border: f64,
    /// Frames to hold a standing person's first and last box still beyond the trajectory's ends,
    /// where the camera is static (MOT17 ground truth keeps boxing people who stand hidden behind
    /// others; PETS09's drops them; 0 = off, the default; 15 in `--preset mot17`; module
    /// `trajectory`).
    pub hold: u32,
    /// Largest speed of a trajectory end, in box heights per frame over its last 10 boxes, for
    /// `hold` (standing).
    pub hold_speed: f64,
    /// Noise on interpolated gap rows of TrackletNet windows (the original adds it; 0 = deterministic).
    pub gap_noise: bool,
    /// Seed for everything random.
    pub seed: u64,
    /// TrackletNet scoring batch size.
    pub batch_size: usize,
    /// Hand-made motion cost: bias (7 tuned on MOT17 first halves).
    pub motion_bias: f64,
    /// Hand-made motion cost: weight of the normalised extrapolation error.
    pub motion_err_weight: f64,
    /// Hand-made motion cost: weight of |log| height ratio.
    pub motion_size_weight: f64,
    /// Hand-made motion cost: weight of gap / max_gap.
    pub motion_gap_weight: f64,
    /// Estimate camera motion from the tracklets themselves and link, score and interpolate in the
    /// stabilised frame (a no-op when the camera is found static). Used only without image-based
    /// compensation and never with `motion = "velocity"`. On by default: on the MOT17 first halves
    /// (linear cost, `links`) HOTA 58.05 / IDF1 66.69 with it, 57.46 / 65.37 without.
    pub ego_motion: bool,
    /// Camera-motion estimate: tracklets that must span a frame step for it to get its own estimate.
    pub ego_min_votes: usize,
    /// Camera-motion estimate: a median step below this many pixels means a static camera.
    pub ego_deadband: f64,
    /// Camera-motion estimate: include a zoom (scale) term.
    pub ego_scale: bool,
    /// Camera-motion estimate: median-filter half window over frame steps.
    pub ego_smooth: usize,
    /// Camera-motion estimate: the least fraction of the tracklets' motion (summed step lengths) the
    /// camera path must explain, else the camera is taken as static.
    pub ego_min_explained: f64,
}

/// A tracker setting whose value is out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("setting `{name}` = {value}: expected {expected}")]
pub struct ConfigError {
    /// The setting's name (its TOML key).
    pub name: &'static str,
    /// The value found, as written.
    pub value: String,
    /// What the setting accepts.
    pub expected: &'static str,
}

impl TrackerConfig {
    /// Checks every numeric setting against its range (finite numbers, probabilities in 0..=1,
    /// positive sizes), so that a typo fails loudly instead of tracking nothing.
    pub fn validate(&self) -> Result<(), ConfigError> {
        fn check(
            name: &'static str,
            v: f64,
            ok: bool,
            expected: &'static str,
        ) -> Result<(), ConfigError> {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(ConfigError {
                    name,
                    value: v.to_string(),
                    expected,
                })
            }
        }
        let unit = |name, v: f64| check(name, v, (0.0..=1.0).contains(&v), "a number in 0..=1");
        let nonneg = |name, v: f64| check(name, v, v >= 0.0, "a number >= 0");
        let finite = |name, v: f64| check(name, v, true, "a finite number");
        check(
            "iou_thresh",
            self.iou_thresh,
            self.iou_thresh > 0.0 && self.iou_thresh <= 1.0,
            "a number in (0, 1]",
        )?;
        check(
            "search_radius",
            self.search_radius,
            self.search_radius > 0.0,
            "a number > 0",
        )?;
        check(
            "merge_iou",
            self.merge_iou,
            self.merge_iou > 0.0,
            "a number > 0 (>= 1 disables)",
        )?;
        check(
            "appearance_gate",
            self.appearance_gate,
            (-1.0..=1.0).contains(&self.appearance_gate),
            "a cosine in -1..=1 (0 disables)",
        )?;
        unit("rank_floor", self.rank_floor)?;
        unit("iou_sure", self.iou_sure)?;
        unit("contest_iou", self.contest_iou)?;
        unit("overlap_tiou", self.overlap_tiou)?;
        unit("ego_min_explained", self.ego_min_explained)?;
        nonneg("appearance_noise", self.appearance_noise)?;
        nonneg("reunite_dist", self.reunite_dist)?;
        nonneg("reunite_speed", self.reunite_speed)?;
        nonneg("reunite_border", self.reunite_border)?;
        nonneg("hold_speed", self.hold_speed)?;
        nonneg("ego_deadband", self.ego_deadband)?;
        finite("det_thresh", self.det_thresh)?;
        finite("min_len_score", self.min_len_score)?;
        finite("cost_bias", self.cost_bias)?;
        finite("edge_offset", self.edge_offset)?;
        finite("motion_bias", self.motion_bias)?;
        finite("motion_err_weight", self.motion_err_weight)?;
        finite("motion_size_weight", self.motion_size_weight)?;
        finite("motion_gap_weight", self.motion_gap_weight)?;
        let at_least_one = |name, v: usize| check(name, v as f64, v >= 1, "a whole number >= 1");
        at_least_one("gate_fit_frames", self.gate_fit_frames)?;
        at_least_one("batch_size", self.batch_size)?;
        Ok(())
    }
}

impl Default for TrackerConfig {
    fn default() -> Self {
        TrackerConfig {
            score_norm: ScoreNorm::Auto,
            rank_floor: 0.3,
            det_thresh: 0.0,
            merge_iou: 0.7,
            iou_thresh: 0.5,
            iou_sure: 0.0,
            contest_iou: 0.1,
            matcher: Matcher::Greedy,
            motion: crate::camera::MotionMode::Auto,
            camera_stabilise: true,
            linear_pred_frames: 5,
            appearance_gate: 0.0,
            app_stack: AppStack::Auto,
            appearance_noise: 0.0,
            min_len: 5,
            min_len_score: 1.0,
            max_gap: 90,
            overlap_tiou: 0.1,
            max_overlap: 4,
            search_radius: 1.0,
            gate_fit_frames: 10,
            cost: CostKind::Linear,
            cost_bias: 0.0,
            edge_offset: 0.0,
            linking: Linking::Links,
            passes: 20,
            moves: Moves::All,
            interpolate: true,
            max_interp_gap: 1000,
            smooth: 2,
            min_track_len: 1,
            extend: 2,
            border_window: 60,
            reunite_gap: 450,
            reunite_dist: 0.4,
            reunite_speed: 0.02,
            reunite_border: 0.5,
            hold: 0,
            hold_speed: 0.02,
            gap_noise: false,
            seed: 0,
            batch_size: 1024,
            motion_bias: 7.0,
            motion_err_weight: 6.0,
            motion_size_weight: 4.0,
            motion_gap_weight: 2.0,
            ego_motion: true,
            ego_min_votes: 3,
            ego_deadband: 0.5,
            ego_scale: false,
            ego_smooth: 5,
            ego_min_explained: 0.05,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_accepts_the_defaults_and_names_a_bad_value() {
        assert_eq!(TrackerConfig::default().validate(), Ok(()));
        let bad = |f: fn(&mut TrackerConfig)| {
            let mut c = TrackerConfig::default();
            f(&mut c);
            c.validate().unwrap_err().name
        };
        assert_eq!(bad(|c| c.iou_thresh = 2.0), "iou_thresh");
        assert_eq!(bad(|c| c.iou_thresh = 0.0), "iou_thresh");
        assert_eq!(bad(|c| c.search_radius = f64::NAN), "search_radius");
        assert_eq!(bad(|c| c.overlap_tiou = -0.1), "overlap_tiou");
        assert_eq!(bad(|c| c.edge_offset = f64::INFINITY), "edge_offset");
        assert_eq!(bad(|c| c.batch_size = 0), "batch_size");
        let c = TrackerConfig {
            reunite_dist: -1.0,
            ..TrackerConfig::default()
        };
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "setting `reunite_dist` = -1: expected a number >= 0"
        );
    }
}
