//! Hostile and unusual input: truncations and corruptions never panic, counts larger than the
//! file are refused before allocating, errors say where, deep nesting is bounded, and MSZIP
//! blocks that refer back into earlier blocks inflate.

mod common;

use monocap_xfile::{MAX_DEPTH, XFile};

#[test]
fn truncated_and_corrupted_files_give_errors_not_panics() {
    let Some(dir) = monocap_testkit::shared_data("x") else {
        return;
    };
    for name in [
        "test_cube_text.x",
        "test_cube_binary.x",
        "test_cube_compressed.x",
    ] {
        let data = std::fs::read(dir.join(name)).unwrap();
        let mut failures = 0;
        for cut in 0..data.len() {
            if XFile::parse(&data[..cut], name).is_err() {
                failures += 1;
            }
        }
        // Nearly every prefix is incomplete; a text cut between top-level objects may be whole.
        assert!(
            failures > data.len() / 2,
            "{name}: only {failures} prefixes failed"
        );
        // Flip bytes one at a time (every 7th position): anything may happen but a panic.
        for i in (16..data.len()).step_by(7) {
            let mut d = data.clone();
            d[i] ^= 0xA5;
            let _ = XFile::parse(&d, name);
        }
    }
}

#[test]
fn errors_name_line_or_byte_offset() {
    let Some(dir) = monocap_testkit::shared_data("x") else {
        return;
    };
    let data = std::fs::read(dir.join("test_cube_binary.x")).unwrap();
    let e = XFile::parse(&data[..1000], "cube.bin.x")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("cube.bin.x: byte "), "{e}");
    let text = std::fs::read(dir.join("test_cube_text.x")).unwrap();
    let e = XFile::parse(&text[..text.len() - 3], "cube.txt.x")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("cube.txt.x: line "), "{e}");
    let e = XFile::parse(b"xof 0303zip 0032", "h.x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown format"), "{e}");
    let e = XFile::parse(b"PK\x03\x04 not an x file", "z.x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a DirectX .x file"), "{e}");
}

#[test]
fn huge_counts_are_refused_before_allocating() {
    // Binary: a float list claiming 0xFFFFFFFF floats in a 40-byte file.
    let mut bin = b"xof 0303bin 0032".to_vec();
    bin.extend(1u16.to_le_bytes()); // TOKEN_NAME
    bin.extend(4u32.to_le_bytes());
    bin.extend(b"Mesh");
    bin.extend(10u16.to_le_bytes()); // {
    bin.extend(7u16.to_le_bytes()); // TOKEN_FLOAT_LIST
    bin.extend(u32::MAX.to_le_bytes());
    bin.extend([0u8; 8]);
    let e = XFile::parse(&bin, "bomb.x").unwrap_err().to_string();
    assert!(
        e.contains("bomb.x: byte 30") && e.contains("4294967295 elements"),
        "{e}"
    );
    // Text: a mesh announcing four billion vertices.
    let e = XFile::parse(
        b"xof 0303txt 0032\nMesh m {\n 4000000000;\n 1;2;3;;\n 0;\n}\n",
        "t.x",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("line 2") && e.contains("nVertices is 4000000000 but only 4 values follow"),
        "{e}"
    );
    // A face index past the vertices.
    let e = XFile::parse(
        b"xof 0303txt 0032\nMesh m {\n 1;\n 1;2;3;;\n 1;\n 3;0,1,0;;\n}\n",
        "f.x",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("face 0: vertex index 1 out of range (mesh has 1 vertices)"),
        "{e}"
    );
}

#[test]
fn nesting_depth_is_bounded() {
    let nest = |n: usize| {
        let mut s = String::from("xof 0303txt 0032\n");
        for _ in 0..n {
            s.push_str("Frame {\n");
        }
        for _ in 0..n {
            s.push_str("}\n");
        }
        s
    };
    // Run on a thread with a known 8 MiB stack so the bound, not the test harness's stack size,
    // decides the outcome.
    let outcome = std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(move || {
            let ok = XFile::parse(nest(200).as_bytes(), "deep.x").map(|x| x.frames().len());
            let too_deep = XFile::parse(nest(100_000).as_bytes(), "deeper.x").map(|_| ());
            (ok.unwrap(), too_deep.unwrap_err().to_string())
        })
        .unwrap()
        .join()
        .unwrap();
    assert_eq!(outcome.0, 200);
    assert!(outcome.1.contains("nested deeper than"), "{}", outcome.1);
}

/// A minimal deflate bit writer for a hand-made fixed-Huffman block.
struct Bits {
    out: Vec<u8>,
    acc: u32,
    n: u32,
}

impl Bits {
    fn put(&mut self, value: u32, count: u32) {
        for i in 0..count {
            self.acc |= ((value >> i) & 1) << self.n;
            self.n += 1;
            if self.n == 8 {
                self.out.push(self.acc as u8);
                self.acc = 0;
                self.n = 0;
            }
        }
    }
    /// Huffman codes go most significant bit first.
    fn code(&mut self, code: u32, len: u32) {
        for i in (0..len).rev() {
            self.put((code >> i) & 1, 1);
        }
    }
    fn finish(mut self) -> Vec<u8> {
        if self.n > 0 {
            self.out.push(self.acc as u8);
        }
        self.out
    }
}

#[test]
fn mszip_blocks_share_their_dictionary() {
    let first = b"Frame A { }\n";
    let block1 = miniz_oxide::deflate::compress_to_vec(first, 6);
    // Block 2 holds no literal at all: one match of length 12 at distance 12, i.e. a copy of
    // block 1's output, which only works if the dictionary carries over.
    let mut b = Bits {
        out: Vec::new(),
        acc: 0,
        n: 0,
    };
    b.put(1, 1); // BFINAL
    b.put(1, 2); // fixed Huffman
    b.code(265 - 256, 7); // length symbol 265: lengths 11–12, one extra bit
    b.put(1, 1); // → 12
    b.code(6, 5); // distance code 6: distances 9–12, two extra bits
    b.put(3, 2); // → 12
    b.code(0, 7); // end of block (256)
    let block2 = b.finish();
    let mut file = b"xof 0303tzip0032".to_vec();
    file.extend(((16 + 2 * first.len()) as u32).to_le_bytes());
    for (plain, deflated) in [(first.len(), &block1), (first.len(), &block2)] {
        file.extend((plain as u16).to_le_bytes());
        file.extend(((deflated.len() + 2) as u16).to_le_bytes());
        file.extend(b"CK");
        file.extend(deflated.iter());
    }
    let x = XFile::parse(&file, "two_blocks.x").unwrap();
    let names: Vec<String> = x.frames().into_iter().map(|f| f.name).collect();
    assert_eq!(names, ["A", "A"]);
    // The same stream, with block 2's back reference reaching before the start: an error.
    let mut broken = file.clone();
    let at = broken.len() - block2.len();
    broken[at..].copy_from_slice(&{
        let mut b = Bits {
            out: Vec::new(),
            acc: 0,
            n: 0,
        };
        b.put(1, 1);
        b.put(1, 2);
        b.code(265 - 256, 7);
        b.put(1, 1);
        b.code(9, 5); // distance code 9: 25–32
        b.put(7, 3); // → 32, before the first byte
        b.code(0, 7);
        b.finish()
    });
    let e = XFile::parse(&broken, "bad.x").unwrap_err().to_string();
    assert!(e.contains("MSZIP block does not inflate"), "{e}");
}

#[test]
fn the_deepest_accepted_file_fits_a_small_thread_stack() {
    // 2 MiB is Rust's default for spawned threads; the deepest file the reader accepts, read,
    // viewed and written, must fit in it even in a debug build.
    let nest = |n: usize| {
        let mut s = String::from("xof 0303txt 0032\n");
        s.push_str(&"Frame {\n".repeat(n));
        s.push_str(&"}\n".repeat(n));
        s
    };
    let s = nest(MAX_DEPTH);
    let e = XFile::parse(nest(MAX_DEPTH + 1).as_bytes(), "too_deep.x")
        .map(|_| ())
        .unwrap_err();
    assert!(
        e.to_string().contains("nested deeper than 256 levels"),
        "{e}"
    );
    std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || {
            let x = XFile::parse(s.as_bytes(), "deep.x").unwrap();
            assert_eq!(x.frames().len(), MAX_DEPTH);
            let again = XFile::parse(x.to_text().as_bytes(), "again.x").unwrap();
            assert_eq!(again.items, x.items);
        })
        .unwrap()
        .join()
        .unwrap();
}
