//! `vkgate bench`: Table 2 of the paper vkgate started from (render time at 1–4 recording threads) on the draw-heavy fixture — recording
//! and frame time against thread count, with speedup, parallel efficiency
//! and the Karp–Flatt serial fraction — printed last.

use crate::stats;
use vkgate_schema::{CaseResult, CaseTimings, Results};

/// One row of Table 2.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The case's configuration: its name with `threads-*` for the thread
    /// count (a speedup compares rows of one configuration only).
    pub config: String,
    pub threads: u32,
    pub record_ms: f64,
    pub frame_ms: f64,
    pub gpu_ms: Option<f64>,
    /// The serial part: recording the primary plus submitting.
    pub serial_ms: f64,
    /// After the frame's wait, outside the record time: resetting the
    /// recording threads' pools (median frame; by the pool's threads in
    /// parallel for large pools, by the caller otherwise).
    pub pool_reset_ms: f64,
    /// Slowest worker's own recording time (its span), median frame.
    pub slowest_thread_ms: f64,
    /// Where the record time goes outside the workers, from the frame whose
    /// spans are kept: until the first worker starts (dispatch), between the
    /// first and the last start (start skew), and from the last worker's
    /// end to the end of recording (join).
    pub dispatch_ms: f64,
    pub start_skew_ms: f64,
    /// Between the first and the last worker's finish (same frame): the
    /// load balance's loss, threads idle while the last piece records.
    pub end_spread_ms: f64,
    pub join_ms: f64,
    pub cv: Option<f64>,
    /// How many threads recorded a frame (the median frame; the pool does
    /// not wait for a thread that comes after every piece is claimed).
    pub recording_threads: f64,
    /// Every timed frame's record time, for the speedup's interval.
    pub record_samples: Vec<f64>,
}

fn median_of(
    r: &CaseResult,
    pick: impl Fn(&vkgate_schema::Samples) -> &Vec<f64>,
    single: f64,
) -> f64 {
    r.timings
        .as_ref()
        .and_then(|t| t.samples.as_ref())
        .and_then(|s| stats::median(pick(s)))
        .unwrap_or(single)
}

/// How many threads recorded a case's frames: the median of the per-frame
/// counts where kept, else the distinct threads of the spans kept (the
/// last frame's). The pool does not wait for a thread that comes after
/// every piece is claimed, so this may be fewer than the case's threads.
pub fn recording_threads(t: &CaseTimings) -> Option<f64> {
    let kept = t
        .samples
        .as_ref()
        .and_then(|s| stats::median(&s.recording_threads));
    kept.or_else(|| {
        let threads = breakdown(&t.threads).threads;
        (threads > 0).then_some(threads as f64)
    })
}

/// Where one frame's recording went, from its spans (a piece each, several
/// per thread where the pool balanced the load).
struct Breakdown {
    /// When the first thread started its first piece.
    first_start: f64,
    /// When the last thread to start started its first piece.
    last_start: f64,
    last_end: f64,
    /// When the first thread to finish finished its last piece.
    first_end: f64,
    /// The longest a thread was recording: from its first piece's start to
    /// its last piece's end.
    slowest: f64,
    /// The threads that recorded.
    threads: usize,
}

fn breakdown(spans: &[vkgate_schema::ThreadSpan]) -> Breakdown {
    let mut per_thread: std::collections::HashMap<&str, (f64, f64)> = Default::default();
    for s in spans {
        let e = per_thread
            .entry(&s.thread)
            .or_insert((f64::INFINITY, f64::NEG_INFINITY));
        e.0 = e.0.min(s.start_ms);
        e.1 = e.1.max(s.end_ms);
    }
    let starts = per_thread.values().map(|p| p.0);
    Breakdown {
        first_start: starts.clone().fold(f64::INFINITY, f64::min),
        last_start: starts.fold(0.0, f64::max),
        last_end: per_thread.values().map(|p| p.1).fold(0.0, f64::max),
        first_end: per_thread
            .values()
            .map(|p| p.1)
            .fold(f64::INFINITY, f64::min),
        slowest: per_thread.values().map(|p| p.1 - p.0).fold(0.0, f64::max),
        threads: per_thread.len(),
    }
}

/// Rows for every case of `results` that has timings, by thread count.
pub fn table_rows(results: &Results) -> Vec<Row> {
    let mut rows: Vec<Row> = results
        .cases
        .iter()
        .filter_map(|r| {
            let t = r.timings.as_ref()?;
            let key = r.key.as_ref()?;
            let threads = key.threads;
            let b = breakdown(&t.threads);
            let finite = |v: f64| if v.is_finite() { v.max(0.0) } else { 0.0 };
            Some(Row {
                config: crate::measure::scaling::config_of(key),
                dispatch_ms: finite(b.first_start),
                start_skew_ms: finite(b.last_start - b.first_start),
                end_spread_ms: finite(b.last_end - b.first_end),
                join_ms: finite(t.record_ms - b.last_end),
                threads,
                record_ms: median_of(r, |s| &s.record_ms, t.record_ms),
                frame_ms: median_of(r, |s| &s.frame_ms, 0.0),
                gpu_ms: t
                    .samples
                    .as_ref()
                    .and_then(|s| stats::median(&s.gpu_ms))
                    .or(t.gpu_ms),
                serial_ms: t.primary_record_ms + t.submit_ms,
                pool_reset_ms: t.pool_reset_ms,
                slowest_thread_ms: b.slowest,
                cv: t.samples.as_ref().and_then(|s| stats::cv(&s.record_ms)),
                recording_threads: recording_threads(t).unwrap_or(0.0),
                record_samples: t
                    .samples
                    .as_ref()
                    .map(|s| s.record_ms.clone())
                    .unwrap_or_default(),
            })
        })
        .collect();
    rows.sort_by(|a, b| a.config.cmp(&b.config).then(a.threads.cmp(&b.threads)));
    rows
}

/// Table 2 as markdown, with the paper's numbers beside ours: one table
/// per configuration (a suite with several MSAA levels, say), each speedup
/// against the one-thread row of its own configuration.
pub fn table(rows: &[Row], cores: usize) -> String {
    let mut configs: Vec<&str> = rows.iter().map(|r| r.config.as_str()).collect();
    configs.dedup();
    let mut s = String::new();
    for config in &configs {
        let group: Vec<&Row> = rows.iter().filter(|r| r.config == *config).collect();
        if configs.len() > 1 {
            s += &format!("\n### {config}\n\n");
        }
        s += &config_table(&group);
    }
    s += &format!(
        "\nseed (Table 2, 4M-vertex mesh, time to first frame): 454.07 / 233.85 / 173.52 / 125.22 ms at 1–4 threads = 1.94× / 2.61× / 3.63×. Cores here: {cores}.\n"
    );
    s
}

/// One configuration's rows as a markdown table.
fn config_table(rows: &[&Row]) -> String {
    let base = rows.iter().find(|r| r.threads == 1).map(|r| r.record_ms);
    let base_samples = rows
        .iter()
        .find(|r| r.threads == 1)
        .map_or(&[][..], |r| &r.record_samples[..]);
    let mut s = String::from(
        "| threads | record ms (median) | speedup | speedup, 95 % lower bound | efficiency | serial fraction (Karp–Flatt) | dispatch ms | start skew ms | slowest worker ms | end spread ms | join ms | primary+submit ms | pool reset ms (after the wait) | frame ms | GPU ms | record CV | threads that recorded (median frame) |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let (sp, eff, kf) = match base {
            Some(b) if r.record_ms > 0.0 => {
                let sp = stats::speedup(b, r.record_ms);
                let kf = stats::amdahl_serial_fraction(sp, r.threads)
                    .map_or("–".into(), |f| format!("{:.1} %", f * 100.0));
                (
                    format!("{sp:.2}×"),
                    format!(
                        "{:.0} %",
                        100.0 * stats::parallel_efficiency(b, r.record_ms, r.threads)
                    ),
                    kf,
                )
            }
            _ => ("–".into(), "–".into(), "–".into()),
        };
        // The speedup's bootstrap interval over the frames (t1 / tn with
        // both resampled): the acceptance is judged on its lower end.
        let lo = stats::ratio_ci(
            base_samples,
            &r.record_samples,
            0.95,
            2000,
            stats::DEFAULT_SEED,
        )
        .filter(|_| r.threads != 1)
        .map_or("–".into(), |e| format!("{:.2}×", e.lo));
        s += &format!(
            "| {} | {:.3} | {sp} | {lo} | {eff} | {kf} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {} | {} |\n",
            r.threads,
            r.record_ms,
            r.dispatch_ms,
            r.start_skew_ms,
            r.slowest_thread_ms,
            r.end_spread_ms,
            r.join_ms,
            r.serial_ms,
            r.pool_reset_ms,
            r.frame_ms,
            r.gpu_ms.map_or("n/a".into(), |g| format!("{g:.3}")),
            r.cv.map_or("–".into(), |c| format!("{:.1} %", c * 100.0)),
            r.recording_threads,
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use vkgate_schema::ThreadSpan;

    /// Several pieces per thread: the slowest thread is measured from its
    /// first piece's start to its last piece's end, the skew between the
    /// threads' first starts.
    #[test]
    fn breakdown_groups_pieces_by_thread() {
        let spans = [
            ThreadSpan::new("A", "0x1", 0, 10, 0.05, 0.30),
            ThreadSpan::new("B", "0x2", 10, 10, 0.12, 0.40),
            ThreadSpan::new("A", "0x1", 20, 10, 0.31, 0.90),
            ThreadSpan::new("B", "0x2", 30, 10, 0.41, 0.70),
        ];
        let b = breakdown(&spans);
        assert_eq!(
            (b.first_start, b.last_start, b.first_end, b.last_end),
            (0.05, 0.12, 0.70, 0.90)
        );
        assert!((b.slowest - 0.85).abs() < 1e-12, "{}", b.slowest);
        assert_eq!(b.threads, 2);
        let none = breakdown(&[]);
        assert_eq!(none.slowest, 0.0);
    }

    /// The speedup's lower bound comes from the frames: two threads twice
    /// as fast with a few percent of noise are at least 1.8x, and a row
    /// without samples has no bound.
    #[test]
    fn table_gives_the_speedups_lower_bound() {
        let row = |threads: u32, ms: f64, samples: Vec<f64>| Row {
            config: "grid/top/512x512/threads-*/msaa-1/pass-tiled".into(),
            threads,
            record_ms: ms,
            frame_ms: ms,
            gpu_ms: None,
            serial_ms: 0.0,
            pool_reset_ms: 0.25,
            slowest_thread_ms: ms,
            dispatch_ms: 0.0,
            start_skew_ms: 0.0,
            end_spread_ms: 0.0,
            join_ms: 0.0,
            cv: None,
            recording_threads: f64::from(threads),
            record_samples: samples,
        };
        let noisy = |m: f64| {
            (0..50)
                .map(|i| m * (1.0 + 0.03 * ((i % 7) as f64 - 3.0) / 3.0))
                .collect()
        };
        let t = table(
            &[
                row(1, 10.0, noisy(10.0)),
                row(2, 5.0, noisy(5.0)),
                row(4, 3.0, vec![]),
            ],
            4,
        );
        let line = |n: &str| {
            t.lines()
                .find(|l| l.starts_with(&format!("| {n} |")))
                .unwrap()
                .to_string()
        };
        let cell = |l: &str, i: usize| l.split('|').nth(i).unwrap().trim().to_string();
        let lo: f64 = cell(&line("2"), 4).trim_end_matches('×').parse().unwrap();
        assert!((1.8..=2.0).contains(&lo), "{t}");
        assert_eq!(cell(&line("1"), 4), "–");
        assert_eq!(cell(&line("4"), 4), "–");
        assert!(!t.contains("###"), "one configuration, no headings: {t}");
    }

    /// Two MSAA levels: each configuration's speedups are against its own
    /// one-thread row (the second one-thread row was shown as 0.93x of the
    /// first before), under a heading of its own.
    #[test]
    fn each_configuration_has_its_own_table_and_base() {
        let row = |config: &str, threads: u32, ms: f64| Row {
            config: config.into(),
            threads,
            record_ms: ms,
            frame_ms: ms,
            gpu_ms: None,
            serial_ms: 0.0,
            pool_reset_ms: 0.0,
            slowest_thread_ms: ms,
            dispatch_ms: 0.0,
            start_skew_ms: 0.0,
            end_spread_ms: 0.0,
            join_ms: 0.0,
            cv: None,
            recording_threads: f64::from(threads),
            record_samples: vec![],
        };
        let (one, four) = ("seed/msaa-1", "seed/msaa-4");
        let t = table(
            &[
                row(one, 1, 2.0),
                row(one, 2, 1.0),
                row(four, 1, 4.0),
                row(four, 2, 1.0),
            ],
            16,
        );
        insta::assert_snapshot!(t);
    }
}
