//! Weights from and to PyTorch: safetensors files in segmentation_models_pytorch's naming
//! (`UnetPlusPlus(encoder_name="resnet34", decoder_attention_type="scse")`'s `state_dict`), so
//! a model trained with the paper's Python code runs here and ours can go back. Native
//! checkpoints are burn's own files (`Module::save_file` / `load_file`).
//!
//! Mapping (smp -> here): `decoder.blocks.x_d_l.` -> `decoder.blocks.<index in NODES>.`,
//! `convK.0` / `convK.1` -> `convK.conv` / `convK.bn`, `downsample.0` / `.1` -> `downsample.conv`
//! / `.bn`, `attentionK.attention.cSE.1` / `.cSE.3` / `.sSE.0` -> `attentionK.cse_reduce` /
//! `.cse_expand` / `.sse`, `segmentation_head.0` -> `segmentation_head`; batch-norm `weight` /
//! `bias` are burn's `gamma` / `beta` (burn's PyTorch adapter); `num_batches_tracked` is unused.

use crate::model::AttentionModel;
use crate::unetpp::NODES;
pub use gazeflow_nn::pytorch::{ImportError, ImportReport};
use std::path::Path;

/// (smp pattern, our replacement) pairs, applied in order when reading.
fn smp_to_ours() -> Vec<(String, String)> {
    let mut m: Vec<(String, String)> = NODES
        .iter()
        .enumerate()
        .map(|(i, n)| {
            (
                format!(r"^decoder\.blocks\.{n}\."),
                format!("decoder.blocks.{i}."),
            )
        })
        .collect();
    for (a, b) in [
        (r"\.downsample\.0\.", ".downsample.conv."),
        (r"\.downsample\.1\.", ".downsample.bn."),
        (r"\.(conv[12])\.0\.", ".$1.conv."),
        (r"\.(conv[12])\.1\.", ".$1.bn."),
        (r"\.attention\.cSE\.1\.", ".cse_reduce."),
        (r"\.attention\.cSE\.3\.", ".cse_expand."),
        (r"\.attention\.sSE\.0\.", ".sse."),
        (r"^segmentation_head\.0\.", "segmentation_head."),
    ] {
        m.push((a.into(), b.into()));
    }
    m
}

/// The reverse, applied when writing.
fn ours_to_smp() -> Vec<(String, String)> {
    let mut m: Vec<(String, String)> = NODES
        .iter()
        .enumerate()
        .map(|(i, n)| {
            (
                format!(r"^decoder\.blocks\.{i}\."),
                format!("decoder.blocks.{n}."),
            )
        })
        .collect();
    for (a, b) in [
        (r"\.downsample\.conv\.", ".downsample.0."),
        (r"\.downsample\.bn\.", ".downsample.1."),
        (r"\.(conv[12])\.conv\.", ".$1.0."),
        (r"\.(conv[12])\.bn\.", ".$1.1."),
        (r"\.cse_reduce\.", ".attention.cSE.1."),
        (r"\.cse_expand\.", ".attention.cSE.3."),
        (r"\.sse\.", ".attention.sSE.0."),
        (r"^segmentation_head\.", "segmentation_head.0."),
    ] {
        m.push((a.into(), b.into()));
    }
    m
}

/// Loads an smp `state_dict` saved as safetensors into `model` (which must have the same
/// configuration).
pub fn load_smp(model: &mut AttentionModel, path: &Path) -> Result<ImportReport, ImportError> {
    gazeflow_nn::pytorch::load(model, path, &smp_to_ours())
}

/// Writes `model` as an smp-named safetensors `state_dict` (for PyTorch).
pub fn save_smp(model: &AttentionModel, path: &Path) -> Result<(), ImportError> {
    gazeflow_nn::pytorch::save(model, path, &ours_to_smp())
}
