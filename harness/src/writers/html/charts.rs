//! Inline SVG charts, drawn with plotters' SVG backend (text is left to the
//! browser: no fonts are read). Each function returns one `<svg>` element,
//! or, should plotters refuse the data, a `<p>` saying so: a report never
//! fails for want of a chart.

use super::esc;
use plotters::coord::ranged1d::SegmentValue;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::error::Error;
use std::panic::{catch_unwind, AssertUnwindSafe};

type DrawResult = Result<(), Box<dyn Error>>;

const W: u32 = 640;
const H: u32 = 360;

/// Colours of the series, in order.
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];
const FRONT: RGBColor = RGBColor(214, 39, 40);
const IDEAL: RGBColor = RGBColor(150, 150, 150);

pub(crate) fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn draw<F>(w: u32, h: u32, f: F) -> String
where
    F: FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> DrawResult,
{
    let mut buf = String::new();
    let res = catch_unwind(AssertUnwindSafe(|| -> Result<(), String> {
        let root = SVGBackend::with_string(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        f(&root).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    }));
    match res {
        Ok(Ok(())) => {
            let svg = buf.trim().to_owned();
            // Mark the chart for the stylesheet (and the tests).
            svg.replacen("<svg ", "<svg class=\"chart\" ", 1)
        }
        Ok(Err(e)) => format!("<p class=\"warn\">chart not drawn: {}</p>", esc(&e)),
        Err(_) => "<p class=\"warn\">chart not drawn: the plotting library failed</p>".to_owned(),
    }
}

/// A finite, non-empty range `[0, max·1.1]`, or `[0, 1]`.
fn upper(values: impl Iterator<Item = f64>) -> f64 {
    let m = values.filter(|v| v.is_finite()).fold(0.0f64, f64::max);
    if m > 0.0 {
        m * 1.1
    } else {
        1.0
    }
}

/// The segmented range for `n` bars or rows: `0..n-1` holds n segments,
/// but `0..0` is empty and gave one bar of negative width, so one bar gets
/// `0..1` (and half the plot).
fn slots(n: usize) -> std::ops::Range<usize> {
    if n > 1 {
        0..n - 1
    } else {
        0..1
    }
}

/// A series of a line chart.
pub(crate) struct Line {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// Speedup (or any ratio) against threads, with the ideal line `y = x / x0`
/// where `ideal_from` is `Some(x0)`.
pub(crate) fn line_chart(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    lines: &[Line],
    ideal_from: Option<f64>,
) -> String {
    let pts = || lines.iter().flat_map(|l| l.points.iter().copied());
    let x_max = upper(pts().map(|p| p.0));
    let mut y_max = upper(pts().map(|p| p.1));
    if let Some(x0) = ideal_from.filter(|x0| *x0 > 0.0) {
        y_max = y_max.max(x_max / x0);
    }
    draw(W, H, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(0f64..x_max, 0f64..y_max)?;
        // Threads are whole numbers: ticks only there.
        let whole = |v: &f64| {
            if (v - v.round()).abs() < 1e-6 {
                format!("{}", v.round())
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .x_labels((x_max.ceil() as usize + 1).min(17))
            .x_label_formatter(&whole)
            .draw()?;
        if let Some(x0) = ideal_from.filter(|x0| *x0 > 0.0) {
            chart
                .draw_series(LineSeries::new(
                    [(x0, 1.0), (x_max, x_max / x0)],
                    IDEAL.stroke_width(1),
                ))?
                .label("ideal")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], IDEAL));
        }
        for (i, l) in lines.iter().enumerate() {
            let c = colour(i);
            let points: Vec<(f64, f64)> = l
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            chart
                .draw_series(LineSeries::new(points.clone(), c.stroke_width(2)))?
                .label(l.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, c.filled())))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
}

/// One bar of a Gantt chart.
pub(crate) struct Span {
    /// Which row (`rows[row]`) the bar is drawn in.
    pub row: usize,
    pub start: f64,
    pub end: f64,
}

/// One row per recording thread, a bar per piece it recorded, from `start`
/// to `end` ms.
pub(crate) fn gantt(title: &str, rows: &[String], spans: &[Span]) -> String {
    let x_max = upper(spans.iter().map(|s| s.end.max(s.start)));
    let n = rows.len().max(1);
    let h = (80 + 28 * n as u32).clamp(140, 900);
    draw(W, h, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(0f64..x_max, slots(n).into_segmented())?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_desc("ms from the start of recording")
            .y_labels(n)
            .y_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => {
                    rows.get(*i).cloned().unwrap_or_default()
                }
                SegmentValue::Last => String::new(),
            })
            .draw()?;
        // Pieces of one row alternate in shade, so that two recorded back
        // to back stay two bars.
        chart.draw_series(spans.iter().enumerate().map(|(k, s)| {
            let (a, b) = if s.start.is_finite() && s.end.is_finite() {
                (s.start.min(s.end), s.start.max(s.end))
            } else {
                (0.0, 0.0)
            };
            let shade = if k % 2 == 0 { 0.85 } else { 0.55 };
            Rectangle::new(
                [
                    (a, SegmentValue::Exact(s.row)),
                    (b, SegmentValue::Exact(s.row + 1)),
                ],
                colour(s.row).mix(shade).filled(),
            )
        }))?;
        Ok(())
    })
}

/// A point of the speed-against-accuracy scatter.
pub(crate) struct Point {
    pub x: f64,
    pub y: f64,
    pub label: String,
    pub on_front: bool,
}

/// Error against time, the Pareto front red and joined.
pub(crate) fn scatter(title: &str, x_desc: &str, y_desc: &str, points: &[Point]) -> String {
    // Room on the right for the labels of the slowest points.
    let x_max = upper(points.iter().map(|p| p.x)) * 1.2;
    let y_max = upper(points.iter().map(|p| p.y));
    draw(W, H + 40, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(0f64..x_max, 0f64..y_max)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .draw()?;
        let mut front: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.on_front)
            .map(|p| (p.x, p.y))
            .collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        chart.draw_series(LineSeries::new(front, FRONT.stroke_width(2)))?;
        chart.draw_series(points.iter().map(|p| {
            let c = if p.on_front { FRONT } else { colour(0) };
            EmptyElement::at((p.x, p.y))
                + Circle::new((0, 0), 4, c.filled())
                + Text::new(p.label.clone(), (6, -10), ("sans-serif", 11))
        }))?;
        Ok(())
    })
}

/// One bar per label.
pub(crate) fn bars(title: &str, y_desc: &str, bars: &[(String, f64)]) -> String {
    let y_max = upper(bars.iter().map(|b| b.1));
    let n = bars.len().max(1);
    // The plot is about W less the label area and margins wide.
    let slot = (W.saturating_sub(56 + 24) / n as u32).max(1);
    let gap = (slot / 6).min(8);
    draw(W, H, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(slots(n).into_segmented(), 0f64..y_max)?;
        let labels: Vec<String> = bars.iter().map(|b| b.0.clone()).collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .y_desc(y_desc)
            .x_labels(n)
            .x_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => {
                    labels.get(*i).cloned().unwrap_or_default()
                }
                SegmentValue::Last => String::new(),
            })
            .draw()?;
        chart.draw_series(bars.iter().enumerate().map(|(i, b)| {
            let v = if b.1.is_finite() { b.1.max(0.0) } else { 0.0 };
            let mut r = Rectangle::new(
                [
                    (SegmentValue::Exact(i), 0.0),
                    (SegmentValue::Exact(i + 1), v),
                ],
                colour(i).filled(),
            );
            // A gap between bars, never wider than the bar: with many
            // bars a fixed 8 px each side gave negative widths.
            r.set_margin(0, 0, gap, gap);
            r
        }))?;
        Ok(())
    })
}

/// One row of a strip chart: the scores of legal pictures and of faults,
/// each as a ratio to the row's limit.
pub(crate) struct Strip {
    pub label: String,
    pub legal: Vec<f64>,
    pub faults: Vec<f64>,
}

/// Score distributions, one row per strip, on a log axis of score / limit
/// (the limit is the vertical line at 1): legal pictures green above the
/// row's middle, faults red below it. Ratios are clamped to 10^±3.
pub(crate) fn strips(title: &str, rows: &[Strip]) -> String {
    const LO: f64 = 1e-3;
    const HI: f64 = 1e3;
    let n = rows.len().max(1);
    let clamp = |v: f64| if v.is_finite() { v.clamp(LO, HI) } else { HI };
    draw(W, 60 + 48 * n as u32, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(80)
            .build_cartesian_2d((LO..HI).log_scale(), 0f64..n as f64)?;
        let labels: Vec<String> = rows.iter().map(|r| r.label.clone()).collect();
        chart
            .configure_mesh()
            .x_desc("score / limit (log; above 1 fails)")
            .y_labels(n * 2 + 1)
            .y_label_formatter(&|v| {
                let i = (*v - 0.5).round();
                if (v - 0.5 - i).abs() < 1e-6 && i >= 0.0 {
                    labels.get(n - 1 - i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .draw()?;
        chart.draw_series(LineSeries::new(
            [(1.0, 0.0), (1.0, n as f64)],
            BLACK.stroke_width(1),
        ))?;
        let legal = RGBColor(44, 160, 44);
        for (i, row) in rows.iter().enumerate() {
            let y = (n - 1 - i) as f64 + 0.5;
            chart.draw_series(
                row.legal
                    .iter()
                    .map(|&v| Circle::new((clamp(v), y + 0.18), 3, legal.mix(0.6).filled())),
            )?;
            chart.draw_series(
                row.faults
                    .iter()
                    .map(|&v| Cross::new((clamp(v), y - 0.18), 3, FRONT.mix(0.7))),
            )?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    /// With many bars the gap shrinks: no bar may come out of negative
    /// width (a fixed 8 px each side did, with 40 configurations).
    #[test]
    fn many_bars_never_have_a_negative_width() {
        for n in [1, 7, 40, 200] {
            let bars: Vec<(String, f64)> =
                (0..n).map(|i| (format!("b{i}"), 1.0 + i as f64)).collect();
            let svg = super::bars("t", "ms", &bars);
            assert!(!svg.contains("width=\"-"), "{n} bars: negative width");
            let rows: Vec<String> = (0..n).map(|i| format!("T{i}")).collect();
            let spans: Vec<super::Span> = (0..n)
                .map(|i| super::Span {
                    row: i,
                    start: 0.0,
                    end: 1.0 + i as f64,
                })
                .collect();
            let svg = super::gantt("t", &rows, &spans);
            assert!(
                !svg.contains("height=\"-") && !svg.contains("width=\"-"),
                "{n} spans"
            );
        }
    }
}
