//! The learning-rate schedule and the position of a resumable run, shared by the trainers that
//! use AdamW (the attention model, the policy): a linear warm-up, then a cosine down to 1% of
//! the peak; a run saved after any epoch continues the same schedule.

/// The learning rate at `step` of `total`: `peak * (step + 1) / warmup` during the warm-up,
/// then a cosine from `peak` to 1% of it at `total`.
pub fn warmup_cosine(peak: f64, warmup: usize, step: usize, total: usize) -> f64 {
    if step < warmup {
        return peak * (step + 1) as f64 / warmup as f64;
    }
    let t = (step - warmup) as f64 / total.saturating_sub(warmup).max(1) as f64;
    let floor = 0.01 * peak;
    floor + (peak - floor) * 0.5 * (1.0 + (std::f64::consts::PI * t.min(1.0)).cos())
}

/// Where a run stands, saved beside its checkpoint so a resumed run continues the schedule.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Progress {
    /// Epochs finished.
    pub epochs_done: usize,
    /// Optimiser steps taken.
    pub step: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schedule_warms_up_then_falls_to_a_hundredth() {
        assert!((warmup_cosine(1.0, 10, 0, 100) - 0.1).abs() < 1e-12);
        assert!((warmup_cosine(1.0, 10, 9, 100) - 1.0).abs() < 1e-12);
        assert!((warmup_cosine(1.0, 10, 10, 100) - 1.0).abs() < 1e-12);
        assert!((warmup_cosine(1.0, 10, 100, 100) - 0.01).abs() < 1e-12);
        let mid = warmup_cosine(1.0, 0, 50, 100);
        assert!((mid - 0.505).abs() < 1e-9, "{mid}");
    }
}
