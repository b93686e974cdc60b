//! The eye-tracking glasses' scene camera: the driver sits at a monitor showing the car
//! camera's stream, and the glasses see that monitor under a moving head pose (a homography
//! from car-frame pixels to scene pixels) in front of a textured room. The gaze projector's
//! registration works on exactly this.

use crate::texture::{hash, hash_unit, pack};
use glam::{Mat3, Vec2, Vec3};
use rand::RngExt;

/// Monitor picture width (metres), a 24-inch screen.
const MONITOR_WIDTH: f32 = 0.53;
/// Bezel width (metres).
const BEZEL: f32 = 0.015;
/// Distance from the eyes to the screen (metres).
const VIEW_DISTANCE: f32 = 0.62;
/// Distance of the room wall behind the monitor (metres).
const BACKDROP: f32 = 1.4;
/// Horizontal field of view of the glasses' scene camera (degrees).
pub const SCENE_HFOV_DEG: f32 = 82.0;
const BACKDROP_CELL: f32 = 0.004;

/// Head motion of one driver: a few slow sinusoids per axis, drawn from the seed.
#[derive(Debug, Clone)]
pub struct HeadMotion {
    axes: [[(f32, f32, f32); 2]; 6],
}

impl HeadMotion {
    /// Draws a driver's head motion.
    pub fn generate(rng: &mut impl RngExt) -> Self {
        // Amplitudes: yaw, pitch, roll (radians), then x, y, z (metres).
        let amp = [0.06, 0.045, 0.03, 0.03, 0.02, 0.03];
        let mut axes = [[(0.0, 0.0, 0.0); 2]; 6];
        for (a, axis) in axes.iter_mut().enumerate() {
            for (j, term) in axis.iter_mut().enumerate() {
                let freq = rng.random_range(0.08..0.35f32) * (1.0 + 2.0 * j as f32);
                let phase = rng.random_range(0.0..std::f32::consts::TAU);
                let scale = if j == 0 { 1.0 } else { 0.35 };
                *term = (amp[a] * scale, freq * std::f32::consts::TAU, phase);
            }
        }
        Self { axes }
    }

    fn value(&self, axis: usize, t: f32) -> f32 {
        self.axes[axis]
            .iter()
            .map(|(a, w, p)| a * (w * t + p).sin())
            .sum()
    }

    /// Camera-to-monitor rotation and the camera's position in monitor coordinates (x right,
    /// y down, z into the screen, origin at the picture's centre) at time `t` seconds.
    pub fn pose(&self, t: f32) -> (Mat3, Vec3) {
        let yaw = self.value(0, t);
        let pitch = self.value(1, t) - 0.08;
        let roll = self.value(2, t);
        let rot =
            Mat3::from_rotation_y(yaw) * Mat3::from_rotation_x(pitch) * Mat3::from_rotation_z(roll);
        let pos = Vec3::new(
            0.03 + self.value(3, t),
            -0.06 + self.value(4, t),
            -VIEW_DISTANCE + self.value(5, t),
        );
        (rot, pos)
    }
}

/// Pinhole geometry of the scene camera.
#[derive(Debug, Clone, Copy)]
pub struct SceneCamera {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Focal length in pixels.
    pub f: f32,
}

impl SceneCamera {
    /// A scene camera of the given size with the glasses' wide lens.
    pub fn new(width: u32, height: u32) -> Self {
        let f = width as f32 / 2.0 / (SCENE_HFOV_DEG.to_radians() / 2.0).tan();
        Self { width, height, f }
    }

    fn k(&self) -> Mat3 {
        Mat3::from_cols(
            Vec3::new(self.f, 0.0, 0.0),
            Vec3::new(0.0, self.f, 0.0),
            Vec3::new(self.width as f32 / 2.0, self.height as f32 / 2.0, 1.0),
        )
    }

    /// Homography taking plane coordinates (x, y metres on the plane `z`) to scene pixels.
    fn plane_to_scene(&self, rot: Mat3, pos: Vec3, z: f32) -> Mat3 {
        let rt = rot.transpose();
        self.k() * rt * Mat3::from_cols(Vec3::X, Vec3::Y, Vec3::new(0.0, 0.0, z) - pos)
    }

    /// Homography from car-frame pixels (`car_w` x `car_h` shown full-width on the monitor)
    /// to scene pixels for the head pose `(rot, pos)`.
    pub fn car_to_scene(&self, rot: Mat3, pos: Vec3, car_w: u32, car_h: u32) -> Mat3 {
        self.plane_to_scene(rot, pos, 0.0) * car_to_monitor(car_w, car_h)
    }
}

fn car_to_monitor(car_w: u32, car_h: u32) -> Mat3 {
    let sx = MONITOR_WIDTH / car_w as f32;
    Mat3::from_cols(
        Vec3::new(sx, 0.0, 0.0),
        Vec3::new(0.0, sx, 0.0),
        Vec3::new(-sx * car_w as f32 / 2.0, -sx * car_h as f32 / 2.0, 1.0),
    )
}

/// Applies a homography to a pixel.
pub fn apply(h: &Mat3, p: Vec2) -> Vec2 {
    let q = *h * p.extend(1.0);
    q.truncate() / q.z
}

/// Renders scene views; owns the room texture behind the monitor.
#[derive(Debug, Clone)]
pub struct SceneRenderer {
    cam: SceneCamera,
    backdrop: Vec<u32>,
    backdrop_w: usize,
    backdrop_h: usize,
}

impl SceneRenderer {
    /// A renderer with a room backdrop drawn from `seed`.
    pub fn new(cam: SceneCamera, seed: u64) -> Self {
        let (w, h) = (
            (4.0 / BACKDROP_CELL) as usize,
            (2.6 / BACKDROP_CELL) as usize,
        );
        Self {
            cam,
            backdrop: paint_backdrop(w, h, seed),
            backdrop_w: w,
            backdrop_h: h,
        }
    }

    /// The scene camera.
    pub fn camera(&self) -> &SceneCamera {
        &self.cam
    }

    /// Draws the view into `out` (packed RGB8): the car frame `car` (RGB8, `car_w` x `car_h`)
    /// on the monitor, bezel and room around it.
    pub fn render(&self, rot: Mat3, pos: Vec3, car: &[u8], car_w: u32, car_h: u32, out: &mut [u8]) {
        let (w, h) = (self.cam.width as usize, self.cam.height as usize);
        let to_car = self.cam.car_to_scene(rot, pos, car_w, car_h).inverse();
        let to_back = self.cam.plane_to_scene(rot, pos, BACKDROP).inverse();
        let bezel_px = BEZEL / (MONITOR_WIDTH / car_w as f32);
        let (cw, ch) = (car_w as f32, car_h as f32);
        let stride = car_w as usize * 3;
        let back_origin = Vec2::new(2.0, 1.5);
        for y in 0..h {
            let row = &mut out[y * w * 3..(y + 1) * w * 3];
            let yc = y as f32 + 0.5;
            let mut qc = to_car * Vec3::new(0.5, yc, 1.0);
            let mut qb = to_back * Vec3::new(0.5, yc, 1.0);
            let (dc, db) = (to_car.x_axis, to_back.x_axis);
            for px in row.chunks_exact_mut(3) {
                let (u, v) = (qc.x / qc.z, qc.y / qc.z);
                qc += dc;
                if u >= 0.0 && v >= 0.0 && u < cw - 1.0 && v < ch - 1.0 {
                    bilinear(car, stride, u - 0.5, v - 0.5, px);
                    qb += db;
                    continue;
                }
                if u > -bezel_px && v > -bezel_px && u < cw + bezel_px && v < ch + bezel_px * 1.6 {
                    px.copy_from_slice(&[28, 28, 31]);
                    qb += db;
                    continue;
                }
                let bx = ((qb.x / qb.z + back_origin.x) / BACKDROP_CELL) as i64;
                let by = ((qb.y / qb.z + back_origin.y) / BACKDROP_CELL) as i64;
                qb += db;
                let bx = bx.clamp(0, self.backdrop_w as i64 - 1) as usize;
                let by = by.clamp(0, self.backdrop_h as i64 - 1) as usize;
                let t = self.backdrop[by * self.backdrop_w + bx];
                px.copy_from_slice(&[t as u8, (t >> 8) as u8, (t >> 16) as u8]);
            }
        }
    }
}

fn bilinear(img: &[u8], stride: usize, u: f32, v: f32, out: &mut [u8]) {
    let (u, v) = (u.max(0.0), v.max(0.0));
    let (x, y) = (u as usize, v as usize);
    let fx = ((u - x as f32) * 256.0) as u32;
    let fy = ((v - y as f32) * 256.0) as u32;
    let i00 = y * stride + x * 3;
    let i01 = i00 + stride;
    let (p00, p10) = (&img[i00..i00 + 6], &img[i01..i01 + 6]);
    for c in 0..3 {
        let top = p00[c] as u32 * (256 - fx) + p00[c + 3] as u32 * fx;
        let bottom = p10[c] as u32 * (256 - fx) + p10[c + 3] as u32 * fx;
        out[c] = ((top * (256 - fy) + bottom * fy + (1 << 15)) >> 16) as u8;
    }
}

/// The room behind the monitor: wall, posters, a shelf and the desk, as one texture.
fn paint_backdrop(w: usize, h: usize, seed: u64) -> Vec<u32> {
    let mut tex = Vec::with_capacity(w * h);
    for j in 0..h {
        for i in 0..w {
            let n = hash_unit(seed ^ ((i as u64) << 24) ^ j as u64) * 10.0;
            // The desk top starts 30 cm below the monitor's centre.
            let rgb = if j as f32 * BACKDROP_CELL > 1.5 + 0.55 {
                [120.0 + n, 92.0 + n, 64.0 + n]
            } else {
                [205.0 + n, 200.0 + n, 190.0 + n]
            };
            tex.push(pack(rgb));
        }
    }
    let posters = 9;
    for k in 0..posters {
        let r = |x: u64| hash_unit(hash(seed ^ (k << 8) ^ x));
        let pw = (0.25 + 0.4 * r(1)) / BACKDROP_CELL;
        let ph = (0.3 + 0.45 * r(2)) / BACKDROP_CELL;
        let x0 = r(3) * (w as f32 - pw);
        let y0 = r(4) * (h as f32 * 0.7 - ph);
        let base = [
            60.0 + 190.0 * r(5),
            60.0 + 190.0 * r(6),
            60.0 + 190.0 * r(7),
        ];
        let style = (r(8) * 3.0) as u32;
        let period = 8.0 + 30.0 * r(9);
        for j in y0 as usize..(y0 + ph) as usize {
            for i in x0 as usize..(x0 + pw) as usize {
                let (u, v) = (i as f32 - x0, j as f32 - y0);
                let on = match style {
                    0 => ((u / period) as u32 + (v / period) as u32).is_multiple_of(2),
                    1 => (((u + v) / period) as u32).is_multiple_of(2),
                    _ => (((u - pw / 2.0).hypot(v - ph / 2.0) / period) as u32).is_multiple_of(2),
                };
                let f = if on { 1.0 } else { 0.45 };
                tex[j * w + i] = pack([base[0] * f, base[1] * f, base[2] * f]);
            }
        }
    }
    tex
}
