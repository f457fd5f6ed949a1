//! Camera motion for the commands: each sequence's frame-pair estimates from its images (features,
//! matching, RANSAC), with a progress bar, cached on disk like the embeddings.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use tnt_geom::sequence::{estimate_sequence, MotionOptions, StageTimes};
use tnt_geom::PairMotion;
use tnt_mot::{BBox, Detection, SeqDir};
use tnt_reid::cache::Fnv;
use tnt_track::camera::MotionMode;

/// Bump when the estimates would change for the same inputs and options.
const CAMERA_VERSION: u32 = 1;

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

/// The camera motion of every consecutive frame pair of `seq` (entry `k`: frame `k + 1` to `k + 2`),
/// or `None` when `mode` is `velocity` or the sequence has no images. Returns the stage times too
/// (zero when read from the cache).
pub fn sequence_motion(
    seq: &SeqDir,
    dets: &[Detection],
    mode: MotionMode,
    cache: Option<&Path>,
) -> Result<Option<(Vec<PairMotion>, StageTimes)>> {
    if mode == MotionMode::Velocity || !tnt_reid::has_images(seq) {
        return Ok(None);
    }
    let len = seq.info.seq_length;
    let frames: Vec<PathBuf> = (1..=len).map(|f| seq.image_path(f)).collect();
    let boxes = boxes_per_frame(dets, len);
    let opts = MotionOptions::default();
    let k = key(&frames, &boxes, &opts)?;
    let path = cache.map(|d| d.join(format!("{}-{k:016x}.cam", seq.name())));
    if let Some(p) = &path {
        if let Some(m) = tnt_geom::cache::load(p, k)? {
            if m.len() + 1 == frames.len() {
                tracing::info!(seq = seq.name(), "camera motion from the cache");
                return Ok(Some((m, StageTimes::default())));
            }
        }
    }
    let bar = crate::report::progress(
        len as u64,
        &format!(
            "{{bar:30}} {{pos}}/{{len}} frames matched ({}) {{per_sec}} {{eta}}",
            seq.name()
        ),
    );
    let (m, times) = estimate_sequence(&frames, &boxes, &opts, &|k| bar.set_position(k as u64))
        .with_context(|| format!("{}: camera motion", seq.name()))?;
    bar.finish_and_clear();
    let moving = m.iter().filter(|s| s.moves()).count();
    tracing::info!(
        seq = seq.name(),
        pairs = m.len(),
        moving,
        "camera motion estimated"
    );
    if let Some(p) = &path {
        tnt_geom::cache::save(p, k, &m)?;
    }
    Ok(Some((m, times)))
}
