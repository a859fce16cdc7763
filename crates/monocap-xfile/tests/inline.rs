//! Small hand-written files for what the real test files do not contain: matrix keys (3 and
//! 4), AnimationOptions, instance GUIDs and references by GUID, 64-bit floats in binary, and
//! the errors for impossible keys.

use monocap_xfile::{Child, KeyKind, Value, XFile};

const ANIMATED: &str = "xof 0302txt 0064
// comment
# another comment
Frame Bone { <01234567-89AB-cdef-0123-456789abcdef>
  FrameTransformMatrix { 1.0,0.0,0.0,0.0,0.0,1.0,0.0,0.0,0.0,0.0,1.0,0.0,0.0,0.0,0.0,1.0;; }
}
AnimationSet Move {
  Animation {
    { Bone }
    AnimationOptions { 1; 0; }
    AnimationKey { 3; 1; 0; 16; 1,0,0,0, 0,1,0,0, 0,0,1,0, 5,6,7,1;;; }
    AnimationKey { 4; 2; 0; 16; 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1;;, 10; 16; 1,0,0,0, 0,1,0,0, 0,0,1,0, 1,2,3,1;;; }
  }
  Animation { { <01234567-89ab-cdef-0123-456789abcdef> } AnimationKey { 1; 1; 0; 3; 2.0, 2.0, 2.0;;; } }
}
";

#[test]
fn matrix_keys_3_and_4_options_and_guid_references() {
    let x = XFile::parse(ANIMATED.as_bytes(), "anim.x").unwrap();
    assert_eq!((x.header.minor, x.header.float_bits), (2, 64));
    let bone = x.objects().next().unwrap();
    assert_eq!(
        bone.guid.as_deref(),
        Some("01234567-89ab-cdef-0123-456789abcdef")
    );
    let sets = x.animation_sets().unwrap();
    let a = &sets[0].animations[0];
    assert_eq!(a.target.as_deref(), Some("Bone"));
    assert_eq!(a.options, Some([1, 0]));
    assert_eq!(
        a.keys.iter().map(|k| (k.kind, k.code)).collect::<Vec<_>>(),
        [(KeyKind::Matrix, 3), (KeyKind::Matrix, 4)]
    );
    assert_eq!(&a.keys[0].keys[0].values[12..15], &[5.0, 6.0, 7.0]);
    assert_eq!(a.keys[1].keys[1].time, 10);
    let set = x.objects().find(|o| o.template == "AnimationSet").unwrap();
    let second = set.objects().nth(1).unwrap();
    assert_eq!(
        second.children[0],
        Child::Reference {
            name: String::new(),
            guid: Some("01234567-89ab-cdef-0123-456789abcdef".into())
        }
    );
    let back = XFile::parse(x.to_text().as_bytes(), "again.x").unwrap();
    assert_eq!(back.items, x.items);
}

#[test]
fn impossible_keys_are_errors() {
    let bad_type = ANIMATED.replace("AnimationKey { 1; 1;", "AnimationKey { 7; 1;");
    let e = XFile::parse(bad_type.as_bytes(), "k.x")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("k.x: line 14") && e.contains("unknown keyType 7"),
        "{e}"
    );
    let bad_count = ANIMATED.replace("0; 3; 2.0, 2.0, 2.0", "0; 4; 2.0, 2.0, 2.0, 2.0");
    let e = XFile::parse(bad_count.as_bytes(), "k.x")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("key 0 of a Scale key has 4 values, expected 3"),
        "{e}"
    );
}

#[test]
fn binary_with_64_bit_floats() {
    let mut b = b"xof 0303bin 0064".to_vec();
    let name = |b: &mut Vec<u8>, s: &str| {
        b.extend(1u16.to_le_bytes());
        b.extend((s.len() as u32).to_le_bytes());
        b.extend(s.as_bytes());
    };
    name(&mut b, "Frame");
    name(&mut b, "F");
    b.extend(10u16.to_le_bytes());
    name(&mut b, "FrameTransformMatrix");
    b.extend(10u16.to_le_bytes());
    b.extend(7u16.to_le_bytes());
    b.extend(16u32.to_le_bytes());
    for i in 0..16 {
        let v: f64 = if i % 5 == 0 {
            1.0
        } else if i == 13 {
            0.1
        } else {
            0.0
        };
        b.extend(v.to_le_bytes());
    }
    b.extend(11u16.to_le_bytes());
    b.extend(11u16.to_le_bytes());
    let x = XFile::parse(&b, "f64.x").unwrap();
    let f = &x.frames()[0];
    assert_eq!(f.name, "F");
    // 0.1 survives exactly only if read as a double.
    assert_eq!(f.local().w_axis.y, 0.1);
    let text = x.to_text();
    let back = XFile::parse(text.as_bytes(), "back.x").unwrap();
    assert_eq!(back.items, x.items);
    assert!(
        matches!(back.objects().next().unwrap().objects().next().unwrap().values[13], Value::Float(v) if v == 0.1)
    );
}

#[test]
fn exporter_quirks_from_the_notes() {
    // Blender's `-1.#IND00`/`1.#QNAN0`, doubled semicolons, a missing separator between
    // vertices, and a trailing separator after the last face.
    let src = "xof 0303txt 0032
Mesh quirky {
 3;
 0.0; 0.0; 0.0;;,
 1.0; -1.#IND00; 0.0;;
 0.0 1.#QNAN0 0.0;;;
 1;
 3; 0, 1, 2;;,
}
";
    let x = XFile::parse(src.as_bytes(), "quirky.x").unwrap();
    let m = &x.meshes().unwrap()[0];
    assert_eq!(m.vertices.len(), 3);
    assert!(m.vertices[1].y.is_nan() && m.vertices[2].y.is_nan());
    assert_eq!(m.faces, vec![vec![0, 1, 2]]);
    // NaN is written back in the MSVC spelling and compares equal after the round trip.
    let text = x.to_text();
    assert!(text.contains("-1.#IND00"), "{text}");
    assert_eq!(
        XFile::parse(text.as_bytes(), "again.x").unwrap().items,
        x.items
    );
}
