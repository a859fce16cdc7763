//! Every real .x file in ../shared/data/x loads with the counts established by reading the
//! files (grep) and cross-checked with assimp, or fails with the named problem; and each one
//! survives write → read unchanged.

mod common;

use monocap_testkit::assimp;

use monocap_xfile::{Encoding, XFile};

/// What one file holds. Frame, mesh and animation counts come from grepping the text files
/// (and from `assimp info`, whose node count is ours plus its `$dummy_root` when a file has
/// several top-level frames); vertex and face counts are the files' own nVertices/nFaces.
struct Expected {
    name: &'static str,
    encoding: Encoding,
    frames: usize,
    meshes: usize,
    vertices: usize,
    faces: usize,
    skin_weights: usize,
    sets: usize,
    animations: usize,
    key_blocks: usize,
    ticks: Option<u32>,
}

const EXPECTED: &[Expected] = &[
    Expected {
        name: "anim_test.x",
        encoding: Encoding::Text,
        frames: 4,
        meshes: 1,
        vertices: 1720,
        faces: 840,
        skin_weights: 4,
        sets: 1,
        animations: 4,
        key_blocks: 12,
        ticks: Some(24),
    },
    Expected {
        name: "fromtruespace_bin32.x",
        encoding: Encoding::Binary,
        frames: 1,
        meshes: 1,
        vertices: 4132,
        faces: 6656,
        skin_weights: 0,
        sets: 0,
        animations: 0,
        key_blocks: 0,
        ticks: None,
    },
    Expected {
        name: "kwxport_test_cubewithvcolors.x",
        encoding: Encoding::Text,
        frames: 1,
        meshes: 1,
        vertices: 24,
        faces: 12,
        skin_weights: 0,
        sets: 0,
        animations: 0,
        key_blocks: 0,
        ticks: None,
    },
    Expected {
        name: "test.x",
        encoding: Encoding::Text,
        frames: 1,
        meshes: 1,
        vertices: 24,
        faces: 12,
        skin_weights: 0,
        sets: 0,
        animations: 0,
        key_blocks: 0,
        ticks: None,
    },
    Expected {
        name: "test_cube_text.x",
        encoding: Encoding::Text,
        frames: 2,
        meshes: 1,
        vertices: 24,
        faces: 12,
        skin_weights: 1,
        sets: 0,
        animations: 0,
        key_blocks: 0,
        ticks: Some(24),
    },
    Expected {
        name: "test_cube_binary.x",
        encoding: Encoding::Binary,
        frames: 2,
        meshes: 1,
        vertices: 24,
        faces: 12,
        skin_weights: 1,
        sets: 0,
        animations: 0,
        key_blocks: 0,
        ticks: Some(24),
    },
    Expected {
        name: "test_cube_compressed.x",
        encoding: Encoding::BinaryZip,
        frames: 2,
        meshes: 1,
        vertices: 24,
        faces: 12,
        skin_weights: 1,
        sets: 0,
        animations: 0,
        key_blocks: 0,
        ticks: Some(24),
    },
    Expected {
        name: "BCN_Epileptic.X",
        encoding: Encoding::Text,
        frames: 57,
        meshes: 3,
        vertices: 1170 + 1196 + 648,
        faces: 1966 + 2036 + 1124,
        skin_weights: 54,
        sets: 1,
        animations: 57,
        key_blocks: 171,
        ticks: Some(4800),
    },
    Expected {
        name: "Testwuson.X",
        encoding: Encoding::Text,
        frames: 39,
        meshes: 1,
        vertices: 3205,
        faces: 3732,
        skin_weights: 37,
        sets: 3,
        animations: 117,
        key_blocks: 351,
        ticks: Some(4800),
    },
];

#[test]
fn every_file_loads_with_the_expected_counts() {
    let Some(dir) = monocap_testkit::shared_data("x") else {
        return;
    };
    for e in EXPECTED {
        let Expected {
            name,
            encoding: enc,
            frames,
            meshes,
            vertices: verts,
            faces,
            skin_weights: sw,
            sets,
            animations: anims,
            key_blocks: keys,
            ticks,
        } = *e;
        let x = XFile::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(x.header.encoding, enc, "{name}");
        assert_eq!(x.frames().len(), frames, "{name} frames");
        let m = x.meshes().unwrap();
        assert_eq!(m.len(), meshes, "{name} meshes");
        assert_eq!(
            m.iter().map(|m| m.vertices.len()).sum::<usize>(),
            verts,
            "{name} vertices"
        );
        assert_eq!(
            m.iter().map(|m| m.faces.len()).sum::<usize>(),
            faces,
            "{name} faces"
        );
        assert_eq!(
            m.iter().map(|m| m.skin_weights.len()).sum::<usize>(),
            sw,
            "{name} skin weights"
        );
        let s = x.animation_sets().unwrap();
        assert_eq!(s.len(), sets, "{name} sets");
        assert_eq!(
            s.iter().map(|s| s.animations.len()).sum::<usize>(),
            anims,
            "{name} animations"
        );
        let blocks: usize = s
            .iter()
            .flat_map(|s| &s.animations)
            .map(|a| a.keys.len())
            .sum();
        assert_eq!(blocks, keys, "{name} key blocks");
        assert_eq!(x.ticks_per_second(), ticks, "{name} ticks");
    }
}

#[test]
fn specific_values_match_the_files() {
    let Some(dir) = monocap_testkit::shared_data("x") else {
        return;
    };
    // anim_test.x: the first rotation key of pCylinder1 is `1;4;-1.000000,0,0,0;;` (line
    // 33372 of the file); joint1's first position key is 0,-4.795322,0.029240.
    let x = XFile::read(dir.join("anim_test.x")).unwrap();
    let set = &x.animation_sets().unwrap()[0];
    assert_eq!(set.name.as_deref(), Some("cylinder_test"));
    let cyl = &set.animations[0];
    assert_eq!(cyl.target.as_deref(), Some("pCylinder1"));
    let rot = cyl.keys.iter().find(|k| k.code == 0).unwrap();
    assert_eq!(rot.keys.len(), 24);
    assert_eq!(rot.keys[0].time, 1);
    assert_eq!(rot.keys[0].values, vec![-1.0, 0.0, 0.0, 0.0]);
    let j1 = set
        .animations
        .iter()
        .find(|a| a.target.as_deref() == Some("joint1"))
        .unwrap();
    let pos = j1.keys.iter().find(|k| k.code == 2).unwrap();
    assert_eq!(pos.keys[0].values, vec![0.0, -4.795322, 0.02924]);
    // The notes: the mesh names four bones but the hierarchy holds two joints.
    let mesh = &x.meshes().unwrap()[0];
    assert_eq!(mesh.skin_weights.len(), 4);
    let frames: Vec<String> = x.frames().into_iter().map(|f| f.name).collect();
    assert_eq!(frames, vec!["pCylinder1", "joint1", "joint2", "ikHandle1"]);

    // BCN_Epileptic.X: B_Root_Pelvis_L's matrix ends with the translation -0,0.038155,0.129130.
    let x = XFile::read(dir.join("BCN_Epileptic.X")).unwrap();
    let f = x
        .frames()
        .into_iter()
        .find(|f| f.name == "B_Root_Pelvis_L")
        .unwrap();
    let m = f.matrix.unwrap();
    assert_eq!(&m[12..16], &[-0.0, 0.038155, 0.12913, 1.0]);
    assert_eq!(f.local().w_axis.y, 0.038155);
    let ko = x
        .frames()
        .into_iter()
        .position(|f| f.name == "B_Knee_Left")
        .unwrap();
    let hip = x
        .frames()
        .into_iter()
        .position(|f| f.name == "B_Hip_Left")
        .unwrap();
    assert_eq!(x.frames()[ko].parent, Some(hip));
}

#[test]
fn the_three_cube_encodings_give_identical_meshes() {
    let Some(dir) = monocap_testkit::shared_data("x") else {
        return;
    };
    let text = XFile::read(dir.join("test_cube_text.x")).unwrap();
    let bin = XFile::read(dir.join("test_cube_binary.x")).unwrap();
    let zip = XFile::read(dir.join("test_cube_compressed.x")).unwrap();
    // The decompressed bzip body is the binary file's body byte for byte, so these trees are
    // equal exactly, locations aside.
    assert_eq!(bin.items, zip.items);
    let mt = text.meshes().unwrap();
    let mb = bin.meshes().unwrap();
    assert_eq!(mt.len(), 1);
    assert_eq!(mt[0].faces, mb[0].faces);
    assert_eq!(mt[0].name, mb[0].name);
    assert_eq!(mt[0].vertices.len(), mb[0].vertices.len());
    // Text holds 6 decimals, binary f32: they agree to the text's rounding.
    for (a, b) in mt[0].vertices.iter().zip(&mb[0].vertices) {
        assert!((*a - *b).length() < 1e-6, "{a} vs {b}");
    }
    assert_eq!(mt[0].skin_weights.len(), 1);
    assert_eq!(mt[0].skin_weights[0].frame, mb[0].skin_weights[0].frame);
    assert_eq!(mt[0].skin_weights[0].indices, mb[0].skin_weights[0].indices);
    assert_eq!(text.frames().len(), bin.frames().len());
    let names = |x: &XFile| {
        x.all_objects()
            .iter()
            .map(|o| (o.template.clone(), o.name.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(names(&text), names(&bin));
    let tn: Vec<_> = text
        .templates()
        .map(|t| (t.name.clone(), t.guid.clone(), t.members.clone()))
        .collect();
    let bn: Vec<_> = bin
        .templates()
        .map(|t| (t.name.clone(), t.guid.clone(), t.members.clone()))
        .collect();
    assert_eq!(tn, bn);
}

#[test]
fn out_of_range_skin_weights_fail_with_the_named_problem() {
    let Some(dir) = monocap_testkit::shared_data("x") else {
        return;
    };
    let e = XFile::read(dir.join("malformed_skinweights_oob.x"))
        .unwrap_err()
        .to_string();
    // The file's SkinWeights block (line 218) lists vertex 1000000 for a 24-vertex cube.
    assert!(e.contains("malformed_skinweights_oob.x"), "{e}");
    assert!(e.contains("line 218"), "{e}");
    assert!(
        e.contains("SkinWeights for frame Cube: vertex index 1000000 out of range (mesh Cube has 24 vertices)"),
        "{e}"
    );
}

#[test]
fn every_file_round_trips_through_the_text_writer() {
    let Some(dir) = monocap_testkit::shared_data("x") else {
        return;
    };
    for &Expected { name, .. } in EXPECTED {
        let x = XFile::read(dir.join(name)).unwrap();
        let text = x.to_text();
        let again = XFile::parse(text.as_bytes(), &format!("{name} rewritten"))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(again.items, x.items, "{name}");
        // Writing is deterministic: the second text equals the first.
        assert_eq!(again.to_text(), text, "{name}");
    }
}

#[test]
fn writing_goes_through_a_temporary_name() {
    let Some(dir) = monocap_testkit::shared_data("x") else {
        return;
    };
    let x = XFile::read(dir.join("test_cube_binary.x")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cube.x");
    x.write(&out).unwrap();
    let back = XFile::read(&out).unwrap();
    assert_eq!(back.items, x.items);
    let leftovers: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
    assert_eq!(leftovers.len(), 1, "only the target is left");
}

#[test]
fn assimp_reads_our_rewrites_with_the_originals_counts() {
    let Some(dir) = monocap_testkit::shared_data("x") else {
        return;
    };
    if !monocap_testkit::have_tool("assimp", "version") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    for name in [
        "BCN_Epileptic.X",
        "Testwuson.X",
        "test_cube_binary.x",
        "fromtruespace_bin32.x",
        "anim_test.x",
    ] {
        let x = XFile::read(dir.join(name)).unwrap();
        let out = tmp.path().join(format!("re_{name}"));
        x.write(&out).unwrap();
        let a = assimp::info(&dir.join(name));
        let b = assimp::info(&out);
        for key in [
            "Nodes",
            "Meshes",
            "Animations",
            "Vertices",
            "Faces",
            "Bones",
        ] {
            assert_eq!(a.value(key), b.value(key), "{name} {key}");
        }
    }
}
