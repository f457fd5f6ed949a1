//! A synthetic MOT scene generated from a seed: pedestrians entering, crossing, passing behind
//! occluders, with missed, jittered and false detections. It gives `tnt demo` ground truth without
//! any downloaded data, and tests a scene whose right answer is known.

use std::fmt::Write as _;
use std::path::Path;

use tnt_mot::records::write_atomic;
use tnt_mot::{BBox, Detection, GtRecord, MotError};

use crate::rng::Rng;

/// Scene parameters.
#[derive(Debug, Clone)]
pub struct SceneSpec {
    /// Random seed.
    pub seed: u64,
    /// Frames.
    pub frames: u32,
    /// Image width.
    pub width: f64,
    /// Image height.
    pub height: f64,
    /// Objects over the whole sequence.
    pub objects: usize,
    /// Probability a visible object is detected in a frame.
    pub detect_prob: f64,
    /// Mean false detections per frame.
    pub false_per_frame: f64,
    /// Box jitter, as a fraction of the box size.
    pub jitter: f64,
    /// Number of static occluders (vertical bands hiding what walks behind them).
    pub occluders: usize,
}

impl Default for SceneSpec {
    fn default() -> Self {
        SceneSpec {
            seed: 7,
            frames: 600,
            width: 1280.0,
            height: 720.0,
            objects: 40,
            detect_prob: 0.9,
            false_per_frame: 0.5,
            jitter: 0.04,
            occluders: 2,
        }
    }
}

/// A generated scene: ground truth and detections in MOTChallenge form.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The parameters used.
    pub spec: SceneSpec,
    /// Ground-truth boxes (MOT17 layout; occluded frames have consider=0 and low visibility).
    pub gt: Vec<GtRecord>,
    /// Detections.
    pub dets: Vec<Detection>,
}

/// Generates a scene.
pub fn generate(spec: &SceneSpec) -> Scene {
    let mut rng = Rng::new(spec.seed);
    let (w, h) = (spec.width, spec.height);
    let occ: Vec<(f64, f64)> = (0..spec.occluders)
        .map(|k| {
            let cx = w * (k as f64 + 1.0) / (spec.occluders as f64 + 1.0);
            (cx - 40.0, cx + 40.0)
        })
        .collect();
    let mut gt = Vec::new();
    let mut dets = Vec::new();
    for id in 1..=spec.objects {
        let bh = rng.range(70.0, 200.0);
        let bw = bh * rng.range(0.35, 0.45);
        let left = rng.chance(0.5);
        let speed = rng.range(1.5, 6.0) * (bh / 150.0);
        let vx = if left { speed } else { -speed };
        let vy = rng.range(-0.4, 0.4);
        let mut x = if left { -bw * 0.5 } else { w - bw * 0.5 };
        let mut y = rng.range(0.15 * h, 0.95 * h - bh);
        let start = 1 + rng.below(spec.frames.saturating_sub(60).max(1) as usize) as u32;
        let mut f = start;
        while f <= spec.frames && x > -bw && x < w {
            let b = BBox::new(x, y, bw, bh);
            let cx = x + bw / 2.0;
            let hidden = occ.iter().any(|&(a, c)| cx > a && cx < c);
            let vis = if hidden { 0.1 } else { 1.0 };
            gt.push(GtRecord {
                frame: f,
                id: id as i64,
                bbox: b,
                mark: 1.0,
                class: 1,
                visibility: vis,
            });
            if !hidden && rng.chance(spec.detect_prob) {
                let j = spec.jitter;
                let db = BBox::new(
                    x + rng.normal() * j * bw,
                    y + rng.normal() * j * bh,
                    bw * (1.0 + rng.normal() * j),
                    bh * (1.0 + rng.normal() * j),
                );
                dets.push(Detection {
                    frame: f,
                    bbox: db,
                    score: rng.range(0.5, 1.0),
                });
            }
            x += vx + rng.normal() * 0.3;
            y += vy + rng.normal() * 0.3;
            f += 1;
        }
    }
    for f in 1..=spec.frames {
        let mut k = 0;
        while rng.uniform() < spec.false_per_frame / (1.0 + spec.false_per_frame) && k < 10 {
            let bh = rng.range(50.0, 150.0);
            let bw = bh * 0.4;
            dets.push(Detection {
                frame: f,
                bbox: BBox::new(rng.range(0.0, w - bw), rng.range(0.0, h - bh), bw, bh),
                score: rng.range(0.0, 0.6),
            });
            k += 1;
        }
    }
    gt.sort_by_key(|g| (g.frame, g.id));
    dets.sort_by(|a, b| a.frame.cmp(&b.frame).then(a.bbox.x.total_cmp(&b.bbox.x)));
    Scene {
        spec: spec.clone(),
        gt,
        dets,
    }
}

impl Scene {
    /// Writes the scene as a MOTChallenge sequence folder `dir/<name>` (seqinfo.ini, gt/gt.txt, det/det.txt).
    pub fn write(&self, dir: &Path, name: &str) -> Result<std::path::PathBuf, MotError> {
        let seq = dir.join(name);
        let s = &self.spec;
        let info = format!(
            "[Sequence]\nname={name}\nimDir=img1\nframeRate=30\nseqLength={}\nimWidth={}\nimHeight={}\nimExt=.jpg\n",
            s.frames, s.width as u32, s.height as u32
        );
        write_atomic(&seq.join("seqinfo.ini"), info.as_bytes())?;
        let mut g = String::new();
        for r in &self.gt {
            let _ = writeln!(
                g,
                "{},{},{:.2},{:.2},{:.2},{:.2},{},{},{:.2}",
                r.frame,
                r.id,
                r.bbox.x,
                r.bbox.y,
                r.bbox.w,
                r.bbox.h,
                r.consider() as u8,
                r.class,
                r.visibility
            );
        }
        write_atomic(&seq.join("gt/gt.txt"), g.as_bytes())?;
        let mut d = String::new();
        for r in &self.dets {
            let _ = writeln!(
                d,
                "{},-1,{:.2},{:.2},{:.2},{:.2},{:.3}",
                r.frame, r.bbox.x, r.bbox.y, r.bbox.w, r.bbox.h, r.score
            );
        }
        write_atomic(&seq.join("det/det.txt"), d.as_bytes())?;
        Ok(seq)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_plausible() {
        let a = generate(&SceneSpec::default());
        let b = generate(&SceneSpec::default());
        assert_eq!(a.gt, b.gt);
        assert_eq!(a.dets, b.dets);
        assert!(a.gt.len() > 3000, "{}", a.gt.len());
        let hidden = a.gt.iter().filter(|g| g.visibility < 0.5).count();
        assert!(hidden > 100, "occluders hide some boxes: {hidden}");
        assert!(a.dets.iter().all(|d| d.bbox.w > 0.0 && d.bbox.h > 0.0));
    }
}
