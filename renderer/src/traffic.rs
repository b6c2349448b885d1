//! The attachment-traffic model: the bytes each render-pass configuration
//! makes its attachments load from and store to memory per frame.
//!
//! The report puts, beside the measured time of each
//! configuration, what its load/store operations *cost in memory traffic*.
//! On a tile-based GPU that is the figure that matters (Khronos
//! Vulkan-Samples measured on Mali at 1080p60: LOAD instead of CLEAR adds
//! ~600 MiB/s of reads; a separate `vkCmdResolveImage` adds ~5 GB/s), yet no desktop driver or lavapipe can
//! measure it. So it is computed, purely, from what the configuration
//! determines: load/store ops, sample count, format size, resolution,
//! transient usage and the resolve path.
//!
//! What the model deliberately leaves out, because the configuration does not
//! determine it: caches, framebuffer compression (AFBC, DCC, …), tile-memory
//! spills, texture and vertex traffic, and the readback of the output image
//! to the host (the same for every configuration). A `CLEAR` or `DONT_CARE`
//! load moves nothing; a `DONT_CARE` store moves nothing; a `LOAD` reads the
//! whole attachment and a `STORE` writes it; transfer commands outside the
//! pass (`vkCmdClearColorImage`, `vkCmdResolveImage`) read and write whole
//! images. An image of `s` samples holds `width * height * s * bytes` bytes.
//!
//! The rows are derived from the renderer's own attachment list (the
//! crate-private `Plan::attachments`, which also creates the render passes,
//! orders the framebuffer views and clear values, and gives `dynamic` its
//! load/store ops), so the model describes the attachments the renderer
//! really creates. Only the steps outside any pass (`load`'s clear, the
//! separate resolve, `two-pass`'s sampled read) are added here.
//!
//! The renderer's attachments per configuration (`s` = samples; at `s == 1`
//! there is no MSAA image and no resolve, the colour attachment is the
//! single-sample image itself):
//!
//! | pass | colour | depth | resolve / post |
//! |---|---|---|---|
//! | `baseline` | CLEAR/STORE | CLEAR/STORE | `vkCmdResolveImage` after the pass |
//! | `load` | `vkCmdClearColorImage`, then LOAD/STORE | CLEAR/DONT_CARE, transient | as baseline |
//! | `tiled`, `dynamic` | CLEAR/DONT_CARE, transient | CLEAR/DONT_CARE, transient | resolve attachment DONT_CARE/STORE |
//! | `dont-care` | DONT_CARE/DONT_CARE, transient | CLEAR/DONT_CARE, transient | as tiled |
//! | `two-pass` | pass 1 as tiled | | pass 2 fetches the resolved image, writes `post-colour` DONT_CARE/STORE |
//! | `subpass` | subpass 0 as tiled, resolve DONT_CARE store, transient | | subpass 1 reads it as an input attachment, writes `post-colour` STORE |

use crate::attachment::{DepthFormat, LoadOp, StoreOp};
use crate::pass::PassKind;
use crate::render_pass::{AttachmentSpec, PassId, Plan, Role};
use crate::sample_count::SampleCount;
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// Bytes in a mebibyte, the unit of [`traffic_table`].
pub const MIB: f64 = 1024.0 * 1024.0;

/// The memory traffic of one image in one step of the frame.
///
/// A row is one *image × step* (a render pass, a subpass or a transfer
/// command), not one image: `baseline`'s MSAA colour is stored by the pass
/// and read again by `vkCmdResolveImage`, and keeping the two apart is what
/// lets the report say where the bytes go. [`Traffic::images`] folds the rows
/// per image for the memory footprint.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AttachmentTraffic {
    /// The image: `"msaa-colour"`, `"colour"` (the single-sample colour image
    /// drawn directly at `s == 1`), `"depth"`, `"resolve"` (the single-sample
    /// image an MSAA colour resolves into) or `"post-colour"` (the output of
    /// the post effect).
    pub name: &'static str,
    /// The step that moves the bytes: `"pass"`, `"pass 1"`, `"pass 2"`,
    /// `"subpass 0"`, `"subpass 1"`, `"vkCmdClearColorImage"` or
    /// `"vkCmdResolveImage"`.
    pub step: &'static str,
    /// Bytes read from memory in this step.
    pub loaded: u64,
    /// Bytes written to memory in this step.
    pub stored: u64,
    /// Whether the image is created with `TRANSIENT_ATTACHMENT` usage: its
    /// contents never need memory, so where the device offers
    /// `LAZILY_ALLOCATED` memory it may occupy none at all.
    pub transient: bool,
    /// The size of the whole image, `width * height * samples * bytes`.
    pub image_bytes: u64,
    /// The load/store ops or the command, in words.
    pub note: &'static str,
}

impl AttachmentTraffic {
    /// Loaded plus stored.
    pub fn total(&self) -> u64 {
        self.loaded + self.stored
    }
}

/// The memory an image occupies, with and without lazily allocated memory.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ImageFootprint {
    pub name: &'static str,
    pub transient: bool,
    /// Bytes resident when the device offers no `LAZILY_ALLOCATED` memory
    /// type: every image is backed in full.
    pub resident_without_lazy: u64,
    /// Bytes resident when it does: a transient image is backed lazily and,
    /// on a tiler that keeps it in tile memory, never gets pages (modelled as
    /// 0); any other image is backed in full.
    pub resident_with_lazy: u64,
}

/// The attachment traffic of one configuration for one frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Traffic {
    pub pass: PassKind,
    pub width: u32,
    pub height: u32,
    pub samples: SampleCount,
    /// One row per image and step, in frame order.
    pub attachments: Vec<AttachmentTraffic>,
    /// What the model says of this configuration beyond the bytes (e.g. that
    /// `dont-care` differs from `tiled` by its clear, not by its traffic).
    pub note: &'static str,
}

impl Traffic {
    /// Bytes read from memory per frame.
    pub fn loaded(&self) -> u64 {
        self.attachments.iter().map(|a| a.loaded).sum()
    }

    /// Bytes written to memory per frame.
    pub fn stored(&self) -> u64 {
        self.attachments.iter().map(|a| a.stored).sum()
    }

    /// Bytes moved either way per frame.
    pub fn total(&self) -> u64 {
        self.loaded() + self.stored()
    }

    /// The rows of one image, in frame order.
    pub fn rows<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a AttachmentTraffic> + 'a {
        self.attachments.iter().filter(move |a| a.name == name)
    }

    /// Each distinct image once, in first-use order, with its footprint.
    pub fn images(&self) -> Vec<ImageFootprint> {
        let mut seen = BTreeSet::new();
        self.attachments
            .iter()
            .filter(|a| seen.insert(a.name))
            .map(|a| ImageFootprint {
                name: a.name,
                transient: a.transient,
                resident_without_lazy: a.image_bytes,
                resident_with_lazy: if a.transient { 0 } else { a.image_bytes },
            })
            .collect()
    }

    /// Bytes the frame's images occupy, with or without lazily allocated
    /// memory (see [`ImageFootprint`]).
    pub fn resident_bytes(&self, lazy_available: bool) -> u64 {
        self.images()
            .iter()
            .map(|i| {
                if lazy_available {
                    i.resident_with_lazy
                } else {
                    i.resident_without_lazy
                }
            })
            .sum()
    }
}

/// The attachment traffic of `pass` at `width`×`height` with `samples`
/// samples, colour formats of `colour_bytes` per sample (4 for RGBA8) and a
/// depth format of `depth_bytes` (4 for D32_SFLOAT).
pub fn attachment_traffic(
    pass: PassKind,
    width: u32,
    height: u32,
    samples: SampleCount,
    colour_bytes: u32,
    depth_bytes: u32,
) -> Traffic {
    // The renderer's own attachment list for this configuration: the same
    // load/store ops, sample counts and transient usage it creates.
    let plan = Plan {
        kind: pass,
        samples,
        poisoned: false,
        sync_fault: None,
        depth_format: DepthFormat::D32Sfloat,
    };
    traffic_with(&plan, width, height, colour_bytes, depth_bytes)
}

/// The traffic of the plan the renderer drew with: its pass, samples and
/// depth format (D16 on targets without D32), RGBA8 colour.
pub(crate) fn of_plan(plan: &Plan, width: u32, height: u32) -> Traffic {
    traffic_with(plan, width, height, 4, plan.depth_format.bytes())
}

fn traffic_with(
    plan: &Plan,
    width: u32,
    height: u32,
    colour_bytes: u32,
    depth_bytes: u32,
) -> Traffic {
    let pass = plan.kind;
    let px = u64::from(width) * u64::from(height);
    let bytes = |a: &AttachmentSpec| {
        let per = if a.role == Role::Depth {
            depth_bytes
        } else {
            colour_bytes
        };
        px * u64::from(a.samples.get()) * u64::from(per)
    };
    let row = |a: &AttachmentSpec, step, loaded, stored, note| AttachmentTraffic {
        name: image_name(a),
        step,
        loaded,
        stored,
        transient: a.transient,
        image_bytes: bytes(a),
        note,
    };
    let specs = plan.attachments();
    let main = |role| {
        specs
            .iter()
            .find(|a| a.pass == PassId::Main && a.role == role)
    };
    let colour = main(Role::Colour).expect("every plan draws into a colour attachment");
    // The single-sample picture the main pass leaves: its resolve
    // attachment, or the colour attachment itself.
    let picture = main(Role::Resolve).unwrap_or(colour);

    let mut rows = Vec::new();
    if pass == PassKind::Load {
        rows.push(row(
            colour,
            "vkCmdClearColorImage",
            0,
            bytes(colour),
            "cleared outside the pass: a full write",
        ));
    }
    for a in specs.iter().filter(|a| a.pass != PassId::Poison) {
        if a.pass == PassId::Post {
            // The post pass reads the picture as a sampled image, not as an
            // attachment.
            rows.push(row(
                picture,
                "pass 2",
                bytes(picture),
                0,
                "texelFetch of the stored image by the post effect",
            ));
        }
        let loaded = if a.load == LoadOp::Load { bytes(a) } else { 0 };
        let stored = if a.store == StoreOp::Store {
            bytes(a)
        } else {
            0
        };
        rows.push(row(a, step(pass, a), loaded, stored, note(pass, a)));
    }
    if plan.resolves_outside() {
        // `baseline` and `load` resolve with vkCmdResolveImage after the
        // pass: it reads every sample back and writes the single-sample
        // image (not an attachment of any pass).
        rows.push(row(
            colour,
            "vkCmdResolveImage",
            bytes(colour),
            0,
            "the resolve after the pass reads every sample back",
        ));
        let single = px * u64::from(colour_bytes);
        rows.push(AttachmentTraffic {
            name: "resolve",
            step: "vkCmdResolveImage",
            loaded: 0,
            stored: single,
            transient: plan.resolved_transient(),
            image_bytes: single,
            note: "the resolve after the pass writes the single-sample image",
        });
    }
    let note = match pass {
        PassKind::DontCare => {
            "same bytes as tiled: DONT_CARE instead of CLEAR saves the clear, \
             not memory traffic (neither load reads memory)"
        }
        PassKind::Dynamic => "tiled through VK_KHR_dynamic_rendering: the same load/store ops",
        _ => "",
    };
    Traffic {
        pass,
        width,
        height,
        samples: plan.samples,
        attachments: rows,
        note,
    }
}

/// The image an attachment is, by its row name.
fn image_name(a: &AttachmentSpec) -> &'static str {
    match a.role {
        // At one sample the colour attachment is the single-sample image.
        Role::Colour if a.samples.is_multisampled() => "msaa-colour",
        Role::Colour => "colour",
        Role::Depth => "depth",
        Role::Resolve => "resolve",
        Role::Post => "post-colour",
    }
}

/// The step (pass or subpass) that loads and stores an attachment.
fn step(kind: PassKind, a: &AttachmentSpec) -> &'static str {
    match (kind, a.pass, a.subpass) {
        (PassKind::TwoPass, PassId::Post, _) => "pass 2",
        (PassKind::TwoPass, _, _) => "pass 1",
        (PassKind::Subpass, _, 0) => "subpass 0",
        (PassKind::Subpass, _, _) => "subpass 1",
        _ => "pass",
    }
}

/// An attachment's load/store ops in words, with what they mean where the
/// configuration says more.
fn note(kind: PassKind, a: &AttachmentSpec) -> &'static str {
    use LoadOp as L;
    use StoreOp as S;
    // `subpass`: the image subpass 1 reads as an input attachment.
    let input = kind == PassKind::Subpass
        && a.subpass == 0
        && (a.role == Role::Resolve || (a.role == Role::Colour && !a.samples.is_multisampled()));
    match (a.role, a.load, a.store, a.transient) {
        (Role::Post, L::DontCare, S::Store, false) => {
            "DONT_CARE / STORE: the post-processed output"
        }
        (Role::Colour, L::Load, S::Store, false) => "LOAD / STORE: reads the cleared image back",
        (Role::Colour, L::DontCare, S::DontCare, true) => {
            "DONT_CARE / DONT_CARE, transient (a background draw covers every pixel)"
        }
        (Role::Colour, L::DontCare, S::Store, false) => {
            "DONT_CARE / STORE (a background draw covers every pixel)"
        }
        (Role::Resolve, L::DontCare, S::Store, false) => {
            "resolve attachment in the subpass: DONT_CARE / STORE"
        }
        (Role::Resolve, _, S::DontCare, true) if input => {
            "resolve attachment of subpass 0, input attachment of subpass 1; \
             DONT_CARE store, transient: never leaves the tile"
        }
        (Role::Colour, _, S::DontCare, true) if input => {
            "drawn by subpass 0, input attachment of subpass 1; \
             DONT_CARE store, transient: never leaves the tile"
        }
        (_, load, store, transient) => ops(load, store, transient),
    }
}

fn ops(load: LoadOp, store: StoreOp, transient: bool) -> &'static str {
    use LoadOp as L;
    use StoreOp as S;
    match (load, store, transient) {
        (L::Clear, S::Store, false) => "CLEAR / STORE",
        (L::Clear, S::Store, true) => "CLEAR / STORE, transient",
        (L::Clear, S::DontCare, false) => "CLEAR / DONT_CARE",
        (L::Clear, S::DontCare, true) => "CLEAR / DONT_CARE, transient",
        (L::Load, S::Store, false) => "LOAD / STORE",
        (L::Load, S::Store, true) => "LOAD / STORE, transient",
        (L::Load, S::DontCare, false) => "LOAD / DONT_CARE",
        (L::Load, S::DontCare, true) => "LOAD / DONT_CARE, transient",
        (L::DontCare, S::Store, false) => "DONT_CARE / STORE",
        (L::DontCare, S::Store, true) => "DONT_CARE / STORE, transient",
        (L::DontCare, S::DontCare, false) => "DONT_CARE / DONT_CARE",
        (L::DontCare, S::DontCare, true) => "DONT_CARE / DONT_CARE, transient",
    }
}

/// A markdown table of every configuration's per-frame traffic at
/// `width`×`height` for each sample count, RGBA8 colour and D32_SFLOAT depth
/// (the renderer's formats), in MiB to two decimals. The report prints it
/// beside the measured times.
pub fn traffic_table(width: u32, height: u32, samples: &[SampleCount]) -> String {
    let mut out = String::new();
    out.push_str("| pass | samples | MiB loaded | MiB stored | MiB total |\n");
    out.push_str("|---|---:|---:|---:|---:|\n");
    for &s in samples {
        for pass in PassKind::ALL {
            let t = attachment_traffic(pass, width, height, s, 4, 4);
            let _ = writeln!(
                out,
                "| {} | {} | {:.2} | {:.2} | {:.2} |",
                pass,
                t.samples,
                t.loaded() as f64 / MIB,
                t.stored() as f64 / MIB,
                t.total() as f64 / MIB,
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: u32 = 1920;
    const H: u32 = 1080;

    /// The traffic at `s` samples, a number as the figures below use it.
    fn t(pass: PassKind, s: u32) -> Traffic {
        attachment_traffic(pass, W, H, SampleCount::new(s).unwrap(), 4, 4)
    }

    /// The traffic of a plan counts its own depth format: 2 bytes a sample
    /// under D16, 4 under D32, everything else the same.
    #[test]
    fn a_plans_traffic_counts_its_depth_format() {
        for s in [1, 4] {
            let plan = |depth_format| Plan {
                kind: PassKind::Baseline,
                samples: SampleCount::new(s).unwrap(),
                poisoned: false,
                sync_fault: None,
                depth_format,
            };
            let d32 = of_plan(&plan(DepthFormat::D32Sfloat), W, H);
            let d16 = of_plan(&plan(DepthFormat::D16Unorm), W, H);
            assert_eq!(d32, t(PassKind::Baseline, s), "D32 is the assumed table's");
            let depth = |t: &Traffic| t.rows("depth").map(|a| a.stored).sum::<u64>();
            let px = u64::from(W * H) * u64::from(s);
            assert_eq!((depth(&d32), depth(&d16)), (px * 4, px * 2));
            assert_eq!(d32.total() - d16.total(), px * 2);
        }
    }

    fn row<'a>(t: &'a Traffic, name: &str, step: &str) -> &'a AttachmentTraffic {
        t.attachments
            .iter()
            .find(|a| a.name == name && a.step == step)
            .unwrap_or_else(|| panic!("no row {name} / {step} in {t:#?}"))
    }

    #[test]
    fn baseline_msaa4() {
        let b = t(PassKind::Baseline, 4);
        // colour: 1920*1080*4 samples*4 B = 33_177_600 stored by the pass
        assert_eq!(row(&b, "msaa-colour", "pass").stored, 1920 * 1080 * 4 * 4);
        assert_eq!(row(&b, "msaa-colour", "pass").stored, 33_177_600);
        // depth: 1920*1080*4*4 = 33_177_600 stored
        assert_eq!(row(&b, "depth", "pass").stored, 33_177_600);
        // resolve reads 1920*1080*16 = 33_177_600, writes 1920*1080*4 = 8_294_400
        assert_eq!(
            row(&b, "msaa-colour", "vkCmdResolveImage").loaded,
            1920 * 1080 * 16
        );
        assert_eq!(row(&b, "resolve", "vkCmdResolveImage").stored, 8_294_400);
        // loaded: 33_177_600; stored: 33_177_600 + 33_177_600 + 8_294_400 = 74_649_600
        assert_eq!(b.loaded(), 33_177_600);
        assert_eq!(b.stored(), 74_649_600);
        assert_eq!(b.total(), 107_827_200);
        assert!(b.attachments.iter().all(|a| !a.transient));
    }

    #[test]
    fn tiled_msaa4_stores_only_the_resolve() {
        let t4 = t(PassKind::Tiled, 4);
        // only the resolved image leaves the tile: 1920*1080*4 = 8_294_400
        assert_eq!(t4.loaded(), 0);
        assert_eq!(t4.stored(), 1920 * 1080 * 4);
        assert_eq!(t4.stored(), 8_294_400);
        assert_eq!(row(&t4, "msaa-colour", "pass").total(), 0);
        assert_eq!(row(&t4, "depth", "pass").total(), 0);
        assert!(row(&t4, "msaa-colour", "pass").transient);
        assert!(row(&t4, "depth", "pass").transient);
        assert!(!row(&t4, "resolve", "pass").transient);
        // baseline moves 107_827_200 / 8_294_400 = 13x the bytes of tiled
        assert_eq!(t(PassKind::Baseline, 4).total(), 13 * t4.total());
    }

    #[test]
    fn load_msaa4() {
        let l = t(PassKind::Load, 4);
        // clear writes 33_177_600; LOAD reads 33_177_600, STORE writes 33_177_600;
        // depth CLEAR/DONT_CARE 0; resolve reads 33_177_600, writes 8_294_400.
        assert_eq!(
            row(&l, "msaa-colour", "vkCmdClearColorImage").stored,
            33_177_600
        );
        assert_eq!(row(&l, "msaa-colour", "pass").loaded, 33_177_600);
        assert_eq!(row(&l, "msaa-colour", "pass").stored, 33_177_600);
        assert_eq!(row(&l, "depth", "pass").total(), 0);
        // The renderer creates load's depth TRANSIENT (only baseline stores it).
        assert!(row(&l, "depth", "pass").transient);
        // loaded: 33_177_600 * 2 = 66_355_200
        assert_eq!(l.loaded(), 66_355_200);
        // stored: 33_177_600 * 2 + 8_294_400 = 74_649_600
        assert_eq!(l.stored(), 74_649_600);
    }

    #[test]
    fn dont_care_and_dynamic_match_tiled_bytes() {
        for s in [1, 2, 4, 8] {
            let tiled = t(PassKind::Tiled, s);
            for p in [PassKind::DontCare, PassKind::Dynamic] {
                let o = t(p, s);
                assert_eq!(
                    (o.loaded(), o.stored()),
                    (tiled.loaded(), tiled.stored()),
                    "{p} s={s}"
                );
                assert_eq!(o.resident_bytes(true), tiled.resident_bytes(true));
            }
        }
        assert!(t(PassKind::DontCare, 4).note.contains("not memory traffic"));
    }

    #[test]
    fn two_pass_vs_subpass_msaa4() {
        let tp = t(PassKind::TwoPass, 4);
        // pass 1 stores the resolve: 8_294_400; pass 2 fetches it: 8_294_400
        // and stores the post output: 8_294_400.
        assert_eq!(row(&tp, "resolve", "pass 1").stored, 8_294_400);
        assert_eq!(row(&tp, "resolve", "pass 2").loaded, 8_294_400);
        assert_eq!(row(&tp, "post-colour", "pass 2").stored, 8_294_400);
        assert_eq!(tp.loaded(), 8_294_400);
        assert_eq!(tp.stored(), 16_588_800);
        let sp = t(PassKind::Subpass, 4);
        // subpass: only the post output, 8_294_400, leaves the tile
        assert_eq!(sp.loaded(), 0);
        assert_eq!(sp.stored(), 8_294_400);
        assert!(row(&sp, "resolve", "subpass 0").transient);
        // two-pass moves 24_883_200 = 3x subpass's 8_294_400
        assert_eq!(tp.total(), 3 * sp.total());
    }

    #[test]
    fn single_sample_cases() {
        // s == 1: no MSAA image, no resolve.
        for p in PassKind::ALL {
            let x = t(p, 1);
            assert!(
                x.attachments
                    .iter()
                    .all(|a| a.name != "msaa-colour" && a.name != "resolve"),
                "{p}"
            );
            assert!(
                x.attachments.iter().all(|a| !a.step.contains("Resolve")),
                "{p}"
            );
        }
        // baseline: colour 1920*1080*4 = 8_294_400 + depth 8_294_400 stored
        let b = t(PassKind::Baseline, 1);
        assert_eq!((b.loaded(), b.stored()), (0, 16_588_800));
        // load: clear writes 8_294_400, LOAD reads 8_294_400, STORE writes 8_294_400
        let l = t(PassKind::Load, 1);
        assert_eq!((l.loaded(), l.stored()), (8_294_400, 16_588_800));
        // tiled: colour CLEAR/STORE 8_294_400, depth DONT_CARE
        let ti = t(PassKind::Tiled, 1);
        assert_eq!((ti.loaded(), ti.stored()), (0, 8_294_400));
        assert!(!row(&ti, "colour", "pass").transient);
        // two-pass: pass 1 stores 8_294_400, pass 2 reads 8_294_400 and stores 8_294_400
        let tp = t(PassKind::TwoPass, 1);
        assert_eq!((tp.loaded(), tp.stored()), (8_294_400, 16_588_800));
        // subpass: the intermediate is transient (0); only post-colour, 8_294_400
        let sp = t(PassKind::Subpass, 1);
        assert_eq!((sp.loaded(), sp.stored()), (0, 8_294_400));
        assert!(row(&sp, "colour", "subpass 0").transient);
    }

    #[test]
    fn residency() {
        // tiled, 4x: msaa 33_177_600 + depth 33_177_600 + resolve 8_294_400 = 74_649_600
        // without lazy memory; with it only the resolve, 8_294_400.
        let ti = t(PassKind::Tiled, 4);
        assert_eq!(ti.resident_bytes(false), 74_649_600);
        assert_eq!(ti.resident_bytes(true), 8_294_400);
        // baseline has no transient image: the same either way (msaa counted once)
        let b = t(PassKind::Baseline, 4);
        assert_eq!(b.resident_bytes(false), 74_649_600);
        assert_eq!(b.resident_bytes(true), 74_649_600);
        assert_eq!(b.images().len(), 3);
        // subpass, 4x: msaa + depth + resolve transient, post-colour 8_294_400 resident
        let sp = t(PassKind::Subpass, 4);
        assert_eq!(sp.resident_bytes(false), 33_177_600 * 2 + 8_294_400 * 2);
        assert_eq!(sp.resident_bytes(true), 8_294_400);
        // load, 4x: msaa 33_177_600 + depth 33_177_600 + resolve 8_294_400;
        // with lazy memory the transient depth needs none: 41_472_000.
        let l = t(PassKind::Load, 4);
        assert_eq!(l.resident_bytes(false), 74_649_600);
        assert_eq!(l.resident_bytes(true), 41_472_000);
    }

    #[test]
    fn format_sizes_scale() {
        // RGBA16F colour (8 B), D24S8-ish depth (4 B), 2x MSAA, 100x100:
        // baseline stores 100*100*2*8 = 160_000 colour + 100*100*2*4 = 80_000 depth
        // + resolve 100*100*8 = 80_000; reads 160_000.
        let b = attachment_traffic(PassKind::Baseline, 100, 100, SampleCount::X2, 8, 4);
        assert_eq!((b.loaded(), b.stored()), (160_000, 320_000));
    }

    #[test]
    fn table_snapshot() {
        insta::assert_snapshot!(traffic_table(
            1920,
            1080,
            &[SampleCount::X1, SampleCount::X4]
        ));
    }
}
