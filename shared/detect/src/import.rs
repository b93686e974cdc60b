//! Weights from and to PyTorch: safetensors files with the parameter names of the reference
//! implementation (WongKinYiu/yolov7, `cfg/training/yolov7-tiny.yaml`, the `state_dict` of its
//! `Model`), so a detector trained with the paper's Python code runs here and ours can go back.
//!
//! Mapping (reference layer `model.N.` -> here), each `Conv` being `.conv.weight` and
//! `.bn.{weight,bias,running_mean,running_var}` on both sides (burn calls the batch norm's
//! weight and bias `gamma` and `beta`; `num_batches_tracked`, `anchors` and `anchor_grid` are
//! not used: the anchors are the configuration's):
//!
//! | reference layers | here |
//! |---|---|
//! | 0, 1 | `backbone.stem1`, `backbone.stem2` |
//! | 2, 3, 4, 5, 7 (and 9-14, 16-21, 23-28 alike) | `backbone.stage1.{a,b,b1,b2,out}` (`stage2`..`stage4`) |
//! | 29, 30, 35, 37 | `neck.spp.{shortcut,reduce,pooled,out}` |
//! | 38, 40, 42-47 | `neck.up4`, `neck.lateral4`, `neck.top4` |
//! | 48, 50, 52-57 | `neck.up3`, `neck.lateral3`, `neck.top3` |
//! | 58, 60-65, 66, 68-73 | `neck.down4`, `neck.bottom4`, `neck.down5`, `neck.bottom5` |
//! | 74, 75, 76 | `neck.outputs.{0,1,2}` |
//! | 77 `m.K`, `ia.K.implicit`, `im.K.implicit` | `heads.K.{conv, implicit_add, implicit_mul}` |

use crate::Detector;
pub use gazeflow_nn::pytorch::{ImportError, ImportReport};
use std::path::Path;

/// Our module paths and the reference layer each `Conv` is.
fn conv_layers() -> Vec<(String, usize)> {
    let elan = |ours: &str, first: usize| {
        ["a", "b", "b1", "b2", "out"]
            .iter()
            .zip([first, first + 1, first + 2, first + 3, first + 5])
            .map(move |(p, n)| (format!("{ours}.{p}"), n))
            .collect::<Vec<_>>()
    };
    let mut m = vec![
        ("backbone.stem1".to_string(), 0),
        ("backbone.stem2".to_string(), 1),
    ];
    for (stage, first) in [(1, 2), (2, 9), (3, 16), (4, 23)] {
        m.extend(elan(&format!("backbone.stage{stage}"), first));
    }
    for (p, n) in [
        ("shortcut", 29),
        ("reduce", 30),
        ("pooled", 35),
        ("out", 37),
    ] {
        m.push((format!("neck.spp.{p}"), n));
    }
    for (p, n) in [("up4", 38), ("lateral4", 40), ("up3", 48), ("lateral3", 50)] {
        m.push((format!("neck.{p}"), n));
    }
    for (p, n) in [("down4", 58), ("down5", 66)] {
        m.push((format!("neck.{p}"), n));
    }
    for (p, first) in [("top4", 42), ("top3", 52), ("bottom4", 60), ("bottom5", 68)] {
        m.extend(elan(&format!("neck.{p}"), first));
    }
    for k in 0..3 {
        m.push((format!("neck.outputs.{k}"), 74 + k));
    }
    m
}

/// (file pattern, our replacement) pairs, for reading.
fn reference_to_ours() -> Vec<(String, String)> {
    let mut m: Vec<(String, String)> = conv_layers()
        .into_iter()
        .map(|(ours, n)| (format!(r"^model\.{n}\."), format!("{ours}.")))
        .collect();
    m.push((r"^model\.77\.m\.(\d)\.".into(), "heads.$1.conv.".into()));
    m.push((
        r"^model\.77\.ia\.(\d)\.implicit$".into(),
        "heads.$1.implicit_add".into(),
    ));
    m.push((
        r"^model\.77\.im\.(\d)\.implicit$".into(),
        "heads.$1.implicit_mul".into(),
    ));
    m
}

/// The reverse, for writing.
fn ours_to_reference() -> Vec<(String, String)> {
    let mut m: Vec<(String, String)> = conv_layers()
        .into_iter()
        .map(|(ours, n)| {
            (
                format!(r"^{}\.", ours.replace('.', r"\.")),
                format!("model.{n}."),
            )
        })
        .collect();
    m.push((r"^heads\.(\d)\.conv\.".into(), "model.77.m.$1.".into()));
    m.push((
        r"^heads\.(\d)\.implicit_add$".into(),
        "model.77.ia.$1.implicit".into(),
    ));
    m.push((
        r"^heads\.(\d)\.implicit_mul$".into(),
        "model.77.im.$1.implicit".into(),
    ));
    m
}

/// Loads a reference `state_dict` saved as safetensors into `model` (built from the
/// configuration the weights were trained as).
pub fn load_reference(model: &mut Detector, path: &Path) -> Result<ImportReport, ImportError> {
    gazeflow_nn::pytorch::load(model, path, &reference_to_ours())
}

/// Writes `model` with the reference's names as a safetensors `state_dict` (for PyTorch).
pub fn save_reference(model: &Detector, path: &Path) -> Result<(), ImportError> {
    gazeflow_nn::pytorch::save(model, path, &ours_to_reference())
}
