//! The TrackletNet module and its forward pass.

use burn::module::{Module, Param};
use burn::tensor::activation::relu;
use burn::tensor::module::conv1d;
use burn::tensor::ops::{ConvOptions, PadMode};
use burn::tensor::{Device, Tensor, TensorData};

use crate::config::{Init, TrackletNetConfig};
use crate::error::{NnError, Result};
use crate::projection::{Projection, BASIS_TENSOR, MEAN_TENSOR};
use crate::rng::Rng;

/// One temporal convolution (kernel 1×k, stride 1, 'same' zero padding).
#[derive(Module, Debug)]
pub struct TimeConv {
    /// Weight `[out, in, k]`.
    pub weight: Param<Tensor<3>>,
    /// Bias `[out]`.
    pub bias: Param<Tensor<1>>,
    /// Zero padding before the window.
    pub pad_left: usize,
    /// Zero padding after the window.
    pub pad_right: usize,
}

impl TimeConv {
    fn options(&self) -> ConvOptions<1> {
        ConvOptions::new_with_padding([1], [(self.pad_left, self.pad_right)], [1], 1)
    }

    /// Convolves `x: [B*r, Cf, T]` (r feature rows per pair) whose last 2 input channels are the
    /// pair's masks `[B, 2, T]`, shared by all r rows: for r > 1 the mask part is convolved once
    /// per pair and broadcast, which is the same arithmetic as concatenating the masks per row.
    fn forward_rows(&self, x: Tensor<3>, r: usize, masks: Tensor<3>) -> Tensor<3> {
        if r == 1 {
            return conv1d(
                Tensor::cat(vec![x, masks], 1),
                self.weight.val(),
                Some(self.bias.val()),
                self.options(),
            );
        }
        let w = self.weight.val();
        let [co, ci, k] = w.dims();
        let cf = ci - 2;
        let [n, _, t] = x.dims();
        let b = n / r;
        let wf = w.clone().slice([0..co, 0..cf, 0..k]);
        let wm = w.slice([0..co, cf..ci, 0..k]);
        let yf = conv1d(x, wf, None, self.options()).reshape([b, r, co, t]);
        let ym = conv1d(masks, wm, Some(self.bias.val()), self.options()).reshape([b, 1, co, t]);
        (yf + ym).reshape([n, co, t])
    }
}

/// One branch: three conv layers, each with one [`TimeConv`] per kernel size.
#[derive(Module, Debug)]
pub struct Branch {
    /// Conv layer 1, one conv per kernel.
    pub conv1: Vec<TimeConv>,
    /// Conv layer 2, one conv per kernel.
    pub conv2: Vec<TimeConv>,
    /// Conv layer 3, one conv per kernel.
    pub conv3: Vec<TimeConv>,
}

/// Max-pool by 2 in time: `[N, C, T] -> [N, C, T/2]`.
fn pool(x: Tensor<3>) -> Tensor<3> {
    let [n, c, t] = x.dims();
    x.reshape([n, c, t / 2, 2])
        .max_dim(3)
        .reshape([n, c, t / 2])
}

/// Builds one layer's kernels as a single conv of the largest kernel size: each kernel's weight is
/// zero-padded in time to `kmax` (aligned as its own 'same' padding would place it) and stacked
/// along the outputs; with `masks`, two fixed identity outputs copy the mask input channels
/// through, so the pooled masks come out of the conv already concatenated. Same arithmetic as
/// the separate convs, but one large GEMM instead of several small ones.
fn fused_layer(
    convs: &[TimeConv],
    kernels: &[usize],
    masks: bool,
) -> (Tensor<3>, Tensor<1>, usize, usize) {
    let kmax = kernels.iter().copied().max().unwrap_or(1);
    let (pl, pr) = ((kmax - 1) / 2, kmax / 2);
    let mut ws = Vec::with_capacity(convs.len() + 1);
    let mut bs = Vec::with_capacity(convs.len() + 1);
    for (conv, &k) in convs.iter().zip(kernels) {
        let w = conv.weight.val();
        let (a, b) = (pl - (k - 1) / 2, pr - k / 2);
        ws.push(if a + b > 0 {
            w.pad([(a, b)], PadMode::Constant(0.0))
        } else {
            w
        });
        bs.push(conv.bias.val());
    }
    if masks {
        let device = ws[0].device();
        let cin = ws[0].dims()[1];
        let mut id = vec![0.0f32; 2 * cin * kmax];
        id[(cin - 2) * kmax + pl] = 1.0;
        id[cin * kmax + (cin - 1) * kmax + pl] = 1.0;
        ws.push(Tensor::from_data(
            TensorData::new(id, [2, cin, kmax]),
            &device,
        ));
        bs.push(Tensor::zeros([2], &device));
    }
    (Tensor::cat(ws, 0), Tensor::cat(bs, 0), pl, pr)
}

impl Branch {
    fn layer(&self, l: usize) -> &[TimeConv] {
        match l {
            0 => &self.conv1,
            1 => &self.conv2,
            _ => &self.conv3,
        }
    }

    /// Runs `x: [B*r, Cf, T]` (feature channels only; r rows per pair share the masks) and
    /// averages rows after layer `mean_after` (1-based). Returns `[B, nk*C3, T/8]`, kernel-major.
    fn forward(
        &self,
        x: Tensor<3>,
        r: usize,
        masks: &[Tensor<3>; 3],
        mean_after: usize,
        kernels: &[usize],
        fused: bool,
    ) -> Tensor<3> {
        if fused {
            self.forward_fused(x, r, masks, mean_after, kernels)
        } else {
            self.forward_separate(x, r, masks, mean_after)
        }
    }

    fn forward_separate(
        &self,
        mut x: Tensor<3>,
        mut r: usize,
        masks: &[Tensor<3>; 3],
        mean_after: usize,
    ) -> Tensor<3> {
        for (l, mask) in masks.iter().enumerate() {
            let outs = self
                .layer(l)
                .iter()
                .map(|conv| relu(pool(conv.forward_rows(x.clone(), r, mask.clone()))))
                .collect::<Vec<_>>();
            x = Tensor::cat(outs, 1);
            if l + 1 == mean_after && r > 1 {
                x = mean_rows(x, r);
                r = 1;
            }
        }
        x
    }

    fn forward_fused(
        &self,
        mut x: Tensor<3>,
        mut r: usize,
        masks: &[Tensor<3>; 3],
        mean_after: usize,
        kernels: &[usize],
    ) -> Tensor<3> {
        // Layer 1 input: append the masks (per row, or once per pair and broadcast).
        for l in 0..3 {
            let (w, b, pl, pr) = fused_layer(self.layer(l), kernels, l < 2);
            let opts = ConvOptions::new_with_padding([1], [(pl, pr)], [1], 1);
            let y = if l > 0 || r == 1 {
                let input = if l == 0 {
                    Tensor::cat(vec![x, masks[0].clone()], 1)
                } else {
                    x
                };
                conv1d(input, w, Some(b), opts)
            } else {
                let [co, ci, k] = w.dims();
                let [n, _, t] = x.dims();
                let wf = w.clone().slice([0..co, 0..ci - 2, 0..k]);
                let wm = w.slice([0..co, ci - 2..ci, 0..k]);
                let yf = conv1d(x, wf, None, opts.clone()).reshape([n / r, r, co, t]);
                let ym = conv1d(masks[0].clone(), wm, Some(b), opts).reshape([n / r, 1, co, t]);
                (yf + ym).reshape([n, co, t])
            };
            x = relu(pool(y));
            if l + 1 == mean_after && r > 1 {
                x = mean_rows(x, r);
                r = 1;
            }
        }
        x
    }
}

/// Averages `[B*r, C, T]` over the r rows of each pair: `[B, C, T]`.
fn mean_rows(x: Tensor<3>, r: usize) -> Tensor<3> {
    let [n, c, t] = x.dims();
    x.reshape([n / r, r, c, t])
        .mean_dim(1)
        .reshape([n / r, c, t])
}

/// A fully connected layer, `y = x W + b`.
#[derive(Module, Debug)]
pub struct Dense {
    /// Weight `[in, out]`.
    pub weight: Param<Tensor<2>>,
    /// Bias `[out]`.
    pub bias: Param<Tensor<1>>,
}

impl Dense {
    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        x.matmul(self.weight.val()) + self.bias.val().unsqueeze::<2>()
    }
}

/// TrackletNet: pairwise tracklet connectivity logits (class 0 = same object, 1 = different).
#[derive(Module, Debug)]
pub struct TrackletNet {
    /// Location branches: x, y, w, h (or one joint branch).
    pub location: Vec<Branch>,
    /// The appearance branch (empty when d = 0).
    pub appearance: Vec<Branch>,
    /// Hidden FC layers then the 2-logit output layer.
    pub fc: Vec<Dense>,
    /// The architecture (read it with [`TrackletNet::config`]).
    #[module(skip)]
    pub(crate) config: TrackletNetConfig,
    /// Run each layer's kernels as one zero-padded conv (same arithmetic; a speed choice).
    #[module(skip)]
    pub(crate) fused: bool,
    /// The embedding-to-rows projection (present when `config.appearance_input > 0`).
    #[module(skip)]
    pub(crate) projection: Option<Projection>,
}

/// Whether running each layer's kernels as one conv of the largest size pays off: when the
/// zero taps add at most ~50% work, or the layers are too narrow for GEMM efficiency.
fn default_fused(config: &TrackletNetConfig) -> bool {
    let kmax = config.kernels.iter().copied().max().unwrap_or(1);
    let taps: usize = config.kernels.iter().sum();
    let efficiency = taps as f64 / (kmax * config.kernels.len()) as f64;
    efficiency >= 0.65 || config.channels[2] * config.kernels.len() <= 64
}

/// Supplies parameter values while a network is built (random init or a model file).
pub(crate) trait TensorSource {
    /// Values for tensor `name` of `shape`; `fan_in` is the weight's fan-in.
    fn take(&mut self, name: &str, shape: &[usize], fan_in: usize, bias: bool) -> Result<Vec<f32>>;
}

/// Random initialisation from a seeded [`Rng`].
pub(crate) struct InitSource {
    pub rng: Rng,
    pub init: Init,
}

impl TensorSource for InitSource {
    fn take(&mut self, name: &str, shape: &[usize], fan_in: usize, bias: bool) -> Result<Vec<f32>> {
        let n: usize = shape.iter().product();
        if name == BASIS_TENSOR {
            // Placeholder until a fitted projection is set: the first rows of the identity.
            let (rows, input) = (shape[0], shape[1]);
            let mut v = vec![0.0f32; n];
            for r in 0..rows.min(input) {
                v[r * input + r] = 1.0;
            }
            return Ok(v);
        }
        if name == MEAN_TENSOR {
            return Ok(vec![0.0; n]);
        }
        let (std, b) = match self.init {
            Init::Paper => (0.1, 0.1),
            Init::He => ((2.0 / fan_in as f64).sqrt(), 0.0),
        };
        Ok(if bias {
            vec![b as f32; n]
        } else {
            (0..n)
                .map(|_| self.rng.truncated_normal(std) as f32)
                .collect()
        })
    }
}

/// Names of the location branches for a config.
pub(crate) fn location_names(config: &TrackletNetConfig) -> &'static [&'static str] {
    if config.shared_location_branch {
        &["loc"]
    } else {
        &["x", "y", "w", "h"]
    }
}

fn param<const D: usize>(
    src: &mut dyn TensorSource,
    device: &Device,
    name: String,
    shape: [usize; D],
    fan_in: usize,
    bias: bool,
) -> Result<Param<Tensor<D>>> {
    let v = src.take(&name, &shape, fan_in, bias)?;
    Ok(Param::from_data(TensorData::new(v, shape), device))
}

impl TrackletNet {
    /// A randomly initialised network (init scheme from the config), deterministic for `seed`.
    pub fn new(config: &TrackletNetConfig, device: &Device, seed: u64) -> Result<Self> {
        let mut src = InitSource {
            rng: Rng::new(seed),
            init: config.init,
        };
        Self::build(config, device, &mut src)
    }

    pub(crate) fn build(
        config: &TrackletNetConfig,
        device: &Device,
        src: &mut dyn TensorSource,
    ) -> Result<Self> {
        config.validate()?;
        let c = config.channels;
        let nk = config.kernels.len();
        let branch = |src: &mut dyn TensorSource, name: &str, feat_in: usize| -> Result<Branch> {
            let mut layers = Vec::new();
            for l in 0..3 {
                let cin = if l == 0 {
                    feat_in + 2
                } else {
                    nk * c[l - 1] + 2
                };
                let mut convs = Vec::new();
                for &k in &config.kernels {
                    let base = format!("{name}.conv{}.k{k}", l + 1);
                    let weight = param(
                        src,
                        device,
                        format!("{base}.weight"),
                        [c[l], cin, k],
                        cin * k,
                        false,
                    )?;
                    let bias = param(src, device, format!("{base}.bias"), [c[l]], cin * k, true)?;
                    // TensorFlow 'SAME': the extra pad of an even kernel goes after the window.
                    convs.push(TimeConv {
                        weight,
                        bias,
                        pad_left: (k - 1) / 2,
                        pad_right: k / 2,
                    });
                }
                layers.push(convs);
            }
            let conv3 = layers.pop().unwrap_or_default();
            let conv2 = layers.pop().unwrap_or_default();
            let conv1 = layers.pop().unwrap_or_default();
            Ok(Branch {
                conv1,
                conv2,
                conv3,
            })
        };
        let loc_in = if config.shared_location_branch { 4 } else { 1 };
        let mut location = Vec::new();
        for name in location_names(config) {
            location.push(branch(src, name, loc_in)?);
        }
        let mut appearance = Vec::new();
        if config.appearance_rows > 0 {
            appearance.push(branch(src, "app", 1)?);
        }
        let mut fc = Vec::new();
        let mut width = config.fc_input();
        let sizes: Vec<usize> = config
            .fc
            .iter()
            .copied()
            .chain(std::iter::once(2))
            .collect();
        for (i, &h) in sizes.iter().enumerate() {
            let weight = param(
                src,
                device,
                format!("fc{}.weight", i + 1),
                [width, h],
                width,
                false,
            )?;
            let bias = param(src, device, format!("fc{}.bias", i + 1), [h], width, true)?;
            fc.push(Dense { weight, bias });
            width = h;
        }
        let projection = if config.appearance_input > 0 {
            let (input, rows) = (config.appearance_input, config.appearance_rows);
            let mean = src.take(MEAN_TENSOR, &[input], input, true)?;
            let basis = src.take(BASIS_TENSOR, &[rows, input], input, false)?;
            Some(Projection::new(input, rows, mean, basis)?)
        } else {
            None
        };
        Ok(TrackletNet {
            location,
            appearance,
            fc,
            config: config.clone(),
            fused: default_fused(config),
            projection,
        })
    }

    /// The stored embedding-to-rows projection, if the network reads embeddings through one.
    pub fn projection(&self) -> Option<&Projection> {
        self.projection.as_ref()
    }

    /// Replaces the stored projection (e.g. with a PCA fitted on training embeddings); its sizes
    /// must be the config's `appearance_input` and `appearance_rows`.
    pub fn set_projection(&mut self, p: Projection) -> Result<()> {
        let (input, rows) = (self.config.appearance_input, self.config.appearance_rows);
        if input == 0 || p.input != input || p.rows != rows {
            return Err(NnError::Config(format!(
                "a {} -> {} projection does not fit a network reading {input}-d embeddings into {rows} rows",
                p.input, p.rows
            )));
        }
        self.projection = Some(p);
        Ok(())
    }

    /// The architecture of this network.
    pub fn config(&self) -> &TrackletNetConfig {
        &self.config
    }

    /// Chooses whether each layer's kernels run as one zero-padded conv (default: a heuristic).
    /// Both give the same outputs up to float rounding; this only changes speed.
    pub fn with_fused_kernels(mut self, fused: bool) -> Self {
        self.fused = fused;
        self
    }

    /// Logits `[B, 2]` for `features: [B, 4+d, T]` and `masks: [B, 2, T]` (no dropout).
    ///
    /// # Panics
    /// If the shapes do not match the config (use [`crate::Scorer`] for checked input).
    pub fn forward(&self, features: Tensor<3>, masks: Tensor<3>) -> Tensor<2> {
        self.forward_with_dropout(features, masks, None)
    }

    /// Forward pass; with `Some(rng)`, applies training dropout after each hidden FC layer.
    pub(crate) fn forward_with_dropout(
        &self,
        features: Tensor<3>,
        masks: Tensor<3>,
        mut dropout: Option<&mut Rng>,
    ) -> Tensor<2> {
        let cfg = &self.config;
        let [b, rows, t] = features.dims();
        assert_eq!(
            rows,
            cfg.rows(),
            "features have {rows} rows, the network expects {}",
            cfg.rows()
        );
        assert_eq!(
            t, cfg.window,
            "features have window {t}, the network expects {}",
            cfg.window
        );
        assert_eq!(masks.dims(), [b, 2, t], "masks must be [B, 2, T]");
        let m1 = pool(masks.clone());
        let m2 = pool(m1.clone());
        let ms = [masks, m1, m2];
        let ks = &cfg.kernels;
        // One [B, nk*C3, T/8] tensor per branch.
        let mut per_branch: Vec<Tensor<3>> = Vec::new();
        if cfg.shared_location_branch {
            let x = features.clone().slice([0..b, 0..4, 0..t]);
            per_branch.push(self.location[0].forward(x, 1, &ms, 3, ks, self.fused));
        } else {
            for (r, br) in self.location.iter().enumerate() {
                let x = features.clone().slice([0..b, r..r + 1, 0..t]);
                per_branch.push(br.forward(x, 1, &ms, 3, ks, self.fused));
            }
        }
        if let Some(app) = self.appearance.first() {
            let d = cfg.appearance_rows;
            let a = features.slice([0..b, 4..rows, 0..t]).reshape([b * d, 1, t]);
            per_branch.push(app.forward(a, d, &ms, cfg.appearance_mean_after, ks, self.fused));
        }
        // Flatten: branch-major, then kernel, then time, channel fastest (TensorFlow's [T, C]
        // flattening within each (branch, kernel) block).
        let nk = ks.len();
        let blocks: Vec<Tensor<2>> = per_branch
            .into_iter()
            .map(|o| {
                let [_, c, t8] = o.dims();
                let c3 = c / nk;
                o.reshape([b, nk, c3, t8])
                    .swap_dims(2, 3)
                    .reshape([b, nk * t8 * c3])
            })
            .collect();
        let mut x = Tensor::cat(blocks, 1);
        let last = self.fc.len() - 1;
        for (i, layer) in self.fc.iter().enumerate() {
            x = layer.forward(x);
            if i < last {
                x = relu(x);
                if let Some(rng) = dropout.as_deref_mut() {
                    x = apply_dropout(x, cfg.dropout, rng);
                }
            }
        }
        x
    }

    /// Every parameter as (name, shape, values), in build order.
    pub fn named_tensors(&self) -> Vec<(String, Vec<usize>, Vec<f32>)> {
        let mut out = Vec::new();
        let vals = |d: TensorData| d.try_to_vec::<f32>().expect("f32 parameters");
        let conv_branch =
            |name: &str, br: &Branch, out: &mut Vec<(String, Vec<usize>, Vec<f32>)>| {
                for (l, layer) in [&br.conv1, &br.conv2, &br.conv3].into_iter().enumerate() {
                    for (conv, &k) in layer.iter().zip(&self.config.kernels) {
                        let base = format!("{name}.conv{}.k{k}", l + 1);
                        let w = conv.weight.val();
                        out.push((
                            format!("{base}.weight"),
                            w.dims().to_vec(),
                            vals(w.into_data()),
                        ));
                        let bb = conv.bias.val();
                        out.push((
                            format!("{base}.bias"),
                            bb.dims().to_vec(),
                            vals(bb.into_data()),
                        ));
                    }
                }
            };
        for (name, br) in location_names(&self.config).iter().zip(&self.location) {
            conv_branch(name, br, &mut out);
        }
        if let Some(app) = self.appearance.first() {
            conv_branch("app", app, &mut out);
        }
        for (i, layer) in self.fc.iter().enumerate() {
            let w = layer.weight.val();
            out.push((
                format!("fc{}.weight", i + 1),
                w.dims().to_vec(),
                vals(w.into_data()),
            ));
            let bb = layer.bias.val();
            out.push((
                format!("fc{}.bias", i + 1),
                bb.dims().to_vec(),
                vals(bb.into_data()),
            ));
        }
        if let Some(p) = &self.projection {
            out.push((MEAN_TENSOR.into(), vec![p.input], p.mean.clone()));
            out.push((BASIS_TENSOR.into(), vec![p.rows, p.input], p.basis.clone()));
        }
        out
    }

    /// Number of scalar parameters.
    pub fn param_count(&self) -> usize {
        self.num_params()
    }
}

/// Inverted dropout with drop probability `p`, masks drawn from `rng`.
fn apply_dropout(x: Tensor<2>, p: f64, rng: &mut Rng) -> Tensor<2> {
    if p <= 0.0 {
        return x;
    }
    let [b, h] = x.dims();
    let keep = 1.0 - p;
    let scale = (1.0 / keep) as f32;
    let mask: Vec<f32> = (0..b * h)
        .map(|_| if rng.uniform() < keep { scale } else { 0.0 })
        .collect();
    let m = Tensor::<2>::from_data(TensorData::new(mask, [b, h]), &x.device());
    x * m
}

/// Builds the input tensors of pairs `start..end` of a batch on `device`.
pub(crate) fn batch_tensors(
    batch: &crate::PairBatch,
    start: usize,
    end: usize,
    device: &Device,
) -> (Tensor<3>, Tensor<3>) {
    let (fr, mr) = (batch.rows * batch.t, 2 * batch.t);
    let f = Tensor::<3>::from_data(
        TensorData::new(
            batch.features[start * fr..end * fr].to_vec(),
            [end - start, batch.rows, batch.t],
        ),
        device,
    );
    let m = Tensor::<3>::from_data(
        TensorData::new(
            batch.masks[start * mr..end * mr].to_vec(),
            [end - start, 2, batch.t],
        ),
        device,
    );
    (f, m)
}

/// Checks that a batch fits a network config.
pub(crate) fn check_batch(batch: &crate::PairBatch, config: &TrackletNetConfig) -> Result<()> {
    batch.validate()?;
    if batch.rows != config.rows() || batch.t != config.window {
        return Err(NnError::Batch(format!(
            "batch is rows={} t={}, the network expects rows={} t={}",
            batch.rows,
            batch.t,
            config.rows(),
            config.window
        )));
    }
    Ok(())
}
