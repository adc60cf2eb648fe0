//! The tuner: its choice meets the target when this test renders it
//! itself, it is cheaper than every knob at its most accurate, the copy it
//! writes loads with the printed settings, and a target nothing meets is
//! one line and exit 2.

use crate::common;
use common::marcher;
use marcher::render::Frame;
use marcher::scene::Scene;

#[test]
fn the_tuned_settings_meet_the_target_when_rendered_here() {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("tuned.ron");
    let (w, h) = (64u32, 36u32);
    let target = 0.06;
    let o = marcher(&[
        "tune",
        "--target",
        &format!("flip={target}"),
        "--by",
        "evals",
        "--width",
        &w.to_string(),
        "--height",
        &h.to_string(),
        "--frames",
        "1",
        "--rounds",
        "1",
        "--write",
        copy.to_str().unwrap(),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let printed: f64 = out
        .lines()
        .find(|l| l.starts_with("tuned "))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no tuned line in {out}"));

    // The copy holds the settings; render it and the reference here.
    let tuned = Scene::load(&copy).unwrap_or_else(|e| panic!("{e}"));
    let seed = Scene::seed();
    // Everything but the accuracy settings is the seed's as written.
    let mut same = tuned.file.clone();
    same.march = seed.file.march.clone();
    same.effects = seed.file.effects.clone();
    assert_eq!(
        same, seed.file,
        "the copy changed more than march and effects"
    );
    let kinds = |f: &marcher::scene::types::SceneFile| -> Vec<_> {
        f.effects.iter().map(|e| e.kind()).collect()
    };
    assert_eq!(kinds(&tuned.file), kinds(&seed.file), "the same effects");
    assert!(
        out.contains(&marcher::profile::tune::march_text(&tuned.file.march)),
        "the printed block is the copy's: {out}"
    );
    let device = common::device();
    let reference_scene = marcher::profile::sweep::reference(&seed);
    let reference = common::instrumented(&device, &reference_scene, w, h);
    let frame = common::instrumented(&device, &tuned, w, h);
    let here = common::flip(&frame, &reference);
    assert!(here <= target, "FLIP {here} above the target {target}");
    assert!(
        (here - printed).abs() < 1e-3,
        "printed {printed}, here {here}"
    );
    // Cheaper than every knob at its most accurate, in work, and coarser
    // than it in what the search could loosen.
    let evals = |f: &Frame| {
        let e = f.evals.as_ref().unwrap();
        e.iter().map(|&v| f64::from(v)).sum::<f64>() / e.len() as f64
    };
    assert!(
        evals(&frame) < 0.5 * evals(&reference),
        "{} {}",
        evals(&frame),
        evals(&reference)
    );
    assert!(tuned.file.march.hit_epsilon > 1e-5 && tuned.file.march.max_steps < 4000);
    // No more rays or shadow rays out of steps than the scene's own: a
    // frame marcher would warn about is not a tuned one, whatever its FLIP.
    let own = common::instrumented(&device, &seed, w, h);
    let pixels = f64::from(w * h);
    let out = |f: &Frame| f64::from(f.tally.exhausted_misses + f.tally.exhausted_hits) / pixels;
    let shadows = |f: &Frame| f64::from(f.tally.exhausted_shadows) / pixels;
    let more = marcher::profile::tune::MORE_OUT_OF_STEPS;
    assert!(out(&frame) <= out(&own) + more, "{:?}", frame.tally);
    assert!(shadows(&frame) <= shadows(&own) + more, "{:?}", frame.tally);

    // A second run does not write over the copy without --force.
    let o = marcher(&[
        "tune",
        "--target",
        "flip=0.06",
        "--width",
        "8",
        "--height",
        "8",
        "--write",
        copy.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
}

#[test]
fn a_target_nothing_meets_is_one_line() {
    let cases: [(&[&str], &str); 4] = [
        (
            &["--target", "psnr=150"],
            "no setting meets PSNR at least 150 dB",
        ),
        (&["--target", "flip=2"], "above 0 and below 1"),
        (&["--budget-ms", "-1"], "positive number of milliseconds"),
        (
            &["--budget-ms", "5", "--by", "evals"],
            "--by evals goes with --target",
        ),
    ];
    for (args, needle) in cases {
        let mut all = vec![
            "tune", "--width", "32", "--height", "18", "--frames", "1", "--rounds", "1",
        ];
        all.extend_from_slice(args);
        let o = marcher(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}
