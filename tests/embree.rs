//! Embree wrapper: analytic hits (spheres, disks, cylinders), misses, occlusion agreeing with
//! intersection, and the platform pitfalls (ray masks, tfar start and segment ends, geometry
//! ids).

use std::sync::Arc;

use glam::Vec3;
use luz::accel::embree::{BuildOptions, Device, SceneBuilder};
use luz::geometry::Ray;
use luz::geometry::{SphereGeom, TriangleBuffers};

fn scene_with(sphere: SphereGeom, tri: [[f32; 3]; 3]) -> luz::accel::embree::Scene {
    let mut b = SceneBuilder::new(Device::new().unwrap(), BuildOptions::default()).unwrap();
    assert_eq!(b.add_sphere(sphere).unwrap(), 0);
    let mesh = TriangleBuffers::new(tri.to_vec(), vec![[0, 1, 2]]).unwrap();
    assert_eq!(b.add_triangles(Arc::new(mesh)).unwrap(), 1);
    b.commit().unwrap()
}

fn rel(a: f32, b: f32) -> f32 {
    (a - b).abs() / b.abs().max(1e-30)
}

const UNIT: SphereGeom = SphereGeom {
    center: Vec3::ZERO,
    radius: 1.0,
};
const TRI: [[f32; 3]; 3] = [[-1.0, -1.0, 5.0], [1.0, -1.0, 5.0], [0.0, 1.0, 5.0]];

#[test]
fn sphere_hit_has_the_analytic_distance() {
    let s = scene_with(UNIT, TRI);
    let cases = [
        (Vec3::new(0.0, 0.0, -3.0), Vec3::Z, 2.0),
        (
            Vec3::new(0.3, 0.2, -10.0),
            Vec3::Z,
            10.0 - (1.0f32 - 0.13).sqrt(),
        ),
        // From inside: the exit point.
        (Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0).normalize(), 1.0),
    ];
    for (o, d, t) in cases {
        let hit = s.intersect(&Ray::new(o, d)).expect("hit");
        assert_eq!(hit.geom_id, 0);
        assert!(rel(hit.t, t) < 1e-5, "t = {} expected {t}", hit.t);
        let n = (o + d * hit.t).normalize();
        assert!(hit.ng.normalize().dot(n) > 0.99999);
    }
}

#[test]
fn triangle_hit_has_the_analytic_distance_and_barycentrics() {
    let s = scene_with(
        SphereGeom {
            center: Vec3::new(0.0, 0.0, -50.0),
            ..UNIT
        },
        TRI,
    );
    let o = Vec3::new(0.25, -0.5, 0.0);
    let hit = s.intersect(&Ray::new(o, Vec3::Z)).expect("hit");
    assert_eq!(hit.geom_id, 1);
    assert_eq!(hit.prim_id, 0);
    assert!(rel(hit.t, 5.0) < 1e-5);
    // p = a + u (b − a) + v (c − a)
    let p = Vec3::from(TRI[0]) * (1.0 - hit.u - hit.v)
        + Vec3::from(TRI[1]) * hit.u
        + Vec3::from(TRI[2]) * hit.v;
    assert!((p - (o + Vec3::Z * 5.0)).length() < 1e-5);
}

#[test]
fn a_miss_is_a_miss_and_occlusion_agrees_with_intersection() {
    let s = scene_with(UNIT, TRI);
    let mut rng = 0x1234_5678_u64;
    let mut next = || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((rng >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    };
    let mut hits = 0;
    for _ in 0..20_000 {
        let o = Vec3::new(next() * 3.0, next() * 3.0, next() * 3.0 - 4.0);
        let aim = Vec3::new(next(), next(), next() * 0.5 + 2.0) * 1.5;
        let d = (aim - o).normalize();
        let ray = Ray::new(o, d);
        let hit = s.intersect(&ray);
        assert_eq!(hit.is_some(), s.occluded(&ray), "ray {ray:?}");
        if let Some(h) = hit {
            hits += 1;
            // A segment that ends just before the hit sees nothing.
            let short = Ray {
                tmax: h.t * 0.999,
                ..ray
            };
            assert!(s.intersect(&short).is_none() && !s.occluded(&short));
        }
    }
    assert!(
        hits > 1000,
        "only {hits} hits: the test is not exercising hits"
    );
    assert!(
        s.intersect(&Ray::new(Vec3::new(0.0, 5.0, 0.0), Vec3::Y))
            .is_none()
    );
}

#[test]
fn rays_start_at_tmin_and_segments_are_respected() {
    let s = scene_with(UNIT, TRI);
    let o = Vec3::new(0.0, 0.0, -3.0);
    // tnear past the sphere's front face: the back face (t = 4) is the first hit.
    let ray = Ray {
        o,
        d: Vec3::Z,
        tmin: 2.5,
        tmax: f32::INFINITY,
    };
    assert!(rel(s.intersect(&ray).unwrap().t, 4.0) < 1e-5);
    // Past the sphere altogether: the triangle at z = 5 (t = 8).
    let ray = Ray { tmin: 4.5, ..ray };
    let hit = s.intersect(&ray).unwrap();
    assert_eq!(hit.geom_id, 1);
    assert!(rel(hit.t, 8.0) < 1e-5);
    // Unnormalised direction: t is in units of |d|.
    let ray = Ray::new(o, Vec3::Z * 2.0);
    assert!(rel(s.intersect(&ray).unwrap().t, 1.0) < 1e-5);
}

#[test]
fn bad_indices_are_an_error_not_a_crash() {
    let err = TriangleBuffers::new(vec![[0.0; 3]; 3], vec![[0, 1, 3]])
        .err()
        .unwrap();
    assert!(err.to_string().contains("vertex 3"), "{err}");
}

#[test]
fn tiny_far_sphere_keeps_its_precision() {
    // r/d = 1e-7: an f32 quadratic would lose the root; the f64 routine does not.
    let far_tri = TRI.map(|v| [v[0] + 10.0, v[1], v[2]]);
    let s = scene_with(
        SphereGeom {
            center: Vec3::new(0.0, 0.0, 1000.0),
            radius: 1e-4,
        },
        far_tri,
    );
    let ray = Ray::new(Vec3::new(0.0, 0.0, -1.0), Vec3::Z);
    let hit = s.intersect(&ray).expect("tiny sphere hit");
    assert_eq!(hit.geom_id, 0);
    assert!(rel(hit.t, 1001.0 - 1e-4) < 1e-6);
}

/// A disk and a cylinder as Embree user geometry: the nearest of them along each ray, at its
/// analytic distance, through the bounds callback (a far disk too), and occlusion agreeing.
#[test]
fn disk_and_cylinder_hits_have_the_analytic_distance() {
    use glam::{DMat4, DVec3};
    use luz::geometry::{Analytic, CylinderGeom, DiskGeom, unit_tube};
    let disk = DiskGeom::new(
        DMat4::from_translation(DVec3::new(0.0, 0.0, 3.0)) * DMat4::from_scale(DVec3::splat(0.5)),
        false,
    )
    .unwrap();
    let tube = unit_tube(DVec3::new(2.0, -1.0, 0.0), DVec3::new(2.0, 1.0, 0.0), 0.25);
    let tube = CylinderGeom::new(tube, false).unwrap();
    let far = DMat4::from_translation(DVec3::new(1e5, 0.0, 0.0)) * DMat4::from_rotation_y(1.0);
    let far = DiskGeom::new(far, true).unwrap();
    let mut b = SceneBuilder::new(Device::new().unwrap(), BuildOptions::default()).unwrap();
    for g in [
        Analytic::Disk(disk),
        Analytic::Cylinder(tube),
        Analytic::Disk(far),
    ] {
        b.add_analytic(g).unwrap();
    }
    let s = b.commit().unwrap();
    let n = DVec3::new(1f64.sin(), 0.0, 1f64.cos());
    let far_o = (DVec3::new(1e5, 0.0, 0.0) + 10.0 * n).as_vec3();
    let far_d = -n.as_vec3();
    let far_t = (far_o.as_dvec3() - DVec3::new(1e5, 0.0, 0.0)).dot(n) / -far_d.as_dvec3().dot(n);
    let cases = [
        // Down onto the disk from above, from below (two-sided), and past its rim.
        (Vec3::new(0.1, 0.2, 5.0), -Vec3::Z, Some((0, 2.0))),
        (Vec3::new(0.1, 0.2, 0.0), Vec3::Z, Some((0, 3.0))),
        (Vec3::new(0.6, 0.0, 5.0), -Vec3::Z, None),
        // Across the tube: its near wall, then from inside its far wall.
        (Vec3::new(0.0, 0.5, 0.0), Vec3::X, Some((1, 1.75))),
        (Vec3::new(2.0, 0.5, 0.0), Vec3::X, Some((1, 0.25))),
        // Along the far disk's normal from about 10 units away: the plane's distance from
        // the f32 origin (x ≈ 1e5 is rounded by up to 0.004), in f64.
        (far_o, far_d, Some((2, far_t as f32))),
    ];
    for (o, d, want) in cases {
        let hit = s.intersect(&Ray::new(o, d));
        assert_eq!(s.occluded(&Ray::new(o, d)), want.is_some(), "{o} {d}");
        match (hit, want) {
            (None, None) => {}
            (Some(h), Some((id, t))) => {
                assert_eq!(h.geom_id, id);
                assert!(rel(h.t, t) < 1e-6, "t = {} expected {t}", h.t);
            }
            (h, w) => panic!("{o} {d}: hit {h:?}, expected {w:?}"),
        }
    }
}

/// `intersect8` and `occluded8` answer each live lane as `intersect` and `occluded` do (the
/// user-geometry callbacks read and write Embree's SoA packet lanes), leave dead lanes empty,
/// and record hits on spheres, disks, cylinders and triangles in every lane position.
#[test]
fn packets_answer_each_lane_as_single_rays_do() {
    use glam::{DMat4, DVec3};
    use luz::accel::embree::packet::WIDTH;
    use luz::geometry::{Analytic, CylinderGeom, DiskGeom, unit_tube};
    let mut b = SceneBuilder::new(Device::new().unwrap(), BuildOptions::default()).unwrap();
    b.add_sphere(SphereGeom {
        center: Vec3::new(-1.5, 0.0, 0.0),
        radius: 0.7,
    })
    .unwrap();
    let disk = DMat4::from_translation(DVec3::new(1.5, 0.0, 0.0)) * DMat4::from_rotation_y(0.7);
    b.add_analytic(Analytic::Disk(DiskGeom::new(disk, false).unwrap()))
        .unwrap();
    let tube = unit_tube(DVec3::new(0.0, -1.0, 1.5), DVec3::new(0.0, 1.0, 1.5), 0.4);
    b.add_analytic(Analytic::Cylinder(CylinderGeom::new(tube, false).unwrap()))
        .unwrap();
    let mesh = TriangleBuffers::new(TRI.to_vec(), vec![[0, 1, 2]]).unwrap();
    b.add_triangles(Arc::new(mesh)).unwrap();
    let s = b.commit().unwrap();
    // Rays from a small sphere of origins towards the shapes, with a hash for directions.
    let h = |i: u32| ((i.wrapping_mul(2654435761) >> 8) as f32) / (1u32 << 24) as f32;
    let mut seen = [0usize; 4];
    for batch in 0..400u32 {
        let rays: [Ray; WIDTH] = std::array::from_fn(|k| {
            let i = batch * WIDTH as u32 + k as u32;
            let target = Vec3::new(
                4.0 * h(3 * i) - 2.0,
                2.0 * h(3 * i + 1) - 1.0,
                6.0 * h(3 * i + 2) - 1.0,
            );
            let o = Vec3::new(0.0, 0.0, -4.0);
            Ray::new(o, (target - o).normalize())
        });
        let live = (batch.wrapping_mul(2654435761) >> 7) as u8 | 1;
        let hits = s.intersect8(&rays, live, batch % 2 == 0);
        let blocked = s.occluded8(&rays, live);
        for k in 0..WIDTH {
            let on = (live >> k) & 1 == 1;
            let one = s.intersect(&rays[k]);
            if !on {
                assert!(
                    hits[k].is_none() && (blocked >> k) & 1 == 0,
                    "dead lane {k} answered"
                );
                continue;
            }
            assert_eq!(
                ((blocked >> k) & 1 == 1),
                one.is_some(),
                "occluded8 lane {k}"
            );
            match (hits[k], one) {
                (None, None) => {}
                (Some(p), Some(q)) => {
                    assert_eq!(
                        (p.geom_id, p.prim_id, p.inst_id),
                        (q.geom_id, q.prim_id, q.inst_id)
                    );
                    assert!(rel(p.t, q.t) < 1e-6, "lane {k}: t {} vs {}", p.t, q.t);
                    assert!(
                        (p.ng.normalize() - q.ng.normalize()).length() < 1e-5 || q.ng == Vec3::ZERO
                    );
                    seen[p.geom_id as usize] += 1;
                }
                (p, q) => panic!("lane {k}: packet {p:?}, single {q:?}"),
            }
        }
    }
    assert!(
        seen.iter().all(|&n| n > 20),
        "every shape is hit in packets: {seen:?}"
    );
}
