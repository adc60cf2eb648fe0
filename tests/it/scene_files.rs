//! Scene files a user gets wrong: each mistake is answered with
//! `file:line:col`, what was wrong (the valid names where a name was
//! wrong), exit code 2, and nothing written. And the `Glsl` node, whose
//! compile errors are reported against the user's own file and line.

use crate::common;

use std::path::Path;
use std::process::Command;

use marcher::scene::{user_glsl, Scene};

fn error_of(text: &str) -> String {
    match Scene::from_source(text, Path::new("scene.ron")) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn assert_error(text: &str, at: &str, needles: &[&str]) {
    let e = error_of(text);
    // `at` is "line:col", or "line" where the column does not matter.
    let prefix = if at.contains(':') {
        format!("scene.ron:{at}: ")
    } else {
        format!("scene.ron:{at}:")
    };
    assert!(e.starts_with(&prefix), "expected {prefix} in `{e}`");
    for n in needles {
        assert!(e.contains(n), "expected `{n}` in `{e}`");
    }
}

/// A bounded repetition whose limits are each in range but whose copies
/// number past u32 (2001 cubed) once overflowed counting them (a panic in
/// debug builds); and an error in `lighting` is at `lighting`, not at 1:1.
#[test]
fn large_products_and_lighting_are_checked_where_they_are() {
    let scene = Scene::from_source(
        "Scene(root: RepeatBounded(period: (1, 1, 1), limit: (1000, 1000, 1000), of: Sphere(radius: 0.4)))",
        Path::new("scene.ron"),
    )
    .unwrap();
    assert!(scene.generate().source.contains("mapD"));
    assert_error(
        "Scene(\n  root: Sphere(radius: 0.8),\n  lighting: (ambient: -1),\n)",
        "3:3",
        &["lighting.ambient must be zero or more"],
    );
}

/// Scales multiply: two of 1e30, each valid alone, make a shape 1e60 times
/// larger, past float32, which rendered an empty picture with no warning
/// and passed `check`. Refused at the inner one, or at the root where a
/// definition's scale meets a written one; 1e30 in all is still a scene.
#[test]
fn nested_scales_are_checked_as_the_product_they_are() {
    assert_error(
        "Scene(root: Scale(factor: 1e30, of:\n  Scale(factor: 1e30, of: Sphere(radius: 1))))",
        "2:3",
        &["Scale", "scaled by 1.0e60", "between 1e-30 and 1e30"],
    );
    assert_error(
        "Scene(root: Scale(factor: 1e-20, of:\n  Scale(factor: 1e-20, of: Sphere(radius: 1))))",
        "2:3",
        &["scaled by 1.0e-40"],
    );
    assert_error(
        "Scene(\n  defs: {\"big\": Scale(factor: 1e20, of: Sphere(radius: 1))},\n  root: Scale(factor: 1e20, of: Ref(\"big\")),\n)",
        "3",
        &["with its definitions in place", "scaled by 1.0e40"],
    );
    Scene::from_source(
        "Scene(root: Scale(factor: 1e15, of: Scale(factor: 1e15, of: Sphere(radius: 1))))",
        Path::new("scene.ron"),
    )
    .unwrap();
}

#[test]
fn syntax_errors_say_where_and_what_was_expected() {
    assert_error(
        "Scene(\n    root: Union([\n        Sphere(radius: 1.0)\n        Box(size: (1, 1, 1)),\n    ]),\n)",
        "4:9",
        &["Expected comma", "found `Box`"],
    );
    assert_error("Scene(root: Sphere(radius: 1.0)", "1:31", &["Expected"]);
    assert_error("Scene(root: Sphere(radius: 1.0.0))", "1", &[]);
}

/// A repeated shape that reaches past its cell is valid (drawn whole) but
/// said, at its node; one inside its cell is not.
#[test]
fn a_repeat_wider_than_its_cell_is_noted_at_its_node() {
    let path = std::path::Path::new("scene.ron");
    let wide = marcher::scene::Scene::from_source(
        "Scene(\n  root: Repeat(period: (2, 0, 2), of: Box(size: (1.5, 0.5, 0.5))),\n)",
        path,
    )
    .unwrap();
    assert_eq!(wide.notes.len(), 1);
    let note = wide.notes[0].to_string();
    assert!(note.starts_with("scene.ron:2:9: Repeat:"), "{note}");
    assert!(
        note.contains("from (-1.5, -0.5, -0.5) to (1.5, 0.5, 0.5)"),
        "{note}"
    );
    assert!(note.contains("reaches past its cell"), "{note}");
    let inside = marcher::scene::Scene::from_source(
        "Scene(root: Repeat(period: (4, 0, 4), of: Box(size: (1.5, 0.5, 0.5))))",
        path,
    )
    .unwrap();
    assert!(inside.notes.is_empty(), "{:?}", inside.notes);
}

/// A node that reads a repetition's cell (Pick, CellScale, a material
/// with a PerCell texture, or a reference to a definition holding one)
/// with no repetition around it is noted at its node; inside one, or in a
/// definition only referenced inside one, it is not.
#[test]
fn a_per_cell_node_with_no_repetition_around_it_is_noted() {
    let path = std::path::Path::new("scene.ron");
    let notes = |body: &str| -> Vec<String> {
        let src = format!(
            "Scene(\n  materials: {{\"p\": (color: (1, 1, 1), texture: PerCell(colors: [(1, 0, 0), (0, 1, 0)]))}},\n  \
             defs: {{\"k\": CellScale(min: 0.5, max: 1, of: Box(size: (1, 1, 1)))}},\n  root: {body},\n)"
        );
        marcher::scene::Scene::from_source(&src, path)
            .unwrap()
            .notes
            .iter()
            .map(|n| n.to_string())
            .collect()
    };
    for (body, at, what) in [
        (
            "Pick([Sphere(radius: 1), Box(size: (1, 1, 1))])",
            "4:9: Pick:",
            "every copy is its first shape",
        ),
        (
            "Translate(by: (1, 0, 0), of: CellScale(min: 0.5, max: 1.5, of: Sphere(radius: 1)))",
            "4:38: CellScale:",
            "every copy has the same size",
        ),
        (
            "Material(name: \"p\", of: Repeat(period: (3, 0, 3), of: Sphere(radius: 1)))",
            "4:9: Material:",
            "a PerCell texture gives every copy the same colour",
        ),
        (
            "Union([Sphere(radius: 0.3), Ref(\"k\")])",
            "4:37: Ref:",
            "its definition `k` holds a CellScale",
        ),
    ] {
        let got = notes(body);
        assert_eq!(got.len(), 1, "{body}: {got:?}");
        assert!(got[0].starts_with(&format!("scene.ron:{at}")), "{}", got[0]);
        assert!(got[0].contains(what), "{}", got[0]);
        assert!(got[0].contains("there is none"), "{}", got[0]);
    }
    for body in [
        "Repeat(period: (3, 0, 3), of: Material(name: \"p\", of: Pick([Sphere(radius: 1), Ref(\"k\")])))",
        "RepeatBounded(period: (3, 0, 0), limit: (2, 0, 0), of: Ref(\"k\"))",
        "Sphere(radius: 1)",
    ] {
        assert!(notes(body).is_empty(), "{body}: {:?}", notes(body));
    }
}

/// What other tools' habits write, answered with what marcher expects.
#[test]
fn habits_from_other_tools_are_answered() {
    // Vectors in brackets, as in JSON or GLSL arrays.
    assert_error(
        "Scene(camera: LookAt(eye: [0, 1, 5], target: (0, 0, 0)), root: Sphere(radius: 1))",
        "1",
        &["Expected opening `(`", "written in parentheses: (x, y, z)"],
    );
    // A non-uniform scale.
    assert_error(
        "Scene(root: Scale(factor: (1, 2, 1), of: Sphere(radius: 1)))",
        "1",
        &[
            "`factor` takes a number or a motion of one",
            "`Scale` takes one number",
            "`Stretch(by: (x, y, z)",
        ],
    );
    // A vector where one number goes.
    assert_error(
        "Scene(root: Sphere(radius: (1, 2)))",
        "1",
        &["Expected float", "one number, not a vector"],
    );
}

#[test]
fn unknown_names_list_the_valid_ones() {
    assert_error(
        "Scene(\n  root: Spher(radius: 1),\n)",
        "2:9",
        &["`Spher`", "`Sphere`", "`Mandelbulb`", "`RepeatBounded`"],
    );
    assert_error(
        "Scene(root: Sphere(radius: 1, colour: 3))",
        "1",
        &["`colour`", "`radius`"],
    );
    assert_error(
        "Scene(effects: [Shadows(Sofft(k: 3))], root: Sphere(radius: 1))",
        "1",
        &["`Sofft`", "`Soft`", "`Improved`"],
    );
    assert_error(
        "Scene(effects: [Mist(coefficient: 1)], root: Sphere(radius: 1))",
        "1",
        &["`Mist`", "`Attenuation`", "`Fog`", "`AmbientOcclusion`"],
    );
    assert_error(
        "Scene(rooot: Sphere(radius: 1))",
        "1",
        &["`rooot`", "`root`"],
    );
}

#[test]
fn out_of_range_values_name_the_node_and_field() {
    let cases: [(&str, &str, &[&str]); 8] = [
        (
            "Scene(\n  root: Union([\n    Box(size: (1, 1, 1)),\n    Translate(by: (1, 0, 0), of: Sphere(radius: -1)),\n  ]),\n)",
            "4:34",
            &["Sphere", "radius", "-1"],
        ),
        ("Scene(root: Menger(size: 1, iterations: 40))", "1:13", &["Menger", "iterations", "40", "8"]),
        ("Scene(root: Sphere(radius: NaN))", "1:13", &["Sphere", "radius", "NaN"]),
        (
            "Scene(root: Rotate(axis: (0, 0, 0), degrees: 30, of: Box(size: (1, 1, 1))))",
            "1:13",
            &["Rotate", "axis", "zero"],
        ),
        ("Scene(root: Plane(normal: (0, 0, 0)))", "1:13", &["Plane", "normal"]),
        ("Scene(root: Box(size: (1, 0, 1)))", "1:13", &["Box", "size"]),
        (
            "Scene(root: Union([Sphere(radius: 1), Blend(amount: 2, a: Sphere(radius: 1), b: Sphere(radius: 2))]))",
            "1:39",
            &["Blend", "amount"],
        ),
        (
            "Scene(effects: [AntiAliasing(samples: 0)], root: Sphere(radius: 1))",
            "1",
            &["AntiAliasing", "samples"],
        ),
    ];
    for (text, at, needles) in cases {
        assert_error(text, at, needles);
    }
}

#[test]
fn missing_materials_and_files_are_named() {
    assert_error(
        "Scene(\n  materials: { \"red\": (color: (1, 0, 0)) },\n  root: Material(name: \"blue\", of: Sphere(radius: 1)),\n)",
        "3:9",
        &["no material `blue`", "`red`"],
    );
    assert_error(
        "Scene(\n  root: Glsl(file: \"nowhere.glsl\", lipschitz: 1),\n)",
        "2:20",
        &["nowhere.glsl", "there is no Glsl file here"],
    );
}

#[test]
fn limits_on_size_and_depth() {
    let mut deep = String::from("Sphere(radius: 1)");
    for _ in 0..70 {
        deep = format!("Translate(by: (0, 0, 0), of: {deep})");
    }
    assert!(error_of(&format!("Scene(root: {deep})")).contains("deeper than 64"));
    let many = vec!["Sphere(radius: 1)"; 2100].join(", ");
    assert!(error_of(&format!("Scene(root: Union([{many}]))")).contains("more than 2048 nodes"));
}

#[test]
fn the_binary_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("bad.ron");
    std::fs::write(
        &scene,
        "Scene(\n  root: Menger(size: -1, iterations: 3),\n)\n",
    )
    .unwrap();
    let (code, err, made) = render_cli(dir.path(), &scene);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("bad.ron:2:9: Menger: size"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!made);
    let out = dir.path().join("out.png");
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args([
            "render",
            "/nonexistent/scene.ron",
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("/nonexistent/scene.ron: there is no scene file here"),
        "{err}"
    );
}

/// `marcher render FILE` on a file that is not a usable scene: one line
/// about the file (no made-up `:0:0:` location, the place where there is
/// one), exit 2, promptly (a FIFO is not waited on, `/dev/zero` not read
/// until memory runs out), and no picture.
#[test]
fn unusable_scene_files_are_named_for_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo.ron");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let utf8 = dir.path().join("latin1.ron");
    std::fs::write(&utf8, b"Scene(\n  root: Sphere(radius: 1)), // caf\xe9\n").unwrap();
    let big = dir.path().join("big.ron");
    std::fs::write(&big, vec![b' '; 5 << 20]).unwrap();
    let folder = dir.path().join("folder.ron");
    std::fs::create_dir(&folder).unwrap();
    let out = dir.path().join("out.png");
    let cases: [(&Path, &str); 6] = [
        (&fifo, "fifo.ron: not a regular file"),
        (Path::new("/dev/zero"), "/dev/zero: not a regular file"),
        (
            &utf8,
            "latin1.ron:2:35: the scene file is not UTF-8 text: the byte 0xe9",
        ),
        (
            &big,
            "big.ron: the scene file is 5242880 bytes or more; the limit is 4194304",
        ),
        (&folder, "folder.ron: this is a folder, not a scene file"),
        (
            &dir.path().join("none.ron"),
            "none.ron: there is no scene file here",
        ),
    ];
    for (scene, want) in cases {
        let start = std::time::Instant::now();
        let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
            .arg("render")
            .arg(scene)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", scene.display());
        assert!(err.contains(want), "expected `{want}` in {err}");
        assert!(!err.contains(":0:0"), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(start.elapsed().as_secs() < 20, "{}", scene.display());
        assert!(!out.exists());
    }
}

#[test]
fn a_byte_order_mark_is_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("bom.ron");
    std::fs::write(&scene, b"\xEF\xBB\xBFScene(root: Sphere(radius: 1))").unwrap();
    assert!(Scene::load(&scene).is_ok());
}

#[test]
fn a_material_defined_twice_is_an_error() {
    assert_error(
        "Scene(\n  materials: {\n    \"red\": (color: (1, 0, 0)),\n    \"red\": (color: (0, 1, 0)),\n  },\n  root: Sphere(radius: 1),\n)",
        "4:6",
        &["the material `red` is defined twice"],
    );
    // Said once, between backticks, with no stray quote (it once read
    // "found `red\"`"), in characters for a name that is not ASCII.
    let e = error_of(
        "Scene(\n  materials: {\n    \"bällé\": (color: (1, 0, 0)),\n    \"bällé\": (color: (0, 1, 0)),\n  },\n  root: Sphere(radius: 1),\n)",
    );
    assert_eq!(
        e, "scene.ron:4:6: the material `bällé` is defined twice",
        "{e}"
    );
}

/// A name with a newline or of a megabyte is echoed on one short line.
#[test]
fn echoed_names_are_escaped_and_shortened() {
    let long = "m".repeat(1 << 20);
    for name in ["a\nb", long.as_str()] {
        let text = format!(
            "Scene(materials: {{\"red\": ()}}, root: Material(name: {name:?}, of: Sphere(radius: 1)))"
        );
        let e = error_of(&text);
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(e.len() < 300, "{} characters", e.len());
        assert!(e.contains("no material"), "{e}");
    }
    assert!(error_of(
        "Scene(materials: {\"red\": ()}, root: Material(name: \"a\\nb\", of: Sphere(radius: 1)))"
    )
    .contains("`a\\nb`"));
}

/// The depth limit counts tree levels, the same for every kind of node:
/// 64 nested smooth unions are accepted, as 64 translations are, and 65 of
/// either are refused with the same words.
#[test]
fn the_depth_limit_is_the_same_for_every_node() {
    let nest = |levels: usize, smooth: bool| {
        let mut t = String::from("Sphere(radius: 1)");
        for _ in 0..levels {
            t = if smooth {
                format!("SmoothUnion(radius: 0.1, of: [{t}, Sphere(radius: 1)])")
            } else {
                format!("Translate(by: (0, 0, 0), of: {t})")
            };
        }
        format!("Scene(root: {t})")
    };
    for smooth in [false, true] {
        let ok = nest(63, smooth);
        Scene::from_source(&ok, Path::new("scene.ron"))
            .unwrap_or_else(|e| panic!("smooth {smooth}: 63 levels refused: {e}"));
        assert!(
            error_of(&nest(65, smooth)).contains("nested deeper than 64"),
            "smooth {smooth}"
        );
    }
}

#[test]
fn glsl_files_with_nul_bytes_or_non_ascii_are_located() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.ron");
    std::fs::write(&scene, "Scene(root: Glsl(file: \"f.glsl\", lipschitz: 1))").unwrap();
    for (body, want) in [
        (
            &b"float sdf(vec3 p) {\n  return length(p) - 1.0;\0\n}\n"[..],
            "f.glsl:2:26: GLSL is ASCII text; found a NUL byte",
        ),
        (
            "// caf\u{e9}\nfloat sdf(vec3 p) { return length(p) - 1.0; }\n".as_bytes(),
            "f.glsl:1:7: GLSL is ASCII text; found `\u{e9}`",
        ),
    ] {
        std::fs::write(dir.path().join("f.glsl"), body).unwrap();
        let e = Scene::load(&scene).unwrap_err().to_string();
        assert!(e.contains(want), "expected `{want}` in {e}");
    }
}

#[test]
fn glsl_nodes_run_the_users_distance_function() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("wobble.glsl"),
        "// A sphere with ripples: |grad| <= 1 + 0.1 * 5.\nfloat sdf(vec3 p) {\n    return length(p) - 1.0 + 0.1 * sin(5.0 * p.x);\n}\n",
    )
    .unwrap();
    let path = dir.path().join("s.ron");
    let text =
        "Scene(root: Translate(by: (1, 0, 0), of: Glsl(file: \"wobble.glsl\", lipschitz: 1.5)))";
    let scene = Scene::from_source(text, &path).unwrap();
    let device = common::device();
    let pts = common::points(200, [0.0; 3], 2.0, 1);
    for (p, s) in pts.iter().zip(common::probe(&device, &scene, &pts)) {
        let q = [p[0] - 1.0, p[1], p[2]];
        let l = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
        let want = (l - 1.0 + 0.1 * (5.0 * q[0]).sin()) / 1.5;
        assert!(
            (s.distance - want).abs() < 1e-4,
            "at {p:?}: {} vs {want}",
            s.distance
        );
    }
}

#[test]
fn glsl_compile_errors_point_into_the_users_file() {
    let dir = tempfile::tempdir().unwrap();
    let user = dir.path().join("broken.glsl");
    std::fs::write(
        &user,
        "float sdf(vec3 p) {\n    return lenght(p) - 1.0;\n}\n",
    )
    .unwrap();
    let scene_path = dir.path().join("s.ron");
    std::fs::write(
        &scene_path,
        "Scene(root: Glsl(file: \"broken.glsl\", lipschitz: 1))",
    )
    .unwrap();
    let (code, err, made) = render_cli(dir.path(), &scene_path);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(&format!("{}:2:12: 'lenght'", user.display())),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!made);
    // A file without the function is refused before compiling.
    std::fs::write(&user, "float other(vec3 p) { return 0.0; }\n").unwrap();
    let e = Scene::load(&scene_path).unwrap_err().to_string();
    assert!(e.contains("does not define `float sdf(vec3 p)`"), "{e}");
}

/// The scene the README's first five minutes write is valid and shows
/// what the README says: a red ball (the picture's centre) on a lit floor
/// (its bottom row, checks bright and dark), with no ray out of steps at
/// 160x90.
#[test]
fn the_readmes_first_scene_shows_a_red_ball_on_a_floor() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let code = readme
        .split("```ron")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("the README writes a scene in a ```ron block");
    let scene = Scene::from_source(code, Path::new("my.ron")).unwrap_or_else(|e| panic!("{e}"));
    let device = common::device();
    let frame = common::render(&device, &scene, 160, 90, 1.0);
    let [r, g, b] = common::mean_rgb(&frame, 80.0, 45.0, 2);
    assert!(
        r > 120.0 && r > 3.0 * g && r > 3.0 * b,
        "the centre is not red: {r} {g} {b}"
    );
    let floor: Vec<f32> = (0..160)
        .map(|x| common::luminance(common::rgb(&frame, x, 89)))
        .collect();
    let bright = floor.iter().filter(|&&l| l > 120.0).count();
    assert!(
        bright > 40 && bright < 120,
        "the floor's checks: {bright} of 160 bright"
    );
    assert_eq!(frame.tally.exhausted_misses + frame.tally.exhausted_hits, 0);
    common::assert_no_validation_errors(&device);
}

/// Every node example in docs/scenes.md is a valid scene root, so the
/// documentation cannot drift from the format.
#[test]
fn every_example_in_the_docs_parses() {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scenes.md")).unwrap();
    let mut roots = 0;
    for line in doc.lines().filter(|l| l.starts_with('|')) {
        // Table rows: the example is the code span in the second column.
        let cols: Vec<&str> = line.split('|').collect();
        let Some(example) = cols
            .get(2)
            .and_then(|c| c.trim().strip_prefix('`'))
            .and_then(|c| c.strip_suffix('`'))
        else {
            continue;
        };
        if example.starts_with("Glsl") {
            continue; // needs its file
        }
        let text = format!("Scene(materials: {{ \"red\": (color: (1, 0, 0)) }}, root: {example})");
        Scene::from_source(&text, Path::new("docs.ron"))
            .unwrap_or_else(|e| panic!("{example}: {e}"));
        roots += 1;
    }
    assert!(roots >= 30, "only {roots} node examples found");
    // The whole-scene examples in ```ron blocks that start with `Scene(`.
    let mut scenes = 0;
    for block in doc.split("```ron").skip(1) {
        let code = block.split("```").next().unwrap().trim();
        if code.starts_with("Scene(") {
            Scene::from_source(code, Path::new("docs.ron"))
                .unwrap_or_else(|e| panic!("{code}: {e}"));
            scenes += 1;
        }
    }
    assert!(scenes >= 2);
    // Every ```glsl block is a valid `Glsl` file.
    let mut files = 0;
    for block in doc.split("```glsl").skip(1) {
        let code = block.split("```").next().unwrap();
        let confined = user_glsl::confine(code, 0).unwrap_or_else(|e| panic!("{code}: {e:?}"));
        user_glsl::check(code, &confined, 0).unwrap_or_else(|e| panic!("{code}: {e:?}"));
        files += 1;
    }
    assert!(files >= 2);
}

/// Wrong forms of every kind of thing the format holds, each answered at
/// its place with the right form: a number where fields are named, a name
/// where a vector goes, a variant without its parentheses, a vector where a
/// list goes, a misnamed variant (RON lists the right ones), a motion
/// missing a field.
#[test]
fn wrong_forms_are_answered_with_the_right_one() {
    let cases: &[(&str, &str, &[&str])] = &[
        // nodes
        (
            "Scene(root: Sphere(1))",
            "1:20",
            &["expected a field's name, found `1`", "`Sphere(radius: 1)`"],
        ),
        (
            "Scene(root: Torus(1, 0.2))",
            "1:19",
            &["`Torus(major: 1, minor: 0.25)`"],
        ),
        (
            "Scene(root: Rotate(axis: Y, degrees: 10, of: Sphere(radius: 1)))",
            "1:25",
            &["for the Y axis write `(0, 1, 0)`"],
        ),
        (
            "Scene(root: Mirror(axes: X, of: Sphere(radius: 1)))",
            "1:25",
            &["`axes` is a list in brackets, as in `[X]`"],
        ),
        (
            "Scene(root: Sphre(radius: 1))",
            "1:13",
            &[
                "`Sphre`",
                "did you mean `Sphere`? as in `Sphere(radius: 1)`",
            ],
        ),
        // effects
        (
            "Scene(effects: [Shadows(Soft(16))], root: Sphere(radius: 1))",
            "1:30",
            &["`Soft` takes named fields, as in `Soft(k: 32)`"],
        ),
        (
            "Scene(effects: [Shadows], root: Sphere(radius: 1))",
            "1:24",
            &["`Shadows` takes its settings in parentheses, as in `Shadows(Soft(k: 32))`"],
        ),
        (
            "Scene(effects: [AntiAliasing(4)], root: Sphere(radius: 1))",
            "1:30",
            &["`AntiAliasing(samples: 4)`"],
        ),
        (
            "Scene(effects: [Fogg(density: 1)], root: Sphere(radius: 1))",
            "1:17",
            &["did you mean `Fog`? as in `Fog(density: 0.04)`"],
        ),
        // cameras and lights
        (
            "Scene(camera: Orbit(distance: 5, target: 0), root: Sphere(radius: 1))",
            "1:41",
            &["`target` is a vector, written `(x, y, z)`"],
        ),
        (
            "Scene(camera: LookAt((0, 1, 5), (0, 0, 0)), root: Sphere(radius: 1))",
            "1:22",
            &["`LookAt(eye: (3, 2, 5)"],
        ),
        (
            "Scene(lights: [Point((1, 2, 3))], root: Sphere(radius: 1))",
            "1:22",
            &["`Point(position: (5, 10, 5)"],
        ),
        // motions
        (
            "Scene(root: Translate(by: Swing(centre: (0, 0, 0)), of: Sphere(radius: 1)))",
            "1:50",
            &[
                "`by` takes a vector `(x, y, z)` or a motion of one",
                "missing field named `amplitude`",
            ],
        ),
        (
            "Scene(root: Rotate(axis: (0, 1, 0), degrees: Spin(90), of: Sphere(radius: 1)))",
            "1:46",
            &[
                "`degrees` takes a number or a motion of one",
                "`Drift(rate: 45)`",
            ],
        ),
        // textures and enums of one word
        (
            "Scene(materials: { \"m\": (texture: Checker((0, 0, 0))) }, root: Sphere(radius: 1))",
            "1:43",
            &["`Checker(other: (0, 0, 0), scale: 1)`"],
        ),
        (
            "Scene(march: (method: fast), root: Sphere(radius: 1))",
            "1:23",
            &["`Plain`, `Fast`, or `Relaxed`", "did you mean `Fast`?"],
        ),
        (
            "Scene(march: (normal: Centered), root: Sphere(radius: 1))",
            "1:23",
            &["did you mean `Central`?"],
        ),
    ];
    for (text, at, needles) in cases {
        let e = error_of(text);
        assert!(
            e.starts_with(&format!("scene.ron:{at}: ")),
            "{text}: at {at}? {e}"
        );
        for n in *needles {
            assert!(e.contains(n), "{text}: expected `{n}` in `{e}`");
        }
        assert!(
            !e.contains("r#"),
            "{text}: RON's raw-identifier advice: {e}"
        );
    }
    // Colours on a 0-255 scale are taken (above 1 is brighter than white)
    // and said, with the colour they meant.
    let scene = Scene::from_source(
        "Scene(root: Color(color: (255, 128, 0), of: Sphere(radius: 1)))",
        Path::new("scene.ron"),
    )
    .unwrap();
    let note = scene
        .notes
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join("\n");
    assert!(
        note.contains("looks like a 0-255 colour") && note.contains("(1, 0.502, 0)"),
        "{note}"
    );
    let plain = Scene::from_source(
        "Scene(root: Color(color: (2, 2, 2), of: Sphere(radius: 1)))",
        Path::new("scene.ron"),
    )
    .unwrap();
    assert!(plain.notes.iter().all(|n| !n.to_string().contains("0-255")));
}

/// Every example of docs/scenes.md's "What moves" table is valid where it
/// goes (a node as the root, a light in `lights`, a material in
/// `materials`, a camera as the camera) and moves.
#[test]
fn every_example_of_what_moves_parses_and_moves() {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scenes.md")).unwrap();
    let table = doc
        .split("## What moves")
        .nth(1)
        .and_then(|t| t.split("\n## ").next())
        .expect("a What moves section");
    let mut checked = 0;
    for line in table
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains('`'))
    {
        let cols: Vec<&str> = line.split('|').map(str::trim).collect();
        let Some(examples) = cols.get(3) else {
            continue;
        };
        for example in examples.split("`, `") {
            let example = example.trim_matches('`');
            let text = if example.starts_with("Point(") {
                format!("Scene(lights: [{example}], root: Sphere(radius: 1))")
            } else if example.starts_with('"') {
                let name = example.split('"').nth(1).unwrap();
                format!(
                    "Scene(materials: {{ {example} }}, root: Material(name: \"{name}\", of: Sphere(radius: 1)))"
                )
            } else if example.starts_with("Orbit(") {
                format!("Scene(camera: {example}, root: Sphere(radius: 1))")
            } else if example.starts_with("return") {
                continue; // a Glsl line
            } else {
                format!("Scene(camera: LookAt(eye: (0, 1, 5), target: (0, 0, 0)), root: {example})")
            };
            let scene = Scene::from_source(&text, Path::new("docs.ron"))
                .unwrap_or_else(|e| panic!("{example}: {e}"));
            assert!(scene.moves(), "{example} does not move");
            checked += 1;
        }
    }
    assert!(checked >= 11, "only {checked} examples of what moves");
}

/// Renders `scene` with the CLI: (exit code, stderr, whether a PNG came).
fn render_cli(dir: &Path, scene: &Path) -> (Option<i32>, String, bool) {
    let out = dir.join("out.png");
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args([
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .args(["--width", "64", "--height", "36"])
        .output()
        .unwrap();
    let made = out.exists();
    let _ = std::fs::remove_file(&out);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        made,
    )
}

/// A scene from someone else reads nothing outside its own folder, and
/// nothing there but `.glsl` files: `..`, an absolute path, another kind of
/// file and a symbolic link out are each refused at the name in the scene,
/// exit 2, one line that quotes none of the file; a file in a subfolder, and
/// a link that stays inside, are read.
#[test]
fn glsl_files_are_read_only_inside_the_scenes_folder() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("scene");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    let sphere = "float sdf(vec3 p) { return length(p) - 1.0; }\n";
    // Outside the folder, a file that would compile, and a secret.
    std::fs::write(root.path().join("outside.glsl"), sphere).unwrap();
    std::fs::write(root.path().join("secret.env"), "TOKEN_hunter2\n").unwrap();
    std::fs::write(dir.join("secret.env"), "TOKEN_hunter2\n").unwrap();
    std::fs::write(dir.join("sub/in.glsl"), sphere).unwrap();
    std::os::unix::fs::symlink(root.path().join("outside.glsl"), dir.join("out.glsl")).unwrap();
    std::os::unix::fs::symlink(dir.join("sub/in.glsl"), dir.join("in.glsl")).unwrap();
    let outside = root.path().join("outside.glsl");
    let scene = dir.join("s.ron");
    for (file, want) in [
        ("../outside.glsl", "without `..`"),
        ("sub/../../secret.env", "without `..`"),
        (outside.to_str().unwrap(), "not by an absolute path"),
        ("/etc/fstab", "not by an absolute path"),
        ("secret.env", "a `.glsl` file"),
        (
            "out.glsl",
            "a symbolic link leads out of the scene's folder",
        ),
    ] {
        std::fs::write(
            &scene,
            format!("Scene(root: Glsl(file: {file:?}, lipschitz: 1))"),
        )
        .unwrap();
        let (code, err, made) = render_cli(&dir, &scene);
        let err = err.trim();
        assert_eq!(code, Some(2), "{file}: {err}");
        assert!(!made, "{file}");
        assert_eq!(err.lines().count(), 1, "{file}: {err}");
        assert!(err.contains("s.ron:1:"), "{file}: {err}");
        assert!(err.contains(want), "{file}: expected `{want}` in {err}");
        assert!(
            !err.contains("hunter2") && !err.contains("TOKEN"),
            "{file}: {err}"
        );
    }
    for file in ["sub/in.glsl", "in.glsl", "./sub/in.glsl"] {
        std::fs::write(
            &scene,
            format!("Scene(root: Glsl(file: {file:?}, lipschitz: 1))"),
        )
        .unwrap();
        let (code, err, made) = render_cli(&dir, &scene);
        assert_eq!(code, Some(0), "{file}: {err}");
        assert!(made, "{file}");
    }
}

/// A name the compiler echoes is cut like every echoed name: an undeclared
/// identifier of 300 characters is shown as its first 48.
#[test]
fn compiler_messages_cut_the_names_they_echo() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.ron");
    std::fs::write(&scene, "Scene(root: Glsl(file: \"f.glsl\", lipschitz: 1))").unwrap();
    let name = "q".repeat(300);
    std::fs::write(
        dir.path().join("f.glsl"),
        format!("float sdf(vec3 p) {{\n    return {name};\n}}\n"),
    )
    .unwrap();
    let (code, err, _) = render_cli(dir.path(), &scene);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("f.glsl:2:12:"), "{err}");
    assert!(err.contains("(300 characters)"), "{err}");
    assert!(!err.contains(&"q".repeat(49)), "{err}");
    assert!(err.len() < 300, "{err}");
}

/// What the shader compiler cannot be trusted with is refused at its place,
/// exit 2, one line: a sum of 3000 terms overflowed glslang's stack and
/// ended the process (exit 134); brackets nested too deep, too many
/// functions, an array too large (hexadecimal too) likewise. Just under
/// each limit renders.
#[test]
fn glsl_files_past_the_compilers_limits_are_refused_where_they_are() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.ron");
    std::fs::write(&scene, "Scene(root: Glsl(file: \"f.glsl\", lipschitz: 1))").unwrap();
    let sum = |terms: usize| {
        format!(
            "float sdf(vec3 p) {{\n    return length(p) - 1.0{};\n}}\n",
            " + 0.0".repeat(terms)
        )
    };
    let nested = |depth: usize| {
        format!(
            "float sdf(vec3 p) {{\n    return {}length(p) - 1.0{};\n}}\n",
            "(".repeat(depth),
            ")".repeat(depth)
        )
    };
    let functions = |n: usize| {
        let mut f: String = (0..n)
            .map(|i| format!("float f{i}(float x) {{ return x; }}\n"))
            .collect();
        f.push_str("float sdf(vec3 p) { return f0(length(p)) - 1.0; }\n");
        f
    };
    let array = |n: usize| {
        format!(
            "const float a[{n}] = float[{n}]({});\nfloat sdf(vec3 p) {{ return length(p) - a[0]; }}\n",
            vec!["1.0"; n.min(2000)].join(",")
        )
    };
    let recursive = "float f(float x) { return x < 1.0 ? x : f(x - 1.0); }\nfloat sdf(vec3 p) { return f(length(p)) - 1.0; }\n".to_string();
    let index = |i: &str| {
        format!(
            "float sdf(vec3 p) {{\n    vec4 v = vec4(1.0);\n    return length(p) - v[{i}];\n}}\n"
        )
    };
    for (body, want) in [
        (sum(3000), "f.glsl:2:"),
        (sum(100_000), "a statement of more than 4096 tokens"),
        (nested(70), "brackets nested more than 64 deep"),
        (functions(300), "more than 256 functions"),
        (array(5000), "an array size or index of 5000"),
        (index("2000"), "f.glsl:3:"),
        (recursive, "a function calls itself"),
        (
            "const float a[0x1000] = float[0x1000](1.0);\nfloat sdf(vec3 p) { return 0.0; }\n"
                .into(),
            "an array size or index of 0x1000",
        ),
        // A parameter list never closed, many times over: refused in one
        // pass, not one scan of the file for each `(`.
        (
            format!(
                "float sdf(vec3 p) {{ return 0.0; }}\n{}",
                "a(];\n".repeat(50_000)
            ),
            "f.glsl:2:",
        ),
    ] {
        std::fs::write(dir.path().join("f.glsl"), &body).unwrap();
        let (code, err, made) = render_cli(dir.path(), &scene);
        let err = err.trim();
        assert_eq!(code, Some(2), "{want}: {err}");
        assert!(!made);
        assert_eq!(err.lines().count(), 1, "{want}: {err}");
        assert!(err.contains(want), "expected `{want}` in {err}");
        assert!(err.len() < 400, "{err}");
    }
    for body in [
        sum(2000),
        nested(60),
        functions(250),
        array(1024),
        index("0x2"),
    ] {
        std::fs::write(dir.path().join("f.glsl"), &body).unwrap();
        let (code, err, made) = render_cli(dir.path(), &scene);
        assert_eq!(code, Some(0), "{err}");
        assert!(made);
    }
}

/// Every way a `Glsl` file can try to reach outside its node is refused at
/// its own file, line and column, exit 2, one line, nothing written, and
/// never with an error in marcher's files.
#[test]
fn glsl_files_stay_inside_their_node() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.ron");
    std::fs::write(&scene, "Scene(root: Glsl(file: \"f.glsl\", lipschitz: 1))").unwrap();
    let sphere = "float sdf(vec3 p) { return length(p) - 1.0; }\n";
    let cases: Vec<(String, &str)> = vec![
        (
            format!("{sphere}#define min max\n"),
            "2:1: a Glsl file may not use the preprocessor",
        ),
        (
            format!("#define mapD(p) 0.0\n{sphere}"),
            "1:1: a Glsl file may not use the preprocessor",
        ),
        (format!("{sphere}#define LIGHT_COUNT 9\n"), "2:1:"),
        (format!("{sphere}#undef SDF_GLSL\n"), "2:1:"),
        (format!("#line 1 \"primary.comp\"\n{sphere}"), "1:1:"),
        (
            format!("#extension GL_EXT_debug_printf : enable\n{sphere}"),
            "1:1:",
        ),
        (format!("#version 450\n{sphere}"), "1:1:"),
        (format!("#if 0\n{sphere}#endif\n"), "1:1:"),
        (format!("{sphere}  #endif\n"), "2:3:"),
        (format!("#include \"inc/march.glsl\"\n{sphere}"), "1:1:"),
        (format!("#include \"f.glsl\"\n{sphere}"), "1:1:"),
        (
            format!("layout(set = 0, binding = 0) buffer B {{ float x[]; }};\n{sphere}"),
            "1:1: a Glsl file may not hold a layout qualifier",
        ),
        (
            format!("{sphere}uniform float u;\n"),
            "2:1: a Glsl file may not hold a uniform",
        ),
        (
            format!("{sphere}shared float s[4];\n"),
            "2:1: a Glsl file may not hold a shared",
        ),
        (
            format!("{sphere}void main() {{}}\n"),
            "2:6: a Glsl file may not define `main`",
        ),
        (
            format!("{sphere}float k = 2.0;\n"),
            "2:1: a Glsl file holds functions and `const` values only",
        ),
        (
            "float sdf(vec3 p) {\n    return P.march.x;\n}\n".into(),
            "2:12: 'P' : undeclared identifier",
        ),
        (
            "float sdf(vec3 p) {\n    return mapD(p);\n}\n".into(),
            "2:12: 'mapD'",
        ),
        (
            "float sdf(vec3 p) {\n    return marcher_u0_helper(p);\n}\n".into(),
            "2:12: `marcher_u0_helper` is a reserved name",
        ),
        (
            "float sdf(vec3 p) {\n  return float(gl_GlobalInvocationID.x);\n}\n".into(),
            "2:16: `gl_GlobalInvocationID` is a reserved name",
        ),
        (
            "float sdf(vec3 p) { return length(p); }\nfloat sdf(vec3 p) { return 0.0; }\n".into(),
            "2:7: 'sdf' : function already has a body",
        ),
        (
            "float sdf(vec3 p) {\n  return length(p)\n}\n".into(),
            "3:1: syntax error, unexpected RIGHT_BRACE",
        ),
        (
            "float other(vec3 p) { return 0.0; }\n".into(),
            "does not define `float sdf(vec3 p)`",
        ),
    ];
    for (body, want) in &cases {
        std::fs::write(dir.path().join("f.glsl"), body).unwrap();
        let (code, err, made) = render_cli(dir.path(), &scene);
        let err = err.trim();
        assert_eq!(code, Some(2), "{body:?}: {err}");
        assert!(!made, "{body:?}");
        assert_eq!(err.lines().count(), 1, "{body:?}: {err}");
        let located = if want.chars().next().unwrap().is_ascii_digit() {
            format!("f.glsl:{want}")
        } else {
            want.to_string()
        };
        assert!(
            err.contains(&located),
            "{body:?}: expected `{located}` in {err}"
        );
        for theirs in ["primary.comp", "scene.glsl", "inc/", "marcher_u"] {
            if !body.contains(theirs) {
                assert!(!err.contains(theirs), "{body:?}: {err}");
            }
        }
    }
    // A byte-order mark is accepted.
    std::fs::write(dir.path().join("f.glsl"), format!("\u{feff}{sphere}")).unwrap();
    let (code, err, made) = render_cli(dir.path(), &scene);
    assert!(code == Some(0) && made, "{err}");
}

/// Two files with a helper of the same name, one of them used by two
/// nodes (under two spellings of its path), and names that are marcher's
/// own macros and functions used as the user's locals: each file keeps its
/// own meaning, and the distances are the user's.
#[test]
fn glsl_names_are_private_to_their_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("a.glsl"),
        "const float R = 1.0;\nfloat helper(float x) { return x - R; }\n\
         float mapD(vec3 p) { return helper(length(p)); }\n\
         float sdf(vec3 p) {\n  float LIGHT_COUNT = 1.0; float MAX_LIGHTS = 0.0; float EVAL_COUNT = 1.0;\n  \
         return mapD(p) * LIGHT_COUNT * EVAL_COUNT + MAX_LIGHTS;\n}\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("b.glsl"),
        "const float R = 0.5;\nfloat helper(vec3 p) { return sdBox(p, vec3(R)); }\n\
         float sdf(vec3 p) { return helper(p); }\n",
    )
    .unwrap();
    let path = dir.path().join("s.ron");
    let text = "Scene(root: Union([\n  Glsl(file: \"a.glsl\", lipschitz: 1),\n  \
                Translate(by: (3, 0, 0), of: Glsl(file: \"./a.glsl\", lipschitz: 1)),\n  \
                Translate(by: (0, 3, 0), of: Glsl(file: \"b.glsl\", lipschitz: 1)),\n]))";
    let scene = Scene::from_source(text, &path).unwrap();
    assert_eq!(scene.user_files.len(), 2, "a.glsl is compiled once");
    let device = common::device();
    let pts = common::points(300, [1.5, 1.5, 0.0], 3.0, 7);
    let length = |q: [f32; 3]| (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
    let cube = |q: [f32; 3]| {
        let d = q.map(|x| x.abs() - 0.5);
        length(d.map(|x| x.max(0.0))) + d[0].max(d[1]).max(d[2]).min(0.0)
    };
    for (p, s) in pts.iter().zip(common::probe(&device, &scene, &pts)) {
        let a = length(*p) - 1.0;
        let a2 = length([p[0] - 3.0, p[1], p[2]]) - 1.0;
        let b = cube([p[0], p[1] - 3.0, p[2]]);
        let want = a.min(a2).min(b);
        assert!(
            (s.distance - want).abs() < 1e-4,
            "at {p:?}: {} vs {want}",
            s.distance
        );
    }
}

/// A definition used three times is the same scene as the three copies
/// written out (the same generated code), definitions may use others, and
/// the mistakes are located: an unknown name at its `Ref`, a definition
/// that refers to itself at the reference that closes the loop, a name
/// defined twice.
#[test]
fn definitions_are_named_subtrees_used_by_reference() {
    let path = std::path::Path::new("scene.ron");
    let with_defs = marcher::scene::Scene::from_source(
        r#"Scene(
    defs: {
        "block": Union([Ref("tower"), Translate(by: (1, 0, 0), of: Box(size: (0.4, 0.2, 0.4)))]),
        "tower": Box(size: (0.3, 1, 0.3)),
    },
    root: Union([
        Ref("block"),
        Translate(by: (3, 0, 0), of: Ref("block")),
        Translate(by: (6, 0, 0), of: Rotate(axis: (0, 1, 0), degrees: 30, of: Ref("block"))),
    ]),
)"#,
        path,
    )
    .unwrap();
    let written = marcher::scene::Scene::from_source(
        r#"Scene(
    root: Union([
        Union([Box(size: (0.3, 1, 0.3)), Translate(by: (1, 0, 0), of: Box(size: (0.4, 0.2, 0.4)))]),
        Translate(by: (3, 0, 0), of: Union([Box(size: (0.3, 1, 0.3)), Translate(by: (1, 0, 0), of: Box(size: (0.4, 0.2, 0.4)))])),
        Translate(by: (6, 0, 0), of: Rotate(axis: (0, 1, 0), degrees: 30, of: Union([Box(size: (0.3, 1, 0.3)), Translate(by: (1, 0, 0), of: Box(size: (0.4, 0.2, 0.4)))]))),
    ]),
)"#,
        path,
    )
    .unwrap();
    assert_eq!(with_defs.file.root, written.file.root);
    assert_eq!(with_defs.generate().source, written.generate().source);

    assert_error(
        "Scene(\n  defs: { \"a\": Sphere(radius: 1) },\n  root: Union([Ref(\"a\"), Ref(\"b\")]),\n)",
        "3:26",
        &["Ref: there is no definition `b`", "`defs` has `a`"],
    );
    assert_error(
        "Scene(root: Ref(\"a\"))",
        "1:13",
        &["no definition `a`", "the scene has no `defs`"],
    );
    assert_error(
        "Scene(\n  defs: {\n    \"a\": Union([Ref(\"b\")]),\n    \"b\": Translate(by: (1, 0, 0), of: Ref(\"a\")),\n  },\n  root: Ref(\"a\"),\n)",
        "4:39",
        &["refers to itself", "`a` -> `b` -> `a`"],
    );
    assert_error(
        "Scene(defs: { \"a\": Sphere(radius: 1), \"a\": Sphere(radius: 2) }, root: Ref(\"a\"))",
        "1",
        &["the definition `a` is defined twice"],
    );
    // A definition's own mistakes are found at their place in it.
    assert_error(
        "Scene(\n  defs: { \"a\": Sphere(radius: -1) },\n  root: Ref(\"a\"),\n)",
        "2:16",
        &["Sphere", "radius"],
    );
    // Doubling at each level grows past the node limit: refused, not expanded
    // without end.
    let mut defs = String::from("\"d0\": Sphere(radius: 1),");
    for i in 1..20 {
        defs.push_str(&format!(
            "\"d{i}\": Union([Ref(\"d{}\"), Ref(\"d{}\")]),",
            i - 1,
            i - 1
        ));
    }
    let e = error_of(&format!("Scene(defs: {{ {defs} }}, root: Ref(\"d19\"))"));
    assert!(e.contains("more than") && e.contains("nodes"), "{e}");
}

/// A colour on a shape is a material of that colour and the file's
/// defaults otherwise (one per colour, however often it is written);
/// they count among the 16 materials.
#[test]
fn colours_on_shapes_are_materials() {
    let path = std::path::Path::new("scene.ron");
    let s = marcher::scene::Scene::from_source(
        r#"Scene(
    materials: { "same": (color: (1, 0.5, 0)) },
    root: Union([
        Color(color: (1, 0.5, 0), of: Sphere(radius: 1)),
        Translate(by: (3, 0, 0), of: Color(color: (1, 0.5, 0), of: Box(size: (1, 1, 1)))),
        Color(color: (0.2, 0.3, 0.9), of: Plane(normal: (0, 1, 0), offset: -1)),
    ]),
)"#,
        path,
    )
    .unwrap();
    let m = &s.file.materials;
    assert_eq!(m.len(), 3, "{:?}", m.keys().collect::<Vec<_>>());
    // The file's own material of that colour, with every default, is the
    // same material.
    assert_eq!(m["(1, 0.5, 0)"], m["same"]);
    let mut named = Vec::new();
    s.file.root.walk(&mut |n| {
        if let marcher::scene::types::Node::Material { name, .. } = n {
            named.push(name.clone());
        }
    });
    assert_eq!(named, ["(1, 0.5, 0)", "(1, 0.5, 0)", "(0.2, 0.3, 0.9)"]);
    assert!(s.generate().source.contains("sdPlane"));
    // Seventeen colours are seventeen materials: too many.
    let shapes: Vec<String> = (0..17)
        .map(|i| {
            format!(
                "Color(color: ({}, 0, 0), of: Sphere(radius: 1))",
                i as f32 / 20.0
            )
        })
        .collect();
    let e = error_of(&format!("Scene(root: Union([{}]))", shapes.join(", ")));
    assert!(
        e.contains("17 materials") && e.contains("at most 16"),
        "{e}"
    );
    assert_error(
        "Scene(root: Color(color: (1, -1, 0), of: Sphere(radius: 1)))",
        "1",
        &["Color", "negative"],
    );
}

/// A twist's or bend's bound comes from its shape's reach from the axis: a
/// shape without bounds is refused at the node, or, through a definition, once
/// the definitions are in place (at `root`). Displace's numbers are
/// checked where they are written.
#[test]
fn deformations_need_what_their_bounds_come_from() {
    assert_error(
        "Scene(\n    root: Union([\n        Twist(rate: 30, of: Plane(normal: (0, 1, 0), offset: 0)),\n    ]),\n)",
        "3:9",
        &["Twist", "needs bounds", "plane"],
    );
    assert_error(
        "Scene(\n    defs: {\"floor\": Plane(normal: (0, 1, 0), offset: 0)},\n    root: Twist(rate: 30, of: Ref(\"floor\")),\n)",
        "3",
        &["Twist", "definitions in place", "needs bounds"],
    );
    assert_error(
        "Scene(root: Bend(rate: 10, of: Repeat(period: (1, 0, 0), of: Sphere(radius: 0.2))))",
        "1:13",
        &["Bend", "needs bounds"],
    );
    assert_error(
        "Scene(root: Displace(amount: 0.1, scale: 0, of: Sphere(radius: 1)))",
        "1:13",
        &["Displace", "scale"],
    );
    assert_error(
        "Scene(root: Displace(amount: -0.1, scale: 1, of: Sphere(radius: 1)))",
        "1:13",
        &["Displace", "amount"],
    );
    assert_error(
        "Scene(root: Repeat(period: (2, 0, 2), of: CellScale(min: 1.5, max: 0.5, of: Sphere(radius: 1))))",
        "1:43",
        &["CellScale", "min (1.5) is more than max (0.5)"],
    );
    assert_error(
        "Scene(\n    materials: {\"paint\": (color: (1, 1, 1), texture: PerCell(colors: []))},\n    root: Sphere(radius: 1),\n)",
        "2",
        &["PerCell needs 1 to 6 colours, not 0"],
    );
    // A stretch past what a march can use (or past float32) is refused at
    // the node: a twist's from its rate and its shape's reach, a bend's, a
    // displacement's from amount over scale; through a definition at the
    // root.
    assert_error(
        "Scene(root: Union([Sphere(radius: 1), Twist(rate: 1e30, of: Box(size: (0.4, 1, 0.4)))]))",
        "1:39",
        &[
            "Twist",
            "rate of 1e30 degrees",
            "divides the distance by inf",
            "a lower rate",
        ],
    );
    assert_error(
        "Scene(root: Twist(rate: 10, of: Translate(by: (1e30, 0, 0), of: Sphere(radius: 1))))",
        "1:13",
        &["Twist", "reaching 1e30 from the axis", "a smaller shape"],
    );
    assert_error(
        "Scene(root: Bend(rate: 100000, of: Box(size: (1, 0.2, 0.2))))",
        "1:13",
        &["Bend", "divides the distance by 17", "at most 1000"],
    );
    assert_error(
        "Scene(root: Displace(amount: 1e30, scale: 1e-30, of: Sphere(radius: 1)))",
        "1:13",
        &[
            "Displace",
            "amount of 1e30 over a scale of 1e-30",
            "divides the distance by inf",
            "a larger scale",
        ],
    );
    assert_error(
        "Scene(\n    defs: {\"far\": Translate(by: (1e30, 0, 0), of: Sphere(radius: 1))},\n    root: Twist(rate: 10, of: Ref(\"far\")),\n)",
        "3",
        &["Twist", "definitions in place", "divides the distance by"],
    );
    // Bounded, through a definition: accepted.
    Scene::from_source(
        "Scene(defs: {\"b\": Box(size: (1, 1, 1))}, root: Twist(rate: 30, of: Ref(\"b\")))",
        Path::new("scene.ron"),
    )
    .unwrap();
}

/// Colours are zero or more and at most `MAX_COLOR` wherever they are
/// written (a negative material colour or background was taken while
/// `Color` refused one), a light's colour times its intensity stays where
/// lighting cannot overflow (1e30 by 1e30 rendered NaN pixels with a
/// warning), and a box frame's bars fit in its box.
#[test]
fn colours_lights_and_frames_out_of_range_are_refused() {
    let ball = "root: Material(name: \"m\", of: Sphere(radius: 1))";
    let cases = [
        (
            format!("Scene(materials: {{ \"m\": (color: (-0.9, 0.2, 0.1)) }}, {ball})"),
            "has a negative component",
        ),
        (
            format!("Scene(background: (-1, 0.3, 0.4), {ball}, materials: {{ \"m\": () }})"),
            "background",
        ),
        (
            format!(
                "Scene(materials: {{ \"m\": (texture: Checker(other: (0, -1, 0), scale: 1)) }}, {ball})"
            ),
            "texture colour",
        ),
        (
            format!(
                "Scene(materials: {{ \"m\": (texture: FractalLevel(colors: [(1, 1, 1), (0, 0, -2)])) }}, {ball})"
            ),
            "FractalLevel colour",
        ),
        (
            format!("Scene(materials: {{ \"m\": (color: (1, 2e4, 1)) }}, {ball})"),
            "the largest a colour may have",
        ),
        (
            "Scene(effects: [Fog(color: (0, -0.5, 0), density: 0.1)], root: Sphere(radius: 1))"
                .to_string(),
            "has a negative component",
        ),
        (
            "Scene(effects: [Glow(color: (1, 0, 1), intensity: 1e30, radius: 1)], root: Sphere(radius: 1))"
                .to_string(),
            "the brightest the glow may be",
        ),
        (
            "Scene(lights: [Point(position: Static((3, 6, 5)), color: (1e3, 1, 1), intensity: 1e30)], root: Sphere(radius: 1))"
                .to_string(),
            "the brightest a light may be",
        ),
        (
            "Scene(lights: [Directional(direction: Static((0, -1, 0)), color: (1, -1, 1))], root: Sphere(radius: 1))"
                .to_string(),
            "has a negative component",
        ),
        (
            format!("Scene(materials: {{ \"m\": (color: (2, 2, 2), emission: 3e38) }}, {ball})"),
            "is above 10000, the most it may be",
        ),
        (
            "Scene(lighting: (diffuse: 3e38), root: Sphere(radius: 1))".to_string(),
            "lighting.diffuse",
        ),
        (
            "Scene(root: BoxFrame(size: (1, 1, 1), thickness: 5))".to_string(),
            "thickness 5 is larger than the smallest half size 1",
        ),
    ];
    for (text, needle) in &cases {
        let e = error_of(text);
        assert!(
            e.contains(needle),
            "expected `{needle}` in `{e}` for {text}"
        );
        assert!(e.starts_with("scene.ron:1:"), "{e}");
    }
    // Bright but in range: taken.
    for ok in [
        "Scene(lights: [Point(position: Static((3, 6, 5)), color: (10, 10, 10), intensity: 1e8)], root: Sphere(radius: 1))",
        "Scene(root: BoxFrame(size: (1, 2, 3), thickness: 1))",
        "Scene(background: (0, 0, 0), root: Color(color: (1e4, 0, 0), of: Sphere(radius: 1)))",
    ] {
        Scene::from_source(ok, Path::new("scene.ron")).unwrap_or_else(|e| panic!("{e}: {ok}"));
    }
}

/// A scene's `Glsl` file is found in its own folder first, then in the
/// folders named with `--glsl-path`, in order, under the same rules (no
/// `..`, no absolute name); a folder that is not one is refused.
#[test]
fn glsl_files_are_found_in_the_folders_named_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let (scenes, lib, other) = (
        dir.path().join("scenes"),
        dir.path().join("lib"),
        dir.path().join("other"),
    );
    for d in [&scenes, &lib, &other] {
        std::fs::create_dir(d).unwrap();
    }
    std::fs::write(
        lib.join("ball.glsl"),
        "float sdf(vec3 p) { return length(p) - 1.0; }\n",
    )
    .unwrap();
    let scene = scenes.join("s.ron");
    std::fs::write(
        &scene,
        "Scene(root: Glsl(file: \"ball.glsl\", lipschitz: 1))",
    )
    .unwrap();
    let check = |extra: &[&str]| {
        let mut args = vec![
            "check",
            scene.to_str().unwrap(),
            "--width",
            "16",
            "--height",
            "9",
        ];
        args.extend_from_slice(extra);
        common::marcher(&args)
    };
    // Not in the scene's folder, and no folder named: not found.
    let o = check(&[]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("ball.glsl"),
        "{o:?}"
    );
    // Named: found, in the second folder as well as the first.
    for extra in [
        vec!["--glsl-path", lib.to_str().unwrap()],
        vec![
            "--glsl-path",
            other.to_str().unwrap(),
            "--glsl-path",
            lib.to_str().unwrap(),
        ],
    ] {
        let o = check(&extra);
        assert!(
            o.status.success(),
            "{extra:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // The rules hold in a named folder too: `..` is refused, not looked up.
    std::fs::write(
        &scene,
        "Scene(root: Glsl(file: \"../lib/ball.glsl\", lipschitz: 1))",
    )
    .unwrap();
    let o = check(&["--glsl-path", other.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("without `..`"),
        "{o:?}"
    );
    // A symbolic link in a named folder leading out of it is not read.
    let secret = dir.path().join("secret.glsl");
    std::fs::write(&secret, "float sdf(vec3 p) { return length(p) - 2.0; }\n").unwrap();
    std::os::unix::fs::symlink(&secret, other.join("leak.glsl")).unwrap();
    std::fs::write(
        &scene,
        "Scene(root: Glsl(file: \"leak.glsl\", lipschitz: 1))",
    )
    .unwrap();
    let o = check(&["--glsl-path", other.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "the link out was followed: {o:?}");
    // Nor one beside a scene named without a folder (run from its folder,
    // where the scene's folder was once "" and the link check skipped).
    std::os::unix::fs::symlink(&secret, scenes.join("leak.glsl")).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_marcher"))
        .current_dir(&scenes)
        .args(["check", "s.ron", "--width", "16", "--height", "9"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("symbolic link leads out"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // A folder that does not exist is one line, exit 2.
    let o = check(&["--glsl-path", dir.path().join("nope").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--glsl-path"),
        "{o:?}"
    );
}
