//! `vkgate bench`'s interleaved speedup: the suite's thread counts of one
//! configuration measured in one process, round by round (1 thread, 2, 4,
//! …, 1 thread, 2, …), beside Table 2.
//!
//! Table 2 runs each thread count as its own case, one after another, so a
//! slow minute on a shared machine falls on one thread count and not on the
//! others: on this project's 2-vCPU VM the one-thread record median moved
//! from 2.2 to 4.2 ms between six runs of the same binary. Interleaving puts
//! any drift on every thread count alike, as `bench --floor` does for the
//! recorders. Every picture must equal the first bit for bit, so a thread
//! count that draws something else fails the measurement instead of timing
//! it.

use crate::gate::runner::render_config::{render_config, SceneCache, SceneSpec};
use crate::gate::suite::Case;
use crate::stats;
use vkgate_renderer::{RenderConfig, Renderer};

/// Frames per thread count per round: a few, so that the thread counts
/// alternate often.
pub const FRAMES_PER_ROUND: u32 = 5;

/// One configuration's measurement.
#[derive(Clone, Debug, PartialEq)]
pub struct Scaling {
    /// The cases' common name, `threads-*` in place of the thread count.
    pub group: String,
    pub draws: usize,
    pub rounds: u32,
    /// By thread count, ascending; the first is one thread.
    pub measured: Vec<(u32, Vec<f64>)>,
}

/// `case`'s name with its thread count replaced by `*`.
pub fn group_name(case: &Case) -> String {
    config_of(&case.key())
}

/// A case's name with its thread count replaced by `*`: its
/// configuration, from its key (no name is taken apart).
pub fn config_of(key: &vkgate_schema::CaseKey) -> String {
    format!(
        "{}/{}/{}x{}/threads-*/msaa-{}/pass-{}",
        key.fixture, key.view, key.size[0], key.size[1], key.msaa, key.pass
    )
}

/// The configurations of `cases` that can be measured: those with a
/// one-thread case and at least one other thread count, each with its
/// cases by thread count.
pub fn groups<'a>(cases: &[&'a Case]) -> Vec<Vec<&'a Case>> {
    let mut by: std::collections::BTreeMap<String, Vec<&Case>> = Default::default();
    for &c in cases {
        by.entry(group_name(c)).or_default().push(c);
    }
    by.into_values()
        .filter_map(|mut g| {
            g.sort_by_key(|c| c.threads);
            g.dedup_by_key(|c| c.threads);
            (g.len() > 1 && g[0].threads == 1).then_some(g)
        })
        .collect()
}

/// What rounds of interleaved rendering measured.
pub struct Rounds {
    /// Per configuration, every timed frame's record time (ms).
    pub record_ms: Vec<Vec<f64>>,
    /// Per configuration, every timed frame's thread time per draw (ns):
    /// the recording threads' busy time (their spans, less any pool reset)
    /// summed, over the draws. Equal across thread counts when the calls
    /// cost the same however many threads issue them.
    pub thread_ns_per_draw: Vec<Vec<f64>>,
    /// Draws per frame.
    pub draws: usize,
    pub rounds: u32,
}

/// Renders scene `id` with each of `configs` in turn, [`FRAMES_PER_ROUND`]
/// frames each, round after round until about `frames` frames each are
/// timed (two rounds at least). Every picture must equal the first one:
/// `label(i)` names configuration `i` in a render error, `differs(i)` says
/// what another picture from it means. `bench --floor` shares this.
pub fn interleave(
    renderer: &mut Renderer,
    id: vkgate_renderer::SceneId,
    configs: &mut [RenderConfig],
    frames: u32,
    label: impl Fn(usize) -> String,
    differs: impl Fn(usize) -> String,
) -> Result<Rounds, crate::measure::error::MeasureError> {
    let rounds = frames.div_ceil(FRAMES_PER_ROUND).max(2);
    let mut record_ms = vec![vec![]; configs.len()];
    let mut thread_ns_per_draw = vec![vec![]; configs.len()];
    let mut picture: Option<image::RgbaImage> = None;
    let mut draws = 0;
    for cfg in configs.iter_mut() {
        cfg.frames = FRAMES_PER_ROUND;
    }
    for _ in 0..rounds {
        for (i, cfg) in configs.iter().enumerate() {
            let frame = renderer
                .render(id, cfg)
                .map_err(|e| format!("{}: {e}", label(i)))?;
            draws = frame
                .timings
                .last()
                .map_or(0, |t| t.threads.iter().map(|s| s.draws).sum());
            record_ms[i].extend(frame.timings.iter().map(|t| t.record_ms));
            thread_ns_per_draw[i].extend(frame.timings.iter().map(|t| {
                let busy: f64 = t
                    .threads
                    .iter()
                    .map(|s| s.end_ms - s.start_ms - s.reset_ms)
                    .sum();
                busy * 1e6 / draws.max(1) as f64
            }));
            match &picture {
                None => picture = Some(frame.picture().clone()),
                Some(p) if p != frame.picture() => return Err(differs(i).into()),
                Some(_) => {}
            }
        }
    }
    Ok(Rounds {
        record_ms,
        thread_ns_per_draw,
        draws,
        rounds,
    })
}

/// Measures one configuration's thread counts (`cases`, from [`groups`]),
/// `frames` timed frames each, interleaved in rounds; `scenes` keeps the
/// scenes uploaded for the next configuration (another MSAA level of the
/// same mesh loads it once).
pub fn measure(
    renderer: &mut Renderer,
    scenes: &mut SceneCache,
    cases: &[&Case],
    frames: u32,
) -> Result<Scaling, crate::measure::error::MeasureError> {
    let first = cases.first().ok_or("no cases to measure")?;
    let (id, bounds) = scenes.upload(renderer, &SceneSpec::of(first))?;
    let mut configs: Vec<RenderConfig> = cases
        .iter()
        .map(|c| render_config(c, &bounds, FRAMES_PER_ROUND, c.timeout))
        .collect();
    let r = interleave(
        renderer,
        id,
        &mut configs,
        frames,
        |i| cases[i].name.clone(),
        |i| {
            format!(
                "{}: the picture differs from {}'s: recording on {} threads changed what was drawn",
                cases[i].name, first.name, cases[i].threads
            )
        },
    )?;
    Ok(Scaling {
        group: group_name(first),
        draws: r.draws,
        rounds: r.rounds,
        measured: cases.iter().map(|c| c.threads).zip(r.record_ms).collect(),
    })
}

/// The measurement as a markdown section: each thread count's record
/// median and its speedup over one thread with a 95 % bootstrap interval.
pub fn table(s: &Scaling) -> String {
    let mut out = format!(
        "\n## Speedup, interleaved: {} ({} draws, {} rounds of {} frames per thread count)\n\n| threads | record ms (median) | speedup | 95 % CI |\n|---:|---:|---:|---:|\n",
        s.group, s.draws, s.rounds, FRAMES_PER_ROUND
    );
    let one = s.measured.first().map_or(&[][..], |m| &m.1[..]);
    for (threads, samples) in &s.measured {
        let median = stats::median(samples).map_or("–".into(), |m| format!("{m:.3}"));
        let (speedup, ci) = if *threads == 1 {
            ("1".to_string(), "–".to_string())
        } else {
            stats::ratio_ci(one, samples, 0.95, 2000, stats::DEFAULT_SEED).map_or(
                ("–".into(), "–".into()),
                |r| {
                    (
                        format!("{:.2}×", r.ratio),
                        format!("[{:.2}, {:.2}]", r.lo, r.hi),
                    )
                },
            )
        };
        out += &format!("| {threads} | {median} | {speedup} | {ci} |\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gate::suite::Suite;

    fn bench_suite() -> Suite {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures");
        Suite::load(&root.join("bench.toml")).expect("fixtures/bench.toml loads")
    }

    /// The bench grid's thread counts form one configuration, by thread
    /// count; a configuration without a one-thread case has no speedup.
    #[test]
    fn thread_counts_of_one_configuration_form_a_group() {
        let suite = bench_suite();
        let cases: Vec<&Case> = suite.cases().iter().collect();
        let g = groups(&cases);
        assert_eq!(g.len(), 1);
        let threads: Vec<u32> = g[0].iter().map(|c| c.threads).collect();
        assert_eq!(threads, [1, 2, 4, 8, 16]);
        assert_eq!(
            group_name(g[0][1]),
            "grid/top/512x512/threads-*/msaa-1/pass-tiled"
        );
        let without_one: Vec<&Case> = cases.iter().copied().filter(|c| c.threads > 1).collect();
        assert!(groups(&without_one).is_empty());
        assert!(groups(&cases[..1]).is_empty(), "one thread count alone");
    }

    #[test]
    fn table_gives_each_speedup_with_its_interval() {
        let noisy = |m: f64| -> Vec<f64> {
            (0..30)
                .map(|i| m * (1.0 + 0.02 * ((i % 5) as f64 - 2.0)))
                .collect()
        };
        let s = Scaling {
            group: "grid/top/512x512/threads-*/msaa-1/pass-tiled".into(),
            draws: 20_000,
            rounds: 6,
            measured: vec![(1, noisy(4.0)), (2, noisy(2.0)), (4, vec![])],
        };
        insta::assert_snapshot!(table(&s));
    }
}
