//! `cylinder` shape: Mitsuba's analytic open cylinder (`src/geometry/cylinder.rs`): the tube
//! of `radius` around the segment from `p0` to `p1`, without end caps, then placed by
//! `transform`. Intersected exactly in f64 from both sides; normals point outwards
//! (`flip_normals`: inwards); uv = (φ/2π, height along the axis relative to its length), φ in
//! Mitsuba's frame of the axis.
//!
//! | field | default | |
//! |---|---|---|
//! | `p0` | `[0, 0, 0]` | start of the axis, before `transform` |
//! | `p1` | `[0, 0, 1]` | end of the axis (≠ `p0`), before `transform` |
//! | `radius` | `1` | > 0, before `transform` |
//! | `flip_normals` | `false` | normals (and the side an emitter lights) inwards |
//! | `material`, `transform`, `emitter` | | an emitter makes a shape light (`src/lights/shape.rs`) |
//!
//! `transform` may rotate, translate and scale, but not shear, mirror or scale the cross
//! section unevenly (it must stay a circle perpendicular to the axis: Mitsuba warns about
//! these and renders them wrongly). The box holding the cylinder after every transform must
//! lie within the coordinate range (`crate::limits`).

use anyhow::{Result, bail};
use glam::Vec3;

use super::{BuildShape, Built};
use crate::geometry::{Analytic, CylinderGeom, unit_tube};
use crate::scene::{LoadCtx, Plan};

shape_desc! {
    /// A `[[shapes]]` entry of `type = "cylinder"`.
    {
        #[serde(default, skip_serializing_if = "super::is_origin")]
        pub p0: [f32; 3],
        #[serde(default = "default_p1", skip_serializing_if = "is_default_p1")]
        pub p1: [f32; 3],
        #[serde(default = "super::one", skip_serializing_if = "super::is_one")]
        pub radius: f32,
    }
}

fn default_p1() -> [f32; 3] {
    [0.0, 0.0, 1.0]
}

fn is_default_p1(p: &[f32; 3]) -> bool {
    *p == default_p1()
}

impl BuildShape for Desc {
    fn plan(&self, plan: &mut Plan, _cx: &LoadCtx) {
        super::plan_analytic(plan, self.emitter.as_ref());
    }

    fn build(&self, cx: &LoadCtx, what: &str) -> Result<Built> {
        let (p0, p1) = (Vec3::from(self.p0), Vec3::from(self.p1));
        for (field, p) in [("p0", p0), ("p1", p1)] {
            if !p.is_finite() {
                bail!("{what}: field `{field}` must be finite, got {p:?}");
            }
        }
        let len = (p1.as_dvec3() - p0.as_dvec3()).length();
        if !(len.is_finite() && len > 0.0 && ((p1 - p0) / len as f32).is_finite()) {
            bail!("{what}: fields `p0` {p0:?} and `p1` {p1:?} must differ (the cylinder's axis)");
        }
        super::positive(what, "radius", self.radius)?;
        let m = super::placement(cx, &self.transform, what)?.as_dmat4()
            * unit_tube(p0.as_dvec3(), p1.as_dvec3(), self.radius as f64);
        let geom = CylinderGeom::new(m, self.flip_normals)
            .map_err(|e| anyhow::anyhow!("{what}: the cylinder's `transform`: {e}"))?;
        super::analytic(
            Analytic::Cylinder(geom),
            self.emitter.as_ref(),
            &self.material,
            cx,
            what,
        )
    }
}
