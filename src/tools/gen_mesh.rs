//! `luz gen-mesh`: large test meshes from a real one, for benchmarks and the large-scene render.
//! [`subdivide`] is 1:4 midpoint subdivision (each triangle into four, edge midpoints shared
//! through a hash map keyed by the sorted vertex pair, so a watertight mesh stays watertight and
//! no vertex is duplicated); [`copies`] lays out many transformed copies as one flat mesh. Output
//! is binary PLY (by default under `out/meshes/`, which git ignores).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::Result;
use glam::{Mat4, Vec3};

use crate::scene::ply;

/// One level of 1:4 midpoint subdivision.
pub fn subdivide(positions: &[[f32; 3]], indices: &[[u32; 3]]) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let mut pos = Vec::with_capacity(positions.len() + indices.len() * 3 / 2 + 2);
    pos.extend_from_slice(positions);
    let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(indices.len() * 3 / 2 + 1);
    let mut out = Vec::with_capacity(indices.len() * 4);
    let mut midpoint = |a: u32, b: u32, pos: &mut Vec<[f32; 3]>| -> u32 {
        let key = (a.min(b), a.max(b));
        *mid.entry(key).or_insert_with(|| {
            let p = (Vec3::from(pos[a as usize]) + Vec3::from(pos[b as usize])) * 0.5;
            pos.push(p.to_array());
            (pos.len() - 1) as u32
        })
    };
    for &[a, b, c] in indices {
        let ab = midpoint(a, b, &mut pos);
        let bc = midpoint(b, c, &mut pos);
        let ca = midpoint(c, a, &mut pos);
        out.extend_from_slice(&[[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    (pos, out)
}

/// `n` copies on a square grid in the xz plane, spaced by 1.2 × the mesh's larger horizontal
/// extent, each turned about y by a different angle.
pub fn copies(
    positions: &[[f32; 3]],
    indices: &[[u32; 3]],
    n: usize,
) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let (lo, hi) = positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(Vec3::from(*p)), hi.max(Vec3::from(*p))),
    );
    let c = (lo + hi) * 0.5;
    let step = (hi - lo).x.max((hi - lo).z) * 1.2;
    let side = (n as f64).sqrt().ceil() as usize;
    let mut pos = Vec::with_capacity(positions.len() * n + 1);
    let mut idx = Vec::with_capacity(indices.len() * n);
    for k in 0..n {
        let (i, j) = ((k % side) as f32, (k / side) as f32);
        let m = Mat4::from_translation(Vec3::new(i * step, 0.0, j * step))
            * Mat4::from_rotation_y(k as f32 * 0.7)
            * Mat4::from_translation(-c);
        let base = pos.len() as u32;
        pos.extend(
            positions
                .iter()
                .map(|p| m.transform_point3(Vec3::from(*p)).to_array()),
        );
        idx.extend(indices.iter().map(|t| t.map(|v| v + base)));
    }
    (pos, idx)
}

/// The meshes `luz gen-mesh` writes from the dragon, by file name.
pub const DRAGON_OUTPUTS: [&str; 3] = ["dragon_3.5m.ply", "dragon_13.9m.ply", "dragons_16x.ply"];

/// Writes subdivided (one and two levels) and 16-copy versions of `src` into `out_dir`,
/// skipping files that exist unless `force`. Returns the paths with their triangle counts.
pub fn generate(src: &Path, out_dir: &Path, force: bool) -> Result<Vec<(PathBuf, usize)>> {
    let paths: Vec<PathBuf> = DRAGON_OUTPUTS.iter().map(|n| out_dir.join(n)).collect();
    if !force && paths.iter().all(|p| p.exists()) {
        return Ok(paths.into_iter().map(|p| (p, 0)).collect());
    }
    let m = ply::read(src)?;
    let mut done = Vec::new();
    let (p1, i1) = subdivide(&m.positions, &m.indices);
    if force || !paths[0].exists() {
        ply::write_binary(&paths[0], &p1, &i1)?;
    }
    done.push((paths[0].clone(), i1.len()));
    if force || !paths[1].exists() {
        let (p2, i2) = subdivide(&p1, &i1);
        drop((p1, i1));
        ply::write_binary(&paths[1], &p2, &i2)?;
        done.push((paths[1].clone(), i2.len()));
    } else {
        done.push((paths[1].clone(), i1.len() * 4));
    }
    if force || !paths[2].exists() {
        let (pc, ic) = copies(&m.positions, &m.indices, 16);
        ply::write_binary(&paths[2], &pc, &ic)?;
        done.push((paths[2].clone(), ic.len()));
    }
    Ok(done)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subdivision_shares_midpoints_and_keeps_a_closed_mesh_closed() {
        // A tetrahedron: 4 vertices, 6 edges, 4 faces; closed.
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let i = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let (p1, i1) = subdivide(&p, &i);
        assert_eq!(i1.len(), 16);
        assert_eq!(p1.len(), 4 + 6, "one new vertex per edge");
        // Closed: every edge is used by exactly two triangles, in opposite directions.
        let mut edges = HashMap::new();
        for t in &i1 {
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        for (&(a, b), &n) in &edges {
            assert_eq!(n, 1);
            assert_eq!(edges.get(&(b, a)), Some(&1), "edge {a}-{b} has no twin");
        }
        let (_, i2) = subdivide(&p1, &i1);
        assert_eq!(i2.len(), 64);
        let (pc, ic) = copies(&p, &i, 5);
        assert_eq!((pc.len(), ic.len()), (20, 20));
    }
}
