//! The sweep's picture: GPU time against error, one series per knob, the
//! Pareto front (no setting both faster and more accurate) marked.

use std::path::Path;

use anyhow::{Context as _, Result};
use plotters::prelude::*;

/// One point: a knob's setting, its time and its error.
pub struct Point<'a> {
    pub knob: &'a str,
    pub label: String,
    pub ms: f64,
    pub error: f64,
}

/// Indices of the points no other point beats on both time and error.
pub fn pareto_front(points: &[Point<'_>]) -> Vec<usize> {
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| {
            !points.iter().any(|q| {
                let p = &points[i];
                (q.ms <= p.ms && q.error <= p.error) && (q.ms < p.ms || q.error < p.error)
            })
        })
        .collect();
    front.sort_by(|&a, &b| points[a].ms.total_cmp(&points[b].ms));
    front
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // A font carried by a crate, so no system font is needed.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// Draws the plot into a PNG (written through the never-overwrite path).
pub fn draw(path: &Path, title: &str, error_label: &str, points: &[Point<'_>]) -> Result<()> {
    register_font();
    let (w, h) = (1000u32, 640u32);
    let mut buffer = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        // Log scales on both axes: settings span orders of magnitude in
        // both time and error. Points without error (the reference's own
        // settings) sit on the floor.
        let finite: Vec<&Point> = points
            .iter()
            .filter(|p| p.error.is_finite() && p.ms > 0.0)
            .collect();
        let max_ms = finite.iter().map(|p| p.ms).fold(0.0, f64::max).max(1e-3);
        let min_ms = finite
            .iter()
            .map(|p| p.ms)
            .fold(f64::INFINITY, f64::min)
            .min(max_ms);
        let max_err = finite.iter().map(|p| p.error).fold(0.0, f64::max).max(1e-3);
        let min_err = finite
            .iter()
            .map(|p| p.error)
            .filter(|e| *e > 0.0)
            .fold(f64::INFINITY, f64::min)
            .min(max_err);
        let floor = min_err * 0.8;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (min_ms * 0.8..max_ms * 1.25).log_scale(),
                (floor..max_err * 1.25).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc("median GPU time per frame (ms)")
            .y_desc(error_label)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()?;
        let mut knobs: Vec<&str> = points.iter().map(|p| p.knob).collect();
        knobs.dedup();
        for (k, knob) in knobs.iter().enumerate() {
            let color = Palette99::pick(k).mix(0.9);
            let series: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.knob == *knob && p.error.is_finite() && p.ms > 0.0)
                .map(|p| (p.ms, p.error.max(floor)))
                .collect();
            chart
                .draw_series(LineSeries::new(series.clone(), color.stroke_width(2)))?
                .label(*knob)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(3))
                });
            chart.draw_series(
                series
                    .iter()
                    .map(|&(x, y)| Circle::new((x, y), 4, color.filled())),
            )?;
        }
        let front: Vec<(f64, f64)> = pareto_front(points)
            .into_iter()
            .filter(|&i| points[i].error.is_finite() && points[i].ms > 0.0)
            .map(|i| (points[i].ms, points[i].error.max(floor)))
            .collect();
        chart
            .draw_series(LineSeries::new(front.clone(), BLACK.stroke_width(1)))?
            .label("Pareto front")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
        chart.draw_series(
            front
                .iter()
                .map(|&(x, y)| Circle::new((x, y), 8, BLACK.stroke_width(2))),
        )?;
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()?;
        root.present()?;
    }
    let rgba: Vec<u8> = buffer
        .chunks(3)
        .flat_map(|c| [c[0], c[1], c[2], 255])
        .collect();
    crate::output::write_png(path, w, h, &rgba, true)
        .with_context(|| format!("writing the plot {}", path.display()))
}

/// A log axis's label: only at 1, 2 and 5 times a power of ten (the others
/// crowd each other out), in the shortest form.
fn tick(v: &f64) -> String {
    if !(v.is_finite() && *v > 0.0) {
        return String::new();
    }
    let power = 10f64.powf(v.log10().floor());
    let mantissa = v / power;
    if [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 0.02) {
        format!("{}", (v * 1e6).round() / 1e6)
    } else {
        String::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_only_undominated_points() {
        let p = |ms: f64, error: f64| Point {
            knob: "k",
            label: String::new(),
            ms,
            error,
        };
        let points = [
            p(1.0, 10.0),
            p(2.0, 5.0),
            p(3.0, 6.0),
            p(4.0, 1.0),
            p(2.0, 7.0),
        ];
        assert_eq!(pareto_front(&points), vec![0, 1, 3]);
    }
}
