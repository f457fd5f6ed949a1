//! Model files: safetensors with the config JSON in the metadata.

use std::collections::{HashMap, HashSet};
use std::io::Write;
use std::path::Path;

use burn::tensor::Device;
use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use crate::config::TrackletNetConfig;
use crate::error::{NnError, Result};
use crate::model::{TensorSource, TrackletNet};

/// Metadata key holding the [`TrackletNetConfig`] JSON.
pub const CONFIG_KEY: &str = "tnt.config";
/// Metadata key holding the format tag.
pub const FORMAT_KEY: &str = "tnt.format";
/// The format tag of this version.
pub const FORMAT: &str = "trackletnet-v1";

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> NnError + '_ {
    move |source| NnError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl TrackletNet {
    /// Serialises the network (weights + config metadata) to safetensors bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let tensors = self.named_tensors();
        let bytes: Vec<(String, Vec<usize>, Vec<u8>)> = tensors
            .into_iter()
            .map(|(n, s, v)| (n, s, v.iter().flat_map(|x| x.to_le_bytes()).collect()))
            .collect();
        let mut views = Vec::with_capacity(bytes.len());
        for (n, s, b) in &bytes {
            let view = TensorView::new(Dtype::F32, s.clone(), b)
                .map_err(|e| NnError::SafeTensors(e.to_string()))?;
            views.push((n.clone(), view));
        }
        let json =
            serde_json::to_string(&self.config).map_err(|e| NnError::Config(e.to_string()))?;
        let meta = HashMap::from([
            (CONFIG_KEY.to_string(), json),
            (FORMAT_KEY.to_string(), FORMAT.to_string()),
        ]);
        let bytes = safetensors::serialize(views, Some(meta))
            .map_err(|e| NnError::SafeTensors(e.to_string()))?;
        Ok(canonical_header(bytes))
    }

    /// Saves to `path` atomically (a temporary file in the same folder, created if missing, then
    /// a rename); a device or pipe is written in place.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let bytes = self.to_bytes()?;
        let io_err = |e| NnError::Io {
            path: path.to_path_buf(),
            source: e,
        };
        // A device or pipe (`/dev/null`) is written in place: a rename would replace it.
        if std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
            return std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .and_then(|mut f| f.write_all(&bytes))
                .map_err(io_err);
        }
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        // Unique per process and per call: two threads saving one path never share a temporary.
        static SERIAL: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let serial = SERIAL.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tmp = path.with_file_name(format!(".{name}.tmp{}-{serial}", std::process::id()));
        let write = || -> std::io::Result<()> {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)?;
            }
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(&bytes)?;
            f.sync_all()?;
            std::fs::rename(&tmp, path)
        };
        write().map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            io_err(e)
        })
    }

    /// Loads a network from safetensors bytes onto `device`.
    pub fn from_bytes(bytes: &[u8], device: &Device) -> Result<Self> {
        let config = read_config(bytes)?;
        let st =
            SafeTensors::deserialize(bytes).map_err(|e| NnError::SafeTensors(e.to_string()))?;
        let mut src = FileSource {
            st: &st,
            used: HashSet::new(),
        };
        let net = TrackletNet::build(&config, device, &mut src)?;
        let mut extra: Vec<String> = st
            .names()
            .into_iter()
            .filter(|n| !src.used.contains(*n))
            .map(String::from)
            .collect();
        extra.sort();
        if let Some(n) = extra.into_iter().next() {
            return Err(NnError::UnexpectedTensor(n));
        }
        Ok(net)
    }

    /// Loads a network from a model file onto `device`.
    pub fn load_on(path: impl AsRef<Path>, device: &Device) -> Result<Self> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(io_err(path))?;
        Self::from_bytes(&bytes, device)
    }
}

impl TrackletNet {
    /// Builds a network from named tensors (name → (shape, values)), e.g. converted weights;
    /// names and shapes as in [`TrackletNet::named_tensors`]. Missing, mis-shaped or extra
    /// tensors are errors.
    pub fn from_tensors(
        config: &TrackletNetConfig,
        device: &Device,
        tensors: &HashMap<String, (Vec<usize>, Vec<f32>)>,
    ) -> Result<Self> {
        let mut src = MapSource {
            map: tensors,
            used: HashSet::new(),
        };
        let net = TrackletNet::build(config, device, &mut src)?;
        let mut extra: Vec<&String> = tensors.keys().filter(|n| !src.used.contains(*n)).collect();
        extra.sort();
        if let Some(n) = extra.first() {
            return Err(NnError::UnexpectedTensor((*n).clone()));
        }
        Ok(net)
    }
}

/// The error for a tensor whose shape does not fit the network.
fn shape_mismatch(name: &str, expected: &[usize], found: &[usize]) -> NnError {
    NnError::ShapeMismatch {
        tensor: name.to_string(),
        expected: expected.to_vec(),
        found: found.to_vec(),
    }
}

struct MapSource<'a> {
    map: &'a HashMap<String, (Vec<usize>, Vec<f32>)>,
    used: HashSet<String>,
}

impl TensorSource for MapSource<'_> {
    fn take(
        &mut self,
        name: &str,
        shape: &[usize],
        _fan_in: usize,
        _bias: bool,
    ) -> Result<Vec<f32>> {
        let (s, v) = self
            .map
            .get(name)
            .ok_or_else(|| NnError::MissingTensor(name.to_string()))?;
        if s.as_slice() != shape || v.len() != shape.iter().product::<usize>() {
            return Err(shape_mismatch(name, shape, s));
        }
        finite(name, v)?;
        self.used.insert(name.to_string());
        Ok(v.clone())
    }
}

/// Reads only the config stored in a model file's metadata.
pub fn read_config(bytes: &[u8]) -> Result<TrackletNetConfig> {
    let (_, meta) =
        SafeTensors::read_metadata(bytes).map_err(|e| NnError::SafeTensors(e.to_string()))?;
    let md = meta
        .metadata()
        .as_ref()
        .ok_or_else(|| NnError::Format("no __metadata__".into()))?;
    match md.get(FORMAT_KEY) {
        Some(f) if f == FORMAT => {}
        Some(f) => {
            return Err(NnError::Format(format!(
                "{FORMAT_KEY} is `{f}`, expected `{FORMAT}`"
            )))
        }
        None => return Err(NnError::Format(format!("metadata lacks `{FORMAT_KEY}`"))),
    }
    let json = md
        .get(CONFIG_KEY)
        .ok_or_else(|| NnError::Format(format!("metadata lacks `{CONFIG_KEY}`")))?;
    let config: TrackletNetConfig =
        serde_json::from_str(json).map_err(|e| NnError::Config(format!("{CONFIG_KEY}: {e}")))?;
    config.validate()?;
    Ok(config)
}

/// Loads a model file onto burn's flex CPU device: `(config, model)`.
pub fn load(path: impl AsRef<Path>) -> Result<(TrackletNetConfig, TrackletNet)> {
    let net = TrackletNet::load_on(path, &crate::cpu_device())?;
    Ok((net.config.clone(), net))
}

struct FileSource<'a, 'd> {
    st: &'a SafeTensors<'d>,
    used: HashSet<String>,
}

impl TensorSource for FileSource<'_, '_> {
    fn take(
        &mut self,
        name: &str,
        shape: &[usize],
        _fan_in: usize,
        _bias: bool,
    ) -> Result<Vec<f32>> {
        let view = self
            .st
            .tensor(name)
            .map_err(|_| NnError::MissingTensor(name.to_string()))?;
        if view.dtype() != Dtype::F32 {
            return Err(NnError::DType {
                tensor: name.to_string(),
                found: format!("{:?}", view.dtype()),
            });
        }
        if view.shape() != shape {
            return Err(shape_mismatch(name, shape, view.shape()));
        }
        self.used.insert(name.to_string());
        let v: Vec<f32> = view
            .data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        finite(name, &v)?;
        Ok(v)
    }
}

/// Fails on the first NaN or infinite value of tensor `name`.
fn finite(name: &str, v: &[f32]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(NnError::NonFinite {
            tensor: name.to_string(),
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

/// Rewrites the safetensors JSON header with sorted keys (same length, same padding), so that the
/// same weights always give byte-identical files (the metadata map's order is otherwise random).
fn canonical_header(mut bytes: Vec<u8>) -> Vec<u8> {
    if bytes.len() < 8 {
        return bytes;
    }
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap_or([0; 8])) as usize;
    let Some(raw) = bytes.get(8..8 + n) else {
        return bytes;
    };
    let Ok(value) = serde_json::from_slice::<serde_json::Value>(raw) else {
        return bytes;
    };
    // serde_json's map is a BTreeMap: serialising it sorts every object's keys.
    let Ok(sorted) = serde_json::to_vec(&value) else {
        return bytes;
    };
    if sorted.len() > n {
        return bytes;
    }
    let header = &mut bytes[8..8 + n];
    header[..sorted.len()].copy_from_slice(&sorted);
    header[sorted.len()..].fill(b' ');
    bytes
}
