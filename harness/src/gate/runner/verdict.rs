//! The run's second half, in the parent: the checks that need every case's
//! result (equivalence groups, timing bounds), then the judgement of every
//! case they changed through the expectations.
//!
//! Data flows one way: a worker answers with an attempt; the parent journals
//! it at once (`case` record); once every case has finished, these checks
//! run on the attempts and each case they changed is journaled again as a
//! `verdict` record. Replaying the journal therefore gives results.json.

use crate::gate::compare;
use crate::gate::judge::{judge, Attempts, Expected, Findings};
use std::collections::BTreeMap;
use std::path::Path;
use vkgate_renderer::PassKind;
use vkgate_schema::Outcome;
pub use vkgate_schema::VerdictRecord;
use vkgate_schema::{CaseResult, Equivalence};

/// Which cases must draw one picture: fixture, view, size and MSAA, within
/// the plain or the post-processed family. Threads and the pass
/// configuration are left out on purpose: neither may change the picture.
/// `None` for a result that is not a suite case, or a pass unknown here.
fn group_of(c: &CaseResult) -> Option<(String, bool)> {
    group_of_key(c.key.as_ref()?)
}

/// [`group_of`] for a case's key: the picture group and whether it is
/// the post-processed family.
pub fn group_of_key(key: &vkgate_schema::CaseKey) -> Option<(String, bool)> {
    let pass: PassKind = key.pass.parse().ok()?;
    Some((key.picture_group(), pass.is_post()))
}

/// Whether `c` is the case its group is anchored on: one thread, the
/// family's canonical configuration (the one bless takes pictures from).
fn is_canonical(c: &CaseResult) -> bool {
    c.key.as_ref().is_some_and(|k| {
        k.threads == 1 && k.pass.parse::<PassKind>().is_ok_and(|p| p == p.canonical())
    })
}

/// The way a configuration's picture reaches memory, where two ways may
/// legally differ in the last bit: float-to-UNORM (and sRGB) conversion
/// "should" round to nearest but need not (Vulkan, "Fixed-Point Data
/// Conversions"), and a multisample resolve is implementation-dependent
/// (a subpass resolve and `vkCmdResolveImage` are two implementations).
/// Measured: SwiftShader 5.0.0's `subpass` (input attachment) and
/// `two-pass` (sampled) pictures differ by one step at ~0.5 % of pixels.
/// Members on the same path as their anchor must match bit for bit;
/// thread counts always share the path.
fn path_of(key: &vkgate_schema::CaseKey) -> &'static str {
    match key.pass.as_str() {
        "two-pass" => "sampled post",
        "subpass" => "input-attachment post",
        "baseline" | "load" if key.msaa > 1 => "resolve command",
        _ if key.msaa > 1 => "subpass resolve",
        _ => "direct",
    }
}

/// Largest per-channel difference allowed between two paths.
const CROSS_PATH_STEPS: u8 = 1;

/// Compares the picture digest of every member of an equivalence group with
/// its anchor (the canonical member, else the first that drew a picture),
/// whichever worker or shard drew it, and returns what it found of each
/// case (indexed as `cases`; `crate::gate::judge` gives the verdicts). A member
/// that passed but drew another picture fails; its pictures are read from
/// `out` only then, for the pixel count and the heat map, written under
/// `out/artifacts/<case>/`.
pub fn check_equivalence(cases: &[CaseResult], out: &Path) -> Vec<Findings> {
    let mut findings = vec![Findings::default(); cases.len()];
    let mut groups: BTreeMap<(String, bool), Vec<usize>> = BTreeMap::new();
    for (i, c) in cases.iter().enumerate() {
        if c.picture_digest.is_none() {
            continue;
        }
        if let Some(g) = group_of(c) {
            groups.entry(g).or_default().push(i);
        }
    }
    for members in groups.values() {
        let anchor = members
            .iter()
            .copied()
            .find(|&i| is_canonical(&cases[i]))
            .unwrap_or(members[0]);
        let a = &cases[anchor];
        for &i in members {
            if i == anchor {
                continue;
            }
            findings[i] = compare_member(&cases[i], a, out);
        }
    }
    findings
}

/// What comparing `c` with its group's anchor `a` found.
fn compare_member(c: &CaseResult, a: &CaseResult, out: &Path) -> Findings {
    let mut f = Findings::default();
    if c.picture_digest == a.picture_digest {
        f.equivalence = Some(Equivalence::new(&a.name, 0, true));
        return f;
    }
    let steps = match (&c.key, &a.key) {
        (Some(k), Some(ak)) if path_of(k) != path_of(ak) => CROSS_PATH_STEPS,
        _ => 0,
    };
    let pictures = (c.images.picture.as_deref(), a.images.picture.as_deref());
    let compared = match pictures {
        (Some(mine), Some(theirs)) => {
            load_pair(out, mine, theirs).map(|(p, q)| (pixels_beyond(&p, &q, steps), p, q))
        }
        _ => Err("its pictures were not kept".to_string()),
    };
    let differing = compared.as_ref().map_or(0, |(n, _, _)| *n);
    if compared.is_ok() && differing == 0 {
        // Other bits, within what the two paths may legally differ.
        f.equivalence = Some(Equivalence::new(&a.name, 0, true));
        f.notes.push(format!(
            "equivalence: within {steps} step of {} (another way to memory: {} against {})",
            a.name,
            c.key.as_ref().map_or("?", path_of),
            a.key.as_ref().map_or("?", path_of)
        ));
        return f;
    }
    f.equivalence = Some(Equivalence::new(&a.name, differing, false));
    if c.outcome != Outcome::Pass {
        return f; // it already failed for its own reason: no artifacts
    }
    f.failures.push(match &compared {
        Ok((n, mine, theirs)) => {
            let mut images = c.images.clone();
            super::execute::write_artifacts_of(
                out,
                &c.name,
                &mut images,
                mine,
                Some(theirs),
                Some(&compare::diff_heatmap(mine, theirs)),
            );
            f.images = Some(images);
            let beyond = if steps == 0 {
                String::new()
            } else {
                format!(" by more than {steps} step")
            };
            format!(
                "equivalence: {n} pixels differ{beyond} from {}, which must draw the same picture",
                a.name
            )
        }
        Err(why) => format!(
            "equivalence: the picture differs from {}'s, which must be the same ({why})",
            a.name
        ),
    });
    f
}

/// Pixels where any channel differs by more than `steps`.
fn pixels_beyond(a: &image::RgbaImage, b: &image::RgbaImage, steps: u8) -> u64 {
    if a.dimensions() != b.dimensions() {
        return compare::differing_pixels(a, b);
    }
    a.as_raw()
        .chunks_exact(4)
        .zip(b.as_raw().chunks_exact(4))
        .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > steps))
        .count() as u64
}

fn load_pair(
    out: &Path,
    mine: &str,
    theirs: &str,
) -> Result<(image::RgbaImage, image::RgbaImage), String> {
    let load = |rel: &str| compare::load_png(&out.join(rel)).map_err(|e| e.to_string());
    Ok((load(mine)?, load(theirs)?))
}

/// Judges every case again with what the run's checks found (`findings`,
/// indexed as `attempts`), and returns the results with the indices of
/// those that differ from `provisional` (the results as first journaled),
/// for the verdict records.
pub fn judge_all(
    attempts: &[Attempts],
    findings: &[Findings],
    expected: &dyn Fn(&str) -> Expected,
    provisional: &[CaseResult],
) -> (Vec<CaseResult>, Vec<usize>) {
    let judged: Vec<CaseResult> = attempts
        .iter()
        .zip(findings)
        .map(|(a, f)| judge(a, f, &expected(a.first.name())))
        .collect();
    let changed = judged
        .iter()
        .zip(provisional)
        .enumerate()
        .filter(|(_, (j, p))| j != p)
        .map(|(i, _)| i)
        .collect();
    (judged, changed)
}
