//! The sweep's pictures: small multiples, a panel per knob (its error
//! against its own reference over the cost, time relative to the baseline
//! or evaluations per pixel) and one panel over all of them (the error
//! against the all-knobs reference, with the Pareto front).

use std::path::Path;

use anyhow::{Context as _, Result};
use plotters::prelude::*;

/// One setting in the plots.
#[derive(Clone, Debug)]
pub struct Point<'a> {
    pub knob: &'a str,
    pub label: String,
    /// Time relative to the baseline's, with its interval.
    pub time: f64,
    pub time_low: f64,
    pub time_high: f64,
    pub within_noise: bool,
    /// Distance evaluations per pixel: the work, which does not move
    /// between runs as times do.
    pub evals: f64,
    /// FLIP against the knob's own reference (0 at it).
    pub own_error: f64,
    /// FLIP against the all-knobs reference.
    pub all_error: f64,
}

/// What the panels' horizontal axis is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cost {
    /// Time relative to the baseline, with each setting's interval.
    Time,
    /// Distance evaluations per pixel.
    Evals,
}

impl Cost {
    fn of(self, p: &Point) -> f64 {
        match self {
            Cost::Time => p.time,
            Cost::Evals => p.evals,
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Cost::Time => "time relative to the baseline",
            Cost::Evals => "distance evaluations per pixel",
        }
    }
}

/// Indices of the points no other point beats on both time and the
/// all-knobs error, in order of time.
pub fn pareto_front(points: &[Point<'_>]) -> Vec<usize> {
    front_by(points, |p| p.time)
}

/// Indices of the points no other point beats on both `cost` and the
/// all-knobs error, in order of cost.
fn front_by(points: &[Point<'_>], cost: impl Fn(&Point) -> f64) -> Vec<usize> {
    let ok = |p: &Point| cost(p).is_finite() && p.all_error.is_finite();
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| {
            let p = &points[i];
            ok(p)
                && !points.iter().any(|q| {
                    ok(q)
                        && (cost(q) <= cost(p) && q.all_error <= p.all_error)
                        && (cost(q) < cost(p) || q.all_error < p.all_error)
                })
        })
        .collect();
    front.sort_by(|&a, &b| cost(&points[a]).total_cmp(&cost(&points[b])));
    front
}

/// Dark, distinct colours (light ones do not read as text on white), one
/// per knob in the order swept.
const COLOURS: [RGBColor; 14] = [
    RGBColor(31, 100, 170),
    RGBColor(200, 40, 40),
    RGBColor(30, 130, 40),
    RGBColor(130, 70, 180),
    RGBColor(200, 100, 0),
    RGBColor(20, 130, 140),
    RGBColor(150, 80, 60),
    RGBColor(180, 40, 130),
    RGBColor(90, 90, 90),
    RGBColor(120, 120, 0),
    RGBColor(0, 70, 120),
    RGBColor(110, 20, 20),
    RGBColor(60, 60, 160),
    RGBColor(0, 100, 70),
];

/// The colour of the `k`-th knob.
pub fn colour(k: usize) -> RGBColor {
    COLOURS[k % COLOURS.len()]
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

/// A box in pixels: left, top, right, bottom.
pub(crate) type Rect = (i32, i32, i32, i32);

fn overlap(a: Rect, b: Rect) -> i64 {
    let w = (a.2.min(b.2) - a.0.max(b.0)).max(0);
    let h = (a.3.min(b.3) - a.1.max(b.1)).max(0);
    i64::from(w) * i64::from(h)
}

/// Pixels kept free between two labels side by side.
const LABEL_GAP: i32 = 5;

/// Where each label goes: beside its anchor (pixel coordinates), at the
/// first of the places around it, nearest first, that covers no label
/// placed before (nor comes within `LABEL_GAP` of one), no marker (a square of `marker` pixels each side of
/// every anchor) and nothing outside `bounds`; where none is free, the one
/// that covers least. Returns each label's box, and whether it sits far
/// enough from its anchor to want a line to it.
pub(crate) fn place_labels(
    anchors: &[(i32, i32)],
    sizes: &[(u32, u32)],
    bounds: Rect,
    marker: i32,
) -> Vec<(Rect, bool)> {
    let markers: Vec<Rect> = anchors
        .iter()
        .map(|&(x, y)| (x - marker, y - marker, x + marker, y + marker))
        .collect();
    let area = |r: Rect| i64::from(r.2 - r.0) * i64::from(r.3 - r.1);
    let mut placed: Vec<(Rect, bool)> = Vec::new();
    for (&(x, y), &(w, h)) in anchors.iter().zip(sizes) {
        let (w, h) = (w as i32, h as i32);
        let mut best: Option<(i64, Rect, bool)> = None;
        'rings: for ring in 0..6 {
            let gap = marker + 3 + ring * 12;
            let d = gap * 7 / 10;
            for (left, top) in [
                (x + gap, y - h / 2),
                (x + d, y - d - h),
                (x - w / 2, y - gap - h),
                (x - d - w, y - d - h),
                (x - gap - w, y - h / 2),
                (x - d - w, y + d),
                (x - w / 2, y + gap),
                (x + d, y + d),
            ] {
                let r = (left, top, left + w, top + h);
                let inside = overlap(r, bounds);
                let mut cost = 4 * (area(r) - inside);
                // Labels keep a few pixels apart, so that two numbers side
                // by side never read as one.
                let spaced = (r.0 - LABEL_GAP, r.1 - 1, r.2 + LABEL_GAP, r.3 + 1);
                cost += placed.iter().map(|(p, _)| overlap(spaced, *p)).sum::<i64>();
                cost += markers.iter().map(|m| overlap(r, *m)).sum::<i64>();
                if best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, r, ring > 0));
                }
                if cost == 0 {
                    break 'rings;
                }
            }
        }
        let (_, r, far) = best.expect("eight places a ring");
        placed.push((r, far));
    }
    placed
}

/// A log axis a little wider than the values (and `also`), for ratios and
/// counts that span less than a decade or two.
fn tight_range(values: impl Iterator<Item = f64>, also: f64) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (also, also);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !(lo.is_finite() && lo > 0.0) {
        return 0.5..2.0;
    }
    let pad = (hi / lo).powf(0.08).max(1.12);
    lo / pad..hi * pad
}

/// Draws the sweep's small multiples into a PNG (written through the
/// never-overwrite path): first the overall panel (every setting's FLIP
/// against the all-knobs reference, the Pareto front joined and each of
/// its points named), then a panel per knob (FLIP against its own
/// reference: its curve reaches 0, the floor, at its most accurate value),
/// each point labelled where it overlaps nothing. Over `Cost::Time` each
/// setting has its interval as a bar, and a setting within noise is
/// hollow. `baseline` is the scene's own settings; `baseline_own` its FLIP
/// against each knob's own reference.
pub fn draw(
    path: &Path,
    title: &str,
    cost: Cost,
    points: &[Point<'_>],
    baseline: &Point<'_>,
    baseline_own: &[(String, f64)],
    force: bool,
) -> Result<()> {
    register_font();
    // Settings a stopped sweep did not time have no place over time.
    let points: Vec<Point> = points
        .iter()
        .filter(|p| cost.of(p).is_finite())
        .cloned()
        .collect();
    let points = points.as_slice();
    let mut knobs: Vec<&str> = Vec::new();
    for p in points {
        if !knobs.contains(&p.knob) {
            knobs.push(p.knob);
        }
    }
    // The overall panel takes two cells of the first row, the first knob
    // the third; the other knobs fill the rows below.
    let columns = 3u32;
    let (pw, ph) = (440u32, 340u32);
    let first_row = 1 + usize::from(!knobs.is_empty());
    let rows = 1 + (knobs.len() + 1 - first_row).div_ceil(columns as usize) as u32;
    let top = 56u32;
    let (w, h) = (pw * columns, top + ph * rows);
    let mut buffer = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        root.draw(&Text::new(
            title.to_string(),
            (16, 14),
            ("sans-serif", 26).into_font(),
        ))?;
        let below = root.margin(top, 0, 0, 0);
        let (first, rest) = below.split_vertically(ph);
        let (wide, third) = first.split_horizontally(2 * pw);
        overall_panel(&wide, cost, points, &knobs, baseline)?;
        let mut cells = vec![third];
        if rows > 1 {
            cells.extend(rest.split_evenly((rows as usize - 1, columns as usize)));
        }
        for (k, knob) in knobs.iter().enumerate() {
            let mine: Vec<&Point> = points.iter().filter(|p| p.knob == *knob).collect();
            let own = baseline_own
                .iter()
                .find(|(n, _)| n == knob)
                .map(|(_, e)| *e);
            knob_panel(&cells[k], cost, knob, colour(k), &mine, baseline, own)?;
        }
        root.present()?;
    }
    let rgba: Vec<u8> = buffer
        .chunks(3)
        .flat_map(|c| [c[0], c[1], c[2], 255])
        .collect();
    crate::output::write_png(path, w, h, &rgba, force)
        .with_context(|| format!("writing the plot {}", path.display()))
}

const LABEL_SIZE: u32 = 17;

/// The labels for `labelled` (pixel anchors and texts), placed clear of
/// each other and of every marker in `markers`, drawn in `colour`.
fn draw_labels<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    bounds: Rect,
    markers: &[(i32, i32)],
    labelled: &[((i32, i32), String, RGBColor)],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let screen = area.use_screen_coord();
    let font = ("sans-serif", LABEL_SIZE).into_font();
    let mut anchors: Vec<(i32, i32)> = labelled.iter().map(|l| l.0).collect();
    let mut sizes = Vec::new();
    for (_, text, _) in labelled {
        let (tw, th) = screen.estimate_text_size(text, &TextStyle::from(font.clone()))?;
        sizes.push((tw + 2, th + 2));
    }
    // Markers without a label are obstacles too: anchors of empty labels.
    for m in markers {
        if !anchors.contains(m) {
            anchors.push(*m);
            sizes.push((0, 0));
        }
    }
    let boxes = place_labels(&anchors, &sizes, bounds, 6);
    for (((anchor, text, c), (r, far)), _) in labelled.iter().zip(&boxes).zip(&sizes) {
        if *far {
            let to = (anchor.0.clamp(r.0, r.2), anchor.1.clamp(r.1, r.3));
            screen.draw(&PathElement::new(
                vec![*anchor, to],
                c.mix(0.5).stroke_width(1),
            ))?;
        }
        screen.draw(&Text::new(
            text.clone(),
            (r.0 + 1, r.1 + 1),
            font.clone().color(c),
        ))?;
    }
    Ok(())
}

/// The floor a log error axis puts zero on, a decade below the least
/// error above it, and the axis's range.
fn error_axis(errors: impl Iterator<Item = f64>) -> (f64, std::ops::Range<f64>) {
    let positive: Vec<f64> = errors.filter(|e| e.is_finite() && *e > 0.0).collect();
    let r = log_range(positive.iter().copied());
    let floor = r.start / 10.0;
    (floor, floor..r.end)
}

/// Tick values for a log axis over `r`: from the coarsest ladder of
/// mantissas (powers of ten; 1, 2, 5; ...) that puts at least `least` in
/// range, unless that needs more than `most`.
fn nice_ticks(r: &std::ops::Range<f64>, least: usize, most: usize) -> Vec<f64> {
    const LADDERS: [&[f64]; 5] = [
        &[1.0],
        &[1.0, 2.0, 5.0],
        &[1.0, 1.5, 2.0, 3.0, 5.0, 7.0],
        &[
            1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0,
        ],
        &[
            1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, 2.0, 2.2, 2.4, 2.6, 2.8, 3.0, 3.5,
            4.0, 4.5, 5.0, 6.0, 7.0, 8.0, 9.0,
        ],
    ];
    if !(r.start > 0.0 && r.end > r.start && r.end.is_finite()) {
        return Vec::new();
    }
    let mut best = Vec::new();
    for ladder in LADDERS {
        let mut ticks = Vec::new();
        let mut power = 10f64.powf(r.start.log10().floor());
        while power <= r.end {
            for m in ladder {
                let v = m * power;
                if v >= r.start && v <= r.end {
                    ticks.push(v);
                }
            }
            power *= 10.0;
        }
        if ticks.len() > most && !best.is_empty() {
            break;
        }
        best = ticks;
        if best.len() >= least {
            break;
        }
    }
    best
}

type Axis =
    plotters::coord::combinators::WithKeyPoints<plotters::coord::combinators::LogCoord<f64>>;

/// A panel's chart, its mesh drawn at ticks of `nice_ticks`; zero sits on
/// the floor of the error axis, a dashed line labelled 0.
fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    caption_colour: RGBColor,
    x: std::ops::Range<f64>,
    (floor, y): (f64, std::ops::Range<f64>),
    x_desc: &str,
    y_desc: &str,
) -> Result<ChartContext<'a, DB, Cartesian2d<Axis, Axis>>>
where
    DB::ErrorType: 'static,
{
    let x_ticks = nice_ticks(&x, 3, 7);
    let mut y_ticks = vec![floor];
    y_ticks.extend(nice_ticks(&(y.start * 10.0..y.end), 3, 7));
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(16)
        .caption(
            caption,
            ("sans-serif", 21).into_font().color(&caption_colour),
        )
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(
            x.clone().log_scale().with_key_points(x_ticks),
            y.log_scale().with_key_points(y_ticks),
        )?;
    let y_tick = move |v: &f64| {
        if *v <= floor * 1.01 {
            "0".to_string()
        } else if *v < 1e-3 {
            // 0.000001 would run into the axis's name.
            tiny(*v)
        } else {
            short(*v)
        }
    };
    let x_tick = |v: &f64| short(*v);
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 16))
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .bold_line_style(BLACK.mix(0.12))
        .draw()?;
    chart.draw_series(DashedLineSeries::new(
        [(x.start, floor), (x.end, floor)],
        4,
        4,
        BLACK.mix(0.5).stroke_width(1),
    ))?;
    Ok(chart)
}

/// A small tick value as its one significant digit and power of ten: 2e-5.
fn tiny(v: f64) -> String {
    let mut e = v.log10().floor();
    let mut m = (v / 10f64.powf(e)).round();
    if m >= 10.0 {
        m = 1.0;
        e += 1.0;
    }
    format!("{m}e{e}")
}

/// A ratio or count in at most three significant digits.
fn short(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let digits = (1 - v.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn knob_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    cost: Cost,
    knob: &str,
    c: RGBColor,
    points: &[&Point<'_>],
    baseline: &Point<'_>,
    baseline_own: Option<f64>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let x = tight_range(
        points.iter().flat_map(|p| match cost {
            Cost::Time => [p.time_low, p.time_high],
            Cost::Evals => [p.evals, p.evals],
        }),
        cost.of(baseline),
    );
    let (floor, y) = error_axis(points.iter().map(|p| p.own_error).chain(baseline_own));
    let mut chart = chart(
        area,
        &format!("{knob}: its own error"),
        c,
        x.clone(),
        (floor, y),
        cost.describe(),
        "FLIP vs its own reference",
    )?;
    let at = |p: &Point, e: f64| (cost.of(p).clamp(x.start, x.end), e.max(floor));
    let series: Vec<(f64, f64)> = points.iter().map(|p| at(p, p.own_error)).collect();
    chart.draw_series(LineSeries::new(series.clone(), c.mix(0.7).stroke_width(2)))?;
    if cost == Cost::Time {
        for p in points.iter().filter(|p| p.time_low < p.time_high) {
            let y = p.own_error.max(floor);
            chart.draw_series(LineSeries::new(
                [(p.time_low.max(x.start), y), (p.time_high.min(x.end), y)],
                c.mix(0.45).stroke_width(3),
            ))?;
        }
    }
    for (p, &xy) in points.iter().zip(&series) {
        let hollow = cost == Cost::Time && p.within_noise;
        chart.draw_series(std::iter::once(Circle::new(
            xy,
            5,
            if hollow {
                c.stroke_width(2)
            } else {
                c.filled()
            },
        )))?;
    }
    let mut labelled: Vec<((i32, i32), String, RGBColor)> = points
        .iter()
        .zip(&series)
        .map(|(p, xy)| (chart.backend_coord(xy), p.label.clone(), c))
        .collect();
    if let Some(e) = baseline_own.filter(|_| cost.of(baseline).is_finite()) {
        let xy = at(baseline, e);
        chart.draw_series(std::iter::once(Cross::new(xy, 8, BLACK.stroke_width(2))))?;
        labelled.push((chart.backend_coord(&xy), "scene's own".into(), BLACK));
    }
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let markers: Vec<(i32, i32)> = labelled.iter().map(|l| l.0).collect();
    draw_labels(
        area,
        (xr.start, yr.start, xr.end, yr.end),
        &markers,
        &labelled,
    )
}

fn overall_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    cost: Cost,
    points: &[Point<'_>],
    knobs: &[&str],
    baseline: &Point<'_>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let x = tight_range(points.iter().map(|p| cost.of(p)), cost.of(baseline));
    let (floor, y) = error_axis(
        points
            .iter()
            .chain(std::iter::once(baseline))
            .map(|p| p.all_error),
    );
    let mut chart = chart(
        area,
        "all knobs: the Pareto front",
        BLACK,
        x.clone(),
        (floor, y),
        cost.describe(),
        "FLIP vs all-knobs reference",
    )?;
    let at = |p: &Point| (cost.of(p).clamp(x.start, x.end), p.all_error.max(floor));
    for (k, knob) in knobs.iter().enumerate() {
        let c = colour(k);
        chart.draw_series(
            points
                .iter()
                .filter(|p| p.knob == *knob)
                .map(|p| Circle::new(at(p), 4, c.mix(0.8).filled())),
        )?;
    }
    let mut all: Vec<Point> = points.to_vec();
    let mut labelled = Vec::new();
    if cost.of(baseline).is_finite() {
        all.push(baseline.clone());
        let b = at(baseline);
        chart.draw_series(std::iter::once(Cross::new(b, 9, BLACK.stroke_width(3))))?;
        labelled.push((chart.backend_coord(&b), "baseline".to_string(), BLACK));
    }
    let front = front_by(&all, |p| cost.of(p));
    let line: Vec<(f64, f64)> = front.iter().map(|&i| at(&all[i])).collect();
    chart.draw_series(LineSeries::new(
        line.clone(),
        BLACK.mix(0.6).stroke_width(2),
    ))?;
    chart.draw_series(
        line.iter()
            .map(|&p| Circle::new(p, 8, BLACK.mix(0.7).stroke_width(1))),
    )?;
    for &i in &front {
        let p = &all[i];
        if p.knob == baseline.knob {
            continue;
        }
        let k = knobs.iter().position(|n| *n == p.knob).unwrap_or(0);
        labelled.push((
            chart.backend_coord(&at(p)),
            format!("{}={}", p.knob, p.label),
            colour(k),
        ));
    }
    let markers: Vec<(i32, i32)> = points.iter().map(|p| chart.backend_coord(&at(p))).collect();
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    draw_labels(
        area,
        (xr.start, yr.start, xr.end, yr.end),
        &markers,
        &labelled,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_only_undominated_points() {
        let p = |time: f64, error: f64| Point {
            knob: "k",
            label: String::new(),
            time,
            time_low: time,
            time_high: time,
            within_noise: false,
            evals: time,
            own_error: 0.0,
            all_error: error,
        };
        let points = [
            p(1.0, 10.0),
            p(2.0, 5.0),
            p(3.0, 6.0),
            p(4.0, 1.0),
            p(2.0, 7.0),
            p(f64::NAN, 0.0),
        ];
        assert_eq!(pareto_front(&points), vec![0, 1, 3]);
    }

    /// Labels of points in a tight cluster, as a sweep's settings near the
    /// baseline are: none covers another or any point, and all stay in the
    /// panel.
    #[test]
    fn labels_of_a_cluster_do_not_overlap() {
        let anchors: Vec<(i32, i32)> = (0..9)
            .map(|i| (200 + (i % 3) * 9, 150 + (i / 3) * 7))
            .collect();
        let sizes = vec![(52u32, 18u32); anchors.len()];
        let bounds = (0, 0, 500, 320);
        let boxes = place_labels(&anchors, &sizes, bounds, 6);
        for (i, (a, _)) in boxes.iter().enumerate() {
            assert!(a.0 >= 0 && a.1 >= 0 && a.2 <= 500 && a.3 <= 320, "{a:?}");
            let spaced = (a.0 - LABEL_GAP, a.1 - 1, a.2 + LABEL_GAP, a.3 + 1);
            for (b, _) in &boxes[i + 1..] {
                assert_eq!(overlap(spaced, *b), 0, "{a:?} and {b:?} too close");
            }
            for &(x, y) in &anchors {
                assert_eq!(
                    overlap(*a, (x - 6, y - 6, x + 6, y + 6)),
                    0,
                    "{a:?} on {x},{y}"
                );
            }
        }
        // Near their points still: the farthest within a few rings.
        for ((r, _), &(x, y)) in boxes.iter().zip(&anchors) {
            let (cx, cy) = ((r.0 + r.2) / 2, (r.1 + r.3) / 2);
            assert!((cx - x).abs() + (cy - y).abs() < 160, "{r:?} for {x},{y}");
        }
        // A label at the panel's edge goes inside.
        let edge = place_labels(&[(495, 5)], &[(52, 18)], bounds, 6);
        let r = edge[0].0;
        assert!(r.2 <= 500 && r.1 >= 0, "{r:?}");
    }

    #[test]
    fn tiny_numbers() {
        assert_eq!(tiny(1e-6), "1e-6");
        assert_eq!(tiny(0.2 * 1e-4), "2e-5");
        assert_eq!(tiny(0.0005), "5e-4");
        assert_eq!(tiny(9.99e-5), "1e-4");
    }

    #[test]
    fn short_numbers() {
        assert_eq!(short(1.0), "1");
        assert_eq!(short(1.27), "1.3");
        assert_eq!(short(0.8), "0.8");
        assert_eq!(short(0.0005), "0.0005");
        assert_eq!(short(123.4), "123");
        let shown = |r: std::ops::Range<f64>| -> Vec<String> {
            nice_ticks(&r, 3, 7).into_iter().map(short).collect()
        };
        assert_eq!(shown(0.8..1.3), ["0.8", "0.9", "1", "1.2"]);
        assert_eq!(shown(0.9..20.0), ["1", "2", "5", "10", "20"]);
        assert_eq!(
            shown(1e-5..0.5),
            ["0.00001", "0.0001", "0.001", "0.01", "0.1"]
        );
    }

    #[test]
    fn axes_end_on_labelled_steps() {
        assert_eq!(log_range([6.1, 240.0].into_iter()), 0.999..500.0);
        assert_eq!(log_range([1.2, 48.0].into_iter()), 0.999..50.0);
        assert_eq!(log_range([31.0, 480.0].into_iter()), 9.99..500.0);
    }
}
