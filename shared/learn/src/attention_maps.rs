//! The detector's 4th channel: where it comes from ([`AttentionChannel`]), the attention model
//! that predicts it ([`MapPredictor`]), and the predicted maps of a recording cached beside it
//! ([`MapCache`]), so a drive is run through the attention model once per model file, not once
//! per training run, seed and ablation.
//!
//! The cache is itself a recording (`drive.attention-HASH.mcap`, one `attention/map` mono8 map
//! per frame with the frame's lineage), readable by `gazeflow inspect` and by any MCAP tool.
//! HASH is the xxh3 of the model's record and configuration, so a retrained model never reads
//! an older model's maps. It is written to a temporary file and renamed, so an interrupted run
//! never leaves half a cache behind.

use crate::LearnError;
use gazeflow_attention::predict::Predictor;
use gazeflow_attention::{checkpoint, ModelConfig};
use gazeflow_msg::ImageView;
use gazeflow_msg::{FrameInfo, Header, MessageKind, PixelEncoding, FRAME_INFO_LEN};
use gazeflow_record::{RecordOptions, Recorder, Recording};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The topic of a cache file.
pub const CACHE_TOPIC: &str = "attention/map";

/// What a 4-channel detector sees as its attention channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttentionChannel {
    /// The attention model run over the frame (the paper's choice; what the car has).
    Predicted,
    /// The heatmap aggregator's map from the recorded gaze (a human on the car).
    Recorded,
    /// No attention: the 3-channel baseline.
    None,
}

impl AttentionChannel {
    /// The name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Predicted => "predicted",
            Self::Recorded => "recorded",
            Self::None => "none",
        }
    }

    /// Input channels of a detector fed this way.
    pub fn channels(self) -> usize {
        if self == Self::None {
            3
        } else {
            4
        }
    }
}

impl std::str::FromStr for AttentionChannel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "predicted" => Ok(Self::Predicted),
            "recorded" => Ok(Self::Recorded),
            "none" => Ok(Self::None),
            _ => Err(format!("attention `{s}`: one of predicted, recorded, none")),
        }
    }
}

/// An attention model loaded to predict maps, with the hash of its files.
pub struct MapPredictor {
    predictor: Predictor,
    hash: String,
    path: PathBuf,
}

impl MapPredictor {
    /// Loads the checkpoint `path` (`.bpk` with its `.json`) onto `device`.
    pub fn load(path: &Path, device: &gazeflow_nn::Device) -> Result<Self, LearnError> {
        let hash = model_hash(path)?;
        let (model, cfg): (_, ModelConfig) = checkpoint::load(path, None, device)?;
        Ok(Self {
            predictor: Predictor::new(model, cfg, device.clone()),
            hash,
            path: path.to_owned(),
        })
    }

    /// The xxh3 of the record and configuration, hex: the cache key.
    pub fn hash(&self) -> &str {
        &self.hash
    }

    /// The checkpoint this was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The mono8 map (`width * height` bytes) of a packed RGB8 frame.
    pub fn predict(&self, rgb: &[u8], width: usize, height: usize) -> Result<Vec<u8>, LearnError> {
        let mut map = vec![0u8; width * height];
        let frame = ImageView::packed(rgb, (width, height), 3)?;
        self.predictor.predict(frame, &mut map)?;
        Ok(map)
    }
}

/// The xxh3 (hex) of an attention checkpoint's record and configuration: names its map caches
/// and tells which model a result was made with, without loading the model.
pub fn model_hash(path: &Path) -> Result<String, LearnError> {
    let record = read(path)?;
    // A safetensors import has no configuration file beside it.
    let config = std::fs::read(gazeflow_nn::checkpoint::config_path(path)).unwrap_or_default();
    let mut h = xxhash_rust::xxh3::Xxh3::new();
    h.update(&record);
    h.update(&config);
    Ok(format!("{:016x}", h.digest()))
}

fn read(path: &Path) -> Result<Vec<u8>, LearnError> {
    std::fs::read(path).map_err(|source| LearnError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Predicted maps of one recording by frame sequence, read from and written back to its cache.
pub struct MapCache {
    path: PathBuf,
    maps: BTreeMap<u64, (u64, Vec<u8>, [usize; 2])>,
    added: usize,
}

impl MapCache {
    /// The cache file of `recording` for the model with `hash`.
    pub fn path_for(recording: &Path, hash: &str) -> PathBuf {
        let stem = recording
            .file_stem()
            .map_or_else(|| "recording".into(), |s| s.to_string_lossy().into_owned());
        recording.with_file_name(format!("{stem}.attention-{hash}.mcap"))
    }

    /// The cache of `recording` for `hash`: its maps if the file exists and reads, else empty
    /// (an unreadable cache is rebuilt; every map in it is checked against its geometry).
    pub fn open(recording: &Path, hash: &str) -> Self {
        let path = Self::path_for(recording, hash);
        let maps = read_cache(&path).unwrap_or_default();
        Self {
            path,
            maps,
            added: 0,
        }
    }

    /// Maps held.
    pub fn len(&self) -> usize {
        self.maps.len()
    }

    /// Whether no map is held.
    pub fn is_empty(&self) -> bool {
        self.maps.is_empty()
    }

    /// Maps predicted since opening (not yet in the file until [`MapCache::save`]).
    pub fn added(&self) -> usize {
        self.added
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The map of frame `sequence`, predicted by `predictor` when the cache lacks it (or holds
    /// it at another size).
    pub fn get_or_predict(
        &mut self,
        predictor: &MapPredictor,
        sequence: u64,
        capture_ns: u64,
        rgb: &[u8],
        size: [usize; 2],
    ) -> Result<&[u8], LearnError> {
        let fresh = !matches!(self.maps.get(&sequence), Some((_, _, s)) if *s == size);
        if fresh {
            let map = predictor.predict(rgb, size[0], size[1])?;
            self.maps.insert(sequence, (capture_ns, map, size));
            self.added += 1;
        }
        Ok(self.maps.get(&sequence).map_or(&[][..], |(_, m, _)| &m[..]))
    }

    /// Writes the cache when maps were added (to a temporary file, then renamed).
    pub fn save(&mut self) -> Result<(), LearnError> {
        if self.added == 0 {
            return Ok(());
        }
        let tmp = self.path.with_extension("mcap.partial");
        write_cache(&tmp, &self.maps)?;
        std::fs::rename(&tmp, &self.path).map_err(|source| LearnError::Io {
            path: self.path.display().to_string(),
            source,
        })?;
        self.added = 0;
        Ok(())
    }
}

type Maps = BTreeMap<u64, (u64, Vec<u8>, [usize; 2])>;

fn read_cache(path: &Path) -> Option<Maps> {
    if !path.exists() {
        return None;
    }
    let rec = Recording::open(path).ok()?;
    let mut maps = BTreeMap::new();
    for r in rec.samples(|t| t == CACHE_TOPIC).ok()? {
        let r = r.ok()?;
        let info = FrameInfo::parse(&r.sample.payload).ok()?;
        if info.encoding != PixelEncoding::Mono8 {
            return None;
        }
        let (w, h) = (info.width as usize, info.height as usize);
        let px = r.sample.payload.get(FRAME_INFO_LEN..)?;
        let mut map = Vec::with_capacity(w * h);
        for y in 0..h {
            let start = y * info.stride as usize;
            map.extend_from_slice(px.get(start..start + w)?);
        }
        let h0 = &r.sample.header;
        maps.insert(h0.source_sequence, (h0.capture_ns, map, [w, h]));
    }
    Some(maps)
}

fn write_cache(path: &Path, maps: &Maps) -> Result<(), LearnError> {
    let mut rec = Recorder::create(path, &RecordOptions::default())?;
    let topic = rec.add_topic(CACHE_TOPIC, MessageKind::AttentionMap)?;
    let mut payload = Vec::new();
    for (i, (&seq, (capture_ns, map, [w, h]))) in maps.iter().enumerate() {
        let info = FrameInfo::packed(*w as u32, *h as u32, PixelEncoding::Mono8);
        payload.clear();
        payload.resize(FRAME_INFO_LEN, 0);
        info.write_to(&mut payload);
        payload.extend_from_slice(map);
        let mut header = Header::new(MessageKind::AttentionMap, "attention-cache");
        header.sequence = i as u64;
        header.source_sequence = seq;
        header.capture_ns = *capture_ns;
        header.publish_ns = *capture_ns;
        header.payload_len = payload.len() as u32;
        rec.write(topic, *capture_ns, &header, &payload)?;
    }
    rec.finish()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cache_reads_back_what_was_written_and_a_broken_one_is_ignored() {
        let dir = std::env::temp_dir().join(format!("gazeflow-learn-cache-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let rec = dir.join("drive.mcap");
        let path = MapCache::path_for(&rec, "00ff");
        assert_eq!(path, dir.join("drive.attention-00ff.mcap"));
        let mut maps = Maps::new();
        maps.insert(7, (70, vec![1, 2, 3, 4, 5, 6], [3, 2]));
        maps.insert(9, (90, vec![9; 6], [3, 2]));
        write_cache(&path, &maps).expect("write");
        let cache = MapCache::open(&rec, "00ff");
        assert_eq!(cache.len(), 2);
        assert_eq!(cache.maps, maps);
        // Another model's hash reads nothing; a file cut short is not trusted.
        assert!(MapCache::open(&rec, "1234").is_empty());
        let bytes = std::fs::read(&path).expect("read");
        std::fs::write(&path, &bytes[..40]).expect("truncate");
        assert!(MapCache::open(&rec, "00ff").is_empty());
        std::fs::write(&path, b"not a recording at all").expect("garbage");
        assert!(MapCache::open(&rec, "00ff").is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
