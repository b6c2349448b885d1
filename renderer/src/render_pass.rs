//! The Vulkan side of the render-pass configurations: which attachments each
//! one has, with which usage, and the render-pass objects that load and store
//! them. One value per configuration, not a fork of the render loop.

use crate::attachment::{DepthFormat, LoadOp, StoreOp};
use crate::context::Device;
use crate::conv::COLOUR_FORMAT;
use crate::error::{vk_err, Result};
use crate::pass::PassKind;
use crate::sample_count::SampleCount;
use ash::vk;

/// The attachments a configuration needs at a sample count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Plan {
    pub kind: PassKind,
    pub samples: SampleCount,
    /// The deliberately wrong `dont-care` variant: the colour attachment is
    /// poisoned by an earlier pass and no background draw covers it.
    pub poisoned: bool,
    /// A dependency left out on purpose (synchronisation self-tests).
    pub sync_fault: Option<SyncFault>,
    /// The depth attachment's format: the device's (D32_SFLOAT, or
    /// D16_UNORM on targets without a D32 depth attachment).
    pub depth_format: DepthFormat,
}

/// One dependency the render passes leave out on purpose, so that a test can
/// prove synchronisation validation sees the hazard it guards against.
#[doc(hidden)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SyncFault {
    /// `load`: the LOAD no longer waits for `vkCmdClearColorImage` (RAW).
    LoadAfterClear,
    /// `two-pass`: the post pass's sampling no longer waits for pass 1's
    /// resolve (RAW through a sampled image).
    PostReadAfterResolve,
    /// `subpass`: no dependency from subpass 0 to subpass 1 (RAW through an
    /// input attachment).
    InputAfterResolve,
}

impl Plan {
    /// A multisampled colour image exists only when samples > 1; otherwise the
    /// scene draws straight into the single-sample `resolved` image.
    pub fn has_msaa(&self) -> bool {
        self.samples.is_multisampled()
    }

    pub fn has_post(&self) -> bool {
        self.kind.is_post()
    }

    /// `vkCmdResolveImage` after the pass rather than a resolve attachment.
    pub fn resolves_outside(&self) -> bool {
        matches!(self.kind, PassKind::Baseline | PassKind::Load) && self.has_msaa()
    }

    /// MSAA colour and depth never leave the tile except in `baseline`
    /// (stores both) and `load` (stores colour for the separate resolve).
    pub fn msaa_transient(&self) -> bool {
        // The poison must be stored to memory, so its image is not transient.
        !matches!(self.kind, PassKind::Baseline | PassKind::Load) && !self.poisoned
    }

    pub fn depth_transient(&self) -> bool {
        self.kind != PassKind::Baseline
    }

    /// `subpass` keeps its resolved colour on chip (an input attachment).
    pub fn resolved_transient(&self) -> bool {
        self.kind == PassKind::Subpass
    }

    pub fn msaa_usage(&self) -> vk::ImageUsageFlags {
        let mut u = vk::ImageUsageFlags::COLOR_ATTACHMENT;
        if self.resolves_outside() {
            u |= vk::ImageUsageFlags::TRANSFER_SRC;
        }
        if self.kind == PassKind::Load {
            u |= vk::ImageUsageFlags::TRANSFER_DST;
        }
        if self.msaa_transient() {
            u |= vk::ImageUsageFlags::TRANSIENT_ATTACHMENT;
        }
        u
    }

    pub fn depth_usage(&self) -> vk::ImageUsageFlags {
        let mut u = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
        if self.depth_transient() {
            u |= vk::ImageUsageFlags::TRANSIENT_ATTACHMENT;
        }
        u
    }

    pub fn resolved_usage(&self) -> vk::ImageUsageFlags {
        let mut u = vk::ImageUsageFlags::COLOR_ATTACHMENT;
        match self.kind {
            PassKind::TwoPass => u |= vk::ImageUsageFlags::SAMPLED,
            PassKind::Subpass => {
                u |= vk::ImageUsageFlags::INPUT_ATTACHMENT
                    | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT
            }
            _ => u |= vk::ImageUsageFlags::TRANSFER_SRC,
        }
        if self.resolves_outside() || (self.kind == PassKind::Load && !self.has_msaa()) {
            u |= vk::ImageUsageFlags::TRANSFER_DST;
        }
        u
    }
}

use vk::ImageLayout as Lay;
use LoadOp as L;
use StoreOp as S;

/// What an attachment holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    /// The colour drawn into: the MSAA image, or at one sample the
    /// single-sample picture itself.
    Colour,
    Depth,
    /// The single-sample image an MSAA colour resolves into in the subpass.
    Resolve,
    /// The post effect's output (`two-pass`, `subpass`).
    Post,
}

/// The render pass an attachment belongs to, in frame order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PassId {
    /// The poisoned `dont-care` variant's pre-pass.
    Poison,
    /// The pass that draws the scene (with `subpass`'s post effect in
    /// subpass 1); `dynamic` begins the same attachments dynamically.
    Main,
    /// `two-pass`'s second pass.
    Post,
}

/// One attachment of one of a plan's passes: the single description that
/// render-pass creation, the framebuffers' view order, the clear values,
/// dynamic rendering's load/store ops and the traffic model all read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct AttachmentSpec {
    pub pass: PassId,
    /// The subpass that writes it.
    pub subpass: u32,
    pub role: Role,
    pub samples: SampleCount,
    pub format: vk::Format,
    pub load: L,
    pub store: S,
    pub initial: Lay,
    pub final_layout: Lay,
    /// The image is created with TRANSIENT_ATTACHMENT usage.
    pub transient: bool,
}

impl AttachmentSpec {
    pub fn description(&self) -> vk::AttachmentDescription {
        vk::AttachmentDescription::default()
            .format(self.format)
            .samples(crate::conv::sample_count_flags(self.samples))
            .load_op(crate::conv::load_op(self.load))
            .store_op(crate::conv::store_op(self.store))
            .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(self.initial)
            .final_layout(self.final_layout)
    }
}

impl Plan {
    /// Every attachment of every pass of the plan, pass by pass in frame
    /// order and, within a pass, in attachment order. The main pass's order
    /// is [colour (MSAA or the picture), depth, resolve (MSAA resolved in the
    /// subpass), post (`subpass` only)].
    pub fn attachments(&self) -> Vec<AttachmentSpec> {
        let s = self.samples;
        let store = |keep: bool| if keep { S::Store } else { S::DontCare };
        let spec = |pass,
                    subpass,
                    role,
                    samples,
                    format,
                    load,
                    store,
                    initial,
                    final_layout,
                    transient| {
            AttachmentSpec {
                pass,
                subpass,
                role,
                samples,
                format,
                load,
                store,
                initial,
                final_layout,
                transient,
            }
        };
        let colour_load = match self.kind {
            PassKind::Load => L::Load,
            PassKind::DontCare => L::DontCare,
            _ => L::Clear,
        };
        // `load` clears the colour image with vkCmdClearColorImage first.
        let colour_initial = if self.kind == PassKind::Load {
            Lay::TRANSFER_DST_OPTIMAL
        } else {
            Lay::UNDEFINED
        };
        // Final layout of the single-sample picture: read back, sampled by
        // the post pass, or read as an input attachment.
        let resolved_final = match self.kind {
            PassKind::TwoPass | PassKind::Subpass => Lay::SHADER_READ_ONLY_OPTIMAL,
            _ => Lay::TRANSFER_SRC_OPTIMAL,
        };
        let resolved_store = store(!self.resolved_transient());
        let mut atts = vec![];
        if self.poisoned {
            let transient = if self.has_msaa() {
                self.msaa_transient()
            } else {
                self.resolved_transient()
            };
            atts.push(spec(
                PassId::Poison,
                0,
                Role::Colour,
                s,
                COLOUR_FORMAT,
                L::Clear,
                S::Store,
                Lay::UNDEFINED,
                Lay::COLOR_ATTACHMENT_OPTIMAL,
                transient,
            ));
        }
        let main = |role, samples, format, load, store, initial, final_layout, transient| {
            spec(
                PassId::Main,
                0,
                role,
                samples,
                format,
                load,
                store,
                initial,
                final_layout,
                transient,
            )
        };
        if self.has_msaa() {
            let final_layout = if self.resolves_outside() {
                Lay::TRANSFER_SRC_OPTIMAL
            } else {
                Lay::COLOR_ATTACHMENT_OPTIMAL
            };
            atts.push(main(
                Role::Colour,
                s,
                COLOUR_FORMAT,
                colour_load,
                store(!self.msaa_transient()),
                colour_initial,
                final_layout,
                self.msaa_transient(),
            ));
        } else {
            atts.push(main(
                Role::Colour,
                SampleCount::X1,
                COLOUR_FORMAT,
                colour_load,
                resolved_store,
                colour_initial,
                resolved_final,
                self.resolved_transient(),
            ));
        }
        atts.push(main(
            Role::Depth,
            s,
            crate::conv::depth_format(self.depth_format),
            L::Clear,
            store(!self.depth_transient()),
            Lay::UNDEFINED,
            Lay::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
            self.depth_transient(),
        ));
        if self.has_msaa() && !self.resolves_outside() {
            atts.push(main(
                Role::Resolve,
                SampleCount::X1,
                COLOUR_FORMAT,
                L::DontCare,
                resolved_store,
                Lay::UNDEFINED,
                resolved_final,
                self.resolved_transient(),
            ));
        }
        // The post effect overwrites every pixel: DONT_CARE load.
        let post = |pass, subpass| {
            spec(
                pass,
                subpass,
                Role::Post,
                SampleCount::X1,
                COLOUR_FORMAT,
                L::DontCare,
                S::Store,
                Lay::UNDEFINED,
                Lay::TRANSFER_SRC_OPTIMAL,
                false,
            )
        };
        match self.kind {
            PassKind::Subpass => atts.push(post(PassId::Main, 1)),
            PassKind::TwoPass => atts.push(post(PassId::Post, 0)),
            _ => {}
        }
        atts
    }

    /// The attachments of one pass, in attachment order.
    pub fn attachments_of(&self, pass: PassId) -> Vec<AttachmentSpec> {
        self.attachments()
            .into_iter()
            .filter(|a| a.pass == pass)
            .collect()
    }
}

/// The index of the attachment of `role` in a pass's list.
fn index_of(atts: &[AttachmentSpec], role: Role) -> Option<u32> {
    atts.iter().position(|a| a.role == role).map(|i| i as u32)
}

/// Render-pass objects of a plan: the main pass, and for `two-pass` the post
/// pass. `dynamic` has none.
pub(crate) struct PassObjects {
    pub main: vk::RenderPass,
    pub post: vk::RenderPass,
    /// Clears and stores the poison colour (poisoned `dont-care` only).
    pub poison: vk::RenderPass,
}

/// A plan's render-pass objects and the pipelines made for them.
pub(crate) struct PassSet {
    pub objects: PassObjects,
    /// The mesh pipelines, one per fixed state used so far (made on first
    /// use: the normal one, the `slow-gpu` redraws', injected faults').
    pub meshes: std::collections::HashMap<crate::mesh_state::MeshState, vk::Pipeline>,
    /// `dont-care`'s full-screen clear-colour draw.
    pub background: vk::Pipeline,
    /// The post effect (`two-pass`, `subpass`).
    pub post: vk::Pipeline,
}

impl PassSet {
    pub fn destroy(&self, dev: &Device) {
        // SAFETY: no command buffer using these is in flight; null handles are ignored.
        unsafe {
            let meshes = self.meshes.values().copied();
            for p in meshes.chain([self.background, self.post]) {
                dev.raw.destroy_pipeline(p, None);
            }
        }
        self.objects.destroy(dev);
    }
}

/// The render passes of a plan, their attachments as `Plan::attachments`
/// describes them.
pub(crate) fn create_render_passes(dev: &Device, plan: Plan) -> Result<PassObjects> {
    if plan.kind == PassKind::Dynamic {
        return Ok(PassObjects {
            main: vk::RenderPass::null(),
            post: vk::RenderPass::null(),
            poison: vk::RenderPass::null(),
        });
    }
    let specs = plan.attachments_of(PassId::Main);
    let atts: Vec<_> = specs.iter().map(AttachmentSpec::description).collect();
    let colour_index = index_of(&specs, Role::Colour).unwrap_or(0);
    let depth_index = index_of(&specs, Role::Depth).unwrap_or(1);
    let resolved_index = index_of(&specs, Role::Resolve);
    let picture_index = resolved_index.unwrap_or(colour_index);
    let post_index = index_of(&specs, Role::Post).unwrap_or(specs.len() as u32);

    let colour_ref = [vk::AttachmentReference {
        attachment: colour_index,
        layout: Lay::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let depth_ref = vk::AttachmentReference {
        attachment: depth_index,
        layout: Lay::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    };
    let resolve_ref = resolved_index.map(|i| {
        [vk::AttachmentReference {
            attachment: i,
            layout: Lay::COLOR_ATTACHMENT_OPTIMAL,
        }]
    });
    let mut draw = vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&colour_ref)
        .depth_stencil_attachment(&depth_ref);
    if let Some(r) = &resolve_ref {
        draw = draw.resolve_attachments(r);
    }
    let input_ref = [vk::AttachmentReference {
        attachment: picture_index,
        layout: Lay::SHADER_READ_ONLY_OPTIMAL,
    }];
    let post_ref = [vk::AttachmentReference {
        attachment: post_index,
        layout: Lay::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let effect = vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .input_attachments(&input_ref)
        .color_attachments(&post_ref);
    let mut subpasses = vec![draw];
    if plan.kind == PassKind::Subpass {
        subpasses.push(effect);
    }
    let last = subpasses.len() as u32 - 1;
    let attachment_stages = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
        | vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
        | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
    let attachment_access = vk::AccessFlags::COLOR_ATTACHMENT_READ
        | vk::AccessFlags::COLOR_ATTACHMENT_WRITE
        | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
        | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE;
    let fault = plan.sync_fault;
    let mut deps = vec![
        // The previous frame's use of these images (attachment writes, the
        // copy to the readback buffer, the post pass's reads) and `load`'s
        // clear come before this pass touches them.
        vk::SubpassDependency::default()
            .src_subpass(vk::SUBPASS_EXTERNAL)
            .dst_subpass(0)
            .src_stage_mask(if fault == Some(SyncFault::LoadAfterClear) {
                attachment_stages
            } else {
                attachment_stages
                    | vk::PipelineStageFlags::TRANSFER
                    | vk::PipelineStageFlags::FRAGMENT_SHADER
            })
            .src_access_mask(if fault == Some(SyncFault::LoadAfterClear) {
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE
            } else {
                vk::AccessFlags::TRANSFER_WRITE
                    | vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE
            })
            .dst_stage_mask(attachment_stages)
            .dst_access_mask(attachment_access),
        // The picture is read after the pass: by the copy to the readback
        // buffer, `vkCmdResolveImage`, or the post pass's fragment shader.
        vk::SubpassDependency::default()
            .src_subpass(last)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(if fault == Some(SyncFault::PostReadAfterResolve) {
                vk::PipelineStageFlags::TRANSFER
            } else {
                vk::PipelineStageFlags::TRANSFER | vk::PipelineStageFlags::FRAGMENT_SHADER
            })
            .dst_access_mask(if fault == Some(SyncFault::PostReadAfterResolve) {
                vk::AccessFlags::TRANSFER_READ
            } else {
                vk::AccessFlags::TRANSFER_READ | vk::AccessFlags::SHADER_READ
            }),
    ];
    if plan.kind == PassKind::Subpass && fault != Some(SyncFault::InputAfterResolve) {
        // Subpass 1 reads, at the same pixel, what subpass 0 resolved.
        deps.push(
            vk::SubpassDependency::default()
                .src_subpass(0)
                .dst_subpass(1)
                .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
                .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags::FRAGMENT_SHADER)
                .dst_access_mask(vk::AccessFlags::INPUT_ATTACHMENT_READ)
                .dependency_flags(vk::DependencyFlags::BY_REGION),
        );
    }
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&atts)
        .subpasses(&subpasses)
        .dependencies(&deps);
    // SAFETY: the create info points at locals alive for this call.
    let main =
        unsafe { dev.raw.create_render_pass(&info, None) }.map_err(vk_err("vkCreateRenderPass"))?;
    let post = if plan.kind == PassKind::TwoPass {
        match create_post_pass(dev, plan) {
            Ok(p) => p,
            Err(e) => {
                // SAFETY: unused.
                unsafe { dev.raw.destroy_render_pass(main, None) };
                return Err(e);
            }
        }
    } else {
        vk::RenderPass::null()
    };
    let poison = if plan.poisoned {
        match create_poison_pass(dev, plan) {
            Ok(p) => p,
            Err(e) => {
                // SAFETY: unused.
                unsafe {
                    dev.raw.destroy_render_pass(main, None);
                    dev.raw.destroy_render_pass(post, None);
                }
                return Err(e);
            }
        }
    } else {
        vk::RenderPass::null()
    };
    Ok(PassObjects { main, post, poison })
}

/// The poisoned `dont-care` variant's first pass: clears the colour
/// attachment to the poison colour and stores it, so that memory holds
/// something other than the picture when the DONT_CARE load follows.
fn create_poison_pass(dev: &Device, plan: Plan) -> Result<vk::RenderPass> {
    let atts: Vec<_> = plan
        .attachments_of(PassId::Poison)
        .iter()
        .map(AttachmentSpec::description)
        .collect();
    let colour_ref = [vk::AttachmentReference {
        attachment: 0,
        layout: Lay::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let subpass = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&colour_ref)];
    let deps = [vk::SubpassDependency::default()
        .src_subpass(0)
        .dst_subpass(vk::SUBPASS_EXTERNAL)
        .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
        .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
        .dst_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
        .dst_access_mask(
            vk::AccessFlags::COLOR_ATTACHMENT_READ | vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
        )];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&atts)
        .subpasses(&subpass)
        .dependencies(&deps);
    // SAFETY: the create info points at locals alive for this call.
    unsafe { dev.raw.create_render_pass(&info, None) }.map_err(vk_err("vkCreateRenderPass"))
}

/// `two-pass`'s second pass: one single-sample colour attachment that a
/// full-screen draw overwrites (DONT_CARE load) and stores.
fn create_post_pass(dev: &Device, plan: Plan) -> Result<vk::RenderPass> {
    let atts: Vec<_> = plan
        .attachments_of(PassId::Post)
        .iter()
        .map(AttachmentSpec::description)
        .collect();
    let colour_ref = [vk::AttachmentReference {
        attachment: 0,
        layout: Lay::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let subpass = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&colour_ref)];
    let deps = [
        vk::SubpassDependency::default()
            .src_subpass(vk::SUBPASS_EXTERNAL)
            .dst_subpass(0)
            .src_stage_mask(
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | vk::PipelineStageFlags::TRANSFER,
            )
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .dst_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE),
        vk::SubpassDependency::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags::TRANSFER)
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ),
    ];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&atts)
        .subpasses(&subpass)
        .dependencies(&deps);
    // SAFETY: the create info points at locals alive for this call.
    unsafe { dev.raw.create_render_pass(&info, None) }.map_err(vk_err("vkCreateRenderPass"))
}

impl PassObjects {
    pub fn destroy(&self, dev: &Device) {
        // SAFETY: device idle; null handles are ignored.
        unsafe {
            dev.raw.destroy_render_pass(self.main, None);
            dev.raw.destroy_render_pass(self.post, None);
            dev.raw.destroy_render_pass(self.poison, None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(kind: PassKind, samples: SampleCount, poisoned: bool) -> Plan {
        Plan {
            kind,
            samples,
            poisoned,
            sync_fault: None,
            depth_format: DepthFormat::D32Sfloat,
        }
    }

    #[test]
    fn attachment_order_per_pass() {
        for kind in PassKind::ALL {
            for samples in SampleCount::ALL {
                let p = plan(kind, samples, false);
                let roles =
                    |id| -> Vec<Role> { p.attachments_of(id).iter().map(|a| a.role).collect() };
                let mut main = vec![Role::Colour, Role::Depth];
                if p.has_msaa() && !p.resolves_outside() {
                    main.push(Role::Resolve);
                }
                if kind == PassKind::Subpass {
                    main.push(Role::Post);
                }
                assert_eq!(roles(PassId::Main), main, "{kind} x{samples}");
                let post = if kind == PassKind::TwoPass {
                    vec![Role::Post]
                } else {
                    vec![]
                };
                assert_eq!(roles(PassId::Post), post, "{kind} x{samples}");
                assert!(roles(PassId::Poison).is_empty());
                let poisoned = plan(kind, samples, true);
                assert_eq!(
                    poisoned.attachments_of(PassId::Poison).len(),
                    1,
                    "{kind} x{samples}"
                );
            }
        }
    }

    #[test]
    fn dynamic_has_tiled_load_store_ops() {
        for samples in [SampleCount::X1, SampleCount::X4] {
            assert_eq!(
                plan(PassKind::Dynamic, samples, false).attachments(),
                plan(PassKind::Tiled, samples, false).attachments()
            );
        }
    }

    #[test]
    fn transient_attachments_never_store() {
        for kind in PassKind::ALL {
            for samples in [SampleCount::X1, SampleCount::X4] {
                for a in plan(kind, samples, false).attachments() {
                    if a.transient {
                        assert_eq!(a.store, S::DontCare, "{kind} x{samples} {a:?}");
                        assert_ne!(a.load, L::Load, "{kind} x{samples} {a:?}");
                    }
                }
            }
        }
    }
}
