//! The sweep's picture: GPU time against error, one series per knob, the
//! Pareto front (no setting both faster and more accurate) marked.

use std::path::Path;

use anyhow::{Context as _, Result};
use plotters::prelude::*;

/// One point: a knob's setting, its time, its work and its error.
pub struct Point<'a> {
    pub knob: &'a str,
    pub label: String,
    pub ms: f64,
    /// Distance evaluations per pixel: the work, which does not move
    /// between runs as times do.
    pub evals: f64,
    pub error: f64,
}

/// Indices of the points no other point beats on both time and error.
pub fn pareto_front(points: &[Point<'_>]) -> Vec<usize> {
    front_by(points, |p| p.ms)
}

/// Indices of the points no other point beats on both `cost` and error,
/// in order of cost.
fn front_by(points: &[Point<'_>], cost: impl Fn(&Point) -> f64) -> Vec<usize> {
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| {
            let p = &points[i];
            !points.iter().any(|q| {
                (cost(q) <= cost(p) && q.error <= p.error)
                    && (cost(q) < cost(p) || q.error < p.error)
            })
        })
        .collect();
    front.sort_by(|&a, &b| cost(&points[a]).total_cmp(&cost(&points[b])));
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

/// The 1-2-5 values: the largest at most `v`, and the smallest at least `v`.
fn steps_around(v: f64) -> (f64, f64) {
    let power = 10f64.powf(v.log10().floor());
    let ladder = [1.0, 2.0, 5.0, 10.0];
    let m = v / power;
    let below = ladder
        .iter()
        .rev()
        .find(|&&s| s <= m * (1.0 + 1e-9))
        .unwrap_or(&1.0);
    let above = ladder
        .iter()
        .find(|&&s| s >= m * (1.0 - 1e-9))
        .unwrap_or(&10.0);
    (below * power, above * power)
}

/// A log axis from the power of ten below the smallest of `values` (plotters
/// puts a log axis's ticks from the first power of ten in range on, so one
/// starting at 20 would have no label until 100) to the 1-2-5 value above
/// the largest.
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, 0f64);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return 0.1..1.0;
    }
    let lo = 10f64.powf((lo * 0.97).log10().floor());
    let (_, hi) = steps_around(hi * 1.03);
    // A hair below the power of ten: plotters finds its first tick as
    // 10^ceil(log10(start)), and log10(0.1) rounds to just above -1.
    lo * 0.999..hi.max(lo * 2.0)
}

/// Draws the sweep's plot into a PNG (written through the never-overwrite
/// path): error against GPU time on the left, against evaluations per
/// pixel on the right (the same trade-off in a measure free of timing
/// noise). Each knob's settings are joined in the order swept, each point
/// with its value beside it; the baseline is a large black cross; the
/// Pareto front of each panel is ringed.
pub fn draw(path: &Path, title: &str, error_label: &str, points: &[Point<'_>]) -> Result<()> {
    register_font();
    let (w, h) = (1600u32, 720u32);
    let mut buffer = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(title, ("sans-serif", 24))?;
        let (left, right) = root.split_horizontally(w / 2);
        panel(
            &left,
            points,
            |p| p.ms,
            "median GPU time per frame (ms)",
            error_label,
            true,
        )?;
        panel(
            &right,
            points,
            |p| p.evals,
            "distance evaluations per pixel",
            error_label,
            false,
        )?;
        root.present()?;
    }
    let rgba: Vec<u8> = buffer
        .chunks(3)
        .flat_map(|c| [c[0], c[1], c[2], 255])
        .collect();
    crate::output::write_png(path, w, h, &rgba, true)
        .with_context(|| format!("writing the plot {}", path.display()))
}

/// One panel: error (log) against `cost` (log).
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    points: &[Point<'_>],
    cost: impl Fn(&Point) -> f64 + Copy,
    x_desc: &str,
    error_label: &str,
    legend: bool,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let shown = |p: &Point| p.error.is_finite() && cost(p) > 0.0 && cost(p).is_finite();
    let x = log_range(points.iter().filter(|p| shown(p)).map(cost));
    // Settings without error (the reference's own) sit on the floor.
    let y = log_range(
        points
            .iter()
            .filter(|p| shown(p) && p.error > 0.0)
            .map(|p| p.error),
    );
    let floor = y.start;
    let mut chart = ChartBuilder::on(area)
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(x.log_scale(), y.log_scale())?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(error_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        // Many candidate ticks; `tick` labels those at 1, 2 and 5.
        .x_labels(60)
        .y_labels(60)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .light_line_style(BLACK.mix(0.06))
        .bold_line_style(BLACK.mix(0.18))
        .draw()?;
    let at = |p: &Point| (cost(p), p.error.max(floor));
    let mut knobs: Vec<&str> = points
        .iter()
        .map(|p| p.knob)
        .filter(|k| *k != "baseline")
        .collect();
    knobs.dedup();
    for (k, knob) in knobs.iter().enumerate() {
        let color = Palette99::pick(k).mix(0.9);
        let mine: Vec<&Point> = points
            .iter()
            .filter(|p| p.knob == *knob && shown(p))
            .collect();
        let series: Vec<(f64, f64)> = mine.iter().map(|p| at(p)).collect();
        let drawn = chart.draw_series(LineSeries::new(series.clone(), color.stroke_width(2)))?;
        if legend {
            drawn.label(*knob).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(3))
            });
        }
        chart.draw_series(series.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
        // Each setting's value beside its point.
        chart.draw_series(mine.iter().map(|p| {
            EmptyElement::at(at(p))
                + Text::new(
                    p.label.clone(),
                    (6, -14),
                    ("sans-serif", 13).into_font().color(&color.to_rgba()),
                )
        }))?;
    }
    let front: Vec<(f64, f64)> = front_by(points, cost)
        .into_iter()
        .filter(|&i| shown(&points[i]))
        .map(|i| at(&points[i]))
        .collect();
    let drawn = chart.draw_series(
        front
            .iter()
            .map(|&p| Circle::new(p, 9, BLACK.mix(0.6).stroke_width(1))),
    )?;
    if legend {
        drawn
            .label("Pareto front (rings)")
            .legend(|(x, y)| Circle::new((x + 9, y), 5, BLACK.stroke_width(1)));
    }
    // The baseline: every knob at the scene's own value.
    for b in points.iter().filter(|p| p.knob == "baseline" && shown(p)) {
        let (x, y) = at(b);
        chart.draw_series(std::iter::once(Cross::new(
            (x, y),
            9,
            BLACK.stroke_width(3),
        )))?;
        chart.draw_series(std::iter::once(
            EmptyElement::at((x, y))
                + Text::new("baseline", (10, 6), ("sans-serif", 16).into_font()),
        ))?;
    }
    if legend {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
    }
    Ok(())
}

/// A log axis's label: at 1, 2 and 5 times every power of ten (the others
/// crowd each other out), in the shortest form.
fn tick(v: &f64) -> String {
    if !(v.is_finite() && *v > 0.0) {
        return String::new();
    }
    let power = 10f64.powf(v.log10().floor());
    let mantissa = v / power;
    if [1.0, 2.0, 5.0, 10.0]
        .iter()
        .any(|m| (mantissa - m).abs() < 0.02)
    {
        let r = (v * 1e6).round() / 1e6;
        format!("{r}")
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
            evals: ms,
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

    #[test]
    fn axes_end_on_labelled_steps() {
        assert_eq!(log_range([6.1, 240.0].into_iter()), 0.999..500.0);
        assert_eq!(log_range([1.2, 48.0].into_iter()), 0.999..50.0);
        assert_eq!(log_range([31.0, 480.0].into_iter()), 9.99..500.0);
        assert_eq!(tick(&20.0), "20");
        assert_eq!(tick(&0.5), "0.5");
        assert_eq!(tick(&30.0), "");
    }
}
