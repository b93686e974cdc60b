//! Pictures for the importer, decoded on their own threads while the main thread projects and
//! writes: the car frames (from the car video or from an image topic of the bag) and the
//! glasses' scene video. Each sends what its filter keeps and stops past the last it wants.

use anyhow::{Context, Result};
use crossbeam_channel::{bounded, Receiver};
use gazeflow_ros1::bag::Bag;
use gazeflow_ros1::msgs::{CompressedImage, CompressedImageRef, Image, ImageRef};
use std::path::PathBuf;
use std::thread::JoinHandle;

/// One decoded picture.
pub struct Pic {
    /// Its time in the source (ns: presentation time, or the message's capture stamp).
    pub t_ns: u64,
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Packed RGB8.
    pub rgb: Vec<u8>,
}

/// What a filter says of a picture.
pub enum Want {
    /// Send it.
    Keep,
    /// Leave it out.
    Skip,
    /// Leave it and everything after it out.
    Stop,
}

/// A filter over (index, time).
pub type Filter = Box<dyn Fn(usize, u64) -> Want + Send>;

/// A running source: its pictures, and at the end the number decoded and rejected.
pub struct Running {
    /// Pictures in source order.
    pub rx: Receiver<Pic>,
    handle: JoinHandle<Result<(u64, u64)>>,
}

impl Running {
    /// Waits for the thread; (pictures decoded, packets or messages rejected).
    pub fn join(self) -> Result<(u64, u64)> {
        drop(self.rx);
        match self.handle.join() {
            Ok(r) => r,
            Err(_) => anyhow::bail!("a decoder thread panicked"),
        }
    }
}

/// Decodes a video file on a thread.
pub fn video(path: PathBuf, keep: Filter) -> Result<Running> {
    let (tx, rx) = bounded::<Pic>(8);
    let handle = std::thread::Builder::new()
        .name("import-video".into())
        .spawn(move || -> Result<(u64, u64)> {
            let mut index = 0usize;
            let counts = gazeflow_video::decode_file(&path, |pic| -> Result<bool> {
                let i = index;
                index += 1;
                match keep(i, pic.pts_ns) {
                    Want::Stop => return Ok(false),
                    Want::Skip => return Ok(true),
                    Want::Keep => {}
                }
                let (w, h) = pic.dimensions();
                let mut rgb = vec![0u8; w * h * 3];
                pic.write_rgb8(&mut rgb);
                let sent = tx.send(Pic {
                    t_ns: pic.pts_ns,
                    width: w as u32,
                    height: h as u32,
                    rgb,
                });
                // The receiver gone means the importer stopped early: not an error here.
                Ok(sent.is_ok())
            })?;
            Ok(counts)
        })
        .context("cannot start a decoder thread")?;
    Ok(Running { rx, handle })
}

/// A message's capture time: its header stamp, or the bag time when the stamp is unset.
pub fn stamp_or(stamp_ns: u64, bag_ns: u64) -> u64 {
    if stamp_ns == 0 {
        bag_ns
    } else {
        stamp_ns
    }
}

/// Decodes an image topic of the bag on a thread; the message index counts every message on
/// the topic, decodable or not, so section numbers stay those of the topic.
pub fn bag_images(bag: PathBuf, topic: String, keep: Filter) -> Result<Running> {
    let (tx, rx) = bounded::<Pic>(8);
    let handle = std::thread::Builder::new()
        .name("import-bag-images".into())
        .spawn(move || -> Result<(u64, u64)> {
            let bag = Bag::open(&bag)?;
            let (mut index, mut decoded, mut rejected) = (0usize, 0u64, 0u64);
            let mut first_problem = None;
            bag.read(
                |c| c.topic == topic,
                |c, t, bytes| {
                    let i = index;
                    index += 1;
                    let pic = match decode_image(&c.kind, bytes) {
                        Ok((stamp, px)) => (stamp_or(stamp, t), px),
                        Err(e) => {
                            rejected += 1;
                            first_problem.get_or_insert(format!("message {i}: {e}"));
                            return true;
                        }
                    };
                    match keep(i, pic.0) {
                        Want::Stop => return false,
                        Want::Skip => return true,
                        Want::Keep => {}
                    }
                    decoded += 1;
                    let (t_ns, px) = pic;
                    tx.send(Pic {
                        t_ns,
                        width: px.width,
                        height: px.height,
                        rgb: px.rgb,
                    })
                    .is_ok()
                },
            );
            if let Some(p) = first_problem {
                tracing::warn!("{topic}: {rejected} images not decoded; the first: {p}");
            }
            Ok((decoded, rejected))
        })
        .context("cannot start the bag reader thread")?;
    Ok(Running { rx, handle })
}

/// Header stamp and pixels of an Image or CompressedImage message.
pub fn decode_image(kind: &str, bytes: &[u8]) -> Result<(u64, gazeflow_ros1::pixels::Rgb8)> {
    if kind == Image::TYPE {
        // Borrowed: the pixels are copied once, into the RGB8 picture.
        let m = ImageRef::decode(bytes)?;
        Ok((m.header.stamp_ns, m.to_rgb8()?))
    } else if kind == CompressedImage::TYPE {
        let m = CompressedImageRef::decode(bytes)?;
        Ok((m.header.stamp_ns, m.to_rgb8()?))
    } else {
        anyhow::bail!("{kind} is not an image type (sensor_msgs/Image or CompressedImage)")
    }
}
