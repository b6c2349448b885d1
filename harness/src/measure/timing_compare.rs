//! A run against one or more base runs: which cases got faster or slower
//! beyond the run-to-run noise ([`crate::stats::compare_runs`]), and whether
//! any got slower by more than the gate allows.

use crate::stats::{self, Moved};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use thiserror::Error;
use vkgate_schema::{CaseResult, Results, RunHeader};

/// The timing metrics compared, in the order they are listed.
pub const METRICS: [&str; 3] = ["gpu_ms", "frame_ms", "record_ms"];

/// Base runs needed before a timing is gated: the spread of their medians
/// is the run-to-run noise that a within-run interval cannot see.
pub const MIN_BASE_RUNS: usize = 3;

/// A timing whose run-to-run noise hides any slowdown below this (+50 %)
/// is not called unchanged: the gate says it cannot gate it.
pub const NOISE_LIMIT: f64 = 0.5;

/// The chance that a report comparing identical builds calls anything
/// moved: the report, not each metric, is the unit. Each of a report's `k`
/// gated metrics is tested at `1 - REPORT_ALPHA / k` (Bonferroni, which
/// holds whatever the metrics' dependence: a report compares hundreds of
/// correlated timings, and one spurious "slower" fails a CI job).
pub const REPORT_ALPHA: f64 = 0.05;

/// The smallest median a metric is gated at, in ms: below it a change is
/// the clock's, not the work's. CPU spans (`record_ms`, `frame_ms`) under
/// 50 µs move by the scheduler's and the timer's steps (an 8 → 24 µs record
/// time alarmed a report); GPU time under 10 µs is a few timestamp ticks
/// on most devices. Below it a metric is compared and shown, never gated.
pub fn resolution_ms(metric: &str) -> f64 {
    match metric {
        "gpu_ms" => 0.01,
        _ => 0.05,
    }
}

/// How to compare.
#[derive(Clone, Debug, PartialEq)]
pub struct CompareOptions {
    /// Compare even when the headers name another device, driver version or
    /// validation setting (the differences are kept in
    /// [`Comparison::mismatches`]).
    pub allow_mismatch: bool,
    /// The slowdown the gate tolerates: a case that is [`Moved::Slower`]
    /// with a ratio above this regresses the run (1.10 = 10 % slower).
    pub max_slowdown: f64,
    /// The minimum effect below which a move is noise (see
    /// [`stats::compare_runs`]).
    pub min_effect: f64,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            allow_mismatch: false,
            max_slowdown: 1.10,
            min_effect: 0.05,
        }
    }
}

/// The run and a base run differ in something that makes timings
/// incomparable.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
#[error(
    "the run and base run {base_index} differ in {field}: `{run}` (run) vs `{base}` (base); \
     compare anyway with --allow-mismatch"
)]
pub struct HeaderMismatch {
    /// `device.uuid`, `device.name`, `device.driver`, `device.driver_version`,
    /// `validation.enabled` or `validation.sync`.
    pub field: &'static str,
    pub run: String,
    pub base: String,
    /// Which base, counted from 1.
    pub base_index: usize,
}

/// One metric of one case, compared.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseDelta {
    pub name: String,
    /// One of [`METRICS`].
    pub metric: &'static str,
    /// `median(run) / median of the bases' medians`.
    pub ratio: f64,
    pub lo: f64,
    pub hi: f64,
    pub moved: Moved,
    /// Samples in the run and (summed) in the bases that were used.
    pub n_run: usize,
    pub n_base: usize,
    /// The run's median and the bases' (median of their medians), in ms:
    /// a ratio means little without the time it is a ratio of.
    pub run_ms: f64,
    pub base_ms: f64,
    /// Whether the gate judges it: its base median is at or above the
    /// metric's [`resolution_ms`]. Below it, it is shown, never gated.
    pub gated: bool,
}

/// A metric that could not be compared, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NotComparable {
    pub name: String,
    pub metric: &'static str,
    pub reason: String,
    /// Too few frames on a side (`--repeat 1`), as opposed to too much
    /// noise: the first has a remedy the report names.
    pub few_samples: bool,
}

/// The command-line hint for runs whose timings cannot be compared for
/// want of frames.
pub const REPEAT_HINT: &str = "timings need at least 3 frames per case in this run and in each base run: run them with `--repeat 5 --no-validation`";

/// A metric ready to be compared: its samples in the run and the usable
/// base runs.
struct Candidate<'a> {
    name: &'a str,
    metric: &'static str,
    cur: Vec<f64>,
    /// The base runs' samples, each with enough of them.
    usable: Vec<Vec<f64>>,
    /// The median of the base runs' medians, in ms.
    base_ms: f64,
}

/// The run against its bases.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// How many base runs.
    pub bases: usize,
    /// Every compared metric of every case, moved or not, sorted by name
    /// then metric.
    pub deltas: Vec<CaseDelta>,
    /// Metrics that both sides have but with fewer than
    /// [`stats::MIN_SAMPLES`] samples, sorted by name then metric.
    pub not_comparable: Vec<NotComparable>,
    /// Cases of the run that no base has, sorted.
    pub only_in_run: Vec<String>,
    /// Cases of a base that the run lacks, sorted, deduplicated.
    pub only_in_bases: Vec<String>,
    /// Header differences that `allow_mismatch` let through.
    pub mismatches: Vec<HeaderMismatch>,
    /// How many metrics the gate judged (the family), and the two-sided
    /// confidence each was tested at, `1 - REPORT_ALPHA / family`.
    pub family: usize,
    pub confidence: f64,
    /// The options it was made with.
    pub options: CompareOptions,
}

impl Comparison {
    /// The deltas that moved beyond noise: slower first (largest ratio
    /// first), then faster (smallest ratio first), ties by name and metric.
    pub fn moved(&self) -> Vec<&CaseDelta> {
        let mut v: Vec<&CaseDelta> = self
            .deltas
            .iter()
            .filter(|d| d.moved != Moved::Unchanged)
            .collect();
        v.sort_by(|a, b| {
            let rank = |d: &CaseDelta| u8::from(d.moved != Moved::Slower);
            rank(a)
                .cmp(&rank(b))
                .then_with(|| match a.moved {
                    Moved::Slower => b.ratio.total_cmp(&a.ratio),
                    _ => a.ratio.total_cmp(&b.ratio),
                })
                .then_with(|| a.name.cmp(&b.name))
                .then_with(|| a.metric.cmp(b.metric))
        });
        v
    }

    /// The gated deltas that are slower beyond noise and by a ratio above
    /// `margin` (e.g. 1.10).
    pub fn regressions(&self, margin: f64) -> Vec<&CaseDelta> {
        self.moved()
            .into_iter()
            .filter(|d| d.gated && d.moved == Moved::Slower && d.ratio > margin)
            .collect()
    }

    /// Whether too few frames kept any timing from being compared: the
    /// report then says what to run instead.
    pub fn too_few_samples(&self) -> bool {
        self.not_comparable.iter().any(|n| n.few_samples)
    }

    /// Whether any case is slower beyond noise and by a ratio above
    /// `margin`: then `vkgate report` exits 1.
    pub fn regressed(&self, margin: f64) -> bool {
        !self.regressions(margin).is_empty()
    }

    /// [`Comparison::regressed`] at the options' `max_slowdown`.
    pub fn is_regression(&self) -> bool {
        self.regressed(self.options.max_slowdown)
    }
}

/// The differences between two headers that make timings incomparable.
pub fn header_mismatches(
    run: &RunHeader,
    base: &RunHeader,
    base_index: usize,
) -> Vec<HeaderMismatch> {
    let fields: [(&'static str, String, String); 6] = [
        (
            "device.uuid",
            run.device.uuid.clone(),
            base.device.uuid.clone(),
        ),
        (
            "device.name",
            run.device.name.clone(),
            base.device.name.clone(),
        ),
        (
            "device.driver",
            run.device.driver.clone(),
            base.device.driver.clone(),
        ),
        (
            "device.driver_version",
            run.device.driver_version.clone(),
            base.device.driver_version.clone(),
        ),
        (
            "validation.enabled",
            run.validation.enabled.to_string(),
            base.validation.enabled.to_string(),
        ),
        (
            "validation.sync",
            run.validation.sync.to_string(),
            base.validation.sync.to_string(),
        ),
    ];
    fields
        .into_iter()
        .filter(|(_, a, b)| a != b)
        .map(|(field, run, base)| HeaderMismatch {
            field,
            run,
            base,
            base_index,
        })
        .collect()
}

/// The raw samples of one metric of a case: `timings.samples.<metric>`
/// when present and non-empty, else the single value the timings hold
/// (`gpu_ms`, `record_ms`; there is no single `frame_ms`), NaNs dropped.
pub fn metric_samples(case: &CaseResult, metric: &str) -> Vec<f64> {
    let Some(t) = &case.timings else {
        return Vec::new();
    };
    let from_samples = t.samples.as_ref().map(|s| match metric {
        "gpu_ms" => s.gpu_ms.as_slice(),
        "frame_ms" => s.frame_ms.as_slice(),
        "record_ms" => s.record_ms.as_slice(),
        _ => &[],
    });
    let mut v: Vec<f64> = match from_samples {
        Some(s) if !s.is_empty() => s.to_vec(),
        _ => match metric {
            "gpu_ms" => t.gpu_ms.into_iter().collect(),
            // A record time of zero is "not measured" (the default).
            "record_ms" if t.record_ms > 0.0 => vec![t.record_ms],
            _ => Vec::new(),
        },
    };
    v.retain(|x| x.is_finite());
    v
}

/// Compares `run` with `bases` (see the module docs). Refuses, with the
/// first difference, when a base's header names another device (uuid or
/// name), driver or driver version, or validation setting, unless
/// `opts.allow_mismatch`.
pub fn compare_with_bases(
    run: &Results,
    bases: &[Results],
    opts: &CompareOptions,
) -> Result<Comparison, HeaderMismatch> {
    let mut mismatches = Vec::new();
    for (i, b) in bases.iter().enumerate() {
        let m = header_mismatches(&run.header, &b.header, i + 1);
        if let (false, Some(first)) = (opts.allow_mismatch, m.first()) {
            return Err(first.clone());
        }
        mismatches.extend(m);
    }

    // The first case of each name (a merged run should not repeat one).
    let index = |r: &Results| -> BTreeMap<String, CaseResult> {
        let mut m = BTreeMap::new();
        for c in &r.cases {
            m.entry(c.name.clone()).or_insert_with(|| c.clone());
        }
        m
    };
    let run_cases = index(run);
    let base_cases: Vec<BTreeMap<String, CaseResult>> = bases.iter().map(index).collect();

    // The run-to-run noise of each metric, pooled over every case that has
    // enough base runs: the same runs' medians move together far more often
    // than one case's few runs can show.
    let pooled: BTreeMap<&str, stats::PooledNoise> = METRICS
        .iter()
        .filter_map(|&metric| {
            let medians: Vec<Vec<f64>> = run_cases
                .keys()
                .map(|name| {
                    base_cases
                        .iter()
                        .filter_map(|m| m.get(name))
                        .map(|c| metric_samples(c, metric))
                        .filter(|s| s.len() >= stats::MIN_SAMPLES)
                        .filter_map(|s| stats::median(&s))
                        .collect::<Vec<f64>>()
                })
                .filter(|m| m.len() >= MIN_BASE_RUNS)
                .collect();
            stats::PooledNoise::of(medians.iter().map(Vec::as_slice)).map(|p| (metric, p))
        })
        .collect();

    let mut candidates = Vec::new();
    let mut not_comparable = Vec::new();
    let mut only_in_run = Vec::new();
    for (name, case) in &run_cases {
        let in_bases: Vec<&CaseResult> = base_cases.iter().filter_map(|m| m.get(name)).collect();
        if in_bases.is_empty() {
            only_in_run.push(name.clone());
            continue;
        }
        for metric in METRICS {
            let cur = metric_samples(case, metric);
            let base_samples: Vec<Vec<f64>> = in_bases
                .iter()
                .map(|c| metric_samples(c, metric))
                .filter(|s| !s.is_empty())
                .collect();
            if cur.is_empty() || base_samples.is_empty() {
                // Not measured on one side: nothing to say.
                continue;
            }
            let usable: Vec<&[f64]> = base_samples
                .iter()
                .filter(|s| s.len() >= stats::MIN_SAMPLES)
                .map(Vec::as_slice)
                .collect();
            if cur.len() < stats::MIN_SAMPLES || usable.is_empty() {
                let most_base = base_samples.iter().map(Vec::len).max().unwrap_or(0);
                not_comparable.push(NotComparable {
                    name: name.clone(),
                    metric,
                    reason: format!(
                        "need at least {} samples on each side, have {} (run) and {} (base)",
                        stats::MIN_SAMPLES,
                        cur.len(),
                        most_base
                    ),
                    few_samples: true,
                });
                continue;
            }
            if usable.len() < MIN_BASE_RUNS {
                // One base run says nothing about how much a run's median
                // moves from run to run; a within-run interval alone turned
                // back-to-back identical runs into "regressed" (+62.8 %).
                not_comparable.push(NotComparable {
                    name: name.clone(),
                    metric,
                    reason: format!(
                        "noise too large to gate: the run-to-run noise needs at least \
                         {MIN_BASE_RUNS} base runs with samples, have {}",
                        usable.len()
                    ),
                    few_samples: false,
                });
                continue;
            }
            let base_ms = stats::median(
                &usable
                    .iter()
                    .filter_map(|s| stats::median(s))
                    .collect::<Vec<_>>(),
            )
            .unwrap_or(f64::NAN);
            candidates.push(Candidate {
                name,
                metric,
                usable: base_samples
                    .into_iter()
                    .filter(|s| s.len() >= stats::MIN_SAMPLES)
                    .collect(),
                base_ms,
                cur,
            });
        }
    }
    // The family: every metric the gate judges. Each is tested at the
    // level that keeps the report's chance of a false alarm at
    // REPORT_ALPHA.
    let gated = |c: &Candidate| c.base_ms >= resolution_ms(c.metric);
    let family = candidates.iter().filter(|c| gated(c)).count();
    let confidence = 1.0 - REPORT_ALPHA / family.max(1) as f64;
    let mut deltas = Vec::new();
    for c in candidates {
        let gated = gated(&c);
        let Candidate {
            name,
            metric,
            cur,
            usable,
            base_ms,
        } = c;
        let name = name.to_owned();
        let usable: Vec<&[f64]> = usable.iter().map(Vec::as_slice).collect();
        match stats::compare_runs_pooled(
            &cur,
            &usable,
            opts.min_effect,
            pooled.get(metric).copied(),
            confidence,
        ) {
            Some(d)
                if d.moved == Moved::Unchanged
                    && d.noise_half_width
                        .is_some_and(|b| b.exp() - 1.0 > NOISE_LIMIT) =>
            {
                // "Unchanged" would claim what the noise cannot show.
                let b = d.noise_half_width.unwrap_or_default();
                not_comparable.push(NotComparable {
                    name: name.clone(),
                    metric,
                    reason: format!(
                        "noise too large to gate: the base runs' medians spread by {:.0} % \
                         (coefficient of variation), so a slowdown under {:.0} % cannot be told \
                         from a rerun; ratio {:.3}",
                        d.between_run_noise.unwrap_or_default() * 100.0,
                        (b.exp() - 1.0) * 100.0,
                        d.ratio
                    ),
                    few_samples: false,
                });
            }
            Some(d) => deltas.push(CaseDelta {
                name: name.clone(),
                metric,
                ratio: d.ratio,
                lo: d.lo,
                hi: d.hi,
                moved: d.moved,
                n_run: cur.len(),
                n_base: usable.iter().map(|s| s.len()).sum(),
                run_ms: stats::median(&cur).unwrap_or(f64::NAN),
                base_ms,
                gated,
            }),
            None => not_comparable.push(NotComparable {
                name: name.clone(),
                metric,
                reason: "the base median is zero".to_owned(),
                few_samples: false,
            }),
        }
    }
    let mut only_in_bases: Vec<String> = base_cases
        .iter()
        .flat_map(|m| m.keys())
        .filter(|n| !run_cases.contains_key(*n))
        .cloned()
        .collect();
    only_in_bases.sort();
    only_in_bases.dedup();

    Ok(Comparison {
        bases: bases.len(),
        deltas,
        not_comparable,
        only_in_run,
        only_in_bases,
        mismatches,
        family,
        confidence,
        options: opts.clone(),
    })
}

/// How the report's metrics were tested, for a person: the family and the
/// level each met.
pub fn family_text(c: &Comparison) -> String {
    format!(
        "The report as a whole alarms on identical builds at most {:.0} % of the time: \
         each of its {} gated metric{} was tested at {:.4} % two-sided; metrics under \
         their resolution ({} ms GPU, {} ms CPU) are shown, never gated.",
        REPORT_ALPHA * 100.0,
        c.family,
        if c.family == 1 { "" } else { "s" },
        (1.0 - c.confidence) * 100.0,
        resolution_ms("gpu_ms"),
        resolution_ms("record_ms"),
    )
}

/// A ratio as a signed percentage change: `+12.3 %`, `-4.0 %`.
pub(crate) fn change(ratio: f64) -> String {
    if ratio.is_finite() {
        format!("{:+.1} %", (ratio - 1.0) * 100.0)
    } else {
        "n/a".to_owned()
    }
}

pub(crate) fn num3(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        "n/a".to_owned()
    }
}

/// How many names a list in the Markdown section shows before "… and N more".
const LISTED: usize = 20;

/// Inline code on one line.
fn md_code(text: &str) -> String {
    let one_line = text.split_whitespace().collect::<Vec<_>>().join(" ");
    format!("`{}`", one_line.replace('`', "'"))
}

/// Inline code for a table cell: also no `|`.
fn md_cell(text: &str) -> String {
    md_code(text).replace('|', "\\|")
}

/// The comparison as a Markdown section for `summary.md`.
pub fn comparison_markdown(c: &Comparison) -> String {
    let mut out = String::new();
    let _ = write_markdown(&mut out, c);
    out
}

fn write_markdown(out: &mut String, c: &Comparison) -> std::fmt::Result {
    writeln!(out, "## Performance against base runs")?;
    writeln!(out)?;
    let regressions = c.regressions(c.options.max_slowdown);
    let moved = c.moved();
    let compared: std::collections::BTreeSet<&str> =
        c.deltas.iter().map(|d| d.name.as_str()).collect();
    writeln!(
        out,
        "{} against {} base run{}: {} case{} compared, {} metric{} moved beyond noise, \
         {} slower than the gate allows (ratio > {}). {}",
        if !regressions.is_empty() {
            "**REGRESSED**"
        } else if compared.is_empty() && !c.not_comparable.is_empty() {
            // Nothing could be judged: saying OK would be a guess.
            "**NOT GATED**"
        } else {
            "**OK**"
        },
        c.bases,
        if c.bases == 1 { "" } else { "s" },
        compared.len(),
        if compared.len() == 1 { "" } else { "s" },
        moved.len(),
        if moved.len() == 1 { "" } else { "s" },
        regressions.len(),
        c.options.max_slowdown,
        family_text(c),
    )?;
    if !c.mismatches.is_empty() {
        writeln!(out)?;
        writeln!(
            out,
            "> **Warning:** the headers differ, compared anyway (--allow-mismatch):"
        )?;
        for m in &c.mismatches {
            writeln!(
                out,
                "> - base {}: {}: {} (run) vs {} (base)",
                m.base_index,
                m.field,
                md_code(&m.run),
                md_code(&m.base)
            )?;
        }
    }
    if !moved.is_empty() {
        writeln!(out)?;
        writeln!(
            out,
            "| case | metric | base ms | this run ms | change | ratio | interval | moved |"
        )?;
        writeln!(out, "|---|---|---:|---:|---:|---:|---|---|")?;
        for d in &moved {
            let gate = d.moved == Moved::Slower && d.ratio > c.options.max_slowdown;
            writeln!(
                out,
                "| {} | {} | {:.3} | {:.3} | {} | {} | [{}, {}] | {}{} |",
                md_cell(&d.name),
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
    }
    if c.too_few_samples() {
        writeln!(out)?;
        writeln!(out, "Not compared: {REPEAT_HINT}.")?;
    }
    let mut list = |title: &str, items: Vec<String>| -> std::fmt::Result {
        if items.is_empty() {
            return Ok(());
        }
        writeln!(out)?;
        writeln!(out, "{title} ({}):", items.len())?;
        writeln!(out)?;
        for i in items.iter().take(LISTED) {
            writeln!(out, "- {i}")?;
        }
        if items.len() > LISTED {
            writeln!(out, "- … and {} more", items.len() - LISTED)?;
        }
        Ok(())
    };
    let not_comparable = |few: bool| -> Vec<String> {
        c.not_comparable
            .iter()
            .filter(|n| n.few_samples == few)
            .map(|n| format!("{} {}: {}", md_code(&n.name), n.metric, n.reason))
            .collect()
    };
    list("Not comparable (too few samples)", not_comparable(true))?;
    list("Not gated (noise too large)", not_comparable(false))?;
    list(
        "Only in this run",
        c.only_in_run.iter().map(|n| md_code(n)).collect(),
    )?;
    list(
        "Only in the base runs",
        c.only_in_bases.iter().map(|n| md_code(n)).collect(),
    )?;
    Ok(())
}
