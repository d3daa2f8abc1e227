//! Which PLY properties become mesh attributes, as Mitsuba 3.9.1's `find_other_fields`
//! (`src/shapes/ply.h`) groups them:
//!
//! * `r g b` (or `red green blue`, with `a` / `alpha` when present) become `vertex_color` /
//!   `face_color` (3 channels, 4 with alpha);
//! * other properties named `PREFIX_P`, with consecutive postfixes from one of `x y z w`,
//!   `r g b a`, `0 1 2 3` or `1 2 3 4`, become `vertex_PREFIX` / `face_PREFIX`
//!   (`vertex_PREFIX_color` for `r g b`), kept only with 1 or 3 channels;
//! * properties luz reads itself (positions, normals, texture coordinates, the face's index
//!   list) and lists are never attributes; a property without `_`, or with a postfix of more
//!   than one letter, is ignored.
//!
//! Values are kept as the file stores them, integers too (Mitsuba 3.9.1 does not normalise a
//! `uchar` colour to [0, 1]; it warns).

use super::Property;

/// One attribute: its Mitsuba name and the element's properties that hold its channels.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct Group {
    pub name: String,
    pub props: Vec<usize>,
}

/// The names that are never attributes of an element of `kind` (`"vertex_"` or `"face_"`),
/// given its scalar property names: what Mitsuba reserves, after its renaming of texture
/// coordinates (`texture_u texture_v`, else `s t`, when there is no `u v`).
fn reserved(kind: &str, names: &[Option<&str>]) -> Vec<&'static str> {
    let has = |n: &str| names.contains(&Some(n));
    if kind == "face_" {
        return Vec::new();
    }
    let mut r = vec!["x", "y", "z", "nx", "ny", "nz", "u", "v"];
    if !(has("u") && has("v")) {
        if has("texture_u") && has("texture_v") {
            r.extend(["texture_u", "texture_v"]);
        } else if has("s") && has("t") {
            r.extend(["s", "t"]);
        }
    }
    r
}

/// The attributes of an element of `kind` (`"vertex_"` or `"face_"`) with properties `props`.
pub(super) fn groups(kind: &str, props: &[Property]) -> Vec<Group> {
    let names: Vec<Option<&str>> = props
        .iter()
        .map(|p| match p {
            Property::Scalar(_, n) => Some(n.as_str()),
            Property::List(..) => None,
        })
        .collect();
    let find = |n: &str| names.iter().position(|m| *m == Some(n));
    let mut reserved = reserved(kind, &names);
    let mut out = Vec::new();
    let rgb = match (find("r"), find("g"), find("b")) {
        (Some(r), Some(g), Some(b)) => Some(([r, g, b], find("a"))),
        _ => match (find("red"), find("green"), find("blue")) {
            (Some(r), Some(g), Some(b)) => {
                reserved.extend(["red", "green", "blue", "alpha"]);
                Some(([r, g, b], find("alpha")))
            }
            _ => None,
        },
    };
    if let Some((rgb, alpha)) = rgb {
        let mut p = rgb.to_vec();
        p.extend(alpha);
        out.push(Group {
            name: format!("{kind}color"),
            props: p,
        });
    }
    reserved.extend(["r", "g", "b", "a"]);
    postfixed(kind, &names, &reserved, &mut out);
    out
}

/// The attribute being read by [`postfixed`].
#[derive(Default)]
struct Reading {
    prefix: String,
    /// Which postfix family (`x y z w`, `r g b a`, `0 1 2 3`, `1 2 3 4`).
    family: usize,
    props: Vec<usize>,
}

impl Reading {
    /// Ends the attribute: kept with 1 or 3 channels.
    fn flush(self, kind: &str, out: &mut Vec<Group>, seen: &mut Vec<String>) {
        if self.props.len() == 1 || self.props.len() == 3 {
            let color = if self.family == 1 { "_color" } else { "" };
            out.push(Group {
                name: format!("{kind}{}{color}", self.prefix),
                props: self.props,
            });
            seen.push(self.prefix);
        }
    }
}

/// Mitsuba's scan for `PREFIX_P` attributes (its loop: after a prefix met twice or a broken
/// postfix sequence it skips the fields with that prefix and the one after them).
fn postfixed(kind: &str, names: &[Option<&str>], reserved: &[&str], out: &mut Vec<Group>) {
    const POSTFIXES: [&[u8; 4]; 4] = [b"xr01", b"yg12", b"zb23", b"wa34"];
    let mut seen: Vec<String> = Vec::new();
    let mut cur: Option<Reading> = None;
    let starts = |i: usize, p: &str| names[i].is_some_and(|n| n.starts_with(p));
    let skip_prefix = |mut i: usize, p: &str| {
        while i < names.len() && starts(i, p) {
            i += 1;
        }
        i + 1
    };
    let mut i = 0;
    while i < names.len() {
        let Some(name) = names[i].filter(|n| !reserved.contains(n)) else {
            i += 1;
            continue;
        };
        let split = name
            .rfind('_')
            .map(|pos| (&name[..pos], &name.as_bytes()[pos + 1..]));
        let Some((pre, &[post])) = split else {
            // No postfix, or one longer than a letter: ignored, and it ends an attribute.
            if let Some(r) = cur.take() {
                r.flush(kind, out, &mut seen);
            }
            i += 1;
            continue;
        };
        if cur.as_ref().is_some_and(|r| r.prefix != pre) {
            cur.take().expect("checked").flush(kind, out, &mut seen);
        }
        match &mut cur {
            None if seen.iter().any(|s| s == pre) => {
                i = skip_prefix(i, pre);
                continue;
            }
            None => {
                let Some(family) = POSTFIXES[0].iter().position(|&c| c == post) else {
                    i += 1;
                    continue;
                };
                cur = Some(Reading {
                    prefix: pre.to_string(),
                    family,
                    props: vec![i],
                });
            }
            Some(r) => {
                let level = r.props.len();
                if level >= 4 || post != POSTFIXES[level][r.family] {
                    // A broken sequence: the attribute is dropped. (Mitsuba then carries a
                    // stale channel count into the next attribute; luz starts it afresh.)
                    cur = None;
                    i = skip_prefix(i, pre);
                    continue;
                }
                r.props.push(i);
            }
        }
        i += 1;
    }
    if let Some(r) = cur {
        r.flush(kind, out, &mut seen);
    }
}

#[cfg(test)]
mod tests {
    use super::super::Scalar;
    use super::*;

    fn props(names: &str) -> Vec<Property> {
        names
            .split_whitespace()
            .map(|n| match n {
                "LIST" => Property::List(Scalar::U8, Scalar::I32, "vertex_indices".into()),
                n => Property::Scalar(Scalar::F32, n.into()),
            })
            .collect()
    }

    fn names(kind: &str, p: &str) -> Vec<(String, Vec<usize>)> {
        groups(kind, &props(p))
            .into_iter()
            .map(|g| (g.name, g.props))
            .collect()
    }

    #[test]
    fn colours_and_postfixed_properties_group_as_mitsuba() {
        assert_eq!(
            names(
                "vertex_",
                "x y z nx ny nz u v red green blue alpha w_x t_0 t_1 t_2"
            ),
            vec![
                ("vertex_color".into(), vec![8, 9, 10, 11]),
                ("vertex_w".into(), vec![12]),
                ("vertex_t".into(), vec![13, 14, 15]),
            ]
        );
        assert_eq!(
            names("face_", "LIST k_r k_g k_b s_1 flags"),
            vec![
                ("face_k_color".into(), vec![1, 2, 3]),
                ("face_s".into(), vec![4])
            ]
        );
        // Two channels, or four, are not kept; `s t` are texture coordinates without `u v`.
        assert_eq!(
            names("vertex_", "x y z s t p_x p_y q_x q_y q_z q_w"),
            vec![]
        );
        // With `u v` present, `s` and `t` are plain (ignored) names; `r g b` win over `red`.
        assert_eq!(
            names("vertex_", "x y z u v r g b red m_1"),
            vec![
                ("vertex_color".into(), vec![5, 6, 7]),
                ("vertex_m".into(), vec![9])
            ]
        );
    }
}
