//! Choosing where the networks run: the flex CPU backend, or a CUDA GPU (feature `cuda`).

use std::fmt;
use std::str::FromStr;

use burn::tensor::{Device, Tensor};

use crate::error::{NnError, Result};

/// A device named on the command line: `cpu`, `cuda` (GPU 0) or `cuda:N`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DeviceSpec {
    /// burn's flex CPU backend (multi-threaded through rayon).
    #[default]
    Cpu,
    /// CUDA GPU with this index.
    Cuda(usize),
}

impl DeviceSpec {
    /// True when the networks run on a GPU.
    pub fn is_gpu(self) -> bool {
        matches!(self, DeviceSpec::Cuda(_))
    }
}

impl FromStr for DeviceSpec {
    type Err = NnError;

    fn from_str(s: &str) -> Result<Self> {
        let t = s.trim().to_ascii_lowercase();
        match t.as_str() {
            "cpu" => Ok(DeviceSpec::Cpu),
            "cuda" | "gpu" => Ok(DeviceSpec::Cuda(0)),
            _ => t
                .strip_prefix("cuda:")
                .and_then(|i| i.parse().ok())
                .map(DeviceSpec::Cuda)
                .ok_or_else(|| {
                    NnError::Device(format!(
                        "unknown device `{s}`: expected `cpu`, `cuda` or `cuda:N` (N = GPU index)"
                    ))
                }),
        }
    }
}

impl fmt::Display for DeviceSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DeviceSpec::Cpu => write!(f, "cpu"),
            DeviceSpec::Cuda(i) => write!(f, "cuda:{i}"),
        }
    }
}

/// True when this build includes burn's CUDA backend (feature `cuda`).
pub const CUDA_BUILT: bool = cfg!(feature = "cuda");

/// Opens `spec`; a GPU is first proved to work with a tiny computation, so a missing driver or
/// GPU is an error naming the device rather than a panic deep inside the first batch (open a GPU
/// before other threads start: the probe silences the panic hook while it runs).
pub fn open(spec: DeviceSpec) -> Result<Device> {
    match spec {
        DeviceSpec::Cpu => Ok(crate::cpu_device()),
        DeviceSpec::Cuda(index) => {
            let device = cuda(index)?;
            probe(&device)
                .map_err(|why| NnError::Device(format!("device {spec} is not usable: {why}")))?;
            Ok(device)
        }
    }
}

#[cfg(feature = "cuda")]
fn cuda(index: usize) -> Result<Device> {
    driver_loads()
        .map_err(|why| NnError::Device(format!("device cuda:{index} is not usable: {why}")))?;
    Ok(Device::cuda(index))
}

/// Checks that the NVIDIA driver library loads, so that a machine without a driver gets that
/// reason, not a failure on the CUDA backend's device thread.
#[cfg(feature = "cuda")]
fn driver_loads() -> std::result::Result<(), String> {
    const NAMES: &[&str] = if cfg!(windows) {
        &["nvcuda.dll"]
    } else {
        &["libcuda.so.1", "libcuda.so"]
    };
    for name in NAMES {
        // SAFETY: this runs the driver library's initialisers, as the CUDA backend does when it
        // loads the same library a moment later; nothing is called from it here.
        if unsafe { libloading::Library::new(name) }.is_ok() {
            return Ok(());
        }
    }
    Err(format!(
        "the NVIDIA driver library ({}) could not be loaded: is an NVIDIA driver installed, and \
         on the loader's path (LD_LIBRARY_PATH)?",
        NAMES[0]
    ))
}

#[cfg(not(feature = "cuda"))]
fn cuda(index: usize) -> Result<Device> {
    Err(NnError::Device(format!(
        "device cuda:{index}: this tnt was built without CUDA; rebuild it with \
         `cargo build --release --features cuda` (see docs/gpu.md)"
    )))
}

/// Runs 2 + 3 on `device` and checks the answer; a backend panic becomes its message. The panic
/// hook is swapped out meanwhile, so open a GPU before other threads start.
fn probe(device: &Device) -> std::result::Result<(), String> {
    let dev = device.clone();
    let run = move || -> std::result::Result<f32, String> {
        let x = Tensor::<1>::from_floats([2.0f32, 3.0], &dev);
        let v = x.sum().into_data();
        v.try_to_vec::<f32>()
            .map_err(|e| format!("{e:?}"))?
            .first()
            .copied()
            .ok_or_else(|| "empty result".to_string())
    };
    // A CUDA runtime without a driver or GPU panics; keep the default hook from printing it.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let got = std::panic::catch_unwind(std::panic::AssertUnwindSafe(run));
    std::panic::set_hook(hook);
    match got {
        Ok(Ok(v)) if (v - 5.0).abs() < 1e-6 => Ok(()),
        Ok(Ok(v)) => Err(format!("2 + 3 gave {v}")),
        Ok(Err(e)) => Err(e),
        Err(p) => Err(p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "the backend panicked".to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints_device_names() {
        assert_eq!("cpu".parse::<DeviceSpec>().unwrap(), DeviceSpec::Cpu);
        assert_eq!("CUDA".parse::<DeviceSpec>().unwrap(), DeviceSpec::Cuda(0));
        assert_eq!("cuda:3".parse::<DeviceSpec>().unwrap(), DeviceSpec::Cuda(3));
        assert_eq!(DeviceSpec::Cuda(3).to_string(), "cuda:3");
        let e = "tpu".parse::<DeviceSpec>().unwrap_err().to_string();
        assert!(e.contains("`tpu`") && e.contains("cuda:N"), "{e}");
        assert!("cuda:x".parse::<DeviceSpec>().is_err());
    }

    #[test]
    fn cpu_opens_and_cuda_needs_the_feature() {
        assert!(open(DeviceSpec::Cpu).is_ok());
        assert!(probe(&crate::cpu_device()).is_ok());
        if !CUDA_BUILT {
            let e = open(DeviceSpec::Cuda(0)).unwrap_err().to_string();
            assert!(e.contains("--features cuda"), "{e}");
        }
    }

    #[cfg(feature = "cuda")]
    #[test]
    fn cuda_opens_or_names_the_missing_driver() {
        // On a machine with an NVIDIA driver the probe must pass; without one the error must say so.
        match open(DeviceSpec::Cuda(0)) {
            Ok(_) => assert!(driver_loads().is_ok()),
            Err(e) => {
                let e = e.to_string();
                assert!(e.contains("cuda:0"), "{e}");
                if driver_loads().is_err() {
                    assert!(e.contains("libcuda.so.1") && e.contains("driver"), "{e}");
                }
            }
        }
    }
}
