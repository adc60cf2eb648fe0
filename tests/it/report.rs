//! The sweep's answer: each knob's curve against its own reference, which
//! reaches 0 at the knob's most accurate value; `report.html` loaded in a
//! real browser (headless Chromium), every image decoding, a row per
//! setting, no console message.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::marcher;

/// A small sweep of the seed with the knobs' default values.
fn sweep(out: &Path, knobs: &str) {
    let o = marcher(&[
        "sweep",
        "--out",
        out.to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "36",
        "--frames",
        "1",
        "--rounds",
        "2",
        "--max-rounds",
        "2",
        "--knobs",
        knobs,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The CSV as (header, rows of cells).
fn csv(out: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut lines = text
        .lines()
        .map(|l| l.split(',').map(String::from).collect::<Vec<_>>());
    (lines.next().unwrap(), lines.collect())
}

/// Each knob's default values end at its most accurate, so its curve
/// against its own reference ends at exactly 0 while its coarsest setting
/// is visibly off; against the all-knobs reference the same last setting
/// still has the other knobs' error (the old single reference's floor).
#[test]
fn each_knobs_curve_reaches_zero_at_its_own_reference() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sw");
    sweep(&out, "epsilon,shadow-steps,normal-epsilon");
    let (header, rows) = csv(&out);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (knob, value, reference) = (col("knob"), col("value"), col("knob_reference"));
    let (own, all) = (col("knob_ref_flip"), col("all_ref_flip"));
    for (name, accurate, coarse) in [
        ("epsilon", "0.00001", "0.1"),
        ("shadow-steps", "1024", "8"),
        ("normal-epsilon", "0.0001", "0.03"),
    ] {
        let mine: Vec<&Vec<String>> = rows.iter().filter(|r| r[knob] == name).collect();
        assert!(mine.len() >= 3, "{name}: {mine:?}");
        for r in &mine {
            assert_eq!(r[reference], format!("{name}={accurate}"));
        }
        let at = |v: &str| -> &Vec<String> {
            mine.iter()
                .find(|r| r[value] == v)
                .unwrap_or_else(|| panic!("no {name}={v} in {mine:?}"))
        };
        let f = |r: &Vec<String>, c: usize| -> f64 { r[c].parse().unwrap() };
        assert_eq!(f(at(accurate), own), 0.0, "{name}={accurate}");
        assert!(
            f(at(coarse), own) > 0.0,
            "{name}={coarse}: {:?}",
            at(coarse)
        );
        // The all-knobs reference differs in the other knobs too.
        assert!(
            f(at(accurate), all) > 0.005,
            "{name}={accurate}: {:?}",
            at(accurate)
        );
    }
}

/// Debian's Chromium, or a failure that says how to get it: a browser
/// test that skipped itself would pass on a machine that cannot run it.
fn chromium() -> PathBuf {
    for name in ["chromium", "chromium-browser"] {
        if let Some(p) = std::env::var_os("PATH").and_then(|paths| {
            std::env::split_paths(&paths)
                .map(|d| d.join(name))
                .find(|p| p.is_file())
        }) {
            return p;
        }
    }
    panic!(
        "Chromium is missing, and the report's browser test needs it: run scripts/setup.sh \
         (it installs Debian's `chromium`), or `apt-get install chromium`"
    );
}

/// Loads `page` in headless Chromium with a probe script added at its end:
/// returns what the probe found (images, those that failed to decode or
/// are shown out of their proportions, table rows) and every console
/// message.
fn load(page: &str, dir: &Path) -> (serde_json::Value, Vec<String>) {
    let probe = r#"<script>
// At the load event every image has loaded or failed (a failed one has no
// natural size), and it is handled before --dump-dom prints the page.
window.addEventListener('load', () => {
  const images = [...document.images];
  const bad = [];
  const squashed = [];
  for (const [i, img] of images.entries()) {
    if (!img.complete || !img.naturalWidth || !img.naturalHeight) { bad.push(i); continue; }
    // Shown in its own shape: a picture squashed by the page's style is
    // no picture of where the error is.
    const shown = img.clientWidth / img.clientHeight;
    const own = img.naturalWidth / img.naturalHeight;
    if (!(Math.abs(shown / own - 1) < 0.02)) squashed.push(i);
  }
  const rows = document.querySelectorAll('table#settings tbody tr').length;
  // Into the page, which --dump-dom prints whole on stdout: Chromium's
  // processes share one stderr, where a busy machine can cut a line.
  const out = document.createElement('pre');
  out.id = 'probe';
  out.textContent = JSON.stringify({images: images.length, bad, squashed, rows});
  document.body.appendChild(out);
});
</script>"#;
    let at = page.rfind("</body>").expect("the page ends its body");
    let probed = format!("{}{probe}{}", &page[..at], &page[at..]);
    let file = dir.join("probed.html");
    std::fs::write(&file, probed).unwrap();
    let o = Command::new(chromium())
        .args([
            "--headless=new",
            "--no-sandbox",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-quic",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=10000",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", dir.join("profile").display()))
        .arg(format!("file://{}", file.display()))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "chromium: {err}");
    let dom = String::from_utf8_lossy(&o.stdout);
    assert!(
        dom.contains("<table id=\"settings\">"),
        "the DOM has no table"
    );
    let probe = dom
        .split_once("<pre id=\"probe\">")
        .and_then(|(_, rest)| rest.split_once("</pre>"))
        .map(|(json, _)| {
            let json = json
                .replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&amp;", "&");
            serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}: {json}"))
        })
        .unwrap_or_else(|| panic!("the probe never reported: {err}"));
    let others = err
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect();
    (probe, others)
}

/// The page loads in a real browser with nothing on its console, every
/// image (the references, the two plots, a heatmap a row) decodes and is
/// shown in its own proportions, and the
/// table has a row per setting of the CSV. The probe does see a broken
/// image and the console check an error: the same page with one heatmap's
/// data cut short and a planted console.error reports both.
#[test]
fn the_report_loads_in_a_browser() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sw");
    sweep(&out, "epsilon,aa-samples");
    let (_, rows) = csv(&out);
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        !page.contains("src=\"http") && !page.contains("src=\"file"),
        "the page is self-contained"
    );
    let (probe, console) = load(&page, dir.path());
    assert!(console.is_empty(), "console: {console:?}");
    assert_eq!(probe["rows"], rows.len(), "{probe}");
    assert_eq!(probe["images"], 3 + 2 + rows.len(), "{probe}");
    assert_eq!(probe["bad"], serde_json::json!([]), "{probe}");
    assert_eq!(probe["squashed"], serde_json::json!([]), "{probe}");

    // The last row's heatmap, its data cut to a few bytes.
    let last = page.rfind("data:image/png;base64,").unwrap() + "data:image/png;base64,".len();
    let end = last + page[last..].find('"').unwrap();
    let broken = format!("{}iVBORw0KGgo{}", &page[..last], &page[end..]);
    // And an error on the console, which the console check must see.
    let at = broken.rfind("</body>").unwrap();
    let broken = format!(
        "{}<script>console.error('planted')</script>{}",
        &broken[..at],
        &broken[at..]
    );
    let (probe, console) = load(&broken, dir.path());
    assert_eq!(probe["bad"], serde_json::json!([4 + rows.len()]), "{probe}");
    assert!(
        console.iter().any(|l| l.contains("planted")),
        "the console check missed a planted error: {console:?}"
    );
}
