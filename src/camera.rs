//! Cameras on a look-at frame with a film resolution: the pinhole perspective camera
//! (vertical field of view, optional principal-point shift), the thin-lens camera (Mitsuba's
//! `thinlens`: a disk aperture and a focus plane) and the orthographic one (Mitsuba's
//! `orthographic`: parallel rays from a scaled film plane).
//!
//! A thin-lens ray takes its aperture point from the sampler's lens entry
//! ([`crate::sampling::Sampler::lens_2d`]), a fixed dimension apart from the path's, so the
//! rest of the path draws the same numbers with or without a lens.

use anyhow::{Result, bail};
use glam::{Vec2, Vec3};

use crate::geometry::Ray;
use crate::sampling::warp::concentric_disk;

/// How film positions become rays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Pinhole at the eye.
    Perspective,
    /// Mitsuba's `thinlens`: rays leave a disk of `radius` around the eye (in the film plane)
    /// and pass through the pinhole ray's point on the plane at `focus` along the view axis.
    ThinLens { radius: f32, focus: f32 },
    /// Mitsuba's `orthographic`: rays along the view from the film plane, which spans
    /// `half.x` to either side of the eye and `half.y` above and below it.
    Orthographic { half: Vec2 },
}

#[derive(Clone, Debug)]
pub struct Camera {
    pub origin: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    tan_half_fov: f32,
    /// Principal-point offset in film widths and heights (Mitsuba's
    /// `principal_point_offset_x`/`_y`): the view moves right and down by this much.
    shift: Vec2,
    projection: Projection,
    pub width: u32,
    pub height: u32,
    /// Near and far clip distances along the view axis (Mitsuba's `near_clip`/`far_clip`);
    /// `None`: rays start at the eye and are unbounded.
    clip: Option<(f32, f32)>,
}

impl Camera {
    /// `fov_deg` is the vertical field of view in degrees. The frame must not be degenerate
    /// (see [`Camera::checked`], which every scene goes through).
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
            shift: Vec2::ZERO,
            projection: Projection::Perspective,
            width,
            height,
            clip: None,
        }
    }

    /// Sets the projection (checked by the scene loader: a thin lens has radius ≥ 0 and
    /// focus > 0, an orthographic view positive, finite half-extents).
    pub fn set_projection(&mut self, p: Projection) {
        self.projection = p;
    }

    /// Sets the principal-point offset (film widths, film heights).
    pub fn set_shift(&mut self, shift: Vec2) {
        self.shift = shift;
    }

    pub fn projection(&self) -> Projection {
        self.projection
    }

    /// Whether rays need a lens sample (a thin lens of nonzero radius).
    pub fn has_lens(&self) -> bool {
        matches!(self.projection, Projection::ThinLens { radius, .. } if radius > 0.0)
    }

    /// Clips rays to `near..far` measured along the view axis, as Mitsuba's perspective
    /// camera does (the ray starts on the near plane).
    pub fn set_clip(&mut self, near: f32, far: f32) {
        self.clip = Some((near, far));
    }

    /// A look-at camera whose frame is checked: `from` and `to` must differ (in f32, after
    /// normalisation), and `up` must be nonzero and not parallel to the view. `up = None` is
    /// the default +Y; when that one is parallel to the view (a camera straight above or
    /// below `to`), +Z (or −Z) is taken instead and the returned note says so. A degenerate
    /// frame the user wrote is an error naming the field.
    pub fn checked(
        from: Vec3,
        to: Vec3,
        up: Option<Vec3>,
        fov_deg: f32,
        width: u32,
        height: u32,
    ) -> Result<(Self, Option<String>)> {
        crate::limits::check_point("camera.from", from)?;
        crate::limits::check_point("camera.to", to)?;
        let forward = (to - from).normalize_or_zero();
        if forward == Vec3::ZERO || !forward.is_finite() {
            bail!(
                "fields `camera.from` and `camera.to` are the same point ({from:?}): the camera has no view direction"
            );
        }
        let parallel = |u: Vec3| {
            let r = forward.cross(u.normalize_or_zero());
            !(r.is_finite() && r.length() > 1e-4)
        };
        let (up, note) = match up {
            Some(u) if !u.is_finite() || u.length_squared() == 0.0 => {
                bail!("field `camera.up` is {u:?}: it must be a nonzero direction")
            }
            Some(u) if parallel(u) => bail!(
                "field `camera.up` ({u:?}) is parallel to the view direction {forward:?}: the image has no defined orientation; give an `up` across the view"
            ),
            Some(u) => (u, None),
            None if parallel(Vec3::Y) => {
                let z = if forward.y < 0.0 { -Vec3::Z } else { Vec3::Z };
                (
                    z,
                    Some(format!(
                        "camera: the default up (+Y) is parallel to the view direction {forward:?}; using up = {z:?} (set `camera.up` to choose)"
                    )),
                )
            }
            None => (Vec3::Y, None),
        };
        let cam = Self::look_at(from, to, up, fov_deg, width, height);
        if !(cam.forward.is_finite() && cam.right.is_finite() && cam.up.is_finite()) {
            bail!("the camera frame from {from:?} to {to:?} with up {up:?} is degenerate");
        }
        Ok((cam, note))
    }

    /// Ray through film position (`x`, `y`) in pixels, (0, 0) at the top-left corner; a thin
    /// lens takes the centre of its aperture (the pinhole ray).
    pub fn generate_ray(&self, x: f32, y: f32) -> Ray {
        self.sample_ray(x, y, Vec2::splat(0.5))
    }

    /// Ray through film position (`x`, `y`) with aperture sample `lens` ∈ [0, 1)², which only a
    /// thin lens uses (concentric map onto its disk, as Mitsuba's).
    pub fn sample_ray(&self, x: f32, y: f32, lens: Vec2) -> Ray {
        let (w, h) = (self.width as f32, self.height as f32);
        // Film coordinates in [−1, 1] (right, up); the shift is zero unless set, which leaves
        // these expressions exactly the unshifted ones.
        let fx = 2.0 * (x + self.shift.x * w) / w - 1.0;
        let fy = 1.0 - 2.0 * (y + self.shift.y * h) / h;
        match self.projection {
            Projection::Perspective => self.clipped(self.origin, self.pinhole(fx, fy).normalize()),
            Projection::ThinLens { radius, focus } => {
                // Mitsuba's camera x axis points to the image's left.
                let a = concentric_disk(lens) * radius;
                let off = self.up * a.y - self.right * a.x;
                // (focus · p − off) / focus: for radius 0 exactly the pinhole direction.
                let d = (self.pinhole(fx, fy) - off / focus).normalize();
                self.clipped(self.origin + off, d)
            }
            Projection::Orthographic { half } => {
                let o = self.origin + self.right * (fx * half.x) + self.up * (fy * half.y);
                match self.clip {
                    None => Ray::new(o, self.forward),
                    Some((near, far)) => {
                        Ray::segment(o + self.forward * near, self.forward, far - near)
                    }
                }
            }
        }
    }

    /// The unnormalised pinhole direction through film coordinates (`fx`, `fy`): one unit
    /// along the view axis.
    fn pinhole(&self, fx: f32, fy: f32) -> Vec3 {
        let aspect = self.width as f32 / self.height as f32;
        let sx = fx * self.tan_half_fov * aspect;
        let sy = fy * self.tan_half_fov;
        self.forward + self.right * sx + self.up * sy
    }

    /// A ray from `o` along unit `d`, clipped to the near and far planes along the view axis
    /// when the camera has them (the ray starts on the near plane).
    fn clipped(&self, o: Vec3, d: Vec3) -> Ray {
        match self.clip {
            None => Ray::new(o, d),
            Some((near, far)) => {
                let inv_z = 1.0 / d.dot(self.forward);
                Ray::segment(o + d * (near * inv_z), d, (far - near) * inv_z)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam(p: Projection, shift: Vec2, clip: Option<(f32, f32)>) -> Camera {
        let from = Vec3::new(0.3, 1.2, 4.0);
        let mut c = Camera::look_at(from, Vec3::new(-0.2, 0.1, 0.0), Vec3::Y, 35.0, 32, 24);
        c.set_projection(p);
        c.set_shift(shift);
        if let Some((n, f)) = clip {
            c.set_clip(n, f);
        }
        c
    }

    /// A fixed spread of film positions and lens samples.
    fn samples() -> Vec<(f32, f32, Vec2)> {
        let mut out = Vec::new();
        for i in 0..7 {
            for j in 0..5 {
                let lens = Vec2::new(
                    (i as f32 * 0.37 + 0.05) % 1.0,
                    (j as f32 * 0.61 + 0.13) % 1.0,
                );
                out.push((i as f32 * 32.0 / 6.0, j as f32 * 6.0, lens));
            }
        }
        out
    }

    #[test]
    fn orthographic_rays_are_parallel_and_span_the_scaled_view() {
        let half = Vec2::new(2.2, 1.8 * 24.0 / 32.0);
        let c = cam(Projection::Orthographic { half }, Vec2::ZERO, None);
        for (x, y, lens) in samples() {
            let r = c.sample_ray(x, y, lens);
            assert_eq!(r.d, c.forward, "parallel to the view");
            // The origin lies on the film plane through `from`, at the film position.
            let o = r.o - c.origin;
            assert!(o.dot(c.forward).abs() < 1e-5);
            let want = Vec2::new(
                (2.0 * x / 32.0 - 1.0) * half.x,
                (1.0 - 2.0 * y / 24.0) * half.y,
            );
            let got = Vec2::new(o.dot(c.right), o.dot(c.up));
            assert!((got - want).length() < 1e-5, "{got:?} vs {want:?}");
        }
        // The corners are the view's extent: 2·half across and up.
        let a = c.generate_ray(0.0, 0.0).o;
        let b = c.generate_ray(32.0, 24.0).o;
        assert!(((b - a).dot(c.right) - 2.0 * half.x).abs() < 1e-5);
        assert!(((a - b).dot(c.up) - 2.0 * half.y).abs() < 1e-5);
        // Clipped: the ray starts `near` along the view and runs `far − near`.
        let k = cam(
            Projection::Orthographic { half },
            Vec2::ZERO,
            Some((0.3, 7.2)),
        );
        let (r0, r1) = (c.generate_ray(5.0, 7.0), k.generate_ray(5.0, 7.0));
        assert!((r1.o - (r0.o + c.forward * 0.3)).length() < 1e-5);
        assert!((r1.tmax - 6.9).abs() < 1e-5);
    }

    #[test]
    fn thin_lens_rays_meet_the_pinhole_ray_on_the_focus_plane() {
        let focus = 3.2;
        for clip in [None, Some((0.3, 60.0))] {
            let pin = cam(Projection::Perspective, Vec2::ZERO, clip);
            let lens = cam(
                Projection::ThinLens {
                    radius: 0.12,
                    focus,
                },
                Vec2::ZERO,
                clip,
            );
            let mut spread = 0.0f32;
            for (x, y, u) in samples() {
                let p = pin.generate_ray(x, y);
                let f = pin.origin + p.d * (focus / p.d.dot(pin.forward));
                let r = lens.sample_ray(x, y, u);
                // The ray's point on the focus plane (distance `focus` along the view).
                let t = (focus - (r.o - lens.origin).dot(lens.forward)) / r.d.dot(lens.forward);
                assert!((r.o + r.d * t - f).length() < 2e-5, "{x} {y} {u:?}");
                // It left the aperture disk (in the plane of the eye, before the near clip).
                let back = clip.map_or(0.0, |(n, _)| n / r.d.dot(lens.forward));
                let a = r.o - r.d * back - lens.origin;
                assert!(a.dot(lens.forward).abs() < 1e-5 && a.length() <= 0.12 + 1e-5);
                spread = spread.max(a.length());
            }
            assert!(
                spread > 0.08,
                "the lens samples cover the aperture: {spread}"
            );
        }
    }

    #[test]
    fn a_zero_aperture_is_the_perspective_camera_bit_for_bit() {
        for clip in [None, Some((0.01, 1e4))] {
            for shift in [Vec2::ZERO, Vec2::new(0.18, -0.12)] {
                let pin = cam(Projection::Perspective, shift, clip);
                let zero = cam(
                    Projection::ThinLens {
                        radius: 0.0,
                        focus: 2.0,
                    },
                    shift,
                    clip,
                );
                for (x, y, u) in samples() {
                    assert_eq!(pin.generate_ray(x, y), zero.sample_ray(x, y, u));
                }
            }
        }
    }

    /// Mitsuba's perspective `sample_ray` with a principal point: the near-plane point of
    /// position sample (u + ppx, v + ppy) in its camera frame (x to the image's left, y up,
    /// z forward), with fov_x = 2·atan(tan(fov_y/2)·aspect).
    #[test]
    fn principal_point_offsets_shift_the_view_as_mitsuba_does() {
        let shift = Vec2::new(0.18, -0.12);
        let c = cam(Projection::Perspective, shift, None);
        let plain = cam(Projection::Perspective, Vec2::ZERO, None);
        let aspect = 32.0 / 24.0;
        let tan_x = (35f32.to_radians() * 0.5).tan() * aspect;
        for (x, y, _) in samples() {
            let (u, v) = (x / 32.0 + shift.x, y / 24.0 + shift.y);
            let m = Vec3::new(
                (1.0 - 2.0 * u) * tan_x,
                (1.0 - 2.0 * v) * tan_x / aspect,
                1.0,
            );
            let want = (-c.right * m.x + c.up * m.y + c.forward * m.z).normalize();
            let got = c.generate_ray(x, y).d;
            assert!((got - want).length() < 1e-5, "{got:?} vs {want:?}");
            // The same as the unshifted camera at the shifted pixel, bit for bit.
            assert_eq!(
                got,
                plain.generate_ray(x + shift.x * 32.0, y + shift.y * 24.0).d
            );
        }
        // +x moves the view right, −y moves it up.
        let centre = c.generate_ray(16.0, 12.0).d;
        assert!(centre.dot(c.right) > 0.0 && centre.dot(c.up) > 0.0);
    }

    #[test]
    fn a_top_down_camera_with_the_default_up_gets_another_up_and_a_note() {
        for from in [Vec3::new(0.0, 5.0, 0.0), Vec3::new(0.0, -5.0, 0.0)] {
            let (cam, note) = Camera::checked(from, Vec3::ZERO, None, 40.0, 8, 8).unwrap();
            assert!(note.unwrap().contains("default up"));
            let r = cam.generate_ray(4.0, 4.0);
            assert!(r.d.is_finite() && (r.d - (-from.normalize())).length() < 1e-5);
        }
        let (_, note) = Camera::checked(Vec3::Z, Vec3::ZERO, None, 40.0, 8, 8).unwrap();
        assert!(note.is_none());
    }

    #[test]
    fn degenerate_frames_the_user_wrote_are_refused() {
        let cases = [
            (Vec3::ONE, Vec3::ONE, None, "same point"),
            (Vec3::Y, Vec3::ZERO, Some(Vec3::Y), "parallel"),
            (
                Vec3::Z,
                Vec3::ZERO,
                Some(Vec3::new(0.0, 0.0, -3.0)),
                "parallel",
            ),
            (Vec3::Z, Vec3::ZERO, Some(Vec3::ZERO), "nonzero"),
            (Vec3::new(0.0, 0.0, 2e19), Vec3::ZERO, None, "within"),
            (Vec3::splat(1e7), Vec3::splat(1e7 + 0.1), None, "same point"),
        ];
        for (from, to, up, what) in cases {
            let e = Camera::checked(from, to, up, 40.0, 8, 8).err().unwrap();
            assert!(format!("{e}").contains(what), "{from:?} {to:?} {up:?}: {e}");
        }
    }
}
