//! A light BVH for choosing one light per shading point (pbrt-v4's `BVHLightSampler`, after
//! Conty Estevez and Kulla 2018): each node bounds its lights' positions, power and emission
//! directions, and the traversal picks a child by its importance at the shading point, a
//! bound of power × cos / distance² (`LightBounds::importance`). Lights without bounds
//! (env maps, the constant and the directional light) are chosen beside the tree, each as
//! often as the whole tree. `pmf` walks the same path with the same arithmetic, so it is the
//! probability with which `sample` returns the light.

use glam::{Quat, Vec3};

use super::LightSampleContext;

/// A cone of directions: unit axis `w` and the cosine of its half-angle (−1: every direction).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionCone {
    pub w: Vec3,
    pub cos_theta: f32,
}

impl DirectionCone {
    pub fn entire_sphere() -> Self {
        DirectionCone {
            w: Vec3::Z,
            cos_theta: -1.0,
        }
    }

    /// The smallest cone holding both (pbrt-v4's `Union(DirectionCone, DirectionCone)`).
    pub fn union(a: Self, b: Self) -> Self {
        let (theta_a, theta_b) = (safe_acos(a.cos_theta), safe_acos(b.cos_theta));
        let theta_d = angle_between(a.w, b.w);
        if (theta_d + theta_b).min(std::f32::consts::PI) <= theta_a {
            return a;
        }
        if (theta_d + theta_a).min(std::f32::consts::PI) <= theta_b {
            return b;
        }
        let theta_o = 0.5 * (theta_a + theta_d + theta_b);
        if theta_o >= std::f32::consts::PI {
            return Self::entire_sphere();
        }
        let wr = a.w.cross(b.w);
        if wr.length_squared() < 1e-12 {
            return Self::entire_sphere();
        }
        let w = Quat::from_axis_angle(wr.normalize(), theta_o - theta_a) * a.w;
        DirectionCone {
            w: w.normalize(),
            cos_theta: theta_o.cos(),
        }
    }
}

fn unit_or_zero(n: Vec3) -> Vec3 {
    if n == Vec3::ZERO { n } else { n.normalize() }
}

fn safe_acos(x: f32) -> f32 {
    x.clamp(-1.0, 1.0).acos()
}

fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

/// Angle between unit vectors, accurate near 0 and π.
fn angle_between(a: Vec3, b: Vec3) -> f32 {
    if a.dot(b) < 0.0 {
        std::f32::consts::PI - 2.0 * (0.5 * (a + b).length()).min(1.0).asin()
    } else {
        2.0 * (0.5 * (b - a).length()).min(1.0).asin()
    }
}

/// What a light (or a node) can emit where: pbrt-v4's `LightBounds`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightBounds {
    pub min: Vec3,
    pub max: Vec3,
    /// Power (luminance, W): the importance's scale.
    pub phi: f32,
    /// Normals (or emission axes) lie within this cone of `w` ...
    pub w: Vec3,
    pub cos_theta_o: f32,
    /// ... and emission reaches at most θ_e beyond each (cos θ_e; 0 for a Lambertian surface).
    pub cos_theta_e: f32,
    /// Emits on both sides of its normals.
    pub two_sided: bool,
}

/// cos(max(0, a − b)) from sines and cosines (1 when a < b).
#[inline]
fn cos_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    if cos_a > cos_b {
        1.0
    } else {
        cos_a * cos_b + sin_a * sin_b
    }
}

/// sin(max(0, a − b)) from sines and cosines (0 when a < b).
#[inline]
fn sin_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    if cos_a > cos_b {
        0.0
    } else {
        sin_a * cos_b - cos_a * sin_b
    }
}

impl LightBounds {
    /// Bounds of a point-like omnidirectional emitter (point, goniometric) or any light of
    /// unknown orientation over a box.
    pub fn omni(min: Vec3, max: Vec3, phi: f32) -> Self {
        LightBounds {
            min,
            max,
            phi,
            w: Vec3::Z,
            cos_theta_o: -1.0,
            cos_theta_e: 0.0,
            two_sided: false,
        }
    }

    pub fn centroid(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    fn cone(&self) -> DirectionCone {
        DirectionCone {
            w: self.w,
            cos_theta: self.cos_theta_o,
        }
    }

    /// The union of two bounds (power adds; cones join).
    pub fn union(a: &Self, b: &Self) -> Self {
        if a.phi == 0.0 {
            return *b;
        }
        if b.phi == 0.0 {
            return *a;
        }
        let cone = DirectionCone::union(a.cone(), b.cone());
        LightBounds {
            min: a.min.min(b.min),
            max: a.max.max(b.max),
            phi: a.phi + b.phi,
            w: cone.w,
            cos_theta_o: cone.cos_theta,
            cos_theta_e: a.cos_theta_e.min(b.cos_theta_e),
            two_sided: a.two_sided || b.two_sided,
        }
    }

    /// An upper bound of the light's contribution at `p` (receiver normal `n`, or 0 for a
    /// point in free space), up to a common factor: pbrt-v4's `LightBounds::Importance`. It is
    /// 0 only where no emitter inside can reach p, or p cannot receive from any of them.
    pub fn importance(&self, p: Vec3, n: Vec3) -> f32 {
        Derived::of(self).importance(self, p, unit_or_zero(n))
    }
}

/// What [`LightBounds::importance`] derives from the bounds alone, computed once per node.
#[derive(Clone, Copy, Debug)]
struct Derived {
    centroid: Vec3,
    /// Half the box diagonal's length: the floor of d² (pbrt-v4's).
    half_diag: f32,
    /// The squared radius of the box's bounding sphere.
    r2: f32,
    sin_o: f32,
}

impl Derived {
    fn of(b: &LightBounds) -> Self {
        let diag = b.max - b.min;
        Derived {
            centroid: b.centroid(),
            half_diag: 0.5 * diag.length(),
            r2: 0.25 * diag.length_squared(),
            sin_o: safe_sqrt(1.0 - b.cos_theta_o * b.cos_theta_o),
        }
    }

    /// [`LightBounds::importance`] with `n` already unit (or 0).
    #[inline]
    fn importance(&self, b: &LightBounds, p: Vec3, n: Vec3) -> f32 {
        let to_p = p - self.centroid;
        let dist2 = to_p.length_squared();
        let d2 = dist2.max(self.half_diag).max(f32::MIN_POSITIVE);
        let wi = if dist2 > 0.0 { to_p.normalize() } else { b.w };
        let mut cos_w = b.w.dot(wi);
        if b.two_sided {
            cos_w = cos_w.abs();
        }
        let sin_w = safe_sqrt(1.0 - cos_w * cos_w);
        // The angle the box subtends from p: its bounding sphere's cone (all of it inside).
        let cos_b = if dist2 <= self.r2 {
            -1.0
        } else {
            safe_sqrt(1.0 - self.r2 / dist2)
        };
        let sin_b = safe_sqrt(1.0 - cos_b * cos_b);
        let cos_x = cos_sub_clamped(sin_w, cos_w, self.sin_o, b.cos_theta_o);
        let sin_x = sin_sub_clamped(sin_w, cos_w, self.sin_o, b.cos_theta_o);
        let cos_p = cos_sub_clamped(sin_x, cos_x, sin_b, cos_b);
        if cos_p <= b.cos_theta_e {
            return 0.0;
        }
        let mut imp = b.phi * cos_p / d2;
        if n != Vec3::ZERO {
            let cos_i = wi.dot(n).abs();
            let sin_i = safe_sqrt(1.0 - cos_i * cos_i);
            imp *= cos_sub_clamped(sin_i, cos_i, sin_b, cos_b);
        }
        if imp.is_finite() {
            imp.max(0.0)
        } else {
            f32::MAX
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: LightBounds,
    derived: Derived,
    /// A leaf's light, or an interior node's second child (the first is the next node).
    child_or_light: u32,
    leaf: bool,
}

/// The tree over the bounded lights, and the unbounded lights beside it.
#[derive(Clone, Debug)]
pub struct LightBvh {
    nodes: Vec<Node>,
    /// Per light: its path from the root (bit k: took the second child at depth k), or
    /// `None` for lights outside the tree.
    trails: Vec<Option<u64>>,
    /// Lights chosen beside the tree (no bounds), each with the tree's own probability.
    unbounded: Vec<usize>,
    /// The position of each light in `unbounded`, if any.
    unbounded_slot: Vec<Option<usize>>,
}

/// SAH buckets per axis (pbrt-v4's 12).
const BUCKETS: usize = 12;

/// The cost of a node with bounds `b` inside `total` when split along `dim` (pbrt-v4's
/// `EvaluateCost`): power × the solid angle of its emission × its surface area.
fn cost(b: &LightBounds, total: &LightBounds, dim: usize) -> f32 {
    use std::f32::consts::PI;
    let theta_o = safe_acos(b.cos_theta_o);
    let theta_e = safe_acos(b.cos_theta_e);
    let theta_w = (theta_o + theta_e).min(PI);
    let sin_o = safe_sqrt(1.0 - b.cos_theta_o * b.cos_theta_o);
    let m_omega = 2.0 * PI * (1.0 - b.cos_theta_o)
        + PI / 2.0
            * (2.0 * theta_w * sin_o - (theta_o - 2.0 * theta_w).cos() - 2.0 * theta_o * sin_o
                + b.cos_theta_o);
    let td = total.max - total.min;
    let kr = if td[dim] > 0.0 {
        td.max_element() / td[dim]
    } else {
        1.0
    };
    let d = b.max - b.min;
    let area = 2.0 * (d.x * d.y + d.y * d.z + d.z * d.x);
    b.phi * m_omega * kr * area
}

impl LightBvh {
    /// `bounds[i]`: light i's bounds, or `None` for a light chosen beside the tree. Bounded
    /// lights with zero power are left out (never chosen, pmf 0).
    pub fn new(bounds: &[Option<LightBounds>]) -> Self {
        let mut items: Vec<(usize, LightBounds)> = Vec::new();
        let mut unbounded = Vec::new();
        let mut unbounded_slot = vec![None; bounds.len()];
        for (i, b) in bounds.iter().enumerate() {
            match b {
                Some(b) if b.phi > 0.0 && b.phi.is_finite() => items.push((i, *b)),
                Some(_) => {}
                None => {
                    unbounded_slot[i] = Some(unbounded.len());
                    unbounded.push(i);
                }
            }
        }
        let mut bvh = LightBvh {
            nodes: Vec::with_capacity(2 * items.len()),
            trails: vec![None; bounds.len()],
            unbounded,
            unbounded_slot,
        };
        if !items.is_empty() {
            bvh.build(&mut items, 0, 0);
        }
        bvh
    }

    /// Number of tree nodes (0 without bounded lights).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Builds the subtree of `items` (depth-first, first child next); returns its node index.
    fn build(&mut self, items: &mut [(usize, LightBounds)], trail: u64, depth: u32) -> usize {
        let at = self.nodes.len();
        if items.len() == 1 {
            let (light, bounds) = items[0];
            self.trails[light] = Some(trail);
            self.nodes.push(Node {
                bounds,
                derived: Derived::of(&bounds),
                child_or_light: light as u32,
                leaf: true,
            });
            return at;
        }
        let mid = if depth >= 63 {
            items.len() / 2
        } else {
            split(items)
        };
        self.nodes.push(Node {
            bounds: items[0].1,
            derived: Derived::of(&items[0].1),
            child_or_light: 0,
            leaf: false,
        });
        let (a, b) = items.split_at_mut(mid);
        let c0 = self.build(a, trail, depth + 1);
        let c1 = self.build(b, trail | (1u64 << depth), depth + 1);
        let union = LightBounds::union(&self.nodes[c0].bounds, &self.nodes[c1].bounds);
        self.nodes[at].bounds = union;
        self.nodes[at].derived = Derived::of(&union);
        self.nodes[at].child_or_light = c1 as u32;
        at
    }

    /// Probability of choosing the tree rather than one of the unbounded lights.
    fn p_tree(&self) -> f32 {
        if self.nodes.is_empty() {
            0.0
        } else {
            1.0 / (self.unbounded.len() + 1) as f32
        }
    }

    /// The probability of the first child at `ctx`, and the second child's index. The
    /// children's importances decide; when both are 0 (their tighter bounds exclude `ctx`
    /// though their parent's did not), their powers do, so that every traversal ends in a
    /// light and the pmf sums to 1 (such a light then contributes 0).
    /// `n` is the context's normal made unit once per traversal (or 0).
    fn first_child_p(&self, at: usize, p: Vec3, n: Vec3) -> (f64, usize) {
        let c1 = self.nodes[at].child_or_light as usize;
        let (a, b) = (&self.nodes[at + 1], &self.nodes[c1]);
        let i0 = a.derived.importance(&a.bounds, p, n) as f64;
        let i1 = b.derived.importance(&b.bounds, p, n) as f64;
        let p0 = if i0 + i1 > 0.0 {
            i0 / (i0 + i1)
        } else {
            a.bounds.phi as f64 / (a.bounds.phi as f64 + b.bounds.phi as f64)
        };
        (p0, c1)
    }

    /// Chooses a light: (index, probability); `None` only without lights.
    pub fn sample(&self, ctx: &LightSampleContext, u: f32) -> Option<(usize, f32)> {
        let p_tree = self.p_tree();
        let p_inf = 1.0 - p_tree;
        if !self.unbounded.is_empty() && u < p_inf {
            let n = self.unbounded.len();
            let k = ((u / p_inf * n as f32) as usize).min(n - 1);
            return Some((self.unbounded[k], p_inf / n as f32));
        }
        if self.nodes.is_empty() {
            return None;
        }
        let mut u = ((u - p_inf) / p_tree).clamp(0.0, crate::sampling::ONE_MINUS_EPSILON) as f64;
        let mut pmf = p_tree as f64;
        let n = unit_or_zero(ctx.n);
        let mut at = 0;
        loop {
            let node = &self.nodes[at];
            if node.leaf {
                return Some((node.child_or_light as usize, pmf as f32));
            }
            let (p0, c1) = self.first_child_p(at, ctx.p, n);
            if u < p0 {
                u = (u / p0).min(1.0 - f64::EPSILON);
                pmf *= p0;
                at += 1;
            } else {
                u = ((u - p0) / (1.0 - p0)).clamp(0.0, 1.0 - f64::EPSILON);
                pmf *= 1.0 - p0;
                at = c1;
            }
        }
    }

    /// The probability that [`Self::sample`] at `ctx` returns `light`.
    pub fn pmf(&self, ctx: &LightSampleContext, light: usize) -> f32 {
        if light >= self.trails.len() {
            return 0.0;
        }
        if self.unbounded_slot[light].is_some() {
            return (1.0 - self.p_tree()) / self.unbounded.len() as f32;
        }
        let Some(mut trail) = self.trails[light] else {
            return 0.0;
        };
        let mut pmf = self.p_tree() as f64;
        let n = unit_or_zero(ctx.n);
        let mut at = 0;
        loop {
            let node = &self.nodes[at];
            if node.leaf {
                return pmf as f32;
            }
            let (p0, c1) = self.first_child_p(at, ctx.p, n);
            if trail & 1 == 0 {
                pmf *= p0;
                at += 1;
            } else {
                pmf *= 1.0 - p0;
                at = c1;
            }
            trail >>= 1;
        }
    }
}

/// Partitions `items` by the cheapest SAH bucket split and returns the split point (the
/// middle when no split separates them).
fn split(items: &mut [(usize, LightBounds)]) -> usize {
    let mut total = items[0].1;
    let (mut cmin, mut cmax) = (items[0].1.centroid(), items[0].1.centroid());
    for (_, b) in items.iter().skip(1) {
        total = LightBounds::union(&total, b);
        cmin = cmin.min(b.centroid());
        cmax = cmax.max(b.centroid());
    }
    let bucket_of = |b: &LightBounds, dim: usize| -> usize {
        let t = (b.centroid()[dim] - cmin[dim]) / (cmax[dim] - cmin[dim]);
        ((t * BUCKETS as f32) as usize).min(BUCKETS - 1)
    };
    let mut best: Option<(f32, usize, usize)> = None;
    for dim in 0..3 {
        if cmax[dim] <= cmin[dim] {
            continue;
        }
        let mut buckets: [Option<LightBounds>; BUCKETS] = [None; BUCKETS];
        for (_, b) in items.iter() {
            let k = bucket_of(b, dim);
            buckets[k] = Some(buckets[k].map_or(*b, |x| LightBounds::union(&x, b)));
        }
        let join = |bs: &[Option<LightBounds>]| {
            bs.iter()
                .flatten()
                .fold(None, |acc: Option<LightBounds>, b| {
                    Some(acc.map_or(*b, |a| LightBounds::union(&a, b)))
                })
        };
        for k in 0..BUCKETS - 1 {
            let c = [join(&buckets[..=k]), join(&buckets[k + 1..])]
                .iter()
                .map(|b| b.map_or(0.0, |b| cost(&b, &total, dim)))
                .sum::<f32>();
            if c.is_finite() && best.is_none_or(|(bc, _, _)| c < bc) {
                best = Some((c, dim, k));
            }
        }
    }
    let Some((_, dim, k)) = best else {
        return items.len() / 2;
    };
    // Stable partition: bucket ≤ k first (keeps the build deterministic).
    let (mut left, right): (Vec<_>, Vec<_>) = items
        .iter()
        .copied()
        .partition(|(_, b)| bucket_of(b, dim) <= k);
    let mid = left.len();
    left.extend(right);
    items.copy_from_slice(&left);
    if mid == 0 || mid == items.len() {
        items.len() / 2
    } else {
        mid
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cone_union_holds_both() {
        let a = DirectionCone {
            w: Vec3::Z,
            cos_theta: 0.9,
        };
        let b = DirectionCone {
            w: Vec3::X,
            cos_theta: 0.95,
        };
        let u = DirectionCone::union(a, b);
        for c in [a, b] {
            // The union's half-angle covers each cone's axis plus its own half-angle.
            let need = angle_between(u.w, c.w) + safe_acos(c.cos_theta);
            assert!(need <= safe_acos(u.cos_theta) + 1e-4, "{u:?} misses {c:?}");
        }
        let opposite = DirectionCone::union(
            a,
            DirectionCone {
                w: -Vec3::Z,
                cos_theta: 0.9,
            },
        );
        assert_eq!(
            opposite.cos_theta, -1.0,
            "opposite cones join into the whole sphere"
        );
    }
}
