//! Mitsuba 3 scene XML → a tree of plugin objects with typed properties, as Mitsuba's parser
//! reads it: scene versions 2.x and 3.x; `<default>` and `$name` substitution (command-line
//! `-D name=value` wins over `<default>`); `<include>` (its objects join the including
//! parent); `<path>` (prepended to the file resolver); `id` / `<ref>`; transforms composed in
//! document order (each step applies after the previous ones, `T = step · T`).
//!
//! Every property remembers where it was written; [`Obj::finish`] turns a property that no
//! plugin read into an error naming file, line, plugin and parameter.

use std::cell::Cell;
use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use glam::{DMat4, DVec3};

/// A place in a scene file.
#[derive(Clone, Debug)]
pub struct Loc {
    pub file: Arc<PathBuf>,
    pub line: u32,
}

impl fmt::Display for Loc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.file.display(), self.line)
    }
}

/// A `<spectrum>` value.
#[derive(Clone, Debug, PartialEq)]
pub enum Spectrum {
    Uniform(f64),
    /// Ascending wavelengths (nm) and their values.
    List(Vec<f64>, Vec<f64>),
}

#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
    Rgb(DVec3),
    Spectrum(Spectrum),
    /// `<point>` and `<vector>`.
    Vector(DVec3),
    Transform(DMat4),
}

impl Value {
    fn kind(&self) -> &'static str {
        match self {
            Value::Bool(_) => "boolean",
            Value::Int(_) => "integer",
            Value::Float(_) => "float",
            Value::Str(_) => "string",
            Value::Rgb(_) => "rgb",
            Value::Spectrum(_) => "spectrum",
            Value::Vector(_) => "point/vector",
            Value::Transform(_) => "transform",
        }
    }
}

/// One named property of an object.
#[derive(Debug)]
pub struct Prop {
    pub name: String,
    pub value: Value,
    pub loc: Loc,
    used: Cell<bool>,
}

/// A plugin object: `<bsdf type="diffuse">`, `<shape type="obj">`, ...
#[derive(Debug)]
pub struct Obj {
    /// The element: `bsdf`, `shape`, `emitter`, `texture`, `sensor`, `film`, `sampler`,
    /// `rfilter`, `integrator`, ...
    pub tag: String,
    /// The `type` attribute.
    pub plugin: String,
    pub id: Option<String>,
    pub props: Vec<Prop>,
    pub children: Vec<Child>,
    pub loc: Loc,
}

/// A nested object (or `<ref>`), with the parameter name it is passed as, if any.
#[derive(Debug)]
pub struct Child {
    pub name: Option<String>,
    pub obj: Rc<Obj>,
    pub loc: Loc,
    used: Cell<bool>,
}

impl Obj {
    fn prop(&self, name: &str) -> Option<&Prop> {
        let p = self.props.iter().find(|p| p.name == name)?;
        p.used.set(true);
        Some(p)
    }

    /// Names this object in messages: `bsdf "roughplastic"`.
    pub fn what(&self) -> String {
        if self.plugin.is_empty() {
            return format!("<{}>", self.tag);
        }
        format!("{} \"{}\"", self.tag, self.plugin)
    }

    pub fn has(&self, name: &str) -> bool {
        self.props.iter().any(|p| p.name == name)
            || self
                .children
                .iter()
                .any(|c| c.name.as_deref() == Some(name))
    }

    /// The raw value of a property, marking it read.
    pub fn value(&self, name: &str) -> Option<(&Value, &Loc)> {
        self.prop(name).map(|p| (&p.value, &p.loc))
    }

    fn type_error(&self, p: &Prop, want: &str) -> anyhow::Error {
        anyhow!(
            "{}: {}: parameter `{}` must be {want}, got a {}",
            p.loc,
            self.what(),
            p.name,
            p.value.kind()
        )
    }

    pub fn float(&self, name: &str) -> Result<Option<f64>> {
        let Some(p) = self.prop(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Float(f) => Ok(Some(f)),
            Value::Int(i) => Ok(Some(i as f64)),
            _ => Err(self.type_error(p, "a float")),
        }
    }

    pub fn float_or(&self, name: &str, default: f64) -> Result<f64> {
        Ok(self.float(name)?.unwrap_or(default))
    }

    pub fn int(&self, name: &str) -> Result<Option<i64>> {
        let Some(p) = self.prop(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Int(i) => Ok(Some(i)),
            _ => Err(self.type_error(p, "an integer")),
        }
    }

    pub fn bool_or(&self, name: &str, default: bool) -> Result<bool> {
        let Some(p) = self.prop(name) else {
            return Ok(default);
        };
        match p.value {
            Value::Bool(b) => Ok(b),
            _ => Err(self.type_error(p, "a boolean")),
        }
    }

    pub fn string(&self, name: &str) -> Result<Option<String>> {
        let Some(p) = self.prop(name) else {
            return Ok(None);
        };
        match &p.value {
            Value::Str(s) => Ok(Some(s.clone())),
            _ => Err(self.type_error(p, "a string")),
        }
    }

    pub fn vector(&self, name: &str) -> Result<Option<DVec3>> {
        let Some(p) = self.prop(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Vector(v) => Ok(Some(v)),
            _ => Err(self.type_error(p, "a point or vector")),
        }
    }

    pub fn transform(&self, name: &str) -> Result<Option<DMat4>> {
        let Some(p) = self.prop(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Transform(m) => Ok(Some(m)),
            _ => Err(self.type_error(p, "a transform")),
        }
    }

    /// The nested object passed as parameter `name` (`<texture name="reflectance" ...>`).
    pub fn child_named(&self, name: &str) -> Option<&Rc<Obj>> {
        let c = self
            .children
            .iter()
            .find(|c| c.name.as_deref() == Some(name))?;
        c.used.set(true);
        Some(&c.obj)
    }

    /// Nested objects of element `tag` (`bsdf`, `emitter`, ...) not passed by name, marking
    /// them read.
    pub fn children_tagged<'a>(&'a self, tag: &'a str) -> impl Iterator<Item = &'a Rc<Obj>> {
        self.children
            .iter()
            .filter(move |c| c.obj.tag == tag && c.name.is_none())
            .inspect(|c| c.used.set(true))
            .map(|c| &c.obj)
    }

    /// Every nested object of element `tag`, whatever name it is passed as (Mitsuba's
    /// `props.objects()`), marking them read.
    pub fn children_any_name<'a>(&'a self, tag: &'a str) -> impl Iterator<Item = &'a Rc<Obj>> {
        self.children
            .iter()
            .filter(move |c| c.obj.tag == tag)
            .inspect(|c| c.used.set(true))
            .map(|c| &c.obj)
    }

    /// Marks a property read without interpreting it (parameters that do not change the
    /// image, listed under `-v`).
    pub fn accept(&self, name: &str) -> Option<String> {
        let p = self.prop(name)?;
        Some(match &p.value {
            Value::Str(s) => s.clone(),
            v => format!("{v:?}"),
        })
    }

    /// Errors on the first property or nested object that no plugin read.
    pub fn finish(&self) -> Result<()> {
        if let Some(p) = self.props.iter().find(|p| !p.used.get()) {
            bail!(
                "{}: {} has no supported parameter `{}` ({}); luz does not support it",
                p.loc,
                self.what(),
                p.name,
                p.value.kind()
            );
        }
        if let Some(c) = self.children.iter().find(|c| !c.used.get()) {
            bail!(
                "{}: {} does not take a nested {}{}",
                c.loc,
                self.what(),
                c.obj.what(),
                c.name
                    .as_ref()
                    .map(|n| format!(" named `{n}`"))
                    .unwrap_or_default()
            );
        }
        Ok(())
    }
}

/// A parsed scene: its top-level objects in document order (includes expanded).
#[derive(Debug)]
pub struct Document {
    pub objects: Vec<Rc<Obj>>,
    /// The `<scene>` element's own parameters (from every file read), as an object with no
    /// plugin, so that they are read and checked as any object's are.
    pub scene: Obj,
    /// Every file read (the scene and its includes), for hashing and `-v`.
    pub files: Vec<PathBuf>,
    /// Folders searched for relative file names, most recent `<path>` first, the scene's own
    /// folder last.
    pub search: Vec<PathBuf>,
}

impl Document {
    /// Finds a file named in the scene as Mitsuba's file resolver does.
    pub fn resolve(&self, name: &str) -> Option<PathBuf> {
        resolve_in(&self.search, name)
    }
}

fn resolve_in(search: &[PathBuf], name: &str) -> Option<PathBuf> {
    let p = Path::new(name);
    if p.is_absolute() {
        return p.exists().then(|| p.to_path_buf());
    }
    search.iter().map(|d| d.join(p)).find(|c| c.exists())
}

struct Parser {
    params: HashMap<String, String>,
    ids: HashMap<String, Rc<Obj>>,
    search: Vec<PathBuf>,
    files: Vec<PathBuf>,
    depth: usize,
    /// The `<scene>` parameters read so far, and where the first `<scene>` is.
    scene_props: Vec<Prop>,
    scene_loc: Option<Loc>,
}

/// Parses `path` with `-D name=value` definitions.
pub fn parse_file(path: &Path, defines: &[String]) -> Result<Document> {
    let mut params = HashMap::new();
    for d in defines {
        let (k, v) = d
            .split_once('=')
            .ok_or_else(|| anyhow!("-D `{d}` is not of the form name=value"))?;
        params.insert(k.to_string(), v.to_string());
    }
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut p = Parser {
        params,
        ids: HashMap::new(),
        search: vec![if dir.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            dir
        }],
        files: Vec::new(),
        depth: 0,
        scene_props: Vec::new(),
        scene_loc: None,
    };
    let mut objects = Vec::new();
    p.file(path, &mut objects)?;
    let scene = Obj {
        tag: "scene".to_string(),
        plugin: String::new(),
        id: None,
        props: p.scene_props,
        children: Vec::new(),
        loc: p.scene_loc.expect("a parsed file has a <scene>"),
    };
    Ok(Document {
        scene,
        objects: objects.into_iter().map(|c| c.obj).collect(),
        files: p.files,
        search: p.search,
    })
}

const OBJECT_TAGS: &[&str] = &[
    "bsdf",
    "shape",
    "emitter",
    "texture",
    "sensor",
    "film",
    "sampler",
    "rfilter",
    "integrator",
    "medium",
    "phase",
    "volume",
];

impl Parser {
    fn file(&mut self, path: &Path, out: &mut Vec<Child>) -> Result<()> {
        if self.depth > 32 {
            bail!("{}: includes nest more than 32 deep", path.display());
        }
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read scene file {}", path.display()))?;
        self.files.push(path.to_path_buf());
        let doc = roxmltree::Document::parse(&text)
            .map_err(|e| anyhow!("{}: not valid XML: {e}", path.display()))?;
        let file = Arc::new(path.to_path_buf());
        let root = doc.root_element();
        let loc = loc_of(&doc, &file, root);
        if root.tag_name().name() != "scene" {
            bail!(
                "{loc}: the root element must be <scene>, not <{}>",
                root.tag_name().name()
            );
        }
        let version = root.attribute("version").unwrap_or("");
        let major = version.split('.').next().unwrap_or("");
        if !matches!(major, "2" | "3") {
            bail!(
                "{loc}: scene version `{version}` is not supported (luz reads versions 2.x and 3.x)"
            );
        }
        self.scene_loc.get_or_insert_with(|| loc.clone());
        self.depth += 1;
        let mut props = Vec::new();
        let r = self.children(&doc, &file, root, out, Some(&mut props));
        self.depth -= 1;
        for p in props {
            if self.scene_props.iter().any(|q| q.name == p.name) {
                bail!("{}: scene parameter `{}` is given twice", p.loc, p.name);
            }
            self.scene_props.push(p);
        }
        r
    }

    /// Reads the children of `node` into `objects` (and `props` when `node` is an object).
    fn children(
        &mut self,
        doc: &roxmltree::Document,
        file: &Arc<PathBuf>,
        node: roxmltree::Node,
        objects: &mut Vec<Child>,
        mut props: Option<&mut Vec<Prop>>,
    ) -> Result<()> {
        for child in node.children().filter(|n| n.is_element()) {
            let loc = loc_of(doc, file, child);
            let tag = child.tag_name().name();
            let attrs: HashMap<String, String> = child
                .attributes()
                .map(|a| Ok((a.name().to_string(), self.substitute(a.value(), &loc)?)))
                .collect::<Result<_>>()?;
            let attr = |name: &str| -> Result<Option<String>> { Ok(attrs.get(name).cloned()) };
            match tag {
                "default" => {
                    let name =
                        attr("name")?.ok_or_else(|| anyhow!("{loc}: <default> needs `name`"))?;
                    let value =
                        attr("value")?.ok_or_else(|| anyhow!("{loc}: <default> needs `value`"))?;
                    self.params.entry(name).or_insert(value);
                }
                "path" => {
                    let value =
                        attr("value")?.ok_or_else(|| anyhow!("{loc}: <path> needs `value`"))?;
                    let base = file.parent().unwrap_or(Path::new("."));
                    let p = base.join(&value);
                    if !p.is_dir() {
                        bail!("{loc}: <path> `{value}` is not a folder ({})", p.display());
                    }
                    self.search.insert(0, p);
                }
                "include" => {
                    let name = attr("filename")?
                        .ok_or_else(|| anyhow!("{loc}: <include> needs `filename`"))?;
                    let path = resolve_in(&self.search, &name)
                        .ok_or_else(|| anyhow!("{loc}: included file `{name}` not found"))?;
                    self.file(&path, objects)
                        .with_context(|| format!("included from {loc}"))?;
                }
                "ref" => {
                    let id = attr("id")?.ok_or_else(|| anyhow!("{loc}: <ref> needs `id`"))?;
                    let obj = self
                        .ids
                        .get(&id)
                        .ok_or_else(|| {
                            anyhow!("{loc}: <ref id=\"{id}\"> names no object defined before it")
                        })?
                        .clone();
                    objects.push(Child {
                        name: attr("name")?,
                        obj,
                        loc,
                        used: Cell::new(false),
                    });
                }
                t if OBJECT_TAGS.contains(&t) => {
                    let obj = self.object(doc, file, child, &loc)?;
                    if let Some(id) = &obj.id {
                        if self.ids.contains_key(id) {
                            bail!("{loc}: id `{id}` is defined twice");
                        }
                        self.ids.insert(id.clone(), obj.clone());
                    }
                    objects.push(Child {
                        name: attr("name")?,
                        obj,
                        loc,
                        used: Cell::new(false),
                    });
                }
                _ => {
                    let Some(props) = props.as_deref_mut() else {
                        bail!("{loc}: <{tag}> is not allowed here");
                    };
                    let name = attr("name")?
                        .ok_or_else(|| anyhow!("{loc}: <{tag}> needs a `name` attribute"))?;
                    let value = self.value(doc, file, child, &loc)?;
                    if props.iter().any(|p| p.name == name) {
                        bail!("{loc}: parameter `{name}` is given twice");
                    }
                    props.push(Prop {
                        name,
                        value,
                        loc,
                        used: Cell::new(false),
                    });
                }
            }
        }
        Ok(())
    }

    fn object(
        &mut self,
        doc: &roxmltree::Document,
        file: &Arc<PathBuf>,
        node: roxmltree::Node,
        loc: &Loc,
    ) -> Result<Rc<Obj>> {
        let tag = node.tag_name().name().to_string();
        let get = |name: &str| -> Result<Option<String>> {
            match node.attribute(name) {
                None => Ok(None),
                Some(v) => Ok(Some(self.substitute(v, loc)?)),
            }
        };
        let plugin = get("type")?.ok_or_else(|| anyhow!("{loc}: <{tag}> needs a `type`"))?;
        let id = get("id")?;
        let mut props = Vec::new();
        let mut children = Vec::new();
        self.children(doc, file, node, &mut children, Some(&mut props))?;
        Ok(Rc::new(Obj {
            tag,
            plugin,
            id,
            props,
            children,
            loc: loc.clone(),
        }))
    }

    /// Replaces every `$name` in an attribute by its parameter value.
    fn substitute(&self, s: &str, loc: &Loc) -> Result<String> {
        if !s.contains('$') {
            return Ok(s.to_string());
        }
        let mut out = String::new();
        let mut rest = s;
        while let Some(i) = rest.find('$') {
            out.push_str(&rest[..i]);
            let tail = &rest[i + 1..];
            let end = tail
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(tail.len());
            let name = &tail[..end];
            if name.is_empty() {
                bail!("{loc}: a `$` must be followed by a parameter name in `{s}`");
            }
            let v = self.params.get(name).ok_or_else(|| {
                anyhow!("{loc}: `${name}` is not defined (no <default> and no -D {name}=...)")
            })?;
            out.push_str(v);
            rest = &tail[end..];
        }
        out.push_str(rest);
        Ok(out)
    }

    fn value(
        &mut self,
        doc: &roxmltree::Document,
        file: &Arc<PathBuf>,
        node: roxmltree::Node,
        loc: &Loc,
    ) -> Result<Value> {
        let tag = node.tag_name().name();
        let attr = |name: &str| -> Result<Option<String>> {
            match node.attribute(name) {
                None => Ok(None),
                Some(v) => Ok(Some(self.substitute(v, loc)?)),
            }
        };
        let need = |name: &str| -> Result<String> {
            attr(name)?.ok_or_else(|| anyhow!("{loc}: <{tag}> needs a `{name}` attribute"))
        };
        Ok(match tag {
            "float" => Value::Float(parse_f64(&need("value")?, loc)?),
            "integer" => {
                let v = need("value")?;
                Value::Int(
                    v.trim()
                        .parse()
                        .map_err(|_| anyhow!("{loc}: `{v}` is not an integer"))?,
                )
            }
            "boolean" => {
                let v = need("value")?;
                match v.trim().to_ascii_lowercase().as_str() {
                    "true" => Value::Bool(true),
                    "false" => Value::Bool(false),
                    _ => bail!("{loc}: `{v}` is not a boolean (true or false)"),
                }
            }
            "string" => Value::Str(need("value")?),
            "rgb" => {
                let v = need("value")?;
                let n = parse_list(&v, loc)?;
                match n.as_slice() {
                    [g] => Value::Rgb(DVec3::splat(*g)),
                    [r, g, b] => Value::Rgb(DVec3::new(*r, *g, *b)),
                    _ => bail!("{loc}: <rgb> takes 1 or 3 values, got `{v}`"),
                }
            }
            "spectrum" => {
                if let Some(f) = attr("filename")? {
                    let path = resolve_in(&self.search, &f)
                        .ok_or_else(|| anyhow!("{loc}: spectrum file `{f}` not found"))?;
                    self.files.push(path.clone());
                    let (w, v) = super::spectrum::read_spd(&path)?;
                    Value::Spectrum(Spectrum::List(w, v))
                } else {
                    Value::Spectrum(parse_spectrum(&need("value")?, loc)?)
                }
            }
            "point" | "vector" => Value::Vector(xyz_attrs(&attr, loc, 0.0)?),
            "transform" => {
                let mut m = DMat4::IDENTITY;
                for step in node.children().filter(|n| n.is_element()) {
                    let sloc = loc_of(doc, file, step);
                    m = self.transform_step(step, &sloc)? * m;
                }
                Value::Transform(m)
            }
            _ => bail!("{loc}: unknown element <{tag}>"),
        })
    }

    fn transform_step(&self, node: roxmltree::Node, loc: &Loc) -> Result<DMat4> {
        let tag = node.tag_name().name();
        let attr = |name: &str| -> Result<Option<String>> {
            match node.attribute(name) {
                None => Ok(None),
                Some(v) => Ok(Some(self.substitute(v, loc)?)),
            }
        };
        Ok(match tag {
            "translate" => DMat4::from_translation(xyz_attrs(&attr, loc, 0.0)?),
            "scale" => DMat4::from_scale(xyz_attrs(&attr, loc, 1.0)?),
            "rotate" => {
                let axis = xyz_attrs(&attr, loc, 0.0)?;
                if axis == DVec3::ZERO {
                    bail!("{loc}: the rotation axis cannot be zero");
                }
                let angle =
                    attr("angle")?.ok_or_else(|| anyhow!("{loc}: <rotate> needs `angle`"))?;
                // As Mitsuba's parser: Rodrigues' matrix of the axis as written, not
                // normalised (a longer axis also scales along itself).
                DMat4::from_axis_angle(axis, parse_f64(&angle, loc)?.to_radians())
            }
            "matrix" => {
                let v = attr("value")?.ok_or_else(|| anyhow!("{loc}: <matrix> needs `value`"))?;
                let n = parse_list(&v, loc)?;
                let k = match n.len() {
                    16 => 4,
                    9 => 3,
                    c => bail!("{loc}: <matrix> takes 9 or 16 values, got {c}"),
                };
                let mut m = DMat4::IDENTITY;
                for i in 0..k {
                    for j in 0..k {
                        // Row-major in the file; glam is column-major.
                        m.col_mut(j)[i] = n[i * k + j];
                    }
                }
                m
            }
            "lookat" => {
                let vec = |name: &str| -> Result<Option<DVec3>> {
                    let Some(s) = attr(name)? else {
                        return Ok(None);
                    };
                    let n = parse_list(&s, loc)?;
                    match n.as_slice() {
                        [x, y, z] => Ok(Some(DVec3::new(*x, *y, *z))),
                        _ => bail!("{loc}: `{name}` needs 3 values, got `{s}`"),
                    }
                };
                let origin =
                    vec("origin")?.ok_or_else(|| anyhow!("{loc}: <lookat> needs `origin`"))?;
                let target =
                    vec("target")?.ok_or_else(|| anyhow!("{loc}: <lookat> needs `target`"))?;
                let dir = (target - origin).normalize();
                let mut up = vec("up")?.unwrap_or(DVec3::ZERO);
                if up == DVec3::ZERO {
                    up = dir.any_orthonormal_vector();
                }
                let left = up.cross(dir).normalize();
                let new_up = dir.cross(left);
                let m = DMat4::from_cols(
                    left.extend(0.0),
                    new_up.extend(0.0),
                    dir.extend(0.0),
                    origin.extend(1.0),
                );
                if !m.is_finite() {
                    bail!("{loc}: invalid <lookat> (origin = target, or up parallel to the view)");
                }
                m
            }
            _ => bail!("{loc}: unknown transform step <{tag}>"),
        })
    }
}

fn loc_of(doc: &roxmltree::Document, file: &Arc<PathBuf>, node: roxmltree::Node) -> Loc {
    Loc {
        file: file.clone(),
        line: doc.text_pos_at(node.range().start).row,
    }
}

fn parse_f64(s: &str, loc: &Loc) -> Result<f64> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| anyhow!("{loc}: `{s}` is not a number"))?;
    if !v.is_finite() {
        bail!("{loc}: `{s}` is not finite");
    }
    Ok(v)
}

/// Numbers separated by commas and/or white space.
fn parse_list(s: &str, loc: &Loc) -> Result<Vec<f64>> {
    s.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| parse_f64(t, loc))
        .collect()
}

/// A `<spectrum value>`: one constant, or `wavelength:value` pairs.
fn parse_spectrum(s: &str, loc: &Loc) -> Result<Spectrum> {
    if !s.contains(':') {
        let n = parse_list(s, loc)?;
        return match n.as_slice() {
            [v] => Ok(Spectrum::Uniform(*v)),
            _ => bail!("{loc}: a constant spectrum takes one value, got `{s}`"),
        };
    }
    let (mut w, mut v) = (Vec::new(), Vec::new());
    for pair in s.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        let (a, b) = pair
            .split_once(':')
            .ok_or_else(|| anyhow!("{loc}: `{pair}` is not of the form wavelength:value"))?;
        w.push(parse_f64(a, loc)?);
        v.push(parse_f64(b, loc)?);
    }
    if w.windows(2).any(|p| p[1] <= p[0]) {
        bail!("{loc}: the spectrum's wavelengths must increase: `{s}`");
    }
    Ok(Spectrum::List(w, v))
}

/// `x`/`y`/`z` attributes (missing ones take `default`), or `value` with one number (all
/// three) or three.
fn xyz_attrs(
    attr: &dyn Fn(&str) -> Result<Option<String>>,
    loc: &Loc,
    default: f64,
) -> Result<DVec3> {
    if let Some(v) = attr("value")? {
        let n = parse_list(&v, loc)?;
        return match n.as_slice() {
            [a] => Ok(DVec3::splat(*a)),
            [x, y, z] => Ok(DVec3::new(*x, *y, *z)),
            _ => bail!("{loc}: `value` takes 1 or 3 numbers, got `{v}`"),
        };
    }
    let c = |n: &str| -> Result<f64> {
        match attr(n)? {
            None => Ok(default),
            Some(s) => parse_f64(&s, loc),
        }
    };
    Ok(DVec3::new(c("x")?, c("y")?, c("z")?))
}
