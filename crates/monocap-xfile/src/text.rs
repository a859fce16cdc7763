//! The text encoding: a lexer over bytes (strings may hold non-UTF-8 text) and a parser that
//! builds the generic tree. Separators are read and dropped: real exporters double them or
//! leave them out (see the .txt notes beside the test files), and the values' order alone
//! carries the content.

use crate::error::{Location, XError};
use crate::tree::{Child, DataObject, Dim, Item, Restriction, Template, TemplateMember, Value};

/// Most levels of nested data objects accepted. Real files nest a few dozen levels (one per
/// bone in a chain); every pass over the tree (parse, views, write, compare, drop) recurses,
/// and 256 levels fit a 2 MiB thread stack even in a debug build (tests/hostile.rs), so a
/// hostile file cannot exhaust the stack.
pub const MAX_DEPTH: usize = 256;

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    LBrace,
    RBrace,
    Semi,
    Comma,
    LBracket,
    RBracket,
    Guid(String),
    Ident(String),
    Num(Value),
    Str(String),
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::LBrace => "'{'".into(),
        Tok::RBrace => "'}'".into(),
        Tok::Semi => "';'".into(),
        Tok::Comma => "','".into(),
        Tok::LBracket => "'['".into(),
        Tok::RBracket => "']'".into(),
        Tok::Guid(g) => format!("GUID <{g}>"),
        Tok::Ident(s) => format!("name {s:?}"),
        Tok::Num(v) => format!("number {v:?}"),
        Tok::Str(s) => format!("string {s:?}"),
    }
}

/// Parses a number as exporters write it, including MSVC's `-1.#IND00`, `1.#QNAN0`, `1.#INF00`.
fn parse_number(text: &str) -> Option<Value> {
    if let Some(hash) = text.find('#') {
        let rest = text[hash + 1..].to_ascii_uppercase();
        let negative = text.starts_with('-');
        if rest.starts_with("IND") || rest.starts_with("QNAN") || rest.starts_with("SNAN") {
            return Some(Value::Float(f64::NAN));
        }
        if rest.starts_with("INF") {
            return Some(Value::Float(if negative {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            }));
        }
        return None;
    }
    if !text.contains(['.', 'e', 'E'])
        && let Ok(i) = text.parse::<i64>()
    {
        return Some(Value::Int(i));
    }
    text.parse::<f64>().ok().map(Value::Float)
}

/// Bytes that may continue a name: anything but white space, control bytes and delimiters.
fn is_name_byte(b: u8) -> bool {
    b > b' '
        && b != 0x7f
        && !matches!(
            b,
            b'{' | b'}' | b';' | b',' | b'[' | b']' | b'<' | b'>' | b'"'
        )
}

fn lex(src: &[u8], start_line: u32, file: &str) -> Result<Vec<(Tok, u32)>, XError> {
    let mut out = Vec::new();
    let mut i = 0;
    let mut line = start_line;
    let err = |line: u32, m: String| XError::parse(file, Location::Line(line), m);
    while i < src.len() {
        let c = src[i];
        match c {
            b'\n' => {
                line += 1;
                i += 1;
            }
            b' ' | b'\t' | b'\r' | 0x0c | 0 => i += 1,
            b'#' => {
                while i < src.len() && src[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if src.get(i + 1) == Some(&b'/') => {
                while i < src.len() && src[i] != b'\n' {
                    i += 1;
                }
            }
            b'{' => {
                out.push((Tok::LBrace, line));
                i += 1;
            }
            b'}' => {
                out.push((Tok::RBrace, line));
                i += 1;
            }
            b';' => {
                out.push((Tok::Semi, line));
                i += 1;
            }
            b',' => {
                out.push((Tok::Comma, line));
                i += 1;
            }
            b'[' => {
                out.push((Tok::LBracket, line));
                i += 1;
            }
            b']' => {
                out.push((Tok::RBracket, line));
                i += 1;
            }
            b'<' => {
                let s = i + 1;
                let mut j = s;
                while j < src.len() && src[j] != b'>' && src[j] != b'\n' {
                    j += 1;
                }
                if j >= src.len() || src[j] != b'>' {
                    return Err(err(
                        line,
                        "GUID opened with '<' is not closed with '>'".into(),
                    ));
                }
                let g = String::from_utf8_lossy(&src[s..j])
                    .trim()
                    .to_ascii_lowercase();
                out.push((Tok::Guid(g), line));
                i = j + 1;
            }
            b'"' => {
                let s = i + 1;
                let mut j = s;
                let start_line = line;
                while j < src.len() && src[j] != b'"' {
                    if src[j] == b'\n' {
                        line += 1;
                    }
                    j += 1;
                }
                if j >= src.len() {
                    return Err(err(start_line, "string is not closed".into()));
                }
                out.push((
                    Tok::Str(String::from_utf8_lossy(&src[s..j]).into_owned()),
                    start_line,
                ));
                i = j + 1;
            }
            b'0'..=b'9' | b'-' | b'+' | b'.' => {
                let s = i;
                // The whole run up to a delimiter: `-1.#IND00`, `1e-05`, or a name like `1_Bone`.
                while i < src.len() && is_name_byte(src[i]) {
                    i += 1;
                }
                let text = String::from_utf8_lossy(&src[s..i]).into_owned();
                if text.bytes().all(|b| b == b'.') {
                    out.push((Tok::Ident(text), line));
                    continue;
                }
                match parse_number(&text) {
                    Some(v) => out.push((Tok::Num(v), line)),
                    // Names may start with a digit (`1_Bone`); where a value was due, the
                    // parser reports it as a bad number.
                    None => out.push((Tok::Ident(text), line)),
                }
            }
            c if c > b' ' && c != 0x7f => {
                // Like assimp, a name is any run of bytes up to white space or a delimiter.
                let s = i;
                while i < src.len() && is_name_byte(src[i]) {
                    i += 1;
                }
                out.push((
                    Tok::Ident(String::from_utf8_lossy(&src[s..i]).into_owned()),
                    line,
                ));
            }
            _ => {
                return Err(err(line, format!("unexpected byte 0x{c:02x}")));
            }
        }
    }
    Ok(out)
}

struct Parser<'a> {
    toks: Vec<(Tok, u32)>,
    pos: usize,
    file: &'a str,
    last_line: u32,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }
    fn line(&self) -> u32 {
        self.toks
            .get(self.pos)
            .map(|t| t.1)
            .unwrap_or(self.last_line)
    }
    fn next(&mut self) -> Result<Tok, XError> {
        match self.toks.get(self.pos) {
            Some((t, _)) => {
                self.pos += 1;
                Ok(t.clone())
            }
            None => Err(self.err("unexpected end of file")),
        }
    }
    fn err(&self, m: impl Into<String>) -> XError {
        XError::parse(self.file, Location::Line(self.line()), m)
    }
    fn expect(&mut self, want: Tok, what: &str) -> Result<(), XError> {
        let line = self.line();
        let t = self.next()?;
        if t == want {
            Ok(())
        } else {
            Err(XError::parse(
                self.file,
                Location::Line(line),
                format!("expected {what}, found {}", describe(&t)),
            ))
        }
    }
    fn ident(&mut self, what: &str) -> Result<String, XError> {
        let line = self.line();
        match self.next()? {
            Tok::Ident(s) => Ok(s),
            t => Err(XError::parse(
                self.file,
                Location::Line(line),
                format!("expected {what}, found {}", describe(&t)),
            )),
        }
    }

    fn items(&mut self) -> Result<Vec<Item>, XError> {
        let mut items = Vec::new();
        while let Some(t) = self.peek() {
            match t {
                Tok::Semi | Tok::Comma => self.pos += 1,
                Tok::Ident(s) if s == "template" => {
                    self.pos += 1;
                    items.push(Item::Template(self.template()?));
                }
                Tok::Ident(_) => {
                    let line = self.line();
                    let name = self.ident("a template name")?;
                    items.push(Item::Object(self.object(name, line, 0)?));
                }
                t => return Err(self.err(format!("expected a data object, found {}", describe(t)))),
            }
        }
        Ok(items)
    }

    fn template(&mut self) -> Result<Template, XError> {
        let name = self.ident("the template's name")?;
        self.expect(Tok::LBrace, "'{' after the template's name")?;
        let guid = match self.next()? {
            Tok::Guid(g) => g,
            t => {
                return Err(self.err(format!(
                    "expected the template's GUID, found {}",
                    describe(&t)
                )));
            }
        };
        let mut members = Vec::new();
        let mut restriction = Restriction::Closed;
        loop {
            match self.next()? {
                Tok::RBrace => break,
                Tok::Semi => {}
                Tok::LBracket => {
                    restriction = self.restriction()?;
                }
                Tok::Ident(word) => {
                    let type_name = if word == "array" {
                        self.ident("the array's element type")?
                    } else {
                        word
                    };
                    let mut member = TemplateMember {
                        type_name,
                        name: None,
                        dims: Vec::new(),
                    };
                    if let Some(Tok::Ident(_)) = self.peek() {
                        member.name = Some(self.ident("a member name")?);
                    }
                    while self.peek() == Some(&Tok::LBracket) {
                        self.pos += 1;
                        let d = match self.next()? {
                            Tok::Num(v) => match v.as_i64() {
                                Some(n) if (0..=u32::MAX as i64).contains(&n) => {
                                    Dim::Fixed(n as u32)
                                }
                                _ => return Err(self.err("array dimension is not a count")),
                            },
                            Tok::Ident(s) => Dim::Member(s),
                            t => {
                                return Err(self.err(format!(
                                    "expected an array dimension, found {}",
                                    describe(&t)
                                )));
                            }
                        };
                        member.dims.push(d);
                        self.expect(Tok::RBracket, "']' after the array dimension")?;
                    }
                    self.expect(Tok::Semi, "';' after the template member")?;
                    members.push(member);
                }
                t => {
                    return Err(self.err(format!("unexpected {} in template {name}", describe(&t))));
                }
            }
        }
        Ok(Template {
            name,
            guid,
            members,
            restriction,
        })
    }

    fn restriction(&mut self) -> Result<Restriction, XError> {
        let mut list = Vec::new();
        loop {
            match self.next()? {
                Tok::RBracket => return Ok(Restriction::Restricted(list)),
                Tok::Comma => {}
                Tok::Ident(s) if s.bytes().all(|b| b == b'.') => {
                    self.expect(Tok::RBracket, "']' after '...'")?;
                    return Ok(Restriction::Open);
                }
                Tok::Ident(s) => {
                    let g = if let Some(Tok::Guid(g)) = self.peek() {
                        let g = g.clone();
                        self.pos += 1;
                        Some(g)
                    } else {
                        None
                    };
                    list.push((s, g));
                }
                t => return Err(self.err(format!("unexpected {} in restriction", describe(&t)))),
            }
        }
    }

    fn object(&mut self, template: String, line: u32, depth: usize) -> Result<DataObject, XError> {
        if depth >= MAX_DEPTH {
            return Err(self.err(format!("objects nested deeper than {MAX_DEPTH} levels")));
        }
        let mut obj = DataObject {
            template,
            location: Location::Line(line),
            ..Default::default()
        };
        match self.next()? {
            Tok::LBrace => {}
            Tok::Ident(n) => {
                obj.name = Some(n);
                self.expect(Tok::LBrace, "'{' after the object's name")?;
            }
            t => {
                return Err(XError::parse(
                    self.file,
                    Location::Line(line),
                    format!(
                        "expected a name or '{{' after {:?}, found {}",
                        obj.template,
                        describe(&t)
                    ),
                ));
            }
        }
        if let Some(Tok::Guid(g)) = self.peek() {
            obj.guid = Some(g.clone());
            self.pos += 1;
        }
        loop {
            let line = self.line();
            match self.next().map_err(|_| {
                XError::parse(
                    self.file,
                    obj.location,
                    format!("object {:?} is not closed", obj.template),
                )
            })? {
                Tok::RBrace => break,
                Tok::Semi | Tok::Comma => {}
                Tok::Num(v) => obj.values.push(v),
                Tok::Str(s) => obj.values.push(Value::Str(s)),
                Tok::LBrace => {
                    let mut name = String::new();
                    let mut guid = None;
                    loop {
                        match self.next()? {
                            Tok::RBrace => break,
                            Tok::Ident(n) => name = n,
                            Tok::Guid(g) => guid = Some(g),
                            t => {
                                return Err(
                                    self.err(format!("unexpected {} in a reference", describe(&t)))
                                );
                            }
                        }
                    }
                    obj.children.push(Child::Reference { name, guid });
                }
                Tok::Ident(t)
                    if t.starts_with(|c: char| c.is_ascii_digit() || "+-.".contains(c)) =>
                {
                    return Err(XError::parse(
                        self.file,
                        Location::Line(line),
                        format!("{t:?} is not a number"),
                    ));
                }
                Tok::Ident(t) => {
                    let child = self.object(t, line, depth + 1)?;
                    obj.children.push(Child::Object(child));
                }
                t => {
                    return Err(XError::parse(
                        self.file,
                        Location::Line(line),
                        format!("unexpected {} in object {:?}", describe(&t), obj.template),
                    ));
                }
            }
        }
        Ok(obj)
    }
}

/// Parses a text body (everything after the 16-byte header); `start_line` is the line the
/// body starts on, so that messages name the file's own lines.
pub(crate) fn parse_body(body: &[u8], start_line: u32, file: &str) -> Result<Vec<Item>, XError> {
    let toks = lex(body, start_line, file)?;
    let last_line = toks.last().map(|t| t.1).unwrap_or(start_line);
    let mut p = Parser {
        toks,
        pos: 0,
        file,
        last_line,
    };
    p.items()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn msvc_special_numbers() {
        assert!(matches!(parse_number("-1.#IND00"), Some(Value::Float(f)) if f.is_nan()));
        assert!(matches!(parse_number("1.#QNAN0"), Some(Value::Float(f)) if f.is_nan()));
        assert_eq!(
            parse_number("-1.#INF00"),
            Some(Value::Float(f64::NEG_INFINITY))
        );
        assert_eq!(parse_number("12"), Some(Value::Int(12)));
        assert_eq!(parse_number("1e-3"), Some(Value::Float(0.001)));
        assert_eq!(parse_number("1.#XYZ"), None);
    }

    #[test]
    fn comments_separators_and_references() {
        let src = b"// c\nFrame a { # c\n 1;;2,3.5;; {b} Sub { \"s\"; } }\n";
        let items = parse_body(src, 1, "t").unwrap();
        let Item::Object(o) = &items[0] else { panic!() };
        assert_eq!(
            o.values,
            vec![Value::Int(1), Value::Int(2), Value::Float(3.5)]
        );
        assert_eq!(o.references().collect::<Vec<_>>(), vec!["b"]);
        assert_eq!(o.child("Sub").unwrap().values, vec![Value::Str("s".into())]);
    }

    #[test]
    fn names_may_hold_any_non_delimiter() {
        let src = b"Frame 1_Bone$(x)#2 { Mesh m~1 { 0;0; } }";
        let items = parse_body(src, 1, "t").unwrap();
        let Item::Object(o) = &items[0] else { panic!() };
        assert_eq!(o.name.as_deref(), Some("1_Bone$(x)#2"));
        assert_eq!(o.child("Mesh").unwrap().name.as_deref(), Some("m~1"));
        let e = parse_body(b"Frame a {\n\x01 }", 1, "f.x").unwrap_err();
        assert_eq!(e.to_string(), "f.x: line 2: unexpected byte 0x01");
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse_body(b"Frame a {\n 1;\n 2x;\n}", 1, "f.x").unwrap_err();
        assert_eq!(e.to_string(), "f.x: line 3: \"2x\" is not a number");
        let e = parse_body(b"Frame a {\n 1;\n", 1, "f.x").unwrap_err();
        assert!(e.to_string().contains("line 1") && e.to_string().contains("not closed"));
    }
}
