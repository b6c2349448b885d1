//! `report.html`, and the comparison of a run with base runs.
//!
//! [`render_html`] turns a run (and optionally base runs) into one
//! self-contained XHTML file: inline CSS, inline SVG charts (plotters' SVG
//! backend), no script, images linked by the relative paths the results
//! hold, so it opens from the run folder without a server. Sections:
//!
//! | section | reads |
//! |---|---|
//! | header | `header.device`, `header.validation`, `header.host`, `header.vkgate_*`, verdict counts |
//! | Table 1 (FPS, CPU) | `timings.samples.frame_ms`, `timings.samples.gpu_ms` / `timings.gpu_ms`, `timings.cpu_utilisation` |
//! | Table 2 (threads) | `timings.samples.record_ms` / `timings.record_ms`, `timings.samples.frame_ms`, `timings.threads[]` |
//! | speed against accuracy | `metrics.ground_truth_flip_mean` (else `metrics.ground_truth_rmse`), GPU / frame time, `notes` |
//! | pass configurations | GPU / frame time, `timings.gpu_segments`, `attachment_bytes` |
//! | stability | `timings.samples.*` |
//! | failures | `verdict`, `outcome`, `expected`, `attempts`, `message`, `metrics`, `images` |
//! | comparison | [`compare_with_bases`] |
//!
//! Everything is sorted, so the same results give the same bytes.

pub mod calibration;
pub mod charts;
mod comparison;
pub mod failures;
pub mod names;
mod table2;
use comparison::write_comparison;
use table2::write_table2;

#[cfg(test)]
mod tests;

pub use crate::measure::timing_compare::{
    compare_with_bases, comparison_markdown, metric_samples, CaseDelta, CompareOptions, Comparison,
    HeaderMismatch, NotComparable,
};
pub use names::CaseName;

use crate::measure::timing_compare::{change, num3};
use crate::stats::{self, Moved, Summary};
use charts::{Line, Point, Span};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use vkgate_schema::{CaseResult, Results, VERDICTS};

/// The accuracy metrics of the speed-against-accuracy section, preferred
/// first: a case's error against a ground-truth image.
pub const ACCURACY_METRICS: [&str; 2] = ["ground_truth_flip_mean", "ground_truth_rmse"];

/// How to build the report.
#[derive(Clone, Debug, PartialEq)]
pub struct ReportOptions {
    /// A timing whose coefficient of variation is above this is flagged
    /// "too noisy to gate" (0.05 = 5 %).
    pub noisy_cv: f64,
    /// How the comparison with base runs is made. The report always
    /// compares (header differences are shown as warnings); the gate's
    /// refusal is [`compare_with_bases`]'s.
    pub compare: CompareOptions,
    /// The page title; `vkgate report` when `None`.
    pub title: Option<String>,
    /// A calibration to show (`vkgate report --calibration FILE`).
    pub calibration: Option<crate::measure::calibrate::analysis::Calibration>,
    /// What the comparison with the base runs found: part of the verdict
    /// the banner states, as the exit status does.
    pub against: Option<crate::gate::judge::AgainstBases>,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            noisy_cv: 0.05,
            compare: CompareOptions::default(),
            title: None,
            calibration: None,
            against: None,
        }
    }
}

/// Escapes text for XHTML content and attribute values. Characters that
/// XML 1.0 forbids (most C0 controls) become U+FFFD.
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

fn ms(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.2}"),
        _ => "n/a".to_owned(),
    }
}

fn opt_num(x: Option<f64>, digits: usize) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        _ => "n/a".to_owned(),
    }
}

fn mib(bytes: u64) -> String {
    format!("{:.2}", bytes as f64 / (1024.0 * 1024.0))
}

/// The median of one metric of a case (see [`metric_samples`]).
fn case_median(c: &CaseResult, metric: &str) -> Option<f64> {
    stats::median(&metric_samples(c, metric))
}

/// GPU time when measured, else frame time: (value, which).
fn case_time(c: &CaseResult) -> Option<(f64, &'static str)> {
    case_median(c, "gpu_ms")
        .map(|v| (v, "GPU"))
        .or_else(|| case_median(c, "frame_ms").map(|v| (v, "frame")))
}

fn median_of(values: impl Iterator<Item = f64>) -> Option<f64> {
    let v: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    stats::median(&v)
}

/// The order of the pass configurations (the README's table), unknown ones after.
fn pass_rank(p: &str) -> usize {
    const ORDER: [&str; 7] = [
        "baseline",
        "load",
        "tiled",
        "dont-care",
        "two-pass",
        "subpass",
        "dynamic",
    ];
    ORDER.iter().position(|o| *o == p).unwrap_or(ORDER.len())
}

pub(crate) const CSS: &str = "
body{font-family:system-ui,sans-serif;margin:1.5em auto;max-width:1200px;padding:0 1em;color:#222}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.6em 0}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}
td.n{text-align:right;font-variant-numeric:tabular-nums}
th{background:#f4f4f4}
code,pre{font-family:ui-monospace,monospace;font-size:.9em}
pre{background:#f8f8f8;padding:.5em;white-space:pre-wrap}
.bad{color:#b00020;font-weight:bold}.good{color:#1b7f1b;font-weight:bold}
.banner{font-size:1.3em;padding:.5em .8em;border:2px solid currentColor;border-radius:4px}
.warn{color:#8a5a00}.muted{color:#777}
.imgs img{max-width:32%;margin-right:1%;border:1px solid #ccc;image-rendering:pixelated}
svg.chart{display:block;margin:.5em 0;max-width:100%;height:auto}
nav a{margin-right:1em}
.figs{display:flex;gap:12px;flex-wrap:wrap}
figure{margin:0;width:260px}
figure img{width:256px;border:1px solid #ccc;image-rendering:pixelated}
figcaption{font-size:.85em;color:#444}
pre.cmd{white-space:pre-wrap;word-break:break-all;background:#f4f4f4;padding:.4em}
section.group{border-top:1px solid #ddd;margin-top:.8em}
";

/// Renders `report.html` for `run`, compared with `bases` when there are
/// any. Never fails: missing data gives "n/a" or a sentence saying so.
pub fn render_html(run: &Results, bases: &[Results], opts: &ReportOptions) -> String {
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = write_html(&mut out, run, bases, opts);
    out
}

fn write_html(
    out: &mut String,
    run: &Results,
    bases: &[Results],
    opts: &ReportOptions,
) -> std::fmt::Result {
    let title = opts.title.clone().unwrap_or_else(|| "vkgate report".into());
    writeln!(out, "<!DOCTYPE html>")?;
    writeln!(
        out,
        "<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">"
    )?;
    writeln!(out, "<head>")?;
    writeln!(out, "<meta charset=\"utf-8\" />")?;
    writeln!(out, "<title>{}</title>", esc(&title))?;
    writeln!(out, "<style>{CSS}</style>")?;
    writeln!(out, "</head>")?;
    writeln!(out, "<body>")?;
    writeln!(out, "<h1>{}</h1>", esc(&title))?;
    // The verdict, then why (failures, changes against the bases), then
    // how fast: a failing run's first screen shows what failed.
    write_verdict_banner(out, run, opts.against.as_ref())?;
    write_device_line(out, run)?;
    writeln!(
        out,
        "<nav><a href=\"#failures\">Failures</a><a href=\"#comparison\">Comparison</a>\
         <a href=\"#run\">Run</a><a href=\"#table1\">Table 1</a><a href=\"#table2\">Table 2</a>\
         <a href=\"#accuracy\">Speed against accuracy</a><a href=\"#passes\">Pass configurations</a>\
         <a href=\"#stability\">Stability</a>{}</nav>",
        if opts.calibration.is_some() {
            "<a href=\"#calibration\">Calibration</a>"
        } else {
            ""
        }
    )?;
    failures::write(out, run)?;
    write_comparison(out, run, bases, opts)?;
    write_header(out, run)?;
    write_performance_caveat(out, run)?;
    write_table1(out, run, bases)?;
    write_table2(out, run)?;
    write_accuracy(out, run, bases)?;
    write_passes(out, run)?;
    write_stability(out, run, opts)?;
    if let Some(cal) = &opts.calibration {
        out.push_str(&calibration::section(cal));
    }
    writeln!(out, "</body>")?;
    writeln!(out, "</html>")
}

/// The gate's answer first: passed or failed, with the counts of N.
fn write_verdict_banner(
    out: &mut String,
    run: &Results,
    against: Option<&crate::gate::judge::AgainstBases>,
) -> std::fmt::Result {
    use vkgate_schema::Verdict;
    let c = run.counts();
    let verdict = crate::gate::judge::RunVerdict::of(run, against);
    let failed = !verdict.passed();
    let planned = run.header.planned_cases.unwrap_or(c.total).max(c.total);
    let judged = c.total - c.verdict(Verdict::Skip);
    let mut parts = vec![format!(
        "{} of {judged} run cases passed or matched their expectations",
        judged - c.verdict(Verdict::Regression) - c.verdict(Verdict::UnexpectedPass)
    )];
    for (v, label) in [
        (Verdict::Regression, "regressions"),
        (Verdict::UnexpectedPass, "unexpected passes"),
        (Verdict::ExpectedFail, "expected failures"),
        (Verdict::Flake, "flakes"),
        (Verdict::Skip, "skipped"),
    ] {
        let n = c.verdict(v);
        if n > 0 {
            parts.push(format!("{n} {label}"));
        }
    }
    if run.partial {
        parts.push(format!(
            "incomplete: {} of {planned} planned cases",
            c.total
        ));
    }
    // What the comparison with the base runs adds to the verdict.
    parts.extend(verdict.against.iter().cloned());
    writeln!(
        out,
        "<p class=\"banner {}\"><strong>{}</strong>: {}</p>",
        if failed { "bad" } else { "good" },
        if failed { "FAILED" } else { "PASSED" },
        esc(&parts.join(", "))
    )
}

/// One line under the banner: what ran, on what.
fn write_device_line(out: &mut String, run: &Results) -> std::fmt::Result {
    let h = &run.header;
    writeln!(
        out,
        "<p class=\"muted\">{}{} · {} {} · {} · suite <code>{}</code> · started {}</p>",
        h.target_profile
            .as_deref()
            .map(|t| format!("as target {} on ", esc(t)))
            .unwrap_or_default(),
        esc(&h.device.name),
        esc(&h.device.driver),
        esc(&h.device.driver_version),
        esc(&h.validation.describe()),
        esc(&h.suite),
        esc(&h.started_at)
    )
}

/// Timings taken with validation on, or with cases running side by side,
/// are not the device's: say so above every performance table.
fn write_performance_caveat(out: &mut String, run: &Results) -> std::fmt::Result {
    let h = &run.header;
    let mut why = vec![];
    if h.validation.enabled {
        why.push("with the validation layers on, which slow recording and submission".to_string());
    }
    if h.jobs > 1 {
        why.push(format!(
            "with {} cases running at once, which share the CPU and the device",
            h.jobs
        ));
    }
    if why.is_empty() {
        return Ok(());
    }
    writeln!(
        out,
        "<p class=\"warn\"><strong>Performance below was measured {}</strong>: compare it only \
         with runs made the same way; for the device's own numbers use <code>vkgate bench</code> \
         or <code>run --no-validation --jobs 1</code>.</p>",
        esc(&why.join(" and "))
    )
}

fn write_header(out: &mut String, run: &Results) -> std::fmt::Result {
    let h = &run.header;
    let d = &h.device;
    let row = |out: &mut String, k: &str, v: &str| {
        writeln!(out, "<tr><th>{k}</th><td>{}</td></tr>", esc(v))
    };
    writeln!(out, "<h2 id=\"run\">Run</h2>")?;
    if run.partial {
        writeln!(
            out,
            "<p class=\"bad\">Partial run: rebuilt from results.jsonl; cases may be missing.</p>"
        )?;
    }
    writeln!(out, "<table>")?;
    row(out, "device", &format!("{} ({})", d.name, d.device_type))?;
    row(out, "device UUID", &d.uuid)?;
    row(out, "driver", &format!("{} {}", d.driver, d.driver_version))?;
    row(out, "Vulkan", &d.api_version)?;
    row(out, "validation", &h.validation.describe())?;
    row(
        out,
        "CPU",
        &format!("{} ({} cores, {})", h.host.cpu, h.host.cores, h.host.os),
    )?;
    if !h.host.cpu_features.is_empty() {
        // What a CPU implementation's pictures can follow (see bless).
        row(out, "CPU vector features", &h.host.cpu_features)?;
    }
    row(
        out,
        "vkgate",
        &format!(
            "{} ({})",
            h.vkgate_version,
            h.vkgate_commit.as_deref().unwrap_or("commit unknown")
        ),
    )?;
    row(out, "suite", &h.suite)?;
    if !h.filters.is_empty() {
        row(out, "filters", &h.filters.join(" "))?;
    }
    row(out, "started", &h.started_at)?;
    if run.wall_ms > 0.0 && run.wall_ms.is_finite() {
        row(out, "wall time", &format!("{:.1} s", run.wall_ms / 1000.0))?;
    }
    writeln!(out, "</table>")?;
    let counts = run.counts();
    writeln!(out, "<table><tr><th>cases</th>")?;
    for v in VERDICTS {
        writeln!(out, "<th>{}</th>", v.name())?;
    }
    writeln!(out, "</tr><tr><td class=\"n\">{}</td>", counts.total)?;
    for v in VERDICTS {
        let n = counts.verdict(v);
        let class = if n > 0 && v.is_regression(h.flaky_is_failure) {
            "n bad"
        } else {
            "n"
        };
        writeln!(out, "<td class=\"{class}\">{n}</td>")?;
    }
    writeln!(out, "</tr></table>")
}

/// The runs a table lists: this run, then each base.
fn labelled<'a>(run: &'a Results, bases: &'a [Results]) -> Vec<(String, &'a Results)> {
    let mut v = vec![("this run".to_owned(), run)];
    v.extend(
        bases
            .iter()
            .enumerate()
            .map(|(i, b)| (format!("base {}", i + 1), b)),
    );
    v
}

fn write_table1(out: &mut String, run: &Results, bases: &[Results]) -> std::fmt::Result {
    writeln!(
        out,
        "<h2 id=\"table1\">Table 1: frame rate and CPU usage per device</h2>"
    )?;
    writeln!(
        out,
        "<p>As Table 1 of the paper vkgate started from (average FPS per platform). Per resolution: FPS is 1000 / the median over the cases \
         of each case's median frame time (and of its GPU time, where timestamps exist); CPU \
         usage is the median process CPU time over wall time while rendering (1.00 = one core \
         busy).</p>"
    )?;
    writeln!(
        out,
        "<table><tr><th>run</th><th>target</th><th>device</th><th>driver</th><th>CPU</th><th>resolution</th>\
         <th>cases</th><th>FPS (frame)</th><th>FPS (GPU)</th><th>CPU usage</th></tr>"
    )?;
    for (label, r) in labelled(run, bases) {
        let h = &r.header;
        // Names without a resolution last.
        let mut by_res: BTreeMap<(bool, String), Vec<&CaseResult>> = BTreeMap::new();
        for c in &r.cases {
            let res = CaseName::of(c).res;
            by_res.entry((res.is_empty(), res)).or_default().push(c);
        }
        if by_res.is_empty() {
            by_res.insert((true, String::new()), Vec::new());
        }
        for ((_, res), cases) in by_res {
            let frame = median_of(cases.iter().filter_map(|c| case_median(c, "frame_ms")));
            let gpu = median_of(cases.iter().filter_map(|c| case_median(c, "gpu_ms")));
            let cpu = median_of(
                cases
                    .iter()
                    .filter_map(|c| c.timings.as_ref().and_then(|t| t.cpu_utilisation)),
            );
            let fps = |t: Option<f64>| opt_num(t.filter(|t| *t > 0.0).map(|t| 1000.0 / t), 1);
            let cpu_text = match cpu {
                Some(u) if u.is_finite() && h.host.cores > 0 => format!(
                    "{u:.2} cores ({:.1} % of {})",
                    u / f64::from(h.host.cores) * 100.0,
                    h.host.cores
                ),
                Some(u) if u.is_finite() => format!("{u:.2} cores"),
                _ => "n/a".to_owned(),
            };
            writeln!(
                out,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"n\">{}</td>\
                 <td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td></tr>",
                esc(&label),
                // The profile's name only: its file is in the run details.
                esc(h
                    .target_profile
                    .as_deref()
                    .map_or("the device itself", |t| t.split(" (").next().unwrap_or(t))),
                esc(&h.device.name),
                esc(&format!("{} {}", h.device.driver, h.device.driver_version)),
                esc(&h.host.cpu),
                esc(if res.is_empty() { "n/a" } else { &res }),
                cases.len(),
                fps(frame),
                fps(gpu),
                esc(&cpu_text)
            )?;
        }
    }
    writeln!(out, "</table>")
}

/// One row of Table 2.
struct ThreadRow<'a> {
    threads: u32,
    case: &'a CaseResult,
    record: Option<f64>,
    frame: Option<f64>,
}

/// Marks the points no other point beats in both time and error.
fn pareto(points: &mut [Point]) {
    let coords: Vec<(f64, f64)> = points.iter().map(|p| (p.x, p.y)).collect();
    for p in points.iter_mut() {
        p.on_front = !coords
            .iter()
            .any(|&(x, y)| x <= p.x && y <= p.y && (x < p.x || y < p.y));
    }
}

/// Knob labels that the notes add: render scale and filter, leniently.
fn note_knobs(c: &CaseResult) -> Vec<String> {
    c.notes
        .iter()
        .filter(|n| {
            let l = n.to_ascii_lowercase();
            l.contains("scale") || l.contains("filter")
        })
        .map(|n| {
            let s: String = n.chars().take(40).collect();
            if s.len() < n.len() {
                format!("{s}…")
            } else {
                s
            }
        })
        .collect()
}

/// An accuracy metric in words, for axes and headings.
fn metric_words(metric: &str) -> &'static str {
    match metric {
        "ground_truth_flip_mean" => "mean FLIP error against the ground truth",
        "ground_truth_rmse" => "RMS error against the ground truth",
        _ => "error against the ground truth",
    }
}

fn write_accuracy(out: &mut String, run: &Results, bases: &[Results]) -> std::fmt::Result {
    writeln!(out, "<h2 id=\"accuracy\">Speed against accuracy</h2>")?;
    writeln!(
        out,
        "<p>Each case's error against a ground-truth image (mean FLIP error, \
         else RMS error) against its median GPU time (frame time where the \
         device has no timestamps). Lower is better on both axes; the Pareto front (no other \
         configuration is both faster and more accurate) is in red.</p>"
    )?;
    // Each device once: the first run that used it.
    let mut seen = BTreeSet::new();
    let mut any = false;
    for (label, r) in labelled(run, bases) {
        let d = &r.header.device;
        if !seen.insert((d.uuid.clone(), d.name.clone(), d.driver_version.clone())) {
            continue;
        }
        let mut by_fixture: BTreeMap<String, Vec<&CaseResult>> = BTreeMap::new();
        for c in &r.cases {
            by_fixture
                .entry(CaseName::of(c).fixture)
                .or_default()
                .push(c);
        }
        for (fixture, cases) in by_fixture {
            let Some(metric) = ACCURACY_METRICS.iter().find(|m| {
                cases
                    .iter()
                    .any(|c| c.metrics.get(**m).is_some_and(|v| v.is_finite()))
            }) else {
                continue;
            };
            let mut points = Vec::new();
            let mut which = BTreeSet::new();
            let mut names = Vec::new();
            for c in &cases {
                let (Some(&err), Some((t, w))) = (c.metrics.get(*metric), case_time(c)) else {
                    continue;
                };
                if !err.is_finite() || !t.is_finite() {
                    continue;
                }
                which.insert(w);
                let parsed = CaseName::of(c);
                let mut label = parsed.knob_label();
                if let Some(t) = parsed.threads {
                    label.push_str(&format!(" threads-{t}"));
                }
                for k in note_knobs(c) {
                    label.push(' ');
                    label.push_str(&k);
                }
                points.push(Point {
                    x: t,
                    y: err,
                    label,
                    on_front: false,
                });
                names.push(c.name.clone());
            }
            if points.is_empty() {
                continue;
            }
            any = true;
            pareto(&mut points);
            let time_kind = if which.len() == 1 && which.contains("GPU") {
                "GPU"
            } else if which.contains("GPU") {
                "GPU or frame"
            } else {
                "frame"
            };
            writeln!(
                out,
                "<h3><code>{}</code> on {} ({})</h3>",
                esc(&fixture),
                esc(&d.describe()),
                esc(&label)
            )?;
            let mut order: Vec<usize> = (0..points.len()).collect();
            order.sort_by(|&a, &b| {
                points[a]
                    .x
                    .total_cmp(&points[b].x)
                    .then(points[a].y.total_cmp(&points[b].y))
                    .then(names[a].cmp(&names[b]))
            });
            // The chart marks points by their row number in the table below:
            // knob labels overlapped where points crowd.
            let knobs: Vec<String> = points.iter().map(|p| p.label.clone()).collect();
            for (row, &i) in order.iter().enumerate() {
                points[i].label = (row + 1).to_string();
            }
            let axis = metric_words(metric);
            let chart = charts::scatter(
                &format!("{fixture}: {axis} against {time_kind} time"),
                &format!("{time_kind} time (ms)"),
                axis,
                &points,
            );
            writeln!(out, "{chart}")?;
            writeln!(
                out,
                "<table><tr><th>#</th><th>case</th><th>knobs</th><th>time ms</th><th>{}</th><th>Pareto</th></tr>",
                esc(axis)
            )?;
            for (row, &i) in order.iter().enumerate() {
                let p = &points[i];
                writeln!(
                    out,
                    "<tr><td class=\"n\">{}</td><td><code>{}</code></td><td>{}</td><td class=\"n\">{:.3}</td>\
                     <td class=\"n\">{:.5}</td><td>{}</td></tr>",
                    row + 1,
                    esc(&names[i]),
                    esc(&knobs[i]),
                    p.x,
                    p.y,
                    if p.on_front { "front" } else { "" }
                )?;
            }
            writeln!(out, "</table>")?;
        }
    }
    if !any {
        writeln!(
            out,
            "<p class=\"muted\">No ground-truth error measured in this run.</p>"
        )?;
    }
    Ok(())
}

/// One pass configuration of a group.
struct PassRow {
    pass: String,
    gpu: Option<f64>,
    frame: Option<f64>,
    segments: BTreeMap<String, f64>,
    bytes: Option<(u64, u64)>,
    cases: usize,
}

fn write_passes(out: &mut String, run: &Results) -> std::fmt::Result {
    writeln!(
        out,
        "<h2 id=\"passes\">GPU time per pass configuration</h2>"
    )?;
    writeln!(
        out,
        "<p>For each fixture, view, resolution and MSAA level: the median over thread counts of \
         each case's median GPU time (and frame time), its GPU segments, and the bytes the \
         attachments load from and store to memory per frame (from the load/store model).</p>"
    )?;
    let mut groups: BTreeMap<String, BTreeMap<String, Vec<&CaseResult>>> = BTreeMap::new();
    for c in &run.cases {
        let n = CaseName::of(c);
        if let Some(p) = &n.pass {
            groups
                .entry(n.without_threads_and_pass())
                .or_default()
                .entry(p.clone())
                .or_default()
                .push(c);
        }
    }
    if groups.is_empty() {
        return writeln!(
            out,
            "<p class=\"muted\">No case names a pass configuration.</p>"
        );
    }
    for (group, passes) in &groups {
        let mut rows: Vec<PassRow> = passes
            .iter()
            .map(|(pass, cases)| {
                let mut seg: BTreeMap<String, Vec<f64>> = BTreeMap::new();
                for c in cases {
                    if let Some(t) = &c.timings {
                        for (k, v) in &t.gpu_segments {
                            seg.entry(k.clone()).or_default().push(*v);
                        }
                    }
                }
                PassRow {
                    pass: pass.clone(),
                    gpu: median_of(cases.iter().filter_map(|c| case_median(c, "gpu_ms"))),
                    frame: median_of(cases.iter().filter_map(|c| case_median(c, "frame_ms"))),
                    segments: seg
                        .into_iter()
                        .filter_map(|(k, v)| median_of(v.into_iter()).map(|m| (k, m)))
                        .collect(),
                    bytes: cases
                        .iter()
                        .find_map(|c| c.attachment_bytes.map(|b| (b.loaded, b.stored))),
                    cases: cases.len(),
                }
            })
            .collect();
        rows.sort_by(|a, b| {
            pass_rank(&a.pass)
                .cmp(&pass_rank(&b.pass))
                .then_with(|| a.pass.cmp(&b.pass))
        });
        writeln!(out, "<h3><code>{}</code></h3>", esc(group))?;
        writeln!(
            out,
            "<table><tr><th>pass</th><th>cases</th><th>GPU ms</th><th>frame ms</th>\
             <th>GPU segments ms</th><th>MiB loaded</th><th>MiB stored</th></tr>"
        )?;
        for r in &rows {
            let segs = r
                .segments
                .iter()
                .map(|(k, v)| format!("{k} {v:.3}"))
                .collect::<Vec<_>>()
                .join(", ");
            let (l, s) = match r.bytes {
                Some((l, s)) => (mib(l), mib(s)),
                None => ("n/a".into(), "n/a".into()),
            };
            writeln!(
                out,
                "<tr><td><code>{}</code></td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
                 <td class=\"n\">{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
                esc(&r.pass),
                r.cases,
                ms(r.gpu),
                ms(r.frame),
                esc(if segs.is_empty() { "n/a" } else { &segs }),
                l,
                s
            )?;
        }
        writeln!(out, "</table>")?;
        let use_gpu = rows.iter().any(|r| r.gpu.is_some());
        let bars: Vec<(String, f64)> = rows
            .iter()
            .filter_map(|r| {
                let v = if use_gpu { r.gpu } else { r.frame };
                v.filter(|v| v.is_finite()).map(|v| (r.pass.clone(), v))
            })
            .collect();
        if bars.is_empty() {
            writeln!(
                out,
                "<p class=\"muted\">No GPU or frame times to chart.</p>"
            )?;
        } else {
            let what = if use_gpu { "GPU" } else { "frame" };
            let chart = charts::bars(
                &format!("{what} time per pass configuration: {group}"),
                &format!("{what} ms"),
                &bars,
            );
            writeln!(out, "{chart}")?;
        }
    }
    Ok(())
}

fn write_stability(out: &mut String, run: &Results, opts: &ReportOptions) -> std::fmt::Result {
    writeln!(out, "<h2 id=\"stability\">Stability</h2>")?;
    let limit = opts.noisy_cv;
    let mut rows = Vec::new();
    for c in &run.cases {
        let Some(s) = c.timings.as_ref().and_then(|t| t.samples.as_ref()) else {
            continue;
        };
        for (metric, v) in [
            ("gpu_ms", &s.gpu_ms),
            ("frame_ms", &s.frame_ms),
            ("record_ms", &s.record_ms),
        ] {
            if let Some(sum) = Summary::of(v).filter(|s| s.n >= 2) {
                let noisy = sum.cv.is_some_and(|cv| !cv.is_finite() || cv > limit);
                rows.push((noisy, c.name.as_str(), metric, sum));
            }
        }
    }
    if rows.is_empty() {
        return writeln!(
            out,
            "<p class=\"muted\">No repeated samples (run with --repeat K to measure noise).</p>"
        );
    }
    rows.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(b.1)).then(a.2.cmp(b.2)));
    let noisy = rows.iter().filter(|r| r.0).count();
    writeln!(
        out,
        "<p>Coefficient of variation (stddev / mean) of each timing's samples; above {:.1} % a \
         timing is too noisy to gate. {} of {} timings are.</p>",
        limit * 100.0,
        noisy,
        rows.len()
    )?;
    writeln!(
        out,
        "<table><tr><th>case</th><th>metric</th><th>n</th><th>median</th><th>p95</th>\
         <th>min</th><th>max</th><th>CV</th><th></th></tr>"
    )?;
    for (is_noisy, name, metric, s) in rows {
        writeln!(
            out,
            "<tr><td><code>{}</code></td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{:.3}</td>\
             <td class=\"n\">{:.3}</td><td class=\"n\">{:.3}</td><td class=\"n\">{:.3}</td>\
             <td class=\"n\">{}</td><td>{}</td></tr>",
            esc(name),
            metric,
            s.n,
            s.median,
            s.p95,
            s.min,
            s.max,
            s.cv.map_or("n/a".to_owned(), |cv| format!("{:.1} %", cv * 100.0)),
            if is_noisy {
                "<span class=\"warn\">too noisy to gate</span>"
            } else {
                ""
            }
        )?;
    }
    writeln!(out, "</table>")
}
