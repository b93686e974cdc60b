//! The car's forward camera: a pinhole with a Logitech C930e's field of view, mounted level on
//! the car with its principal point shifted up (a tilt-shift view), so verticals stay vertical
//! and the horizon sits in the upper part of the frame like on the paper's car.

use glam::{Vec2, Vec3};

/// Diagonal field of view of the C930e (degrees).
pub const C930E_DIAGONAL_FOV_DEG: f32 = 78.0;
/// Height of the lens above the floor (metres).
pub const MOUNT_HEIGHT: f32 = 0.17;
/// Lens position ahead of the rear axle (metres).
pub const MOUNT_FORWARD: f32 = 0.22;
/// Nearest depth the camera sees (metres).
pub const NEAR: f32 = 0.03;

/// Pixel geometry of a camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Focal length in pixels.
    pub f: f32,
    /// Principal point column.
    pub cx: f32,
    /// Principal point row (the horizon of a level camera).
    pub cy: f32,
}

impl Intrinsics {
    /// A C930e-like lens at the given resolution, horizon at 36% of the height.
    pub fn c930e(width: u32, height: u32) -> Self {
        let half_diag = ((width as f32).powi(2) + (height as f32).powi(2)).sqrt() / 2.0;
        let f = half_diag / (C930E_DIAGONAL_FOV_DEG.to_radians() / 2.0).tan();
        Self {
            width,
            height,
            f,
            cx: width as f32 / 2.0,
            cy: height as f32 * 0.36,
        }
    }
}

/// Where the camera is and which way it looks (level, so a position and a heading).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    /// Lens position on the floor plane.
    pub pos: Vec2,
    /// Heading (radians).
    pub yaw: f32,
    /// Lens height (metres).
    pub height: f32,
}

impl CameraPose {
    /// The camera of a car whose rear axle is at `pos` heading `yaw`.
    pub fn on_car(pos: Vec2, yaw: f32) -> Self {
        Self {
            pos: pos + Vec2::from_angle(yaw) * MOUNT_FORWARD,
            yaw,
            height: MOUNT_HEIGHT,
        }
    }

    /// Unit forward direction on the floor.
    pub fn forward(&self) -> Vec2 {
        Vec2::from_angle(self.yaw)
    }

    /// Unit direction to the camera's right on the floor.
    pub fn right(&self) -> Vec2 {
        -self.forward().perp()
    }

    /// Camera coordinates of a world point: (right, up, forward depth).
    pub fn to_camera(&self, p: Vec3) -> Vec3 {
        let d = p.truncate() - self.pos;
        Vec3::new(
            d.dot(self.right()),
            p.z - self.height,
            d.dot(self.forward()),
        )
    }

    /// Pixel of a world point, or `None` behind the camera.
    pub fn project(&self, k: &Intrinsics, p: Vec3) -> Option<Vec2> {
        let c = self.to_camera(p);
        (c.z > NEAR).then(|| pixel_of(k, c))
    }
}

/// Pixel of a point in camera coordinates (must be in front of the camera).
pub fn pixel_of(k: &Intrinsics, c: Vec3) -> Vec2 {
    Vec2::new(k.cx + k.f * c.x / c.z, k.cy - k.f * c.y / c.z)
}
