//! The scene text after `--set` overrides: parsed once into a spanned TOML document, the
//! overrides applied to that document, every number checked finite in f32, then deserialized.

use std::borrow::Cow;

use anyhow::{Result, anyhow, bail};
use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeArray, DeTable, DeValue};

use super::schema::SceneFile;

/// Parses the TOML text, applying `--set` overrides. Without overrides, errors keep the line
/// numbers of the source.
pub fn parse(text: &str, overrides: &[String]) -> Result<SceneFile> {
    let wrapped = wrap(overrides);
    let doc = resolve(text, overrides, &wrapped)?;
    check_finite(doc.get_ref(), "")?;
    SceneFile::deserialize(toml::de::Deserializer::from(doc)).map_err(|mut e| {
        // Override values carry spans into their own text, not the file's: locate errors in
        // the file only when nothing was overridden (else toml names the field's keys).
        if overrides.is_empty() {
            let field = e.span().and_then(|s| field_at(text, s));
            e.set_input(Some(text));
            if let Some(f) = field {
                return anyhow!("{e}in field `{f}`");
            }
        }
        anyhow!("{e}")
    })
}

/// The dotted path of the value whose span is `span` (what a typed value's error points at,
/// e.g. `render.sampler`), for the message besides its line.
fn field_at(text: &str, span: std::ops::Range<usize>) -> Option<String> {
    let doc = DeTable::parse(text).ok()?;
    let mut found = None;
    find_span(doc.get_ref(), &span, "", &mut found);
    found
}

fn find_span(
    t: &DeTable<'_>,
    span: &std::ops::Range<usize>,
    path: &str,
    found: &mut Option<String>,
) {
    for (k, v) in t.iter() {
        let p = if path.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{path}.{}", k.get_ref())
        };
        find_in_value(v, span, p, found);
    }
}

fn find_in_value(
    v: &Spanned<DeValue<'_>>,
    span: &std::ops::Range<usize>,
    path: String,
    found: &mut Option<String>,
) {
    if v.span() == *span {
        *found = Some(path.clone());
    }
    match v.get_ref() {
        DeValue::Table(t) => find_span(t, span, &path, found),
        DeValue::Array(a) => {
            for (i, e) in a.iter().enumerate() {
                find_in_value(e, span, format!("{path}[{i}]"), found);
            }
        }
        _ => {}
    }
}

/// Each override's value as the TOML line `v = VALUE`, parsed later in place.
fn wrap(overrides: &[String]) -> Vec<Option<String>> {
    overrides
        .iter()
        .map(|ov| ov.split_once('=').map(|(_, raw)| format!("v = {raw}")))
        .collect()
}

/// The text parsed once, with every override applied to the document.
fn resolve<'a>(
    text: &'a str,
    overrides: &'a [String],
    wrapped: &'a [Option<String>],
) -> Result<Spanned<DeTable<'a>>> {
    let mut doc = DeTable::parse(text).map_err(|e| anyhow!("{e}"))?;
    for (ov, line) in overrides.iter().zip(wrapped) {
        apply_override(doc.get_mut(), ov, line.as_deref())?;
    }
    Ok(doc)
}

fn spanned<T>(v: T) -> Spanned<T> {
    Spanned::new(0..0, v)
}

/// `a.b.c=value` (value in TOML syntax; a bare word is taken as a string). Array elements are
/// addressed by index: `shapes.0.radius=2`. `line` is the override's value as `v = VALUE`.
fn apply_override<'a>(root: &mut DeTable<'a>, ov: &'a str, line: Option<&'a str>) -> Result<()> {
    let (Some((key, raw)), Some(line)) = (ov.split_once('='), line) else {
        bail!("override `{ov}` is not of the form path.to.field=value");
    };
    let value: DeValue<'a> = DeTable::parse(line)
        .ok()
        .and_then(|t| t.into_inner().remove("v"))
        .map(Spanned::into_inner)
        .unwrap_or_else(|| DeValue::String(Cow::Borrowed(raw)));
    let parts: Vec<&'a str> = key.split('.').collect();
    let new_table = || spanned(DeValue::Table(DeTable::new()));
    let entry = root.entry(spanned(Cow::Borrowed(parts[0])));
    let mut cur: &mut Spanned<DeValue<'a>> = entry.or_insert_with(|| {
        if parts.len() > 1 {
            new_table()
        } else {
            spanned(value.clone())
        }
    });
    if parts.len() == 1 {
        *cur.get_mut() = value;
        return Ok(());
    }
    for (i, part) in parts.iter().enumerate().skip(1) {
        let last = i == parts.len() - 1;
        cur = match cur.get_mut() {
            DeValue::Table(t) => t.entry(spanned(Cow::Borrowed(*part))).or_insert_with(|| {
                if last {
                    spanned(value.clone())
                } else {
                    new_table()
                }
            }),
            DeValue::Array(a) => index(a, key, part)?,
            _ => bail!("override `{key}`: `{part}` is below a value that is not a table"),
        };
        if last {
            *cur.get_mut() = value.clone();
        }
    }
    Ok(())
}

fn index<'a, 'b>(
    a: &'b mut DeArray<'a>,
    key: &str,
    part: &str,
) -> Result<&'b mut Spanned<DeValue<'a>>> {
    let idx: usize = part
        .parse()
        .map_err(|_| anyhow!("override `{key}`: `{part}` must index an array"))?;
    let len = a.len();
    a.get_mut(idx)
        .ok_or_else(|| anyhow!("override `{key}`: index {idx} out of range (array has {len})"))
}

/// TOML allows `nan` and `inf`; a scene's numbers must be finite.
fn check_finite(t: &DeTable<'_>, path: &str) -> Result<()> {
    for (k, v) in t.iter() {
        let p = if path.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{path}.{}", k.get_ref())
        };
        check_value(v.get_ref(), &p)?;
    }
    Ok(())
}

fn check_value(v: &DeValue<'_>, path: &str) -> Result<()> {
    match v {
        DeValue::Float(f) => {
            // A literal too large for f64 is not a float TOML accepts: its deserializer says so.
            let s = f.as_str();
            match s.parse::<f64>() {
                Ok(x) if !x.is_finite() && (s.contains("inf") || s.contains("nan")) => {
                    bail!("field `{path}` is {x}: numbers in a scene must be finite")
                }
                // Scene numbers are f32: a value that rounds past f32::MAX would become
                // infinite when converted (f32::MAX's shortest decimal, 3.4028235e38, which
                // `luz convert` writes, rounds to it).
                Ok(x) if !(x as f32).is_finite() => {
                    bail!("field `{path}` is {x:e}: beyond the f32 range (±3.4e38)")
                }
                _ => {}
            }
        }
        DeValue::Table(t) => check_finite(t, path)?,
        DeValue::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                check_value(v.get_ref(), &format!("{path}[{i}]"))?;
            }
        }
        _ => {}
    }
    Ok(())
}
