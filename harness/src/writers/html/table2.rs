//! Table 2 of report.html: recording against threads, with its timeline and
//! speedup charts.

use super::*;

/// Whether the case's frame had at least one chunk for each of its
/// `threads` (a case without per-thread timings has nothing to chart
/// either). A frame may be recorded by fewer threads than it was given
/// (the pool does not wait for a thread that comes after every piece is
/// claimed); that is part of what the speedup measures, not a reason to
/// leave it out.
fn enough_chunks(c: &CaseResult, threads: u32) -> bool {
    c.timings.as_ref().is_some_and(|t| {
        !t.threads.is_empty() && t.threads.iter().map(|s| s.chunks).sum::<u32>() >= threads
    })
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
    let mut groups: BTreeMap<String, BTreeMap<u32, &CaseResult>> = BTreeMap::new();
    for c in &run.cases {
        let n = CaseName::of(c);
        if let Some(t) = n.threads {
            groups
                .entry(n.without_threads())
                .or_default()
                .entry(t)
                .or_insert(c);
        }
    }
    groups.retain(|_, g| g.len() >= 2);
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
    groups.retain(|_, g| g.iter().all(|(&t, c)| enough_chunks(c, t)));
    if groups.len() < total {
        writeln!(
            out,
            "<p class=\"muted\">{} of {total} configurations are left out: at some thread count \
             the mesh has fewer chunks than threads, so their speedup would measure dispatch, \
             not recording.</p>",
            total - groups.len()
        )?;
    }
    for (group, cases) in &groups {
        let rows: Vec<ThreadRow<'_>> = cases
            .iter()
            .map(|(&threads, c)| ThreadRow {
                threads,
                case: c,
                record: case_median(c, "record_ms"),
                frame: case_median(c, "frame_ms"),
            })
            .collect();
        writeln!(out, "<h3><code>{}</code></h3>", esc(group))?;
        let base = &rows[0];
        if base.threads != 1 {
            writeln!(
                out,
                "<p class=\"warn\">No 1-thread case: speedups are relative to {} threads, \
                 efficiency is scaled to it, and the serial fraction is not computed.</p>",
                base.threads
            )?;
        }
        writeln!(
            out,
            "<table><tr><th>threads</th><th>recorded by</th><th>record ms</th><th>frame ms</th>\
             <th>speedup</th><th>efficiency</th><th>serial fraction</th><th>frame speedup</th></tr>"
        )?;
        let mut record_pts = Vec::new();
        let mut frame_pts = Vec::new();
        for r in &rows {
            let s = match (base.record, r.record) {
                (Some(b), Some(t)) if t > 0.0 => Some(stats::speedup(b, t)),
                _ => None,
            };
            let fs = match (base.frame, r.frame) {
                (Some(b), Some(t)) if t > 0.0 => Some(stats::speedup(b, t)),
                _ => None,
            };
            let eff = s.map(|s| s * f64::from(base.threads) / f64::from(r.threads.max(1)));
            let kf = if base.threads == 1 {
                s.and_then(|s| stats::amdahl_serial_fraction(s, r.threads))
            } else {
                None
            };
            if let Some(s) = s.filter(|s| s.is_finite()) {
                record_pts.push((f64::from(r.threads), s));
            }
            if let Some(s) = fs.filter(|s| s.is_finite()) {
                frame_pts.push((f64::from(r.threads), s));
            }
            writeln!(
                out,
                "<tr><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
                 <td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
                 <td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
                r.threads,
                r.case
                    .timings
                    .as_ref()
                    .and_then(crate::measure::bench::recording_threads)
                    .map_or("n/a".into(), |v| if v.fract() == 0.0 {
                        format!("{v:.0}")
                    } else {
                        format!("{v:.1}")
                    }),
                ms(r.record),
                ms(r.frame),
                opt_num(s, 2),
                opt_num(eff, 2),
                opt_num(kf, 3),
                opt_num(fs, 2)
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
                &format!("speedup against threads: {group}"),
                "recording threads",
                "speedup over the fewest threads",
                &lines,
                Some(f64::from(base.threads)),
            );
            writeln!(out, "{chart}")?;
        }
        // The recording timeline of the largest thread count.
        if let Some(last) = rows.last() {
            let (rows, spans) = last
                .case
                .timings
                .as_ref()
                .map(|t| thread_rows(&t.threads))
                .unwrap_or_default();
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
