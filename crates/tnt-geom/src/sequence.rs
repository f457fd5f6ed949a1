//! Camera motion of a whole sequence: every frame's features once (frames in parallel, a chunk at a
//! time so memory stays bounded), then every consecutive pair's estimate.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use tnt_mot::BBox;

use crate::estimate::{estimate_pair, EstimateOptions, PairMotion};
use crate::features::{extract, matched_points, FeatureOptions, Features};
use crate::frame::Gray;
use crate::GeomError;

/// Settings of the whole camera-motion stage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotionOptions {
    /// Feature extraction and matching.
    pub features: FeatureOptions,
    /// Model estimation and selection.
    pub estimate: EstimateOptions,
}

/// Time spent per stage, summed over a run (seconds of work, not wall time).
#[derive(Debug, Clone, Copy, Default)]
pub struct StageTimes {
    /// Decoding and grey conversion.
    pub decode: f64,
    /// Feature extraction.
    pub features: f64,
    /// Descriptor matching.
    pub matching: f64,
    /// RANSAC and model selection.
    pub estimation: f64,
}

impl std::ops::AddAssign for StageTimes {
    fn add_assign(&mut self, o: StageTimes) {
        self.decode += o.decode;
        self.features += o.features;
        self.matching += o.matching;
        self.estimation += o.estimation;
    }
}

struct FrameFeatures {
    feats: Features,
    scale: usize,
    width: f64,
    height: f64,
    t_decode: f64,
    t_feat: f64,
}

fn frame_features(
    path: &Path,
    boxes: &[BBox],
    opts: &FeatureOptions,
) -> Result<FrameFeatures, GeomError> {
    let t0 = Instant::now();
    let gray = Gray::load(path, opts.max_width)?;
    let (w, h) = gray.full;
    let t1 = Instant::now();
    let feats = extract(&gray, boxes, opts)?;
    Ok(FrameFeatures {
        feats,
        scale: gray.scale,
        width: w as f64,
        height: h as f64,
        t_decode: (t1 - t0).as_secs_f64(),
        t_feat: t1.elapsed().as_secs_f64(),
    })
}

/// The motion of each consecutive pair of `frames` (result `i`: frame `i` to `i + 1`), with the
/// points on `boxes[i]` (the detections of frame `i`) left out. `progress` is called with the number
/// of frames finished so far.
pub fn estimate_sequence(
    frames: &[PathBuf],
    boxes: &[Vec<BBox>],
    opts: &MotionOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(Vec<PairMotion>, StageTimes), GeomError> {
    const CHUNK: usize = 32;
    let mut out = Vec::with_capacity(frames.len().saturating_sub(1));
    let mut times = StageTimes::default();
    let mut prev: Option<FrameFeatures> = None;
    let empty: Vec<BBox> = Vec::new();
    for start in (0..frames.len()).step_by(CHUNK) {
        let end = (start + CHUNK).min(frames.len());
        let chunk: Vec<FrameFeatures> = (start..end)
            .into_par_iter()
            .map(|i| frame_features(&frames[i], boxes.get(i).unwrap_or(&empty), &opts.features))
            .collect::<Result<_, _>>()?;
        for (i, c) in (start..).zip(&chunk) {
            times.decode += c.t_decode;
            times.features += c.t_feat;
            let first = prev.as_ref().unwrap_or(&chunk[0]);
            if (c.width, c.height) != (first.width, first.height) {
                return Err(GeomError::Image {
                    path: frames[i].clone(),
                    msg: format!(
                        "it is {}x{}, the sequence's other frames {}x{}: every frame must have \
                         one size",
                        c.width, c.height, first.width, first.height
                    ),
                });
            }
        }
        let mut all: Vec<&FrameFeatures> = Vec::with_capacity(chunk.len() + 1);
        if let Some(p) = &prev {
            all.push(p);
        }
        all.extend(chunk.iter());
        let pairs: Vec<(PairMotion, f64, f64)> = all
            .par_windows(2)
            .map(|w| {
                let t0 = Instant::now();
                let (p1, p2) = matched_points(&w[0].feats, &w[1].feats, &opts.features);
                let t1 = Instant::now();
                let est = opts.estimate.scaled(w[0].scale as f64);
                let m = estimate_pair(&p1, &p2, w[0].width, w[0].height, &est);
                (m, (t1 - t0).as_secs_f64(), t1.elapsed().as_secs_f64())
            })
            .collect();
        for (m, tm, te) in pairs {
            out.push(m);
            times.matching += tm;
            times.estimation += te;
        }
        prev = chunk.into_iter().last();
        progress(end);
    }
    Ok((out, times))
}
