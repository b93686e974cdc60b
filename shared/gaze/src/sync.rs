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
