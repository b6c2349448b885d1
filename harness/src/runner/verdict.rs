//! The run's second half, in the parent: the checks that need every case's
//! result (equivalence groups, timing bounds), then the judgement of every
//! case they changed through the expectations.
//!
//! Data flows one way: a worker answers with an attempt; the parent journals
//! it at once (`case` record); once every case has finished, these checks
//! run on the attempts and each case they changed is journaled again as a
//! `verdict` record. Replaying the journal therefore gives results.json.

use crate::compare;
use crate::outcome::{Outcome, Verdict};
pub use crate::results::schema::VerdictRecord;
use crate::results::schema::{CaseResult, Equivalence};
use std::collections::BTreeMap;
use std::path::Path;
use vkgate_renderer::PassKind;

/// Which cases must draw one picture: fixture, view, size and MSAA, within
/// the plain or the post-processed family. Threads and the pass
/// configuration are left out on purpose: neither may change the picture.
/// `None` for a result that is not a suite case, or a pass unknown here.
fn group_of(c: &CaseResult) -> Option<(String, bool)> {
    let key = c.key.as_ref()?;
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
fn path_of(key: &crate::results::schema::CaseKey) -> &'static str {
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
/// whichever worker or shard drew it. A member that passed but drew another
/// picture fails; its pictures are read from `out` only then, for the pixel
/// count and the heat map, written under `out/artifacts/<case>/`.
pub fn check_equivalence(cases: &mut [CaseResult], out: &Path) {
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
        let (anchor_name, anchor_digest) = (
            cases[anchor].name.clone(),
            cases[anchor].picture_digest.clone(),
        );
        let anchor_picture = cases[anchor].images.picture.clone();
        let anchor_key = cases[anchor].key.clone();
        for &i in members {
            if i == anchor {
                continue;
            }
            let c = &mut cases[i];
            if c.picture_digest == anchor_digest {
                c.equivalence = Some(Equivalence::new(&anchor_name, 0, true));
                continue;
            }
            let steps = match (&c.key, &anchor_key) {
                (Some(k), Some(a)) if path_of(k) != path_of(a) => CROSS_PATH_STEPS,
                _ => 0,
            };
            let pictures = (c.images.picture.as_deref(), anchor_picture.as_deref());
            let compared = match pictures {
                (Some(mine), Some(theirs)) => {
                    load_pair(out, mine, theirs).map(|(a, b)| (pixels_beyond(&a, &b, steps), a, b))
                }
                _ => Err("its pictures were not kept".to_string()),
            };
            let differing = compared.as_ref().map_or(0, |(n, _, _)| *n);
            if compared.is_ok() && differing == 0 {
                // Other bits, within what the two paths may legally differ.
                c.equivalence = Some(Equivalence::new(&anchor_name, 0, true));
                c.notes.push(format!(
                    "equivalence: within {steps} step of {anchor_name} (another way to memory: {} against {})",
                    c.key.as_ref().map_or("?", path_of),
                    anchor_key.as_ref().map_or("?", path_of)
                ));
                continue;
            }
            c.equivalence = Some(Equivalence::new(&anchor_name, differing, false));
            if c.outcome != Outcome::Pass {
                continue; // it already failed for its own reason
            }
            c.outcome = Outcome::Fail;
            c.attempts = vec![Outcome::Fail];
            c.message = match &compared {
                Ok((n, a, b)) => {
                    super::execute::write_artifacts(out, c, a, Some(b), Some(&compare::diff_heatmap(a, b)));
                    let beyond = if steps == 0 {
                        String::new()
                    } else {
                        format!(" by more than {steps} step")
                    };
                    format!(
                        "equivalence: {n} pixels differ{beyond} from {anchor_name}, which must draw the same picture"
                    )
                }
                Err(why) => format!(
                    "equivalence: the picture differs from {anchor_name}'s, which must be the same ({why})"
                ),
            };
        }
    }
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

/// Judges every case whose outcome the parent's checks changed, with
/// `judge` (the expectations of the device), and returns the indices of
/// every case that changed in any way, for the verdict records.
pub fn rejudge(
    before: &[CaseResult],
    after: &mut [CaseResult],
    judge: &dyn Fn(&CaseResult) -> (Verdict, Option<Outcome>),
) -> Vec<usize> {
    let mut changed = vec![];
    for (i, (b, a)) in before.iter().zip(after.iter_mut()).enumerate() {
        if a.outcome != b.outcome || a.attempts != b.attempts {
            let (verdict, expected) = judge(a);
            a.verdict = verdict;
            a.expected = expected;
        }
        if a != b {
            changed.push(i);
        }
    }
    changed
}

/// A judge for merged shards, which have no expectations loaded: what each
/// case recorded as expected decides, as the expectations would have.
pub fn judge_by_recorded(c: &CaseResult) -> (Verdict, Option<Outcome>) {
    let verdict = match (c.verdict, c.expected, c.outcome) {
        (Verdict::KnownFlake, _, _) => Verdict::KnownFlake,
        (_, _, Outcome::Skip) => Verdict::Skip,
        (_, Some(_), Outcome::Pass) => Verdict::UnexpectedPass,
        (_, Some(e), o) if e == o => Verdict::ExpectedFail,
        (_, None, Outcome::Pass) => Verdict::Pass,
        _ => Verdict::Regression,
    };
    (verdict, c.expected)
}
