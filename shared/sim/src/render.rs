//! The car camera's renderer: walls and ceiling by column ray casting, the floor by row
//! casting into the mip-mapped floor texture, obstacles by per-pixel ray casting inside their
//! screen rectangles with a depth buffer. An object-id buffer gives exact, occlusion-aware
//! bounding boxes.

use crate::camera::{pixel_of, CameraPose, Intrinsics, NEAR};
use crate::lighting::Lut;
use crate::texture::{hash_unit, FloorTexture};
use crate::world::{Obstacle, ObstacleClass, Walls};
use glam::{Vec2, Vec3};

/// Fewest visible pixels an obstacle needs to be labelled.
pub const MIN_LABEL_PIXELS: u32 = 12;

/// The exact image extent of one visible obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Label {
    /// Index of the obstacle in the world's list.
    pub obstacle: usize,
    /// Class id (see [`crate::world::CLASS_NAMES`]).
    pub class_id: u32,
    /// Left column (inclusive).
    pub x0: u32,
    /// Top row (inclusive).
    pub y0: u32,
    /// Right column (exclusive).
    pub x1: u32,
    /// Bottom row (exclusive).
    pub y1: u32,
    /// Visible pixels of the obstacle.
    pub pixels: u32,
}

/// What one frame shows.
pub struct View<'a> {
    /// Floor with tubes.
    pub floor: &'a FloorTexture,
    /// Walls and windows.
    pub walls: &'a Walls,
    /// Room corners.
    pub room: (Vec2, Vec2),
    /// Obstacles.
    pub obstacles: &'a [Obstacle],
    /// Exposure and colour of this frame.
    pub lut: &'a Lut,
}

#[derive(Debug, Clone, Copy, Default)]
struct WallColumn {
    depth: f32,
    floor_from: f32,
    wall_from: f32,
    tone: f32,
    window: Option<(f32, f32, bool)>,
}

/// Scratch buffers, kept between frames so rendering allocates nothing.
#[derive(Debug, Clone)]
pub struct Renderer {
    k: Intrinsics,
    columns: Vec<WallColumn>,
    depth: Vec<f32>,
    ids: Vec<u8>,
}

impl Renderer {
    /// A renderer for one camera.
    pub fn new(k: Intrinsics) -> Self {
        let n = (k.width * k.height) as usize;
        Self {
            k,
            columns: vec![WallColumn::default(); k.width as usize],
            depth: vec![f32::INFINITY; n],
            ids: vec![0; n],
        }
    }

    /// The camera this renderer draws for.
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.k
    }

    /// Obstacle id (index + 1, 0 = none) of every pixel of the last frame.
    pub fn object_ids(&self) -> &[u8] {
        &self.ids
    }

    /// Renders packed RGB8 into `out` (`width * height * 3` bytes) and returns the labels of
    /// the obstacles in view. `hide` leaves one obstacle out (the label test uses it).
    pub fn render(
        &mut self,
        view: &View<'_>,
        pose: &CameraPose,
        out: &mut [u8],
        hide: Option<usize>,
    ) -> Vec<Label> {
        let (w, h) = (self.k.width as usize, self.k.height as usize);
        assert!(out.len() >= w * h * 3, "frame buffer too small");
        self.cast_walls(view, pose);
        self.draw_background(view, pose, out);
        self.depth.fill(f32::INFINITY);
        self.ids.fill(0);
        let mut rects = Vec::with_capacity(view.obstacles.len());
        for (i, o) in view.obstacles.iter().enumerate() {
            if Some(i) == hide || i >= 254 {
                rects.push(None);
                continue;
            }
            let rect = screen_rect(&self.k, pose, o);
            if let Some(r) = rect {
                self.draw_obstacle(view.lut, pose, o, i as u8 + 1, r, out);
            }
            rects.push(rect);
        }
        self.labels(view.obstacles, &rects)
    }

    fn cast_walls(&mut self, view: &View<'_>, pose: &CameraPose) {
        let (min, max) = view.room;
        let (fwd, right) = (pose.forward(), pose.right());
        let k = self.k;
        let wall_top = view.walls.height - pose.height;
        for (x, col) in self.columns.iter_mut().enumerate() {
            let kx = (x as f32 + 0.5 - k.cx) / k.f;
            let d = fwd + right * kx;
            let tx = if d.x > 1e-6 {
                (max.x - pose.pos.x) / d.x
            } else if d.x < -1e-6 {
                (min.x - pose.pos.x) / d.x
            } else {
                f32::INFINITY
            };
            let ty = if d.y > 1e-6 {
                (max.y - pose.pos.y) / d.y
            } else if d.y < -1e-6 {
                (min.y - pose.pos.y) / d.y
            } else {
                f32::INFINITY
            };
            let t = tx.min(ty).max(NEAR);
            let p = pose.pos + d * t;
            let (wall, u) = if tx < ty {
                if d.x > 0.0 {
                    (1u8, p.y - min.y)
                } else {
                    (3, max.y - p.y)
                }
            } else if d.y > 0.0 {
                (2, max.x - p.x)
            } else {
                (0, p.x - min.x)
            };
            let window = view
                .walls
                .windows
                .iter()
                .find(|win| win.wall == wall && u >= win.u.0 && u < win.u.1)
                .map(|win| {
                    let mid = (win.u.0 + win.u.1) / 2.0;
                    let frame = u - win.u.0 < 0.05 || win.u.1 - u < 0.05 || (u - mid).abs() < 0.025;
                    (win.z.0, win.z.1, frame)
                });
            *col = WallColumn {
                depth: t,
                floor_from: k.cy + pose.height * k.f / t,
                wall_from: k.cy - wall_top * k.f / t,
                tone: [0.93, 1.0, 0.86, 0.97][wall as usize],
                window,
            };
        }
    }

    fn draw_background(&mut self, view: &View<'_>, pose: &CameraPose, out: &mut [u8]) {
        let k = self.k;
        let (w, h) = (k.width as usize, k.height as usize);
        let (fwd, right) = (pose.forward(), pose.right());
        let lut = view.lut;
        let wall_rgb = view.walls.colour;
        for y in 0..h {
            let yc = y as f32 + 0.5;
            let row = &mut out[y * w * 3..(y + 1) * w * 3];
            // Floor geometry of this row (only used where the floor is visible).
            let below = yc - k.cy;
            let (mut fp, step, level) = if below > 0.0 {
                let depth = pose.height * k.f / below;
                let start = pose.pos + fwd * depth + right * (depth * (0.5 - k.cx) / k.f);
                let mpp = depth / k.f;
                let level = ((mpp / crate::texture::FLOOR_CELL).log2().floor().max(0.0) as usize)
                    .min(view.floor.levels.len() - 1);
                (start, right * (depth / k.f), level)
            } else {
                (Vec2::ZERO, Vec2::ZERO, 0)
            };
            let tex = &view.floor.levels[level];
            let (tw, th) = (tex.width as i32, tex.height as i32);
            let origin = view.floor.origin;
            let ceiling = 190.0 + 25.0 * (y as f32 / k.cy.max(1.0)).min(1.0);
            for (x, px) in row.chunks_exact_mut(3).enumerate() {
                let col = &self.columns[x];
                if yc >= col.floor_from {
                    let tx = (((fp.x - origin.x) * tex.inv_cell) as i32).clamp(0, tw - 1);
                    let ty = (((fp.y - origin.y) * tex.inv_cell) as i32).clamp(0, th - 1);
                    let t = tex.texels[(ty * tw + tx) as usize];
                    px[0] = lut.r[(t & 0xff) as usize];
                    px[1] = lut.g[((t >> 8) & 0xff) as usize];
                    px[2] = lut.b[((t >> 16) & 0xff) as usize];
                    fp += step;
                    continue;
                }
                fp += step;
                let rgb = if yc >= col.wall_from {
                    let z = pose.height + (k.cy - yc) * col.depth / k.f;
                    wall_colour(wall_rgb, col, z)
                } else {
                    [ceiling, ceiling, ceiling * 0.98]
                };
                lut.write(px, rgb);
            }
        }
    }

    fn draw_obstacle(
        &mut self,
        lut: &Lut,
        pose: &CameraPose,
        o: &Obstacle,
        id: u8,
        rect: (usize, usize, usize, usize),
        out: &mut [u8],
    ) {
        let k = self.k;
        let w = k.width as usize;
        let (c, s) = (o.yaw.cos(), o.yaw.sin());
        let to_local = |v: Vec2| Vec2::new(c * v.x + s * v.y, -s * v.x + c * v.y);
        let origin = to_local(pose.pos - o.centre).extend(pose.height);
        let fwd = to_local(pose.forward()).extend(0.0);
        let right = to_local(pose.right()).extend(0.0);
        let lo = Vec3::new(-o.half.x, -o.half.y, 0.0);
        let hi = Vec3::new(o.half.x, o.half.y, 2.0 * o.half.z);
        let light = Vec3::new(0.35, 0.25, 0.9).normalize();
        let (x0, y0, x1, y1) = rect;
        for y in y0..y1 {
            let ky = (k.cy - (y as f32 + 0.5)) / k.f;
            for x in x0..x1 {
                let kx = (x as f32 + 0.5 - k.cx) / k.f;
                let dir = fwd + right * kx + Vec3::Z * ky;
                let Some((t, axis, sign)) = slab(origin, dir, lo, hi) else {
                    continue;
                };
                let idx = y * w + x;
                if t >= self.depth[idx] {
                    continue;
                }
                self.depth[idx] = t;
                self.ids[idx] = id;
                let p = origin + dir * t;
                let mut n = Vec3::ZERO;
                n[axis] = sign;
                let world_n = Vec3::new(c * n.x - s * n.y, s * n.x + c * n.y, n.z);
                let lit = 0.72 + 0.4 * world_n.dot(light).max(0.0);
                let base = surface(o, p, axis, id);
                let px = &mut out[idx * 3..idx * 3 + 3];
                lut.write(px, [base[0] * lit, base[1] * lit, base[2] * lit]);
            }
        }
    }

    fn labels(
        &self,
        obstacles: &[Obstacle],
        rects: &[Option<(usize, usize, usize, usize)>],
    ) -> Vec<Label> {
        let w = self.k.width as usize;
        let mut labels = Vec::new();
        for (i, rect) in rects.iter().enumerate() {
            let Some((x0, y0, x1, y1)) = *rect else {
                continue;
            };
            let id = i as u8 + 1;
            let (mut bx0, mut by0, mut bx1, mut by1, mut count) =
                (usize::MAX, usize::MAX, 0, 0, 0u32);
            for y in y0..y1 {
                for (dx, &v) in self.ids[y * w + x0..y * w + x1].iter().enumerate() {
                    if v == id {
                        let x = x0 + dx;
                        bx0 = bx0.min(x);
                        bx1 = bx1.max(x + 1);
                        by0 = by0.min(y);
                        by1 = by1.max(y + 1);
                        count += 1;
                    }
                }
            }
            if count >= MIN_LABEL_PIXELS {
                labels.push(Label {
                    obstacle: i,
                    class_id: obstacles[i].class as u32,
                    x0: bx0 as u32,
                    y0: by0 as u32,
                    x1: bx1 as u32,
                    y1: by1 as u32,
                    pixels: count,
                });
            }
        }
        labels
    }
}

fn wall_colour(paint: [f32; 3], col: &WallColumn, z: f32) -> [f32; 3] {
    if let Some((z0, z1, frame)) = col.window {
        if z >= z0 && z < z1 {
            let edge = z - z0 < 0.05 || z1 - z < 0.05;
            if frame || edge {
                return [235.0, 235.0, 232.0];
            }
            let f = ((z - z0) / (z1 - z0)).clamp(0.0, 1.0);
            return [200.0 - 60.0 * f + 40.0, 225.0 - 30.0 * f + 20.0, 255.0];
        }
    }
    if z < 0.08 {
        return [95.0, 70.0, 50.0];
    }
    let shade = col.tone * (0.9 + 0.1 * (z / 2.8).min(1.0));
    [paint[0] * shade, paint[1] * shade, paint[2] * shade]
}

/// Texture of an obstacle's face at local point `p` on the face across `axis`.
fn surface(o: &Obstacle, p: Vec3, axis: usize, id: u8) -> [f32; 3] {
    let h = o.half;
    let c = o.colour;
    match o.class {
        ObstacleClass::Box => {
            let top = axis == 2;
            let tape = p.y.abs() < 0.025 && (top || (axis == 0 && p.z > 2.0 * h.z - 0.07));
            let near_edge =
                (h.x - p.x.abs()).min(h.y - p.y.abs()) < 0.006 || (!top && 2.0 * h.z - p.z < 0.006);
            let spot = hash_unit(
                ((p.x * 50.0) as i64 as u64)
                    ^ (((p.y * 50.0) as i64 as u64) << 16)
                    ^ ((p.z * 50.0) as i64 as u64) << 32
                    ^ u64::from(id),
            );
            let grain = 0.95 + 0.08 * spot;
            if tape {
                [c[0] * 1.15, c[1] * 1.12, c[2] * 1.05]
            } else if near_edge {
                [c[0] * 0.7, c[1] * 0.7, c[2] * 0.7]
            } else {
                [c[0] * grain, c[1] * grain, c[2] * grain]
            }
        }
        ObstacleClass::Car => {
            let side = axis == 1;
            let wheel = side
                && [-0.68, 0.68]
                    .iter()
                    .any(|&wx| (p.x - wx * h.x).hypot(p.z - 0.05) < 0.05);
            if wheel {
                return [22.0, 22.0, 24.0];
            }
            if axis != 2 && p.z > 1.25 * h.z {
                return [40.0, 44.0, 52.0];
            }
            if axis == 0 && p.z > 0.6 * h.z && p.z < 1.0 * h.z && p.y.abs() > 0.6 * h.y {
                return if p.x > 0.0 {
                    [250.0, 245.0, 210.0]
                } else {
                    [230.0, 20.0, 20.0]
                };
            }
            c
        }
    }
}

/// Ray against an axis-aligned box: forward depth of the entry point, the axis crossed and the
/// outward normal's sign along it.
fn slab(o: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> Option<(f32, usize, f32)> {
    let mut t_near = f32::NEG_INFINITY;
    let mut t_far = f32::INFINITY;
    let mut axis = 0;
    let mut sign = 0.0;
    for a in 0..3 {
        if d[a].abs() < 1e-9 {
            if o[a] < lo[a] || o[a] > hi[a] {
                return None;
            }
            continue;
        }
        let inv = 1.0 / d[a];
        let (t0, t1) = ((lo[a] - o[a]) * inv, (hi[a] - o[a]) * inv);
        let (tn, tf, sn) = if t0 < t1 {
            (t0, t1, -1.0)
        } else {
            (t1, t0, 1.0)
        };
        if tn > t_near {
            t_near = tn;
            axis = a;
            sign = sn;
        }
        t_far = t_far.min(tf);
    }
    (t_near <= t_far && t_near > NEAR).then_some((t_near, axis, sign))
}

/// Screen rectangle (x0, y0, x1, y1, exclusive ends) that contains an obstacle, clipping its
/// edges at the near plane; `None` when it is wholly behind the camera or off screen.
fn screen_rect(
    k: &Intrinsics,
    pose: &CameraPose,
    o: &Obstacle,
) -> Option<(usize, usize, usize, usize)> {
    let (c, s) = (o.yaw.cos(), o.yaw.sin());
    let corners: Vec<Vec3> = (0..8)
        .map(|i| {
            let lx = if i & 1 == 0 { -o.half.x } else { o.half.x };
            let ly = if i & 2 == 0 { -o.half.y } else { o.half.y };
            let z = if i & 4 == 0 { 0.0 } else { 2.0 * o.half.z };
            let p = o.centre + Vec2::new(c * lx - s * ly, s * lx + c * ly);
            pose.to_camera(p.extend(z))
        })
        .collect();
    let mut pts: Vec<Vec2> = corners
        .iter()
        .filter(|p| p.z > NEAR)
        .map(|&p| pixel_of(k, p))
        .collect();
    for a in 0..8usize {
        for bit in [1usize, 2, 4] {
            let b = a | bit;
            if b == a {
                continue;
            }
            let (pa, pb) = (corners[a], corners[b]);
            if (pa.z > NEAR) != (pb.z > NEAR) {
                let t = (NEAR - pa.z) / (pb.z - pa.z);
                let mut q = pa.lerp(pb, t);
                q.z = NEAR * 1.0001;
                pts.push(pixel_of(k, q));
            }
        }
    }
    if pts.is_empty() {
        return None;
    }
    let (mut lo, mut hi) = (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN));
    for p in &pts {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let x0 = lo.x.floor().max(0.0) as usize;
    let y0 = lo.y.floor().max(0.0) as usize;
    let x1 = (hi.x.ceil() + 1.0).min(k.width as f32) as usize;
    let y1 = (hi.y.ceil() + 1.0).min(k.height as f32) as usize;
    (x0 < x1 && y0 < y1).then_some((x0, y0, x1, y1))
}
