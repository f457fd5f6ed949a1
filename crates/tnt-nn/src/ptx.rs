//! The CUDA path's code generation, checked without a GPU (feature `cuda`): a kernel with the
//! math TrackletNet's scoring runs on the GPU (a two-class softmax through `exp`, the edge cost
//! through `ln`, both from NVIDIA's libdevice) compiled to PTX by the compiler burn's CUDA
//! backend itself runs (cubecl's `CudaCompiler`: cubecl IR, LLVM's NVPTX target, libdevice
//! linked in). On a GPU machine the driver turns this PTX into machine code; offline, NVIDIA's
//! `ptxas` does the same (`scripts/cuda/libdevice-from-pypi.sh` fetches it with `WITH_PTXAS=1`).

use cubecl::cuda::{CudaCompilationOptions, CudaCompiler, CudaRepresentation};
use cubecl::ir::nvidia::SmArch;
use cubecl::ir::{features::Features, DeviceIdentity, HardwareProperties, MemoryDeviceProperties};
use cubecl::prelude::*;
use cubecl::Compiler;
use cubecl_llvm::nvptx::ptx_version::PtxVersion;
use std::ffi::CStr;
use std::sync::Arc;

/// The CUDA driver version whose newest PTX the check emits (12.8: a driver this new or newer loads it).
const DRIVER_VERSION: i32 = 12080;

/// The edge cost of one pair from TrackletNet's two logits [same, different]: p =
/// softmax(logits)[0], cost = ln((1 - p) / p).
#[cube(launch)]
fn edge_cost(logits: &[f32], cost: &mut [f32]) {
    if ABSOLUTE_POS < cost.len() {
        let same = logits[2 * ABSOLUTE_POS];
        let different = logits[2 * ABSOLUTE_POS + 1];
        let p = 1.0 / (1.0 + (different - same).exp());
        cost[ABSOLUTE_POS] = ((1.0 - p) / p).ln();
    }
}

/// The device a kernel is compiled for, described without one (a 32-lane NVIDIA part).
fn offline_device() -> Arc<DeviceProperties> {
    let hardware = HardwareProperties {
        load_width: 128,
        vector_register_count: None,
        plane_size_min: 32,
        plane_size_max: 32,
        max_bindings: 32,
        max_shared_memory_size: 48 * 1024,
        max_cube_count: (u32::MAX, u16::MAX as u32, u16::MAX as u32),
        max_units_per_cube: 1024,
        max_cube_dim: (1024, 1024, 64),
        num_streaming_multiprocessors: None,
        num_tensor_cores: None,
        min_tensor_cores_dim: None,
        num_cpu_cores: None,
        last_level_cache_size: None,
        max_vector_size: VectorSize::MAX,
        cube_mma_reserved_shared_memory: 0,
    };
    Arc::new(DeviceProperties::new(
        Features::default(),
        MemoryDeviceProperties::new(u64::MAX, 256),
        hardware,
        cubecl::profile::TimingMethod::Device,
        DeviceIdentity {
            name: "offline".to_string(),
            fingerprint: "offline".to_string(),
            physical: None,
        },
    ))
}

/// Compiles the edge-cost kernel to PTX for compute capability `sm` (e.g. 90 for an H100), as
/// burn's CUDA backend would on that GPU; the error says what failed (a missing libdevice
/// names `CUDA_PATH`).
pub fn edge_cost_ptx(sm: u32) -> Result<String, String> {
    let settings = KernelSettings::new(
        *CubeDim::new_1d(256),
        ExecutionMode::Checked,
        AddressType::U32,
    );
    let kernel = edge_cost::EdgeCost::new(
        settings,
        offline_device(),
        Arc::new(TargetProperties::default()),
        BufferCompilationArg { inplace: None },
        BufferCompilationArg { inplace: None },
    );
    let options = CudaCompilationOptions {
        arch: Some(SmArch::new(sm, sm >= 70)),
        ptx_version: PtxVersion::for_driver(DRIVER_VERSION),
        ..Default::default()
    };
    let mut compiler = CudaCompiler::default();
    match compiler.compile(kernel.define(), &options) {
        Ok(CudaRepresentation::Llvm(module)) => {
            // SAFETY: cubecl-llvm's NvptxModule holds NUL-terminated PTX.
            Ok(unsafe { CStr::from_ptr(module.ptx.as_ptr()) }
                .to_string_lossy()
                .into_owned())
        }
        Ok(CudaRepresentation::Cpp(_)) => {
            Err("the CUDA backend is set to C++ (NVRTC), not LLVM: no PTX offline".to_string())
        }
        Err(e) => Err(format!("compiling the edge-cost kernel for sm_{sm}: {e}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;
    use std::process::Command;

    /// `ptxas` under `$CUDA_PATH/bin`, or on the PATH.
    fn ptxas() -> Option<PathBuf> {
        let under = std::env::var_os("CUDA_PATH").map(|p| PathBuf::from(p).join("bin/ptxas"));
        if let Some(p) = under.filter(|p| p.is_file()) {
            return Some(p);
        }
        Command::new("ptxas")
            .arg("--version")
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|_| PathBuf::from("ptxas"))
    }

    /// For V100, A100, L4 / RTX 4090 and H100: the PTX targets the part, calls libdevice's math
    /// with nothing left to link (no `.extern`), and, where `ptxas` is found, assembles.
    #[test]
    fn the_edge_cost_kernel_compiles_to_ptx_that_assembles() {
        let ptxas = ptxas();
        if ptxas.is_none() {
            eprintln!("no ptxas (WITH_PTXAS=1 scripts/cuda/libdevice-from-pypi.sh DIR): PTX text checks only");
        }
        let dir = tempfile::tempdir().unwrap();
        for sm in [70, 80, 89, 90] {
            let ptx = edge_cost_ptx(sm).unwrap_or_else(|e| panic!("{e}"));
            // Hopper and later are targeted as their architecture-specific variant (`sm_90a`).
            let target = ptx
                .lines()
                .find_map(|l| l.trim().strip_prefix(".target "))
                .map(|t| t.split([',', ' ']).next().unwrap_or("").to_string())
                .unwrap_or_default();
            assert!(
                target.starts_with(&format!("sm_{sm}")),
                "sm_{sm}: .target {target}\n{ptx}"
            );
            assert!(ptx.contains(".entry"), "no kernel entry:\n{ptx}");
            assert!(!ptx.contains(".extern"), "unlinked symbols:\n{ptx}");
            // libdevice's expf and logf reduce to the hardware's base-2 approximations.
            assert!(ptx.contains("ex2.approx"), "exp is not libdevice's:\n{ptx}");
            if let Some(ptxas) = &ptxas {
                let src = dir.path().join(format!("edge_cost_sm{sm}.ptx"));
                let bin = dir.path().join(format!("edge_cost_sm{sm}.cubin"));
                std::fs::write(&src, &ptx).unwrap();
                let out = Command::new(ptxas)
                    .arg(format!("-arch={target}"))
                    .arg(&src)
                    .arg("-o")
                    .arg(&bin)
                    .output()
                    .unwrap();
                assert!(
                    out.status.success(),
                    "ptxas sm_{sm}: {}\n{ptx}",
                    String::from_utf8_lossy(&out.stderr)
                );
                assert!(std::fs::metadata(&bin).unwrap().len() > 0);
            }
        }
    }
}
