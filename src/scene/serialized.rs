//! Mitsuba's `.serialized` mesh files (`src/shapes/serialized.cpp` of Mitsuba 3.9.1).
//!
//! Little endian. Each mesh: `u16` format 0x041C, `u16` version (3 or 4), then a zlib stream
//! holding `u32` flags (0x1 vertex normals, 0x2 texture coordinates, 0x8 vertex colours,
//! 0x2000 double precision), a NUL-terminated name (version 4 only), `u64` vertex and face
//! counts, the positions, normals, texture coordinates and colours (f32 or f64 per the flag),
//! and the faces as `u32` triples. Meshes are concatenated; the file ends with each mesh's
//! offset (`u64`, version 4; `u32`, version 3) and the `u32` count, which `shape_index` > 0
//! reads. Colours are skipped, as Mitsuba skips them; the file's face-normal flag (0x10) is
//! ignored, as Mitsuba 3.9.1 ignores it.
//!
//! Every count is checked against the memory limit (`--max-memory`) before anything is
//! allocated; a truncated stream, a wrong format or version, an index beyond the meshes or a
//! face beyond the vertices is an error naming it.

use std::io::Read;
use std::path::Path;

use anyhow::{Context, Result, bail};
use glam::Vec3;

const FORMAT: u16 = 0x041C;
const HAS_NORMALS: u32 = 0x1;
const HAS_TEXCOORDS: u32 = 0x2;
const HAS_COLORS: u32 = 0x8;
const DOUBLE: u32 = 0x2000;

/// One mesh of a `.serialized` file, as stored (object space).
#[derive(Debug, Default, PartialEq)]
pub struct SerializedMesh {
    pub name: String,
    pub positions: Vec<[f32; 3]>,
    pub normals: Option<Vec<[f32; 3]>>,
    pub texcoords: Option<Vec<[f32; 2]>>,
    pub faces: Vec<[u32; 3]>,
}

/// Reads mesh `shape_index` of the file at `path`.
pub fn read(path: &Path, shape_index: u32) -> Result<SerializedMesh> {
    let bytes = crate::limits::read_bounded(path, crate::limits::max_memory())?;
    parse(&bytes, shape_index)
}

/// Reads mesh `shape_index` of a whole file's bytes.
pub fn parse(bytes: &[u8], shape_index: u32) -> Result<SerializedMesh> {
    let version = header(bytes, 0)?;
    let start = if shape_index == 0 {
        0
    } else {
        let start = mesh_offset(bytes, version, shape_index)?;
        let v = header(bytes, start).with_context(|| format!("mesh {shape_index}"))?;
        if v != version {
            bail!("mesh {shape_index} has version {v}, the file {version}");
        }
        start
    };
    let mut z = Inflate {
        d: flate2::Decompress::new(true),
        input: &bytes[start + 4..],
        ended: false,
    };
    read_mesh(&mut z, version).with_context(|| format!("mesh {shape_index}"))
}

/// A zlib stream over a byte slice that knows whether it reached the stream's end (where
/// zlib has checked the Adler-32); the input running out before is an error.
struct Inflate<'a> {
    d: flate2::Decompress,
    input: &'a [u8],
    ended: bool,
}

impl Read for Inflate<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        use std::io::{Error, ErrorKind};
        if self.ended || buf.is_empty() {
            return Ok(0);
        }
        let (in0, out0) = (self.d.total_in(), self.d.total_out());
        let rest = self.input.get(in0 as usize..).unwrap_or_default();
        let status = self
            .d
            .decompress(rest, buf, flate2::FlushDecompress::None)
            .map_err(|e| Error::new(ErrorKind::InvalidData, e))?;
        self.ended = status == flate2::Status::StreamEnd;
        let out = (self.d.total_out() - out0) as usize;
        if out == 0 && !self.ended && self.d.total_in() == in0 {
            return Err(Error::new(ErrorKind::UnexpectedEof, "the file ends"));
        }
        Ok(out)
    }
}

/// The version of the mesh header at `at` (format and version checked).
fn header(bytes: &[u8], at: usize) -> Result<u16> {
    let Some(h) = bytes.get(at..at + 4) else {
        bail!("the file ends within a mesh header (at byte {at})");
    };
    let format = u16::from_le_bytes([h[0], h[1]]);
    let version = u16::from_le_bytes([h[2], h[3]]);
    if format != FORMAT {
        bail!("not a Mitsuba serialized mesh (format {format:#06x}, want {FORMAT:#06x})");
    }
    if version != 3 && version != 4 {
        bail!("version {version} is not supported (Mitsuba reads 3 and 4)");
    }
    Ok(version)
}

/// The byte offset of mesh `index` (> 0) from the end-of-file dictionary.
fn mesh_offset(bytes: &[u8], version: u16, index: u32) -> Result<usize> {
    let n = bytes.len();
    let count = n
        .checked_sub(4)
        .map(|at| u32::from_le_bytes(bytes[at..].try_into().unwrap_or([0; 4])))
        .unwrap_or(0);
    if index >= count {
        bail!("`shape_index` {index} is beyond the file's {count} meshes (0..{count})");
    }
    let width = if version == 4 { 8 } else { 4 };
    let from_end = width * (count - index) as usize + 4;
    let Some(at) = n.checked_sub(from_end) else {
        bail!("the mesh dictionary claims {count} meshes, more than the file holds");
    };
    let offset = if version == 4 {
        u64::from_le_bytes(bytes[at..at + 8].try_into()?)
    } else {
        u32::from_le_bytes(bytes[at..at + 4].try_into()?) as u64
    };
    if offset >= at as u64 {
        bail!("the dictionary puts mesh {index} at byte {offset}, beyond the meshes");
    }
    Ok(offset as usize)
}

fn read_mesh(z: &mut Inflate, version: u16) -> Result<SerializedMesh> {
    let flags = u32::from_le_bytes(take(z, "the flags")?);
    let mut name = Vec::new();
    if version == 4 {
        loop {
            let [c] = take::<1>(z, "the name")?;
            if c == 0 {
                break;
            }
            if name.len() >= 1 << 16 {
                bail!("the mesh name runs past 64 KiB without its terminating NUL");
            }
            name.push(c);
        }
    }
    let vertices = u64::from_le_bytes(take(z, "the vertex count")?);
    let faces = u64::from_le_bytes(take(z, "the face count")?);
    check_counts(flags, vertices, faces)?;
    let (nv, dp) = (vertices as usize, flags & DOUBLE != 0);
    let positions = floats::<3>(z, nv, dp, "the positions")?;
    let normals = (flags & HAS_NORMALS != 0)
        .then(|| floats::<3>(z, nv, dp, "the normals"))
        .transpose()?;
    let texcoords = (flags & HAS_TEXCOORDS != 0)
        .then(|| floats::<2>(z, nv, dp, "the texture coordinates"))
        .transpose()?;
    if flags & HAS_COLORS != 0 {
        floats::<3>(z, nv, dp, "the vertex colours")?;
    }
    let mut raw = vec![0u8; faces as usize * 12];
    z.read_exact(&mut raw)
        .map_err(|e| truncated("the faces", e))?;
    let faces: Vec<[u32; 3]> = raw
        .chunks_exact(12)
        .map(|c| [0, 4, 8].map(|k| u32::from_le_bytes(c[k..k + 4].try_into().unwrap_or([0; 4]))))
        .collect();
    // Through the stream's end, where zlib checks its Adler-32 (Mitsuba stops at the faces
    // and would read corrupt data as geometry); data the header does not describe is ignored.
    std::io::copy(&mut z.take(1 << 20), &mut std::io::sink())
        .map_err(|e| truncated("the stream's end (its checksum)", e))?;
    if !z.ended {
        bail!("the compressed stream does not end (no checksum) after the faces");
    }
    if let Some((i, f)) = faces
        .iter()
        .enumerate()
        .find(|(_, f)| f.iter().any(|&v| v as u64 >= vertices))
    {
        bail!("face {i} {f:?} indexes beyond the {vertices} vertices");
    }
    Ok(SerializedMesh {
        name: String::from_utf8_lossy(&name).into_owned(),
        positions,
        normals,
        texcoords,
        faces,
    })
}

/// The memory the counts claim (the arrays read and the mesh built from them), against the
/// limit, before any allocation.
fn check_counts(flags: u32, vertices: u64, faces: u64) -> Result<()> {
    let per_vertex = 3 + 3 + 2 + if flags & HAS_COLORS != 0 { 3 } else { 0 };
    let width = if flags & DOUBLE != 0 { 8 } else { 4 };
    let bytes = vertices as u128 * per_vertex * (width + 4) + faces as u128 * 24;
    let what = format!("a serialized mesh of {vertices} vertices and {faces} faces");
    crate::limits::check_claim(&what, bytes)?;
    if vertices > u32::MAX as u64 || faces > u32::MAX as u64 {
        bail!("{what}: Embree takes at most 2^32 − 1 vertices and faces");
    }
    Ok(())
}

fn truncated(what: &str, e: std::io::Error) -> anyhow::Error {
    anyhow::anyhow!("the compressed stream ends (or is corrupt) within {what}: {e}")
}

fn take<const N: usize>(z: &mut impl Read, what: &str) -> Result<[u8; N]> {
    let mut b = [0u8; N];
    z.read_exact(&mut b).map_err(|e| truncated(what, e))?;
    Ok(b)
}

/// `n` vectors of `D` floats (f64 narrowed to f32, as Mitsuba does).
fn floats<const D: usize>(
    z: &mut impl Read,
    n: usize,
    dp: bool,
    what: &str,
) -> Result<Vec<[f32; D]>> {
    let width = if dp { 8 } else { 4 };
    let mut raw = vec![0u8; n * D * width];
    z.read_exact(&mut raw).map_err(|e| truncated(what, e))?;
    Ok(raw
        .chunks_exact(D * width)
        .map(|v| {
            std::array::from_fn(|k| {
                let c = &v[k * width..(k + 1) * width];
                if dp {
                    f64::from_le_bytes(c.try_into().unwrap_or([0; 8])) as f32
                } else {
                    f32::from_le_bytes(c.try_into().unwrap_or([0; 4]))
                }
            })
        })
        .collect())
}

/// Mitsuba's `recompute_vertex_normals` (Thürmer and Wüthrich's angle weighting, in f32):
/// each face's unit normal, weighted by its angle at the vertex, summed and normalised; a
/// vertex of only degenerate faces gets (1, 0, 0), as in Mitsuba.
pub fn vertex_normals(positions: &[[f32; 3]], faces: &[[u32; 3]]) -> Vec<Vec3> {
    let mut sum = vec![Vec3::ZERO; positions.len()];
    for f in faces {
        let v = f.map(|i| Vec3::from(positions[i as usize]));
        let n = (v[1] - v[0]).cross(v[2] - v[0]);
        if n.length_squared() > 0.0 {
            let n = n.normalize();
            let side1 = [v[1] - v[0], v[2] - v[1], v[0] - v[2]];
            let side2 = [v[2] - v[0], v[0] - v[1], v[1] - v[2]];
            for j in 0..3 {
                let angle = unit_angle(side1[j].normalize(), side2[j].normalize());
                sum[f[j] as usize] += n * angle;
            }
        }
    }
    sum.into_iter()
        .map(|n| {
            let l = n.length();
            if l != 0.0 { n / l } else { Vec3::X }
        })
        .collect()
}

/// The angle between unit vectors, accurate near 0 and π (Dr.Jit's `unit_angle`).
fn unit_angle(a: Vec3, b: Vec3) -> f32 {
    let dot = a.dot(b);
    let t = 2.0
        * (0.5 * (b - a * 1f32.copysign(dot)).length())
            .min(1.0)
            .asin();
    if dot >= 0.0 {
        t
    } else {
        std::f32::consts::PI - t
    }
}

/// Writes meshes as a version-4 `.serialized` file (single precision; for tests and
/// fixtures): each mesh's header and zlib stream, then the offsets and the count.
pub fn write(meshes: &[SerializedMesh]) -> Vec<u8> {
    use std::io::Write;
    let mut out = Vec::new();
    let mut offsets = Vec::new();
    for m in meshes {
        offsets.push(out.len() as u64);
        out.extend(FORMAT.to_le_bytes());
        out.extend(4u16.to_le_bytes());
        let mut body = Vec::new();
        let flags = u32::from(m.normals.is_some()) * HAS_NORMALS
            + u32::from(m.texcoords.is_some()) * HAS_TEXCOORDS
            + 0x1000;
        body.extend(flags.to_le_bytes());
        body.extend(m.name.as_bytes());
        body.push(0);
        body.extend((m.positions.len() as u64).to_le_bytes());
        body.extend((m.faces.len() as u64).to_le_bytes());
        let floats = m.positions.iter().flatten();
        let floats = floats.chain(m.normals.iter().flatten().flatten());
        let floats = floats.chain(m.texcoords.iter().flatten().flatten());
        for f in floats {
            body.extend(f.to_le_bytes());
        }
        for v in m.faces.iter().flatten() {
            body.extend(v.to_le_bytes());
        }
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        let _ = z.write_all(&body);
        out.extend(z.finish().unwrap_or_default());
    }
    for o in &offsets {
        out.extend(o.to_le_bytes());
    }
    out.extend((meshes.len() as u32).to_le_bytes());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(name: &str, z: f32) -> SerializedMesh {
        SerializedMesh {
            name: name.into(),
            positions: vec![[0.0, 0.0, z], [1.0, 0.0, z], [0.0, 1.0, z]],
            normals: Some(vec![[0.0, 0.0, 1.0]; 3]),
            texcoords: Some(vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]),
            faces: vec![[0, 1, 2]],
        }
    }

    #[test]
    fn each_mesh_of_a_file_reads_back_by_its_index() {
        let file = write(&[tri("a", 0.0), tri("b", 2.0), tri("c", 3.0)]);
        for (i, (name, z)) in [("a", 0.0), ("b", 2.0), ("c", 3.0)].into_iter().enumerate() {
            assert_eq!(parse(&file, i as u32).unwrap(), tri(name, z));
        }
        let e = format!("{:#}", parse(&file, 3).unwrap_err());
        assert!(
            e.contains("`shape_index` 3") && e.contains("3 meshes"),
            "{e}"
        );
    }

    /// A version-3 file (no names, `u32` offsets) of `meshes`, double precision.
    fn version_3(meshes: &[SerializedMesh]) -> Vec<u8> {
        use std::io::Write;
        let mut out = Vec::new();
        let mut offsets = Vec::new();
        for m in meshes {
            offsets.push(out.len() as u32);
            out.extend([0x1c, 0x04, 3, 0]);
            let mut body = (HAS_NORMALS | HAS_TEXCOORDS | DOUBLE)
                .to_le_bytes()
                .to_vec();
            body.extend((m.positions.len() as u64).to_le_bytes());
            body.extend((m.faces.len() as u64).to_le_bytes());
            let n = m.normals.iter().flatten().flatten();
            let t = m.texcoords.iter().flatten().flatten();
            for f in m.positions.iter().flatten().chain(n).chain(t) {
                body.extend((*f as f64).to_le_bytes());
            }
            for v in m.faces.iter().flatten() {
                body.extend(v.to_le_bytes());
            }
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), Default::default());
            z.write_all(&body).unwrap();
            out.extend(z.finish().unwrap());
        }
        for o in &offsets {
            out.extend(o.to_le_bytes());
        }
        out.extend((meshes.len() as u32).to_le_bytes());
        out
    }

    #[test]
    fn version_3_files_in_double_precision_read_too() {
        let file = version_3(&[tri("", 0.5), tri("", -1.5)]);
        assert_eq!(parse(&file, 0).unwrap(), tri("", 0.5));
        assert_eq!(parse(&file, 1).unwrap(), tri("", -1.5));
    }

    #[test]
    fn hostile_files_are_refused_naming_the_defect() {
        let file = write(&[tri("a", 0.0)]);
        let cases: [(Vec<u8>, &str); 5] = [
            (file[..file.len() / 2].to_vec(), "ends"),
            (
                [&[0x1c, 0x05, 4, 0][..], &file[4..]].concat(),
                "not a Mitsuba serialized",
            ),
            ([&file[..2], &[7, 0][..], &file[4..]].concat(), "version 7"),
            (file[..3].to_vec(), "mesh header"),
            (
                {
                    // 2^40 vertices claimed.
                    let mut m = tri("a", 0.0);
                    m.positions.clear();
                    let mut f = write(&[m]);
                    let body = zlib_body(&f);
                    let mut b = body.clone();
                    b[6..14].copy_from_slice(&(1u64 << 40).to_le_bytes());
                    f = rezip(&f, &b);
                    f
                },
                "memory estimate",
            ),
        ];
        for (bytes, want) in cases {
            let e = format!("{:#}", parse(&bytes, 0).unwrap_err());
            assert!(e.contains(want), "`{want}` not in: {e}");
        }
        let mut bad = tri("a", 0.0);
        bad.faces = vec![[0, 1, 3]];
        let e = format!("{:#}", parse(&write(&[bad]), 0).unwrap_err());
        assert!(e.contains("face 0") && e.contains("3 vertices"), "{e}");
    }

    #[test]
    fn recomputed_normals_weight_faces_by_their_angle() {
        // A vertex shared by a face in z = 0 (normal +z, angle 90° there) and one in x = 0
        // (normal −x by its winding, angle 45°).
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 1.0, 1.0],
            [0.0, 0.0, 1.0],
        ];
        let f = [[0, 1, 2], [0, 3, 2]];
        let n = vertex_normals(&p, &f);
        let want = (Vec3::Z * std::f32::consts::FRAC_PI_2 - Vec3::X * std::f32::consts::FRAC_PI_4)
            .normalize();
        assert!((n[0] - want).length() < 1e-6, "{:?}", n[0]);
        assert_eq!(
            n[4],
            Vec3::X,
            "an unused vertex gets Mitsuba's bogus normal"
        );
        assert!((unit_angle(Vec3::X, -Vec3::X) - std::f32::consts::PI).abs() < 1e-6);
    }

    #[test]
    fn every_truncation_and_every_flipped_header_or_dictionary_byte_is_an_error_not_a_panic() {
        let file = write(&[tri("a", 0.0), tri("b", 1.0)]);
        let end = file.len() - 4;
        let second = u64::from_le_bytes(file[end - 8..end].try_into().unwrap()) as usize;
        for n in 0..file.len() {
            for index in [0, 1] {
                // Mesh 0 reads from its own bytes alone (mesh 1 and the dictionary cut off);
                // a cut within its stream, even within the checksum, is an error.
                let ok = index == 0 && n >= second;
                let got = parse(&file[..n], index).is_ok();
                assert_eq!(got, ok, "{n} bytes, mesh {index}");
            }
        }
        // The uncompressed bytes mesh 1 is read through: both headers, its offset and the
        // count (flipping a compressed byte could make the stream claim any count before its
        // checksum fails; mesh 0's offset is never read).
        let plain = (0..4).chain(second..second + 4);
        for i in plain.chain(end - 8..file.len()) {
            let mut f = file.clone();
            f[i] ^= 0xff;
            assert!(parse(&f, 1).is_err(), "byte {i} flipped");
        }
    }

    /// The decompressed body of the first mesh.
    fn zlib_body(file: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut z = flate2::read::ZlibDecoder::new(&file[4..]);
        z.read_to_end(&mut out).unwrap();
        out
    }

    /// The one-mesh file with its body replaced.
    fn rezip(file: &[u8], body: &[u8]) -> Vec<u8> {
        use std::io::Write;
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(body).unwrap();
        let mut out = file[..4].to_vec();
        out.extend(z.finish().unwrap());
        out.extend(0u64.to_le_bytes());
        out.extend(1u32.to_le_bytes());
        out
    }
}
