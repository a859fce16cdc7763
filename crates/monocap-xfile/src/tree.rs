//! The generic model: a file is its header and a list of template declarations and data
//! objects; a data object is its template name, optional name and GUID, its values (in file
//! order, separators dropped) and its child objects and references. Nothing is interpreted
//! here, so unknown objects survive a read–write cycle.

use crate::error::Location;

/// How the body of a file is encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// `txt `
    Text,
    /// `bin `
    Binary,
    /// `tzip`: MSZIP-compressed text.
    TextZip,
    /// `bzip`: MSZIP-compressed binary.
    BinaryZip,
}

/// The 16-byte header `xof 0303txt 0032`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    /// Major version (3).
    pub major: u8,
    /// Minor version (2 or 3).
    pub minor: u8,
    /// Body encoding.
    pub encoding: Encoding,
    /// Bits per float in binary data (32 or 64).
    pub float_bits: u8,
}

impl Default for Header {
    fn default() -> Self {
        Header {
            major: 3,
            minor: 3,
            encoding: Encoding::Text,
            float_bits: 32,
        }
    }
}

/// One whole .x file.
#[derive(Clone, Debug, Default)]
pub struct XFile {
    /// The header as read (the writer always writes `xof 0303txt 0032`).
    pub header: Header,
    /// Template declarations and top-level data objects, in file order.
    pub items: Vec<Item>,
    /// The file name used in error messages (not part of the content).
    pub source: String,
}

/// Two files are equal when their headers and items are; where they were read from is not
/// content.
impl PartialEq for XFile {
    fn eq(&self, other: &Self) -> bool {
        self.header == other.header && self.items == other.items
    }
}

/// A top-level entry.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// `template Name { <guid> members [restrictions] }`
    Template(Template),
    /// A data object.
    Object(DataObject),
}

/// A template declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct Template {
    /// Template name.
    pub name: String,
    /// GUID text, lower case, without the angle brackets.
    pub guid: String,
    /// The members in order.
    pub members: Vec<TemplateMember>,
    /// Which child objects it may hold.
    pub restriction: Restriction,
}

/// One member line of a template (`array FLOAT weights[nWeights];`).
#[derive(Clone, Debug, PartialEq)]
pub struct TemplateMember {
    /// `FLOAT`, `DWORD`, `STRING`, … or another template's name.
    pub type_name: String,
    /// Member name (optional in the grammar).
    pub name: Option<String>,
    /// Array dimensions; empty for a plain member.
    pub dims: Vec<Dim>,
}

/// An array dimension: a number or the name of an earlier member.
#[derive(Clone, Debug, PartialEq)]
pub enum Dim {
    /// `[16]`
    Fixed(u32),
    /// `[nWeights]`
    Member(String),
}

/// The children a template allows.
#[derive(Clone, Debug, PartialEq)]
pub enum Restriction {
    /// No children.
    Closed,
    /// `[...]`: any children.
    Open,
    /// `[Mesh <guid>, Frame]`: the named templates only.
    Restricted(Vec<(String, Option<String>)>),
}

/// A data object: `Template [name] { [<guid>] values… children… }`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct DataObject {
    /// The template it instantiates (`Frame`, `Mesh`, or anything unknown).
    pub template: String,
    /// The object's name, if it has one.
    pub name: Option<String>,
    /// The instance GUID, if one was given.
    pub guid: Option<String>,
    /// The member values, flattened in file order (separators are not kept; the writer
    /// re-creates them from the template).
    pub values: Vec<Value>,
    /// Nested objects and references, in file order.
    pub children: Vec<Child>,
    /// Where the object starts (ignored by `==`).
    pub location: Location,
}

/// One scalar value.
#[derive(Clone, Debug)]
pub enum Value {
    /// An integer (text without `.`/exponent, or a binary integer token).
    Int(i64),
    /// A float (text with `.`/exponent, or a binary float).
    Float(f64),
    /// A quoted string.
    Str(String),
}

/// Values compare by content; NaN (exporters write `-1.#IND00`) equals NaN so that a file
/// containing one still round-trips to an equal tree.
impl PartialEq for Value {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Value::Int(a), Value::Int(b)) => a == b,
            (Value::Float(a), Value::Float(b)) => a == b || (a.is_nan() && b.is_nan()),
            (Value::Str(a), Value::Str(b)) => a == b,
            _ => false,
        }
    }
}

impl Value {
    /// The value as a number (integers widen), or None for a string.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Float(f) => Some(*f),
            Value::Str(_) => None,
        }
    }

    /// The value as an integer (an integral float is accepted, as some exporters write counts
    /// with a decimal point), or None.
    pub fn as_i64(&self) -> Option<i64> {
        match self {
            Value::Int(i) => Some(*i),
            Value::Float(f) if f.fract() == 0.0 && f.abs() < 9.0e15 => Some(*f as i64),
            _ => None,
        }
    }

    /// The string, or None for a number.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }
}

/// Something nested inside a data object.
#[derive(Clone, Debug, PartialEq)]
pub enum Child {
    /// A nested data object.
    Object(DataObject),
    /// A reference `{ Name }` (or `{ <guid> }`) to an object defined elsewhere.
    Reference {
        /// The referenced object's name (empty when only a GUID is given).
        name: String,
        /// The referenced GUID, if given.
        guid: Option<String>,
    },
}

impl DataObject {
    /// A new object without location.
    pub fn new(template: &str, name: Option<&str>) -> DataObject {
        DataObject {
            template: template.to_string(),
            name: name.map(str::to_string),
            ..Default::default()
        }
    }

    /// The nested data objects (references skipped).
    pub fn objects(&self) -> impl Iterator<Item = &DataObject> {
        self.children.iter().filter_map(|c| match c {
            Child::Object(o) => Some(o),
            Child::Reference { .. } => None,
        })
    }

    /// The first nested object of template `template`.
    pub fn child(&self, template: &str) -> Option<&DataObject> {
        self.objects().find(|o| o.template == template)
    }

    /// The names of the references this object holds.
    pub fn references(&self) -> impl Iterator<Item = &str> {
        self.children.iter().filter_map(|c| match c {
            Child::Reference { name, .. } => Some(name.as_str()),
            Child::Object(_) => None,
        })
    }
}

impl XFile {
    /// The top-level data objects.
    pub fn objects(&self) -> impl Iterator<Item = &DataObject> {
        self.items.iter().filter_map(|i| match i {
            Item::Object(o) => Some(o),
            Item::Template(_) => None,
        })
    }

    /// The template declarations.
    pub fn templates(&self) -> impl Iterator<Item = &Template> {
        self.items.iter().filter_map(|i| match i {
            Item::Template(t) => Some(t),
            Item::Object(_) => None,
        })
    }

    /// Every data object in the file, depth first (parents before children).
    pub fn all_objects(&self) -> Vec<&DataObject> {
        fn walk<'a>(o: &'a DataObject, out: &mut Vec<&'a DataObject>) {
            out.push(o);
            for c in o.objects() {
                walk(c, out);
            }
        }
        let mut out = Vec::new();
        for o in self.objects() {
            walk(o, &mut out);
        }
        out
    }
}
