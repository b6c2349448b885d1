//! The frame's GPU timestamps, defined once: where in the primary each
//! query is written (its index and stage, [`Stamp`]), and the spans
//! between them that the timings report ([`SEGMENTS`]: their names, what
//! each measures, which plans have it). `commands::primary` writes the
//! stamps, the renderer reads them back and [`decode`]s them into
//! `FrameTimings::gpu_ms` and `gpu_segments`; a span whose ends the
//! primary does not write cannot be reported, nor one the table lacks.

use crate::pass::PassKind;
use crate::render_pass::Plan;
use ash::vk;

/// A timestamp of the frame's primary, in recording order: its query index
/// is its position.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Stamp {
    /// The start of the frame's work (after the global barrier and the
    /// queries' reset, which are not timed).
    Start = 0,
    /// Before the pass: after `load`'s clear and the poisoned `dont-care`
    /// variant's pre-pass.
    BeforePass = 1,
    /// After the pass (with `subpass`'s post effect in its subpass 1).
    AfterPass = 2,
    /// After the separate resolve of `baseline` and `load` at MSAA.
    AfterResolve = 3,
    /// After `two-pass`'s post pass.
    AfterPost = 4,
    /// The end of the frame's work.
    End = 5,
}

/// Every stamp, in query order.
pub(crate) const STAMPS: [Stamp; 6] = [
    Stamp::Start,
    Stamp::BeforePass,
    Stamp::AfterPass,
    Stamp::AfterResolve,
    Stamp::AfterPost,
    Stamp::End,
];

/// Timestamp queries per frame: one per stamp.
pub(crate) const QUERIES: u32 = STAMPS.len() as u32;

impl Stamp {
    pub(crate) fn query(self) -> u32 {
        self as u32
    }

    /// The stage the timestamp is written at: the first at the top of the
    /// pipe (before any of the frame's work begins), every later one at the
    /// bottom (once the work recorded before it has finished), so that a
    /// span is the work between its two stamps.
    pub(crate) fn stage(self) -> vk::PipelineStageFlags {
        match self {
            Stamp::Start => vk::PipelineStageFlags::TOP_OF_PIPE,
            _ => vk::PipelineStageFlags::BOTTOM_OF_PIPE,
        }
    }
}

/// A span between two stamps that the timings report, where the plan has
/// the work it measures.
pub(crate) struct Segment {
    pub name: &'static str,
    pub from: Stamp,
    pub to: Stamp,
    pub has: fn(&Plan) -> bool,
}

/// The whole frame's GPU time (`FrameTimings::gpu_ms`).
pub(crate) const FRAME: (Stamp, Stamp) = (Stamp::Start, Stamp::End);

/// The spans `FrameTimings::gpu_segments` reports, in this order.
pub(crate) const SEGMENTS: [Segment; 4] = [
    // `load`'s vkCmdClearColorImage of the colour image before the pass.
    // (The poisoned `dont-care` variant's pre-pass lies here too, but is no
    // work of a correct frame: it is not reported.)
    Segment {
        name: "clear",
        from: Stamp::Start,
        to: Stamp::BeforePass,
        has: |p| p.kind == PassKind::Load,
    },
    // The render pass: every secondary's draws, the resolve attachment and
    // `subpass`'s post effect (or dynamic rendering's equivalent).
    Segment {
        name: "pass",
        from: Stamp::BeforePass,
        to: Stamp::AfterPass,
        has: |_| true,
    },
    // vkCmdResolveImage of the MSAA colour after the pass.
    Segment {
        name: "resolve",
        from: Stamp::AfterPass,
        to: Stamp::AfterResolve,
        has: Plan::resolves_outside,
    },
    // `two-pass`'s second pass: the post effect reading the stored picture.
    Segment {
        name: "post",
        from: Stamp::AfterResolve,
        to: Stamp::AfterPost,
        has: |p| p.kind == PassKind::TwoPass,
    },
];

/// The frame's GPU time and the segments `plan` has, in milliseconds, from
/// the raw query results: ticks of `period_ns` of which the low
/// `valid_bits` are valid (a counter that wrapped between two stamps still
/// gives their difference).
pub(crate) fn decode(
    raw: &[u64; QUERIES as usize],
    valid_bits: u32,
    period_ns: f32,
    plan: &Plan,
) -> (f64, Vec<(String, f64)>) {
    let mask = if valid_bits >= 64 {
        u64::MAX
    } else {
        (1u64 << valid_bits) - 1
    };
    let period = period_ns as f64;
    let ms = |from: Stamp, to: Stamp| {
        let (a, b) = (raw[from.query() as usize], raw[to.query() as usize]);
        ((b & mask).wrapping_sub(a & mask) & mask) as f64 * period / 1e6
    };
    let segments = SEGMENTS
        .iter()
        .filter(|s| (s.has)(plan))
        .map(|s| (s.name.to_string(), ms(s.from, s.to)))
        .collect();
    (ms(FRAME.0, FRAME.1), segments)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attachment::DepthFormat;
    use crate::sample_count::SampleCount;

    fn plan(kind: PassKind, samples: SampleCount) -> Plan {
        Plan {
            kind,
            samples,
            poisoned: false,
            sync_fault: None,
            depth_format: DepthFormat::D32Sfloat,
        }
    }

    #[test]
    fn stamps_are_their_query_indices() {
        for (i, s) in STAMPS.iter().enumerate() {
            assert_eq!(s.query() as usize, i);
        }
        // Each segment runs forward, and the frame spans every stamp.
        for s in &SEGMENTS {
            assert!(s.from.query() < s.to.query(), "{}", s.name);
        }
        assert_eq!((FRAME.0, FRAME.1), (STAMPS[0], STAMPS[STAMPS.len() - 1]));
    }

    #[test]
    fn segments_per_plan_and_their_times() {
        // 1 ms per stamp at a 1 ns period: a segment is 1 ms, the frame 5.
        let raw = [0, 1, 2, 3, 4, 5].map(|i: u64| i * 1_000_000);
        let names = |p: &Plan| -> Vec<String> {
            decode(&raw, 64, 1.0, p)
                .1
                .into_iter()
                .map(|(n, _)| n)
                .collect()
        };
        assert_eq!(names(&plan(PassKind::Tiled, SampleCount::X4)), ["pass"]);
        assert_eq!(
            names(&plan(PassKind::Load, SampleCount::X4)),
            ["clear", "pass", "resolve"]
        );
        assert_eq!(
            names(&plan(PassKind::Load, SampleCount::X1)),
            ["clear", "pass"]
        );
        assert_eq!(
            names(&plan(PassKind::TwoPass, SampleCount::X1)),
            ["pass", "post"]
        );
        assert_eq!(
            names(&plan(PassKind::Baseline, SampleCount::X2)),
            ["pass", "resolve"]
        );
        let (frame, segments) = decode(&raw, 64, 1.0, &plan(PassKind::Load, SampleCount::X4));
        assert_eq!(frame, 5.0);
        assert!(segments.iter().all(|(_, ms)| *ms == 1.0));
    }

    #[test]
    fn a_counter_that_wraps_still_gives_the_difference() {
        // 8 valid bits: from 250 to 4 (260 wrapped) is 10 ticks.
        let raw = [250, 250, 260, 260, 260, 260];
        let (frame, segments) = decode(&raw, 8, 1e6, &plan(PassKind::Tiled, SampleCount::X1));
        assert_eq!(frame, 10.0);
        assert_eq!(segments, [("pass".to_string(), 10.0)]);
    }
}
