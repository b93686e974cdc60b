//! The paper's per-run `run.yaml`: which files belong together, which car frames are valid
//! (`sections`) and which car frame and scene-video frame show the same instant (`sync`).

use crate::sync::SyncPair;
use crate::GazeError;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Deserialize)]
struct RawSection {
    start: usize,
    stop: usize,
}

#[derive(Deserialize)]
struct RawSync {
    video: usize,
    vps_video: usize,
}

#[derive(Deserialize)]
struct RawVps {
    data: String,
    #[serde(default)]
    video: Option<String>,
    #[serde(default)]
    calibration: Option<String>,
}

#[derive(Deserialize)]
struct RawRun {
    #[serde(default)]
    bag: Option<String>,
    #[serde(default)]
    sections: Vec<RawSection>,
    sync: Vec<RawSync>,
    #[serde(default)]
    video: Option<String>,
    vps: RawVps,
}

/// One recorded run; paths are resolved against the file's folder.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFile {
    /// The ROS bag with the car's messages.
    pub bag: Option<PathBuf>,
    /// Valid car-video frame ranges, `start..stop`.
    pub sections: Vec<std::ops::Range<usize>>,
    /// Same-instant frame pairs (the first is the one used).
    pub sync: Vec<SyncPair>,
    /// The car camera video.
    pub car_video: Option<PathBuf>,
    /// The eye tracker's `.tsv` export.
    pub gaze_tsv: PathBuf,
    /// The glasses' scene video.
    pub scene_video: Option<PathBuf>,
    /// The wearer's calibration file (format unpublished; kept as a path).
    pub calibration: Option<PathBuf>,
}

impl RunFile {
    /// Reads a `run.yaml`; errors name the file and the line.
    pub fn open(path: &Path) -> Result<Self, GazeError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| GazeError::Io {
            path: name.clone(),
            error,
        })?;
        let raw: RawRun = marked_yaml::from_yaml(0, &text).map_err(|e| {
            let line = match &e {
                marked_yaml::FromYamlError::FromNode(n) => n.start_mark().map(|m| m.line()),
                marked_yaml::FromYamlError::ParseYaml(_) => None,
            };
            GazeError::Format {
                path: name.clone(),
                line: line.unwrap_or(1),
                what: e.to_string(),
            }
        })?;
        if raw.sync.is_empty() {
            return Err(GazeError::Format {
                path: name,
                line: 1,
                what: "`sync` needs at least one {video, vps_video} pair".into(),
            });
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        let at = |p: &str| dir.join(p);
        Ok(Self {
            bag: raw.bag.as_deref().map(at),
            sections: raw.sections.iter().map(|s| s.start..s.stop).collect(),
            sync: raw
                .sync
                .iter()
                .map(|s| SyncPair {
                    car_frame: s.video,
                    scene_frame: s.vps_video,
                })
                .collect(),
            car_video: raw.video.as_deref().map(at),
            gaze_tsv: at(&raw.vps.data),
            scene_video: raw.vps.video.as_deref().map(at),
            calibration: raw.vps.calibration.as_deref().map(at),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_papers_layout_and_names_the_line_of_a_mistake() {
        let dir = std::env::temp_dir().join(format!("gazeflow-run-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let good = dir.join("run.yaml");
        std::fs::write(
            &good,
            "bag: 20220412_0007.bag\nsections:\n- start: 2260\n  stop: 11400\nsync:\n- video: 1071\n  vps_video: 210\nvideo: rawdata_20220412_0007.mp4\nvps:\n  calibration: 20220412_0007.cal\n  data: 20220412_0007.tsv\n  video: 20220412_0007.mp4\n",
        )
        .expect("write");
        let run = RunFile::open(&good).expect("reads");
        assert_eq!(run.sections, vec![2260..11400]);
        assert_eq!(
            run.sync,
            vec![SyncPair {
                car_frame: 1071,
                scene_frame: 210
            }]
        );
        assert_eq!(run.gaze_tsv, dir.join("20220412_0007.tsv"));
        assert_eq!(run.car_video, Some(dir.join("rawdata_20220412_0007.mp4")));
        let bad = dir.join("bad.yaml");
        std::fs::write(
            &bad,
            "sync:\n- video: 10\n  vps_video: nope\nvps:\n  data: a.tsv\n",
        )
        .expect("write");
        let e = RunFile::open(&bad).expect_err("bad number").to_string();
        assert!(e.contains("bad.yaml:3"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
