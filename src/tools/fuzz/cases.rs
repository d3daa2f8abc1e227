//! Deterministic hostile cases: case `i` of seed `s` is always the same files and command.
//! Each case belongs to one class (counted separately in the outcome table).

use std::path::Path;

use crate::sampling::rng::mix64;

/// The repository's scenes and the small files they reference, embedded so that a case dir
/// reproduces the layout (`scenes/<sub>/…` with `scenes/meshes`, `scenes/textures`).
const SCENES: &[(&str, &str)] = &[
    (
        "scenes/cornell.toml",
        include_str!("../../../scenes/cornell.toml"),
    ),
    (
        "scenes/glossy_env.toml",
        include_str!("../../../scenes/glossy_env.toml"),
    ),
    (
        "scenes/many_lights.toml",
        include_str!("../../../scenes/many_lights.toml"),
    ),
    (
        "scenes/veach.toml",
        include_str!("../../../scenes/veach.toml"),
    ),
    (
        "scenes/lights/area.toml",
        include_str!("../../../scenes/lights/area.toml"),
    ),
    (
        "scenes/lights/constant.toml",
        include_str!("../../../scenes/lights/constant.toml"),
    ),
    (
        "scenes/lights/directional.toml",
        include_str!("../../../scenes/lights/directional.toml"),
    ),
    (
        "scenes/lights/envmap.toml",
        include_str!("../../../scenes/lights/envmap.toml"),
    ),
    (
        "scenes/lights/line.toml",
        include_str!("../../../scenes/lights/line.toml"),
    ),
    (
        "scenes/lights/point.toml",
        include_str!("../../../scenes/lights/point.toml"),
    ),
    (
        "scenes/lights/sphere.toml",
        include_str!("../../../scenes/lights/sphere.toml"),
    ),
    (
        "scenes/lights/spot.toml",
        include_str!("../../../scenes/lights/spot.toml"),
    ),
    (
        "scenes/lights/textured.toml",
        include_str!("../../../scenes/lights/textured.toml"),
    ),
    (
        "scenes/stiff/coplanar_area.toml",
        include_str!("../../../scenes/stiff/coplanar_area.toml"),
    ),
    (
        "scenes/stiff/degenerate.toml",
        include_str!("../../../scenes/stiff/degenerate.toml"),
    ),
    (
        "scenes/stiff/emitter_surface.toml",
        include_str!("../../../scenes/stiff/emitter_surface.toml"),
    ),
    (
        "scenes/stiff/env_plane.toml",
        include_str!("../../../scenes/stiff/env_plane.toml"),
    ),
    (
        "scenes/stiff/far.toml",
        include_str!("../../../scenes/stiff/far.toml"),
    ),
    (
        "scenes/stiff/grazing_point.toml",
        include_str!("../../../scenes/stiff/grazing_point.toml"),
    ),
    (
        "scenes/stiff/inside_sphere.toml",
        include_str!("../../../scenes/stiff/inside_sphere.toml"),
    ),
    (
        "scenes/stiff/tiny_sphere.toml",
        include_str!("../../../scenes/stiff/tiny_sphere.toml"),
    ),
    (
        "scenes/stiff/white_furnace.toml",
        include_str!("../../../scenes/stiff/white_furnace.toml"),
    ),
];

const ASSETS: &[(&str, &[u8])] = &[
    (
        "scenes/meshes/cube.obj",
        include_bytes!("../../../scenes/meshes/cube.obj"),
    ),
    (
        "scenes/textures/sky.exr",
        include_bytes!("../../../scenes/textures/sky.exr"),
    ),
    (
        "scenes/stiff/meshes/good_light.obj",
        include_bytes!("../../../scenes/stiff/meshes/good_light.obj"),
    ),
    (
        "scenes/stiff/meshes/degenerate_light.obj",
        include_bytes!("../../../scenes/stiff/meshes/degenerate_light.obj"),
    ),
    (
        "scenes/stiff/meshes/all_degenerate.obj",
        include_bytes!("../../../scenes/stiff/meshes/all_degenerate.obj"),
    ),
    (
        "scenes/stiff/meshes/nan_vertex.obj",
        include_bytes!("../../../scenes/stiff/meshes/nan_vertex.obj"),
    ),
];

/// How a case is executed by default.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Through the library in a worker process (many cases per process, `catch_unwind`).
    InProcess,
    /// As its own `luz` process (exit codes, signals, cases that reach OpenImageIO).
    Subprocess,
}

/// What a case may end with besides the always-allowed outcomes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Expect {
    /// 0 with a clean image, 0 with a warning, or 2 with a named message / memory estimate.
    Any,
    /// Exit 3 (stopped early, work saved) with the output written.
    Stopped,
    /// Exit 143 (a second SIGTERM).
    Forced,
}

/// What the harness sends to a running case.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Signal {
    None,
    /// SIGTERM once, after the render has started.
    TermOnce,
    /// SIGTERM twice.
    TermTwice,
}

/// One case: files to write into its folder, the `luz` arguments (run in that folder), how
/// to run it, and what it may end with.
#[derive(Clone, Debug)]
pub struct Case {
    pub id: u64,
    pub class: &'static str,
    /// What the mutation was, for failure reports.
    pub what: String,
    pub files: Vec<(String, Vec<u8>)>,
    /// Arguments after the binary; `{MAXMEM}` is replaced by `--max-memory` and its value (or
    /// dropped against a binary that predates the flag).
    pub args: Vec<String>,
    /// The scene (for in-process cases), relative to the case folder.
    pub scene: Option<String>,
    /// `--set` overrides of the scene (in-process cases apply them as load options).
    pub overrides: Vec<String>,
    /// Files the case may write (relative); anything else new in its folder is a failure.
    pub outputs: Vec<String>,
    pub mode: Mode,
    pub expect: Expect,
    pub signal: Signal,
}

/// SplitMix-style stream of one case.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64, id: u64) -> Self {
        Rng(mix64(seed ^ mix64(id.wrapping_add(0x9e37_79b9_7f4a_7c15))))
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        mix64(self.0)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
    pub fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

/// Numbers hostile to a renderer: zero, signs, f32 overflow, beyond Embree's range, tiny,
/// huge integers, NaN and infinities.
const NUMBERS: &[&str] = &[
    "0",
    "-1",
    "-0.0",
    "1e39",
    "-1e39",
    "1e30",
    "2e19",
    "1e16",
    "1e15",
    "1e-45",
    "nan",
    "inf",
    "-inf",
    "1e10",
    "0.5",
    "2",
    "65535",
    "4294967295",
    "100000",
    "-100000",
    "9223372036854775807",
    "3.4e38",
    "1e-30",
    "180",
    "0.001",
];

/// Whole-value replacements for arrays.
const ARRAYS: &[&str] = &[
    "[]",
    "[0, 0, 0]",
    "[0, 0]",
    "[1, 2, 3, 4]",
    "[nan, 0, 0]",
    "[1e39, 0, 0]",
    "[0, 1, 0]",
    "[0, -1, 0]",
    "[2e19, 0, 0]",
    "[-1, -1, -1]",
    "[2, 2, 2]",
    "[100000, 100000]",
    "[46000, 46000]",
    "[0, 1]",
    "[1, 0]",
    "[4294967295, 1]",
    "[1e5, 1e5]",
    "\"x\"",
];

/// Targeted edits: (TOML text appended or replacing, description). Appended tables replace
/// the base scene's by removing it first (see [`apply_targeted`]).
const TARGETED: &[(&str, &str)] = &[
    (
        "camera|from = [0, 5, 0]\nto = [0, 0, 0]",
        "top-down camera, default up",
    ),
    (
        "camera|from = [0, -5, 0]\nto = [0, 0, 0]",
        "bottom-up camera, default up",
    ),
    ("camera|from = [1, 2, 3]\nto = [1, 2, 3]", "from == to"),
    (
        "camera|from = [0, 0, 5]\nto = [0, 0, 0]\nup = [0, 0, 1]",
        "up parallel to the view",
    ),
    (
        "camera|from = [0, 0, 5]\nto = [0, 0, 0]\nup = [0, 0, 0]",
        "up = 0",
    ),
    (
        "camera|from = [0, 0, 1e19]\nto = [0, 0, 0]",
        "camera at 1e19",
    ),
    (
        "camera|from = [0, 0, 5]\nto = [0, 0, 0]\nresolution = [46000, 46000]",
        "46000² film",
    ),
    (
        "camera|from = [0, 0, 5]\nto = [0, 0, 0]\nfov = 1e39",
        "fov 1e39",
    ),
    ("render|ray_offset = 1e30", "ray_offset 1e30"),
    ("render|ray_offset = -1", "ray_offset -1"),
    ("film|spp = 0", "film.spp 0"),
    ("world|[[world]]\nscale = 0", "world scale 0"),
    ("world|[[world]]\nscale = 1e30", "world scale 1e30"),
    (
        "world|[[world]]\ntranslate = [1e16, 0, 0]",
        "world translate 1e16",
    ),
    (
        "world|[[world]]\nrotate = { axis = [0, 0, 0], angle = 30 }",
        "world rotate zero axis",
    ),
    (
        "add|[[lights]]\ntype = \"point\"\nposition = [0, 0, 2e19]\nintensity = [1, 1, 1]",
        "point light at 2e19",
    ),
    (
        "add|[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nintensity = [1e38, 1e38, 1e38]",
        "point light 1e38",
    ),
    (
        "add|[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\npower = [-5, 1, 1]",
        "negative power",
    ),
    (
        "add|[[lights]]\ntype = \"spot\"\nposition = [0, 1, 0]\nto = [0, 0, 0]\nintensity = [1, 1, 1]\ncone_angle = -10",
        "spot cone -10",
    ),
    (
        "add|[[lights]]\ntype = \"envmap\"\nfile = \"sky.exr\"\ntable = [100000, 100000]",
        "env table 1e5²",
    ),
    (
        "add|[[lights]]\ntype = \"constant\"\nradiance = [-1, 0, 0]",
        "negative constant radiance",
    ),
    (
        "add|[[lights]]\ntype = \"line\"\np0 = [0, 1, 0]\np1 = [0, 1, 0]\nintensity = [1, 1, 1]",
        "line light of zero length",
    ),
    (
        "add|[[lights]]\ntype = \"directional\"\ndirection = [0, 0, 0]\nirradiance = [1, 1, 1]",
        "directional zero direction",
    ),
    (
        "add|[[shapes]]\ntype = \"quad\"\ntransform = [{ rotate = { axis = [0, 0, 0], angle = 45 } }]",
        "quad with zero rotation axis",
    ),
    (
        "add|[[shapes]]\ntype = \"quad\"\ntransform = [{ scale = 0 }]",
        "quad scaled by 0",
    ),
    (
        "add|[[shapes]]\ntype = \"sphere\"\nradius = 1e39",
        "sphere radius 1e39",
    ),
    (
        "add|[[shapes]]\ntype = \"sphere\"\nradius = 1e20",
        "sphere radius 1e20",
    ),
    (
        "add|[[shapes]]\ntype = \"sphere\"\ncenter = [0, 0, 1e18]",
        "sphere at 1e18",
    ),
    (
        "add|[[shapes]]\ntype = \"sphere\"\n[shapes.emitter]\nemission = [-1, -1, -1]",
        "negative emission",
    ),
    (
        "add|[[shapes]]\ntype = \"sphere\"\n[shapes.emitter]\nemission = [1e38, 1e38, 1e38]\nemission_scale = 1e38",
        "emission overflow",
    ),
    (
        "add|[[shapes]]\ntype = \"quad\"\nmaterial = \"fz\"\n[materials.fz]\ntype = \"plastic\"\nreflectance = [2, 2, 2]",
        "plastic reflectance 2",
    ),
    (
        "add|[[shapes]]\ntype = \"quad\"\nmaterial = \"fz\"\n[materials.fz]\ntype = \"diffuse\"\nreflectance = [-0.5, 0.5, 0.5]",
        "negative reflectance",
    ),
    (
        "add|[[shapes]]\ntype = \"quad\"\nmaterial = \"fz\"\n[materials.fz]\ntype = \"diffuse\"\nreflectance = { texture = \"no-such.png\" }",
        "missing texture",
    ),
    (
        "add|[[shapes]]\ntype = \"ply\"\nfile = \"/dev/zero\"",
        "PLY /dev/zero",
    ),
    (
        "add|[[shapes]]\ntype = \"obj\"\nfile = \"/dev/zero\"",
        "OBJ /dev/zero",
    ),
    (
        "add|[[shapes]]\ntype = \"ply\"\nfile = \"/\"",
        "PLY a directory",
    ),
    (
        "add|[[shapes]]\ntype = \"instance\"\nmesh = \"nope\"",
        "instance of a missing mesh",
    ),
    ("film|output = \"scene.toml\"", "film.output onto an input"),
    (
        "film|output = \"../../victim.png\"",
        "film.output onto an unrelated file",
    ),
    ("render|seed = -1", "negative seed"),
    ("render|max_depth = 4294967295", "max_depth u32::MAX"),
    ("drop|film", "no [film] table"),
    ("drop|lights", "no lights"),
];

/// A case's files: (path relative to the case folder, bytes).
type Files = Vec<(String, Vec<u8>)>;

/// A file case: (class, what, files, how the scene uses the file).
type FileCase = (&'static str, String, Files, String);

fn ply_shape(f: &str) -> String {
    format!("[[shapes]]\ntype = \"ply\"\nfile = \"{f}\"\n")
}

fn obj_shape(f: &str) -> String {
    format!("[[shapes]]\ntype = \"obj\"\nfile = \"{f}\"\n")
}

fn tex_quad(f: &str) -> String {
    format!(
        "[[shapes]]\ntype = \"quad\"\nmaterial = \"fztex\"\n[materials.fztex]\ntype = \"diffuse\"\nreflectance = {{ texture = \"{f}\" }}\n"
    )
}

fn env_light(f: &str) -> String {
    format!("[[lights]]\ntype = \"envmap\"\nfile = \"{f}\"\n")
}

fn emit_quad(f: &str) -> String {
    format!("[[shapes]]\ntype = \"quad\"\n[shapes.emitter]\nemission = {{ texture = \"{f}\" }}\n")
}

fn one_file(name: &str, b: Vec<u8>) -> Files {
    vec![(name.to_string(), b)]
}

/// File cases: (class, what, files, how the scene uses the file).
fn mesh_or_image_case(r: &mut Rng) -> FileCase {
    let k = r.below(22);
    if k < 11 {
        mesh_case(k, r)
    } else {
        image_case(k, r)
    }
}

/// File cases 0–10 (meshes and MTLs, mostly).
fn mesh_case(k: usize, r: &mut Rng) -> FileCase {
    match k {
        0 => (
            "ply",
            "PLY claiming 10^12 vertices".into(),
            one_file("m.ply", ply_huge_claim()),
            ply_shape("m.ply"),
        ),
        1 => (
            "ply",
            "PLY with a fractional index".into(),
            one_file("m.ply", ply_ascii("3 0 1.5 2\n")),
            ply_shape("m.ply"),
        ),
        2 => (
            "ply",
            "PLY with index out of range".into(),
            one_file("m.ply", ply_ascii("3 0 1 99\n")),
            ply_shape("m.ply"),
        ),
        3 => (
            "ply",
            "PLY mutated bytes".into(),
            one_file("m.ply", flip_bytes(r, ply_binary())),
            ply_shape("m.ply"),
        ),
        4 => (
            "ply",
            "PLY truncated".into(),
            one_file("m.ply", truncate(r, ply_binary())),
            ply_shape("m.ply"),
        ),
        5 => (
            "ply",
            "PLY.gz with a bad CRC".into(),
            one_file("m.ply.gz", gz_bad_crc(ply_binary())),
            ply_shape("m.ply.gz"),
        ),
        6 => (
            "ply",
            "PLY.gz without its trailer".into(),
            one_file("m.ply.gz", gz_no_trailer(ply_binary())),
            ply_shape("m.ply.gz"),
        ),
        7 => (
            "ply",
            "PLY header mutated".into(),
            one_file("m.ply", mutate_header(r, ply_binary())),
            ply_shape("m.ply"),
        ),
        8 => (
            "obj",
            "MTL Kd nan".into(),
            obj_with_mtl("Kd nan 0.5 0.5\n"),
            obj_shape("m.obj"),
        ),
        9 => (
            "obj",
            "MTL Kd -1 / Ke -1".into(),
            obj_with_mtl(r.pick::<&str>(&[
                "Kd -1 0.5 0.5\n",
                "Ke -1 0 0\n",
                "Ks 2 2 2\n",
                "Ns nan\n",
            ])),
            obj_shape("m.obj"),
        ),
        _ => (
            "obj",
            "missing MTL".into(),
            one_file(
                "m.obj",
                OBJ.replace("usemtl", "mtllib gone.mtl\nusemtl")
                    .into_bytes(),
            ),
            obj_shape("m.obj"),
        ),
    }
}

/// File cases 11–21 (images, mostly).
fn image_case(k: usize, r: &mut Rng) -> FileCase {
    match k {
        11 => (
            "obj",
            "garbage MTL".into(),
            {
                let mut v = obj_with_mtl("");
                v[1].1 = garbage(r, 300);
                v
            },
            obj_shape("m.obj"),
        ),
        12 => (
            "obj",
            "OBJ mutated bytes".into(),
            one_file("m.obj", flip_bytes(r, OBJ.as_bytes().to_vec())),
            obj_shape("m.obj"),
        ),
        13 => (
            "image",
            "PNG claiming 100000² as env map".into(),
            one_file("big.png", png_claim(100_000, 100_000)),
            env_light("big.png"),
        ),
        14 => (
            "image",
            "PNG claiming 100000² as texture".into(),
            one_file("big.png", png_claim(100_000, 100_000)),
            tex_quad("big.png"),
        ),
        15 => (
            "image",
            "HDR claiming 2e9²".into(),
            one_file("big.hdr", hdr_claim()),
            r.pick(&[env_light("big.hdr"), tex_quad("big.hdr")]).clone(),
        ),
        16 => (
            "image",
            "truncated PNG texture".into(),
            one_file("t.png", truncate_at(small_png(), 0.6)),
            tex_quad("t.png"),
        ),
        17 => (
            "image",
            "PNG header mutated".into(),
            one_file("t.png", mutate_header(r, small_png())),
            r.pick(&[env_light("t.png"), tex_quad("t.png"), emit_quad("t.png")])
                .clone(),
        ),
        18 => (
            "image",
            "EXR with NaN and negative texels".into(),
            one_file("bad.exr", bad_texel_exr()),
            r.pick(&[
                env_light("bad.exr"),
                tex_quad("bad.exr"),
                emit_quad("bad.exr"),
            ])
            .clone(),
        ),
        19 => (
            "image",
            "env map /dev/zero".into(),
            vec![],
            env_light("/dev/zero"),
        ),
        20 => (
            "image",
            "texture /dev/zero".into(),
            vec![],
            tex_quad("/dev/zero"),
        ),
        _ => (
            "image",
            "EXR mutated bytes".into(),
            one_file("m.exr", flip_bytes(r, bad_texel_exr())),
            r.pick(&[env_light("m.exr"), tex_quad("m.exr")]).clone(),
        ),
    }
}

const OBJ: &str = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl fzm\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";

fn obj_with_mtl(line: &str) -> Vec<(String, Vec<u8>)> {
    vec![
        ("m.obj".into(), format!("mtllib m.mtl\n{OBJ}").into_bytes()),
        (
            "m.mtl".into(),
            format!("newmtl fzm\nKd 0.5 0.5 0.5\n{line}").into_bytes(),
        ),
    ]
}

fn ply_ascii(face: &str) -> Vec<u8> {
    format!(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
         element face 1\nproperty list uchar int vertex_indices\nend_header\n-1 -1 0\n1 -1 0\n0 1 0\n{face}"
    )
    .into_bytes()
}

fn ply_binary() -> Vec<u8> {
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n\
        property float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
        .to_vec();
    for p in [
        [-1.0f32, -1.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
    ] {
        for c in p {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    for t in [[0i32, 1, 2], [0, 2, 3]] {
        b.push(3);
        for i in t {
            b.extend_from_slice(&i.to_le_bytes());
        }
    }
    b
}

/// The 172-byte kind of file: a header claiming 10^12 vertices.
pub fn ply_huge_claim() -> Vec<u8> {
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n\
        property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        .to_vec();
    b.extend_from_slice(&[0u8; 24]);
    b
}

fn gz(data: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(data).expect("in memory");
    e.finish().expect("in memory")
}

fn gz_bad_crc(data: Vec<u8>) -> Vec<u8> {
    let mut g = gz(&data);
    let n = g.len();
    g[n - 8] ^= 0x5a;
    g
}

fn gz_no_trailer(data: Vec<u8>) -> Vec<u8> {
    let mut g = gz(&data);
    g.truncate(g.len() - 8);
    g
}

fn png_chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let mut crc = flate2::Crc::new();
    crc.update(kind);
    crc.update(data);
    out.extend_from_slice(&crc.sum().to_be_bytes());
}

/// A ~100-byte PNG whose IHDR claims `w`×`h` RGB pixels.
pub fn png_claim(w: u32, h: u32) -> Vec<u8> {
    let mut b = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    png_chunk(&mut b, b"IHDR", &ihdr);
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
    std::io::Write::write_all(&mut z, &[0u8; 64]).expect("in memory");
    png_chunk(&mut b, b"IDAT", &z.finish().expect("in memory"));
    png_chunk(&mut b, b"IEND", &[]);
    b
}

fn small_png() -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut e = png::Encoder::new(&mut out, 16, 16);
        e.set_color(png::ColorType::Rgb);
        e.set_depth(png::BitDepth::Eight);
        let mut w = e.write_header().expect("in memory");
        let data: Vec<u8> = (0..16 * 16 * 3).map(|i| (i * 37 % 251) as u8).collect();
        w.write_image_data(&data).expect("in memory");
    }
    out
}

fn hdr_claim() -> Vec<u8> {
    let mut b = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2000000000 +X 2000000000\n".to_vec();
    b.extend_from_slice(&[2, 2, 0, 16, 128, 128, 128, 128]);
    b
}

fn bad_texel_exr() -> Vec<u8> {
    let img = crate::output::RgbImage {
        width: 8,
        height: 4,
        pixels: (0..32)
            .map(|i| match i % 5 {
                0 => [f32::NAN, 0.5, 0.5],
                1 => [-1.0, 0.2, 0.2],
                2 => [f32::INFINITY, 0.0, 0.0],
                3 => [3.0, 2.0, 1.0],
                _ => [0.3, 0.3, 0.3],
            })
            .collect(),
    };
    let dir = std::env::temp_dir().join(format!("luz-fuzz-exr-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let p = dir.join(format!(
        "b{:x}.exr",
        mix64(
            std::time::UNIX_EPOCH
                .elapsed()
                .map_or(0, |d| d.as_nanos() as u64)
        )
    ));
    crate::output::write_exr(&p, &img, &Default::default()).expect("temp EXR");
    let bytes = std::fs::read(&p).expect("temp EXR");
    let _ = std::fs::remove_file(&p);
    bytes
}

fn flip_bytes(r: &mut Rng, mut b: Vec<u8>) -> Vec<u8> {
    for _ in 0..1 + r.below(4) {
        let i = r.below(b.len());
        b[i] = r.next_u64() as u8;
    }
    b
}

fn truncate(r: &mut Rng, mut b: Vec<u8>) -> Vec<u8> {
    let n = r.below(b.len());
    b.truncate(n);
    b
}

fn truncate_at(mut b: Vec<u8>, f: f64) -> Vec<u8> {
    let n = (b.len() as f64 * f) as usize;
    b.truncate(n);
    b
}

/// Changes a byte in the first 48 (where the headers' sizes and counts live).
fn mutate_header(r: &mut Rng, mut b: Vec<u8>) -> Vec<u8> {
    let n = b.len().min(48);
    for _ in 0..1 + r.below(3) {
        let i = r.below(n);
        b[i] = *r.pick(&[b'9', b'0', 0xff, 0x00, 0x7f, b' ', b'\n', b'-']);
    }
    b
}

fn garbage(r: &mut Rng, n: usize) -> Vec<u8> {
    (0..n).map(|_| r.next_u64() as u8).collect()
}

/// Every numeric leaf and array of a TOML value, as paths for `--set`-style edits.
fn leaves(v: &toml::Value, path: &mut Vec<String>, out: &mut Vec<(Vec<String>, bool)>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                path.push(k.clone());
                leaves(v, path, out);
                path.pop();
            }
        }
        toml::Value::Array(a) => {
            out.push((path.clone(), true));
            for (i, v) in a.iter().enumerate() {
                path.push(i.to_string());
                leaves(v, path, out);
                path.pop();
            }
        }
        toml::Value::Integer(_) | toml::Value::Float(_) => out.push((path.clone(), false)),
        _ => {}
    }
}

fn get_mut<'a>(v: &'a mut toml::Value, path: &[String]) -> Option<&'a mut toml::Value> {
    let mut cur = v;
    for p in path {
        cur = match cur {
            toml::Value::Table(t) => t.get_mut(p)?,
            toml::Value::Array(a) => a.get_mut(p.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(cur)
}

fn parse_value(s: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {s}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(s.into()))
}

/// A scene with one value replaced by a hostile number or array.
fn mutate_value(r: &mut Rng, text: &str) -> (String, String, bool) {
    let Ok(table) = toml::from_str::<toml::Table>(text) else {
        return (text.to_string(), "unparsable base".into(), false);
    };
    let mut v = toml::Value::Table(table);
    let mut all = Vec::new();
    leaves(&v, &mut Vec::new(), &mut all);
    if all.is_empty() {
        return (text.into(), "no numbers".into(), false);
    }
    let mut what = Vec::new();
    let mut resolution = false;
    for _ in 0..1 + r.below(2) {
        let (path, is_array) = r.pick(&all).clone();
        let new = if is_array && r.below(2) == 0 {
            r.pick(ARRAYS).to_string()
        } else {
            r.pick(NUMBERS).to_string()
        };
        resolution |= path.iter().any(|p| p == "resolution");
        if let Some(slot) = get_mut(&mut v, &path) {
            *slot = parse_value(&new);
        }
        what.push(format!("{} = {new}", path.join(".")));
    }
    let out = toml::to_string(&v).unwrap_or_else(|_| text.to_string());
    (out, what.join("; "), resolution)
}

/// Byte-level damage to the TOML text (syntax errors, cut files).
fn mutate_text(r: &mut Rng, text: &str) -> (String, String) {
    let mut b = text.as_bytes().to_vec();
    match r.below(3) {
        0 => {
            let n = r.below(b.len());
            b.truncate(n);
            (
                String::from_utf8_lossy(&b).into_owned(),
                format!("truncated at {n}"),
            )
        }
        1 => {
            let i = r.below(b.len());
            b.remove(i);
            (
                String::from_utf8_lossy(&b).into_owned(),
                format!("byte {i} deleted"),
            )
        }
        _ => {
            let i = r.below(b.len());
            b[i] = *r.pick(b"[]=\"{}.,#0\n");
            (
                String::from_utf8_lossy(&b).into_owned(),
                format!("byte {i} replaced"),
            )
        }
    }
}

/// Removes the top-level table or array `name` (and its sub-tables) from the TOML.
fn drop_table(text: &str, name: &str) -> String {
    match toml::from_str::<toml::Table>(text) {
        Ok(mut t) => {
            t.remove(name);
            toml::to_string(&t).unwrap_or_default()
        }
        Err(_) => text.into(),
    }
}

fn apply_targeted(text: &str, edit: &str) -> String {
    let (kind, body) = edit.split_once('|').expect("kind|body");
    match kind {
        "add" => format!("{text}\n{body}\n"),
        "drop" => drop_table(text, body),
        "world" => format!("{}\n{body}\n", drop_table(text, "world")),
        table => {
            // Merge the edit's keys into the table (edit wins).
            let Ok(mut t) = toml::from_str::<toml::Table>(text) else {
                return text.into();
            };
            let add: toml::Table = toml::from_str(body).expect("targeted edit is TOML");
            let entry = t
                .entry(table)
                .or_insert_with(|| toml::Value::Table(Default::default()));
            if let toml::Value::Table(e) = entry {
                for (k, v) in add {
                    e.insert(k, v);
                }
            }
            toml::to_string(&t).unwrap_or_default()
        }
    }
}

/// The files every scene case carries: the embedded assets, at their repository paths.
fn assets() -> Vec<(String, Vec<u8>)> {
    ASSETS
        .iter()
        .map(|(p, b)| (p.to_string(), b.to_vec()))
        .collect()
}

/// A small render of the scene: 12×12 unless the mutation set the resolution itself.
fn small(resolution_mutated: bool) -> Vec<String> {
    if resolution_mutated {
        vec![]
    } else {
        vec!["camera.resolution=[12,12]".into()]
    }
}

fn render_args(scene: &str, overrides: &[String], extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = vec![
        "render".into(),
        scene.into(),
        "-o".into(),
        "out/x.exr".into(),
    ];
    a.extend(["--spp", "1", "--threads", "1", "{MAXMEM}"].map(String::from));
    for o in overrides {
        a.push("--set".into());
        a.push(o.clone());
    }
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

// One argument per part of a case; a struct for them would only repeat `Case`.
#[allow(clippy::too_many_arguments)]
fn scene_case(
    id: u64,
    class: &'static str,
    what: String,
    scene_path: &str,
    text: String,
    mut files: Vec<(String, Vec<u8>)>,
    overrides: Vec<String>,
    mode: Mode,
) -> Case {
    files.push((scene_path.to_string(), text.into_bytes()));
    Case {
        id,
        class,
        what,
        files,
        args: render_args(scene_path, &overrides, &[]),
        scene: Some(scene_path.to_string()),
        overrides,
        outputs: vec!["out/x.exr".into(), "out/x.png".into()],
        mode,
        expect: Expect::Any,
        signal: Signal::None,
    }
}

/// A CLI case: what it tries, its command line, the outputs it may write, the expected
/// exit class and the signal sent.
type CliSpec = (
    &'static str,
    &'static [&'static str],
    &'static [&'static str],
    Expect,
    Signal,
);

const CLI_SCENE: &str = "scenes/cornell.toml";

/// `luz render` of the small Cornell box with `extra` flags.
fn plain(extra: &[&str]) -> Vec<String> {
    let mut a = vec!["render", CLI_SCENE, "-o", "out/x.exr", "{MAXMEM}"];
    a.extend_from_slice(&["--set", "camera.resolution=[12,12]"]);
    a.extend_from_slice(extra);
    a.iter().map(|s| s.to_string()).collect()
}

fn outs(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// The command-line cases (always subprocesses: they check exit codes).
fn cli_case(id: u64, r: &mut Rng) -> Case {
    let mut files = assets();
    files.push((CLI_SCENE.into(), SCENES[0].1.as_bytes().to_vec()));
    let k = r.below(CLI_ROWS.len());
    let (what, args, outputs, expect, signal) = CLI_ROWS[k];
    if what == ZERO_SIZE_MESH_CASE {
        files.push((
            "p.obj".into(),
            b"v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n".to_vec(),
        ));
    }
    Case {
        id,
        class: "cli",
        what: what.into(),
        files,
        args: cli_args(args),
        scene: None,
        overrides: vec![],
        outputs: outs(outputs),
        mode: Mode::Subprocess,
        expect,
        signal,
    }
}

/// A row's arguments: a leading `@` stands for [`plain`]'s render of the small Cornell box.
fn cli_args(args: &[&str]) -> Vec<String> {
    match args.split_first() {
        Some((&"@", rest)) => plain(rest),
        _ => outs(args),
    }
}

/// The outputs of a render of the small Cornell box.
const XO: &[&str] = &["out/x.exr", "out/x.png"];

/// The case that also writes `p.obj`, a mesh whose one triangle has zero area.
const ZERO_SIZE_MESH_CASE: &str = "bvh-check on a zero-size mesh";

/// The CLI cases, one row each: what it tries, its command line, the outputs it may write,
/// the expected exit class and the signal sent. `two SIGTERMs` renders 1024² on one thread, so
/// that the second signal arrives inside the first pass.
#[rustfmt::skip]
const CLI_ROWS: [CliSpec; 24] = [
    ("--spp 0", &["@", "--spp", "0"], &[], Expect::Any, Signal::None),
    ("--time nan", &["@", "--time", "nan", "--spp", "2"], XO, Expect::Any, Signal::None),
    ("--time inf", &["@", "--time", "inf", "--spp", "2"], XO, Expect::Any, Signal::None),
    ("--threads 10000", &["@", "--threads", "10000", "--spp", "1"], XO, Expect::Any, Signal::None),
    ("--crop 0,0,4,4", &["@", "--crop", "0,0,4,4", "--spp", "1"], XO, Expect::Any, Signal::None),
    ("--crop 8,8,4,4", &["@", "--crop", "8,8,4,4", "--spp", "1"], &[], Expect::Any, Signal::None),
    ("-o scene.toml", &["render", CLI_SCENE, "-o", CLI_SCENE, "--spp", "1", "--set", "camera.resolution=[12,12]"], &[], Expect::Any, Signal::None),
    ("-o x.jpg", &["render", CLI_SCENE, "-o", "out/x.jpg", "--spp", "1"], &[], Expect::Any, Signal::None),
    ("-o DIR/", &["render", CLI_SCENE, "-o", "out/", "--spp", "1", "--set", "camera.resolution=[12,12]"], &[], Expect::Any, Signal::None),
    ("-o unwritable", &["render", CLI_SCENE, "-o", "/proc/luz-fuzz.exr", "--spp", "1", "--set", "camera.resolution=[12,12]"], &[], Expect::Any, Signal::None),
    ("sky --width 4294967295", &["sky", "-o", "out/sky.exr", "--width", "4294967295"], &["out/sky.exr"], Expect::Any, Signal::None),
    ("sky --width 0", &["sky", "-o", "out/sky.exr", "--width", "0"], &["out/sky.exr"], Expect::Any, Signal::None),
    ("SIGTERM during a render", &["@", "--spp", "100000"], XO, Expect::Stopped, Signal::TermOnce),
    ("two SIGTERMs", &["render", CLI_SCENE, "-o", "out/x.exr", "{MAXMEM}", "--spp", "100000", "--threads", "1", "--set", "camera.resolution=[1024,1024]"], XO, Expect::Forced, Signal::TermTwice),
    ("--part stopped by --time 0", &["@", "--part", "0/2", "--spp", "6", "--time", "0", "-o", "out/p.exr"], &["out/p.exr"], Expect::Stopped, Signal::None),
    ("SIGTERM during a part", &["@", "--part", "1/2", "--spp", "100000", "-o", "out/p.exr"], &["out/p.exr"], Expect::Stopped, Signal::TermOnce),
    ("reference --spp 0", &["reference", CLI_SCENE, "-o", "out/x.exr", "{MAXMEM}", "--set", "camera.resolution=[12,12]", "--spp", "0"], &[], Expect::Any, Signal::None),
    ("diff --window", &["diff", "scenes/textures/sky.exr", "scenes/textures/sky.exr", "--window", "0,0,4,4"], &[], Expect::Any, Signal::None),
    ("bvh-check on a zero-size mesh", &["bvh-check", "p.obj", "--rays", "200"], &[], Expect::Any, Signal::None),
    ("merge of a non-part", &["merge", "scenes/textures/sky.exr", "-o", "out/m.exr"], &[], Expect::Any, Signal::None),
    ("--max-memory 1K", &["@", "--max-memory", "1K", "--spp", "1"], &[], Expect::Any, Signal::None),
    ("render a directory", &["render", "scenes", "-o", "out/x.exr"], &[], Expect::Any, Signal::None),
    ("render /dev/zero", &["render", "/dev/zero", "-o", "out/x.exr"], &[], Expect::Any, Signal::None),
    ("converge --spp 0", &["converge", CLI_SCENE, "--reference", "scenes/textures/sky.exr", "--variant", "a=", "--spp", "0", "--out", "out/c"], &[], Expect::Any, Signal::None),
];

/// Case `id` of the run seeded `seed`.
pub fn generate(seed: u64, id: u64) -> Case {
    let mut r = Rng::new(seed, id);
    let (scene_path, base) = *r.pick(SCENES);
    // One case in eight is a command-line case, the rest are scene and file cases.
    match id % 8 {
        0 => cli_case(id, &mut r),
        1 | 2 => {
            let (text, what, res) = mutate_value(&mut r, base);
            scene_case(
                id,
                "scene value",
                format!("{scene_path}: {what}"),
                scene_path,
                text,
                assets(),
                small(res),
                Mode::InProcess,
            )
        }
        3 => {
            let (text, what) = mutate_text(&mut r, base);
            scene_case(
                id,
                "scene text",
                format!("{scene_path}: {what}"),
                scene_path,
                text,
                assets(),
                small(false),
                Mode::InProcess,
            )
        }
        4 | 5 => {
            let (edit, what) = TARGETED[(id / 8 + seed) as usize % TARGETED.len()];
            // Paths in the edits are relative to the scene's folder.
            let depth = scene_path.matches('/').count();
            let up = "../".repeat(depth - 1);
            let name = Path::new(scene_path)
                .file_name()
                .expect("file")
                .to_string_lossy();
            let text = apply_targeted(base, edit)
                .replace("\"sky.exr\"", &format!("\"{up}textures/sky.exr\""))
                .replace("\"scene.toml\"", &format!("\"{name}\""))
                .replace("\"../../victim.png\"", &format!("\"../{up}victim.png\""));
            let res = edit.contains("resolution");
            let mut files = assets();
            // A file the scene does not reference, which film.output must not replace.
            files.push(("victim.png".into(), b"not an image luz wrote".to_vec()));
            let mut c = scene_case(
                id,
                "targeted",
                format!("{scene_path}: {what}"),
                scene_path,
                text,
                files,
                small(res),
                Mode::InProcess,
            );
            if what.starts_with("film.output") {
                // Without -o, so that film.output is what decides.
                c.args.retain(|a| a != "-o" && a != "out/x.exr");
                c.mode = Mode::Subprocess;
            }
            c
        }
        _ => {
            let (class, what, mut files, add) = mesh_or_image_case(&mut r);
            // Files next to the scene (relative references resolve from its folder).
            let dir = Path::new(scene_path)
                .parent()
                .expect("scenes/...")
                .to_string_lossy()
                .into_owned();
            for f in &mut files {
                f.0 = format!("{dir}/{}", f.0);
            }
            files.extend(assets());
            let text = format!("{base}\n{add}");
            // Every in-process case runs in a worker process, so a crash in Embree or
            // OpenImageIO is caught as that case's signal; a quarter of the image cases also
            // run as their own `luz` process, for the exit codes of the OpenImageIO path.
            let mode = if class == "image" && r.below(4) == 0 {
                Mode::Subprocess
            } else {
                Mode::InProcess
            };
            scene_case(
                id,
                class,
                format!("{scene_path}: {what}"),
                scene_path,
                text,
                files,
                small(false),
                mode,
            )
        }
    }
}
