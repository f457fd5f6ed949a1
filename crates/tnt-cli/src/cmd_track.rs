//! `tnt track`: run the tracker on MOTChallenge sequences and write `<out>/<SEQ>.txt`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use rayon::prelude::*;
use tempfile::TempDir;
use tnt_mot::{EvalOptions, FrameSel, SeqDir};
use tnt_track::camera::MotionMode;
use tnt_track::config::CostKind;
use tnt_track::cost::{EdgeScorer, MotionCost};
use tnt_track::motion::ConstantVelocity;
use tnt_track::{RunStats, TrackerConfig};

use crate::appearance::{Appearance, AppearanceArgs};
use crate::settings;

/// Arguments of `tnt track`.
#[derive(Args, Debug)]
#[command(after_help = "\
Examples:
  tnt track ../shared/data/MOT17/train --out out/tnt --frames second-half --eval
  tnt track ../shared/data/MOT17/train --out out/tnt --eval --breakdown   # and where IDF1 is lost
  tnt track ../shared/data/MOT15/train/PETS09-S2L1 --out out/pets --set max_gap=30 --set smooth=2
  tnt track my-detections.txt --out out/mine     # a bare MOTChallenge det file, no seqinfo.ini
  tnt track street.mp4 --det street-dets.txt --out out/street   # a video and its detections
  tnt track --print-config > tnt.toml      # every setting with its default

Each sequence is tracked independently (in parallel). With --frames first-half or second-half the
tracker sees only those frames' detections, as if the sequence began there; output files keep the
sequence's original frame numbers.

A detection file given as the input is one sequence: the sequence whose det/ folder holds it (as
with --det), or else a sequence of its own, named after the file (or after the folder above its
det/ folder) and as long as its last detected frame. Frames in an img1/ folder beside the file are
used as a sequence's frames are, and give the image size; without them boxes are not clipped and
the border stages are off, unless --image-size gives the size.

A video given as the input (.mp4, .mkv, .avi, .mov, ...) needs --det FILE, its detections; its
frames are decoded by the `ffmpeg` binary into a temporary folder (under $TMPDIR, removed at the
end; one left by a killed run is removed by the next) exactly as `tnt import` makes a sequence,
and used for appearance and camera motion. The output is <VIDEO STEM>.txt. To track the same video again, or render it, `tnt import` it once.")]
pub struct TrackArgs {
    /// A benchmark root (folder of sequences, or with a train/ folder), one sequence folder, one
    /// detection file, or a video (with --det FILE).
    pub input: Option<PathBuf>,
    /// Output folder for `<SEQ>.txt`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Only these sequences, comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub seqs: Option<Vec<String>>,
    /// Frames to track: all, first-half, second-half, or A..B.
    #[arg(long, default_value = "all", value_parser = FrameSel::parse)]
    pub frames: FrameSel,
    /// Detection file, relative to each sequence folder [default: det/det.txt]; with a video
    /// as the input, the video's detection file.
    #[arg(long)]
    pub det: Option<PathBuf>,
    /// Edge model file: a TrackletNet `.safetensors` (implies `cost = "trackletnet"`) or a linear
    /// edge model `.toml` from `tnt train --arch linear` (implies `cost = "linear"`).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Settings and built-in edge model for a kind of data, applied before --config and --set:
    /// `default`, or `mot17` (tuned on the MOT17 first halves alone: `iou_thresh = 0.6`,
    /// `hold = 15` and a linear model whose errors grow with each sequence's jitter; worse on
    /// PETS09-S2L1).
    #[arg(long, value_enum, default_value = "default")]
    pub preset: settings::Preset,
    /// TOML settings file (a `[tracker]` table).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override one setting, e.g. --set max_gap=30 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Score the output against gt/gt.txt right after tracking (same frames).
    #[arg(long)]
    pub eval: bool,
    /// With --eval: also say where the IDF1 is lost, box by box, and which of the lost boxes this
    /// run's detections cover (as `tnt eval --breakdown --det`).
    #[arg(long, requires = "eval")]
    pub breakdown: bool,
    /// Also write each sequence's tracklet graph to `DIR/<SEQ>.txt`, for analysis: one line per
    /// tracklet box (`T tracklet frame x y w h`), per edge (`E tracklet tracklet cost`) and per
    /// trajectory (`C trajectory tracklets...`, the chosen links).
    #[arg(long, value_name = "DIR")]
    pub graph: Option<PathBuf>,
    /// Print every setting with its default as TOML and exit.
    #[arg(long)]
    pub print_config: bool,
    /// Image size (WIDTHxHEIGHT, e.g. 1920x1080) of sequences that give none: a seqinfo.ini
    /// without imWidth and imHeight, or a detection file without frames beside it. Boxes are then
    /// clipped to it and the border stages work.
    #[arg(long, value_name = "WxH", value_parser = parse_image_size)]
    pub image_size: Option<(u32, u32)>,
    /// Camera-motion compensation: auto (from the frames when they exist: none for a static
    /// camera, homography transfer when F is degenerate, the epipolar predictor otherwise;
    /// without frames, camera motion estimated from the tracklets when `ego_motion` is on),
    /// epipolar, homography, or velocity (no compensation at all). Overrides the `motion` setting.
    #[arg(long, value_parser = parse_motion)]
    pub motion: Option<MotionMode>,
    #[command(flatten)]
    pub app: AppearanceArgs,
}

/// Parses an `--image-size` value, `WIDTHxHEIGHT` with both at least 1.
pub fn parse_image_size(s: &str) -> std::result::Result<(u32, u32), String> {
    let side = |v: &str| v.trim().parse::<u32>().ok().filter(|&v| v >= 1);
    s.split_once(['x', 'X'])
        .and_then(|(w, h)| Some((side(w)?, side(h)?)))
        .ok_or_else(|| format!("expected WIDTHxHEIGHT in pixels, e.g. 1920x1080, got `{s}`"))
}

/// Parses a `--motion` value.
pub fn parse_motion(s: &str) -> std::result::Result<MotionMode, String> {
    match s {
        "auto" => Ok(MotionMode::Auto),
        "epipolar" => Ok(MotionMode::Epipolar),
        "homography" => Ok(MotionMode::Homography),
        "velocity" => Ok(MotionMode::Velocity),
        _ => Err(format!(
            "expected auto, epipolar, homography or velocity, got `{s}`"
        )),
    }
}

/// A `--model` file sets the cost kind (`.toml`: linear, else TrackletNet) unless `--set cost=...`
/// names one.
pub fn cost_for_model(cfg: &mut TrackerConfig, model: Option<&Path>, set: &[String]) {
    if let Some(m) = model {
        if !crate::settings::overrides_name(set, "cost") {
            cfg.cost = if m.extension().is_some_and(|e| e == "toml") {
                CostKind::Linear
            } else {
                CostKind::Trackletnet
            };
        }
    }
}

/// Builds the edge scorer the settings ask for.
pub fn scorer(
    cfg: &TrackerConfig,
    model: Option<&Path>,
    preset: settings::Preset,
) -> Result<Box<dyn EdgeScorer>> {
    match cfg.cost {
        CostKind::Motion => Ok(Box::new(MotionCost { cfg: cfg.clone() })),
        CostKind::Linear => {
            let model = crate::nn::linear_model(model, preset)?;
            Ok(Box::new(tnt_track::linear::LinearCost {
                model,
                cfg: cfg.clone(),
            }))
        }
        CostKind::Trackletnet => {
            let (scorer, app) = match model {
                Some(path) => (
                    tnt_nn::Scorer::load_on(path, crate::device::get()?).with_context(|| {
                        format!("{}: cannot load the TrackletNet model", path.display())
                    })?,
                    None,
                ),
                None => (
                    crate::nn::default_scorer()
                        .context("loading the built-in TrackletNet model")?,
                    Some(
                        crate::nn::default_app_scorer()
                            .context("loading the built-in appearance TrackletNet model")?,
                    ),
                ),
            };
            Ok(Box::new(crate::nn::TrackletNetCost {
                scorer: scorer.with_batch_size(cfg.batch_size),
                app: app.map(|s| s.with_batch_size(cfg.batch_size)),
                chunk: cfg.batch_size.max(1) * 4,
            }))
        }
    }
}

/// Appearance for tracking: the re-ID network and the edge model that stacks its similarities.
pub type AppearanceUse<'a> = Option<(&'a Appearance, &'a tnt_track::linear::LinearModel)>;

/// Tracks one sequence's selected frames; returns the records (original numbering) and stats.
pub fn track_sequence(
    seq: &SeqDir,
    det: &Path,
    frames: FrameSel,
    cfg: &TrackerConfig,
    scorer: &dyn EdgeScorer,
    app: AppearanceUse,
    camera_cache: Option<&Path>,
) -> Result<tnt_track::TrackOutput> {
    let det_path = seq.dir.join(det);
    let dets = tnt_mot::records::load_detections(&det_path, Some(seq.info.seq_length))?;
    track_detections(
        seq,
        &det_path,
        dets,
        None,
        frames,
        cfg,
        scorer,
        app,
        camera_cache,
    )
}

/// [`track_sequence`] on detections already read (from `det_path`, which names them in the
/// embedding cache), as `tnt tune` tracks them: read once for all its points, and as occluded
/// copies. Image-based camera
/// motion is estimated off the boxes of `motion_boxes` (default: `dets`): a copy's frames
/// show the people its detections hide, so it keeps its sequence's camera motion.
#[allow(clippy::too_many_arguments)]
pub fn track_detections(
    seq: &SeqDir,
    det_path: &Path,
    mut dets: Vec<tnt_mot::Detection>,
    motion_boxes: Option<&[tnt_mot::Detection]>,
    frames: FrameSel,
    cfg: &TrackerConfig,
    scorer: &dyn EdgeScorer,
    app: AppearanceUse,
    camera_cache: Option<&Path>,
) -> Result<tnt_track::TrackOutput> {
    let len = seq.info.seq_length;
    let (first, last) = frames.resolve(len)?;
    if tnt_track::detections::normalise_scores(&mut dets, cfg.score_norm, cfg.rank_floor) {
        tracing::info!(seq = seq.name(), "detection scores rank-normalised to 0..1");
    }
    let image = seq
        .info
        .image_size()
        .ok()
        .map(|(w, h)| (w as f64, h as f64));
    if image.is_none() {
        tracing::warn!(
            seq = seq.name(),
            "no image size (imWidth, imHeight in seqinfo.ini); boxes are not clipped"
        );
    }
    let motion = ConstantVelocity {
        frames: cfg.linear_pred_frames,
    };
    // Only the frame pairs between the tracked frames (window_steps reads no others).
    let pairs = (first as usize).saturating_sub(1)..(last as usize).saturating_sub(1);
    let boxes = motion_boxes.unwrap_or(&dets);
    let camera = crate::camera::sequence_motion(seq, boxes, cfg.motion, camera_cache, Some(pairs))?;
    let mut input = tnt_track::Sequence {
        detections: &dets,
        first,
        last,
        image,
        embeddings: None,
        camera: camera.as_ref().map(|c| c.0.as_slice()),
    };
    // Only the detections whose embeddings the output depends on are embedded (the cache keeps
    // the others a run has embedded before).
    let emb = match app {
        Some((a, app_model)) => {
            let read = tnt_track::read_embeddings(&input, cfg, scorer, &motion, Some(app_model))
                .map_err(|e| anyhow::anyhow!("{}: {e}", seq.name()))?;
            a.sequence(seq, det_path, &dets, Some(&read))?
        }
        None => None,
    };
    input.embeddings = emb.as_ref();
    tnt_track::track(&input, cfg, scorer, &motion, app.map(|(_, m)| m))
        .map_err(|e| anyhow::anyhow!("{}: {e}", seq.name()))
}

/// The sequences to track, the detection file relative to each, and the temporary folder that
/// holds a video's frames while it is tracked: the sequences under a folder, the one a detection
/// file stands for (`--seqs` and `--det` then make no sense and are refused), or a video's
/// frames with the `--det` file (made as `tnt import` makes a sequence).
fn inputs(input: &Path, a: &TrackArgs) -> Result<(Vec<SeqDir>, PathBuf, Option<TempDir>)> {
    if !input.is_file() {
        let det = a
            .det
            .clone()
            .unwrap_or_else(|| PathBuf::from("det/det.txt"));
        return Ok((tnt_mot::discover(input, a.seqs.as_deref())?, det, None));
    }
    if crate::cmd_import::is_video(input) {
        let Some(det) = &a.det else {
            anyhow::bail!(
                "{}: a video needs its detections: --det FILE (a MOTChallenge detection file)",
                input.display()
            );
        };
        if a.seqs.is_some() {
            anyhow::bail!(
                "{}: with a video as the input, --seqs has nothing to choose",
                input.display()
            );
        }
        let stem = input
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .filter(|s| !s.trim().is_empty())
            .unwrap_or_else(|| "video".into());
        remove_stale_video_folders(&std::env::temp_dir());
        let tmp = tempfile::Builder::new()
            .prefix(VIDEO_PREFIX)
            .tempdir()
            .context("making a temporary folder for the video's frames")?;
        std::fs::write(tmp.path().join(OWNER_FILE), std::process::id().to_string())
            .with_context(|| format!("writing {}", tmp.path().join(OWNER_FILE).display()))?;
        let dir = tmp.path().join(&stem);
        let summary = crate::cmd_import::make_sequence(&crate::cmd_import::ImportArgs {
            video: input.to_path_buf(),
            out: dir.clone(),
            det: Some(det.clone()),
            name: Some(stem),
            fps: None,
            png: false,
        })?;
        tracing::info!("{}: {summary}", input.display());
        let seq = SeqDir::open(&dir)?;
        return Ok((vec![seq], PathBuf::from("det/det.txt"), Some(tmp)));
    }
    if a.seqs.is_some() || a.det.is_some() {
        anyhow::bail!(
            "{}: with a detection file as the input, --seqs and --det have nothing to choose",
            input.display()
        );
    }
    let (mut seq, det) = SeqDir::for_detections(input)?;
    if seq.info.image_size().is_err() && tnt_reid::has_images(&seq) {
        let first = seq.image_path(1);
        let (w, h) = image::image_dimensions(&first)
            .with_context(|| format!("{}: cannot read the frame's size", first.display()))?;
        (seq.info.im_width, seq.info.im_height) = (Some(w), Some(h));
    }
    Ok((vec![seq], det, None))
}

/// Name prefix of the temporary folders that hold a video's frames while it is tracked.
const VIDEO_PREFIX: &str = "tnt-video-";

/// File in such a folder naming the process id of the `tnt` that made it.
const OWNER_FILE: &str = "owner.pid";

/// Removes the video folders that an earlier `tnt track VIDEO` left in `tmp` when it was killed
/// (SIGKILL, power loss): those whose owner process no longer runs. Where processes cannot be
/// looked up (no `/proc`), or a folder has no readable owner, it is left alone.
fn remove_stale_video_folders(tmp: &Path) {
    let proc_root = Path::new("/proc");
    if !proc_root.join("self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(tmp) else {
        return;
    };
    for entry in entries.flatten() {
        if !entry
            .file_name()
            .to_string_lossy()
            .starts_with(VIDEO_PREFIX)
        {
            continue;
        }
        let dir = entry.path();
        let owner = std::fs::read_to_string(dir.join(OWNER_FILE))
            .ok()
            .and_then(|s| s.trim().parse::<u32>().ok());
        if let Some(pid) = owner {
            if pid != std::process::id() && !proc_root.join(pid.to_string()).exists() {
                match std::fs::remove_dir_all(&dir) {
                    Ok(()) => tracing::info!(
                        "removed {}, left by a killed `tnt track` (process {pid})",
                        dir.display()
                    ),
                    Err(e) => tracing::warn!("cannot remove stale {}: {e}", dir.display()),
                }
            }
        }
    }
}

/// Runs `tnt track`.
pub fn run(a: TrackArgs) -> Result<()> {
    if a.print_config {
        print!("{}", settings::defaults_toml(a.preset));
        return Ok(());
    }
    let input = a
        .input
        .as_deref()
        .context("an input is required (a benchmark root, a sequence or a detection file)")?;
    let out = a.out.as_deref().context("--out is required")?;
    let mut cfg = settings::load_preset(a.preset, a.config.as_deref(), &a.set)?;
    if let Some(m) = a.motion {
        cfg.motion = m;
    }
    let camera_cache = crate::camera::cache_dir(a.app.no_cache);
    cost_for_model(&mut cfg, a.model.as_deref(), &a.set);
    // `_frames` keeps a video's decoded frames until the run ends.
    let (mut seqs, det, _frames) = inputs(input, &a)?;
    if let Some((w, h)) = a.image_size {
        for s in seqs.iter_mut().filter(|s| s.info.image_size().is_err()) {
            (s.info.im_width, s.info.im_height) = (Some(w), Some(h));
        }
    }
    let scorer = scorer(&cfg, a.model.as_deref(), a.preset)?;
    let appearance = a.app.setup(&seqs)?;
    let app_model = match &appearance {
        Some(_) => Some(a.app.edge_model()?),
        None => None,
    };
    let app = appearance.as_ref().zip(app_model.as_ref());
    // The output folders are made once the inputs, settings and models have been checked and
    // before any tracking, so that one that cannot be made stops the run at once, not after it.
    for dir in std::iter::once(out).chain(a.graph.as_deref()) {
        tnt_mot::records::create_dir(dir)
            .with_context(|| format!("making the output folder {}", dir.display()))?;
    }
    let bar = crate::report::progress(
        seqs.len() as u64,
        "{bar:30} {pos}/{len} sequences tracked {msg}",
    );
    let t0 = Instant::now();
    let results: Vec<Result<(String, RunStats)>> = seqs
        .par_iter()
        .map(|s| {
            let res = track_sequence(
                s,
                &det,
                a.frames,
                &cfg,
                scorer.as_ref(),
                app,
                camera_cache.as_deref(),
            )?;
            let path = out.join(format!("{}.txt", s.name()));
            tnt_mot::records::write_tracks(&path, &res.records)?;
            if let Some(dir) = &a.graph {
                let path = dir.join(format!("{}.txt", s.name()));
                tnt_mot::records::write_atomic(&path, res.graph_text().as_bytes())
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            bar.inc(1);
            Ok((s.name().to_string(), res.stats))
        })
        .collect();
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let mut frames = 0u64;
    eprintln!(
        "{:<18} {:>7} {:>8} {:>9} {:>8} {:>7} {:>9}  camera",
        "sequence", "frames", "dets", "tracklets", "edges", "tracks", "ms"
    );
    for r in results {
        let (name, s) = r?;
        frames += s.frames as u64;
        let ms = 1e3 * (s.t_tracklets + s.t_graph + s.t_costs + s.t_cluster);
        eprintln!(
            "{name:<18} {:>7} {:>8} {:>9} {:>8} {:>7} {:>9.1}  {}",
            s.frames,
            s.detections,
            s.tracklets,
            s.edges,
            s.trajectories,
            ms,
            s.camera.name()
        );
    }
    eprintln!(
        "tracked {frames} frames in {wall:.3} s ({:.0} frames/s); results in {}",
        frames as f64 / wall,
        out.display()
    );
    if a.eval {
        let mut gts = tnt_mot::eval::load_all_gt(&seqs).context("--eval needs gt/gt.txt")?;
        let opts = EvalOptions {
            frames: a.frames,
            breakdown: a.breakdown,
            ..Default::default()
        };
        if a.breakdown {
            tnt_mot::eval::load_all_detections(&mut gts, &det, &opts)?;
        }
        let res = tnt_mot::evaluate(&gts, &[out.to_path_buf()], &opts, &|| {})?;
        print!("{}", crate::report::to_table(&res));
        if a.breakdown {
            print!("{}", crate::breakdown_report::table(&res));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_model_file_sets_the_cost_unless_set_names_it() {
        let pick = |model: &str, set: &[&str]| {
            let mut c = TrackerConfig {
                cost: CostKind::Motion,
                ..Default::default()
            };
            let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
            cost_for_model(&mut c, Some(Path::new(model)), &set);
            c.cost
        };
        assert_eq!(pick("m.toml", &[]), CostKind::Linear);
        assert_eq!(pick("m.safetensors", &[]), CostKind::Trackletnet);
        assert_eq!(pick("m.toml", &["cost=\"motion\""]), CostKind::Motion);
        assert_eq!(pick("m.toml", &[" cost = \"motion\""]), CostKind::Motion);
        // Another key that merely starts with "cost" does not name the cost.
        assert_eq!(pick("m.toml", &["cost_bias=1.0"]), CostKind::Linear);
    }

    #[test]
    fn image_sizes_parse_and_bad_ones_are_named() {
        assert_eq!(parse_image_size("1920x1080"), Ok((1920, 1080)));
        assert_eq!(parse_image_size("640X480"), Ok((640, 480)));
        for bad in ["1920", "0x1080", "axb", "1920x", "-1x5"] {
            let e = parse_image_size(bad).unwrap_err();
            assert!(e.contains(&format!("got `{bad}`")), "{e}");
        }
    }
}
