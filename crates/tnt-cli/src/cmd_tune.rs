//! `tnt tune`: settings chosen on ground truth. Every point of a grid of settings tracks every
//! sequence and is scored; with `--refit`, leave one sequence out: the linear edge model is fitted
//! afresh on the other sequences for each held-out one, as `tnt train --arch linear` fits it.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use clap::Args;
use rayon::prelude::*;
use tnt_mot::{EvalOptions, FrameSel, GtSeq, Metrics, Numbering, SeqDir, Value};
use tnt_track::config::CostKind;
use tnt_track::cost::EdgeScorer;
use tnt_track::linear::LinearCost;
use tnt_track::TrackerConfig;

use crate::cmd_train::{fit_linear, load_seqs, LinearFit, SeqData};
use crate::intervals::{BlockArgs, Intervals};
use crate::settings::{self, Preset};

/// Arguments of `tnt tune`.
#[derive(Args, Debug)]
#[command(after_help = "\
Examples:
  # The mot17 preset's two settings, leave one sequence out on the MOT17 first halves, with each
  # fold's model fitted as the preset's built-in model is (docs/results.md, The mot17 preset):
  tnt tune ../shared/data/MOT17/train --refit --fit-with base --train-set ego_motion=false \\
    --jitter-power 0.5 --grid iou_thresh=0.5,0.6 --grid hold=0,15 --out best.toml
  # One setting around the preset, with its built-in model (no refit):
  tnt tune ../shared/data/MOT17/train --preset mot17 --grid max_gap=60,90,120
  # ... with intervals for each point's difference from the first (max_gap = 60):
  tnt tune ../shared/data/MOT17/train --preset mot17 --grid max_gap=60,90,120 --ci 2000
  # ... and as a picture: the metrics against max_gap, a line per value of hold, with intervals:
  tnt tune ../shared/data/MOT17/train --preset mot17 --grid max_gap=60,90,120 --grid hold=0,15 \
    --ci 2000 --plot tune.svg

Every combination of the --grid values is a point. The points are ranked by --rank over all the
sequences combined (TrackEval's combination, as `tnt eval` prints it). Only --frames is tracked
and scored (default first-half, the tuning split of ../shared/data/README.md). Sequences are
tracked with location features only (no re-ID embeddings); camera motion is estimated as in
`tnt track`.")]
pub struct TuneArgs {
    /// Benchmark roots or sequence folders with gt/gt.txt (one or more).
    #[arg(required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// Only these sequences, comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub seqs: Option<Vec<String>>,
    /// Frames to track and score; with --refit also the frames the models are fitted on.
    #[arg(long, default_value = "first-half", value_parser = FrameSel::parse)]
    pub frames: FrameSel,
    /// Detection file, relative to each sequence folder.
    #[arg(long, default_value = "det/det.txt")]
    pub det: PathBuf,
    /// Settings and built-in edge model every point starts from, as in `tnt track`.
    #[arg(long, value_enum, default_value = "default")]
    pub preset: Preset,
    /// TOML settings file (a `[tracker]` table), applied after the preset.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override one setting at every point, e.g. --set max_gap=60 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// One axis of the grid: a setting and its values, comma-separated, each in TOML syntax as in
    /// --set (repeatable; the points are every combination).
    #[arg(long = "grid", value_name = "KEY=V1,V2,...")]
    pub grid: Vec<String>,
    /// Leave one sequence out: fit the linear edge model on the other sequences for each held-out
    /// sequence and point. The fit sees the default settings (not the preset's, as for the
    /// built-in models), --config, --set, the point (see --fit-with) and --train-set. Without
    /// it, every point uses the preset's edge model or --model.
    #[arg(long)]
    pub refit: bool,
    /// With --refit: whether the models are fitted on tracklets made with the point's settings
    /// (`point`: each point is judged with a model of its own) or without them (`base`: as the
    /// `mot17` preset's model, fitted at the default `iou_thresh` and used at 0.6).
    #[arg(long, value_enum, default_value = "point")]
    pub fit_with: FitWith,
    /// With --refit: override one setting for the tracklets the models are fitted on, and only
    /// there (repeatable; the built-in models were fitted with ego_motion=false).
    #[arg(long = "train-set", value_name = "KEY=VALUE")]
    pub train_set: Vec<String>,
    /// With --refit: the models' jitter power (as `tnt train --jitter-power`) [default: that of
    /// the preset's built-in model].
    #[arg(long, allow_negative_numbers = true)]
    pub jitter_power: Option<f64>,
    /// With --refit: L2 penalty of the models' weights.
    #[arg(long, default_value_t = 1.0)]
    pub l2: f64,
    /// With --refit: the models' link prior.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub link_prior: f64,
    /// With --refit: tracklet-generation rounds per training sequence (round 0 unaugmented).
    #[arg(long, default_value_t = 1, value_parser = crate::at_least::<usize>(1))]
    pub edge_rounds: usize,
    /// Without --refit: the edge model file of every point (as `tnt track --model`).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// The metric that ranks the points.
    #[arg(long, value_enum, default_value = "hota")]
    pub rank: Rank,
    /// Also print every point's score on each sequence (the CSV always has them).
    #[arg(long)]
    pub per_seq: bool,
    /// Output: an aligned `table`, or `csv` (one row per point and sequence, `COMBINED` rows for
    /// all sequences, metrics as fractions as in `tnt eval --format csv`).
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
    /// Write the best point's settings (--set and the point) as a TOML file for
    /// `tnt track --config` (written atomically).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw the points as SVG: HOTA, IDF1 and MOTA against the first --grid axis, one line per
    /// combination of the others; with --ci, each point's paired interval of its difference from
    /// the first point, about that point's value (written atomically).
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Also give intervals for every point's HOTA, IDF1 and MOTA, and for its difference from the
    /// first point, from this many resamples of blocks of frames redrawn within each sequence (a
    /// paired block bootstrap, as `tnt eval --bootstrap`).
    #[arg(long, value_name = "RESAMPLES", value_parser = crate::intervals::resamples)]
    pub ci: Option<usize>,
    /// The intervals' blocks, coverage and seed.
    #[command(flatten)]
    pub blocks: BlockArgs,
    /// Also track this many occluded copies of every sequence at every point (0: none): the
    /// copies lose each gt person's detections over random runs of frames, as if hidden, and
    /// are tracked with the same edge models (with --refit, the held-out sequence's fold model,
    /// fitted on the unchanged others). Their scores get columns of their own (oHOTA, ...).
    #[arg(long, default_value_t = 0, value_name = "COPIES")]
    pub occlude: usize,
    /// With --occlude: how the copies' hidden runs are drawn.
    #[command(flatten)]
    pub occlusion: crate::cmd_synth::OcclusionArgs,
}

/// How `tnt tune` prints its points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// An aligned table with the best point named last.
    Table,
    /// Comma-separated values.
    Csv,
}

/// Which settings the tracklets of `tnt tune --refit`'s fits are made with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FitWith {
    /// The point's settings too.
    Point,
    /// Only the defaults, --config, --set and --train-set.
    Base,
}

/// The metric that ranks `tnt tune`'s points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Rank {
    /// HOTA.
    Hota,
    /// IDF1.
    Idf1,
    /// MOTA.
    Mota,
}

impl Rank {
    /// The metric's name in [`Metrics::get`].
    fn metric(self) -> &'static str {
        match self {
            Rank::Hota => "HOTA",
            Rank::Idf1 => "IDF1",
            Rank::Mota => "MOTA",
        }
    }
}

/// One grid axis: a setting and its values (TOML syntax).
type Axis = (String, Vec<String>);

/// Parses the `--grid` axes, refusing a missing `=`, an empty value and a setting named twice.
fn axes(grid: &[String]) -> Result<Vec<Axis>> {
    let mut out: Vec<Axis> = Vec::new();
    for g in grid {
        let (k, vs) = g
            .split_once('=')
            .with_context(|| format!("--grid {g}: expected KEY=V1,V2,..."))?;
        let k = settings::setting_name(k);
        let values: Vec<String> = vs.split(',').map(|v| v.trim().to_string()).collect();
        if k.is_empty() || values.iter().any(|v| v.is_empty()) {
            bail!("--grid {g}: expected KEY=V1,V2,... with no empty value");
        }
        if out.iter().any(|(o, _)| *o == k) {
            bail!("--grid {g}: `{k}` is already an axis of the grid");
        }
        out.push((k, values));
    }
    Ok(out)
}

/// Every combination of the axes' values, the first axis slowest (one empty point without axes).
fn points(axes: &[Axis]) -> Vec<Vec<(String, String)>> {
    axes.iter().fold(vec![Vec::new()], |acc, (k, values)| {
        acc.iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push((k.clone(), v.clone()));
                    q
                })
            })
            .collect()
    })
}

/// A point's settings: for tracking (preset, --config, --set, the point) and, with --refit, for
/// the tracklets the models are fitted on (defaults, --config, --set, the point, --train-set).
struct Point {
    values: Vec<(String, String)>,
    track: TrackerConfig,
    train: Option<TrackerConfig>,
}

impl Point {
    fn new(a: &TuneArgs, values: Vec<(String, String)>) -> Result<Point> {
        let grid: Vec<String> = values.iter().map(|(k, v)| format!("{k}={v}")).collect();
        let base: Vec<(&str, &str)> = a
            .set
            .iter()
            .map(|s| ("--set", s.as_str()))
            .chain(grid.iter().map(|g| ("--grid", g.as_str())))
            .collect();
        let mut track = settings::load_labelled(a.preset, a.config.as_deref(), &base)?;
        crate::cmd_track::cost_for_model(&mut track, a.model.as_deref(), &a.set);
        let train = if a.refit {
            if track.cost != CostKind::Linear {
                bail!(
                    "--refit fits the linear edge model, but the settings ask for cost = {:?}",
                    track.cost
                );
            }
            let with: Vec<(&str, &str)> = base
                .iter()
                .copied()
                .filter(|&(flag, _)| flag == "--set" || a.fit_with == FitWith::Point)
                .chain(a.train_set.iter().map(|s| ("--train-set", s.as_str())))
                .collect();
            Some(settings::load_labelled(
                Preset::Default,
                a.config.as_deref(),
                &with,
            )?)
        } else {
            None
        };
        Ok(Point {
            values,
            track,
            train,
        })
    }

    /// `key = value, ...`, or `(the base settings)`.
    fn label(&self) -> String {
        if self.values.is_empty() {
            return "(the base settings)".into();
        }
        settings_text(&self.values)
    }
}

/// `key = value, ...` (empty without values).
fn settings_text(values: &[(String, String)]) -> String {
    values
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A metric of `m` as a percentage (fractions) or a count.
fn value(m: &Metrics, name: &str) -> f64 {
    match m.get(name) {
        Some(Value::Float(v)) => 100.0 * v,
        Some(Value::Int(i)) => i as f64,
        None => f64::NAN,
    }
}

/// Runs `tnt tune`.
pub fn run(a: TuneArgs) -> Result<()> {
    if !a.refit
        && (!a.train_set.is_empty()
            || a.fit_with != FitWith::Point
            || a.jitter_power.is_some()
            || a.l2 != 1.0
            || a.link_prior != 1.0
            || a.edge_rounds != 1)
    {
        bail!(
            "--fit-with, --train-set, --jitter-power, --l2, --link-prior and --edge-rounds belong \
             to --refit"
        );
    }
    a.blocks.check(a.ci.is_some(), "--ci")?;
    if a.refit && a.model.is_some() {
        bail!("--model gives every point one edge model; --refit fits one per fold instead");
    }
    let axes = axes(&a.grid)?;
    let pts: Vec<Point> = points(&axes)
        .into_iter()
        .map(|v| Point::new(&a, v))
        .collect::<Result<_>>()?;
    for p in [a.out.as_ref(), a.plot.as_ref()].into_iter().flatten() {
        crate::outputs::check_writable(p)?;
    }
    let mut seqs: Vec<SeqDir> = Vec::new();
    for root in &a.data {
        seqs.extend(tnt_mot::discover(root, a.seqs.as_deref())?);
    }
    if seqs.is_empty() {
        bail!("no sequences found");
    }
    crate::cmd_train::check_frames(&seqs, &[("--frames", a.frames)])?;
    if a.refit && seqs.len() < 2 {
        bail!("--refit leaves one sequence out: it needs at least two sequences");
    }
    let gts = tnt_mot::eval::load_all_gt(&seqs).context("tnt tune scores against gt/gt.txt")?;
    let read_dets = read_detections(&a, &seqs, &gts)?;
    let jitter_power = match a.jitter_power {
        Some(p) => p,
        None => crate::nn::linear_model(None, a.preset)?.jitter_power,
    };
    let fit = LinearFit {
        frames: a.frames,
        rounds: a.edge_rounds,
        seed: 0,
        l2: a.l2,
        link_prior: a.link_prior,
        jitter_power,
    };
    let bar = crate::report::progress(
        (pts.len() * seqs.len()) as u64,
        "{bar:30} {pos}/{len} sequences tracked and scored {msg}",
    );
    // The training sequences as read under the settings reading depends on (score scale and
    // camera motion), so that points which leave those alone share one reading.
    let mut read: Vec<(String, Arc<Vec<SeqData>>)> = Vec::new();
    // Per point: the metrics of every sequence, in order, and with --ci its blocks' metrics.
    let mut scores: Vec<Vec<Metrics>> = Vec::with_capacity(pts.len());
    let mut blocks: Vec<Vec<Vec<Metrics>>> = Vec::with_capacity(pts.len());
    // Per point: per sequence, the metrics of each of its occluded copies.
    let mut occ_scores: Vec<Vec<Vec<Metrics>>> = Vec::with_capacity(pts.len());
    let block_frames = a.ci.and(a.blocks.scored_blocks());
    for p in &pts {
        let models = match &p.train {
            Some(cfg) => {
                let key = format!("{:?} {:?} {:?}", cfg.score_norm, cfg.rank_floor, cfg.motion);
                let data = match read.iter().find(|(k, _)| *k == key) {
                    Some((_, d)) => d.clone(),
                    None => {
                        let d = Arc::new(load_seqs(seqs.clone(), &a.det, cfg, false)?);
                        read.push((key, d.clone()));
                        d
                    }
                };
                Models::Refit(data, cfg)
            }
            None => Models::Shared(crate::cmd_track::scorer(
                &p.track,
                a.model.as_deref(),
                a.preset,
            )?),
        };
        let per_seq = (0..seqs.len())
            .into_par_iter()
            .map(|k| {
                let fold;
                let scorer: &dyn EdgeScorer = match &models {
                    Models::Shared(s) => s.as_ref(),
                    Models::Refit(data, cfg) => {
                        let others: Vec<&SeqData> = (0..data.len())
                            .filter(|&j| j != k)
                            .map(|j| &data[j])
                            .collect();
                        let model = fit_linear(&others, cfg, &fit).with_context(|| {
                            format!("fitting the edge model without {}", seqs[k].name())
                        })?;
                        fold = LinearCost {
                            model,
                            cfg: p.track.clone(),
                        };
                        &fold
                    }
                };
                let (real, copies) = &read_dets[k];
                let score = |dets: &[tnt_mot::Detection], blocks| {
                    let (seq, gt) = (&seqs[k], &gts[k]);
                    let det = (a.det.as_path(), dets, real.as_slice());
                    score_sequence(seq, gt, det, a.frames, blocks, &p.track, scorer)
                };
                let r = score(real, block_frames)?;
                let occluded = copies
                    .par_iter()
                    .map(|d| Ok(score(d, None)?.metrics))
                    .collect::<Result<Vec<Metrics>>>()?;
                bar.inc(1);
                Ok((r, occluded))
            })
            .collect::<Result<Vec<(tnt_mot::SeqResult, Vec<Metrics>)>>>()?;
        let mut m = Vec::with_capacity(seqs.len());
        let mut b = Vec::with_capacity(seqs.len());
        let mut o = Vec::with_capacity(seqs.len());
        for (r, occluded) in per_seq {
            b.push(a.blocks.units(&r.metrics, r.blocks));
            m.push(r.metrics);
            o.push(occluded);
        }
        scores.push(m);
        blocks.push(b);
        occ_scores.push(o);
    }
    bar.finish_and_clear();
    let combined: Vec<Metrics> = scores.iter().map(|s| Metrics::combine(s)).collect();
    let occluded = (a.occlude > 0).then(|| Occluded::new(&occ_scores));
    let best = best_point(&combined, a.rank);
    let intervals = match a.ci {
        Some(n) => {
            let refs: Vec<&Metrics> = combined.iter().collect();
            Some(Intervals::draw(&blocks, &refs, n, &a.blocks)?)
        }
        None => None,
    };
    match a.format {
        Format::Table => {
            print!(
                "{}",
                report(
                    &a,
                    &axes,
                    &pts,
                    &seqs,
                    &scores,
                    &combined,
                    occluded.as_ref(),
                    best
                )
            );
            if let Some(iv) = &intervals {
                let names: Vec<String> = pts.iter().map(Point::label).collect();
                print!("{}", iv.table("point", &names));
            }
        }
        Format::Csv => {
            let iv = intervals.as_ref();
            let o = occluded.as_ref();
            print!("{}", csv(&axes, &pts, &seqs, &scores, &combined, o, iv));
            eprintln!("best by {}: {}", a.rank.metric(), pts[best].label());
        }
    }
    if let Some(p) = &a.plot {
        let svg = plot(&a, &axes, seqs.len(), &combined, intervals.as_ref());
        tnt_mot::records::write_atomic(p, svg.as_bytes())
            .with_context(|| format!("writing {}", p.display()))?;
        eprintln!("wrote {}", p.display());
    }
    if let Some(out) = &a.out {
        let text = best_toml(&a, &pts[best], seqs.len(), pts.len())?;
        tnt_mot::records::write_atomic(out, text.as_bytes())
            .with_context(|| format!("writing {}", out.display()))?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}

/// Where a point's edge costs come from: one scorer for every sequence, or a linear model fitted
/// per held-out sequence on the others (read with these training settings).
enum Models<'a> {
    Shared(Box<dyn EdgeScorer>),
    Refit(Arc<Vec<SeqData>>, &'a TrackerConfig),
}

/// Tracks `seq`'s `frames` with `cfg` and `scorer` (location only) and scores the result against
/// `gt` as `tnt eval` scores the file `tnt track` writes (sorted, 3 decimals), and with
/// `block_frames` its blocks too. `det` is the detection file (relative to the sequence), the
/// detections to track (the file's, or an occluded copy of them) and the file's own detections,
/// off which camera motion is estimated as for the file.
fn score_sequence(
    seq: &SeqDir,
    gt: &GtSeq,
    (det, dets, real): (&Path, &[tnt_mot::Detection], &[tnt_mot::Detection]),
    frames: FrameSel,
    block_frames: Option<u32>,
    cfg: &TrackerConfig,
    scorer: &dyn EdgeScorer,
) -> Result<tnt_mot::SeqResult> {
    let cache = crate::camera::cache_dir(false);
    let out = crate::cmd_track::track_detections(
        seq,
        &seq.dir.join(det),
        dets.to_vec(),
        Some(real),
        frames,
        cfg,
        scorer,
        None,
        cache.as_deref(),
    )?;
    let len = seq.info.seq_length;
    let (first, last) = frames.resolve(len)?;
    let name = Path::new(seq.name());
    let text = tnt_mot::records::format_tracks(&out.records);
    let records = tnt_mot::records::parse_tracks(text.as_bytes(), name, Some(len))?;
    let opts = EvalOptions {
        benchmark: None,
        frames,
        numbering: Numbering::Original,
        block_frames,
        timeline: false,
        breakdown: false,
    };
    Ok(tnt_mot::eval::eval_records(
        gt, &records, name, &opts, first, last,
    )?)
}

/// A sequence's detections and its `--occlude` copies of them (none without --occlude).
type Copies = (Vec<tnt_mot::Detection>, Vec<Vec<tnt_mot::Detection>>);

/// Every sequence's [`Copies`], read once for all the points.
fn read_detections(a: &TuneArgs, seqs: &[SeqDir], gts: &[GtSeq]) -> Result<Vec<Copies>> {
    seqs.par_iter()
        .zip(gts)
        .map(|(seq, gt)| {
            let (dets, copies) = a.occlusion.copies_of(seq, &gt.records, &a.det, a.occlude)?;
            if a.occlude > 0 {
                let (all, kept) = (dets.len(), copies.iter().map(Vec::len).sum::<usize>());
                tracing::info!(
                    seq = seq.name(),
                    "{} occluded copies keep {:.1}% of {all} detections",
                    a.occlude,
                    100.0 * kept as f64 / (all * a.occlude).max(1) as f64
                );
            }
            Ok((dets, copies))
        })
        .collect()
}

/// The points' scores on the occluded copies: per point, per sequence (its copies combined),
/// and over every copy of every sequence.
struct Occluded {
    per_seq: Vec<Vec<Metrics>>,
    combined: Vec<Metrics>,
}

impl Occluded {
    /// Combines `scores` (per point, per sequence, per copy).
    fn new(scores: &[Vec<Vec<Metrics>>]) -> Occluded {
        Occluded {
            per_seq: scores
                .iter()
                .map(|p| p.iter().map(|c| Metrics::combine(c)).collect())
                .collect(),
            combined: scores
                .iter()
                .map(|p| Metrics::combine_refs(&p.iter().flatten().collect::<Vec<_>>()))
                .collect(),
        }
    }
}

/// The index of the point whose `combined` metrics score highest on `rank` (the first on a tie).
fn best_point(combined: &[Metrics], rank: Rank) -> usize {
    let score = |k: usize| value(&combined[k], rank.metric());
    (1..combined.len()).fold(0, |b, k| if score(k) > score(b) { k } else { b })
}

/// What was run: the sequences, frames, how the edge models were fitted, the points, the preset.
fn headline(a: &TuneArgs, n_seqs: usize, n_points: usize) -> String {
    let how = if a.refit {
        "leave one sequence out (the linear edge model fitted on the others for each)"
    } else {
        "one edge model for all"
    };
    format!(
        "tnt tune: {n_seqs} sequence{}, {}, {how}; {n_points} point{}, preset {}",
        if n_seqs == 1 { "" } else { "s" },
        a.frames,
        if n_points == 1 { "" } else { "s" },
        a.preset.name()
    )
}

/// `tnt tune --plot`'s picture: the points' HOTA, IDF1 and MOTA against the first axis, a line
/// per combination of the other axes, and with intervals each point's paired difference from
/// the first point.
fn plot(
    a: &TuneArgs,
    axes: &[Axis],
    n_seqs: usize,
    combined: &[Metrics],
    intervals: Option<&Intervals>,
) -> String {
    let (x_name, x_values) = match axes.first() {
        Some((k, vs)) => (Some(k.as_str()), vs.clone()),
        None => (None, vec!["base".to_string()]),
    };
    let rest = axes.get(1..).unwrap_or_default();
    let series: Vec<String> = points(rest).iter().map(|p| settings_text(p)).collect();
    let values: Vec<[f64; 3]> = combined
        .iter()
        .map(|m| [value(m, "HOTA"), value(m, "IDF1"), value(m, "MOTA")])
        .collect();
    let bars: Option<Vec<[(f64, f64); 3]>> = intervals.map(|iv| {
        (0..combined.len())
            .map(|t| {
                std::array::from_fn(|m| {
                    let (v0, d) = (iv.points[0][m], iv.spreads[t].diff[m]);
                    (100.0 * (v0 + d.lo), 100.0 * (v0 + d.hi))
                })
            })
            .collect()
    });
    let mut caption = headline(a, n_seqs, combined.len());
    if let Some(iv) = intervals {
        caption = format!("{caption}\n{}", iv.caption().lines().next().unwrap_or(""));
    }
    crate::tune_plot::to_svg(&crate::tune_plot::TunePlot {
        x_name,
        x_values: &x_values,
        series: &series,
        values: &values,
        bars: bars.as_deref(),
        caption: &caption,
    })
}

/// The table of points: one column per axis, then HOTA, IDF1, MOTA and IDSW of all sequences
/// combined (and of each sequence with --per-seq), the same on the occluded copies, and the best
/// point.
#[allow(clippy::too_many_arguments)]
fn report(
    a: &TuneArgs,
    axes: &[Axis],
    pts: &[Point],
    seqs: &[SeqDir],
    scores: &[Vec<Metrics>],
    combined: &[Metrics],
    occluded: Option<&Occluded>,
    best: usize,
) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(out, "{}", headline(a, seqs.len(), pts.len()));
    if occluded.is_some() {
        let _ = writeln!(out, "{}", occlusion_line(a));
    }
    let widths: Vec<usize> = axes
        .iter()
        .map(|(k, vs)| vs.iter().map(|v| v.len()).max().unwrap_or(0).max(k.len()) + 2)
        .collect();
    let seq_w = seqs
        .iter()
        .map(|s| s.name().len())
        .max()
        .unwrap_or(8)
        .max(8)
        + 2;
    let mut header = String::new();
    if a.per_seq {
        let _ = write!(header, "{:<seq_w$}", "sequence");
    }
    for ((k, _), w) in axes.iter().zip(&widths) {
        let _ = write!(header, "{k:<w$}");
    }
    let _ = write!(
        out,
        "{header}{:>8}{:>8}{:>8}{:>7}",
        "HOTA", "IDF1", "MOTA", "IDSW"
    );
    if occluded.is_some() {
        let _ = write!(
            out,
            "{:>9}{:>8}{:>8}{:>7}",
            "oHOTA", "oIDF1", "oMOTA", "oIDSW"
        );
    }
    out.push('\n');
    let cells = |out: &mut String, m: &Metrics| {
        let _ = write!(
            out,
            "{:>8.2}{:>8.2}{:>8.2}{:>7}",
            value(m, "HOTA"),
            value(m, "IDF1"),
            value(m, "MOTA"),
            value(m, "IDSW")
        );
    };
    let row =
        |out: &mut String, name: Option<&str>, p: &Point, m: &Metrics, o: Option<&Metrics>| {
            if let Some(n) = name {
                let _ = write!(out, "{n:<seq_w$}");
            }
            for ((_, v), w) in p.values.iter().zip(&widths) {
                let _ = write!(out, "{v:<w$}");
            }
            cells(out, m);
            if let Some(o) = o {
                out.push(' ');
                cells(out, o);
            }
            out.push('\n');
        };
    for (k, ((p, s), all)) in pts.iter().zip(scores).zip(combined).enumerate() {
        let o_all = occluded.map(|o| &o.combined[k]);
        if a.per_seq {
            for (j, (seq, m)) in seqs.iter().zip(s).enumerate() {
                let o = occluded.map(|o| &o.per_seq[k][j]);
                row(&mut out, Some(seq.name()), p, m, o);
            }
            row(&mut out, Some("COMBINED"), p, all, o_all);
        } else {
            row(&mut out, None, p, all, o_all);
        }
    }
    let m = &combined[best];
    let _ = write!(
        out,
        "best by {}: {} ({:.2} / {:.2} / {:.2} HOTA / IDF1 / MOTA",
        a.rank.metric(),
        pts[best].label(),
        value(m, "HOTA"),
        value(m, "IDF1"),
        value(m, "MOTA")
    );
    if let Some(o) = occluded {
        let m = &o.combined[best];
        let _ = write!(
            out,
            "; occluded {:.2} / {:.2} / {:.2}",
            value(m, "HOTA"),
            value(m, "IDF1"),
            value(m, "MOTA")
        );
    }
    out.push_str(")\n");
    out
}

/// What `--occlude` tracked, for the table's second line.
fn occlusion_line(a: &TuneArgs) -> String {
    format!(
        "oHOTA ... oIDSW: {} occluded cop{} of each sequence (every gt person hidden for runs of \
         {}-{} frames, {} per 100 frames of their span; seed {}), tracked with the same models",
        a.occlude,
        if a.occlude == 1 { "y" } else { "ies" },
        a.occlusion.occlude_frames.0,
        a.occlusion.occlude_frames.1,
        a.occlusion.occlude_rate,
        a.occlusion.occlude_seed
    )
}

/// The points as CSV: `seq`, one column per axis, HOTA, IDF1, MOTA (fractions) and IDSW; every
/// sequence's row, then the point's `COMBINED` row.
fn csv(
    axes: &[Axis],
    pts: &[Point],
    seqs: &[SeqDir],
    scores: &[Vec<Metrics>],
    combined: &[Metrics],
    occluded: Option<&Occluded>,
    intervals: Option<&Intervals>,
) -> String {
    use std::fmt::Write as _;
    let cell = |v: &str| {
        if v.contains([',', '"', '\n']) {
            format!("\"{}\"", v.replace('"', "\"\""))
        } else {
            v.to_string()
        }
    };
    let mut out = String::from("seq");
    for (k, _) in axes {
        let _ = write!(out, ",{}", cell(k));
    }
    out.push_str(",HOTA,IDF1,MOTA,IDSW");
    if occluded.is_some() {
        out.push_str(",occluded_HOTA,occluded_IDF1,occluded_MOTA,occluded_IDSW");
    }
    if intervals.is_some() {
        out.push_str(&Intervals::csv_header());
    }
    out.push('\n');
    for (k, ((p, s), all)) in pts.iter().zip(scores).zip(combined).enumerate() {
        let names = seqs
            .iter()
            .map(|q| (q.name(), None))
            .chain(std::iter::once(("COMBINED", Some(k))));
        for (j, ((name, at), m)) in names.zip(s.iter().chain(std::iter::once(all))).enumerate() {
            out.push_str(&cell(name));
            for (_, v) in &p.values {
                let _ = write!(out, ",{}", cell(v));
            }
            // The sequences' rows, then the COMBINED row (`at`).
            let o = occluded.map(|o| match at {
                Some(_) => &o.combined[k],
                None => &o.per_seq[k][j],
            });
            for m in std::iter::once(m).chain(o) {
                for k in ["HOTA", "IDF1", "MOTA", "IDSW"] {
                    match m.get(k) {
                        Some(Value::Float(v)) => write!(out, ",{v}"),
                        Some(Value::Int(i)) => write!(out, ",{i}"),
                        None => write!(out, ","),
                    }
                    .expect("writing to a String");
                }
            }
            if let Some(i) = intervals {
                out.push_str(&i.csv_cells(at));
            }
            out.push('\n');
        }
    }
    out
}

/// The best point's settings (--set, then the point) as a `[tracker]` TOML document.
fn best_toml(a: &TuneArgs, p: &Point, n_seqs: usize, n_points: usize) -> Result<String> {
    let mut table = toml::Table::new();
    let set = a.set.iter().filter_map(|s| s.split_once('='));
    for (k, v) in set.chain(p.values.iter().map(|(k, v)| (k.as_str(), v.as_str()))) {
        table.insert(settings::setting_name(k), settings::toml_value(v));
    }
    let mut doc = toml::Table::new();
    doc.insert("tracker".into(), toml::Value::Table(table));
    let config = match &a.config {
        Some(c) => format!(" --config {} (first)", c.display()),
        None => String::new(),
    };
    Ok(format!(
        "# tnt tune: the best of {n_points} points by {} on {n_seqs} sequences ({}{}).\n\
         # Use with: tnt track --preset {}{config} --config THIS_FILE\n{}",
        a.rank.metric(),
        a.frames,
        if a.refit {
            ", leave one sequence out"
        } else {
            ""
        },
        a.preset.name(),
        toml::to_string(&doc).context("writing the settings as TOML")?
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_is_every_combination_first_axis_slowest() {
        let ax = axes(&["hold=0,15".into(), "iou-thresh = 0.5, 0.6".into()]).unwrap();
        assert_eq!(ax[1].0, "iou_thresh");
        let p = points(&ax);
        let flat: Vec<String> = p
            .iter()
            .map(|q| {
                q.iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect();
        assert_eq!(
            flat,
            [
                "hold=0 iou_thresh=0.5",
                "hold=0 iou_thresh=0.6",
                "hold=15 iou_thresh=0.5",
                "hold=15 iou_thresh=0.6"
            ]
        );
        assert_eq!(points(&[]), vec![Vec::new()]);
    }

    #[test]
    fn bad_axes_are_refused_with_the_axis_named() {
        for (bad, says) in [
            ("hold", "expected KEY=V1,V2"),
            ("hold=0,,15", "no empty value"),
            ("=1", "no empty value"),
        ] {
            let e = axes(&[bad.into()]).unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains(says), "{e}");
        }
        let e = axes(&["hold=0".into(), "hold=15".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("already an axis"), "{e}");
    }
}
