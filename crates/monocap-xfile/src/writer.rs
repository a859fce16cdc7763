//! The text writer. Values are stored without separators, so the writer walks each object's
//! template (the file's own declaration, else the standard one) to put `;` after members and
//! `,` between array elements as the format's grammar asks. An object whose template is unknown
//! or whose values do not fit it is written with `;` after every value, which every reader
//! (ours included) accepts, so nothing is ever lost.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::sync::OnceLock;

use crate::tree::{Child, DataObject, Dim, Item, Restriction, Template, Value, XFile};

/// The standard DirectX templates (and the skinning/animation extensions), as Microsoft
/// documents them; used to lay out objects of files that do not declare their templates.
const STANDARD_TEMPLATES_TEXT: &str = include_str!("standard_templates.x");

/// Parsed standard templates.
pub fn standard_templates() -> &'static [Template] {
    static T: OnceLock<Vec<Template>> = OnceLock::new();
    T.get_or_init(|| {
        crate::text::parse_body(STANDARD_TEMPLATES_TEXT.as_bytes(), 1, "standard templates")
            .map(|items| {
                items
                    .into_iter()
                    .filter_map(|i| match i {
                        Item::Template(t) => Some(t),
                        Item::Object(_) => None,
                    })
                    .collect()
            })
            .unwrap_or_default()
    })
}

/// The standard template called `name`.
pub fn standard_template(name: &str) -> Option<&'static Template> {
    standard_templates().iter().find(|t| t.name == name)
}

/// Most values per line when an array of numbers is written: a 4×4 matrix fits on one line.
const VALUES_PER_LINE: usize = 16;

/// Formats a number so that our reader gives back the same value and kind: floats always carry
/// a decimal point and use the shortest text that round-trips; NaN and infinities use the
/// MSVC spellings other readers know.
pub(crate) fn fmt_float(v: f64) -> String {
    if v.is_nan() {
        return "-1.#IND00".into();
    }
    if v.is_infinite() {
        return if v > 0.0 {
            "1.#INF00".into()
        } else {
            "-1.#INF00".into()
        };
    }
    let s = format!("{v}");
    if s.contains(['.', 'e', 'E']) {
        s
    } else {
        format!("{s}.0")
    }
}

fn fmt_value(v: &Value) -> String {
    match v {
        Value::Int(i) => i.to_string(),
        Value::Float(f) => fmt_float(*f),
        Value::Str(s) => format!("\"{}\"", s.replace('"', "'")),
    }
}

struct Registry<'a> {
    by_name: HashMap<&'a str, &'a Template>,
}

impl<'a> Registry<'a> {
    fn new(file_templates: impl Iterator<Item = &'a Template>) -> Registry<'a> {
        let mut by_name: HashMap<&'a str, &'a Template> = standard_templates()
            .iter()
            .map(|t| (t.name.as_str(), t))
            .collect();
        for t in file_templates {
            by_name.insert(t.name.as_str(), t);
        }
        Registry { by_name }
    }
}

fn is_primitive(t: &str) -> bool {
    matches!(
        t,
        "WORD"
            | "DWORD"
            | "FLOAT"
            | "DOUBLE"
            | "CHAR"
            | "UCHAR"
            | "BYTE"
            | "SWORD"
            | "SDWORD"
            | "STRING"
            | "CSTRING"
            | "UNICODE"
            | "LPSTR"
    )
}

fn fits(type_name: &str, v: &Value) -> bool {
    match type_name {
        "FLOAT" | "DOUBLE" => matches!(v, Value::Float(_) | Value::Int(_)),
        "STRING" | "CSTRING" | "UNICODE" | "LPSTR" => matches!(v, Value::Str(_)),
        _ => matches!(v, Value::Int(_)),
    }
}

/// Deepest template-within-template nesting followed while laying out values (the standard
/// templates nest three deep; this only stops a self-referencing declaration).
const MAX_TEMPLATE_DEPTH: usize = 16;

/// Writes the members of `t` from `vals[*pos..]`; None when the values do not fit.
fn walk(
    t: &Template,
    vals: &[Value],
    pos: &mut usize,
    reg: &Registry,
    out: &mut String,
    depth: usize,
    top: bool,
) -> Option<()> {
    if depth > MAX_TEMPLATE_DEPTH {
        return None;
    }
    let mut scope: HashMap<&str, i64> = HashMap::new();
    for m in &t.members {
        let count = if m.dims.is_empty() {
            None
        } else {
            let mut n: usize = 1;
            for d in &m.dims {
                let k = match d {
                    Dim::Fixed(k) => *k as usize,
                    Dim::Member(name) => usize::try_from(*scope.get(name.as_str())?).ok()?,
                };
                n = n.checked_mul(k)?;
            }
            // Every element takes at least one value: a larger count cannot fit.
            if n > vals.len() - *pos {
                return None;
            }
            Some(n)
        };
        let primitive = is_primitive(&m.type_name);
        let sub = if primitive {
            None
        } else {
            Some(*reg.by_name.get(m.type_name.as_str())?)
        };
        match count {
            None => {
                if let Some(sub) = sub {
                    walk(sub, vals, pos, reg, out, depth + 1, false)?;
                } else {
                    let v = vals.get(*pos)?;
                    if !fits(&m.type_name, v) {
                        return None;
                    }
                    if let (Some(name), Value::Int(i)) = (&m.name, v) {
                        scope.insert(name.as_str(), *i);
                    }
                    out.push_str(&fmt_value(v));
                    *pos += 1;
                }
                out.push(';');
            }
            Some(n) => {
                for i in 0..n {
                    if let Some(sub) = sub {
                        walk(sub, vals, pos, reg, out, depth + 1, false)?;
                    } else {
                        let v = vals.get(*pos)?;
                        if !fits(&m.type_name, v) {
                            return None;
                        }
                        out.push_str(&fmt_value(v));
                        *pos += 1;
                    }
                    if i + 1 < n {
                        out.push(',');
                        if sub.is_some() && top || (i + 1) % VALUES_PER_LINE == 0 && sub.is_none() {
                            out.push('\n');
                        }
                    }
                }
                out.push(';');
            }
        }
        if top {
            out.push('\n');
        }
    }
    Some(())
}

fn indent(out: &mut String, level: usize) {
    for _ in 0..level {
        out.push(' ');
    }
}

fn write_values(o: &DataObject, reg: &Registry, level: usize, out: &mut String) {
    if o.values.is_empty() {
        return;
    }
    let mut text = String::new();
    let mut pos = 0;
    let laid_out = reg
        .by_name
        .get(o.template.as_str())
        .and_then(|t| walk(t, &o.values, &mut pos, reg, &mut text, 0, true))
        .is_some()
        && pos == o.values.len();
    if !laid_out {
        text.clear();
        for (i, v) in o.values.iter().enumerate() {
            text.push_str(&fmt_value(v));
            text.push(';');
            if (i + 1) % VALUES_PER_LINE == 0 || i + 1 == o.values.len() {
                text.push('\n');
            }
        }
    }
    for line in text.lines() {
        indent(out, level);
        out.push_str(line);
        out.push('\n');
    }
}

fn write_object(o: &DataObject, reg: &Registry, level: usize, out: &mut String) {
    indent(out, level);
    out.push_str(&o.template);
    if let Some(n) = &o.name {
        out.push(' ');
        out.push_str(n);
    }
    out.push_str(" {\n");
    if let Some(g) = &o.guid {
        indent(out, level + 1);
        let _ = writeln!(out, "<{g}>");
    }
    write_values(o, reg, level + 1, out);
    for c in &o.children {
        match c {
            Child::Object(child) => write_object(child, reg, level + 1, out),
            Child::Reference { name, guid } => {
                indent(out, level + 1);
                out.push_str("{ ");
                if !name.is_empty() {
                    out.push_str(name);
                    out.push(' ');
                }
                if let Some(g) = guid {
                    let _ = write!(out, "<{g}> ");
                }
                out.push_str("}\n");
            }
        }
    }
    indent(out, level);
    out.push_str("}\n");
}

/// Writes a template declaration in the text grammar.
pub(crate) fn write_template(t: &Template, out: &mut String) {
    let _ = writeln!(out, "template {} {{", t.name);
    let _ = writeln!(out, " <{}>", t.guid);
    for m in &t.members {
        out.push(' ');
        if !m.dims.is_empty() {
            out.push_str("array ");
        }
        out.push_str(&m.type_name);
        if let Some(n) = &m.name {
            out.push(' ');
            out.push_str(n);
        }
        for d in &m.dims {
            match d {
                Dim::Fixed(k) => {
                    let _ = write!(out, "[{k}]");
                }
                Dim::Member(n) => {
                    let _ = write!(out, "[{n}]");
                }
            }
        }
        out.push_str(";\n");
    }
    match &t.restriction {
        Restriction::Closed => {}
        Restriction::Open => out.push_str(" [...]\n"),
        Restriction::Restricted(list) => {
            let parts: Vec<String> = list
                .iter()
                .map(|(n, g)| match g {
                    Some(g) => format!("{n} <{g}>"),
                    None => n.clone(),
                })
                .collect();
            let _ = writeln!(out, " [{}]", parts.join(", "));
        }
    }
    out.push_str("}\n\n");
}

/// Writes a whole tree as `xof 0303txt 0032` text.
pub fn to_text(x: &XFile) -> String {
    let reg = Registry::new(x.templates());
    let mut out = String::from("xof 0303txt 0032\n\n");
    for item in &x.items {
        match item {
            Item::Template(t) => write_template(t, &mut out),
            Item::Object(o) => {
                write_object(o, &reg, 0, &mut out);
                out.push('\n');
            }
        }
    }
    out
}
