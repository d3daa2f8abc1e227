//! `disk` shape: Mitsuba's analytic disk (`src/geometry/disk.rs`): a flat disk of `radius`
//! about `center` in the plane z = 0, normal +z, then placed by `transform` (any invertible
//! affine map: a non-uniform scale makes an ellipse). Intersected exactly in f64 from both
//! sides; uv = (r, φ/2π), polar about the centre, r relative to `radius`.
//!
//! | field | default | |
//! |---|---|---|
//! | `center` | `[0, 0, 0]` | before `transform` |
//! | `radius` | `1` | > 0, before `transform` |
//! | `flip_normals` | `false` | the normal (and the side an emitter lights) reversed |
//! | `material`, `transform`, `emitter` | | an emitter makes a shape light (`src/lights/shape.rs`) |
//!
//! The box holding the disk after every transform must lie within the coordinate range
//! (`crate::limits`).

use anyhow::{Result, bail};
use glam::{DMat4, DVec3, Vec3};

use super::{BuildShape, Built};
use crate::geometry::{Analytic, DiskGeom};
use crate::scene::{LoadCtx, Plan};

shape_desc! {
    /// A `[[shapes]]` entry of `type = "disk"`.
    {
        #[serde(default, skip_serializing_if = "super::is_origin")]
        pub center: [f32; 3],
        #[serde(default = "super::one", skip_serializing_if = "super::is_one")]
        pub radius: f32,
    }
}

impl BuildShape for Desc {
    fn plan(&self, plan: &mut Plan, _cx: &LoadCtx) {
        super::plan_analytic(plan, self.emitter.as_ref());
    }

    fn build(&self, cx: &LoadCtx, what: &str) -> Result<Built> {
        let c = Vec3::from(self.center);
        if !c.is_finite() {
            bail!(
                "{what}: field `center` must be finite, got {:?}",
                self.center
            );
        }
        super::positive(what, "radius", self.radius)?;
        let m = super::placement(cx, &self.transform, what)?.as_dmat4()
            * DMat4::from_translation(c.as_dvec3())
            * DMat4::from_scale(DVec3::splat(self.radius as f64));
        let Some(geom) = DiskGeom::new(m, self.flip_normals) else {
            bail!("{what}: the disk's `transform` is singular or not finite");
        };
        super::analytic(
            Analytic::Disk(geom),
            self.emitter.as_ref(),
            &self.material,
            cx,
            what,
        )
    }
}
