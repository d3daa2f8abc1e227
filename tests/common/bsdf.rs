//! Material test helpers: incident directions, each sample's own uniforms, and a material's
//! samples drawn from them.

use glam::{Vec2, Vec3};
use luz::materials::{BsdfSample, Material, ShadingPoint};
use luz::sampling::SampleStream;

/// Incident direction at polar angle θ (degrees) and azimuth `phi` (radians).
pub fn wo_at(theta_deg: f32, phi: f32) -> Vec3 {
    let t = theta_deg.to_radians();
    Vec3::new(t.sin() * phi.cos(), t.sin() * phi.sin(), t.cos()).normalize()
}

/// The i-th sample's uniforms (lobe choice, 2-D direction) from its own stream.
pub fn us(seed: u64, i: usize) -> (f32, Vec2) {
    let mut s = SampleStream::new(seed, 0, 0, i as u32);
    let ul = s.next_f32();
    (ul, s.next_2d())
}

/// `n` samples of `m` for `wo` at `sp`.
pub fn draw(
    m: &Material,
    wo: Vec3,
    sp: &ShadingPoint,
    seed: u64,
    n: usize,
) -> impl Iterator<Item = Option<BsdfSample>> {
    let sp = *sp;
    (0..n).map(move |i| {
        let (ul, u) = us(seed, i);
        m.sample(wo, &sp, ul, u)
    })
}
