//! The network's weights: its layer list, import from the torch checkpoint (batch norm folded into
//! the convolutions) and the safetensors model file.

use std::collections::HashMap;
use std::path::Path;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use crate::error::{io_err, ReidError, Result};

/// Metadata key of the format tag in a re-ID safetensors file.
pub const FORMAT_KEY: &str = "tnt.format";
/// The format tag of this version.
pub const FORMAT: &str = "reid-deepsort-v1";
/// Embedding size.
pub const DIM: usize = 512;
/// Input height of a crop.
pub const CROP_H: usize = 128;
/// Input width of a crop.
pub const CROP_W: usize = 64;
/// Batch norm epsilon of the checkpoint (torch's default).
const BN_EPS: f32 = 1e-5;

/// One convolution of the network, batch norm folded in (so it always has a bias).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConvSpec {
    /// Input channels.
    pub cin: usize,
    /// Output channels.
    pub cout: usize,
    /// Square kernel size.
    pub k: usize,
    /// Stride.
    pub stride: usize,
}

impl ConvSpec {
    /// Zero padding on each side ('same' for stride 1).
    pub fn pad(&self) -> usize {
        self.k / 2
    }
}

/// A residual basic block: conv1 (with ReLU), conv2, and the 1x1 shortcut when it changes shape.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BlockSpec {
    /// Name prefix in the checkpoint (`layer2.0`).
    pub name: String,
    /// First 3x3 conv.
    pub conv1: ConvSpec,
    /// Second 3x3 conv.
    pub conv2: ConvSpec,
    /// 1x1 projection of the shortcut, if any.
    pub down: Option<ConvSpec>,
}

/// The blocks of the DeepSORT re-ID network: layer1 (64), layer2 (128), layer3 (256), layer4 (512),
/// two blocks each, the first block of layers 2-4 halving the resolution.
pub fn blocks() -> Vec<BlockSpec> {
    let mut out = Vec::new();
    let mut cin = 64;
    for (l, cout) in [64usize, 128, 256, 512].into_iter().enumerate() {
        for b in 0..2 {
            let first = b == 0;
            let down = first && l > 0;
            let c_in = if first { cin } else { cout };
            let stride = if down { 2 } else { 1 };
            out.push(BlockSpec {
                name: format!("layer{}.{b}", l + 1),
                conv1: ConvSpec {
                    cin: c_in,
                    cout,
                    k: 3,
                    stride,
                },
                conv2: ConvSpec {
                    cin: cout,
                    cout,
                    k: 3,
                    stride: 1,
                },
                down: (down || c_in != cout).then_some(ConvSpec {
                    cin: c_in,
                    cout,
                    k: 1,
                    stride,
                }),
            });
        }
        cin = cout;
    }
    out
}

/// The stem convolution (3 -> 64, 3x3, followed by ReLU and a 3x3/2 max pool).
pub const STEM: ConvSpec = ConvSpec {
    cin: 3,
    cout: 64,
    k: 3,
    stride: 1,
};

/// Every folded convolution by its model-file name (`stem`, `layer1.0.conv1`, `layer2.0.down`, ...),
/// in execution order.
pub fn conv_list() -> Vec<(String, ConvSpec)> {
    let mut v = vec![("stem".to_string(), STEM)];
    for b in blocks() {
        v.push((format!("{}.conv1", b.name), b.conv1));
        v.push((format!("{}.conv2", b.name), b.conv2));
        if let Some(d) = b.down {
            v.push((format!("{}.down", b.name), d));
        }
    }
    v
}

/// Multiply-adds x 2 of one 128x64 crop through the network (convolutions; pooling excluded).
pub fn flops_per_crop() -> f64 {
    let conv = |s: &ConvSpec, h: usize, w: usize| {
        2.0 * (s.cin * s.k * s.k * s.cout) as f64 * ((h / s.stride) * (w / s.stride)) as f64
    };
    let mut f = conv(&STEM, CROP_H, CROP_W);
    // After the 3x3/2 max pool.
    let (mut h, mut w) = (CROP_H / 2, CROP_W / 2);
    for b in blocks() {
        f += conv(&b.conv1, h, w);
        if let Some(d) = &b.down {
            f += conv(d, h, w);
        }
        h /= b.conv1.stride;
        w /= b.conv1.stride;
        f += conv(&b.conv2, h, w);
    }
    f
}

/// A residual block's convolutions in some network's form.
#[derive(Debug, Clone)]
pub struct Block<T> {
    /// First 3x3 conv (followed by ReLU).
    pub conv1: T,
    /// Second 3x3 conv (the residual is added after it).
    pub conv2: T,
    /// 1x1 projection of the shortcut, if any.
    pub down: Option<T>,
}

/// A folded convolution's parameters: weight `[cout, cin, k, k]` (row-major) and bias `[cout]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvWeights {
    /// Its shape.
    pub spec: ConvSpec,
    /// `cout * cin * k * k` weights.
    pub weight: Vec<f32>,
    /// `cout` biases.
    pub bias: Vec<f32>,
}

/// All folded convolutions, by name (see [`conv_list`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ReidWeights {
    /// name -> weights.
    pub convs: HashMap<String, ConvWeights>,
}

/// A checkpoint's tensors by name: (shape, f32 values).
pub type RawTensors = HashMap<String, (Vec<usize>, Vec<f32>)>;

/// Tensors of a torch checkpoint as f32 with shapes.
struct Raw<'a> {
    path: &'a Path,
    tensors: RawTensors,
}

impl Raw<'_> {
    fn get(&self, name: &str, shape: &[usize]) -> Result<&[f32]> {
        let (s, v) = self
            .tensors
            .get(name)
            .ok_or_else(|| ReidError::MissingTensor {
                path: self.path.to_path_buf(),
                tensor: name.to_string(),
            })?;
        if s != shape {
            return Err(ReidError::BadTensor {
                path: self.path.to_path_buf(),
                tensor: name.to_string(),
                expected: format!("shape {shape:?}"),
                found: format!("shape {s:?}"),
            });
        }
        Ok(v)
    }

    /// Folds conv `conv` (optional bias) and batch norm `bn` into one biased conv.
    fn fold(&self, conv: &str, conv_bias: bool, bn: &str, spec: ConvSpec) -> Result<ConvWeights> {
        let c = spec.cout;
        let w = self.get(&format!("{conv}.weight"), &[c, spec.cin, spec.k, spec.k])?;
        let b0 = if conv_bias {
            self.get(&format!("{conv}.bias"), &[c])?.to_vec()
        } else {
            vec![0.0; c]
        };
        let gamma = self.get(&format!("{bn}.weight"), &[c])?;
        let beta = self.get(&format!("{bn}.bias"), &[c])?;
        let mean = self.get(&format!("{bn}.running_mean"), &[c])?;
        let var = self.get(&format!("{bn}.running_var"), &[c])?;
        let per = spec.cin * spec.k * spec.k;
        let mut weight = w.to_vec();
        let mut bias = vec![0.0f32; c];
        for o in 0..c {
            let s = gamma[o] / (var[o] + BN_EPS).sqrt();
            weight[o * per..(o + 1) * per]
                .iter_mut()
                .for_each(|x| *x *= s);
            bias[o] = beta[o] + (b0[o] - mean[o]) * s;
        }
        Ok(ConvWeights { spec, weight, bias })
    }
}

/// Every floating-point tensor of a torch checkpoint (`net_dict` entry or plain state dict) as
/// (shape, f32 values), unfolded, by name.
pub fn torch_tensors(path: &Path) -> Result<RawTensors> {
    let fail = |reason: String| ReidError::Checkpoint {
        path: path.to_path_buf(),
        reason,
    };
    // DeepSORT's file is `{net_dict: ..., acc, epoch}`; a plain state dict is accepted too.
    let reader = pytorch_reader::PytorchReader::with_top_level_key(path, "net_dict")
        .or_else(|_| pytorch_reader::PytorchReader::new(path))
        .map_err(|e| fail(e.to_string()))?;
    let mut out = HashMap::new();
    for (name, t) in reader.tensors() {
        let shape = t.shape().to_vec();
        let bytes = t
            .read()
            .map_err(|e| fail(format!("tensor `{name}`: {e}")))?;
        let v: Vec<f32> = match t.dtype() {
            pytorch_reader::DType::F32 => bytes
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect(),
            pytorch_reader::DType::F64 => bytes
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])) as f32)
                .collect(),
            _ if name.ends_with("num_batches_tracked") => continue,
            other => {
                return Err(ReidError::BadTensor {
                    path: path.to_path_buf(),
                    tensor: name.clone(),
                    expected: "float32 or float64".into(),
                    found: format!("{other:?}"),
                })
            }
        };
        out.insert(name.clone(), (shape, v));
    }
    Ok(out)
}

impl ReidWeights {
    /// Reads a torch checkpoint of the DeepSORT re-ID network (legacy `.t7` or zip `.pt`) and folds
    /// every batch norm into its convolution. A tensor that is missing or does not fit is an error
    /// naming it.
    pub fn from_torch(path: &Path) -> Result<ReidWeights> {
        let raw = Raw {
            path,
            tensors: torch_tensors(path)?,
        };
        let mut convs = HashMap::new();
        convs.insert("stem".into(), raw.fold("conv.0", true, "conv.1", STEM)?);
        for b in blocks() {
            let n = &b.name;
            convs.insert(
                format!("{n}.conv1"),
                raw.fold(&format!("{n}.conv1"), false, &format!("{n}.bn1"), b.conv1)?,
            );
            convs.insert(
                format!("{n}.conv2"),
                raw.fold(&format!("{n}.conv2"), false, &format!("{n}.bn2"), b.conv2)?,
            );
            if let Some(d) = b.down {
                convs.insert(
                    format!("{n}.down"),
                    raw.fold(
                        &format!("{n}.downsample.0"),
                        false,
                        &format!("{n}.downsample.1"),
                        d,
                    )?,
                );
            }
        }
        Ok(ReidWeights { convs })
    }

    /// Serialises to safetensors bytes (tensors `{conv}.weight`, `{conv}.bias`; format tag in the
    /// metadata), with a deterministic layout.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut names: Vec<&String> = self.convs.keys().collect();
        names.sort();
        let mut bufs: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
        for n in names {
            let c = &self.convs[n];
            let s = c.spec;
            let le = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
            bufs.push((
                format!("{n}.weight"),
                vec![s.cout, s.cin, s.k, s.k],
                le(&c.weight),
            ));
            bufs.push((format!("{n}.bias"), vec![s.cout], le(&c.bias)));
        }
        let mut views = Vec::new();
        for (n, s, b) in &bufs {
            let v = TensorView::new(Dtype::F32, s.clone(), b).map_err(|e| ReidError::Format {
                path: "<memory>".into(),
                reason: e.to_string(),
            })?;
            views.push((n.clone(), v));
        }
        let meta = HashMap::from([(FORMAT_KEY.to_string(), FORMAT.to_string())]);
        safetensors::serialize(views, Some(meta)).map_err(|e| ReidError::Format {
            path: "<memory>".into(),
            reason: e.to_string(),
        })
    }

    /// Writes the safetensors file atomically (temporary file, then rename).
    pub fn save(&self, path: &Path) -> Result<()> {
        let bytes = self.to_bytes()?;
        tnt_mot::records::write_atomic(path, &bytes)?;
        Ok(())
    }

    /// Reads a re-ID safetensors file written by [`ReidWeights::save`]; every tensor is checked.
    pub fn load(path: &Path) -> Result<ReidWeights> {
        let bytes = std::fs::read(path).map_err(io_err(path))?;
        Self::from_bytes(&bytes, path)
    }

    /// Parses safetensors bytes (`path` only names the source in errors).
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<ReidWeights> {
        let fmt = |reason: String| ReidError::Format {
            path: path.to_path_buf(),
            reason,
        };
        let (_, meta) = SafeTensors::read_metadata(bytes).map_err(|e| fmt(e.to_string()))?;
        let tag = meta
            .metadata()
            .as_ref()
            .and_then(|m| m.get(FORMAT_KEY).cloned());
        if tag.as_deref() != Some(FORMAT) {
            return Err(fmt(format!(
                "format tag {tag:?}, expected {FORMAT:?} (import a torch checkpoint with `tnt models import`)"
            )));
        }
        let st = SafeTensors::deserialize(bytes).map_err(|e| fmt(e.to_string()))?;
        let mut convs = HashMap::new();
        let expected: usize = conv_list().len() * 2;
        if st.len() != expected {
            return Err(fmt(format!("{} tensors, expected {expected}", st.len())));
        }
        for (name, spec) in conv_list() {
            let get = |suffix: &str, shape: Vec<usize>| -> Result<Vec<f32>> {
                let t = format!("{name}.{suffix}");
                let v = st.tensor(&t).map_err(|_| ReidError::MissingTensor {
                    path: path.to_path_buf(),
                    tensor: t.clone(),
                })?;
                if v.dtype() != Dtype::F32 || v.shape() != shape.as_slice() {
                    return Err(ReidError::BadTensor {
                        path: path.to_path_buf(),
                        tensor: t,
                        expected: format!("F32 {shape:?}"),
                        found: format!("{:?} {:?}", v.dtype(), v.shape()),
                    });
                }
                Ok(v.data()
                    .chunks_exact(4)
                    .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                    .collect())
            };
            let weight = get("weight", vec![spec.cout, spec.cin, spec.k, spec.k])?;
            let bias = get("bias", vec![spec.cout])?;
            convs.insert(name, ConvWeights { spec, weight, bias });
        }
        Ok(ReidWeights { convs })
    }

    /// The stem and every block's convolutions, each converted by `f` (how a network holds them).
    pub fn layers<T>(&self, f: impl Fn(&ConvWeights) -> T) -> (T, Vec<Block<T>>) {
        let conv = |name: String| f(&self.convs[&name]);
        let blocks = blocks()
            .iter()
            .map(|b| Block {
                conv1: conv(format!("{}.conv1", b.name)),
                conv2: conv(format!("{}.conv2", b.name)),
                down: b.down.map(|_| conv(format!("{}.down", b.name))),
            })
            .collect();
        (f(&self.convs["stem"]), blocks)
    }

    /// A 64-bit fingerprint of the weights (part of the embedding cache key).
    pub fn fingerprint(&self) -> u64 {
        let mut h = crate::cache::Fnv::new();
        for (name, _) in conv_list() {
            let c = &self.convs[&name];
            h.write(name.as_bytes());
            for x in c.weight.iter().chain(&c.bias) {
                h.write(&x.to_le_bytes());
            }
        }
        h.finish()
    }
}
