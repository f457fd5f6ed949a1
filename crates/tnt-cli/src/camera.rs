//! Camera motion for the commands: each sequence's frame-pair estimates from its images (features,
//! matching, RANSAC), with a progress bar, cached on disk like the embeddings.

use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use tnt_geom::sequence::{estimate_sequence, MotionOptions, StageTimes};
use tnt_geom::PairMotion;
use tnt_mot::{BBox, Detection, SeqDir};
use tnt_reid::cache::Fnv;
use tnt_track::camera::MotionMode;

/// Bump when the estimates would change for the same inputs and options.
const CAMERA_VERSION: u32 = 2;

/// The camera-motion cache folder: `<cache root>/camera`, unless caching is off.
pub fn cache_dir(no_cache: bool) -> Option<PathBuf> {
    (!no_cache).then(|| crate::appearance::cache_root().join("camera"))
}

/// The key of a sequence's estimates: frame files (names and sizes), detection boxes, options.
fn key(frames: &[PathBuf], boxes: &[Vec<BBox>], opts: &MotionOptions) -> Result<u64> {
    let mut h = Fnv::new();
    h.write(&CAMERA_VERSION.to_le_bytes());
    h.write(format!("{opts:?}").as_bytes());
    for p in frames {
        let len = std::fs::metadata(p)
            .with_context(|| format!("{}: cannot read frame", p.display()))?
            .len();
        h.write(p.file_name().map(|n| n.as_encoded_bytes()).unwrap_or(b""));
        h.write(&len.to_le_bytes());
    }
    for (f, bs) in boxes.iter().enumerate() {
        h.write(&(f as u32).to_le_bytes());
        for b in bs {
            for v in [b.x, b.y, b.w, b.h] {
                h.write(&v.to_bits().to_le_bytes());
            }
        }
    }
    Ok(h.finish())
}

/// Fails when the frame `first` is not the size `seqinfo.ini` gives (where it gives one): the
/// detections are in those pixels. (The estimates check that every frame has one size.)
fn check_frame_size(seq: &SeqDir, first: &Path) -> Result<()> {
    if seq.info.image_size().is_err() {
        return Ok(());
    }
    let size = image::ImageReader::open(first)
        .and_then(|r| r.with_guessed_format())
        .map_err(anyhow::Error::from)
        .and_then(|r| Ok(r.into_dimensions()?))
        .with_context(|| format!("{}: cannot read frame", first.display()))?;
    match seq.info.frame_size_mismatch(size) {
        Some(why) => anyhow::bail!("{}: {why}", first.display()),
        None => Ok(()),
    }
}

/// The detection boxes of each frame `1..=len` (index 0 = frame 1), to keep features off people.
pub fn boxes_per_frame(dets: &[Detection], len: u32) -> Vec<Vec<BBox>> {
    let mut out = vec![Vec::new(); len as usize];
    for d in dets {
        if d.frame >= 1 && d.frame <= len {
            out[d.frame as usize - 1].push(d.bbox);
        }
    }
    out
}

/// The camera motion of the consecutive frame pairs of `seq` (entry `k`: frame `k + 1` to `k + 2`),
/// or `None` when `mode` is `velocity` or the sequence has no images. Only the pairs `pairs` (all
/// when `None`) are estimated; the others are `PairMotion::unknown(0)` unless the cache holds them.
/// The cache keeps every pair any run has estimated, and a run estimates only the pairs it needs
/// and lacks. Returns the stage times too (zero when all come from the cache).
pub fn sequence_motion(
    seq: &SeqDir,
    dets: &[Detection],
    mode: MotionMode,
    cache: Option<&Path>,
    pairs: Option<Range<usize>>,
) -> Result<Option<(Vec<PairMotion>, StageTimes)>> {
    if mode == MotionMode::Velocity || !tnt_reid::has_images(seq) {
        return Ok(None);
    }
    let len = seq.info.seq_length;
    let frames: Vec<PathBuf> = (1..=len).map(|f| seq.image_path(f)).collect();
    check_frame_size(seq, &frames[0])?;
    let n = frames.len().saturating_sub(1);
    let want = pairs.unwrap_or(0..n);
    let want = want.start.min(n)..want.end.min(n);
    let boxes = boxes_per_frame(dets, len);
    let opts = MotionOptions::default();
    let k = key(&frames, &boxes, &opts)?;
    let path = cache.map(|d| d.join(format!("{}-{k:016x}.cam", seq.name())));
    let mut held = match &path {
        Some(p) => tnt_geom::cache::load(p, k)?.filter(|m| m.len() == n),
        None => None,
    }
    .unwrap_or_else(|| vec![None; n]);
    // Runs of wanted pairs the cache lacks: run a..b needs frames a..=b.
    let mut runs: Vec<Range<usize>> = Vec::new();
    for i in want.clone().filter(|&i| held[i].is_none()) {
        match runs.last_mut() {
            Some(r) if r.end == i => r.end += 1,
            _ => runs.push(i..i + 1),
        }
    }
    let mut times = StageTimes::default();
    if runs.is_empty() {
        if path.is_some() && !want.is_empty() {
            tracing::info!(seq = seq.name(), "camera motion from the cache");
        }
    } else {
        let todo: usize = runs.iter().map(|r| r.len() + 1).sum();
        let bar = crate::report::progress(
            todo as u64,
            &format!(
                "{{bar:30}} {{pos}}/{{len}} frames matched ({}) {{per_sec}} {{eta}}",
                seq.name()
            ),
        );
        let mut done = 0;
        for r in &runs {
            let (m, t) = estimate_sequence(
                &frames[r.start..=r.end],
                &boxes[r.start..=r.end],
                &opts,
                &|k| bar.set_position((done + k) as u64),
            )
            .with_context(|| format!("{}: camera motion", seq.name()))?;
            for (slot, m) in held[r.clone()].iter_mut().zip(m) {
                *slot = Some(m);
            }
            times += t;
            done += r.len() + 1;
        }
        bar.finish_and_clear();
        let estimated: usize = runs.iter().map(Range::len).sum();
        let moving = held.iter().flatten().filter(|s| s.moves()).count();
        tracing::info!(
            seq = seq.name(),
            pairs = n,
            estimated,
            moving,
            "camera motion estimated"
        );
        if let Some(p) = &path {
            tnt_geom::cache::save(p, k, &held)?;
        }
    }
    let m = held
        .into_iter()
        .map(|m| m.unwrap_or_else(|| PairMotion::unknown(0)))
        .collect();
    Ok(Some((m, times)))
}
