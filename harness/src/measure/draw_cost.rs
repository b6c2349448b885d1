//! `vkgate bench --floor`: what one recorded draw costs, against the floor.
//!
//! The floor is the same calls (SPEC: a push constant and an indexed draw
//! per draw, plus the binds where material or index width change) issued
//! from a plan made before the timing starts (`Recorder::Floor` in the
//! renderer), on the same device and the same thread count of one. What
//! vkgate records above it is its own work around the calls. Both are
//! measured in one process, interleaved round by round (floor, pool,
//! scoped, floor, …) so that drift on a shared machine falls on all of them,
//! and the pictures must be equal bit for bit: the floor draws what vkgate
//! draws, or its timing means nothing.

use crate::gate::runner::render_config::{render_config, SceneCache, SceneSpec};
use crate::gate::suite::Case;
use crate::measure::scaling::{interleave, FRAMES_PER_ROUND};
use crate::stats;
use vkgate_renderer::{Recorder, RenderConfig, Renderer};

/// One recorder's samples: record wall time per frame, in ms.
#[derive(Clone, Debug)]
pub struct Measured {
    pub recorder: Recorder,
    pub record_ms: Vec<f64>,
}

/// The floor measurement of one case.
#[derive(Clone, Debug)]
pub struct DrawCost {
    pub case: String,
    pub draws: usize,
    pub rounds: u32,
    /// Floor first, then the recorders compared with it.
    pub measured: Vec<Measured>,
}

const RECORDERS: [Recorder; 3] = [Recorder::Floor, Recorder::Pool, Recorder::Scoped];

/// Measures `case` (a one-thread case) with every recorder, `frames` timed
/// frames each, interleaved in rounds; `scenes` keeps the scene uploaded
/// (bench's other measurements of the same mesh share it).
pub fn measure(
    renderer: &mut Renderer,
    scenes: &mut SceneCache,
    case: &Case,
    frames: u32,
) -> Result<DrawCost, crate::measure::error::MeasureError> {
    if case.threads != 1 {
        return Err(format!("{}: the floor is measured on one thread", case.name).into());
    }
    let (id, bounds) = scenes.upload(renderer, &SceneSpec::of(case))?;
    let base = render_config(case, &bounds, FRAMES_PER_ROUND, case.timeout);
    let mut configs: Vec<RenderConfig> = RECORDERS
        .iter()
        .map(|&recorder| RenderConfig {
            recorder,
            ..base.clone()
        })
        .collect();
    let r = interleave(
        renderer,
        id,
        &mut configs,
        frames,
        |i| format!("{} ({:?} recorder)", case.name, RECORDERS[i]),
        |i| {
            format!(
                "{}: the {:?} recorder drew a different picture than the floor: the floor does not record the same calls",
                case.name, RECORDERS[i]
            )
        },
    )?;
    Ok(DrawCost {
        case: case.name.clone(),
        draws: r.draws,
        rounds: r.rounds,
        measured: RECORDERS
            .iter()
            .zip(r.record_ms)
            .map(|(&recorder, record_ms)| Measured {
                recorder,
                record_ms,
            })
            .collect(),
    })
}

/// One thread count's floor and vkgate, measured side by side.
#[derive(Clone, Debug)]
pub struct AtThreads {
    pub threads: u32,
    /// Floor, then vkgate's pool: record wall time per frame (ms).
    pub record_ms: [Vec<f64>; 2],
    /// Floor, then vkgate's pool: thread time per draw per frame (ns; see
    /// `scaling::Rounds::thread_ns_per_draw`).
    pub thread_ns_per_draw: [Vec<f64>; 2],
}

/// The floor against vkgate at every thread count of one configuration.
#[derive(Clone, Debug)]
pub struct ByThreads {
    pub group: String,
    /// This host's cores: beyond them threads take turns, and their spans
    /// include the turns they wait.
    pub cores: usize,
    pub draws: usize,
    pub rounds: u32,
    pub measured: Vec<AtThreads>,
}

/// Measures the floor and vkgate's pool at each thread count of `cases`
/// (one configuration, from `scaling::groups`), `frames` timed frames
/// each, all interleaved in rounds; every picture must be the first one's.
/// Whether the driver's calls cost more when more threads issue them at
/// once is what the floor's thread time per draw says: no recorder can
/// scale past that.
pub fn measure_threads(
    renderer: &mut Renderer,
    scenes: &mut SceneCache,
    cases: &[&Case],
    frames: u32,
) -> Result<ByThreads, crate::measure::error::MeasureError> {
    let first = cases.first().ok_or("no cases to measure")?;
    let (id, bounds) = scenes.upload(renderer, &SceneSpec::of(first))?;
    let mut configs: Vec<RenderConfig> = cases
        .iter()
        .flat_map(|c| {
            let base = render_config(c, &bounds, FRAMES_PER_ROUND, c.timeout);
            [Recorder::Floor, Recorder::Pool].map(|recorder| RenderConfig {
                recorder,
                ..base.clone()
            })
        })
        .collect();
    let label = |i: usize| format!("{} ({:?} recorder)", cases[i / 2].name, configs_recorder(i));
    let r = interleave(renderer, id, &mut configs, frames, label, |i| {
        format!(
            "{}: the {:?} recorder drew a different picture than the floor on one thread",
            cases[i / 2].name,
            configs_recorder(i)
        )
    })?;
    // Configurations come in pairs, floor then pool, by thread count.
    let pair = |it: &mut std::vec::IntoIter<Vec<f64>>| -> [Vec<f64>; 2] {
        [it.next().unwrap_or_default(), it.next().unwrap_or_default()]
    };
    let (mut record, mut per_draw) = (r.record_ms.into_iter(), r.thread_ns_per_draw.into_iter());
    let measured = cases
        .iter()
        .map(|c| AtThreads {
            threads: c.threads,
            record_ms: pair(&mut record),
            thread_ns_per_draw: pair(&mut per_draw),
        })
        .collect();
    Ok(ByThreads {
        group: crate::measure::scaling::group_name(first),
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        draws: r.draws,
        rounds: r.rounds,
        measured,
    })
}

/// Configuration `i` of [`measure_threads`]: floor and pool alternate.
fn configs_recorder(i: usize) -> Recorder {
    [Recorder::Floor, Recorder::Pool][i % 2]
}

/// [`measure_threads`] as a markdown section.
pub fn threads_table(b: &ByThreads) -> String {
    let mut s = format!(
        "\n## The cost of a draw by thread count: {} ({} draws, {} rounds of {} frames per thread count and recorder, interleaved)\n\n\
         Thread time per draw is the recording threads' busy time summed, over the draws: flat if the driver's calls cost the same however many threads issue them. \
         The floor's speedup bound is the thread count times its one-thread cost over its cost at that count, up to the host's {} cores.\n\n\
         | threads | floor: thread ns per draw | vkgate: thread ns per draw | floor speedup bound | floor record ms | vkgate record ms | vkgate against the floor (95 % CI) |\n\
         |---:|---:|---:|---:|---:|---:|---:|\n",
        b.group, b.draws, b.rounds, FRAMES_PER_ROUND, b.cores
    );
    let med = |v: &[f64]| stats::median(v).unwrap_or(f64::NAN);
    let one = b
        .measured
        .first()
        .map_or(f64::NAN, |m| med(&m.thread_ns_per_draw[0]));
    for m in &b.measured {
        let [floor_ns, pool_ns] = [med(&m.thread_ns_per_draw[0]), med(&m.thread_ns_per_draw[1])];
        let bound = if m.threads as usize <= b.cores {
            format!("{:.2}×", f64::from(m.threads) * one / floor_ns)
        } else {
            "– (more threads than cores)".into()
        };
        let vs = stats::ratio_ci(
            &m.record_ms[1],
            &m.record_ms[0],
            0.95,
            2000,
            stats::DEFAULT_SEED,
        )
        .map_or("–".into(), |r| {
            format!("{:.2}× [{:.2}, {:.2}]", r.ratio, r.lo, r.hi)
        });
        s += &format!(
            "| {} | {floor_ns:.1} | {pool_ns:.1} | {bound} | {:.3} | {:.3} | {vs} |\n",
            m.threads,
            med(&m.record_ms[0]),
            med(&m.record_ms[1]),
        );
    }
    s
}

fn name(r: Recorder) -> &'static str {
    match r {
        Recorder::Floor => "floor (planned calls only)",
        Recorder::Pool => "vkgate (pool, the default)",
        Recorder::Scoped => "vkgate (scoped threads)",
    }
}

/// The measurement as a markdown section: ns per draw and each recorder's
/// ratio to the floor with a 95 % bootstrap interval.
pub fn table(c: &DrawCost) -> String {
    let mut s = format!(
        "\n## The cost of a draw: {} ({} draws, 1 thread, {} rounds of {} frames per recorder, interleaved)\n\n| recorder | record ms (median) | ns per draw | against the floor (95 % CI) |\n|---|---:|---:|---:|\n",
        c.case, c.draws, c.rounds, FRAMES_PER_ROUND
    );
    let floor = &c.measured[0].record_ms;
    for m in &c.measured {
        let med = stats::median(&m.record_ms).unwrap_or(f64::NAN);
        let ns = med * 1e6 / c.draws.max(1) as f64;
        let vs = if m.recorder == Recorder::Floor {
            "1".to_string()
        } else {
            stats::ratio_ci(&m.record_ms, floor, 0.95, 2000, stats::DEFAULT_SEED)
                .map_or("–".into(), |r| {
                    format!("{:.2}× [{:.2}, {:.2}]", r.ratio, r.lo, r.hi)
                })
        };
        s += &format!("| {} | {med:.3} | {ns:.1} | {vs} |\n", name(m.recorder));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_states_ns_per_draw_and_the_ratio_to_the_floor() {
        let c = DrawCost {
            case: "grid/top/512x512/threads-1/msaa-1/pass-tiled".into(),
            draws: 20_000,
            rounds: 4,
            measured: vec![
                Measured {
                    recorder: Recorder::Floor,
                    record_ms: vec![1.0, 1.0, 1.1, 0.9],
                },
                Measured {
                    recorder: Recorder::Pool,
                    record_ms: vec![1.2, 1.2, 1.3, 1.1],
                },
                Measured {
                    recorder: Recorder::Scoped,
                    record_ms: vec![2.0, 2.0, 2.0, 2.0],
                },
            ],
        };
        insta::assert_snapshot!(table(&c));
    }

    #[test]
    fn by_threads_table_bounds_the_speedup_by_the_floors_cost_up_to_the_cores() {
        let at = |threads: u32, floor_ns: f64, pool_ns: f64| AtThreads {
            threads,
            record_ms: [
                vec![2.0 / f64::from(threads); 4],
                vec![2.4 / f64::from(threads); 4],
            ],
            thread_ns_per_draw: [vec![floor_ns; 4], vec![pool_ns; 4]],
        };
        let b = ByThreads {
            group: "grid/top/512x512/threads-*/msaa-1/pass-tiled".into(),
            cores: 4,
            draws: 20_000,
            rounds: 4,
            measured: vec![
                at(1, 100.0, 120.0),
                at(4, 125.0, 150.0),
                at(8, 200.0, 240.0),
            ],
        };
        let t = threads_table(&b);
        // 4 threads whose calls cost 1.25x as much: at most 3.2x.
        assert!(t.contains("| 4 | 125.0 | 150.0 | 3.20× |"), "{t}");
        assert!(
            t.contains("| 8 | 200.0 | 240.0 | – (more threads than cores) |"),
            "{t}"
        );
        insta::assert_snapshot!(t);
    }
}
