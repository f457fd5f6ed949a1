//! TrackletNet as the tracker's edge cost: every edge's window is built and scored once, in large batches.

use rayon::prelude::*;
use tnt_nn::{PairBatch, Scorer};
use tnt_track::appearance::Embeddings;
use tnt_track::cost::EdgeScorer;
use tnt_track::graph::{window_order, Graph};
use tnt_track::tracklet::Tracklet;
use tnt_track::window::{track_rows, AppearanceRows, Placement, TrackFeatures, WindowBatch};
use tnt_track::TrackError;

/// The shipped default model (`models/trackletnet-fast.safetensors`), trained by
/// `tnt train ../shared/data/MOT17/train --arch fast --steps 3000 --decay-steps 1200 --seed 0 --checkpoint-every 3000 --net-set relative_rows=true --edges 0.5 --edge-rounds 4 --out models/trackletnet-fast.safetensors`.
pub const DEFAULT_MODEL: &[u8] = include_bytes!("../../../models/trackletnet-fast.safetensors");

/// The shipped linear edge model (`models/edge-linear.toml`), fitted by
/// `tnt train ../shared/data/MOT17/train --arch linear --edge-rounds 1 --seed 0 --set ego_motion=false --out models/edge-linear.toml`.
pub const DEFAULT_LINEAR: &str = include_str!("../../../models/edge-linear.toml");

/// The `mot17` preset's linear edge model (`models/edge-linear-mot17.toml`: extrapolation errors
/// times the square root of the sequence's jitter over 1.5%), fitted by
/// `tnt train ../shared/data/MOT17/train --arch linear --edge-rounds 1 --seed 0 --set ego_motion=false --jitter-power 0.5 --out models/edge-linear-mot17.toml`.
pub const MOT17_LINEAR: &str = include_str!("../../../models/edge-linear-mot17.toml");

/// The shipped appearance TrackletNet (`models/trackletnet-fast-app16.safetensors`: 16 whitened
/// PCA rows of the re-ID embedding), used by `cost = "trackletnet"` when embeddings exist; trained by
/// `tnt train ../shared/data/MOT17/train ../shared/data/MOT15/train/PETS09-S2L1 --arch fast --appearance-rows 16 --simulate-appearance --edges 0.5 --set ego_motion=false --steps 6000 --decay-steps 3000 --checkpoint-every 6000 --seed 0 --out models/trackletnet-fast-app16.safetensors`.
pub const DEFAULT_APP_MODEL: &[u8] =
    include_bytes!("../../../models/trackletnet-fast-app16.safetensors");

/// Loads the shipped default model onto the `--device`.
pub fn default_scorer() -> anyhow::Result<Scorer> {
    scorer_from(DEFAULT_MODEL)
}

/// Loads the shipped appearance TrackletNet onto the `--device`.
pub fn default_app_scorer() -> anyhow::Result<Scorer> {
    scorer_from(DEFAULT_APP_MODEL)
}

fn scorer_from(bytes: &[u8]) -> anyhow::Result<Scorer> {
    let device = crate::device::get()?;
    let model = tnt_nn::TrackletNet::from_bytes(bytes, &device)?;
    Ok(Scorer::new(model, device))
}

/// Converts a window batch into the network's input batch (moving the buffers, no copy).
pub fn to_pair_batch(w: WindowBatch, labels: bool) -> PairBatch {
    let b = w.len();
    PairBatch {
        b,
        rows: w.rows,
        t: w.t,
        features: w.features,
        masks: w.masks,
        labels: if labels { Some(w.labels) } else { None },
    }
}

/// Edge costs from a TrackletNet model: log((1-p)/p) = logit1 - logit0 - `link_prior` per
/// neighbour pair ([`Scorer::score`]).
pub struct TrackletNetCost {
    /// The loaded network.
    pub scorer: Scorer,
    /// A network reading appearance rows, used instead of `scorer` when embeddings exist.
    pub app: Option<Scorer>,
    /// Pairs per scoring chunk.
    pub chunk: usize,
}

impl EdgeScorer for TrackletNetCost {
    fn costs(
        &self,
        tracklets: &[Tracklet],
        graph: &Graph,
        image: (f64, f64),
        emb: Option<&Embeddings>,
    ) -> Result<Vec<f64>, TrackError> {
        let scorer = self.pick(emb.is_some());
        let cfg = scorer.config();
        let d = cfg.appearance_rows;
        let rows = if d > 0 {
            let e = emb.ok_or_else(|| {
                TrackError::Scorer(format!(
                    "this TrackletNet reads {d} appearance rows per box, but there are no \
                     embeddings (it needs frame images and a re-ID model; or use a location-only model)"
                ))
            })?;
            Some(rows_through(scorer.model().projection(), d, e).map_err(TrackError::Scorer)?)
        } else {
            None
        };
        let feats: Vec<TrackFeatures> = tracklets
            .par_iter()
            .map(|t| track_rows(t, image, rows.as_ref()))
            .collect();
        let mut costs = Vec::with_capacity(graph.edges.len());
        for chunk in graph.edges.chunks(self.chunk.max(1)) {
            let mut w = WindowBatch::with_relative(cfg.rows(), cfg.window, cfg.relative_rows);
            for &e in chunk {
                let (a, b) = window_order(tracklets, e);
                w.push(&feats[a], &feats[b], Placement::Inference, None);
            }
            let scores = scorer
                .score(&to_pair_batch(w, false))
                .map_err(|e| TrackError::Scorer(e.to_string()))?;
            costs.extend(scores.cost.iter().map(|&c| c as f64));
        }
        Ok(costs)
    }

    fn reads_appearance(&self, with_embeddings: bool) -> bool {
        self.pick(with_embeddings).config().appearance_rows > 0
    }
}

impl TrackletNetCost {
    /// The network that scores a sequence: the appearance one when there are embeddings.
    fn pick(&self, with_embeddings: bool) -> &Scorer {
        match (&self.app, with_embeddings) {
            (Some(app), true) => app,
            _ => &self.scorer,
        }
    }
}

/// `d` appearance rows per embedding: through the projection `p`, or the embedding itself when
/// there is none and `d` equals the embedding size.
pub fn rows_through(
    p: Option<&tnt_nn::Projection>,
    d: usize,
    e: &Embeddings,
) -> Result<AppearanceRows, String> {
    match p {
        Some(p) if p.input == e.dim() && p.rows == d => {
            Ok(AppearanceRows::from_fn(e.len(), d, |i, out| {
                p.project(e.row(i), out)
            }))
        }
        Some(p) => Err(format!(
            "the model projects {}-d embeddings to {} rows, these are {}-d and it reads {d}",
            p.input,
            p.rows,
            e.dim()
        )),
        None if d == e.dim() => Ok(AppearanceRows::from_fn(e.len(), d, |i, out| {
            out.copy_from_slice(e.row(i))
        })),
        None => Err(format!(
            "the model reads {d} appearance rows without a projection, the embeddings are {}-d",
            e.dim()
        )),
    }
}

/// The model-file format tag of linear edge models.
pub const LINEAR_FORMAT: &str = "tnt-linear-edge-model/1";

#[derive(serde::Serialize, serde::Deserialize)]
struct LinearFile {
    format: String,
    features: Vec<String>,
    model: tnt_track::linear::LinearModel,
}

/// Serialises a linear edge model over features `names` as TOML, with its format tag and the names.
pub fn linear_to_toml(
    m: &tnt_track::linear::LinearModel,
    names: &[&str],
) -> anyhow::Result<String> {
    let f = LinearFile {
        format: LINEAR_FORMAT.into(),
        features: names.iter().map(|s| s.to_string()).collect(),
        model: m.clone(),
    };
    Ok(toml::to_string(&f)?)
}

/// The linear location edge model in `path`, or the built-in one of `preset`.
pub fn linear_model(
    path: Option<&std::path::Path>,
    preset: crate::settings::Preset,
) -> anyhow::Result<tnt_track::linear::LinearModel> {
    use anyhow::Context;
    let names = &tnt_track::linear::FEATURE_NAMES;
    match path {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            linear_from_toml(&text, &p.display().to_string(), names)
        }
        None => {
            let (text, what) = preset.linear_model();
            linear_from_toml(text, what, names)
        }
    }
}

/// Parses and checks a linear edge model file's text over features `names` (`what` names the file
/// in errors).
pub fn linear_from_toml(
    text: &str,
    what: &str,
    expected: &[&str],
) -> anyhow::Result<tnt_track::linear::LinearModel> {
    let f: LinearFile = toml::from_str(text)
        .map_err(|e| anyhow::anyhow!("{what}: not a linear edge model: {e}"))?;
    if f.format != LINEAR_FORMAT {
        anyhow::bail!("{what}: format `{}`, expected `{LINEAR_FORMAT}`", f.format);
    }
    let names: Vec<&str> = f.features.iter().map(|s| s.as_str()).collect();
    if names != expected {
        anyhow::bail!("{what}: features {names:?} do not match the expected {expected:?}");
    }
    f.model
        .validate(expected.len())
        .map_err(|e| anyhow::anyhow!("{what}: {e}"))?;
    Ok(f.model)
}
