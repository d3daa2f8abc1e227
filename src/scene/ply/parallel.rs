//! Parallel binary PLY parse: the file is memory-mapped and its rows are split across threads.
//! Taken only when every row has the same size, which the header and the file size prove:
//! every element is fixed-size except `face`, whose `vertex_indices` list is then assumed to
//! hold 3 indices, and the file must be exactly as long as that makes it. Each face's count is
//! still checked while parsing (a mix of, say, quads and lines could match the size); any other
//! count, and any other layout, returns `None` and the sequential reader takes over.

use std::fs::File;
use std::os::fd::AsRawFd;

use anyhow::{Result, bail};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

use super::{Element, Format, PlyMesh, Property, Scalar, check_claims, decode, header};

/// Rows per parallel work item.
const CHUNK: usize = 1 << 14;

/// A read-only private mapping of a whole file, unmapped on drop.
struct Mmap {
    ptr: *mut libc::c_void,
    len: usize,
}

// SAFETY: the mapping is read-only and owned by this value; sharing `&[u8]` views across
// threads is sound.
unsafe impl Sync for Mmap {}

impl Mmap {
    fn new(file: &File) -> Option<Mmap> {
        let len = file.metadata().ok()?.len() as usize;
        if len == 0 {
            return None;
        }
        // SAFETY: mapping a file we hold open, read-only and private; the result is checked.
        let ptr = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                len,
                libc::PROT_READ,
                libc::MAP_PRIVATE,
                file.as_raw_fd(),
                0,
            )
        };
        (ptr != libc::MAP_FAILED).then_some(Mmap { ptr, len })
    }
    fn bytes(&self) -> &[u8] {
        // SAFETY: ptr maps len readable bytes for the life of self. (A file truncated by
        // another process while mapped would fault: the same risk every mmap reader takes.)
        unsafe { std::slice::from_raw_parts(self.ptr as *const u8, self.len) }
    }
}

impl Drop for Mmap {
    fn drop(&mut self) {
        // SAFETY: unmapping exactly the mapping made in `new`.
        unsafe { libc::munmap(self.ptr, self.len) };
    }
}

/// Bytes of one row of a fixed-size element, or `None` if it has a list.
fn row_size(el: &Element) -> Option<usize> {
    el.props
        .iter()
        .map(|p| match p {
            Property::Scalar(t, _) => Some(t.size()),
            Property::List(..) => None,
        })
        .sum()
}

/// Where a face row's count and first index are, with a triangle list.
struct FaceLayout {
    row: usize,
    count_at: usize,
    count: Scalar,
    index: Scalar,
}

fn face_layout(el: &Element) -> Option<FaceLayout> {
    let mut off = 0;
    let mut found = None;
    for p in &el.props {
        match p {
            Property::Scalar(t, _) => off += t.size(),
            Property::List(ct, it, name)
                if found.is_none() && (name == "vertex_indices" || name == "vertex_index") =>
            {
                found = Some((off, *ct, *it));
                off += ct.size() + 3 * it.size();
            }
            Property::List(..) => return None,
        }
    }
    let (count_at, count, index) = found?;
    Some(FaceLayout {
        row: off,
        count_at,
        count,
        index,
    })
}

/// The mesh, or `None` when the file is not a uniform-row binary PLY of triangles.
pub fn read(file: &File) -> Result<Option<PlyMesh>> {
    let Some(map) = Mmap::new(file) else {
        return Ok(None);
    };
    let all = map.bytes();
    let mut rest = all;
    let Ok((format, elements, _)) = header(&mut rest) else {
        return Ok(None);
    };
    if format == Format::Ascii {
        return Ok(None);
    }
    let mut body = &all[all.len() - rest.len()..];
    let mut expected = 0usize;
    for el in &elements {
        let row = if el.name == "face" {
            face_layout(el).map(|f| f.row)
        } else {
            row_size(el)
        };
        let Some(row) = row else { return Ok(None) };
        expected = expected.saturating_add(row.saturating_mul(el.count));
    }
    if expected != body.len() {
        return Ok(None);
    }
    // The file's size proves the counts; the arrays they need must still fit the limit.
    check_claims(format, &elements, Some(body.len() as u64), &[])?;
    let mut mesh = PlyMesh {
        positions: Vec::new(),
        indices: Vec::new(),
        normals: None,
        uvs: None,
        attributes: Vec::new(),
        attribute_names: Vec::new(),
    };
    let (mut have_vertices, mut have_faces) = (false, false);
    for el in &elements {
        let len = if el.name == "face" {
            face_layout(el).map(|f| f.row)
        } else {
            row_size(el)
        }
        .unwrap_or(0)
            * el.count;
        let (rows, tail) = body.split_at(len);
        body = tail;
        match el.name.as_str() {
            "vertex" if !have_vertices => {
                vertices(rows, format, el, &mut mesh)?;
                have_vertices = true;
            }
            "face" if !have_faces && have_vertices => {
                if !faces(rows, format, el, mesh.positions.len(), &mut mesh)? {
                    return Ok(None);
                }
                have_faces = true;
            }
            "vertex" | "face" => return Ok(None),
            _ => {}
        }
    }
    if !have_vertices {
        bail!("the file has no vertex element");
    }
    Ok(Some(mesh))
}

fn vertices(rows: &[u8], format: Format, el: &Element, mesh: &mut PlyMesh) -> Result<()> {
    // (offset, type) of x y z, nx ny nz, u v.
    let mut slots: [Option<(usize, Scalar)>; 8] = [None; 8];
    let mut off = 0;
    for p in &el.props {
        let Property::Scalar(t, name) = p else {
            unreachable!("fixed-size rows")
        };
        let slot = super::vertex_slot(name);
        if slot != usize::MAX {
            slots[slot] = Some((off, *t));
        }
        off += t.size();
    }
    let row = off;
    let get = |s: &[Option<(usize, Scalar)>]| -> Option<Vec<(usize, Scalar)>> {
        s.iter().copied().collect()
    };
    let Some(pos) = get(&slots[0..3]) else {
        bail!("the vertex element lacks x, y or z");
    };
    let nrm = get(&slots[3..6]);
    let uv = get(&slots[6..8]);
    let n = el.count;
    let at = |r: &[u8], (o, t): (usize, Scalar)| decode(&r[o..], format, t) as f32;
    let mut positions: Vec<[f32; 3]> = Vec::with_capacity(n + 1);
    positions.resize(n, [0.0; 3]);
    positions
        .par_chunks_mut(CHUNK)
        .enumerate()
        .try_for_each(|(c, out)| {
            for (k, p) in out.iter_mut().enumerate() {
                let i = c * CHUNK + k;
                let r = &rows[i * row..(i + 1) * row];
                *p = [at(r, pos[0]), at(r, pos[1]), at(r, pos[2])];
                if !p.iter().all(|v| v.is_finite()) {
                    bail!("vertex {i} is not finite ({p:?})");
                }
            }
            Ok(())
        })?;
    mesh.positions = positions;
    if let Some(s) = nrm {
        mesh.normals = Some(
            (0..n)
                .into_par_iter()
                .map(|i| {
                    let r = &rows[i * row..(i + 1) * row];
                    Vec3::new(at(r, s[0]), at(r, s[1]), at(r, s[2]))
                })
                .collect(),
        );
    }
    if let Some(s) = uv {
        mesh.uvs = Some(
            (0..n)
                .into_par_iter()
                .map(|i| {
                    let r = &rows[i * row..(i + 1) * row];
                    Vec2::new(at(r, s[0]), at(r, s[1]))
                })
                .collect(),
        );
    }
    Ok(())
}

/// Fills `mesh.indices`; false if some face is not a triangle (the caller falls back).
fn faces(
    rows: &[u8],
    format: Format,
    el: &Element,
    vertices: usize,
    mesh: &mut PlyMesh,
) -> Result<bool> {
    let Some(f) = face_layout(el) else {
        return Ok(false);
    };
    let n = el.count;
    let s = f.index.size();
    let mut indices: Vec<[u32; 3]> = vec![[0; 3]; n];
    let ok = indices
        .par_chunks_mut(CHUNK)
        .enumerate()
        .try_fold(
            || true,
            |ok, (c, out)| -> Result<bool> {
                if !ok {
                    return Ok(false);
                }
                for (k, tri) in out.iter_mut().enumerate() {
                    let i = c * CHUNK + k;
                    let r = &rows[i * f.row..(i + 1) * f.row];
                    if decode(&r[f.count_at..], format, f.count) != 3.0 {
                        return Ok(false);
                    }
                    let first = f.count_at + f.count.size();
                    for (j, v) in tri.iter_mut().enumerate() {
                        let x = decode(&r[first + j * s..], format, f.index);
                        if x.fract() != 0.0 {
                            bail!(
                                "face {i} has the vertex index {x} (indices are whole numbers ≥ 0)"
                            );
                        }
                        if x < 0.0 || x >= vertices as f64 {
                            bail!(
                                "face {i} indexes vertex {x}, but the file has {vertices} vertices"
                            );
                        }
                        *v = x as u32;
                    }
                }
                Ok(true)
            },
        )
        .try_reduce(|| true, |a, b| Ok(a && b))?;
    if ok {
        mesh.indices = indices;
    }
    Ok(ok)
}
