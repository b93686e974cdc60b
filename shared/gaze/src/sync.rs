//! Putting gaze on the car video's clock: a `sync` pair from a run's `run.yaml` says which car
//! frame and which scene-video frame show the same instant; with both videos' presentation
//! times (preferred to an assumed frame rate) that gives the offset between the two clocks.

/// The same instant in both videos, as frame numbers (`run.yaml`: `sync: [{video, vps_video}]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SyncPair {
    /// Frame of the car-camera video.
    pub car_frame: usize,
    /// Frame of the glasses' scene video.
    pub scene_frame: usize,
}

/// Scene-video time to car-video time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClockSync {
    /// Car time minus scene time (ns).
    pub offset_ns: i64,
}

impl ClockSync {
    /// From a sync pair and both videos' presentation times (ns from each video's start), or
    /// `None` if a frame number is past the end of its video.
    pub fn from_pair(pair: SyncPair, car_pts_ns: &[i64], scene_pts_ns: &[i64]) -> Option<Self> {
        let car = *car_pts_ns.get(pair.car_frame)?;
        let scene = *scene_pts_ns.get(pair.scene_frame)?;
        Some(Self {
            offset_ns: car - scene,
        })
    }

    /// From a sync pair and nominal frame rates, when a video has no usable timestamps.
    pub fn from_rates(pair: SyncPair, car_fps: f64, scene_fps: f64) -> Self {
        let car = pair.car_frame as f64 / car_fps * 1e9;
        let scene = pair.scene_frame as f64 / scene_fps * 1e9;
        Self {
            offset_ns: (car - scene).round() as i64,
        }
    }

    /// The car-video time of a scene-video time.
    pub fn car_time_ns(&self, scene_time_ns: i64) -> i64 {
        scene_time_ns + self.offset_ns
    }
}

/// The frame on screen at time `t`: the last one presented at or before it (`pts_ns` sorted);
/// `None` before the first frame.
pub fn frame_at(pts_ns: &[i64], t: i64) -> Option<usize> {
    pts_ns.partition_point(|&p| p <= t).checked_sub(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sync_pair_aligns_the_clocks_by_presentation_time() {
        // Car video at 30 FPS, scene video at 25 FPS with a 12 ms start jitter in its stamps.
        let car: Vec<i64> = (0..2000).map(|i| i * 33_333_333).collect();
        let scene: Vec<i64> = (0..1000).map(|i| 12_000_000 + i * 40_000_000).collect();
        let pair = SyncPair {
            car_frame: 1071,
            scene_frame: 210,
        };
        let sync = ClockSync::from_pair(pair, &car, &scene).expect("in range");
        // The scene frame 210 instant lands exactly on car frame 1071.
        assert_eq!(sync.car_time_ns(scene[210]), car[1071]);
        assert_eq!(frame_at(&car, sync.car_time_ns(scene[210])), Some(1071));
        // 20 ms later it is still frame 1071; 40 ms later the next one.
        assert_eq!(
            frame_at(&car, sync.car_time_ns(scene[210] + 20_000_000)),
            Some(1071)
        );
        assert_eq!(
            frame_at(&car, sync.car_time_ns(scene[210] + 40_000_000)),
            Some(1072)
        );
        assert!(ClockSync::from_pair(
            SyncPair {
                car_frame: 5000,
                scene_frame: 0
            },
            &car,
            &scene
        )
        .is_none());
        // Nominal rates ignore the jitter: 12 ms off.
        let nominal = ClockSync::from_rates(pair, 1e9 / 33_333_333.0, 25.0);
        assert!((nominal.offset_ns - sync.offset_ns - 12_000_000).abs() < 1000);
    }

    #[test]
    fn frame_at_edges() {
        let pts = [0, 10, 20];
        assert_eq!(frame_at(&pts, -1), None);
        assert_eq!(frame_at(&pts, 0), Some(0));
        assert_eq!(frame_at(&pts, 19), Some(1));
        assert_eq!(frame_at(&pts, 1000), Some(2));
        assert_eq!(frame_at(&[], 5), None);
    }
}

/// Puts a recorded run onto the car frames' capture clock, the one clock the gaze projector
/// works on: car frames keep their capture times, scene frames and gaze samples (scene-video
/// time) are shifted by the sync pair. Each video's start is learned from its first frame
/// (capture time minus frame number over the nominal rate).
#[derive(Debug, Clone, Copy)]
pub struct RunClock {
    /// Car-video time minus scene-video time (ns).
    pub offset_ns: i64,
    car_fps: f64,
    scene_fps: f64,
    car_start: Option<i64>,
    scene_start: Option<i64>,
}

impl RunClock {
    /// A clock from a sync pair at nominal rates, plus a fine `extra_ns` (sync pairs are
    /// only as exact as a frame).
    pub fn new(pair: SyncPair, car_fps: f64, scene_fps: f64, extra_ns: i64) -> Self {
        Self {
            offset_ns: ClockSync::from_rates(pair, car_fps, scene_fps).offset_ns + extra_ns,
            car_fps,
            scene_fps,
            car_start: None,
            scene_start: None,
        }
    }

    fn start(capture_ns: u64, sequence: u64, fps: f64) -> i64 {
        capture_ns as i64 - (sequence as f64 * 1e9 / fps).round() as i64
    }

    /// A car frame arrived; the first one fixes where car-video time 0 is.
    pub fn car_frame(&mut self, sequence: u64, capture_ns: u64) {
        if self.car_start.is_none() {
            self.car_start = Some(Self::start(capture_ns, sequence, self.car_fps));
        }
    }

    /// A scene-video time on the car clock; `None` before the first car frame or before 0.
    pub fn scene_time(&self, video_time_ns: i64) -> Option<u64> {
        let t = self.car_start? + video_time_ns + self.offset_ns;
        u64::try_from(t).ok()
    }

    /// A scene frame's capture time on the car clock.
    pub fn scene_frame(&mut self, sequence: u64, capture_ns: u64) -> Option<u64> {
        let start = *self
            .scene_start
            .get_or_insert_with(|| Self::start(capture_ns, sequence, self.scene_fps));
        self.scene_time(capture_ns as i64 - start)
    }
}

#[cfg(test)]
mod run_clock_tests {
    use super::*;

    #[test]
    fn scene_frames_and_gaze_land_on_the_car_clock() {
        // Car frame 30 and scene frame 5 show the same instant; car 30 FPS, scene 25 FPS.
        let pair = SyncPair {
            car_frame: 30,
            scene_frame: 5,
        };
        let mut c = RunClock::new(pair, 30.0, 25.0, 0);
        assert_eq!(c.scene_time(0), None, "no car frame yet");
        // The first car frame seen is number 3, captured at 1 s + 100 ms on the car's clock.
        c.car_frame(3, 1_100_000_000);
        // Car video time 0 is then at 1 s; scene frame 5 (200 ms) is car frame 30 (1 s).
        assert_eq!(c.scene_time(200_000_000), Some(2_000_000_000));
        // Scene frames come with their own epoch; frame 5 must land on car frame 30.
        let scene_epoch = 7_000_000_000u64;
        assert_eq!(c.scene_frame(0, scene_epoch), Some(1_800_000_000));
        assert_eq!(
            c.scene_frame(5, scene_epoch + 200_000_000),
            Some(2_000_000_000)
        );
    }
}
