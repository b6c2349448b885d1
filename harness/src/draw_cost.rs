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

use crate::runner::render_config::{render_config, SceneCache, SceneSpec};
use crate::scaling::{interleave, FRAMES_PER_ROUND};
use crate::stats;
use crate::suite::Case;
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
/// frames each, interleaved in rounds.
pub fn measure(renderer: &mut Renderer, case: &Case, frames: u32) -> Result<DrawCost, String> {
    if case.threads != 1 {
        return Err(format!(
            "{}: the floor is measured on one thread",
            case.name
        ));
    }
    let (id, bounds) = SceneCache::default().upload(renderer, &SceneSpec::of(case))?;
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
}
