//! Any bytes as a scene file: parsed, checked and, when valid, turned into
//! GLSL, without a panic (the CPU half of what `tests/it/fuzz.rs` does with
//! mutants of the gallery's scenes). Run from the repository root:
//! `cargo +nightly fuzz run scene -s none /tmp/corpus scenes scenes/hard --
//! -max_total_time=60` (new inputs go to the first folder; the others,
//! the shipped scenes, seed it).
#![no_main]

use libfuzzer_sys::fuzz_target;
use marcher_scene::Scene;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // A path with no Glsl files next to it: a Glsl node is an error there.
    if let Ok(scene) = Scene::from_source(text, std::path::Path::new("/nonexistent/fuzz.ron")) {
        let _ = scene.generate();
    }
});
