//! Which burn device runs the model, chosen by name at run time: `flex` (the CPU, always built)
//! or `wgpu` (the GPU: Vulkan, Metal or DX12; needs this crate's `wgpu` feature). One place so
//! the node, training and the benchmarks accept the same names and give the same advice.

use burn::tensor::Device;

/// The names `device` accepts.
pub const NAMES: &str = "flex (CPU) or wgpu (GPU)";

/// The device called `name`.
pub fn device(name: &str) -> Result<Device, String> {
    match name {
        "flex" | "cpu" => Ok(Device::flex()),
        #[cfg(feature = "wgpu")]
        "wgpu" | "gpu" => Ok(Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)),
        #[cfg(not(feature = "wgpu"))]
        "wgpu" | "gpu" => Err(
            "backend wgpu is not built in: build with `--features wgpu` (cargo build --release -p attention-inference --features wgpu, then run the graph with --no-build)".into(),
        ),
        other => Err(format!("unknown backend `{other}`: {NAMES}")),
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
        let e = super::device("tpu").err().unwrap_or_default();
        assert!(e.contains("tpu") && e.contains("flex"), "{e}");
        assert_eq!(super::device("wgpu").is_ok(), super::has_wgpu());
    }
}
