//! PLY meshes (ASCII, binary little- and big-endian; gzip-compressed when the file starts with
//! the gzip magic), read by a small direct reader rather than `ply-rs`: `ply-rs` builds a
//! property map per element (a `HashMap` per vertex), several times the size of the mesh, while
//! this reader parses straight into the final position and index arrays (allocated once, with
//! room for the padding vertex Embree needs, so handing them to
//! [`TriangleBuffers`](crate::geometry::TriangleBuffers) copies nothing).
//!
//! Reads `vertex` (`x y z`, optional `nx ny nz`, optional `u v` / `s t` / `texture_u
//! texture_v`; other properties are skipped) and `face` (`vertex_indices` or `vertex_index`
//! lists, polygons fan-triangulated; other properties skipped). Other elements are skipped.
//! [`read_with`] also keeps the vertex and face attributes it is asked for (Mitsuba's
//! grouping of the other properties, `ply/attributes.rs`), a face's values repeated for each of
//! its triangles. [`write_binary`] writes positions and triangles as binary little-endian PLY.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use glam::{Vec2, Vec3};

use crate::materials::mesh_attribute::{AttributeKind, MeshAttribute};

/// A mesh as read from a PLY file.
pub struct PlyMesh {
    /// Capacity is one more than the length (room for Embree's padding vertex).
    pub positions: Vec<[f32; 3]>,
    pub indices: Vec<[u32; 3]>,
    pub normals: Option<Vec<Vec3>>,
    pub uvs: Option<Vec<Vec2>>,
    /// The attributes asked for that the file has ([`read_with`]).
    pub attributes: Vec<MeshAttribute>,
    /// The names of every attribute the file has (found when some are asked for).
    pub attribute_names: Vec<String>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    BinaryLe,
    BinaryBe,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[derive(Clone, Debug)]
enum Property {
    Scalar(Scalar, String),
    List(Scalar, Scalar, String),
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

mod attributes;
#[allow(unsafe_code)] // memory-maps the file it parses
mod parallel;

/// Longest header line or ASCII body line accepted (a file without newlines, such as
/// `/dev/zero`, is refused instead of read into one endless line).
const MAX_LINE: u64 = 1 << 16;

/// Reads a PLY file (gzip-compressed or not). A binary file whose rows all have one size is
/// parsed in parallel from a memory map ([`parallel`]); anything else sequentially. The counts
/// its header claims are checked before anything is allocated: against the memory limit, and
/// against the bytes the file can hold (its size uncompressed, 1032× its size compressed). A
/// gzip stream is read to its end, so a bad CRC or a missing trailer is an error.
pub fn read(path: &Path) -> Result<PlyMesh> {
    read_with(path, &[])
}

/// [`read`], keeping the vertex and face attributes named in `wanted` that the file has
/// (sequentially: the parallel reader keeps none).
pub fn read_with(path: &Path, wanted: &[String]) -> Result<PlyMesh> {
    let file = File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let meta = file.metadata()?;
    if meta.is_dir() {
        bail!("{} is a directory", path.display());
    }
    // Non-regular files (FIFOs, devices) have no size: only the memory limit bounds them.
    let len = meta.is_file().then_some(meta.len());
    let mut buf = BufReader::with_capacity(1 << 20, file);
    let gz = buf.fill_buf()?.starts_with(&[0x1f, 0x8b]);
    if !gz
        && wanted.is_empty()
        && let Some(mesh) = parallel::read(buf.get_ref())?
    {
        return Ok(mesh);
    }
    if gz {
        let dec = flate2::bufread::MultiGzDecoder::new(buf);
        let mut r = BufReader::with_capacity(1 << 20, dec);
        let avail = len.map(|l| l.saturating_mul(crate::limits::DEFLATE_RATIO));
        let mesh = read_limited(&mut r, avail, wanted)?;
        // Through the trailer: flate2 checks the CRC and length there.
        let rest = std::io::copy(&mut (&mut r).take(1 << 26), &mut std::io::sink())
            .context("the gzip stream is corrupt (CRC, length or trailer)")?;
        if rest >= 1 << 26 {
            bail!("more than 64 MB of data after the PLY body");
        }
        Ok(mesh)
    } else {
        read_limited(&mut buf, len, wanted)
    }
}

/// Reads PLY from any buffered reader.
pub fn read_from<R: BufRead>(r: &mut R) -> Result<PlyMesh> {
    read_limited(r, None, &[])
}

/// Reads PLY from a reader that can yield at most `avail` bytes (`None`: unknown), keeping
/// the attributes named in `wanted`.
fn read_limited<R: BufRead>(r: &mut R, avail: Option<u64>, wanted: &[String]) -> Result<PlyMesh> {
    let (format, elements, header_len) = header(r)?;
    check_claims(
        format,
        &elements,
        avail.map(|a| a.saturating_sub(header_len)),
        wanted,
    )?;
    let mut mesh = PlyMesh {
        positions: Vec::new(),
        indices: Vec::new(),
        normals: None,
        uvs: None,
        attributes: Vec::new(),
        attribute_names: Vec::new(),
    };
    let mut ascii = AsciiTokens {
        line: String::new(),
        pos: 0,
    };
    for el in &elements {
        match el.name.as_str() {
            "vertex" => read_vertices(r, format, el, &mut mesh, &mut ascii, wanted)?,
            "face" => read_faces(r, format, el, &mut mesh, &mut ascii, wanted)?,
            _ => skip_element(r, format, el, &mut ascii)?,
        }
    }
    let n = mesh.positions.len();
    for (tri, idx) in mesh.indices.iter().enumerate() {
        if let Some(&bad) = idx.iter().find(|&&i| i as usize >= n) {
            bail!("face {tri} indexes vertex {bad}, but the file has {n} vertices");
        }
    }
    Ok(mesh)
}

/// Reads one line of at most [`MAX_LINE`] bytes; returns the bytes read (0 at the end).
fn bounded_line<R: BufRead>(r: &mut R, line: &mut String) -> Result<usize> {
    let n = r.take(MAX_LINE).read_line(line)?;
    if n as u64 == MAX_LINE && !line.ends_with('\n') {
        bail!("a line of more than {MAX_LINE} bytes: not a PLY file");
    }
    Ok(n)
}

/// Refuses a header whose counts need more memory than the limit (the arrays luz allocates
/// for them, with the `wanted` attributes), or more bytes than the reader can yield (the
/// smallest body they can take).
fn check_claims(
    format: Format,
    elements: &[Element],
    avail: Option<u64>,
    wanted: &[String],
) -> Result<()> {
    let mut least: u128 = 0;
    let mut memory: u128 = 0;
    for el in elements {
        let row: u128 = el
            .props
            .iter()
            .map(|p| match (format, p) {
                // "0 " per value; a list at least its count.
                (Format::Ascii, _) => 2,
                (_, Property::Scalar(t, _)) | (_, Property::List(t, _, _)) => t.size() as u128,
            })
            .sum();
        least += row * el.count as u128;
        let has = |n: &[&str]| {
            el.props
                .iter()
                .any(|p| matches!(p, Property::Scalar(_, x) if n.contains(&x.as_str())))
        };
        let per_item = match el.name.as_str() {
            "vertex" => {
                12 + if has(&["nx"]) { 12 } else { 0 }
                    + if has(&["u", "s", "texture_u", "texture_s"]) {
                        8
                    } else {
                        0
                    }
            }
            "face" => 12,
            _ => 0,
        };
        let kind = if el.name == "face" {
            "face_"
        } else {
            "vertex_"
        };
        let attributes: u128 = match el.name.as_str() {
            "vertex" | "face" if !wanted.is_empty() => attributes::groups(kind, &el.props)
                .iter()
                .filter(|g| wanted.contains(&g.name))
                .map(|g| 4 * g.props.len() as u128)
                .sum(),
            _ => 0,
        };
        memory += el.count as u128 * (per_item + attributes);
    }
    let counts: Vec<String> = elements
        .iter()
        .map(|e| format!("{} {}", e.count, e.name))
        .collect();
    crate::limits::check_claim(&format!("a PLY of {}", counts.join(", ")), memory)?;
    if let Some(a) = avail
        && least > a as u128
    {
        bail!(
            "the header claims {}, which need at least {least} bytes, but the file holds at most {a}: truncated or corrupt",
            counts.join(", ")
        );
    }
    Ok(())
}

fn header<R: BufRead>(r: &mut R) -> Result<(Format, Vec<Element>, u64)> {
    let mut line = String::new();
    let mut consumed = 0u64;
    let mut next = |line: &mut String| -> Result<()> {
        line.clear();
        let n = bounded_line(r, line)?;
        if n == 0 {
            bail!("unexpected end of file in the PLY header");
        }
        consumed += n as u64;
        Ok(())
    };
    next(&mut line)?;
    if line.trim_end() != "ply" {
        bail!("not a PLY file (no `ply` magic line)");
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        next(&mut line)?;
        let words: Vec<&str> = line.split_ascii_whitespace().collect();
        match words.as_slice() {
            [] => {}
            ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, _version] => {
                format = Some(match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::BinaryLe,
                    "binary_big_endian" => Format::BinaryBe,
                    _ => bail!("unknown PLY format `{f}`"),
                })
            }
            ["element", name, count] => elements.push(Element {
                name: name.to_string(),
                count: count
                    .parse()
                    .map_err(|_| anyhow!("bad element count `{count}`"))?,
                props: Vec::new(),
            }),
            ["property", "list", ct, it, name] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| anyhow!("property before any element"))?;
                let ct = Scalar::parse(ct).ok_or_else(|| anyhow!("unknown PLY type `{ct}`"))?;
                let it = Scalar::parse(it).ok_or_else(|| anyhow!("unknown PLY type `{it}`"))?;
                el.props.push(Property::List(ct, it, name.to_string()));
            }
            ["property", ty, name] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| anyhow!("property before any element"))?;
                let ty = Scalar::parse(ty).ok_or_else(|| anyhow!("unknown PLY type `{ty}`"))?;
                el.props.push(Property::Scalar(ty, name.to_string()));
            }
            ["end_header"] => break,
            other => bail!("unexpected PLY header line `{}`", other.join(" ")),
        }
    }
    let format = format.ok_or_else(|| anyhow!("PLY header has no `format` line"))?;
    Ok((format, elements, consumed))
}

/// Whitespace-separated tokens of an ASCII body, across lines.
struct AsciiTokens {
    line: String,
    pos: usize,
}

impl AsciiTokens {
    fn next<R: BufRead>(&mut self, r: &mut R) -> Result<&str> {
        loop {
            let rest = &self.line[self.pos..];
            let start = rest.len() - rest.trim_start().len();
            let rest = &rest[start..];
            if !rest.is_empty() {
                let end = rest
                    .find(|c: char| c.is_ascii_whitespace())
                    .unwrap_or(rest.len());
                let tok_start = self.pos + start;
                self.pos = tok_start + end;
                return Ok(&self.line[tok_start..tok_start + end]);
            }
            self.line.clear();
            self.pos = 0;
            if bounded_line(r, &mut self.line)? == 0 {
                bail!("unexpected end of file in the PLY body");
            }
        }
    }
    fn value<R: BufRead>(&mut self, r: &mut R) -> Result<f64> {
        let t = self.next(r)?;
        t.parse::<f64>()
            .map_err(|_| anyhow!("bad number `{t}` in the PLY body"))
    }
}

fn read_scalar<R: Read>(r: &mut R, format: Format, ty: Scalar) -> Result<f64> {
    let mut b = [0u8; 8];
    let n = ty.size();
    r.read_exact(&mut b[..n])
        .context("unexpected end of file in the PLY body")?;
    Ok(decode(&b[..n], format, ty))
}

#[inline]
fn decode(b: &[u8], format: Format, ty: Scalar) -> f64 {
    macro_rules! get {
        ($t:ty, $n:expr) => {{
            let a: [u8; $n] = b[..$n].try_into().expect("sized above");
            if format == Format::BinaryBe {
                <$t>::from_be_bytes(a) as f64
            } else {
                <$t>::from_le_bytes(a) as f64
            }
        }};
    }
    match ty {
        Scalar::I8 => b[0] as i8 as f64,
        Scalar::U8 => b[0] as f64,
        Scalar::I16 => get!(i16, 2),
        Scalar::U16 => get!(u16, 2),
        Scalar::I32 => get!(i32, 4),
        Scalar::U32 => get!(u32, 4),
        Scalar::F32 => get!(f32, 4),
        Scalar::F64 => get!(f64, 8),
    }
}

fn value<R: BufRead>(
    r: &mut R,
    format: Format,
    ty: Scalar,
    ascii: &mut AsciiTokens,
) -> Result<f64> {
    if format == Format::Ascii {
        ascii.value(r)
    } else {
        read_scalar(r, format, ty)
    }
}

/// Where a vertex property goes: 0..3 position, 3..6 normal, 6..8 uv, `usize::MAX` skipped
/// (the names Mitsuba, Blender and the Stanford files use).
pub(super) fn vertex_slot(name: &str) -> usize {
    match name {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        "nx" => 3,
        "ny" => 4,
        "nz" => 5,
        "u" | "s" | "texture_u" | "texture_s" => 6,
        "v" | "t" | "texture_v" | "texture_t" => 7,
        _ => usize::MAX,
    }
}

fn read_vertices<R: BufRead>(
    r: &mut R,
    format: Format,
    el: &Element,
    mesh: &mut PlyMesh,
    ascii: &mut AsciiTokens,
    wanted: &[String],
) -> Result<()> {
    // Slot of each property: 0..3 position, 3..6 normal, 6..8 uv, 8.. attribute channels,
    // usize::MAX skipped.
    let mut slots = Vec::new();
    for p in &el.props {
        match p {
            Property::Scalar(_, name) => slots.push(vertex_slot(name)),
            Property::List(..) => slots.push(usize::MAX),
        }
    }
    let mut attrs = Attributes::new("vertex_", el, wanted, &mut slots, 8);
    let has = |s: usize| slots.contains(&s);
    if !(has(0) && has(1) && has(2)) {
        bail!("the vertex element lacks x, y or z");
    }
    let normals = has(3) && has(4) && has(5);
    let uvs = has(6) && has(7);
    mesh.positions = Vec::with_capacity(el.count + 1);
    let mut ns = Vec::with_capacity(if normals { el.count } else { 0 });
    let mut ts = Vec::with_capacity(if uvs { el.count } else { 0 });
    let all_scalar = el.props.iter().all(|p| matches!(p, Property::Scalar(..)));
    let mut row = Vec::new();
    let mut vals = vec![0.0f64; 8 + attrs.channels];
    for i in 0..el.count {
        if format != Format::Ascii && all_scalar {
            // Fast path: one read per vertex.
            let sizes: usize = el
                .props
                .iter()
                .map(|p| match p {
                    Property::Scalar(t, _) => t.size(),
                    Property::List(..) => 0,
                })
                .sum();
            row.resize(sizes, 0);
            r.read_exact(&mut row)
                .with_context(|| format!("unexpected end of file at vertex {i}"))?;
            let mut off = 0;
            for (p, &slot) in el.props.iter().zip(&slots) {
                let Property::Scalar(t, _) = p else {
                    unreachable!()
                };
                if slot != usize::MAX {
                    vals[slot] = decode(&row[off..], format, *t);
                }
                off += t.size();
            }
        } else {
            for (p, &slot) in el.props.iter().zip(&slots) {
                match p {
                    Property::Scalar(t, _) => {
                        let v = value(r, format, *t, ascii)?;
                        if slot != usize::MAX {
                            vals[slot] = v;
                        }
                    }
                    Property::List(ct, it, _) => {
                        let n = count(value(r, format, *ct, ascii)?)?;
                        for _ in 0..n {
                            value(r, format, *it, ascii)?;
                        }
                    }
                }
            }
        }
        let p = [vals[0] as f32, vals[1] as f32, vals[2] as f32];
        if !p.iter().all(|c| c.is_finite()) {
            bail!("vertex {i} is not finite ({p:?})");
        }
        mesh.positions.push(p);
        if normals {
            ns.push(Vec3::new(vals[3] as f32, vals[4] as f32, vals[5] as f32));
        }
        if uvs {
            ts.push(Vec2::new(vals[6] as f32, vals[7] as f32));
        }
        attrs.push(&vals[8..], 1);
    }
    mesh.normals = normals.then_some(ns);
    mesh.uvs = uvs.then_some(ts);
    attrs.done(mesh);
    Ok(())
}

/// The attributes being read from one element: which properties fill them (the slots from
/// `first` on, in `slots`), and their values so far.
struct Attributes {
    /// Channels of all the attributes together (one slot each).
    channels: usize,
    out: Vec<MeshAttribute>,
    /// Every attribute of the element, wanted or not.
    names: Vec<String>,
}

impl Attributes {
    /// Finds the attributes of `el` that are `wanted` and gives their properties slots.
    fn new(kind: &str, el: &Element, wanted: &[String], slots: &mut [usize], first: usize) -> Self {
        let kind_of = if kind == "face_" {
            AttributeKind::Face
        } else {
            AttributeKind::Vertex
        };
        let mut channels = 0;
        let mut out = Vec::new();
        let mut names = Vec::new();
        for g in attributes::groups(kind, &el.props) {
            if !wanted.is_empty() {
                names.push(g.name.clone());
            }
            if !wanted.contains(&g.name) {
                continue;
            }
            for &p in &g.props {
                slots[p] = first + channels;
                channels += 1;
            }
            out.push(MeshAttribute {
                name: g.name,
                kind: kind_of,
                channels: g.props.len(),
                data: Vec::with_capacity(el.count * g.props.len()),
            });
        }
        Attributes {
            channels,
            out,
            names,
        }
    }

    /// Appends one row's values (`vals`, in slot order) `times` times (a face's, once per
    /// triangle made from it).
    fn push(&mut self, vals: &[f64], times: usize) {
        let mut at = 0;
        for a in &mut self.out {
            let v = &vals[at..at + a.channels];
            for _ in 0..times {
                a.data.extend(v.iter().map(|&x| x as f32));
            }
            at += a.channels;
        }
    }

    fn done(self, mesh: &mut PlyMesh) {
        mesh.attributes.extend(self.out);
        mesh.attribute_names.extend(self.names);
    }
}

fn read_faces<R: BufRead>(
    r: &mut R,
    format: Format,
    el: &Element,
    mesh: &mut PlyMesh,
    ascii: &mut AsciiTokens,
    wanted: &[String],
) -> Result<()> {
    let list = el.props.iter().position(
        |p| matches!(p, Property::List(_, _, n) if n == "vertex_indices" || n == "vertex_index"),
    );
    let Some(list) = list else {
        bail!("the face element has no vertex_indices list");
    };
    mesh.indices = Vec::with_capacity(el.count);
    let mut slots = vec![usize::MAX; el.props.len()];
    let mut attrs = Attributes::new("face_", el, wanted, &mut slots, 0);
    let mut vals = vec![0.0f64; attrs.channels];
    let mut poly: Vec<u32> = Vec::with_capacity(8);
    let mut b = [0u8; 8];
    for f in 0..el.count {
        let before = mesh.indices.len();
        for (k, p) in el.props.iter().enumerate() {
            match p {
                Property::Scalar(t, _) => {
                    let v = value(r, format, *t, ascii)?;
                    if slots[k] != usize::MAX {
                        vals[slots[k]] = v;
                    }
                }
                Property::List(ct, it, _) => {
                    let n = count(value(r, format, *ct, ascii)?)?;
                    if k != list {
                        for _ in 0..n {
                            value(r, format, *it, ascii)?;
                        }
                        continue;
                    }
                    poly.clear();
                    for _ in 0..n {
                        let v = if format == Format::Ascii {
                            ascii.value(r)?
                        } else {
                            let s = it.size();
                            r.read_exact(&mut b[..s])
                                .with_context(|| format!("unexpected end of file at face {f}"))?;
                            decode(&b[..s], format, *it)
                        };
                        if !(v >= 0.0 && v < u32::MAX as f64 && v.fract() == 0.0) {
                            bail!(
                                "face {f} has the vertex index {v} (indices are whole numbers ≥ 0)"
                            );
                        }
                        poly.push(v as u32);
                    }
                    for j in 1..poly.len().saturating_sub(1) {
                        mesh.indices.push([poly[0], poly[j], poly[j + 1]]);
                    }
                }
            }
        }
        attrs.push(&vals, mesh.indices.len() - before);
    }
    attrs.done(mesh);
    Ok(())
}

/// A list length: a whole number ≥ 0 (a fractional one would be truncated silently).
fn count(v: f64) -> Result<usize> {
    if !(v >= 0.0 && v.fract() == 0.0 && v < u32::MAX as f64) {
        bail!("a list length of {v} in the PLY body (lengths are whole numbers ≥ 0)");
    }
    Ok(v as usize)
}

fn skip_element<R: BufRead>(
    r: &mut R,
    format: Format,
    el: &Element,
    ascii: &mut AsciiTokens,
) -> Result<()> {
    for _ in 0..el.count {
        for p in &el.props {
            match p {
                Property::Scalar(t, _) => {
                    value(r, format, *t, ascii)?;
                }
                Property::List(ct, it, _) => {
                    let n = count(value(r, format, *ct, ascii)?)?;
                    for _ in 0..n {
                        value(r, format, *it, ascii)?;
                    }
                }
            }
        }
    }
    Ok(())
}

/// Writes positions and triangles as binary little-endian PLY (`float x y z`, `uchar uint
/// vertex_indices`), through a temporary name renamed at the end.
pub fn write_binary(path: &Path, positions: &[[f32; 3]], indices: &[[u32; 3]]) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = path.with_extension("ply.tmp");
    {
        let mut w = BufWriter::with_capacity(1 << 20, File::create(&tmp)?);
        write!(
            w,
            "ply\nformat binary_little_endian 1.0\ncomment written by luz\n\
             element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
             element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
            positions.len(),
            indices.len()
        )?;
        for p in positions {
            for c in p {
                w.write_all(&c.to_le_bytes())?;
            }
        }
        for t in indices {
            w.write_all(&[3u8])?;
            for i in t {
                w.write_all(&i.to_le_bytes())?;
            }
        }
        w.flush()?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const ASCII: &str = "ply\nformat ascii 1.0\ncomment x\nelement vertex 4\n\
        property float x\nproperty float y\nproperty float z\nproperty float confidence\n\
        property float u\nproperty float v\n\
        element face 2\nproperty list uchar int vertex_indices\nproperty uchar flags\n\
        end_header\n0 0 0 1 0 0\n1 0 0 1 1 0\n1 1 0 1 1 1\n0 1 0 1 0 1\n4 0 1 2 3 7\n3 0 2 1 0\n";

    #[test]
    fn ascii_quads_are_fan_triangulated_and_extra_properties_skipped() {
        let m = read_from(&mut ASCII.as_bytes()).unwrap();
        assert_eq!(m.positions.len(), 4);
        assert!(m.positions.capacity() > 4, "room for the padding vertex");
        assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3], [0, 2, 1]]);
        assert_eq!(m.uvs.as_ref().unwrap()[2], Vec2::new(1.0, 1.0));
        assert!(m.normals.is_none());
    }

    #[test]
    fn binary_round_trip_and_big_endian() {
        let pos = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.5], [0.0, 2.0, -1.0]];
        let idx = vec![[0, 1, 2], [2, 1, 0]];
        let dir = std::env::temp_dir().join(format!("luz-ply-{}", std::process::id()));
        let p = dir.join("t.ply");
        write_binary(&p, &pos, &idx).unwrap();
        let m = read(&p).unwrap();
        assert_eq!(m.positions, pos);
        assert_eq!(m.indices, idx);
        // The same mesh, big-endian with double positions and a ushort-count list.
        let mut be = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\n\
            property double y\nproperty double z\nelement face 2\n\
            property list ushort uint vertex_indices\nend_header\n"
            .to_vec();
        for p in &pos {
            for c in p {
                be.extend_from_slice(&(*c as f64).to_be_bytes());
            }
        }
        for t in &idx {
            be.extend_from_slice(&3u16.to_be_bytes());
            for i in t {
                be.extend_from_slice(&i.to_be_bytes());
            }
        }
        let m = read_from(&mut be.as_slice()).unwrap();
        assert_eq!(m.positions, pos);
        assert_eq!(m.indices, idx);
        // gzip.
        let gz = dir.join("t.ply.gz");
        let mut enc = flate2::write::GzEncoder::new(File::create(&gz).unwrap(), Default::default());
        enc.write_all(ASCII.as_bytes()).unwrap();
        enc.finish().unwrap();
        assert_eq!(read(&gz).unwrap().indices.len(), 3);
        std::fs::remove_dir_all(&dir).ok();
    }

    /// The parallel reader (uniform rows, memory-mapped) and the sequential one agree on a
    /// mesh of several chunks; a file with a quad among its faces, or any other size, falls
    /// back to the sequential reader; bad indices are errors in both.
    #[test]
    fn parallel_and_sequential_readers_agree() {
        let n = 40_000u32;
        let pos: Vec<[f32; 3]> = (0..n)
            .map(|i| [i as f32, (i % 7) as f32 * 0.5, -(i as f32) * 1e-3])
            .collect();
        let idx: Vec<[u32; 3]> = (0..n - 2).map(|i| [i, (i * 7919) % n, i + 2]).collect();
        let dir = std::env::temp_dir().join(format!("luz-ply-par-{}", std::process::id()));
        let p = dir.join("big.ply");
        write_binary(&p, &pos, &idx).unwrap();
        let file = File::open(&p).unwrap();
        let par = parallel::read(&file)
            .unwrap()
            .expect("uniform rows take the parallel path");
        let seq = read_from(&mut BufReader::new(File::open(&p).unwrap())).unwrap();
        assert_eq!(par.positions, seq.positions);
        assert_eq!(par.indices, seq.indices);
        assert!(par.positions.capacity() > par.positions.len());
        assert_eq!(read(&p).unwrap().indices, idx);
        // One quad and one line instead of two triangles: same size, not uniform.
        let mut bytes = std::fs::read(&p).unwrap();
        let body = bytes.len() - (n as usize - 2) * 13;
        let mut mixed = vec![4u8];
        for i in [0u32, 1, 2, 3] {
            mixed.extend_from_slice(&i.to_le_bytes());
        }
        mixed.push(2);
        for i in [2u32, 4] {
            mixed.extend_from_slice(&i.to_le_bytes());
        }
        assert_eq!(mixed.len(), 26);
        bytes[body..body + 26].copy_from_slice(&mixed);
        std::fs::write(&p, &bytes).unwrap();
        assert!(parallel::read(&File::open(&p).unwrap()).unwrap().is_none());
        let m = read(&p).unwrap();
        assert_eq!(
            m.indices[..2],
            [[0, 1, 2], [0, 2, 3]],
            "the quad, fan-triangulated"
        );
        assert_eq!(
            m.indices.len(),
            idx.len(),
            "two triangles from the quad, none from the line"
        );
        // A bad index is an error on the parallel path.
        bytes[body] = 3;
        bytes[body + 13] = 3;
        bytes[body + 1..body + 5].copy_from_slice(&(n + 5).to_le_bytes());
        std::fs::write(&p, &bytes).unwrap();
        let e = read(&p).err().unwrap();
        assert!(format!("{e}").contains("indexes vertex"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Attributes asked for are kept: vertex ones per vertex (integers as they are), face ones
    /// repeated for each triangle of a fan-triangulated polygon, whether the properties come
    /// before or after the index list; the binary path (parallel otherwise) keeps them too.
    #[test]
    fn attributes_follow_their_vertices_and_polygons() {
        let ply = "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n\
            property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
            property float w_x\nelement face 3\nproperty float q_0\n\
            property list uchar int vertex_indices\nproperty float c_r\nproperty float c_g\n\
            property float c_b\nend_header\n\
            0 0 0 255 0 10 0.5\n1 0 0 0 255 20 1.5\n1 1 0 0 0 30 2.5\n0 1 0 9 9 40 3.5\n\
            2 2 0 1 1 50 4.5\n\
            7 4 0 1 2 3 0.1 0.2 0.3\n8 3 1 4 2 0.4 0.5 0.6\n9 5 0 1 4 2 3 0.7 0.8 0.9\n";
        let want: Vec<String> = [
            "vertex_color",
            "vertex_w",
            "face_q",
            "face_c_color",
            "face_x",
        ]
        .map(String::from)
        .to_vec();
        let m = read_limited(&mut ply.as_bytes(), None, &want).unwrap();
        assert_eq!(
            m.indices,
            vec![
                [0, 1, 2],
                [0, 2, 3],
                [1, 4, 2],
                [0, 1, 4],
                [0, 4, 2],
                [0, 2, 3]
            ]
        );
        let get = |n: &str| m.attributes.iter().find(|a| a.name == n).unwrap();
        let col = get("vertex_color");
        assert_eq!((col.kind, col.channels), (AttributeKind::Vertex, 3));
        assert_eq!(col.data[..6], [255.0, 0.0, 10.0, 0.0, 255.0, 20.0]);
        assert_eq!(get("vertex_w").data, vec![0.5, 1.5, 2.5, 3.5, 4.5]);
        let q = get("face_q");
        assert_eq!((q.kind, q.channels), (AttributeKind::Face, 1));
        assert_eq!(q.data, vec![7.0, 7.0, 8.0, 9.0, 9.0, 9.0]);
        let c = get("face_c_color");
        assert_eq!(c.data[6..9], [0.4, 0.5, 0.6]);
        assert_eq!(c.data[15..], [0.7, 0.8, 0.9]);
        assert_eq!(m.attributes.len(), 4, "no face_x in the file");
        // Not asked for: none kept.
        assert!(
            read_from(&mut ply.as_bytes())
                .unwrap()
                .attributes
                .is_empty()
        );
        // Binary (uniform rows: the parallel reader's case), asked for: read sequentially.
        let dir = std::env::temp_dir().join(format!("luz-ply-attr-{}", std::process::id()));
        let p = dir.join("a.ply");
        std::fs::create_dir_all(&dir).unwrap();
        let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
            property float y\nproperty float z\nproperty float t_x\nelement face 1\n\
            property list uchar uint vertex_indices\nproperty float t_x\nend_header\n"
            .to_vec();
        for (i, v) in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
            .iter()
            .enumerate()
        {
            for c in v.iter().chain(&[i as f32 * 0.25]) {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.push(3);
        for i in [0u32, 1, 2] {
            b.extend_from_slice(&i.to_le_bytes());
        }
        b.extend_from_slice(&0.75f32.to_le_bytes());
        std::fs::write(&p, &b).unwrap();
        let m = read_with(&p, &["vertex_t".into(), "face_t".into()]).unwrap();
        assert_eq!(m.attributes[0].data, vec![0.0, 0.25, 0.5]);
        assert_eq!(m.attributes[1].data, vec![0.75]);
        assert!(read(&p).unwrap().attributes.is_empty());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bad_files_are_errors() {
        assert!(read_from(&mut "obj\n".as_bytes()).is_err());
        let short = ASCII.replace("3 0 2 1 0\n", "");
        assert!(read_from(&mut short.as_bytes()).is_err());
        let bad = ASCII.replace("3 0 2 1 0", "3 0 2 9 0");
        let e = read_from(&mut bad.as_bytes()).err().unwrap();
        assert!(format!("{e}").contains("indexes vertex 9"), "{e}");
    }
}
