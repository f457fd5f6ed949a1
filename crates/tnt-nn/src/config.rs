//! Network configuration and the two presets.

use serde::{Deserialize, Serialize};

use crate::error::{NnError, Result};

/// How the weights are initialised.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Init {
    /// The authors' init: weights truncated normal σ = 0.1 (redrawn outside 2σ), biases 0.1.
    Paper,
    /// He init: weights truncated normal σ = sqrt(2 / fan_in) (redrawn outside 2σ), biases 0.
    #[default]
    He,
}

/// Architecture of a TrackletNet (see the crate docs for the layer-by-layer description). Unknown
/// fields are refused, so a file from a newer `tnt` is never scored as if its settings were absent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackletNetConfig {
    /// Number of appearance rows d after the 4 location rows (0 = location only).
    pub appearance_rows: usize,
    /// Time window T in frames (divisible by 8).
    pub window: usize,
    /// Temporal kernel sizes, run in parallel in every conv layer.
    pub kernels: Vec<usize>,
    /// Output channels per kernel of conv1, conv2, conv3.
    pub channels: [usize; 3],
    /// Hidden fully connected sizes (the output layer of 2 logits is added after them).
    pub fc: Vec<usize>,
    /// Dropout drop probability after each hidden FC layer in training (paper: keep 0.75 → 0.25).
    pub dropout: f64,
    /// false: x, y, w, h get four single-row branches with their own weights (paper); true: one
    /// location branch reads the four rows jointly as 4 input channels (+ 2 mask channels).
    pub shared_location_branch: bool,
    /// Conv layer (1, 2 or 3) after whose max-pool the appearance rows are averaged (paper: 3).
    #[serde(default = "default_mean_after")]
    pub appearance_mean_after: usize,
    /// Weight initialisation.
    #[serde(default)]
    pub init: Init,
    /// Embedding size the model's stored projection reads (0: no projection; the caller supplies
    /// the d appearance rows directly).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub appearance_input: usize,
    /// Location rows relative to the junction box (offsets in its heights, log size ratios)
    /// instead of image-normalised (the original).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub relative_rows: bool,
    /// Added to the "same object" logit when the network scores edges ([`crate::Scorer::score`]:
    /// cost = logit1 - logit0 - `link_prior`): the linking prior of a network trained on balanced
    /// pairs. Training and its validation read the raw logits.
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub link_prior: f64,
}

fn is_zero_f64(v: &f64) -> bool {
    *v == 0.0
}

fn is_zero(v: &usize) -> bool {
    *v == 0
}

fn default_mean_after() -> usize {
    3
}

impl TrackletNetConfig {
    /// The authors' network exactly: five independent branches (x, y, w, h and, if `d > 0`,
    /// appearance), kernels [3, 5, 9, 13], channels [16, 64, 128], FC 2048 → 1024 → 2, dropout
    /// 0.25. Init is He ([`Init::He`]): the authors' σ = 0.1 / bias 0.1 init ([`Init::Paper`],
    /// still selectable) starts at a loss near 60 and spikes above 1000 in the first Adam steps.
    pub fn paper(d: usize) -> Self {
        TrackletNetConfig {
            appearance_rows: d,
            window: 64,
            kernels: vec![3, 5, 9, 13],
            channels: [16, 64, 128],
            fc: vec![2048, 1024],
            dropout: 0.25,
            shared_location_branch: false,
            appearance_mean_after: 3,
            init: Init::He,
            appearance_input: 0,
            relative_rows: false,
            link_prior: 0.0,
        }
    }

    /// A small fast design: one joint location branch, kernels [3, 5], channels [8, 16, 32],
    /// appearance rows averaged after conv1, FC 128 → 32 → 2, dropout 0.1, He init.
    pub fn fast(d: usize) -> Self {
        TrackletNetConfig {
            appearance_rows: d,
            window: 64,
            kernels: vec![3, 5],
            channels: [8, 16, 32],
            fc: vec![128, 32],
            dropout: 0.1,
            shared_location_branch: true,
            appearance_mean_after: 1,
            init: Init::He,
            appearance_input: 0,
            relative_rows: false,
            link_prior: 0.0,
        }
    }

    /// The configuration as a JSON object holding every field a user may set by name, also
    /// `relative_rows`, which stored files leave out while it is false.
    pub fn editable_json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).expect("a plain struct serialises");
        if let Some(obj) = v.as_object_mut() {
            obj.insert("relative_rows".into(), self.relative_rows.into());
        }
        v
    }

    /// Total feature rows per pair, 4 + d.
    pub fn rows(&self) -> usize {
        4 + self.appearance_rows
    }

    /// Number of location branches (4 or 1).
    pub fn location_branches(&self) -> usize {
        if self.shared_location_branch {
            1
        } else {
            4
        }
    }

    /// Number of branches feeding the FC head.
    pub fn branches(&self) -> usize {
        self.location_branches() + usize::from(self.appearance_rows > 0)
    }

    /// Width of the flattened conv output that feeds the first FC layer.
    pub fn fc_input(&self) -> usize {
        self.branches() * self.kernels.len() * (self.window / 8) * self.channels[2]
    }

    /// Checks that the configuration describes a buildable network.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(NnError::Config(m));
        if self.window == 0 || !self.window.is_multiple_of(8) {
            return bad(format!(
                "window {} must be a positive multiple of 8",
                self.window
            ));
        }
        if self.kernels.is_empty() || self.kernels.contains(&0) {
            return bad(format!(
                "kernels {:?} must be non-empty and positive",
                self.kernels
            ));
        }
        let mut ks = self.kernels.clone();
        ks.sort_unstable();
        ks.dedup();
        if ks.len() != self.kernels.len() {
            return bad(format!("kernels {:?} must be distinct", self.kernels));
        }
        if self.channels.contains(&0) {
            return bad(format!("channels {:?} must be positive", self.channels));
        }
        if self.fc.contains(&0) {
            return bad(format!("fc sizes {:?} must be positive", self.fc));
        }
        if !(0.0..1.0).contains(&self.dropout) {
            return bad(format!("dropout {} must be in [0, 1)", self.dropout));
        }
        if !(1..=3).contains(&self.appearance_mean_after) {
            return bad(format!(
                "appearance_mean_after {} must be 1, 2 or 3",
                self.appearance_mean_after
            ));
        }
        if !self.link_prior.is_finite() {
            return bad(format!("link_prior {} must be finite", self.link_prior));
        }
        if self.appearance_input > 0 && self.appearance_rows == 0 {
            return bad(format!(
                "appearance_input {} needs appearance rows",
                self.appearance_input
            ));
        }
        Ok(())
    }

    /// The same network reading `input`-d embeddings through a stored projection to its d rows.
    pub fn with_projection(mut self, input: usize) -> Self {
        self.appearance_input = input;
        self
    }

    /// Multiply-accumulates per pair of one forward pass (convolutions and FC layers).
    pub fn macs_per_pair(&self) -> u64 {
        let t = self.window as u64;
        let ksum: u64 = self.kernels.iter().map(|&k| k as u64).sum();
        let nk = self.kernels.len() as u64;
        let c = self.channels.map(|c| c as u64);
        let cin = |layer: usize, feat_in: u64| -> u64 {
            match layer {
                0 => feat_in + 2,
                l => nk * c[l - 1] + 2,
            }
        };
        // One series through layers l0..3 with feature input width f at layer 0.
        let layer_macs = |l: usize, f: u64| -> u64 { (t >> l) * cin(l, f) * c[l] * ksum };
        let mut total = 0u64;
        let loc_in = if self.shared_location_branch { 4 } else { 1 };
        let loc_n = self.location_branches() as u64;
        for l in 0..3 {
            total += loc_n * layer_macs(l, loc_in);
        }
        let d = self.appearance_rows as u64;
        if d > 0 {
            for (l, &cl) in c.iter().enumerate() {
                let rows = if l < self.appearance_mean_after { d } else { 1 };
                // Per-row work excludes the mask channels, which are convolved once per pair.
                let per_row = (t >> l) * (cin(l, 1) - 2) * cl * ksum;
                total += rows * per_row + (t >> l) * 2 * cl * ksum;
            }
        }
        let mut width = self.fc_input() as u64;
        for &h in &self.fc {
            total += width * h as u64;
            width = h as u64;
        }
        total + width * 2
    }
}

impl Default for TrackletNetConfig {
    fn default() -> Self {
        Self::paper(0)
    }
}
