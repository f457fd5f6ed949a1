//! TrackletNet input windows (reference section 2): a pair of tracklets laid out on a T-frame window of
//! feature rows (normalised centre x, centre y, width, height, then appearance rows), two binary masks,
//! and the gap between them filled by linear interpolation.

use tnt_mot::BBox;

use crate::rng::Rng;
use crate::tracklet::Tracklet;

/// Per-frame feature rows of one tracklet, frame-major (`len x rows`).
#[derive(Debug, Clone)]
pub struct TrackFeatures {
    /// First frame.
    pub start: u32,
    /// Rows per frame.
    pub rows: usize,
    /// `len * rows` values.
    pub values: Vec<f32>,
    /// Image width / height, to put the normalised x and y rows on one scale.
    pub aspect: f32,
}

impl TrackFeatures {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.values.len() / self.rows.max(1)
    }
    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
    /// Last frame.
    pub fn end(&self) -> u32 {
        self.start + self.len() as u32 - 1
    }
    fn frame(&self, f: u32) -> &[f32] {
        let k = (f - self.start) as usize;
        &self.values[k * self.rows..(k + 1) * self.rows]
    }
}

/// Location rows of a box: centre x / W, centre y / H, w / W, h / H.
pub fn location_rows(b: &BBox, image: (f64, f64)) -> [f32; 4] {
    let (w, h) = image;
    [
        ((b.x + b.w / 2.0) / w) as f32,
        ((b.y + b.h / 2.0) / h) as f32,
        (b.w / w) as f32,
        (b.h / h) as f32,
    ]
}

/// Builds a tracklet's feature rows; `appearance(source, out)` writes `d` appearance values for a detection.
pub fn track_features(
    t: &Tracklet,
    image: (f64, f64),
    d: usize,
    appearance: &dyn Fn(usize, &mut [f32]),
) -> TrackFeatures {
    let rows = 4 + d;
    let mut values = vec![0.0f32; t.len() * rows];
    for (k, b) in t.boxes.iter().enumerate() {
        let r = &mut values[k * rows..(k + 1) * rows];
        r[..4].copy_from_slice(&location_rows(b, image));
        if d > 0 {
            appearance(t.sources[k], &mut r[4..]);
        }
    }
    TrackFeatures {
        start: t.start,
        rows,
        values,
        aspect: (image.0 / image.1) as f32,
    }
}

/// Per-detection appearance rows for TrackletNet (`n x d`, already projected from embeddings).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AppearanceRows {
    /// Rows per detection.
    pub d: usize,
    /// `n * d` values, detection-major.
    pub values: Vec<f32>,
}

impl AppearanceRows {
    /// `n` detections' rows, `write(i, out)` filling detection `i`'s `d` values (in parallel).
    pub fn from_fn(n: usize, d: usize, write: impl Fn(usize, &mut [f32]) + Sync) -> AppearanceRows {
        use rayon::prelude::*;
        let mut values = vec![0.0f32; n * d];
        if d > 0 {
            values
                .par_chunks_mut(d)
                .enumerate()
                .for_each(|(i, r)| write(i, r));
        }
        AppearanceRows { d, values }
    }
    /// Number of detections.
    pub fn len(&self) -> usize {
        self.values.len() / self.d.max(1)
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
    /// Detection `i`'s rows.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.values[i * self.d..(i + 1) * self.d]
    }
    /// The rows of detections `idx`, in that order.
    pub fn select(&self, idx: &[usize]) -> AppearanceRows {
        let mut values = Vec::with_capacity(idx.len() * self.d);
        for &i in idx {
            values.extend_from_slice(self.row(i));
        }
        AppearanceRows { d: self.d, values }
    }
}

/// A tracklet's feature rows: 4 location rows, then its detections' appearance rows if given.
pub fn track_rows(t: &Tracklet, image: (f64, f64), rows: Option<&AppearanceRows>) -> TrackFeatures {
    match rows {
        Some(a) if a.d > 0 => {
            track_features(t, image, a.d, &|i, out| out.copy_from_slice(a.row(i)))
        }
        _ => track_features(t, image, 0, &|_, _| {}),
    }
}

/// Where the window is placed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placement {
    /// Tracking: the original `comb_cost` rules (whole pair if it fits, else around the gap).
    Inference,
    /// Training: the window starts at the first tracklet's first frame.
    Train,
}

/// A batch of windows in TrackletNet's input layout: features `[B, rows, T]`, masks `[B, 2, T]`.
#[derive(Debug, Clone, Default)]
pub struct WindowBatch {
    /// Rows per window (4 + d).
    pub rows: usize,
    /// Window length T.
    pub t: usize,
    /// `B * rows * T` values, row-major per window.
    pub features: Vec<f32>,
    /// `B * 2 * T` mask values.
    pub masks: Vec<f32>,
    /// Labels (0 same object, 1 different), for training.
    pub labels: Vec<u8>,
    /// Location rows relative to the first tracklet's last box in the window (see [`relative`]).
    pub relative: bool,
}

impl WindowBatch {
    /// An empty batch for windows of `rows x t`.
    pub fn new(rows: usize, t: usize) -> WindowBatch {
        WindowBatch {
            rows,
            t,
            ..Default::default()
        }
    }
    /// An empty batch whose location rows are made relative when `relative` (a network's setting).
    pub fn with_relative(rows: usize, t: usize, relative: bool) -> WindowBatch {
        WindowBatch {
            relative,
            ..WindowBatch::new(rows, t)
        }
    }
    /// Number of windows.
    pub fn len(&self) -> usize {
        self.features.len() / (self.rows * self.t).max(1)
    }
    /// Whether empty.
    pub fn is_empty(&self) -> bool {
        self.features.is_empty()
    }

    /// Appends the window of the pair (`a` ends first). `noise` adds the original's gap noise.
    pub fn push(
        &mut self,
        a: &TrackFeatures,
        b: &TrackFeatures,
        placement: Placement,
        noise: Option<&mut Rng>,
    ) {
        let (t, rows) = (self.t, self.rows);
        let (s1, e1, s2, e2) = (
            a.start as i64,
            a.end() as i64,
            b.start as i64,
            b.end() as i64,
        );
        let half = (t / 2) as i64;
        let ws = match placement {
            Placement::Train => s1,
            Placement::Inference => {
                let lo = s1.min(s2);
                let hi = e1.max(e2);
                if hi - lo < t as i64 {
                    lo
                } else {
                    let mid = (e1 + s2).div_euclid(2);
                    let a1 = (e1.min(mid) - s1 + 1).max(0);
                    let a2 = (e2 - s2.max(mid + 1) + 1).max(0);
                    if a1 >= half && a2 <= half {
                        e2 - t as i64 + 1
                    } else if a1 <= half && a2 >= half {
                        s1
                    } else {
                        mid - (half - 1)
                    }
                }
            }
        };
        let base_f = self.features.len();
        self.features.resize(base_f + rows * t, 0.0);
        let base_m = self.masks.len();
        self.masks.resize(base_m + 2 * t, 0.0);
        let (feat, masks) = (&mut self.features[base_f..], &mut self.masks[base_m..]);
        let mut last1: Option<usize> = None;
        let mut first2: Option<usize> = None;
        for (which, tf) in [(0usize, a), (1usize, b)] {
            let from = (tf.start as i64).max(ws);
            let to = (tf.end() as i64).min(ws + t as i64 - 1);
            for f in from..=to {
                let k = (f - ws) as usize;
                let v = tf.frame(f as u32);
                for r in 0..rows {
                    feat[r * t + k] = v[r];
                }
                masks[which * t + k] = 1.0;
                if which == 0 {
                    last1 = Some(k);
                } else if first2.is_none() {
                    first2 = Some(k);
                }
            }
        }
        if let (Some(p), Some(q)) = (last1, first2) {
            if q > p + 1 {
                fill_gap(feat, masks, rows, t, p, q, noise);
            }
        }
        if self.relative {
            if let Some(r) = last1.or(first2) {
                relative(feat, masks, t, r, last1.zip(first2), a.aspect);
            }
        }
    }
}

/// Location rows made scale-free around reference frame `r`: centre offsets in reference box
/// heights (x on the y scale through `aspect`), width and height as log ratios to the reference.
/// Frames outside both tracklets and the filled gap (`gap`: the frames between its two ends) stay 0.
pub fn relative(
    feat: &mut [f32],
    masks: &[f32],
    t: usize,
    r: usize,
    gap: Option<(usize, usize)>,
    aspect: f32,
) {
    let (rx, ry, rw, rh) = (feat[r], feat[t + r], feat[2 * t + r], feat[3 * t + r]);
    let (rw, rh) = (rw.max(1e-6), rh.max(1e-6));
    for k in 0..t {
        let inside =
            masks[k] > 0.0 || masks[t + k] > 0.0 || gap.is_some_and(|(p, q)| k > p && k < q);
        if !inside {
            continue;
        }
        feat[k] = (feat[k] - rx) * aspect / rh;
        feat[t + k] = (feat[t + k] - ry) / rh;
        feat[2 * t + k] = (feat[2 * t + k].max(1e-6) / rw).ln();
        feat[3 * t + k] = (feat[3 * t + k].max(1e-6) / rh).ln();
    }
}

/// Fills the gap frames `p+1..q` of every row by linear interpolation (with the original's noise).
fn fill_gap(
    feat: &mut [f32],
    masks: &[f32],
    rows: usize,
    t: usize,
    p: usize,
    q: usize,
    mut rng: Option<&mut Rng>,
) {
    for r in 0..rows {
        let row = &mut feat[r * t..(r + 1) * t];
        let (va, vb) = (row[p], row[q]);
        let sigma = if rng.is_some() {
            0.5 * (masked_std(row, &masks[..t]) + masked_std(row, &masks[t..]))
        } else {
            0.0
        };
        for (k, slot) in row.iter_mut().enumerate().take(q).skip(p + 1) {
            let f = (k - p) as f32 / (q - p) as f32;
            let mut v = va + (vb - va) * f;
            if let Some(g) = rng.as_deref_mut() {
                v += (sigma as f64 * g.normal()) as f32;
            }
            *slot = v;
        }
    }
}

fn masked_std(row: &[f32], mask: &[f32]) -> f32 {
    let (mut n, mut s, mut s2) = (0.0f64, 0.0f64, 0.0f64);
    for (v, m) in row.iter().zip(mask) {
        if *m > 0.0 {
            n += 1.0;
            s += *v as f64;
            s2 += (*v as f64) * (*v as f64);
        }
    }
    if n < 1.0 {
        return 0.0;
    }
    let mean = s / n;
    ((s2 / n - mean * mean).max(0.0)).sqrt() as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tf(start: u32, n: usize, v0: f32) -> TrackFeatures {
        TrackFeatures {
            start,
            rows: 4,
            values: (0..n * 4).map(|i| v0 + (i / 4) as f32).collect(),
            aspect: 1.0,
        }
    }

    #[test]
    fn placement_masks_and_gap_fill() {
        let mut w = WindowBatch::new(4, 64);
        // 10 frames, gap of 5, 10 frames: fits the window, starting at frame 1.
        w.push(
            &tf(1, 10, 0.0),
            &tf(16, 10, 15.0),
            Placement::Inference,
            None,
        );
        assert_eq!(w.len(), 1);
        let m = &w.masks;
        assert_eq!(m[..10], [1.0; 10]);
        assert_eq!(m[10..64], [0.0; 54]);
        assert_eq!(m[64 + 15..64 + 25], [1.0; 10]);
        // Row 0 goes 0..9 then the gap ramps 9 -> 15 over frames 11..15 (indices 10..14).
        let row0 = &w.features[..64];
        assert_eq!(row0[9], 9.0);
        assert_eq!(row0[12], 12.0);
        assert_eq!(row0[15], 15.0);
        assert_eq!(row0[30], 0.0, "after the second tracklet stays zero");
    }

    #[test]
    fn long_pairs_centre_on_the_gap() {
        let mut w = WindowBatch::new(4, 64);
        w.push(
            &tf(1, 100, 0.0),
            &tf(111, 100, 0.0),
            Placement::Inference,
            None,
        );
        // mid = (100 + 111) / 2 = 105: window 74..137; tracklet 1 fills 74..100 (27 frames).
        let m = &w.masks;
        assert_eq!(m[..64].iter().sum::<f32>(), 27.0);
        assert_eq!(m[64..].iter().sum::<f32>(), 27.0);
    }

    #[test]
    fn relative_rows_are_scale_free_around_the_junction() {
        // A person 0.2 image heights tall walking right at 0.01 widths per frame in a 16:9 frame,
        // and the same scene at half the scale: the relative windows must be equal.
        let walk = |scale: f32, start: u32, n: usize| TrackFeatures {
            start,
            rows: 4,
            values: (0..n)
                .flat_map(|k| {
                    let f = (start as usize + k) as f32;
                    [
                        scale * (0.1 + 0.01 * f),
                        scale * 0.5,
                        scale * 0.05,
                        scale * 0.2,
                    ]
                })
                .collect(),
            aspect: 16.0 / 9.0,
        };
        let mut w = WindowBatch::with_relative(4, 64, true);
        for scale in [1.0, 0.5] {
            w.push(
                &walk(scale, 1, 10),
                &walk(scale, 16, 10),
                Placement::Inference,
                None,
            );
        }
        let (a, b) = w.features.split_at(4 * 64);
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-5, "{x} vs {y}");
        }
        // The junction (frame 10, index 9) is the origin; the filled gap and the second tracklet
        // move on at 0.01 * 16/9 / 0.2 heights per frame; nothing outside the pair is set.
        assert_eq!([a[9], a[64 + 9], a[128 + 9], a[192 + 9]], [0.0; 4]);
        let step = 0.01 * 16.0 / 9.0 / 0.2;
        assert!((a[12] - 3.0 * step).abs() < 1e-5, "gap frame: {}", a[12]);
        assert!(
            (a[20] - 11.0 * step).abs() < 1e-5,
            "second tracklet: {}",
            a[20]
        );
        assert_eq!(a[30], 0.0, "after the second tracklet stays zero");
        // The original layout is untouched by the setting's default.
        let mut plain = WindowBatch::new(4, 64);
        plain.push(
            &walk(1.0, 1, 10),
            &walk(1.0, 16, 10),
            Placement::Inference,
            None,
        );
        assert!((plain.features[9] - 0.2).abs() < 1e-6);
    }
}
