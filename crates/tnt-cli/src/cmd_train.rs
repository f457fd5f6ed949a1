//! `tnt train`: train TrackletNet on ground-truth trajectories, or fit the linear location and appearance edge models on the tracker's own labelled edges (first halves by default).

use std::borrow::Borrow;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use tnt_mot::records::write_atomic;
use tnt_mot::FrameSel;
use tnt_nn::{roc_auc, TrackletNetConfig, TrainConfig, Trainer};
use tnt_track::edges::{edge_round, EdgeAugment, EdgePool, EdgeRound};
use tnt_track::linear::{
    edge_features, jitter_scale, scaled_edge_features, LinearModel, FEATURE_NAMES,
};
use tnt_track::rng::Rng;
use tnt_track::training::{train_seq, PairSampler, SamplerConfig, TrainSeq};
use tnt_track::window::AppearanceRows;

use crate::curve::CurvePoint;
use crate::nn::to_pair_batch;

/// Arguments of `tnt train`.
#[derive(Args, Debug)]
#[command(after_help = "\
Example (the shipped default model):
  tnt train ../shared/data/MOT17/train --arch fast --steps 3000 --decay-steps 1200 --seed 0 \\
    --checkpoint-every 3000 --net-set relative_rows=true --edges 0.5 --edge-rounds 4 \\
    --out models/trackletnet-fast.safetensors

Training pairs are drawn from the ground truth of --frames (default first-half: the protocol of
../shared/data/README.md trains on first halves only); validation pairs from --val-frames.")]
pub struct TrainArgs {
    /// Benchmark roots or sequence folders with gt/gt.txt (one or more).
    #[arg(required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// Output model file (safetensors with the configuration inside).
    #[arg(long)]
    pub out: PathBuf,
    /// Model: `fast` (our TrackletNet), `paper` (the original TrackletNet), `linear` (a logistic
    /// model over pair features, fitted on the tracker's own edges; written as TOML) or `appearance`
    /// (embedding cosines stacked on the linear model's logit; needs frame images and a re-ID model).
    #[arg(long, default_value = "fast")]
    pub arch: String,
    /// Frames whose ground truth trains the model.
    #[arg(long, default_value = "first-half", value_parser = FrameSel::parse)]
    pub frames: FrameSel,
    /// Frames whose ground truth gives the validation pairs.
    #[arg(long, default_value = "second-half", value_parser = FrameSel::parse)]
    pub val_frames: FrameSel,
    /// Validate on these benchmark roots or sequence folders (their --val-frames) instead of the
    /// training data's, e.g. a sequence held out of training. Appearance models (`appearance`,
    /// --appearance-rows) need frame images there: they validate on real embeddings only.
    #[arg(long, num_args = 1..)]
    pub val_data: Vec<PathBuf>,
    /// Optimiser steps.
    #[arg(long, default_value_t = 3000)]
    pub steps: usize,
    /// Pairs per step (balanced positives and negatives).
    #[arg(long, default_value_t = 32)]
    pub batch: usize,
    /// Initial learning rate (divided by 10 every --decay-steps, down to 1e-5).
    #[arg(long, default_value_t = 1e-3)]
    pub lr: f64,
    /// Steps between learning-rate decays.
    #[arg(long, default_value_t = 2000)]
    pub decay_steps: usize,
    /// Seed for the pair sampler, weights and dropout (a network repeats byte for byte on the same kind of CPU, not across instruction sets).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Save a checkpoint and report validation every this many steps.
    #[arg(long, default_value_t = 500)]
    pub checkpoint_every: usize,
    /// Score the validation pairs and edges every this many steps, for the training curve
    /// [default: at every checkpoint].
    #[arg(long)]
    pub eval_every: Option<usize>,
    /// Write the training curve here as CSV, rewritten at every validation: step, learning rate,
    /// mean training loss and accuracy since the previous row, validation pairs' and edges' loss,
    /// accuracy and ROC AUC, seconds (TrackletNet only).
    #[arg(long)]
    pub curve: Option<PathBuf>,
    /// Draw the training curve here as SVG, rewritten at every validation: the losses, and the
    /// accuracies and ROC AUCs, against the step (TrackletNet only).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Validation pairs.
    #[arg(long, default_value_t = 2000)]
    pub val_pairs: usize,
    /// Fraction of negatives drawn among pairs that pass the tracker's neighbour gate (0 = original rule).
    #[arg(long, default_value_t = 0.0)]
    pub hard_negatives: f64,
    /// Fraction of training windows drawn from the tracker's own graph edges (tracklets generated
    /// from the public detections of --frames, labelled by ground truth) instead of gt-cut pairs.
    #[arg(long, default_value_t = 0.0)]
    pub edges: f64,
    /// Tracklet-generation rounds per sequence for --edges (round 0 unaugmented, the others with
    /// dropped and jittered detections).
    #[arg(long, default_value_t = 16)]
    pub edge_rounds: usize,
    /// Detection file, relative to each sequence folder, for --edges.
    #[arg(long, default_value = "det/det.txt")]
    pub det: PathBuf,
    /// L2 penalty of the linear model's weights.
    #[arg(long, default_value_t = 1.0)]
    pub l2: f64,
    /// Added to the model's "same object" logit after the class-balanced fit: the clustering's
    /// prior for linking (1.0 tuned for the linear model on the MOT17 first halves). TrackletNet
    /// files store it and the tracker adds it to the network's logit.
    #[arg(long, default_value_t = 1.0)]
    pub link_prior: f64,
    /// `--arch linear`: multiply the extrapolation-error features by (the sequence's jitter /
    /// 1.5%) to this power, stored in the model (0: off; the `mot17` preset's model uses 0.5).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub jitter_power: f64,
    /// TOML tracker settings for the tracklets whose edges train `linear`, `appearance` and --edges.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override one tracker setting for those tracklets, e.g. --set det_thresh=0.3 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Location edge model under `--arch appearance` [default: the built-in linear model].
    #[arg(long)]
    pub base_model: Option<PathBuf>,
    /// TrackletNet appearance rows d (0: location only). With d > 0 the network reads each box's
    /// re-ID embedding through a whitened PCA to d rows, fitted on the training frames' gt boxes
    /// and stored in the model file; only sequences with frame images train it.
    #[arg(long, default_value_t = 0)]
    pub appearance_rows: usize,
    /// Add Gaussian noise of a standard deviation drawn from 0..this to the unit embeddings of
    /// the training windows' appearance (0 = clean embeddings only).
    #[arg(long, default_value_t = 0.0)]
    pub appearance_noise: f64,
    /// With --appearance-rows: give sequences without frame images simulated appearance rows
    /// (identity means, drift and noise measured on the real embeddings of the training frames)
    /// instead of leaving them out.
    #[arg(long)]
    pub simulate_appearance: bool,
    /// With --appearance-rows 512: feed the raw embedding rows (the original network's input)
    /// instead of a whitened PCA.
    #[arg(long = "raw-appearance-rows")]
    pub raw_rows: bool,
    /// Override one field of the TrackletNet configuration, e.g. --net-set appearance_mean_after=3
    /// or `--net-set 'channels=[8,32,64]'` (values are JSON; repeatable).
    #[arg(long = "net-set", value_name = "KEY=VALUE")]
    pub net_set: Vec<String>,
    #[command(flatten)]
    pub app: crate::appearance::AppearanceArgs,
}

/// One sequence's inputs, read once and shared by every pair source.
pub(crate) struct SeqData {
    pub(crate) seq: tnt_mot::SeqDir,
    len: u32,
    image: (f64, f64),
    gt: Vec<tnt_mot::GtRecord>,
    dets: Vec<tnt_mot::Detection>,
    /// One embedding per detection (`--arch appearance` only).
    emb: Option<tnt_track::appearance::Embeddings>,
    /// TrackletNet appearance rows per detection (`--appearance-rows` only): clean, then noisy
    /// variants; edge round r uses variant r mod their number.
    det_rows: Vec<AppearanceRows>,
    /// TrackletNet appearance rows per gt record (`--appearance-rows` only), clean and noisy copies.
    gt_rows: Vec<AppearanceRows>,
    /// Image-based camera motion of every frame pair (sequences with images), as `tnt track` uses it.
    camera: Option<Vec<tnt_geom::PairMotion>>,
}

/// Reads every sequence's ground truth and detections (`--det`, scores normalised as `cfg` says).
fn load(a: &TrainArgs, cfg: &tnt_track::TrackerConfig) -> Result<Vec<SeqData>> {
    load_roots(&a.data, a, cfg)
}

/// What the validation reads: `--val-frames`, and the `--val-data` sequences (`val`) if given.
fn val_label(a: &TrainArgs, val: &[SeqData]) -> String {
    if a.val_data.is_empty() {
        return a.val_frames.to_string();
    }
    let names: Vec<&str> = val.iter().map(|s| s.seq.name()).collect();
    format!("{} of {}", a.val_frames, names.join(", "))
}

/// The `--val-data` sequences, if any were given.
fn load_val_data(a: &TrainArgs, cfg: &tnt_track::TrackerConfig) -> Result<Option<Vec<SeqData>>> {
    if a.val_data.is_empty() {
        return Ok(None);
    }
    load_roots(&a.val_data, a, cfg).map(Some)
}

/// [`load`] for the sequences of `roots`.
fn load_roots(
    roots: &[PathBuf],
    a: &TrainArgs,
    cfg: &tnt_track::TrackerConfig,
) -> Result<Vec<SeqData>> {
    let mut seqs = Vec::new();
    for root in roots {
        seqs.extend(tnt_mot::discover(root, None)?);
    }
    check_frames(
        &seqs,
        &[("--frames", a.frames), ("--val-frames", a.val_frames)],
    )?;
    load_seqs(seqs, &a.det, cfg, a.app.no_cache)
}

/// Fails, naming the sequence and the flag, when a frame selection does not fit a sequence: a
/// run stops before it reads anything.
pub(crate) fn check_frames(seqs: &[tnt_mot::SeqDir], sels: &[(&str, FrameSel)]) -> Result<()> {
    for s in seqs {
        for (flag, sel) in sels {
            sel.resolve(s.info.seq_length)
                .with_context(|| format!("{}: {flag} {sel}", s.dir.display()))?;
        }
    }
    Ok(())
}

/// Reads the ground truth, the detections (`det`, relative to each sequence folder) and the
/// image-based camera motion (cached unless `no_cache`) of `seqs`.
pub(crate) fn load_seqs(
    seqs: Vec<tnt_mot::SeqDir>,
    det: &std::path::Path,
    cfg: &tnt_track::TrackerConfig,
    no_cache: bool,
) -> Result<Vec<SeqData>> {
    use rayon::prelude::*;
    seqs.into_par_iter()
        .map(|seq| {
            let len = seq.info.seq_length;
            let (gt, _) = tnt_mot::records::load_gt(&seq.gt_path(), None, Some(len))?;
            let mut dets = tnt_mot::records::load_detections(&seq.dir.join(det), Some(len))?;
            tnt_track::detections::normalise_scores(&mut dets, cfg.score_norm, cfg.rank_floor);
            let image = seq
                .info
                .image_size()
                .map(|(w, h)| (w as f64, h as f64))
                .unwrap_or(tnt_track::pipeline::ASSUMED_IMAGE);
            let camera = crate::camera::sequence_motion(
                &seq,
                &dets,
                cfg.motion,
                crate::camera::cache_dir(no_cache).as_deref(),
                None,
            )?
            .map(|c| c.0);
            Ok(SeqData {
                seq,
                len,
                image,
                gt,
                dets,
                emb: None,
                det_rows: Vec::new(),
                gt_rows: Vec::new(),
                camera,
            })
        })
        .collect()
}

/// The augmentation of `rounds` edge rounds per sequence (the rest as [`EdgeAugment`]'s default).
fn augment(rounds: usize) -> EdgeAugment {
    EdgeAugment {
        rounds,
        ..Default::default()
    }
}

/// The random stream of the edge rounds of the `k`-th sequence given to [`edge_pool`].
fn round_rng(seed: u64, k: usize) -> Rng {
    Rng::new(seed ^ (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15))
}

/// Labelled tracker edges of every sequence's `frames`, `rounds` generation rounds each.
fn edge_pool<D: Borrow<SeqData> + Sync>(
    data: &[D],
    cfg: &tnt_track::TrackerConfig,
    frames: FrameSel,
    rounds: usize,
    seed: u64,
) -> Result<EdgePool> {
    use rayon::prelude::*;
    let aug = augment(rounds);
    let per_seq: Vec<Result<Vec<EdgeRound>>> = data
        .par_iter()
        .enumerate()
        .map(|(k, s)| {
            let s = s.borrow();
            let range = frames.resolve(s.len)?;
            let mut rng = round_rng(seed, k);
            Ok((0..aug.rounds.max(1))
                .map(|r| {
                    edge_round(
                        &s.dets,
                        s.emb.as_ref(),
                        s.det_rows.get(r % s.det_rows.len().max(1)),
                        s.camera.as_deref(),
                        &s.gt,
                        range,
                        s.image,
                        cfg,
                        &aug,
                        &mut rng,
                        r,
                    )
                })
                .collect())
        })
        .collect();
    let mut all = Vec::new();
    for r in per_seq {
        all.extend(r?);
    }
    Ok(EdgePool::new(all))
}

/// Ground-truth trajectories of every sequence's `frames`, for gt-cut pairs, with (at most
/// `variants` of) their appearance rows.
fn sequences(data: &[SeqData], frames: FrameSel, variants: usize) -> Result<Vec<TrainSeq>> {
    let mut out = Vec::new();
    for (k, s) in data.iter().enumerate() {
        let (first, last) = frames.resolve(s.len)?;
        let t = train_seq(k, &s.gt, first, last, s.image);
        out.push(
            s.gt_rows
                .iter()
                .take(variants)
                .fold(t, |t, r| t.with_appearance(r.clone())),
        );
    }
    if out.iter().all(|s| s.tracks.is_empty()) {
        bail!(
            "{}: no ground-truth trajectories in the selected frames",
            data.iter()
                .map(|s| s.seq.dir.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(out)
}

/// Features (`feat(round, first, second)`) and labels of every edge of a pool.
fn edge_matrix<const N: usize>(
    pool: &EdgePool,
    feat: impl Fn(&EdgeRound, usize, usize) -> [f64; N],
) -> (Vec<[f64; N]>, Vec<u8>) {
    let mut x = Vec::new();
    let mut y = Vec::new();
    for r in pool.rounds() {
        for &(i, j, l) in &r.edges {
            x.push(feat(r, i, j));
            y.push(l);
        }
    }
    (x, y)
}

/// A named reference score over an edge's features, reported beside a fitted model.
type Baseline<'a, const N: usize> = (&'a str, &'a dyn Fn(&[f64; N]) -> f64);

/// Fits a class-balanced logistic edge model (`what`) with the link prior on the edges of
/// `--frames` of `data` and reports it, and `baseline` if given, on those and on the edges of
/// `--val-frames` of `val_data`.
fn fit_edge_model<const N: usize>(
    a: &TrainArgs,
    data: &[SeqData],
    val_data: &[SeqData],
    cfg: &tnt_track::TrackerConfig,
    what: &str,
    feat: impl Fn(&EdgeRound, usize, usize) -> [f64; N],
    baseline: Option<Baseline<N>>,
) -> Result<LinearModel> {
    let pool = edge_pool(data, cfg, a.frames, a.edge_rounds, a.seed)?;
    let (s, d) = pool.counts();
    eprintln!(
        "fitting the {what} on {} edges of {} ({s} same-object, {d} two-object; {} rounds)",
        s + d,
        a.frames,
        a.edge_rounds
    );
    let (model, x, y) = fit_pool(&pool, &feat, a.l2, a.link_prior)?;
    let val = edge_pool(val_data, cfg, a.val_frames, 1, a.seed)?;
    let (vx, vy) = edge_matrix(&val, &feat);
    for (set, x, y) in [
        ("train edges".to_string(), &x, &y),
        (format!("val edges ({})", val_label(a, val_data)), &vx, &vy),
    ] {
        match baseline {
            Some((name, base)) => {
                report_edges(&format!("{set}, {name}"), x, y, base);
                report_edges(&format!("{set}, with appearance"), x, y, &|r| {
                    model.logit(r)
                });
            }
            None => report_edges(&set, x, y, &|r| model.logit(r)),
        }
    }
    Ok(model)
}

/// Fits a class-balanced logistic model over `feat(round, first, second)` on every labelled edge of
/// `pool` and adds the link prior to its bias; returns it with the features and labels it saw.
fn fit_pool<const N: usize>(
    pool: &EdgePool,
    feat: impl Fn(&EdgeRound, usize, usize) -> [f64; N],
    l2: f64,
    link_prior: f64,
) -> Result<(LinearModel, Vec<[f64; N]>, Vec<u8>)> {
    let (x, y) = edge_matrix(pool, feat);
    let mut model = LinearModel::fit(&x, &y, l2)?;
    model.bias += link_prior;
    Ok((model, x, y))
}

/// How the linear location model is fitted: the options of `tnt train --arch linear`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinearFit {
    /// Frames whose edges it is fitted on.
    pub frames: FrameSel,
    /// Tracklet-generation rounds per sequence (`--edge-rounds`).
    pub rounds: usize,
    /// Seed of the augmented rounds.
    pub seed: u64,
    /// L2 penalty (`--l2`).
    pub l2: f64,
    /// Link prior (`--link-prior`).
    pub link_prior: f64,
    /// Jitter power (`--jitter-power`).
    pub jitter_power: f64,
}

/// The linear model's features of edge (`i`, `j`) of round `r`, under jitter power `power`.
fn linear_features(
    r: &EdgeRound,
    i: usize,
    j: usize,
    cfg: &tnt_track::TrackerConfig,
    power: f64,
) -> [f64; tnt_track::linear::N_FEATURES] {
    let scale = jitter_scale(r.jitter, power);
    scaled_edge_features(&r.tracklets[i], &r.tracklets[j], cfg, r.image.1, scale)
}

/// The linear location model fitted on the tracker's labelled edges of `data` (what `tnt train
/// --arch linear` fits, without its reports), for `tnt tune`'s folds.
pub(crate) fn fit_linear<D: Borrow<SeqData> + Sync>(
    data: &[D],
    cfg: &tnt_track::TrackerConfig,
    fit: &LinearFit,
) -> Result<LinearModel> {
    let pool = edge_pool(data, cfg, fit.frames, fit.rounds, fit.seed)?;
    let feat = |r: &EdgeRound, i, j| linear_features(r, i, j, cfg, fit.jitter_power);
    let (model, _, _) = fit_pool(&pool, feat, fit.l2, fit.link_prior)?;
    Ok(LinearModel {
        jitter_power: fit.jitter_power,
        ..model
    })
}

/// Writes a linear model file atomically and says so.
fn save_linear(out: &std::path::Path, m: &LinearModel, names: &[&str], t0: Instant) -> Result<()> {
    let text = crate::nn::linear_to_toml(m, names)?;
    write_atomic(out, text.as_bytes()).with_context(|| format!("writing {}", out.display()))?;
    eprintln!(
        "saved {} after {:.1} s",
        out.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Prints accuracy and ROC AUC of edge logits `logit(x)` against labels (0 = same object).
fn report_edges<const N: usize>(
    name: &str,
    x: &[[f64; N]],
    y: &[u8],
    logit: &dyn Fn(&[f64; N]) -> f64,
) {
    if y.is_empty() {
        eprintln!("{name}: no edges");
        return;
    }
    let probs: Vec<f32> = x
        .iter()
        .map(|r| (1.0 / (1.0 + (-logit(r)).exp())) as f32)
        .collect();
    let acc = probs
        .iter()
        .zip(y)
        .filter(|(p, &l)| (**p > 0.5) == (l == 0))
        .count() as f64
        / y.len().max(1) as f64;
    eprintln!(
        "{name}: {} edges, acc {acc:.4}, AUC {:.4}",
        y.len(),
        roc_auc(&probs, y)
    );
}

/// `tnt train --arch linear`: fits the logistic edge model on the tracker's own first-half edges.
fn run_linear(a: &TrainArgs, cfg: &tnt_track::TrackerConfig, data: &[SeqData]) -> Result<()> {
    let t0 = Instant::now();
    let held_out = load_val_data(a, cfg)?;
    let model = fit_edge_model(
        a,
        data,
        held_out.as_deref().unwrap_or(data),
        cfg,
        "linear edge model",
        |r, i, j| linear_features(r, i, j, cfg, a.jitter_power),
        None,
    )?;
    let model = LinearModel {
        jitter_power: a.jitter_power,
        ..model
    };
    for (k, name) in FEATURE_NAMES.iter().enumerate() {
        tracing::info!("{name}: weight {:.4}", model.weights[k]);
    }
    save_linear(&a.out, &model, &FEATURE_NAMES, t0)
}

/// `tnt train --arch appearance`: fits the appearance edge model, which stacks the tail-to-head and
/// mean embedding cosines of an edge on the location model's logit, on the tracker's own edges of
/// sequences with frame images (real embeddings).
fn run_appearance(
    a: &TrainArgs,
    cfg: &tnt_track::TrackerConfig,
    mut data: Vec<SeqData>,
) -> Result<()> {
    use tnt_track::appearance::{app_features, stack_features, STACK_FEATURES};
    let t0 = Instant::now();
    let mut held_out = load_val_data(a, cfg)?;
    need_images(held_out.as_deref())?;
    let seqs: Vec<tnt_mot::SeqDir> = data.iter().map(|d| d.seq.clone()).collect();
    let app = a
        .app
        .setup(&seqs)?
        .context("--arch appearance needs sequences with frame images and a re-ID model")?;
    // The model reads the embeddings of its edges' tracklets alone: of the detections that pass
    // the filtering, in each edge round as it drops and jitters them (the held-out edges are
    // unjittered). The sequences without frame images are left out first, so that each one's
    // rounds are drawn here as `edge_pool` will draw them.
    data.retain(|d| tnt_reid::has_images(&d.seq));
    for (k, d) in data.iter_mut().enumerate() {
        let reads = Reads::Rounds(cfg, k);
        d.emb = embed(a, &app, d, false, &read_frames(a, false), reads)?;
    }
    if let Some(val) = held_out.as_mut() {
        embed_held_out(a, &app, val, Reads::Kept(cfg))?;
    }
    let base = crate::nn::linear_model(a.base_model.as_deref(), crate::settings::Preset::Default)?;
    let model = fit_edge_model(
        a,
        &data,
        held_out.as_deref().unwrap_or(&data),
        cfg,
        "appearance edge model",
        |r, i, j| {
            let loc = base.logit(&edge_features(
                &r.tracklets[i],
                &r.tracklets[j],
                cfg,
                r.image.1,
            ));
            stack_features(loc, app_features(&r.appearance[i], &r.appearance[j]))
        },
        Some(("location only", &|r: &[f64; 3]| r[0])),
    )?;
    for (k, name) in STACK_FEATURES.iter().enumerate() {
        eprintln!(
            "  {name}: weight {:.4} (mean {:.4}, std {:.4})",
            model.weights[k], model.mean[k], model.std[k]
        );
    }
    save_linear(&a.out, &model, &STACK_FEATURES, t0)
}

/// The frames whose embeddings an appearance model reads, of a training sequence (`held_out`
/// false: --frames, and --val-frames unless --val-data gives other sequences) or of a --val-data
/// sequence (--val-frames).
fn read_frames(a: &TrainArgs, held_out: bool) -> Vec<FrameSel> {
    match (held_out, a.val_data.is_empty()) {
        (true, _) => vec![a.val_frames],
        (false, true) => vec![a.frames, a.val_frames],
        (false, false) => vec![a.frames],
    }
}

/// Which of a sequence's boxes [`embed`] computes the embeddings of, in the frames it is given.
#[derive(Clone, Copy)]
enum Reads<'a> {
    /// Every box of those frames.
    Frames,
    /// The detections that pass `tnt track`'s filtering with these settings
    /// ([`tnt_track::pipeline::used_detections`]): what the clean (unjittered) tracklets of
    /// those frames are made of.
    Kept(&'a tnt_track::TrackerConfig),
    /// Those of [`Reads::Kept`], and in the training frames (`--frames`) those that pass the
    /// filtering in any of the `--edge-rounds` rounds of the `k`-th training sequence as the
    /// rounds drop and jitter them ([`tnt_track::edges::rounds_used_detections`]).
    Rounds(&'a tnt_track::TrackerConfig, usize),
}

/// The re-ID embeddings of a sequence's detections (`gt` false) or gt boxes (`gt` true) in the
/// frames `sels`, zeros elsewhere: only the rows an appearance model reads ([`Reads`]; the gt
/// boxes always all of them) are computed. `None` without frame images.
fn embed(
    a: &TrainArgs,
    app: &crate::appearance::Appearance,
    s: &SeqData,
    gt: bool,
    sels: &[FrameSel],
    reads: Reads,
) -> Result<Option<tnt_track::appearance::Embeddings>> {
    let ranges = sels
        .iter()
        .map(|f| f.resolve(s.len))
        .collect::<Result<Vec<_>, _>>()?;
    let wanted = |f: u32| ranges.iter().any(|&(lo, hi)| (lo..=hi).contains(&f));
    let boxes: Vec<tnt_mot::Detection>;
    let (path, dets) = if gt {
        boxes =
            s.gt.iter()
                .map(|r| tnt_mot::Detection {
                    frame: r.frame,
                    bbox: r.bbox,
                    score: 1.0,
                })
                .collect();
        (s.seq.gt_path(), &boxes[..])
    } else {
        (s.seq.dir.join(&a.det), &s.dets[..])
    };
    let needed: Vec<bool> = match (reads, gt) {
        (Reads::Frames, _) | (_, true) => dets.iter().map(|d| wanted(d.frame)).collect(),
        (Reads::Kept(cfg) | Reads::Rounds(cfg, _), false) => {
            let mut m = vec![false; dets.len()];
            let mut add = |used: Vec<bool>| m.iter_mut().zip(used).for_each(|(m, u)| *m |= u);
            for &(lo, hi) in &ranges {
                add(tnt_track::pipeline::used_detections(
                    dets,
                    lo,
                    hi,
                    Some(s.image),
                    cfg,
                ));
            }
            if let Reads::Rounds(_, k) = reads {
                add(tnt_track::edges::rounds_used_detections(
                    dets,
                    a.frames.resolve(s.len)?,
                    s.image,
                    cfg,
                    &augment(a.edge_rounds),
                    &mut round_rng(a.seed, k),
                ));
            }
            m
        }
    };
    app.sequence(&s.seq, &path, dets, Some(&needed))
}

/// The `--val-data` sequences' detection embeddings (their --val-frames, the boxes `reads`
/// names), for an appearance model: it validates on real embeddings only, so a sequence without
/// frame images is an error that names it.
fn embed_held_out(
    a: &TrainArgs,
    app: &crate::appearance::Appearance,
    val: &mut [SeqData],
    reads: Reads,
) -> Result<()> {
    for s in val.iter_mut() {
        s.emb = embed(a, app, s, false, &read_frames(a, true), reads)?;
        s.emb.as_ref().context("checked by need_images")?;
    }
    Ok(())
}

/// Stops an appearance model's training before any work when a `--val-data` sequence has no frame
/// images, naming it: it validates on real embeddings only.
fn need_images(val: Option<&[SeqData]>) -> Result<()> {
    for s in val.unwrap_or_default() {
        if !tnt_reid::has_images(&s.seq) {
            bail!(
                "--val-data {}: no frame images (img1/); an appearance model validates on real \
                 embeddings only",
                s.seq.dir.display()
            );
        }
    }
    Ok(())
}

/// Embeds every sequence's detections and gt boxes, fits the whitened PCA to `d` rows on the
/// training frames' gt boxes (none with --raw-appearance-rows), and attaches the rows (also in
/// noisy variants with --appearance-noise). Sequences without frame images are dropped or, with
/// --simulate-appearance, given simulated rows. The `held_out` (--val-data) sequences get their
/// clean rows through the same projection, and must have frame images. Returns the projection
/// to store in the model.
fn attach_appearance(
    a: &TrainArgs,
    data: &mut Vec<SeqData>,
    held_out: Option<&mut [SeqData]>,
    d: usize,
) -> Result<Option<tnt_nn::Projection>> {
    use tnt_track::appearance::{pca, Embeddings};
    need_images(held_out.as_deref())?;
    let seqs: Vec<tnt_mot::SeqDir> = data.iter().map(|s| s.seq.clone()).collect();
    let app = a.app.setup(&seqs)?.context(
        "--appearance-rows needs sequences with frame images and a re-ID model (--reid-model)",
    )?;
    let mut gt_emb = Vec::new();
    let frames = read_frames(a, false);
    for s in data.iter_mut() {
        s.emb = embed(a, &app, s, false, &frames, Reads::Frames)?;
        gt_emb.push(embed(a, &app, s, true, &frames, Reads::Frames)?);
    }
    let (mut real, mut other) = (Vec::new(), Vec::new());
    let mut real_emb = Vec::new();
    for (s, e) in data.drain(..).zip(gt_emb) {
        match (e, s.emb.is_some()) {
            (Some(e), true) => {
                real.push(s);
                real_emb.push(e);
            }
            _ => other.push(s),
        }
    }
    if real.is_empty() {
        bail!("--appearance-rows: no sequence has frame images");
    }
    if !other.is_empty() && !a.simulate_appearance {
        eprintln!(
            "note: {} sequences without frame images are left out (--simulate-appearance keeps them)",
            other.len()
        );
        other.clear();
    }
    *data = real;
    let dim = tnt_reid::DIM;
    let proj = if a.raw_rows {
        if d != dim {
            bail!("--raw-appearance-rows reads the {dim}-d embedding itself: --appearance-rows must be {dim}, not {d}");
        }
        eprintln!("appearance: the raw {dim}-d embedding rows (no projection)");
        None
    } else {
        // The PCA sees the training frames' target boxes only.
        let mut rows = Vec::new();
        for (s, e) in data.iter().zip(&real_emb) {
            let (first, last) = a.frames.resolve(s.len)?;
            for (i, r) in s.gt.iter().enumerate() {
                if (first..=last).contains(&r.frame) && r.is_target() {
                    rows.extend_from_slice(e.row(i));
                }
            }
        }
        let all = Embeddings::new(dim, rows)?;
        let fit = pca(&all, &[], d)?;
        eprintln!(
            "appearance: whitened PCA {dim} -> {d} on {} training gt boxes ({:.1}% of the variance)",
            all.len(),
            100.0 * fit.explained
        );
        Some(tnt_nn::Projection::new(dim, d, fit.mean, fit.basis)?)
    };
    let sigmas: Vec<f64> = if a.appearance_noise > 0.0 {
        [0.0, 0.25, 0.5, 1.0]
            .iter()
            .map(|k| k * a.appearance_noise)
            .collect()
    } else {
        vec![0.0]
    };
    let mut rng = Rng::new(a.seed ^ 0xa99e_a4a2);
    // Embeddings to rows, through the projection (the same for training and held-out rows).
    let rows =
        |x: &Embeddings| crate::nn::rows_through(proj.as_ref(), d, x).map_err(anyhow::Error::msg);
    for (s, e) in data.iter_mut().zip(&real_emb) {
        let det = s.emb.as_ref().context("embeddings present")?;
        for &sigma in &sigmas {
            let mut rows_of = |x: &Embeddings| {
                if sigma > 0.0 {
                    rows(&x.clone().into_noisy(sigma, &mut rng))
                } else {
                    rows(x)
                }
            };
            let g = rows_of(e)?;
            let r = rows_of(det)?;
            s.gt_rows.push(g);
            s.det_rows.push(r);
        }
    }
    if !other.is_empty() {
        simulate_rows(a, data, &mut other, &mut rng)?;
        data.extend(other);
    }
    if let Some(val) = held_out {
        embed_held_out(a, &app, val, Reads::Frames)?;
        for s in val.iter_mut() {
            let gt = embed(a, &app, s, true, &read_frames(a, true), Reads::Frames)?
                .context("embeddings of the gt boxes")?;
            let det = s.emb.as_ref().context("embeddings present")?;
            s.gt_rows = vec![rows(&gt)?];
            s.det_rows = vec![rows(det)?];
        }
    }
    Ok(proj)
}

/// Gives the sequences `other` (no frame images) simulated rows from the statistics of the real
/// rows of `real` (their clean gt rows and detection rows, training frames).
fn simulate_rows(
    a: &TrainArgs,
    real: &[SeqData],
    other: &mut [SeqData],
    rng: &mut Rng,
) -> Result<()> {
    use tnt_track::appsim::{AppearanceStats, RealRows};
    let mut inputs = Vec::new();
    for s in real {
        let (Some(gt_rows), Some(det_rows)) = (s.gt_rows.first(), s.det_rows.first()) else {
            continue;
        };
        inputs.push(RealRows {
            gt: &s.gt,
            gt_rows,
            dets: &s.dets,
            det_rows,
            frames: a.frames.resolve(s.len)?,
        });
    }
    let st = AppearanceStats::measure(&inputs)?;
    let avg = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    eprintln!(
        "appearance simulated for {} sequences from {} real identities ({} boxes): mean per-row variance \
         between identities {:.3}, drift {:.3} (rho {:.3}), noise {:.3}, detection crop {:.3}",
        other.len(),
        st.identities,
        st.boxes,
        avg(&st.between),
        avg(&st.drift_var),
        avg(&st.drift_rho),
        avg(&st.noise_var),
        avg(&st.crop_var)
    );
    for s in other.iter_mut() {
        let gt_rows = st.simulate_gt(&s.gt, rng);
        s.det_rows = vec![st.simulate_detections(&s.dets, &s.gt, &gt_rows, rng)];
        s.gt_rows = vec![gt_rows];
    }
    Ok(())
}

/// Applies `--net-set key=value` overrides (JSON values) to a network configuration.
fn override_net(net: TrackletNetConfig, sets: &[String]) -> Result<TrackletNetConfig> {
    if sets.is_empty() {
        return Ok(net);
    }
    let mut v = net.editable_json();
    for s in sets {
        let (k, val) = s
            .split_once('=')
            .with_context(|| format!("--net-set {s}: expected KEY=VALUE"))?;
        let k = k.trim();
        let obj = v.as_object_mut().context("network configuration")?;
        if !obj.contains_key(k) {
            bail!(
                "--net-set {s}: no field `{k}` (fields: {})",
                obj.keys().cloned().collect::<Vec<_>>().join(", ")
            );
        }
        let parsed: serde_json::Value = serde_json::from_str(val.trim())
            .with_context(|| format!("--net-set {s}: `{}` is not a JSON value", val.trim()))?;
        obj.insert(k.to_string(), parsed);
    }
    let net: TrackletNetConfig =
        serde_json::from_value(v).context("--net-set: the configuration no longer parses")?;
    net.validate()?;
    Ok(net)
}

/// Rejects numeric options outside their range before any data is read.
fn check_args(a: &TrainArgs) -> Result<()> {
    let real = |name: &str, v: f64, ok: bool, expected: &str| -> Result<()> {
        if v.is_finite() && ok {
            Ok(())
        } else {
            bail!("--{name} {v}: expected {expected}")
        }
    };
    real("lr", a.lr, a.lr > 0.0, "a learning rate > 0")?;
    real("l2", a.l2, a.l2 >= 0.0, "a penalty >= 0")?;
    real("link-prior", a.link_prior, true, "a finite number")?;
    real("jitter-power", a.jitter_power, true, "a finite number")?;
    for (name, v) in [("edges", a.edges), ("hard-negatives", a.hard_negatives)] {
        real(name, v, (0.0..=1.0).contains(&v), "a fraction in 0..=1")?;
    }
    real(
        "appearance-noise",
        a.appearance_noise,
        a.appearance_noise >= 0.0,
        "a standard deviation >= 0",
    )?;
    for (name, v, least) in [
        ("steps", a.steps, 1),
        ("batch", a.batch, 2),
        ("checkpoint-every", a.checkpoint_every, 1),
        ("edge-rounds", a.edge_rounds, 1),
        ("eval-every", a.eval_every.unwrap_or(1), 1),
    ] {
        if v < least {
            bail!("--{name} {v}: expected a whole number >= {least}");
        }
    }
    if matches!(a.arch.as_str(), "linear" | "appearance")
        && (a.eval_every.is_some() || a.curve.is_some() || a.plot.is_some())
    {
        bail!(
            "--eval-every, --curve and --plot draw TrackletNet's training curve; --arch {} is \
             fitted in one go and has none",
            a.arch
        );
    }
    Ok(())
}

/// Runs `tnt train`.
pub fn run(a: TrainArgs) -> Result<()> {
    check_args(&a)?;
    for p in [Some(&a.out), a.curve.as_ref(), a.plot.as_ref()]
        .into_iter()
        .flatten()
    {
        crate::outputs::check_writable(p)?;
    }
    let cfg = crate::settings::load(a.config.as_deref(), &a.set)?;
    let d = a.appearance_rows;
    if d == 0 && (a.simulate_appearance || a.raw_rows || a.appearance_noise > 0.0) {
        bail!("--simulate-appearance, --raw-appearance-rows and --appearance-noise need --appearance-rows D");
    }
    let mut net = match a.arch.as_str() {
        "fast" => TrackletNetConfig::fast(d),
        "paper" => TrackletNetConfig::paper(d),
        "linear" => return run_linear(&a, &cfg, &load(&a, &cfg)?),
        "appearance" => return run_appearance(&a, &cfg, load(&a, &cfg)?),
        other => bail!("--arch {other}: expected fast, paper, linear or appearance"),
    };
    net = override_net(net, &a.net_set)?;
    net.link_prior = a.link_prior;
    net.validate()?;
    let mut data = load(&a, &cfg)?;
    let mut held_out = load_val_data(&a, &cfg)?;
    let projection = if d > 0 {
        let p = attach_appearance(&a, &mut data, held_out.as_deref_mut(), d)?;
        if p.is_some() {
            net = net.with_projection(tnt_reid::DIM);
        }
        p
    } else {
        None
    };
    let val_data = held_out.as_deref().unwrap_or(&data);
    let train = sequences(&data, a.frames, usize::MAX)?;
    let val = sequences(val_data, a.val_frames, 1)?;
    let scfg = SamplerConfig {
        window: net.window,
        hard_negatives: a.hard_negatives,
        appearance_rows: d,
        relative_rows: net.relative_rows,
        ..Default::default()
    };
    let mut sampler = PairSampler::new(train, scfg.clone(), a.seed);
    // Validation on the tracker's own edges of --val-frames (unaugmented): the pairs that matter.
    let val_edges = edge_pool(val_data, &cfg, a.val_frames, 1, a.seed)?;
    let val_edge_batch = to_pair_batch(
        val_edges.all(net.rows(), net.window, net.relative_rows),
        true,
    );
    if val_edge_batch.b == 0 {
        eprintln!(
            "note: the tracker makes no graph edges in {}; only the validation pairs are scored",
            val_label(&a, val_data)
        );
    }
    if a.edges > 0.0 {
        let pool = edge_pool(&data, &cfg, a.frames, a.edge_rounds, a.seed)?;
        let (s, d) = pool.counts();
        eprintln!(
            "tracker edges from {}: {s} same-object, {d} two-object ({} rounds); {:.0}% of windows",
            a.frames,
            a.edge_rounds,
            100.0 * a.edges
        );
        sampler = sampler.with_edges(pool, a.edges.min(1.0));
    }
    let mut val_sampler = PairSampler::new(
        val,
        SamplerConfig {
            gap_noise: false,
            ..scfg
        },
        a.seed ^ 0x5eed,
    );
    let val_batch = to_pair_batch(val_sampler.batch(a.val_pairs), true);
    let tcfg = TrainConfig {
        lr: a.lr,
        decay_steps: a.decay_steps,
        seed: a.seed,
        ..Default::default()
    };
    let mut trainer =
        Trainer::new_on(&net, tcfg, crate::device::get()?).context("building the network")?;
    if let Some(p) = projection {
        trainer.set_projection(p)?;
    }
    eprintln!(
        "training TrackletNet `{}` ({} parameters) for {} steps of {} pairs; validation: {} pairs from {}",
        a.arch,
        trainer.model().param_count(),
        a.steps,
        a.batch,
        val_batch.b,
        val_label(&a, val_data)
    );
    let bar = crate::report::progress(
        a.steps as u64,
        "{bar:30} {pos}/{len} steps {msg} [{elapsed_precise}<{eta_precise}]",
    );
    let t0 = Instant::now();
    let (mut ema_loss, mut ema_acc) = (0.7f64, 0.5f64);
    // The training curve, and the steps' summed loss and accuracy since its last point.
    let mut curve: Vec<CurvePoint> = Vec::new();
    let (mut sum_loss, mut sum_acc, mut since) = (0.0f64, 0.0f64, 0usize);
    let on = val_label(&a, val_data);
    let caption = format!(
        "tnt train --arch {}: {} steps of {} pairs, seed {}, validation on {on}",
        a.arch, a.steps, a.batch, a.seed
    );
    for step in 1..=a.steps {
        let batch = to_pair_batch(sampler.batch(a.batch), true);
        let lr = trainer.lr();
        let (loss, acc) = trainer.try_step(&batch)?;
        if !loss.is_finite() {
            bar.abandon();
            bail!(
                "training diverged at step {step}: the loss is {loss} (learning rate {lr:.0e}; try a \
                 lower --lr). The weights are no longer numbers, so nothing more is written"
            );
        }
        ema_loss = 0.98 * ema_loss + 0.02 * loss as f64;
        ema_acc = 0.98 * ema_acc + 0.02 * acc as f64;
        (sum_loss, sum_acc, since) = (sum_loss + loss as f64, sum_acc + acc as f64, since + 1);
        bar.set_message(format!(
            "loss {ema_loss:.3} acc {ema_acc:.3} lr {:.0e}",
            trainer.lr()
        ));
        bar.inc(1);
        let checkpoint = step % a.checkpoint_every == 0 || step == a.steps;
        if checkpoint || a.eval_every.is_some_and(|k| step % k == 0) {
            let (vl, va, probs) = trainer.try_evaluate(&val_batch)?;
            let auc = roc_auc(&probs, val_batch.labels.as_deref().unwrap_or_default());
            let (el, ea, eauc) = if val_edge_batch.b == 0 {
                (f32::NAN, f32::NAN, f64::NAN)
            } else {
                let (el, ea, eprobs) = trainer.try_evaluate(&val_edge_batch)?;
                let labels = val_edge_batch.labels.as_deref().unwrap_or_default();
                (el, ea, roc_auc(&eprobs, labels))
            };
            curve.push(CurvePoint {
                step,
                lr,
                train_loss: sum_loss / since as f64,
                train_acc: sum_acc / since as f64,
                val_loss: vl as f64,
                val_acc: va as f64,
                val_auc: auc,
                edge_loss: el as f64,
                edge_acc: ea as f64,
                edge_auc: eauc,
                seconds: t0.elapsed().as_secs_f64(),
            });
            (sum_loss, sum_acc, since) = (0.0, 0.0, 0);
            if let Some(p) = &a.curve {
                write_atomic(p, crate::curve::to_csv(&curve).as_bytes())
                    .with_context(|| format!("writing the training curve {}", p.display()))?;
            }
            if let Some(p) = &a.plot {
                write_atomic(
                    p,
                    crate::curve::to_svg(&curve, a.steps, &caption).as_bytes(),
                )
                .with_context(|| format!("writing the training plot {}", p.display()))?;
            }
            let edges = if val_edge_batch.b == 0 {
                "val edges: none".to_string()
            } else {
                format!(
                    "val edges ({}) loss {el:.4} acc {ea:.4} AUC {eauc:.4}",
                    val_edge_batch.b
                )
            };
            let msg = format!(
                "step {step}: train loss {ema_loss:.4} acc {ema_acc:.4} | val pairs loss {vl:.4} acc {va:.4} AUC {auc:.4} | {edges} | {:.0} s",
                t0.elapsed().as_secs_f64()
            );
            tracing::info!("{msg}");
            if !checkpoint {
                continue;
            }
            bar.suspend(|| eprintln!("{msg}"));
            let ckpt = if step == a.steps {
                a.out.clone()
            } else {
                a.out.with_extension(format!("step{step}.safetensors"))
            };
            trainer
                .save(&ckpt)
                .with_context(|| format!("saving {}", ckpt.display()))?;
        }
    }
    bar.finish_and_clear();
    eprintln!(
        "saved {} after {:.0} s",
        a.out.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
