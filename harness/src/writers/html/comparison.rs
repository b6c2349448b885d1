//! The comparison with base runs in report.html: outcome changes, changed
//! references, and timings against the bases.

use super::*;

/// Which cases newly fail, were fixed, are new or are gone.
fn write_outcome_changes(
    out: &mut String,
    d: &crate::writers::outcome_diff::OutcomeDiff,
    bases: usize,
) -> std::fmt::Result {
    writeln!(
        out,
        "<p class=\"{}\">Outcomes against {bases} base run{}: {} newly failing, {} fixed, \
         {} new, {} removed.</p>",
        if d.is_regression() { "bad" } else { "good" },
        if bases == 1 { "" } else { "s" },
        d.newly_failing.len(),
        d.fixed.len(),
        d.new_cases.len(),
        d.removed_cases.len()
    )?;
    for (title, class, list) in [
        ("Newly failing", "bad", &d.newly_failing),
        ("Fixed", "good", &d.fixed),
        ("New cases", "", &d.new_cases),
        ("Removed cases", "", &d.removed_cases),
    ] {
        if list.is_empty() {
            continue;
        }
        writeln!(
            out,
            "<details{}><summary class=\"{class}\">{title} ({})</summary><ul>",
            if class == "bad" { " open=\"open\"" } else { "" },
            list.len()
        )?;
        for c in list {
            writeln!(
                out,
                "<li><code>{}</code>: {} → {}</li>",
                esc(&c.name),
                esc(c.before.as_deref().unwrap_or("(absent)")),
                esc(c.after.as_deref().unwrap_or("(absent)"))
            )?;
        }
        writeln!(out, "</ul></details>")?;
    }
    if !d.reference_changes.is_empty() {
        writeln!(
            out,
            "<details open=\"open\"><summary class=\"warn\">References changed since the base runs ({}): what passes may have changed with them</summary><ul>",
            d.reference_changes.len()
        )?;
        for c in &d.reference_changes {
            writeln!(
                out,
                "<li>{} {} (<code>{}</code>)</li>",
                esc(&c.what()),
                c.how,
                esc(&c.file)
            )?;
        }
        writeln!(out, "</ul></details>")?;
    }
    Ok(())
}

pub(super) fn write_comparison(
    out: &mut String,
    bases: &[Results],
    opts: &ReportOptions,
) -> std::fmt::Result {
    writeln!(out, "<h2 id=\"comparison\">Comparison with base runs</h2>")?;
    if bases.is_empty() {
        return writeln!(
            out,
            "<p class=\"muted\">No base run given (<code>vkgate report DIR BASE_DIR</code> compares).</p>"
        );
    }
    let Some(compared) = &opts.compared else {
        return writeln!(
            out,
            "<p class=\"bad\">Base runs given, but not compared.</p>"
        );
    };
    write_outcome_changes(out, &compared.outcomes, bases.len())?;
    let c = &compared.timings;
    for m in &c.mismatches {
        writeln!(
            out,
            "<p class=\"warn\">Base {} differs in {}: <code>{}</code> (run) vs <code>{}</code> \
             (base); timings may not be comparable.</p>",
            m.base_index,
            esc(m.field),
            esc(&m.run),
            esc(&m.base)
        )?;
    }
    let moved = c.moved();
    let regressions = c.regressions(c.options.max_slowdown).len();
    writeln!(
        out,
        "<p>Against {} base run{}: {} metrics compared, {} moved beyond the noise, \
         <span class=\"{}\">{} slower than the gate allows</span> (ratio &gt; {}). \
         Ratio = median(this run) / median of the bases' medians, with its bootstrap \
         interval.</p>",
        c.bases,
        if c.bases == 1 { "" } else { "s" },
        c.deltas.len(),
        moved.len(),
        if regressions > 0 { "bad" } else { "good" },
        regressions,
        c.options.max_slowdown
    )?;
    writeln!(
        out,
        "<p class=\"muted\">{}</p>",
        esc(&crate::measure::timing_compare::family_text(c))
    )?;
    if !moved.is_empty() {
        writeln!(
            out,
            "<table><tr><th>case</th><th>metric</th><th>base ms</th><th>this run ms</th>\
             <th>change</th><th>ratio</th><th>interval</th><th>moved</th></tr>"
        )?;
        for d in moved {
            let gate = d.moved == Moved::Slower && d.ratio > c.options.max_slowdown;
            let class = match d.moved {
                Moved::Slower => "bad",
                Moved::Faster => "good",
                Moved::Unchanged => "",
            };
            writeln!(
                out,
                "<tr><td><code>{}</code></td><td>{}</td><td class=\"n\">{:.3}</td>\
                 <td class=\"n\">{:.3}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
                 <td class=\"n\">[{}, {}]</td><td class=\"{class}\">{}{}</td></tr>",
                esc(&d.name),
                d.metric,
                d.base_ms,
                d.run_ms,
                change(d.ratio),
                num3(d.ratio),
                num3(d.lo),
                num3(d.hi),
                d.moved,
                if !d.gated {
                    " (below the resolution: not gated)"
                } else if gate {
                    " (regression)"
                } else {
                    ""
                }
            )?;
        }
        writeln!(out, "</table>")?;
    }
    if c.too_few_samples() {
        writeln!(
            out,
            "<p class=\"warn\">Not compared: {}.</p>",
            esc(crate::measure::timing_compare::REPEAT_HINT)
        )?;
    }
    for (few, title) in [
        (true, "Not comparable (too few samples)"),
        (false, "Not gated (noise too large)"),
    ] {
        let listed: Vec<_> = c
            .not_comparable
            .iter()
            .filter(|n| n.few_samples == few)
            .collect();
        if listed.is_empty() {
            continue;
        }
        writeln!(
            out,
            "<p class=\"muted\">{title} ({}):</p><ul>",
            listed.len()
        )?;
        for n in listed {
            writeln!(
                out,
                "<li><code>{}</code> {}: {}</li>",
                esc(&n.name),
                n.metric,
                esc(&n.reason)
            )?;
        }
        writeln!(out, "</ul>")?;
    }
    for (what, list) in [
        ("Only in this run", &c.only_in_run),
        ("Only in the base runs", &c.only_in_bases),
    ] {
        if !list.is_empty() {
            writeln!(out, "<p class=\"muted\">{what} ({}):</p><ul>", list.len())?;
            for n in list {
                writeln!(out, "<li><code>{}</code></li>", esc(n))?;
            }
            writeln!(out, "</ul>")?;
        }
    }
    Ok(())
}
