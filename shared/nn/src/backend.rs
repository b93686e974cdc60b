//! Which burn device runs a model, chosen by name at run time: `flex` (the CPU, always built)
//! or `wgpu` (the GPU: Vulkan, Metal or DX12; needs this crate's `wgpu` feature). One place so
//! every node, trainer and benchmark accepts the same names and gives the same advice.

use burn::tensor::Device;

/// The names [`device`] accepts.
pub const NAMES: &str = "flex (CPU) or wgpu (GPU)";

/// Why no device could be had for a name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BackendError {
    /// The wgpu backend was asked for but not compiled in.
    #[error("backend wgpu is not built in: build with `--features gazeflow-nn/wgpu` (cargo build --release --workspace --bins --features gazeflow-nn/wgpu, then run the graph with --no-build)")]
    NoWgpu,
    /// Not a backend name.
    #[error("unknown backend `{0}`: {NAMES}")]
    Unknown(String),
}

/// The device called `name`.
pub fn device(name: &str) -> Result<Device, BackendError> {
    match name {
        "flex" | "cpu" => Ok(Device::flex()),
        #[cfg(feature = "wgpu")]
        "wgpu" | "gpu" => Ok(Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)),
        #[cfg(not(feature = "wgpu"))]
        "wgpu" | "gpu" => Err(BackendError::NoWgpu),
        other => Err(BackendError::Unknown(other.to_string())),
    }
}

/// Whether the `wgpu` backend is built in.
pub fn has_wgpu() -> bool {
    cfg!(feature = "wgpu")
}

#[cfg(test)]
mod tests {
    #[test]
    fn names_are_checked() {
        assert!(super::device("flex").is_ok());
        let e = super::device("tpu").err().map(|e| e.to_string());
        let e = e.unwrap_or_default();
        assert!(e.contains("tpu") && e.contains("flex"), "{e}");
        assert_eq!(super::device("wgpu").is_ok(), super::has_wgpu());
    }
}
