//! `vkgate calibrate-timing`: how often the timing gate of
//! `vkgate report NEW BASE…` is wrong, measured rather than assumed.
//!
//! The protocol is fixed before measuring: `runs` rounds, each of three
//! runs in this order: A (plain), B (plain), S (`--inject slow-gpu=P%`).
//! Interleaving puts drifting machine load on every side alike. Then each
//! B run is compared with all A runs (A/A: every regression flagged is a
//! false alarm) and each S run with all A runs (every slowdown missed is a
//! miss). The unit that matters is the report: an A/A report alarms when
//! the gate fails it (any gated metric slower beyond noise and the margin),
//! and a slowed report is caught when a GPU time regressed; both are
//! counted, with the 95 % upper bound on the false-alarm rate. Per-metric
//! rates are over all timed cases × metrics × rounds; a metric the gate
//! declines ("noise too large to gate") counts as neither flagged nor
//! missed and is reported on its own.

use crate::measure::timing_compare::{compare_with_bases, CompareOptions, Comparison, METRICS};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use vkgate_schema::Results;

/// The decisions on one metric over every comparison of one kind.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    /// Case × metric comparisons the gate judged.
    pub judged: usize,
    /// Of those, flagged as regressions (slower beyond noise and > margin).
    pub flagged: usize,
    /// Comparisons the gate declined (too few samples, noise too large).
    pub declined: usize,
    /// Point ratios (new / base median) of the judged comparisons.
    pub ratios: Vec<f64>,
}

impl Tally {
    pub fn rate(&self) -> Option<f64> {
        (self.judged > 0).then(|| self.flagged as f64 / self.judged as f64)
    }

    fn add(&mut self, c: &Comparison, metric: &str) {
        let flagged: Vec<_> = c
            .regressions(c.options.max_slowdown)
            .into_iter()
            .filter(|d| d.metric == metric)
            .map(|d| d.name.clone())
            .collect();
        for d in c.deltas.iter().filter(|d| d.metric == metric) {
            self.judged += 1;
            self.ratios.push(d.ratio);
        }
        self.flagged += flagged.len();
        self.declined += c
            .not_comparable
            .iter()
            .filter(|n| n.metric == metric)
            .count();
    }
}

/// Per metric: the A/A tally and the slowdown tally.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Calibration {
    pub same: BTreeMap<&'static str, Tally>,
    pub slowed: BTreeMap<&'static str, Tally>,
    /// A/A reports, and those the gate failed.
    pub same_reports: usize,
    pub false_alarms: usize,
    /// Slowed reports, and those caught on GPU time.
    pub slowed_reports: usize,
    pub caught_on_gpu: usize,
    pub rounds: usize,
    /// Slowed cases in which the injection redrew nothing, left out.
    pub invisible: usize,
}

/// The renderer's note on a slow-gpu frame that redrew no draw.
fn redraws_nothing(note: &str) -> bool {
    note.starts_with("slow-gpu ") && note.contains(": 0 of ")
}

/// Compares every B and S run with all A runs. `a`, `b`, `s` are the runs of
/// each round, in round order.
pub fn calibrate(
    a: &[Results],
    b: &[Results],
    s: &[Results],
    opts: &CompareOptions,
) -> Result<Calibration, crate::measure::error::MeasureError> {
    let mut out = Calibration {
        rounds: b.len().min(s.len()),
        ..Calibration::default()
    };
    // A case whose picture the slowdown cannot touch (a one-draw mesh at
    // slow-gpu=25% redraws nothing) would count as a miss that no gate could
    // avoid: it is left out of the slowdown tally and counted apart.
    let visible: Vec<Results> = s
        .iter()
        .map(|r| {
            let mut r = r.clone();
            let before = r.cases.len();
            r.cases
                .retain(|c| !c.notes.iter().any(|n| redraws_nothing(n)));
            out.invisible += before - r.cases.len();
            r
        })
        .collect();
    for run in b {
        let c = compare_with_bases(run, a, opts).map_err(|e| e.to_string())?;
        for metric in METRICS {
            out.same.entry(metric).or_default().add(&c, metric);
        }
        out.same_reports += 1;
        out.false_alarms += usize::from(c.is_regression());
    }
    for run in &visible {
        let c = compare_with_bases(run, a, opts).map_err(|e| e.to_string())?;
        for metric in METRICS {
            out.slowed.entry(metric).or_default().add(&c, metric);
        }
        out.slowed_reports += 1;
        out.caught_on_gpu += usize::from(
            c.regressions(c.options.max_slowdown)
                .iter()
                .any(|d| d.metric == "gpu_ms"),
        );
    }
    Ok(out)
}

/// The one-sided 95 % upper bound on a rate seen `x` times in `n`
/// (Clopper–Pearson): 0 alarms in 30 reports bound the rate at 9.5 %.
pub fn upper_bound(x: usize, n: usize) -> Option<f64> {
    use statrs::distribution::{Beta, ContinuousCDF};
    if n == 0 {
        return None;
    }
    if x >= n {
        return Some(1.0);
    }
    Beta::new(x as f64 + 1.0, (n - x) as f64)
        .ok()
        .map(|b| b.inverse_cdf(0.95))
}

fn pct(x: Option<f64>) -> String {
    x.map_or("–".into(), |r| format!("{:.1} %", r * 100.0))
}

fn median(xs: &[f64]) -> Option<f64> {
    crate::stats::median(xs)
}

/// The table `calibrate-timing` prints and writes.
pub fn table(c: &Calibration, injected: &str, margin: f64) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "| metric | A/A judged | false alarms | A/A declined | {injected}: median ratio | judged | flagged | declined |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|---:|");
    for metric in METRICS {
        let same = c.same.get(metric).cloned().unwrap_or_default();
        let slowed = c.slowed.get(metric).cloned().unwrap_or_default();
        let _ = writeln!(
            out,
            "| {metric} | {} | {} ({}) | {} | {} | {} | {} ({}) | {} |",
            same.judged,
            same.flagged,
            pct(same.rate()),
            same.declined,
            median(&slowed.ratios).map_or("–".into(), |r| format!("{r:.3}")),
            slowed.judged,
            slowed.flagged,
            pct(slowed.rate()),
            slowed.declined,
        );
    }
    let _ = writeln!(
        out,
        "\nPer report: {} of {} A/A reports alarmed (false-alarm rate at most {} at 95 %); \
         {} of {} {injected} reports caught on GPU time.",
        c.false_alarms,
        c.same_reports,
        pct(upper_bound(c.false_alarms, c.same_reports)),
        c.caught_on_gpu,
        c.slowed_reports,
    );
    let _ = writeln!(
        out,
        "\n{} rounds of A (plain), B (plain), S ({injected}); each B and S run against all A runs; \
         flagged = slower beyond noise and by more than {:.0} %. {} slowed case runs left out: the \
         injection redrew nothing in them (a mesh of one draw).",
        c.rounds,
        (margin - 1.0) * 100.0,
        c.invisible
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::SplitMix64;
    use vkgate_schema::{CaseResult, CaseTimings, RunHeader, Samples};
    use vkgate_schema::{Outcome, Verdict};

    fn run(median: f64, seed: u64) -> Results {
        let mut rng = SplitMix64::new(seed);
        let gpu: Vec<f64> = (0..10)
            .map(|_| median * (1.0 + 0.02 * (rng.unit() - 0.5)))
            .collect();
        let mut c = CaseResult::new(
            "m/v/8x8/threads-1/msaa-1/pass-tiled",
            Outcome::Pass,
            Verdict::Pass,
        );
        c.timings = Some(CaseTimings {
            samples: Some(Samples {
                gpu_ms: gpu.clone(),
                frame_ms: gpu,
                record_ms: vec![],
                ..Samples::default()
            }),
            ..CaseTimings::default()
        });
        Results::new(RunHeader::default(), vec![c], 1.0)
    }

    #[test]
    fn a_clear_slowdown_is_flagged_and_identical_runs_are_not() {
        let a: Vec<_> = (0..5)
            .map(|i| run(10.0 * (1.0 + 0.01 * i as f64), i))
            .collect();
        let b: Vec<_> = (0..5)
            .map(|i| run(10.0 * (1.0 + 0.01 * i as f64), 10 + i))
            .collect();
        let s: Vec<_> = (0..5).map(|i| run(13.0, 20 + i)).collect();
        let c = calibrate(&a, &b, &s, &CompareOptions::default()).unwrap();
        assert_eq!(c.same["gpu_ms"].judged, 5);
        assert_eq!(c.same["gpu_ms"].flagged, 0);
        assert_eq!(c.slowed["gpu_ms"].flagged, 5);
        // record_ms has no samples on either side: not judged, not declined.
        assert_eq!(c.same["record_ms"], Tally::default());
        assert_eq!((c.same_reports, c.false_alarms), (5, 0));
        assert_eq!((c.slowed_reports, c.caught_on_gpu), (5, 5));
        let t = table(&c, "slow-gpu=25%", 1.1);
        assert!(t.contains("| gpu_ms | 5 | 0 (0.0 %) | 0 | 1.27"), "{t}");
        assert!(
            t.contains("Per report: 0 of 5 A/A reports alarmed (false-alarm rate at most 45.1 % at 95 %); 5 of 5 slow-gpu=25% reports caught on GPU time."),
            "{t}"
        );
    }

    #[test]
    fn the_upper_bound_is_clopper_pearsons() {
        // 0 of n: 1 - 0.05^(1/n).
        for n in [5, 30, 100] {
            let exact = 1.0 - 0.05f64.powf(1.0 / n as f64);
            assert!((upper_bound(0, n).unwrap() - exact).abs() < 1e-9, "{n}");
        }
        assert!((upper_bound(0, 30).unwrap() - 0.0950).abs() < 1e-3);
        assert_eq!(upper_bound(3, 3), Some(1.0));
        assert_eq!(upper_bound(0, 0), None);
        assert!(upper_bound(1, 30).unwrap() > upper_bound(0, 30).unwrap());
    }
}
