//! Table 2 of report.html: recording against threads, with its timeline and
//! speedup charts.

use super::*;
use crate::measure::bench::Row;

/// Whether the row's frame had at least one chunk for each of its threads
/// (a case without per-thread timings has nothing to chart either). A
/// frame may be recorded by fewer threads than it was given (the pool does
/// not wait for a thread that comes after every piece is claimed); that is
/// part of what the speedup measures, not a reason to leave it out.
fn enough_chunks(r: &Row) -> bool {
    !r.spans.is_empty() && r.spans.iter().map(|s| s.chunks).sum::<u32>() >= r.threads
}

/// The timeline's rows (a thread each, in the order they first appear,
/// labelled with its chunk count) and its bars (a piece each).
fn thread_rows(spans: &[vkgate_schema::ThreadSpan]) -> (Vec<String>, Vec<Span>) {
    let mut order: Vec<&str> = vec![];
    let mut chunks: Vec<u32> = vec![];
    let bars = spans
        .iter()
        .map(|s| {
            let row = order
                .iter()
                .position(|t| *t == s.thread)
                .unwrap_or_else(|| {
                    order.push(&s.thread);
                    chunks.push(0);
                    order.len() - 1
                });
            chunks[row] += s.chunks;
            Span {
                row,
                start: s.start_ms,
                end: s.end_ms,
            }
        })
        .collect();
    let rows = chunks
        .iter()
        .enumerate()
        .map(|(i, n)| format!("T{i} ({n} ch)"))
        .collect();
    (rows, bars)
}

pub(super) fn write_table2(out: &mut String, run: &Results) -> std::fmt::Result {
    writeln!(
        out,
        "<h2 id=\"table2\">Table 2: recording against threads</h2>"
    )?;
    writeln!(
        out,
        "<p>As Table 2 of the paper vkgate started from (render time at 1–4 recording threads): for each configuration run at several thread counts, \
         the median record time (all secondaries and the primary) and frame time; speedup \
         t<sub>1</sub>/t<sub>n</sub>, parallel efficiency speedup/n, and the Karp–Flatt serial \
         fraction (1/S − 1/n)/(1 − 1/n), all from record time.</p>"
    )?;
    // One model with table2.md: the rows and their figures, from the
    // cases' keys (`crate::measure::bench`).
    let rows = crate::measure::bench::table_rows(run);
    let mut groups = crate::measure::bench::groups(&rows);
    groups.retain(|g| g.rows.len() >= 2);
    if groups.is_empty() {
        return writeln!(
            out,
            "<p class=\"muted\">No configuration ran at more than one thread count.</p>"
        );
    }
    // A speedup means something only where every thread could have work: a
    // mesh of fewer chunks than threads leaves threads idle, and its
    // "speedup" measures dispatch, not recording.
    let total = groups.len();
    groups.retain(|g| g.rows.iter().all(|(r, _)| enough_chunks(r)));
    if groups.len() < total {
        writeln!(
            out,
            "<p class=\"muted\">{} of {total} configurations are left out: at some thread count \
             the mesh has fewer chunks than threads, so their speedup would measure dispatch, \
             not recording.</p>",
            total - groups.len()
        )?;
    }
    let known = |v: f64| (v.is_finite() && v > 0.0).then_some(v);
    for g in &groups {
        writeln!(out, "<h3><code>{}</code></h3>", esc(g.config))?;
        let base_threads = g.base_threads();
        if base_threads != 1 {
            writeln!(
                out,
                "<p class=\"warn\">No 1-thread case: speedups are relative to {base_threads} threads, \
                 efficiency is scaled to it, and the serial fraction is not computed.</p>"
            )?;
        }
        writeln!(
            out,
            "<table><tr><th>threads</th><th>recorded by</th><th>record ms</th><th>frame ms</th>\
             <th>speedup</th><th>efficiency</th><th>serial fraction</th><th>frame speedup</th></tr>"
        )?;
        let mut record_pts = Vec::new();
        let mut frame_pts = Vec::new();
        for (r, f) in &g.rows {
            if let Some(s) = f.speedup.filter(|s| s.is_finite()) {
                record_pts.push((f64::from(r.threads), s));
            }
            if let Some(s) = f.frame_speedup.filter(|s| s.is_finite()) {
                frame_pts.push((f64::from(r.threads), s));
            }
            let v = r.recording_threads;
            writeln!(
                out,
                "<tr><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
                 <td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
                 <td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
                r.threads,
                if v <= 0.0 {
                    "n/a".into()
                } else if v.fract() == 0.0 {
                    format!("{v:.0}")
                } else {
                    format!("{v:.1}")
                },
                ms(known(r.record_ms)),
                ms(known(r.frame_ms)),
                opt_num(f.speedup, 2),
                opt_num(f.efficiency, 2),
                opt_num(f.serial_fraction, 3),
                opt_num(f.frame_speedup, 2)
            )?;
        }
        writeln!(out, "</table>")?;
        let mut lines = Vec::new();
        if !record_pts.is_empty() {
            lines.push(Line {
                label: "record".into(),
                points: record_pts,
            });
        }
        if !frame_pts.is_empty() {
            lines.push(Line {
                label: "frame".into(),
                points: frame_pts,
            });
        }
        if lines.is_empty() {
            writeln!(
                out,
                "<p class=\"muted\">No record or frame times to chart.</p>"
            )?;
        } else {
            let chart = charts::line_chart(
                &format!("speedup against threads: {}", g.config),
                "recording threads",
                "speedup over the fewest threads",
                &lines,
                Some(f64::from(base_threads)),
            );
            writeln!(out, "{chart}")?;
        }
        // The recording timeline of the largest thread count.
        if let Some((last, _)) = g.rows.last() {
            let (rows, spans) = thread_rows(&last.spans);
            if spans.is_empty() {
                writeln!(
                    out,
                    "<p class=\"muted\">No per-thread spans recorded at {} threads.</p>",
                    last.threads
                )?;
            } else {
                let chart = charts::gantt(
                    &format!(
                        "recording threads at {} threads ({} pieces)",
                        last.threads,
                        spans.len()
                    ),
                    &rows,
                    &spans,
                );
                writeln!(out, "{chart}")?;
            }
        }
    }
    Ok(())
}
