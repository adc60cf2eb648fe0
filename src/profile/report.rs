//! The sweep's page: `report.html`, one self-contained file (its images
//! inline) with the references, the plots and the table, each row beside
//! its FLIP heatmap.

use std::fmt::Write as _;

use anyhow::Result;
use base64::Engine as _;

use super::plot::Point;
use super::sweep::{time_cell, Row, Sweep};

/// What a sweep writes into its folder, in order.
pub const FILES: [&str; 5] = [
    "sweep.csv",
    "sweep.md",
    "sweep.png",
    "sweep-evals.png",
    "report.html",
];

/// A row as the plots draw it.
pub fn point(r: &Row) -> Point<'_> {
    Point {
        knob: &r.knob,
        label: r.value.clone(),
        time: r.time.median,
        time_low: r.time.low,
        time_high: r.time.high,
        within_noise: r.time.within_noise(),
        evals: r.evals_per_pixel,
        own_error: r.vs_knob.map_or(f64::NAN, |e| e.flip),
        all_error: r.vs_all.flip,
    }
}

pub struct Report<'a> {
    /// The scene, the size and the device.
    pub title: &'a str,
    pub sweep: &'a Sweep,
    /// The Pareto front against the all-knobs reference, as row indices.
    pub front: &'a [usize],
    /// The plots, as PNG files: over time, over evaluations.
    pub plots: &'a [Vec<u8>],
}

/// Text for HTML (element content and quoted attributes).
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

fn data_uri(png: &[u8]) -> String {
    format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(png)
    )
}

/// An RGBA picture as a PNG file in memory.
fn png(width: u32, height: u32, rgba: &[u8]) -> Result<Vec<u8>> {
    let image = image::RgbaImage::from_raw(width, height, rgba.to_vec())
        .ok_or_else(|| anyhow::anyhow!("the pixel buffer does not match the image size"))?;
    let mut bytes = Vec::new();
    image.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )?;
    Ok(bytes)
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:2em;color:#222;max-width:1700px}\
table{border-collapse:collapse;font-size:14px}th,td{padding:3px 8px;border-bottom:1px solid #ddd;\
text-align:right;vertical-align:middle}th{background:#f3f3f3;position:sticky;top:0}\
td.l,th.l{text-align:left}tr.noise td.t{color:#777;font-style:italic}\
tr.front td.p::after{content:'\\2605'}figure{display:inline-block;margin:0 1em 1em 0}\
figcaption{font-size:14px;color:#555}img.plot{max-width:100%}img.map{width:160px;height:auto;display:block}";

/// The page.
pub fn html(r: &Report<'_>) -> Result<String> {
    let s = r.sweep;
    let (w, h) = (s.width, s.height);
    let mut page = String::new();
    let title = escape(r.title);
    write!(
        page,
        "<!doctype html>\n<html lang=en><head><meta charset=utf-8>\
         <title>marcher sweep: {title}</title><style>{STYLE}</style></head><body>\n\
         <h1>What accuracy costs: {title}</h1>\n\
         <p>Each knob swept with the others at the scene's own values. <b>FLIP</b> is the mean of \
         NVIDIA's perceptual error (0: the same picture; {ppd} pixels per degree). Each knob's \
         error is against its <b>own reference</b> (the scene with only that knob at its most \
         accurate); the Pareto front is against the <b>all-knobs reference</b> (every knob at \
         once). Times are ratios to the baseline timed in the same rounds, with an interval; \
         rows <i>within noise</i> are those whose interval holds 1. {rounds} rounds at most.</p>\n",
        ppd = super::metrics::PIXELS_PER_DEGREE,
        rounds = s.rounds
    )?;
    let baseline_map = s.rows.get(1).map(|b| b.heatmap.as_slice()).unwrap_or(&[]);
    page.push_str("<section id=pictures>\n");
    for (caption, rgba) in [
        ("the all-knobs reference", s.reference.as_slice()),
        (
            "the baseline: the scene's own settings",
            s.baseline.as_slice(),
        ),
        (
            "FLIP of the baseline against the all-knobs reference",
            baseline_map,
        ),
    ] {
        writeln!(
            page,
            "<figure><img src=\"{}\" width={w} height={h} alt=\"{caption}\">\
             <figcaption>{caption}</figcaption></figure>",
            data_uri(&png(w, h, rgba)?)
        )?;
    }
    page.push_str("</section>\n<section id=plots>\n");
    for (plot, caption) in r.plots.iter().zip([
        "FLIP over time relative to the baseline (bars: the interval; hollow: within noise)",
        "FLIP over distance evaluations per pixel (the work, which does not move between runs)",
    ]) {
        writeln!(
            page,
            "<figure><img class=plot src=\"{}\" alt=\"{caption}\"><figcaption>{caption}</figcaption></figure>",
            data_uri(plot)
        )?;
    }
    page.push_str(
        "</section>\n<table id=settings><thead><tr><th class=l>knob</th><th class=l>value</th>\
         <th class=l>time × baseline [interval]</th><th>median ms</th><th>evals/px</th>\
         <th>FLIP vs own reference</th><th class=l>own reference</th>\
         <th>FLIP vs all-knobs reference</th><th>PSNR dB vs all-knobs</th>\
         <th>hit/miss vs all-knobs</th><th>Pareto</th><th class=l>FLIP map</th></tr></thead><tbody>\n",
    );
    for (i, row) in s.rows.iter().enumerate() {
        let mut class = Vec::new();
        if row.time.within_noise() {
            class.push("noise");
        }
        if r.front.contains(&i) {
            class.push("front");
        }
        let psnr = if row.vs_all.psnr_db.is_finite() {
            format!("{:.1}", row.vs_all.psnr_db)
        } else {
            "∞".into()
        };
        let against = if row.vs_knob.is_some() {
            "its own reference"
        } else {
            "the all-knobs reference"
        };
        writeln!(
            page,
            "<tr class=\"{}\"><td class=l>{}</td><td class=l>{}</td><td class=\"l t\">{}</td>\
             <td>{}</td><td>{:.0}</td><td>{}</td><td class=l>{}</td><td>{:.4}</td><td>{psnr}</td>\
             <td>{:.2}%</td><td class=p></td><td class=l><img class=map src=\"{}\" width={w} \
             height={h} alt=\"FLIP of {}={} against {against}\"></td></tr>",
            class.join(" "),
            escape(&row.knob),
            escape(&row.value),
            escape(&time_cell(&row.time)),
            if row.total_ms.max > 0.0 {
                format!("{:.2}", row.total_ms.median)
            } else {
                String::new()
            },
            row.evals_per_pixel,
            row.vs_knob
                .map(|e| format!("{:.4}", e.flip))
                .unwrap_or_default(),
            escape(row.knob_reference.as_deref().unwrap_or("")),
            row.vs_all.flip,
            100.0 * row.vs_all.hit_miss,
            data_uri(&png(w, h, &row.heatmap)?),
            escape(&row.knob),
            escape(&row.value),
        )?;
    }
    page.push_str("</tbody></table>\n</body></html>\n");
    Ok(page)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped() {
        assert_eq!(
            escape("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }
}
