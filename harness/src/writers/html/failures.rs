//! The failures section of report.html: failures grouped by cause, so that
//! eight cases failing against one reference read as one problem.
//!
//! A cause is the verdict, the outcome, the reference file and the message
//! with its numbers taken out ("envelope: # pixels outside …"). Each group
//! shows its first case's pictures, captioned, with a legend for the
//! difference picture; the reference's path; the command that reruns that
//! case; and every case of the group.

use super::esc;
use crate::writers::rerun::rerun_command;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use vkgate_schema::Verdict;
use vkgate_schema::{CaseResult, Results};

/// The verdicts the section lists, worst first.
const LISTED: [Verdict; 4] = [
    Verdict::Regression,
    Verdict::UnexpectedPass,
    Verdict::Flake,
    Verdict::ExpectedFail,
];

/// A failure's message with every run of digits (and a decimal point
/// between digits) replaced by `#`: the same cause with other counts.
pub fn message_template(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut chars = message.chars().peekable();
    while let Some(c) = chars.next() {
        if c.is_ascii_digit() {
            while chars
                .peek()
                .is_some_and(|&d| d.is_ascii_digit() || d == '.')
            {
                chars.next();
            }
            out.push('#');
        } else {
            out.push(c);
        }
    }
    out
}

/// Cases of one cause, in name order.
pub struct Group<'a> {
    pub verdict: Verdict,
    pub template: String,
    pub reference: Option<&'a str>,
    pub cases: Vec<&'a CaseResult>,
}

/// The listed cases grouped by cause: worst verdict first, then the
/// largest group.
pub fn groups(run: &Results) -> Vec<Group<'_>> {
    let mut by_cause: BTreeMap<(usize, String, String, Option<&str>), Vec<&CaseResult>> =
        BTreeMap::new();
    for c in &run.cases {
        let Some(rank) = LISTED.iter().position(|v| *v == c.verdict) else {
            continue;
        };
        let key = (
            rank,
            c.outcome.name().to_string(),
            message_template(&c.message),
            c.reference_file.as_deref(),
        );
        by_cause.entry(key).or_default().push(c);
    }
    let mut groups: Vec<Group<'_>> = by_cause
        .into_iter()
        .map(|((rank, _, template, reference), mut cases)| {
            cases.sort_by(|a, b| a.name.cmp(&b.name));
            Group {
                verdict: LISTED[rank],
                template,
                reference,
                cases,
            }
        })
        .collect();
    groups.sort_by(|a, b| {
        let rank = |g: &Group<'_>| LISTED.iter().position(|v| *v == g.verdict);
        rank(a)
            .cmp(&rank(b))
            .then(b.cases.len().cmp(&a.cases.len()))
            .then_with(|| a.cases[0].name.cmp(&b.cases[0].name))
    });
    groups
}

/// What the colours of a case's difference picture mean.
fn diff_legend(c: &CaseResult) -> &'static str {
    if c.metrics.contains_key("envelope_failing_pixels") {
        "black: inside the envelope; blue: outside it but inside a neighbour's \
         (a sub-pixel shift, counted apart); magenta to pink: outside, brighter is farther out"
    } else {
        "black: equal; violet, magenta, red, yellow, white: a larger difference \
         (logarithmic, so a difference of 1 or 2 levels still shows)"
    }
}

pub fn write(out: &mut String, run: &Results) -> std::fmt::Result {
    writeln!(out, "<h2 id=\"failures\">Failures</h2>")?;
    let groups = groups(run);
    if groups.is_empty() {
        return writeln!(out, "<p class=\"good\">No failures.</p>");
    }
    let cases: usize = groups.iter().map(|g| g.cases.len()).sum();
    writeln!(
        out,
        "<p>{cases} case{} in {} group{} by cause (same verdict, outcome, reference and message \
         but for its numbers).</p>",
        if cases == 1 { "" } else { "s" },
        groups.len(),
        if groups.len() == 1 { "" } else { "s" }
    )?;
    for (i, g) in groups.iter().enumerate() {
        write_group(out, run, g, i)?;
    }
    Ok(())
}

fn write_group(out: &mut String, run: &Results, g: &Group<'_>, index: usize) -> std::fmt::Result {
    let first = g.cases[0];
    let class = if g.verdict.is_regression(run.header.flaky_is_failure) {
        "bad"
    } else {
        "warn"
    };
    let n = g.cases.len();
    writeln!(
        out,
        "<section class=\"group\" id=\"group-{}\"><h3><span class=\"{class}\">{}</span> \
         {}: {n} case{}</h3>",
        index + 1,
        g.verdict.name(),
        first.outcome.name(),
        if n == 1 { "" } else { "s" }
    )?;
    if !first.message.is_empty() {
        writeln!(out, "<pre>{}</pre>", esc(&first.message))?;
    }
    if let Some(r) = g.reference {
        writeln!(out, "<p>reference <code>{}</code></p>", esc(r))?;
    }
    let figures: Vec<(&str, &String, String)> = [
        (
            "actual",
            &first.images.actual,
            "actual: this run's picture".to_string(),
        ),
        (
            "reference",
            &first.images.reference,
            "reference: the blessed picture".to_string(),
        ),
        (
            "diff",
            &first.images.diff,
            format!("difference: {}", diff_legend(first)),
        ),
    ]
    .into_iter()
    .filter_map(|(k, p, cap)| p.as_ref().map(|p| (k, p, cap)))
    .collect();
    if !figures.is_empty() {
        writeln!(out, "<div class=\"figs\">")?;
        for (kind, path, caption) in figures {
            writeln!(
                out,
                "<figure><a href=\"{p}\"><img src=\"{p}\" alt=\"{kind} of {name}\" /></a>\
                 <figcaption>{}</figcaption></figure>",
                esc(&caption),
                p = esc(path),
                name = esc(&first.name)
            )?;
        }
        writeln!(out, "</div>")?;
        if n > 1 {
            writeln!(
                out,
                "<p class=\"muted\">Pictures of <code>{}</code>, the first of the group.</p>",
                esc(&first.name)
            )?;
        }
    }
    writeln!(
        out,
        "<p>Rerun it:</p><pre class=\"cmd\">{}</pre>",
        esc(&rerun_command(&run.header, &first.name))
    )?;
    // The group's cases: open when there are few.
    writeln!(
        out,
        "<details{}><summary>{n} case{}</summary><ul>",
        if n <= 4 { " open=\"open\"" } else { "" },
        if n == 1 { "" } else { "s" }
    )?;
    for c in &g.cases {
        let expected = match c.expected {
            Some(e) if e != c.outcome => format!(" (expected {e})"),
            _ => String::new(),
        };
        let attempts = if c.attempts.len() > 1 {
            format!(
                "; attempts: {}",
                c.attempts
                    .iter()
                    .map(|o| o.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        } else {
            String::new()
        };
        let message = if c.message != first.message && !c.message.is_empty() {
            format!(": {}", c.message)
        } else {
            String::new()
        };
        writeln!(
            out,
            "<li><code>{}</code>{}{}</li>",
            esc(&c.name),
            esc(&expected),
            esc(&format!("{attempts}{message}"))
        )?;
    }
    writeln!(out, "</ul></details></section>")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_taken_out_of_a_message() {
        assert_eq!(
            message_template("envelope: 40 pixels outside the envelope (limit 24), 0.5 shifted"),
            "envelope: # pixels outside the envelope (limit #), # shifted"
        );
        assert_eq!(message_template("msaa-8 missing"), "msaa-# missing");
    }
}
