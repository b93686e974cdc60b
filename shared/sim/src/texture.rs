//! Procedural surfaces: a wooden plank floor with the tube boundaries painted in, mip-mapped,
//! and the small hash the other surfaces use for their variation.

use crate::track::Track;
use glam::Vec2;

/// Texel size of the finest floor level (metres).
pub const FLOOR_CELL: f32 = 0.01;
const LEVELS: usize = 6;

/// Radius of the boundary tubes (metres).
pub const TUBE_RADIUS: f32 = 0.035;

/// A stateless integer hash: the same inputs give the same "random" surface detail forever.
pub fn hash(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// `hash` mapped to `0.0..1.0`.
pub fn hash_unit(x: u64) -> f32 {
    (hash(x) >> 40) as f32 / (1u64 << 24) as f32
}

/// Packs an RGB colour into the texel layout.
pub fn pack(rgb: [f32; 3]) -> u32 {
    let c = |v: f32| v.clamp(0.0, 255.0) as u32;
    c(rgb[0]) | (c(rgb[1]) << 8) | (c(rgb[2]) << 16)
}

/// One mip level: `width` x `height` texels of `cell` metres.
#[derive(Debug, Clone)]
pub struct Level {
    /// Texels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// 1 / texel size, for turning metres into texel indices.
    pub inv_cell: f32,
    /// Packed RGB texels, row-major from the room's lower-left corner.
    pub texels: Vec<u32>,
}

/// The whole floor of the room, finest level first.
#[derive(Debug, Clone)]
pub struct FloorTexture {
    /// Room corner that texel (0, 0) starts at.
    pub origin: Vec2,
    /// Mip levels, each half the resolution of the one before.
    pub levels: Vec<Level>,
}

/// Look of one drive's floor and tubes.
#[derive(Debug, Clone, Copy)]
pub struct FloorStyle {
    /// Mean plank colour.
    pub wood: [f32; 3],
    /// Tube colour.
    pub tube: [f32; 3],
    /// Seed of the plank pattern.
    pub seed: u64,
}

impl FloorTexture {
    /// Paints the floor of `track`'s room.
    pub fn paint(track: &Track, style: FloorStyle) -> Self {
        let origin = track.room.min;
        let size = track.room.max - track.room.min;
        let w = (size.x / FLOOR_CELL).ceil() as usize + 1;
        let h = (size.y / FLOOR_CELL).ceil() as usize + 1;
        let mut shade = vec![1.0f32; w * h];
        let mut tube = vec![-1.0f32; w * h];
        stamp_tubes(track, origin, w, h, &mut shade, &mut tube);
        let mut texels = Vec::with_capacity(w * h);
        for j in 0..h {
            for i in 0..w {
                let p = Vec2::new(i as f32, j as f32) * FLOOR_CELL;
                let k = j * w + i;
                let rgb = if tube[k] >= 0.0 {
                    tube_colour(style.tube, tube[k])
                } else {
                    let c = plank_colour(style, p, i, j);
                    [c[0] * shade[k], c[1] * shade[k], c[2] * shade[k]]
                };
                texels.push(pack(rgb));
            }
        }
        let mut levels = vec![Level {
            width: w,
            height: h,
            inv_cell: 1.0 / FLOOR_CELL,
            texels,
        }];
        for _ in 1..LEVELS {
            let next = downsample(levels.last().expect("level 0 exists"));
            levels.push(next);
        }
        Self { origin, levels }
    }
}

fn stamp_tubes(
    track: &Track,
    origin: Vec2,
    w: usize,
    h: usize,
    shade: &mut [f32],
    tube: &mut [f32],
) {
    let shadow = TUBE_RADIUS * 1.7;
    let reach = (shadow / FLOOR_CELL).ceil() as i64;
    let steps = (track.length() / 0.005) as usize;
    for side in [-1.0f32, 1.0] {
        for k in 0..steps {
            let c = track.at(k as f32 * 0.005, side * track.half_width);
            let ci = ((c.x - origin.x) / FLOOR_CELL) as i64;
            let cj = ((c.y - origin.y) / FLOOR_CELL) as i64;
            for dj in -reach..=reach {
                for di in -reach..=reach {
                    let (i, j) = (ci + di, cj + dj);
                    if i < 0 || j < 0 || i >= w as i64 || j >= h as i64 {
                        continue;
                    }
                    let p = origin + Vec2::new(i as f32, j as f32) * FLOOR_CELL;
                    let d = p.distance(c);
                    let idx = j as usize * w + i as usize;
                    if d < TUBE_RADIUS {
                        let height = (1.0 - (d / TUBE_RADIUS).powi(2)).sqrt();
                        tube[idx] = tube[idx].max(height);
                    } else if d < shadow {
                        let f = (d - TUBE_RADIUS) / (shadow - TUBE_RADIUS);
                        shade[idx] = shade[idx].min(0.55 + 0.45 * f);
                    }
                }
            }
        }
    }
}

fn tube_colour(base: [f32; 3], height: f32) -> [f32; 3] {
    let lit = 0.35 + 0.65 * height;
    let spec = if height > 0.93 { 70.0 } else { 0.0 };
    [
        base[0] * lit + spec,
        base[1] * lit + spec,
        base[2] * lit + spec,
    ]
}

fn plank_colour(style: FloorStyle, p: Vec2, i: usize, j: usize) -> [f32; 3] {
    let plank_w = 0.16;
    let plank_l = 1.3;
    let row = (p.y / plank_w).floor();
    let row_shift = hash_unit(style.seed ^ (row as i64 as u64).wrapping_mul(31)) * plank_l;
    let col = ((p.x + row_shift) / plank_l).floor();
    let id = style.seed ^ ((row as i64 as u64) << 32) ^ (col as i64 as u64);
    let tone = 0.78 + 0.4 * hash_unit(id);
    let v = p.y / plank_w - row;
    let u = (p.x + row_shift) / plank_l - col;
    let grain_phase = hash_unit(id ^ 0x5555) * 40.0;
    let grain = 0.92
        + 0.08 * (v * 23.0 + grain_phase + 3.0 * (u * 7.0 + grain_phase).sin()).sin()
        + 0.05 * (hash_unit(id ^ ((i as u64) << 20) ^ j as u64) - 0.5);
    let edge = v < 0.06 || u < 0.008;
    let f = if edge { 0.45 } else { tone * grain };
    [style.wood[0] * f, style.wood[1] * f, style.wood[2] * f]
}

fn downsample(src: &Level) -> Level {
    let (w, h) = (src.width.div_ceil(2), src.height.div_ceil(2));
    let mut texels = Vec::with_capacity(w * h);
    for j in 0..h {
        for i in 0..w {
            let mut sum = [0u32; 3];
            for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let x = (2 * i + di).min(src.width - 1);
                let y = (2 * j + dj).min(src.height - 1);
                let t = src.texels[y * src.width + x];
                for (c, s) in sum.iter_mut().enumerate() {
                    *s += (t >> (8 * c)) & 0xff;
                }
            }
            texels.push((sum[0] / 4) | ((sum[1] / 4) << 8) | ((sum[2] / 4) << 16));
        }
    }
    Level {
        width: w,
        height: h,
        inv_cell: src.inv_cell / 2.0,
        texels,
    }
}
