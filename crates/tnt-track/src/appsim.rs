//! Simulated appearance rows for sequences without frame images (MOT17 here), from statistics
//! measured on real embeddings: each identity gets a mean drawn from the spread of real identity
//! means, drifts along its track as a first-order autoregression, and every box adds white noise;
//! a detection adds the measured detection-crop noise to its matched object's row, and a
//! detection that matches no object gets an identity of its own.

use std::collections::BTreeMap;

use tnt_mot::{Detection, GtRecord};

use crate::error::TrackError;
use crate::rng::Rng;
use crate::window::AppearanceRows;

/// Minimum IoU for a detection to take its ground-truth object's appearance.
pub const MATCH_IOU: f64 = 0.5;

/// One sequence with real appearance rows, the input to [`AppearanceStats::measure`].
#[derive(Debug, Clone, Copy)]
pub struct RealRows<'a> {
    /// Ground truth.
    pub gt: &'a [GtRecord],
    /// Rows of every gt record.
    pub gt_rows: &'a AppearanceRows,
    /// Detections.
    pub dets: &'a [Detection],
    /// Rows of every detection.
    pub det_rows: &'a AppearanceRows,
    /// Frames measured (`first..=last`), the training frames.
    pub frames: (u32, u32),
}

/// Per-row statistics of appearance rows along real ground-truth tracks.
#[derive(Debug, Clone, PartialEq)]
pub struct AppearanceStats {
    /// Rows per box.
    pub d: usize,
    /// Mean of the identity means.
    pub center: Vec<f64>,
    /// Variance of the identity means around `center`.
    pub between: Vec<f64>,
    /// Variance of the slow drift of a track around its identity mean.
    pub drift_var: Vec<f64>,
    /// Frame-to-frame correlation of the drift.
    pub drift_rho: Vec<f64>,
    /// Variance of the per-box white noise.
    pub noise_var: Vec<f64>,
    /// Variance of a detection crop's row around its matched gt box's row.
    pub crop_var: Vec<f64>,
    /// Identities measured.
    pub identities: usize,
    /// Boxes measured.
    pub boxes: usize,
}

/// Indices of the gt records that `keep` accepts, grouped by id, each group sorted by frame.
fn by_id(gt: &[GtRecord], keep: impl Fn(&GtRecord) -> bool) -> BTreeMap<i64, Vec<usize>> {
    let mut groups: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
    for (i, r) in gt.iter().enumerate() {
        if keep(r) {
            groups.entry(r.id).or_default().push(i);
        }
    }
    for v in groups.values_mut() {
        v.sort_by_key(|&i| gt[i].frame);
    }
    groups
}

/// Indices of the consider-pedestrian gt records of frames `first..=last`, grouped by id, each
/// group sorted by frame.
fn tracks_of(gt: &[GtRecord], (first, last): (u32, u32)) -> BTreeMap<i64, Vec<usize>> {
    by_id(gt, |r| (first..=last).contains(&r.frame) && r.is_target())
}

/// For each detection, the gt record of its frame it overlaps most (IoU >= `min_iou`), if any.
pub fn match_to_gt(dets: &[Detection], gt: &[GtRecord], min_iou: f64) -> Vec<Option<usize>> {
    let mut by_frame: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
    for (i, r) in gt.iter().enumerate() {
        by_frame.entry(r.frame).or_default().push(i);
    }
    dets.iter()
        .map(|d| {
            let cands = by_frame.get(&d.frame)?;
            let mut best = None;
            let mut best_iou = min_iou;
            for &g in cands {
                let iou = d.bbox.iou(&gt[g].bbox);
                if iou >= best_iou {
                    best_iou = iou;
                    best = Some(g);
                }
            }
            best
        })
        .collect()
}

impl AppearanceStats {
    /// Measures the statistics on real sequences, pooled.
    pub fn measure(seqs: &[RealRows]) -> Result<AppearanceStats, TrackError> {
        let d = seqs.first().map_or(0, |s| s.gt_rows.d);
        if d == 0 || seqs.iter().any(|s| s.gt_rows.d != d || s.det_rows.d != d) {
            return Err(TrackError::RowSize);
        }
        let mut means: Vec<Vec<f64>> = Vec::new();
        // Sums of dev^2, dev_t*dev_{t+1}, dev_t*dev_{t+2} and their counts, per row.
        let (mut c0, mut c1, mut c2) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
        let (mut n0, mut n1, mut n2) = (0usize, 0usize, 0usize);
        let mut crop = vec![0.0; d];
        let mut n_crop = 0usize;
        let mut boxes = 0usize;
        for s in seqs {
            for idx in tracks_of(s.gt, s.frames).values() {
                if idx.len() < 3 {
                    continue;
                }
                let mut m = vec![0.0f64; d];
                for &i in idx {
                    m.iter_mut()
                        .zip(s.gt_rows.row(i))
                        .for_each(|(a, &x)| *a += x as f64);
                }
                m.iter_mut().for_each(|a| *a /= idx.len() as f64);
                let dev = |i: usize, k: usize| s.gt_rows.row(i)[k] as f64 - m[k];
                for (p, &i) in idx.iter().enumerate() {
                    for (k, c) in c0.iter_mut().enumerate().take(d) {
                        *c += dev(i, k).powi(2);
                    }
                    n0 += 1;
                    for (lag, c, n) in [(1u32, &mut c1, &mut n1), (2u32, &mut c2, &mut n2)] {
                        let Some(&j) = idx.get(p + lag as usize) else {
                            continue;
                        };
                        if s.gt[j].frame != s.gt[i].frame + lag {
                            continue;
                        }
                        for (k, v) in c.iter_mut().enumerate().take(d) {
                            *v += dev(i, k) * dev(j, k);
                        }
                        *n += 1;
                    }
                }
                boxes += idx.len();
                means.push(m);
            }
            let (first, last) = s.frames;
            for (di, g) in match_to_gt(s.dets, s.gt, MATCH_IOU).into_iter().enumerate() {
                let Some(g) = g else { continue };
                if s.dets[di].frame < first || s.dets[di].frame > last {
                    continue;
                }
                for (k, c) in crop.iter_mut().enumerate() {
                    *c += (s.det_rows.row(di)[k] as f64 - s.gt_rows.row(g)[k] as f64).powi(2);
                }
                n_crop += 1;
            }
        }
        if means.len() < 2 || n1 == 0 || n2 == 0 {
            return Err(TrackError::TooFewIdentities {
                identities: means.len(),
            });
        }
        let ids = means.len() as f64;
        let center: Vec<f64> = (0..d)
            .map(|k| means.iter().map(|m| m[k]).sum::<f64>() / ids)
            .collect();
        let between = (0..d)
            .map(|k| {
                means
                    .iter()
                    .map(|m| (m[k] - center[k]).powi(2))
                    .sum::<f64>()
                    / (ids - 1.0)
            })
            .collect();
        let (mut drift_var, mut drift_rho, mut noise_var) =
            (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
        for k in 0..d {
            let v0 = c0[k] / n0 as f64;
            let v1 = (c1[k] / n1 as f64).max(0.0);
            let v2 = (c2[k] / n2 as f64).max(0.0);
            // drift + white noise: autocovariance rho*s2 at lag 1, rho^2*s2 at lag 2.
            let rho = if v1 > 0.0 {
                (v2 / v1).clamp(0.0, 0.999)
            } else {
                0.0
            };
            let s2 = if rho > 0.0 { (v1 / rho).min(v0) } else { 0.0 };
            drift_rho[k] = rho;
            drift_var[k] = s2;
            noise_var[k] = (v0 - s2).max(0.0);
        }
        let crop_var = crop
            .iter()
            .map(|c| if n_crop > 0 { c / n_crop as f64 } else { 0.0 })
            .collect();
        Ok(AppearanceStats {
            d,
            center,
            between,
            drift_var,
            drift_rho,
            noise_var,
            crop_var,
            identities: means.len(),
            boxes,
        })
    }

    /// A new identity's mean row.
    fn identity(&self, rng: &mut Rng) -> Vec<f64> {
        (0..self.d)
            .map(|k| self.center[k] + self.between[k].sqrt() * rng.normal())
            .collect()
    }

    /// Simulated rows for every gt record: one identity per id; drift restarts after a frame gap.
    pub fn simulate_gt(&self, gt: &[GtRecord], rng: &mut Rng) -> AppearanceRows {
        let d = self.d;
        let mut values = vec![0.0f32; gt.len() * d];
        for idx in by_id(gt, |_| true).values() {
            let mean = self.identity(rng);
            let mut drift = vec![0.0f64; d];
            let mut prev: Option<u32> = None;
            for &i in idx.iter() {
                let f = gt[i].frame;
                for k in 0..d {
                    let sd = self.drift_var[k].sqrt();
                    let rho = self.drift_rho[k];
                    drift[k] = match prev {
                        Some(p) if f == p + 1 => {
                            rho * drift[k] + (1.0 - rho * rho).sqrt() * sd * rng.normal()
                        }
                        _ => sd * rng.normal(),
                    };
                    let v = mean[k] + drift[k] + self.noise_var[k].sqrt() * rng.normal();
                    values[i * d + k] = v as f32;
                }
                prev = Some(f);
            }
        }
        AppearanceRows { d, values }
    }

    /// Simulated rows for detections: the matched gt record's row plus crop noise, or, for a
    /// detection that matches no object, a fresh identity.
    pub fn simulate_detections(
        &self,
        dets: &[Detection],
        gt: &[GtRecord],
        gt_rows: &AppearanceRows,
        rng: &mut Rng,
    ) -> AppearanceRows {
        let d = self.d;
        let mut values = Vec::with_capacity(dets.len() * d);
        for m in match_to_gt(dets, gt, MATCH_IOU) {
            match m {
                Some(g) => {
                    for k in 0..d {
                        let v = gt_rows.row(g)[k] as f64 + self.crop_var[k].sqrt() * rng.normal();
                        values.push(v as f32);
                    }
                }
                None => {
                    let mean = self.identity(rng);
                    for (k, m) in mean.iter().enumerate() {
                        let spread = self.drift_var[k] + self.noise_var[k];
                        values.push((m + spread.sqrt() * rng.normal()) as f32);
                    }
                }
            }
        }
        AppearanceRows { d, values }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tnt_mot::BBox;

    fn gt(ids: i64, frames: u32) -> Vec<GtRecord> {
        let mut v = Vec::new();
        for f in 1..=frames {
            for id in 0..ids {
                v.push(GtRecord {
                    frame: f,
                    id,
                    bbox: BBox::new(100.0 * id as f64, 50.0, 40.0, 100.0),
                    mark: 1.0,
                    class: 1,
                    visibility: 1.0,
                });
            }
        }
        v
    }

    #[test]
    fn measured_statistics_come_back_from_simulated_rows() {
        let truth = AppearanceStats {
            d: 2,
            center: vec![0.5, -1.0],
            between: vec![1.0, 0.25],
            drift_var: vec![0.2, 0.05],
            drift_rho: vec![0.9, 0.8],
            noise_var: vec![0.1, 0.02],
            crop_var: vec![0.05, 0.01],
            identities: 0,
            boxes: 0,
        };
        let g = gt(400, 60);
        let mut rng = Rng::new(7);
        let rows = truth.simulate_gt(&g, &mut rng);
        let dets: Vec<Detection> = g
            .iter()
            .map(|r| Detection {
                frame: r.frame,
                bbox: r.bbox,
                score: 1.0,
            })
            .collect();
        let drows = truth.simulate_detections(&dets, &g, &rows, &mut rng);
        let m = AppearanceStats::measure(&[RealRows {
            gt: &g,
            gt_rows: &rows,
            dets: &dets,
            det_rows: &drows,
            frames: (1, 60),
        }])
        .unwrap();
        assert_eq!(m.identities, 400);
        let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol * b.abs().max(0.02);
        for k in 0..2 {
            assert!(close(m.center[k], truth.center[k], 0.15), "{m:?}");
            assert!(close(m.between[k], truth.between[k], 0.25), "{m:?}");
            assert!(close(m.crop_var[k], truth.crop_var[k], 0.1), "{m:?}");
            // The finite track length biases the drift a little towards the identity mean.
            assert!(close(m.noise_var[k], truth.noise_var[k], 0.3), "{m:?}");
            assert!(close(m.drift_rho[k], truth.drift_rho[k], 0.15), "{m:?}");
        }
    }

    #[test]
    fn unmatched_detections_get_their_own_identity() {
        let g = gt(1, 3);
        let dets = vec![
            Detection {
                frame: 1,
                bbox: BBox::new(0.0, 50.0, 40.0, 100.0),
                score: 1.0,
            },
            Detection {
                frame: 1,
                bbox: BBox::new(500.0, 50.0, 40.0, 100.0),
                score: 1.0,
            },
        ];
        assert_eq!(match_to_gt(&dets, &g, MATCH_IOU), vec![Some(0), None]);
        let s = AppearanceStats {
            d: 1,
            center: vec![0.0],
            between: vec![1.0],
            drift_var: vec![0.0],
            drift_rho: vec![0.0],
            noise_var: vec![0.0],
            crop_var: vec![0.0],
            identities: 1,
            boxes: 3,
        };
        let mut rng = Rng::new(1);
        let rows = s.simulate_gt(&g, &mut rng);
        // Without drift or noise a track keeps its identity mean exactly.
        assert_eq!(rows.row(0), rows.row(1));
        let dr = s.simulate_detections(&dets, &g, &rows, &mut rng);
        assert_eq!(dr.row(0), rows.row(0));
        assert_ne!(dr.row(1), rows.row(0));
    }
}
