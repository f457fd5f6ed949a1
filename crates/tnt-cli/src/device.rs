//! The global `--device` option: where TrackletNet and the re-ID network run.

use std::sync::OnceLock;

use tnt_nn::burn::tensor::Device;
use tnt_nn::DeviceSpec;

static SPEC: OnceLock<DeviceSpec> = OnceLock::new();
static OPENED: OnceLock<Result<Device, String>> = OnceLock::new();

/// Records the device named on the command line (called once, by `main`).
pub fn set(spec: DeviceSpec) {
    let _ = SPEC.set(spec);
}

/// The device named on the command line (`cpu` when none was).
pub fn spec() -> DeviceSpec {
    SPEC.get().copied().unwrap_or_default()
}

/// The opened device, probed once on first use; an unusable one is an error naming it.
pub fn get() -> anyhow::Result<Device> {
    OPENED
        .get_or_init(|| tnt_nn::open_device(spec()).map_err(|e| e.to_string()))
        .clone()
        .map_err(anyhow::Error::msg)
}

/// Parses `--device` for clap.
pub fn parse(s: &str) -> Result<DeviceSpec, String> {
    s.parse().map_err(|e: tnt_nn::NnError| e.to_string())
}
