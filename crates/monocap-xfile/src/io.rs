//! Reading (header dispatch to text, binary or MSZIP) and writing files safely.

use std::path::Path;

use crate::error::{Location, XError};
use crate::tree::{Encoding, Header, XFile};

/// Largest file accepted by [`XFile::read`]: the biggest real .x files are a few MB; 1 GiB
/// keeps a mistaken path (a video, a disk image) from being read whole into memory.
pub const MAX_FILE_BYTES: u64 = 1 << 30;

fn parse_header(data: &[u8], file: &str) -> Result<Header, XError> {
    let bad = |m: String| XError::parse(file, Location::Offset(0), m);
    if data.len() < 16 {
        return Err(bad(format!(
            "{} bytes is too short for the 16-byte header",
            data.len()
        )));
    }
    if &data[0..4] != b"xof " {
        return Err(bad(format!(
            "not a DirectX .x file: starts with {:?}, not \"xof \"",
            String::from_utf8_lossy(&data[0..4])
        )));
    }
    let digits = |s: &[u8]| -> Option<u8> { std::str::from_utf8(s).ok()?.parse().ok() };
    let major = digits(&data[4..6]).ok_or_else(|| bad("version major is not a number".into()))?;
    let minor = digits(&data[6..8]).ok_or_else(|| bad("version minor is not a number".into()))?;
    let encoding = match &data[8..12] {
        b"txt " => Encoding::Text,
        b"bin " => Encoding::Binary,
        b"tzip" => Encoding::TextZip,
        b"bzip" => Encoding::BinaryZip,
        other => {
            return Err(bad(format!(
                "unknown format {:?} (expected txt, bin, tzip or bzip)",
                String::from_utf8_lossy(other)
            )));
        }
    };
    let float_bits = match &data[12..16] {
        b"0032" => 32,
        b"0064" => 64,
        other => {
            return Err(bad(format!(
                "unknown float size {:?} (expected 0032 or 0064)",
                String::from_utf8_lossy(other)
            )));
        }
    };
    Ok(Header {
        major,
        minor,
        encoding,
        float_bits,
    })
}

impl XFile {
    /// Parses a whole file from memory; `file` names it in error messages. The typed views
    /// are checked too ([`XFile::validate`]), so a file that loads can be used.
    pub fn parse(data: &[u8], file: &str) -> Result<XFile, XError> {
        let header = parse_header(data, file)?;
        let body = &data[16..];
        let items = match header.encoding {
            // The header is on line 1; in text files the body starts right after it.
            Encoding::Text => crate::text::parse_body(body, 1, file)?,
            Encoding::Binary => crate::binary::parse_body(body, 16, header.float_bits, file)?,
            Encoding::TextZip => {
                let plain = crate::binary::mszip_decompress(body, file)?;
                crate::text::parse_body(&plain, 1, &format!("{file} (decompressed)"))?
            }
            Encoding::BinaryZip => {
                let plain = crate::binary::mszip_decompress(body, file)?;
                crate::binary::parse_body(
                    &plain,
                    16,
                    header.float_bits,
                    &format!("{file} (decompressed)"),
                )?
            }
        };
        let x = XFile {
            header,
            items,
            source: file.to_string(),
        };
        x.validate()?;
        Ok(x)
    }

    /// Reads and parses a file.
    pub fn read(path: impl AsRef<Path>) -> Result<XFile, XError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let io = |source| XError::Io {
            file: name.clone(),
            source,
        };
        let len = std::fs::metadata(path).map_err(io)?.len();
        if len > MAX_FILE_BYTES {
            return Err(XError::parse(
                &name,
                Location::Offset(0),
                format!("{len} bytes is larger than the {MAX_FILE_BYTES} accepted"),
            ));
        }
        let data = std::fs::read(path).map_err(io)?;
        XFile::parse(&data, &name)
    }

    /// The tree as `xof 0303txt 0032` text.
    pub fn to_text(&self) -> String {
        crate::writer::to_text(self)
    }

    /// Writes the tree as text to `path`, through a temporary file in the same folder that is
    /// renamed over the target, so a reader never sees half a file and a failed write leaves
    /// the old one intact.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), XError> {
        write_text_atomically(path.as_ref(), &self.to_text())
    }
}

/// Writes `text` to `path` via a temporary name and a rename (monocap-core's
/// [`monocap_core::fsutil::write_atomic`], the project's one safe-output helper).
pub fn write_text_atomically(path: &Path, text: &str) -> Result<(), XError> {
    monocap_core::fsutil::write_atomic(path, text.as_bytes()).map_err(|source| XError::Io {
        file: path.display().to_string(),
        source,
    })
}
