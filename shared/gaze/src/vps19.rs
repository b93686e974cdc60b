//! The Viewpoint VPS 19 `.tsv` export, as the paper's released recordings hold it.
//!
//! Layout: header lines starting with `#` (`# Recording start: <ISO time>`, `# system: {json}`),
//! then one tab-separated column-name line, then rows. Columns are found by name, so their
//! order does not matter: `FrontTimeStamp`, `MediaTimeStamp`, `GazeTimeStamp` (seconds),
//! `MediaFrameIndex` (scene-video frame), `Gaze2dX`, `Gaze2dY` (scene-video pixels); the pupil
//! and 3-D gaze columns are not needed. Rows with an empty `GazeTimeStamp` carry no gaze (blinks,
//! lost tracking) and are skipped and counted. The video time of a sample is
//! `GazeTimeStamp - (FrontTimeStamp[0] - MediaTimeStamp[0])`, the first row's offset between
//! the tracker's clock and the scene video's.

use crate::{GazeError, GazeSample, GazeSource};
use std::io::{BufRead, BufReader};
use std::path::Path;

/// What the header lines say.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Header {
    /// `# Recording start: ...`, as written.
    pub recording_start: Option<String>,
    /// `# system: {...}`, parsed.
    pub system: Option<serde_json::Value>,
}

/// Rows the reader passed over, by reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Skipped {
    /// Rows with an empty `GazeTimeStamp` (no gaze).
    pub no_gaze: u64,
    /// Rows whose numbers could not be read.
    pub malformed: u64,
}

struct Columns {
    front: usize,
    media: usize,
    gaze_time: usize,
    frame: Option<usize>,
    x: usize,
    y: usize,
}

/// A VPS 19 export replayed as a [`GazeSource`].
pub struct Vps19Tsv {
    path: String,
    lines: std::io::Lines<BufReader<std::fs::File>>,
    line_no: usize,
    columns: Columns,
    /// Tracker time minus video time, from the first row that has both (seconds).
    offset_s: Option<f64>,
    /// The header lines.
    pub header: Header,
    /// What was skipped so far.
    pub skipped: Skipped,
    /// The first malformed row's problem, for the log.
    pub first_problem: Option<String>,
}

fn field<'a>(cells: &[&'a str], i: usize) -> &'a str {
    cells.get(i).map_or("", |c| c.trim())
}

impl Vps19Tsv {
    /// Opens the file and reads its header and column names.
    pub fn open(path: &Path) -> Result<Self, GazeError> {
        let name = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|error| GazeError::Io {
            path: name.clone(),
            error,
        })?;
        let mut lines = BufReader::new(file).lines();
        let mut header = Header::default();
        let mut line_no = 0;
        let names = loop {
            line_no += 1;
            let line = match lines.next() {
                Some(l) => l.map_err(|error| GazeError::Io {
                    path: name.clone(),
                    error,
                })?,
                None => {
                    return Err(GazeError::Format {
                        path: name,
                        line: line_no,
                        what: "no column-name line (expected FrontTimeStamp, GazeTimeStamp, ...)"
                            .into(),
                    })
                }
            };
            let Some(meta) = line.strip_prefix('#') else {
                if line.trim().is_empty() {
                    continue;
                }
                break line;
            };
            let meta = meta.trim();
            if let Some(v) = meta.strip_prefix("Recording start:") {
                header.recording_start = Some(v.trim().to_string());
            } else if let Some(v) = meta.strip_prefix("system:") {
                header.system = serde_json::from_str(v.trim()).ok();
            }
        };
        let names: Vec<&str> = names.split('\t').map(str::trim).collect();
        let find = |col: &str| names.iter().position(|n| *n == col);
        let need = |col: &str| {
            find(col).ok_or_else(|| GazeError::Format {
                path: name.clone(),
                line: line_no,
                what: format!("no `{col}` column (columns: {})", names.join(", ")),
            })
        };
        let columns = Columns {
            front: need("FrontTimeStamp")?,
            media: need("MediaTimeStamp")?,
            gaze_time: need("GazeTimeStamp")?,
            frame: find("MediaFrameIndex"),
            x: need("Gaze2dX")?,
            y: need("Gaze2dY")?,
        };
        Ok(Self {
            path: name,
            lines,
            line_no,
            columns,
            offset_s: None,
            header,
            skipped: Skipped::default(),
            first_problem: None,
        })
    }

    fn malformed(&mut self, what: String) {
        self.skipped.malformed += 1;
        if self.first_problem.is_none() {
            self.first_problem = Some(format!("{}:{}: {what}", self.path, self.line_no));
        }
    }

    /// Reads one row: `Ok(None)` at the end, `Ok(Some(None))` for a skipped row.
    fn row(&mut self) -> Result<Option<Option<GazeSample>>, GazeError> {
        let Some(line) = self.lines.next() else {
            return Ok(None);
        };
        self.line_no += 1;
        let line = line.map_err(|error| GazeError::Io {
            path: self.path.clone(),
            error,
        })?;
        if line.trim().is_empty() || line.starts_with('#') {
            return Ok(Some(None));
        }
        let cells: Vec<&str> = line.split('\t').collect();
        let c = &self.columns;
        let number = |i: usize| {
            field(&cells, i)
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
        };
        if self.offset_s.is_none() {
            if let (Some(front), Some(media)) = (number(c.front), number(c.media)) {
                self.offset_s = Some(front - media);
            }
        }
        if field(&cells, c.gaze_time).is_empty() {
            self.skipped.no_gaze += 1;
            return Ok(Some(None));
        }
        let (Some(t), Some(x), Some(y)) = (number(c.gaze_time), number(c.x), number(c.y)) else {
            let what = format!(
                "unreadable GazeTimeStamp/Gaze2dX/Gaze2dY `{}` `{}` `{}`",
                field(&cells, c.gaze_time),
                field(&cells, c.x),
                field(&cells, c.y)
            );
            self.malformed(what);
            return Ok(Some(None));
        };
        let Some(offset) = self.offset_s else {
            self.malformed("no FrontTimeStamp/MediaTimeStamp yet to align the clocks".into());
            return Ok(Some(None));
        };
        let frame = c.frame.and_then(|i| field(&cells, i).parse::<u64>().ok());
        Ok(Some(Some(GazeSample {
            video_time_ns: ((t - offset) * 1e9).round() as i64,
            scene_px: (x as f32, y as f32),
            scene_frame: frame,
        })))
    }
}

impl GazeSource for Vps19Tsv {
    fn next_sample(&mut self) -> Result<Option<GazeSample>, GazeError> {
        loop {
            match self.row()? {
                None => return Ok(None),
                Some(Some(s)) => return Ok(Some(s)),
                Some(None) => {}
            }
        }
    }

    fn describe(&self) -> String {
        format!("VPS 19 export {}", self.path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let path =
            std::env::temp_dir().join(format!("gazeflow-vps19-{}-{name}", std::process::id()));
        std::fs::write(&path, text).expect("write");
        path
    }

    const COLUMNS: &str = "FrontTimeStamp\tMediaTimeStamp\tGazeTimeStamp\tMediaFrameIndex\tGaze2dX\tGaze2dY\tPupilCenterLeftX\tPupilCenterLeftY\tPupilCenterLeftZ\tPupilDiaLeft";

    #[test]
    fn reads_the_documented_layout() {
        let text = format!(
            "# Recording start: 2022-04-12T14:03:11.250\n# system: {{\"glasses\": \"VPS 19\", \"Smart Unit\": \"SU-3\", \"operating system\": \"Linux\"}}\n{COLUMNS}\n\
             100.000\t0.500\t100.010\t15\t480.5\t270.25\t1\t2\t3\t4.1\n\
             100.017\t0.517\t\t15\t\t\t\t\t\t\n\
             100.033\t0.533\t100.027\t16\t490\t275\t1\t2\t3\t4.0\n\
             100.050\t0.550\tbroken\t16\t1\t2\t1\t2\t3\t4\n\
             \n\
             100.067\t0.567\t100.060\t17\t-20.5\t600\t1\t2\t3\t4\n"
        );
        let path = write("ok.tsv", &text);
        let mut tsv = Vps19Tsv::open(&path).expect("opens");
        assert_eq!(
            tsv.header.recording_start.as_deref(),
            Some("2022-04-12T14:03:11.250")
        );
        assert_eq!(
            tsv.header.system.as_ref().expect("system")["glasses"],
            "VPS 19"
        );
        let mut got = Vec::new();
        while let Some(s) = tsv.next_sample().expect("reads") {
            got.push(s);
        }
        // Offset 100.000 - 0.500 = 99.5 s: GazeTimeStamp 100.010 is 0.510 s into the video.
        assert_eq!(got.len(), 3);
        assert_eq!(got[0].video_time_ns, 510_000_000);
        assert_eq!(got[0].scene_px, (480.5, 270.25));
        assert_eq!(got[0].scene_frame, Some(15));
        assert_eq!(got[1].video_time_ns, 527_000_000);
        // Points outside the scene frame are kept: the projector drops them and counts.
        assert_eq!(got[2].scene_px, (-20.5, 600.0));
        assert_eq!(
            tsv.skipped,
            Skipped {
                no_gaze: 1,
                malformed: 1
            }
        );
        assert!(
            tsv.first_problem
                .as_deref()
                .is_some_and(|p| p.contains(":7:")),
            "{:?}",
            tsv.first_problem
        );
        let _ = std::fs::remove_file(path);
    }

    #[test]
    fn columns_are_found_by_name_and_missing_ones_are_named() {
        let text =
            "Gaze2dY\tGaze2dX\tGazeTimeStamp\tMediaTimeStamp\tFrontTimeStamp\n5\t6\t10.5\t0\t10\n";
        let path = write("order.tsv", text);
        let mut tsv = Vps19Tsv::open(&path).expect("opens");
        let s = tsv.next_sample().expect("reads").expect("a sample");
        assert_eq!(s.scene_px, (6.0, 5.0));
        assert_eq!(s.video_time_ns, 500_000_000);
        assert_eq!(s.scene_frame, None);
        let _ = std::fs::remove_file(path);

        let path = write(
            "missing.tsv",
            "# only a header\nFrontTimeStamp\tMediaTimeStamp\tGaze2dX\n",
        );
        let err = Vps19Tsv::open(&path).err().expect("fails");
        let text = err.to_string();
        assert!(
            text.contains("GazeTimeStamp") && text.contains(":2:"),
            "{text}"
        );
        let _ = std::fs::remove_file(path);

        let path = write("empty.tsv", "# nothing else\n");
        assert!(Vps19Tsv::open(&path).is_err());
        let _ = std::fs::remove_file(path);
    }
}
