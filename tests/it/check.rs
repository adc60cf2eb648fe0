//! `marcher check`: passes on every gallery scene, and fails, with the
//! number to fix, where an invariant is broken.

use crate::common;

use std::process::Command;

fn check(args: &[&str], dir: &std::path::Path) -> (Option<i32>, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .arg("check")
        .args(args)
        .args(["--width", "96", "--height", "54"])
        .current_dir(dir)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr),
    )
}

/// Scenes that exist to show a warning (`scenes/hard/warn/`).
fn is_warn_case(path: &std::path::Path) -> bool {
    path.components().any(|c| c.as_os_str() == "warn")
}

/// Every scene, the hard cases included, passes, except those kept to
/// show a warning, which are told apart below.
#[test]
fn every_gallery_and_hard_scene_passes() {
    let dir = tempfile::tempdir().unwrap();
    for path in common::scene_files()
        .into_iter()
        .filter(|p| !is_warn_case(p))
    {
        let (code, out) = check(&[path.to_str().unwrap()], dir.path());
        assert_eq!(code, Some(0), "{}: {out}", path.display());
        assert!(!out.contains("FAIL"), "{out}");
        for name in [
            "lipschitz",
            "finite",
            "exhausted",
            "normals",
            "repetition",
            "precision",
            "stability",
        ] {
            assert!(out.contains(name), "{name} missing: {out}");
        }
    }
}

/// Each `scenes/hard/warn/` case fails its check, on the invariant it
/// names in its first line (`// Warns: exhausted`).
#[test]
fn every_warn_case_fails_on_what_it_shows() {
    let dir = tempfile::tempdir().unwrap();
    let warn: Vec<_> = common::scene_files()
        .into_iter()
        .filter(|p| is_warn_case(p))
        .collect();
    assert!(!warn.is_empty());
    for path in warn {
        let text = std::fs::read_to_string(&path).unwrap();
        let shows = text
            .lines()
            .find_map(|l| l.strip_prefix("// Warns: "))
            .unwrap_or_else(|| panic!("{}: no `// Warns: CHECK` line", path.display()))
            .trim()
            .to_string();
        let (code, out) = check(&[path.to_str().unwrap()], dir.path());
        assert_eq!(code, Some(1), "{}: {out}", path.display());
        assert!(
            out.lines()
                .any(|l| l.starts_with("FAIL") && l.contains(&format!(" {shows} "))),
            "{}: no FAIL of {shows}: {out}",
            path.display()
        );
    }
}

#[test]
fn a_glsl_node_that_overestimates_is_named_with_its_constant() {
    let dir = tempfile::tempdir().unwrap();
    // |grad| up to 1 + 0.3 * 10 = 4, declared 1.
    std::fs::write(
        dir.path().join("ripple.glsl"),
        "float sdf(vec3 p) { return length(p) - 1.0 + 0.3 * sin(10.0 * p.x); }\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("s.ron"),
        "Scene(root: Glsl(file: \"ripple.glsl\", lipschitz: 1))",
    )
    .unwrap();
    let (code, out) = check(&["s.ron"], dir.path());
    assert_eq!(code, Some(1), "{out}");
    let line = out
        .lines()
        .find(|l| l.starts_with("FAIL") && l.contains("`ripple.glsl`"))
        .unwrap_or_else(|| panic!("{out}"));
    let declared: f32 = line
        .rsplit("declare lipschitz: ")
        .next()
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    assert!((3.5..=5.0).contains(&declared), "{line}");
    // And the scene it makes, whose distance is the node's over 1.
    assert!(out.contains("2 invariants failed"), "{out}");
    // Declared as it is, it passes.
    std::fs::write(
        dir.path().join("s.ron"),
        "Scene(root: Glsl(file: \"ripple.glsl\", lipschitz: 4.5))",
    )
    .unwrap();
    let (code, out) = check(&["s.ron"], dir.path());
    assert_eq!(code, Some(0), "{out}");
}

#[test]
fn nan_and_exhausted_rays_fail_and_json_says_so() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("slab.glsl"),
        "float sdf(vec3 p) {\n    if (abs(p.y) < 0.3) {\n        return log(-1.0 - abs(p.x));\n    }\n    \
         return length(p) - 1.0;\n}\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("s.ron"),
        "Scene(march: (max_steps: 3), root: Glsl(file: \"slab.glsl\", lipschitz: 1))",
    )
    .unwrap();
    let (code, out) = check(&["s.ron", "--json"], dir.path());
    assert_eq!(code, Some(1), "{out}");
    let json = &out[..out.rfind(']').unwrap() + 1];
    let v: serde_json::Value = serde_json::from_str(json).unwrap_or_else(|e| panic!("{e}: {out}"));
    let verdict = |name: &str| {
        v.as_array()
            .unwrap()
            .iter()
            .filter(|f| f["check"] == name)
            .map(|f| f["verdict"].as_str().unwrap().to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(verdict("finite"), ["fail"], "{out}");
    assert_eq!(verdict("exhausted"), ["fail"], "{out}");
}

/// Repetition: the hard case's children cross their cells, which the
/// robust march evaluates (a pass that says so) and the naive one cuts (a
/// failure).
#[test]
fn repeated_children_past_their_cells_are_said_and_fail_the_naive_march() {
    let dir = tempfile::tempdir().unwrap();
    let case =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/hard/repeat_across.ron");
    let (code, out) = check(&[case.to_str().unwrap()], dir.path());
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.lines().any(|l| l.starts_with("pass  repetition")
            && l.contains("2 of 2 repeated children reach past their cells")),
        "{out}"
    );
    let text = std::fs::read_to_string(&case)
        .unwrap()
        .replace("march: (", "march: (robust: false, ");
    assert!(
        text.contains("robust: false"),
        "the case has no march settings"
    );
    std::fs::write(dir.path().join("naive.ron"), text).unwrap();
    let (code, out) = check(&["naive.ron"], dir.path());
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.lines()
            .any(|l| l.starts_with("FAIL  repetition") && l.contains("cuts them")),
        "{out}"
    );
}
