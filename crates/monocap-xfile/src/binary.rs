//! The binary encoding (a stream of 16-bit tokens, little endian) and the MSZIP decompression
//! shared by `tzip` and `bzip`.

use crate::error::{Location, XError};
use crate::text::MAX_DEPTH;
use crate::tree::{Child, DataObject, Dim, Item, Restriction, Template, TemplateMember, Value};

const TOKEN_NAME: u16 = 1;
const TOKEN_STRING: u16 = 2;
const TOKEN_INTEGER: u16 = 3;
const TOKEN_GUID: u16 = 5;
const TOKEN_INTEGER_LIST: u16 = 6;
const TOKEN_FLOAT_LIST: u16 = 7;
const TOKEN_OBRACE: u16 = 10;
const TOKEN_CBRACE: u16 = 11;
const TOKEN_OPAREN: u16 = 12;
const TOKEN_CPAREN: u16 = 13;
const TOKEN_OBRACKET: u16 = 14;
const TOKEN_CBRACKET: u16 = 15;
const TOKEN_OANGLE: u16 = 16;
const TOKEN_CANGLE: u16 = 17;
const TOKEN_DOT: u16 = 18;
const TOKEN_COMMA: u16 = 19;
const TOKEN_SEMICOLON: u16 = 20;
const TOKEN_TEMPLATE: u16 = 31;
const TOKEN_ARRAY: u16 = 52;

/// The text keyword of a primitive type token (TOKEN_WORD … TOKEN_CSTRING).
fn primitive_name(tok: u16) -> Option<&'static str> {
    Some(match tok {
        40 => "WORD",
        41 => "DWORD",
        42 => "FLOAT",
        43 => "DOUBLE",
        44 => "CHAR",
        45 => "UCHAR",
        46 => "SWORD",
        47 => "SDWORD",
        48 => "VOID",
        // TOKEN_LPSTR is what the text format spells STRING.
        49 => "STRING",
        50 => "UNICODE",
        51 => "CSTRING",
        _ => return None,
    })
}

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    /// Offset of `data[0]` in the file, for messages.
    base: u64,
    file: &'a str,
    float_bits: u8,
}

impl Reader<'_> {
    fn err(&self, at: usize, m: impl Into<String>) -> XError {
        XError::parse(self.file, Location::Offset(self.base + at as u64), m)
    }
    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
    fn bytes(&mut self, n: usize, what: &str) -> Result<&[u8], XError> {
        if self.remaining() < n {
            return Err(self.err(
                self.pos,
                format!(
                    "{what} needs {n} bytes but only {} remain",
                    self.remaining()
                ),
            ));
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn u16(&mut self) -> Result<u16, XError> {
        let b = self.bytes(2, "a token")?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }
    fn u32(&mut self, what: &str) -> Result<u32, XError> {
        let b = self.bytes(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn peek(&self) -> Option<u16> {
        self.data
            .get(self.pos..self.pos + 2)
            .map(|b| u16::from_le_bytes([b[0], b[1]]))
    }
    /// A count followed by `elem` bytes per element; the count is checked against what is left
    /// in the file before anything is allocated.
    fn count(&mut self, elem: usize, what: &str) -> Result<usize, XError> {
        let at = self.pos;
        let n = self.u32(what)? as usize;
        if n.saturating_mul(elem) > self.remaining() {
            return Err(self.err(
                at,
                format!(
                    "{what} claims {n} elements ({} bytes) but only {} bytes remain",
                    n.saturating_mul(elem),
                    self.remaining()
                ),
            ));
        }
        Ok(n)
    }
    fn name_body(&mut self) -> Result<String, XError> {
        let n = self.count(1, "a name")?;
        Ok(String::from_utf8_lossy(self.bytes(n, "a name")?).into_owned())
    }
    fn guid_body(&mut self) -> Result<String, XError> {
        let b = self.bytes(16, "a GUID")?;
        let d1 = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        let d2 = u16::from_le_bytes([b[4], b[5]]);
        let d3 = u16::from_le_bytes([b[6], b[7]]);
        Ok(format!(
            "{d1:08x}-{d2:04x}-{d3:04x}-{:02x}{:02x}-{:02x}{:02x}{:02x}{:02x}{:02x}{:02x}",
            b[8], b[9], b[10], b[11], b[12], b[13], b[14], b[15]
        ))
    }
    fn expect(&mut self, want: u16, what: &str) -> Result<(), XError> {
        let at = self.pos;
        let t = self.u16()?;
        if t == want {
            Ok(())
        } else {
            Err(self.err(at, format!("expected {what}, found token {t}")))
        }
    }
    fn name(&mut self, what: &str) -> Result<String, XError> {
        self.expect(TOKEN_NAME, what)?;
        self.name_body()
    }

    fn items(&mut self) -> Result<Vec<Item>, XError> {
        let mut items = Vec::new();
        while self.remaining() > 0 {
            // Some writers pad the end of the stream with zero bytes.
            if self.data[self.pos..].iter().all(|&b| b == 0) {
                break;
            }
            let at = self.pos;
            match self.u16()? {
                TOKEN_TEMPLATE => items.push(Item::Template(self.template()?)),
                TOKEN_NAME => {
                    let t = self.name_body()?;
                    items.push(Item::Object(self.object(t, at, 0)?));
                }
                TOKEN_SEMICOLON | TOKEN_COMMA => {}
                t => return Err(self.err(at, format!("expected a data object, found token {t}"))),
            }
        }
        Ok(items)
    }

    fn template(&mut self) -> Result<Template, XError> {
        let name = self.name("the template's name")?;
        self.expect(TOKEN_OBRACE, "'{' after the template's name")?;
        self.expect(TOKEN_GUID, "the template's GUID")?;
        let guid = self.guid_body()?;
        let mut members = Vec::new();
        let mut restriction = Restriction::Closed;
        loop {
            let at = self.pos;
            let mut t = self.u16()?;
            match t {
                TOKEN_CBRACE => break,
                TOKEN_SEMICOLON => continue,
                TOKEN_OBRACKET => {
                    restriction = self.restriction()?;
                    continue;
                }
                _ => {}
            }
            let is_array = t == TOKEN_ARRAY;
            if is_array {
                t = self.u16()?;
            }
            let type_name = match t {
                TOKEN_NAME => self.name_body()?,
                p => match primitive_name(p) {
                    Some(s) => s.to_string(),
                    None => {
                        return Err(
                            self.err(at, format!("unexpected token {p} in template {name}"))
                        );
                    }
                },
            };
            let mut member = TemplateMember {
                type_name,
                name: None,
                dims: Vec::new(),
            };
            if self.peek() == Some(TOKEN_NAME) {
                member.name = Some(self.name("a member name")?);
            }
            while self.peek() == Some(TOKEN_OBRACKET) {
                self.pos += 2;
                let at = self.pos;
                let d = match self.u16()? {
                    TOKEN_INTEGER => Dim::Fixed(self.u32("an array dimension")?),
                    TOKEN_NAME => Dim::Member(self.name_body()?),
                    t => {
                        return Err(
                            self.err(at, format!("expected an array dimension, found token {t}"))
                        );
                    }
                };
                member.dims.push(d);
                self.expect(TOKEN_CBRACKET, "']' after the array dimension")?;
            }
            self.expect(TOKEN_SEMICOLON, "';' after the template member")?;
            members.push(member);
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
            let at = self.pos;
            match self.u16()? {
                TOKEN_CBRACKET => return Ok(Restriction::Restricted(list)),
                TOKEN_COMMA => {}
                TOKEN_DOT => {
                    self.expect(TOKEN_DOT, "'...'")?;
                    self.expect(TOKEN_DOT, "'...'")?;
                    self.expect(TOKEN_CBRACKET, "']' after '...'")?;
                    return Ok(Restriction::Open);
                }
                TOKEN_NAME => {
                    let n = self.name_body()?;
                    let g = if self.peek() == Some(TOKEN_GUID) {
                        self.pos += 2;
                        Some(self.guid_body()?)
                    } else {
                        None
                    };
                    list.push((n, g));
                }
                t => return Err(self.err(at, format!("unexpected token {t} in restriction"))),
            }
        }
    }

    fn object(&mut self, template: String, at: usize, depth: usize) -> Result<DataObject, XError> {
        if depth >= MAX_DEPTH {
            return Err(self.err(at, format!("objects nested deeper than {MAX_DEPTH} levels")));
        }
        let mut obj = DataObject {
            template,
            location: Location::Offset(self.base + at as u64),
            ..Default::default()
        };
        if self.peek() == Some(TOKEN_NAME) {
            obj.name = Some(self.name("the object's name")?);
        }
        self.expect(TOKEN_OBRACE, "'{' after the object's name")?;
        if self.peek() == Some(TOKEN_GUID) {
            self.pos += 2;
            obj.guid = Some(self.guid_body()?);
        }
        loop {
            let at = self.pos;
            let t = self.u16().map_err(|_| {
                XError::parse(
                    self.file,
                    obj.location,
                    format!("object {:?} is not closed", obj.template),
                )
            })?;
            match t {
                TOKEN_CBRACE => break,
                TOKEN_SEMICOLON | TOKEN_COMMA => {}
                TOKEN_INTEGER => obj.values.push(Value::Int(self.u32("an integer")? as i64)),
                TOKEN_INTEGER_LIST => {
                    let n = self.count(4, "an integer list")?;
                    obj.values.reserve(n);
                    for _ in 0..n {
                        let v = self.u32("an integer")?;
                        obj.values.push(Value::Int(v as i64));
                    }
                }
                TOKEN_FLOAT_LIST => {
                    let size = if self.float_bits == 64 { 8 } else { 4 };
                    let n = self.count(size, "a float list")?;
                    obj.values.reserve(n);
                    for _ in 0..n {
                        let b = self.bytes(size, "a float")?;
                        let v = if size == 8 {
                            f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])
                        } else {
                            f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64
                        };
                        obj.values.push(Value::Float(v));
                    }
                }
                TOKEN_STRING => {
                    let n = self.count(1, "a string")?;
                    let s = String::from_utf8_lossy(self.bytes(n, "a string")?).into_owned();
                    // Writers store C strings with their terminating zero; it is not content.
                    obj.values
                        .push(Value::Str(s.trim_end_matches('\0').to_string()));
                }
                TOKEN_OBRACE => {
                    let mut name = String::new();
                    let mut guid = None;
                    loop {
                        let at = self.pos;
                        match self.u16()? {
                            TOKEN_CBRACE => break,
                            TOKEN_NAME => name = self.name_body()?,
                            TOKEN_GUID => guid = Some(self.guid_body()?),
                            t => {
                                return Err(
                                    self.err(at, format!("unexpected token {t} in a reference"))
                                );
                            }
                        }
                    }
                    obj.children.push(Child::Reference { name, guid });
                }
                TOKEN_NAME => {
                    let t = self.name_body()?;
                    let child = self.object(t, at, depth + 1)?;
                    obj.children.push(Child::Object(child));
                }
                TOKEN_GUID | TOKEN_OPAREN | TOKEN_CPAREN | TOKEN_OANGLE | TOKEN_CANGLE => {
                    return Err(self.err(
                        at,
                        format!("unexpected token {t} in object {:?}", obj.template),
                    ));
                }
                t => {
                    return Err(self.err(
                        at,
                        format!("unknown token {t} in object {:?}", obj.template),
                    ));
                }
            }
        }
        Ok(obj)
    }
}

/// Parses a binary body; `base` is the body's offset in the file (16 for an uncompressed one).
pub(crate) fn parse_body(
    body: &[u8],
    base: u64,
    float_bits: u8,
    file: &str,
) -> Result<Vec<Item>, XError> {
    let mut r = Reader {
        data: body,
        pos: 0,
        base,
        file,
        float_bits,
    };
    r.items()
}

/// The "CK" signature that opens every MSZIP block.
const MSZIP_MAGIC: &[u8; 2] = b"CK";
/// An MSZIP block never holds more than 32 KiB of uncompressed data (the deflate window).
const MSZIP_BLOCK: usize = 32 * 1024;

/// Decompresses the body of a `tzip`/`bzip` file (`data` starts right after the 16-byte
/// header). Layout: a u32 with the uncompressed size of the whole file (header included), then
/// blocks of u16 uncompressed size, u16 compressed size, and that many bytes: "CK" and a raw
/// deflate stream. Each block may refer back into the previous blocks' output (the dictionary
/// is carried over), so every block is inflated into one growing buffer.
pub(crate) fn mszip_decompress(data: &[u8], file: &str) -> Result<Vec<u8>, XError> {
    use miniz_oxide::inflate::TINFLStatus;
    use miniz_oxide::inflate::core::{DecompressorOxide, decompress, inflate_flags};
    let err = |at: usize, m: String| XError::parse(file, Location::Offset(16 + at as u64), m);
    if data.len() < 4 {
        return Err(err(
            0,
            "compressed file too short for its size field".into(),
        ));
    }
    let total = u32::from_le_bytes([data[0], data[1], data[2], data[3]]) as usize;
    let mut out: Vec<u8> = Vec::new();
    let mut pos = 4;
    while pos + 4 <= data.len() {
        let uncompressed = u16::from_le_bytes([data[pos], data[pos + 1]]) as usize;
        let compressed = u16::from_le_bytes([data[pos + 2], data[pos + 3]]) as usize;
        let block_at = pos;
        pos += 4;
        if uncompressed > MSZIP_BLOCK {
            return Err(err(
                block_at,
                format!("MSZIP block claims {uncompressed} bytes, more than the 32768 allowed"),
            ));
        }
        if compressed < 2 || pos + compressed > data.len() {
            return Err(err(
                block_at,
                format!("MSZIP block of {compressed} bytes runs past the end of the file"),
            ));
        }
        let block = &data[pos..pos + compressed];
        if &block[..2] != MSZIP_MAGIC {
            return Err(err(pos, "MSZIP block does not start with \"CK\"".into()));
        }
        let start = out.len();
        out.resize(start + uncompressed, 0);
        let mut state = DecompressorOxide::new();
        // Non-wrapping output: back references may reach anywhere before `start`, i.e. into
        // earlier blocks.
        let flags = inflate_flags::TINFL_FLAG_USING_NON_WRAPPING_OUTPUT_BUF;
        let (status, _read, written) = decompress(&mut state, &block[2..], &mut out, start, flags);
        if status != TINFLStatus::Done || written != uncompressed {
            return Err(err(
                pos,
                format!(
                    "MSZIP block does not inflate to its {uncompressed} bytes ({status:?}, {written} written)"
                ),
            ));
        }
        pos += compressed;
    }
    if total >= 16 && out.len() != total - 16 {
        return Err(err(
            0,
            format!(
                "compressed file announces {} bytes but its blocks hold {}",
                total - 16,
                out.len()
            ),
        ));
    }
    Ok(out)
}
