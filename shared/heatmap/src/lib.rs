//! The paper's attention maps from focus points: Gaussians with exponential-decay aggregation.
//!
//! For frame t with focus points P_t, h_t is a map with an isotropic Gaussian on each point and
//! the maps aggregate as y_0 = h_0, y_t = max(h_t, (1 - r) * y_{t-1}) pixel-wise (paper, Sec. 3;
//! r = 0.17 covers the last second at the eye tracker's rate). Conventions this crate fixes,
//! because the paper does not:
//! - each Gaussian has peak 1 (`exp(-d^2 / (2 sigma^2))`), and several in one frame combine by
//!   pixel-wise max, so every focus point peaks at 1 whatever its neighbours;
//! - sigma is in pixels, default [`DEFAULT_SIGMA_PX`] at 848x480;
//! - "normalised to 0..255" is `round(255 * y)`: y is already in 0..1, and a per-frame min-max
//!   stretch would undo the decay;
//! - a Gaussian is evaluated out to [`SUPPORT_SIGMAS`] sigma, where it is below 1/510, so the
//!   mono8 map is the same as with infinite support.
//!
//! Because max distributes over the decay, y_t = max((1 - r) y_{t-1}, max_p g_p): one decay pass
//! over the frame, then each Gaussian is maxed in over its support only, as an outer product of
//! two 1-D tables. This one implementation serves the aggregator node and the data-set builder,
//! so training targets and live maps cannot drift apart. Depends on nothing.

/// Default Gaussian sigma in pixels at 848x480 (5% of the frame height).
pub const DEFAULT_SIGMA_PX: f32 = 24.0;
/// Default decay rate r of the paper.
pub const DEFAULT_DECAY: f32 = 0.17;
/// Radius of a Gaussian's support in sigmas; beyond it the value is < 1/510 (0 in mono8).
pub const SUPPORT_SIGMAS: f32 = 3.6;

/// How maps are made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeatmapParams {
    /// Gaussian standard deviation in pixels.
    pub sigma_px: f32,
    /// Decay rate r in 0..=1 (0: never forget, 1: only the current frame).
    pub decay: f32,
}

impl Default for HeatmapParams {
    fn default() -> Self {
        Self {
            sigma_px: DEFAULT_SIGMA_PX,
            decay: DEFAULT_DECAY,
        }
    }
}

/// Aggregates focus points frame by frame into an attention map.
#[derive(Debug, Clone)]
pub struct Aggregator {
    width: usize,
    height: usize,
    params: HeatmapParams,
    map: Vec<f32>,
    row_table: Vec<f32>,
    col_table: Vec<f32>,
}

impl Aggregator {
    /// A map of `width` x `height`, empty (all zero).
    pub fn new(width: usize, height: usize, params: HeatmapParams) -> Self {
        let params = HeatmapParams {
            sigma_px: params.sigma_px.max(1e-3),
            decay: params.decay.clamp(0.0, 1.0),
        };
        Self {
            width,
            height,
            params,
            map: vec![0.0; width * height],
            row_table: Vec::new(),
            col_table: Vec::new(),
        }
    }

    /// The parameters in use.
    pub fn params(&self) -> HeatmapParams {
        self.params
    }

    /// Map width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Map height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Forgets everything (the next frame is y_0 again).
    pub fn reset(&mut self) {
        self.map.fill(0.0);
    }

    /// Adds frame t with focus points `points` (x, y in pixels; points outside still contribute
    /// their visible tail) and returns y_t, row-major, values in 0..=1.
    pub fn update(&mut self, points: &[(f32, f32)]) -> &[f32] {
        let keep = 1.0 - self.params.decay;
        for v in self.map.iter_mut() {
            *v *= keep;
        }
        for &(px, py) in points {
            if px.is_finite() && py.is_finite() {
                self.splat(px, py);
            }
        }
        &self.map
    }

    /// The current map y_t, row-major, values in 0..=1.
    pub fn map(&self) -> &[f32] {
        &self.map
    }

    /// Writes the current map as mono8 (`round(255 * y)`) into `out` (width * height bytes).
    ///
    /// # Panics
    /// If `out` is shorter than the map.
    pub fn write_mono8(&self, out: &mut [u8]) {
        for (o, v) in out[..self.map.len()].iter_mut().zip(&self.map) {
            *o = to_mono8(*v);
        }
    }

    fn splat(&mut self, px: f32, py: f32) {
        let sigma = self.params.sigma_px;
        let radius = SUPPORT_SIGMAS * sigma;
        let x0 = ((px - radius).floor().max(0.0)) as usize;
        let y0 = ((py - radius).floor().max(0.0)) as usize;
        let x1 = ((px + radius).ceil().min(self.width as f32 - 1.0)).max(-1.0);
        let y1 = ((py + radius).ceil().min(self.height as f32 - 1.0)).max(-1.0);
        if x1 < 0.0 || y1 < 0.0 || x0 >= self.width || y0 >= self.height {
            return;
        }
        let (x1, y1) = (x1 as usize, y1 as usize);
        if x1 < x0 || y1 < y0 {
            return;
        }
        let inv = -0.5 / (sigma * sigma);
        self.row_table.clear();
        self.row_table
            .extend((x0..=x1).map(|x| ((x as f32 - px).powi(2) * inv).exp()));
        self.col_table.clear();
        self.col_table
            .extend((y0..=y1).map(|y| ((y as f32 - py).powi(2) * inv).exp()));
        for (j, gy) in self.col_table.iter().enumerate() {
            let row = &mut self.map[(y0 + j) * self.width + x0..(y0 + j) * self.width + x1 + 1];
            for (v, gx) in row.iter_mut().zip(&self.row_table) {
                let g = gx * gy;
                // A select rather than f32::max (no NaN handling needed): vectorizes to maxps.
                *v = if g > *v { g } else { *v };
            }
        }
    }
}

/// One map value (0..=1) as a mono8 byte: `round(255 * v)`, NaN as 0.
// `clamp` would keep a NaN, which the unchecked conversion below must never see.
#[allow(clippy::manual_clamp)]
pub fn to_mono8(v: f32) -> u8 {
    let x = (v * 255.0 + 0.5).max(0.0).min(255.0);
    // SAFETY: `max` maps NaN to 0 and `min` bounds the value, so `x` is in 0..=255 and the
    // conversion is in range; the unchecked form lets the frame loop vectorize.
    unsafe { x.to_int_unchecked::<i32>() as u8 }
}

/// The same aggregation done the obvious way (every pixel, every point, `exp` per pixel), as the
/// reference for tests and the baseline for `gazeflow bench heatmap`.
pub fn naive_update(map: &mut [f32], width: usize, params: HeatmapParams, points: &[(f32, f32)]) {
    let inv = -0.5 / (params.sigma_px * params.sigma_px);
    let keep = 1.0 - params.decay.clamp(0.0, 1.0);
    for (i, v) in map.iter_mut().enumerate() {
        let (x, y) = ((i % width) as f32, (i / width) as f32);
        let h = points
            .iter()
            .map(|&(px, py)| (((x - px).powi(2) + (y - py).powi(2)) * inv).exp())
            .fold(0.0f32, f32::max);
        *v = h.max(keep * *v);
    }
}
