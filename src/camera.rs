//! Pinhole perspective camera: look-at frame, vertical field of view, film resolution.

use glam::Vec3;

use crate::geometry::Ray;

#[derive(Clone, Debug)]
pub struct Camera {
    pub origin: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    tan_half_fov: f32,
    pub width: u32,
    pub height: u32,
    /// Near and far clip distances along the view axis (Mitsuba's `near_clip`/`far_clip`);
    /// `None`: rays start at the eye and are unbounded.
    clip: Option<(f32, f32)>,
}

impl Camera {
    /// `fov_deg` is the vertical field of view in degrees.
    pub fn look_at(from: Vec3, to: Vec3, up: Vec3, fov_deg: f32, width: u32, height: u32) -> Self {
        let forward = (to - from).normalize();
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        debug_assert!(
            forward.is_finite() && right.is_finite(),
            "degenerate look-at frame"
        );
        Camera {
            origin: from,
            forward,
            right,
            up,
            tan_half_fov: (fov_deg.to_radians() * 0.5).tan(),
            width,
            height,
            clip: None,
        }
    }

    /// Clips rays to `near..far` measured along the view axis, as Mitsuba's perspective
    /// camera does (the ray starts on the near plane).
    pub fn set_clip(&mut self, near: f32, far: f32) {
        self.clip = Some((near, far));
    }

    /// Ray through film position (`x`, `y`) in pixels, (0, 0) at the top-left corner.
    pub fn generate_ray(&self, x: f32, y: f32) -> Ray {
        let aspect = self.width as f32 / self.height as f32;
        let sx = (2.0 * x / self.width as f32 - 1.0) * self.tan_half_fov * aspect;
        let sy = (1.0 - 2.0 * y / self.height as f32) * self.tan_half_fov;
        let d = (self.forward + self.right * sx + self.up * sy).normalize();
        match self.clip {
            None => Ray::new(self.origin, d),
            Some((near, far)) => {
                let inv_z = 1.0 / d.dot(self.forward);
                Ray::segment(self.origin + d * (near * inv_z), d, (far - near) * inv_z)
            }
        }
    }
}
