//! The writer side: one thread that owns the open recording, splits it by size or time, ends a
//! chunk at least every `flush` so a crash loses little, and writes the drop counts in.

use anyhow::{Context, Result};
use gazeflow_msg::{Header, MessageKind};
use gazeflow_record::{ImageCodec, RecordOptions, Recorder, TopicId};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A recorded topic.
pub struct Topic {
    /// `node/output`.
    pub name: String,
    /// What it carries.
    pub kind: MessageKind,
}

/// Counts per topic, written into every file as the `gazeflow.logger` metadata record.
#[derive(Debug, Clone, Default)]
pub struct Counts {
    /// Messages the logger took from the input.
    pub received: u64,
    /// Dropped because the disk queue was full.
    pub queue_dropped: u64,
    /// Lost before reaching the logger (sequence gaps on the input).
    pub transport_lost: u64,
    /// Written to a file.
    pub written: u64,
}

/// When to start a new file.
#[derive(Debug, Clone, Copy)]
pub struct Split {
    /// After this many message bytes (0 = never).
    pub bytes: u64,
    /// After this long (None = never).
    pub every: Option<Duration>,
}

struct Open {
    recorder: Recorder,
    ids: Vec<TopicId>,
    started: Instant,
    last_flush: Instant,
}

/// The recording, possibly split into several files.
pub struct Files {
    base: PathBuf,
    options: RecordOptions,
    codec: ImageCodec,
    split: Split,
    flush: Option<Duration>,
    topics: Vec<Topic>,
    open: Option<Open>,
    /// Every file started so far.
    pub paths: Vec<PathBuf>,
}

/// `base` for the first file, `base_001.mcap`, `base_002.mcap`, ... after splits.
fn part_path(base: &Path, index: usize) -> PathBuf {
    if index == 0 {
        return base.to_owned();
    }
    let stem = base
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("recording");
    base.with_file_name(format!("{stem}_{index:03}.mcap"))
}

impl Files {
    /// Creates the first file (and its parent directories).
    pub fn create(
        base: PathBuf,
        options: RecordOptions,
        codec: ImageCodec,
        split: Split,
        flush: Option<Duration>,
        topics: Vec<Topic>,
    ) -> Result<Self> {
        if let Some(dir) = base.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create directory {}", dir.display()))?;
        }
        let mut files = Self {
            base,
            options,
            codec,
            split,
            flush,
            topics,
            open: None,
            paths: Vec::new(),
        };
        files.start_next()?;
        Ok(files)
    }

    fn start_next(&mut self) -> Result<()> {
        let path = part_path(&self.base, self.paths.len());
        let mut recorder = Recorder::create(&path, &self.options)?;
        let mut ids = Vec::with_capacity(self.topics.len());
        for t in &self.topics {
            ids.push(recorder.add_topic_as(&t.name, t.kind, self.codec)?);
        }
        let now = Instant::now();
        self.open = Some(Open {
            recorder,
            ids,
            started: now,
            last_flush: now,
        });
        self.paths.push(path);
        Ok(())
    }

    /// Writes one message; splits and flushes as configured.
    pub fn write(
        &mut self,
        topic: usize,
        log_time_ns: u64,
        header: &Header,
        payload: &[u8],
        counts: &[Counts],
    ) -> Result<()> {
        if let Some(open) = &self.open {
            let too_big = self.split.bytes > 0 && open.recorder.bytes_in() >= self.split.bytes;
            let too_old = self
                .split
                .every
                .is_some_and(|d| open.started.elapsed() >= d);
            if too_big || too_old {
                self.finish_current(counts)?;
                self.start_next()?;
            }
        }
        let open = self.open.as_mut().context("recording already finished")?;
        open.recorder
            .write(open.ids[topic], log_time_ns, header, payload)?;
        if let Some(every) = self.flush {
            if open.last_flush.elapsed() >= every {
                open.recorder.flush()?;
                open.last_flush = Instant::now();
            }
        }
        Ok(())
    }

    /// Ends a chunk if one is pending and `flush` has passed (called when idle).
    pub fn tick(&mut self) -> Result<()> {
        if let (Some(open), Some(every)) = (self.open.as_mut(), self.flush) {
            if open.last_flush.elapsed() >= every {
                open.recorder.flush()?;
                open.last_flush = Instant::now();
            }
        }
        Ok(())
    }

    fn finish_current(&mut self, counts: &[Counts]) -> Result<()> {
        let Some(mut open) = self.open.take() else {
            return Ok(());
        };
        let mut meta = BTreeMap::new();
        let mut total = Counts::default();
        for (t, c) in self.topics.iter().zip(counts) {
            meta.insert(format!("{}.received", t.name), c.received.to_string());
            meta.insert(format!("{}.written", t.name), c.written.to_string());
            meta.insert(
                format!("{}.queue_dropped", t.name),
                c.queue_dropped.to_string(),
            );
            meta.insert(
                format!("{}.transport_lost", t.name),
                c.transport_lost.to_string(),
            );
            total.received += c.received;
            total.queue_dropped += c.queue_dropped;
            total.transport_lost += c.transport_lost;
        }
        meta.insert("total.received".into(), total.received.to_string());
        meta.insert(
            "total.queue_dropped".into(),
            total.queue_dropped.to_string(),
        );
        meta.insert(
            "total.transport_lost".into(),
            total.transport_lost.to_string(),
        );
        open.recorder.metadata("gazeflow.logger", meta)?;
        open.recorder.finish()?;
        Ok(())
    }

    /// Writes the counts and the summary of the last file.
    pub fn finish(mut self, counts: &[Counts]) -> Result<Vec<PathBuf>> {
        self.finish_current(counts)?;
        Ok(self.paths)
    }
}
