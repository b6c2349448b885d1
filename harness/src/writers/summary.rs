//! `summary.md`: the run for a person, readable as a GitHub job summary
//! (`cat summary.md >> "$GITHUB_STEP_SUMMARY"`).
//!
//! Order: what ran where, counts, then what needs attention first —
//! regressions, flakes, unexpected passes — then expected fails, skips by
//! reason, and time.

use super::junit::attempts_text;
use super::WriteOptions;
use std::collections::BTreeMap;
use std::fmt::Write;
use vkgate_schema::{CaseResult, Results, VERDICTS};
use vkgate_schema::{Outcome, Verdict};

/// How many case names a skip reason lists before "… and N more".
const SKIP_NAMES_LISTED: usize = 20;

/// Escapes text for one cell of a Markdown table: no line breaks, no `|`.
fn cell(text: &str) -> String {
    let one_line = text.split_whitespace().collect::<Vec<_>>().join(" ");
    one_line.replace('|', "\\|")
}

fn code(text: &str) -> String {
    format!("`{}`", text.replace('`', "'"))
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

fn median(values: &[f64]) -> Option<f64> {
    let mut values: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    Some(if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) / 2.0
    })
}

fn seconds(ms: f64) -> String {
    if ms >= 60_000.0 {
        let s = (ms / 1000.0).round() as u64;
        format!("{}m {:02}s", s / 60, s % 60)
    } else {
        format!("{:.1} s", ms / 1000.0)
    }
}

/// Renders `summary.md`.
pub fn render(results: &Results, options: &WriteOptions) -> String {
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = write_summary(&mut out, results, options);
    out
}

fn write_summary(out: &mut String, r: &Results, options: &WriteOptions) -> std::fmt::Result {
    let h = &r.header;
    let counts = r.counts();
    // Title and what ran where: the run's one verdict (an interrupted run
    // never reads as passed, whatever finished).
    let status = crate::gate::judge::RunVerdict::of_with(
        r,
        options.flaky_is_failure,
        options.against.as_ref(),
    )
    .title();
    writeln!(out, "# vkgate: {status}")?;
    writeln!(out)?;
    let d = &h.device;
    writeln!(
        out,
        "**{}** · {} {} · Vulkan {} · {}",
        d.name,
        d.driver,
        d.driver_version,
        d.api_version,
        h.validation.describe()
    )?;
    writeln!(out)?;
    if let Some(t) = &h.target_profile {
        writeln!(out, "As target {t}:")?;
        for p in &h.target_paths {
            writeln!(out, "- {p}")?;
        }
        writeln!(out)?;
    }
    let mut run = vec![format!("suite {}", code(&h.suite))];
    if !h.filters.is_empty() {
        let f: Vec<String> = h.filters.iter().map(|f| code(f)).collect();
        run.push(format!(
            "filters {}{}",
            f.join(" "),
            if h.exact { " (exact)" } else { "" }
        ));
    }
    if let Some((i, n)) = h.shard {
        run.push(format!("shard {i}/{n}"));
    }
    let mut version = format!("vkgate {}", h.vkgate_version);
    if let Some(c) = &h.vkgate_commit {
        version.push_str(&format!(" ({})", c.get(..12).unwrap_or(c)));
    }
    run.push(version);
    run.push(format!("started {}", h.started_at));
    if !h.host.cpu.is_empty() {
        run.push(format!(
            "{} × {} cores, {}",
            h.host.cpu, h.host.cores, h.host.os
        ));
    }
    writeln!(out, "{}", run.join(" · "))?;
    writeln!(out)?;
    if !h.expectations.found {
        let folder = h.expectations.device_folder.as_deref();
        let device = folder
            .and_then(|f| f.trim_end_matches('/').rsplit('/').next())
            .filter(|d| !d.is_empty())
            .unwrap_or(&d.driver);
        let looked = folder
            .map(|f| format!(" (`{f}` does not exist)"))
            .unwrap_or_default();
        writeln!(
            out,
            "> **No expectations for device {}**{looked}: every failure counts as a regression.",
            code(device)
        )?;
        writeln!(out)?;
    }
    if r.partial {
        writeln!(
            out,
            "> **Incomplete run**: rebuilt from `results.jsonl`; only the {} that finished are reported.",
            plural(r.cases.len(), "case", "cases")
        )?;
        writeln!(out)?;
    }

    // Counts.
    writeln!(
        out,
        "| outcome | pass | fail | skip | crash | timeout | total |"
    )?;
    writeln!(out, "|---|---:|---:|---:|---:|---:|---:|")?;
    write!(out, "| cases")?;
    for o in Outcome::ALL {
        write!(out, " | {}", counts.outcome(o))?;
    }
    writeln!(out, " | {} |", counts.total)?;
    writeln!(out)?;
    write!(out, "| verdict |")?;
    for v in VERDICTS {
        write!(out, " {v} |")?;
    }
    writeln!(out)?;
    writeln!(out, "|---|{}", "---:|".repeat(VERDICTS.len()))?;
    write!(out, "| cases |")?;
    for v in VERDICTS {
        write!(out, " {} |", counts.verdict(v))?;
    }
    writeln!(out)?;
    writeln!(out)?;

    let of = |v: Verdict| -> Vec<&CaseResult> {
        let mut cases: Vec<&CaseResult> = r.cases.iter().filter(|c| c.verdict == v).collect();
        cases.sort_by(|a, b| a.name.cmp(&b.name));
        cases
    };

    // Regressions first.
    let regressions = of(Verdict::Regression);
    if !regressions.is_empty() {
        writeln!(out, "## Regressions ({})", regressions.len())?;
        writeln!(out)?;
        writeln!(out, "| case | outcome | expected | message |")?;
        writeln!(out, "|---|---|---|---|")?;
        for c in regressions {
            writeln!(
                out,
                "| {} | {} | {} | {} |",
                code(&c.name),
                c.outcome,
                c.expected_name(),
                cell(&c.message)
            )?;
        }
        writeln!(out)?;
    }

    let flakes = of(Verdict::Flake);
    if !flakes.is_empty() {
        let effect = if options.flaky_is_failure {
            "They fail the run (`--flaky-result=fail`)."
        } else {
            "They do not fail the run; once understood, list them in `flakes.txt`."
        };
        writeln!(out, "## Flakes ({})", flakes.len())?;
        writeln!(out)?;
        writeln!(out, "Failures that a rerun did not reproduce. {effect}")?;
        writeln!(out)?;
        for c in flakes {
            list_item(out, c, &attempts_text(c))?;
        }
        writeln!(out)?;
    }

    let unexpected = of(Verdict::UnexpectedPass);
    if !unexpected.is_empty() {
        writeln!(out, "## Unexpected passes ({})", unexpected.len())?;
        writeln!(out)?;
        writeln!(
            out,
            "Listed in `fails.csv` but passed: the expectation is stale and fails the run until removed."
        )?;
        writeln!(out)?;
        for c in unexpected {
            list_item(out, c, &format!("expected {}", c.expected_name()))?;
        }
        writeln!(out)?;
    }

    let known = of(Verdict::KnownFlake);
    let known_failed: Vec<&CaseResult> = known
        .into_iter()
        .filter(|c| {
            c.attempts
                .iter()
                .chain([&c.outcome])
                .any(|o| o.is_failure())
        })
        .collect();
    if !known_failed.is_empty() {
        writeln!(out, "## Known flakes that failed ({})", known_failed.len())?;
        writeln!(out)?;
        for c in known_failed {
            list_item(out, c, &attempts_text(c))?;
        }
        writeln!(out)?;
    }

    let expected = of(Verdict::ExpectedFail);
    if !expected.is_empty() {
        writeln!(out, "## Expected failures ({})", expected.len())?;
        writeln!(out)?;
        for c in expected {
            list_item(out, c, c.outcome.name())?;
        }
        writeln!(out)?;
    }

    let skips = of(Verdict::Skip);
    if !skips.is_empty() {
        writeln!(out, "## Skips ({})", skips.len())?;
        writeln!(out)?;
        let mut by_reason: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
        for c in &skips {
            let reason = if c.message.is_empty() {
                "no reason given"
            } else {
                c.message.as_str()
            };
            by_reason.entry(reason).or_default().push(&c.name);
        }
        let mut reasons: Vec<(&str, Vec<&str>)> = by_reason.into_iter().collect();
        reasons.sort_by(|a, b| b.1.len().cmp(&a.1.len()).then(a.0.cmp(b.0)));
        writeln!(out, "| reason | cases |")?;
        writeln!(out, "|---|---:|")?;
        for (reason, names) in &reasons {
            writeln!(out, "| {} | {} |", cell(reason), names.len())?;
        }
        writeln!(out)?;
        writeln!(out, "<details><summary>skipped cases</summary>")?;
        writeln!(out)?;
        for (reason, names) in &reasons {
            writeln!(out, "- {} × {}:", cell(reason), names.len())?;
            for name in names.iter().take(SKIP_NAMES_LISTED) {
                writeln!(out, "  - {}", code(name))?;
            }
            if names.len() > SKIP_NAMES_LISTED {
                writeln!(out, "  - … and {} more", names.len() - SKIP_NAMES_LISTED)?;
            }
        }
        writeln!(out)?;
        writeln!(out, "</details>")?;
        writeln!(out)?;
    }

    // Notes: what the renderer chose instead of what was asked.
    let mut notes: BTreeMap<&str, usize> = BTreeMap::new();
    for c in &r.cases {
        for n in &c.notes {
            *notes.entry(n.as_str()).or_default() += 1;
        }
    }
    if !notes.is_empty() {
        writeln!(out, "## Notes")?;
        writeln!(out)?;
        for (note, n) in notes {
            writeln!(out, "- {} × {}", cell(note), plural(n, "case", "cases"))?;
        }
        writeln!(out)?;
    }

    // Time.
    writeln!(out, "## Time")?;
    writeln!(out)?;
    if r.wall_ms > 0.0 {
        let mut line = format!("wall time: {}", seconds(r.wall_ms));
        if let Some(share) = r.harness_percent() {
            line.push_str(&format!(" · harness: {share:.1} % of the workers' time"));
        }
        writeln!(out, "- {line}")?;
    } else {
        writeln!(out, "- wall time: unknown")?;
    }
    let case_ms: f64 = r.cases.iter().map(|c| c.duration_ms).sum();
    writeln!(
        out,
        "- time in cases: {} over {}",
        seconds(case_ms),
        plural(r.cases.len(), "case", "cases")
    )?;
    writeln!(out)?;

    write_pass_table(out, r)?;
    Ok(())
}

fn list_item(out: &mut String, c: &CaseResult, what: &str) -> std::fmt::Result {
    if c.message.is_empty() {
        writeln!(out, "- {} — {what}", code(&c.name))
    } else {
        writeln!(out, "- {} — {what}: {}", code(&c.name), cell(&c.message))
    }
}

/// Attachment traffic and GPU time per render-pass configuration, where the
/// cases recorded them.
fn write_pass_table(out: &mut String, r: &Results) -> std::fmt::Result {
    #[derive(Default)]
    struct PassRow {
        cases: usize,
        loaded: u64,
        stored: u64,
        with_bytes: usize,
        gpu: Vec<f64>,
    }
    let mut rows: BTreeMap<&str, PassRow> = BTreeMap::new();
    for c in &r.cases {
        let Some(pass) = c.pass_config() else {
            continue;
        };
        let gpu = c.timings.as_ref().and_then(|t| t.gpu_ms);
        if c.attachment_bytes.is_none() && gpu.is_none() {
            continue;
        }
        let row = rows.entry(pass).or_default();
        row.cases += 1;
        if let Some(b) = c.attachment_bytes {
            row.loaded += b.loaded;
            row.stored += b.stored;
            row.with_bytes += 1;
        }
        row.gpu.extend(gpu);
    }
    if rows.is_empty() {
        return Ok(());
    }
    const MIB: f64 = 1024.0 * 1024.0;
    writeln!(out, "## Render-pass configurations")?;
    writeln!(out)?;
    writeln!(
        out,
        "Attachment traffic per frame from the load/store model, summed over each configuration's cases; GPU time is the median over its cases."
    )?;
    writeln!(out)?;
    writeln!(
        out,
        "| pass | cases | MiB loaded | MiB stored | median GPU ms |"
    )?;
    writeln!(out, "|---|---:|---:|---:|---:|")?;
    for (pass, row) in rows {
        let (loaded, stored) = if row.with_bytes > 0 {
            (
                format!("{:.1}", row.loaded as f64 / MIB),
                format!("{:.1}", row.stored as f64 / MIB),
            )
        } else {
            ("–".to_owned(), "–".to_owned())
        };
        let gpu = median(&row.gpu)
            .map(|m| format!("{m:.3}"))
            .unwrap_or_else(|| "–".to_owned());
        writeln!(
            out,
            "| {} | {} | {loaded} | {stored} | {gpu} |",
            code(pass),
            row.cases
        )?;
    }
    writeln!(out)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_stay_on_one_line() {
        assert_eq!(cell("a | b\nc"), "a \\| b c");
    }

    #[test]
    fn median_of_even_and_odd() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(&[f64::NAN]), None);
    }

    #[test]
    fn seconds_format() {
        assert_eq!(seconds(1234.0), "1.2 s");
        assert_eq!(seconds(125_000.0), "2m 05s");
    }
}
