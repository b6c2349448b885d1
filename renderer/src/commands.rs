//! Command recording of one frame, one function per step: the `dont-care`
//! background secondary ([`background`]), the primary ([`primary`]) made of
//! the pass ([`pass`], with `load`'s clear [`load_clear`], the poison
//! pre-pass [`poison_pre_pass`] and the dynamic-rendering variant), the
//! separate resolve ([`resolve`]) and the post effect ([`post_pass`],
//! [`post`]), and the copy to the host ([`readback`]).
//!
//! The functions take what they record with (the device's function table,
//! layouts, target, pass set, query pool) rather than the renderer, so that
//! each step can be read, and changed, on its own.

use crate::attachment::{LoadOp, StoreOp};
use crate::context::Device;
use crate::conv;
use crate::error::{vk_err, Result};
use crate::memory::colour_barrier;
use crate::pass::PassKind;
use crate::pipeline::Layouts;
use crate::record::{begin_secondary, set_viewport, Inheritance};
use crate::render_pass::{PassId, PassSet, Plan, Role};
use crate::target::Target;
use crate::timestamps::{Stamp, QUERIES};
use ash::vk;

/// Records the `dont-care` background: a secondary that draws the clear
/// colour over every pixel.
pub(crate) fn background(
    dev: &ash::Device,
    layouts: &Layouts,
    cb: vk::CommandBuffer,
    inheritance: &Inheritance,
    extent: vk::Extent2D,
    pipeline: vk::Pipeline,
    clear: [u8; 4],
) -> Result<()> {
    begin_secondary(dev, cb, inheritance)?;
    let colour = srgb_to_linear(clear);
    // SAFETY: `cb` is recording on this thread; handles are alive.
    unsafe {
        set_viewport(dev, cb, extent);
        dev.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, pipeline);
        dev.cmd_push_constants(
            cb,
            layouts.background,
            vk::ShaderStageFlags::VERTEX,
            0,
            &1.0f32.to_ne_bytes(),
        );
        dev.cmd_push_constants(
            cb,
            layouts.background,
            vk::ShaderStageFlags::FRAGMENT,
            16,
            &f32s_bytes(&colour),
        );
        dev.cmd_draw(cb, 3, 1, 0, 0);
        dev.end_command_buffer(cb)
            .map_err(vk_err("vkEndCommandBuffer"))
    }
}

/// What the primary command buffer of a frame records with.
pub(crate) struct Primary<'a> {
    pub dev: &'a Device,
    pub layouts: &'a Layouts,
    pub target: &'a Target,
    pub passes: &'a PassSet,
    /// Null where the queue has no timestamps.
    pub queries: vk::QueryPool,
    /// sRGB-encoded clear colour.
    pub clear: [u8; 4],
    /// The depth clear (1, or 0 for the reversed-depth fault).
    pub clear_depth: f32,
    /// The poison colour of the poisoned `dont-care` variant.
    pub poison: Option<[u8; 4]>,
}

/// The clear values of one frame.
#[derive(Clone, Copy)]
pub(crate) struct Clears {
    pub colour: vk::ClearValue,
    pub depth: vk::ClearValue,
}

impl Clears {
    /// The clear values of a pass, one per attachment in attachment order
    /// (a DONT_CARE or LOAD attachment's value is ignored but still given).
    pub fn of(&self, plan: &Plan, pass: PassId) -> Vec<vk::ClearValue> {
        plan.attachments_of(pass)
            .iter()
            .map(|a| match a.role {
                Role::Depth => self.depth,
                Role::Colour | Role::Resolve | Role::Post => self.colour,
            })
            .collect()
    }
}

/// Records the frame's primary: the global barrier, `load`'s clear, the
/// poison pre-pass, the pass executing `secondaries`, the separate resolve
/// and the post pass, with a timestamp between the steps (the stamps of
/// `timestamps`).
pub(crate) fn primary(
    p: &Primary<'_>,
    cb: vk::CommandBuffer,
    secondaries: &[vk::CommandBuffer],
) -> Result<()> {
    let dev = &p.dev.raw;
    let t = p.target;
    let begin =
        vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
    let clear = srgb_to_linear(p.clear);
    let clears = Clears {
        colour: vk::ClearValue {
            color: vk::ClearColorValue { float32: clear },
        },
        depth: vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: p.clear_depth,
                stencil: 0,
            },
        },
    };
    let area = vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent: vk::Extent2D {
            width: t.width,
            height: t.height,
        },
    };
    let q = p.queries;
    let ts = |stamp: Stamp| {
        if q != vk::QueryPool::null() {
            // SAFETY: `cb` is recording; the query was reset this frame.
            unsafe { dev.cmd_write_timestamp(cb, stamp.stage(), q, stamp.query()) };
        }
    };
    let colour_image = t.msaa.as_ref().unwrap_or(&t.resolved);
    // SAFETY: `cb` belongs to the current slot, whose previous submission
    // finished; every handle is alive until this frame's readback value.
    unsafe {
        dev.begin_command_buffer(cb, &begin)
            .map_err(vk_err("vkBeginCommandBuffer"))?;
        // The previous frame (same images) and the scene upload finished
        // before this frame starts: one global barrier orders them, since
        // the layers' sync checks do not model timeline semaphores.
        let all = vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::MEMORY_WRITE)
            .dst_access_mask(vk::AccessFlags::MEMORY_READ | vk::AccessFlags::MEMORY_WRITE);
        dev.cmd_pipeline_barrier(
            cb,
            vk::PipelineStageFlags::ALL_COMMANDS,
            vk::PipelineStageFlags::ALL_COMMANDS,
            vk::DependencyFlags::empty(),
            &[all],
            &[],
            &[],
        );
        if q != vk::QueryPool::null() {
            dev.cmd_reset_query_pool(cb, q, 0, QUERIES);
        }
        ts(Stamp::Start);
        if t.plan.kind == PassKind::Load {
            load_clear(dev, cb, colour_image.raw, clear);
        }
        if let (true, Some(poison)) = (t.plan.poisoned, p.poison) {
            poison_pre_pass(dev, cb, p.passes, t, area, poison);
        }
        ts(Stamp::BeforePass);
        pass(p.dev, p.layouts, cb, t, p.passes, secondaries, clears, area);
        ts(Stamp::AfterPass);
        if t.plan.resolves_outside() {
            resolve(dev, cb, t);
        }
        ts(Stamp::AfterResolve);
        if t.plan.kind == PassKind::TwoPass {
            post_pass(dev, p.layouts, cb, t, p.passes, clears, area);
        }
        ts(Stamp::AfterPost);
        ts(Stamp::End);
        dev.end_command_buffer(cb)
            .map_err(vk_err("vkEndCommandBuffer"))
    }
}

/// `load`: clears the colour image through memory outside the pass (the
/// pass then LOADs it).
/// SAFETY: `cb` must be recording outside any render pass; `image` is the
/// colour attachment, alive until the frame's timeline value.
pub(crate) unsafe fn load_clear(
    dev: &ash::Device,
    cb: vk::CommandBuffer,
    image: vk::Image,
    clear: [f32; 4],
) {
    let to_dst = colour_barrier(image, 1)
        .old_layout(vk::ImageLayout::UNDEFINED)
        .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
        .dst_access_mask(vk::AccessFlags::TRANSFER_WRITE);
    let range = [crate::memory::range(vk::ImageAspectFlags::COLOR, 1)];
    // SAFETY: per the function's contract.
    unsafe {
        dev.cmd_pipeline_barrier(
            cb,
            vk::PipelineStageFlags::TOP_OF_PIPE,
            vk::PipelineStageFlags::TRANSFER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[to_dst],
        );
        dev.cmd_clear_color_image(
            cb,
            image,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &vk::ClearColorValue { float32: clear },
            &range,
        );
    }
}

/// The poisoned `dont-care` variant's pre-pass: clears the colour attachment
/// to the poison colour and stores it.
/// SAFETY: `cb` must be recording outside any render pass; the plan is
/// poisoned (the poison pass and framebuffer exist).
pub(crate) unsafe fn poison_pre_pass(
    dev: &ash::Device,
    cb: vk::CommandBuffer,
    passes: &PassSet,
    t: &Target,
    area: vk::Rect2D,
    poison: [u8; 4],
) {
    let clears = Clears {
        colour: vk::ClearValue {
            color: vk::ClearColorValue {
                float32: srgb_to_linear(poison),
            },
        },
        depth: vk::ClearValue::default(),
    }
    .of(&t.plan, PassId::Poison);
    let info = vk::RenderPassBeginInfo::default()
        .render_pass(passes.objects.poison)
        .framebuffer(t.poison_framebuffer)
        .render_area(area)
        .clear_values(&clears);
    // SAFETY: per the function's contract.
    unsafe {
        dev.cmd_begin_render_pass(cb, &info, vk::SubpassContents::INLINE);
        dev.cmd_end_render_pass(cb);
    }
}

/// The pass that draws the scene: the main render pass executing
/// `secondaries` (and, for `subpass`, the post effect in subpass 1), or for
/// `dynamic` the same through dynamic rendering.
/// SAFETY: `cb` must be recording outside any render pass; `secondaries` were
/// recorded for this target's pass (or dynamic rendering).
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn pass(
    dev: &Device,
    layouts: &Layouts,
    cb: vk::CommandBuffer,
    t: &Target,
    passes: &PassSet,
    secondaries: &[vk::CommandBuffer],
    clears: Clears,
    area: vk::Rect2D,
) {
    if t.plan.kind == PassKind::Dynamic {
        // SAFETY: per the function's contract.
        unsafe { dynamic_pass(dev, cb, t, secondaries, clears, area) };
        return;
    }
    let raw = &dev.raw;
    let values = clears.of(&t.plan, PassId::Main);
    let info = vk::RenderPassBeginInfo::default()
        .render_pass(passes.objects.main)
        .framebuffer(t.framebuffer)
        .render_area(area)
        .clear_values(&values);
    // SAFETY: per the function's contract.
    unsafe {
        raw.cmd_begin_render_pass(cb, &info, vk::SubpassContents::SECONDARY_COMMAND_BUFFERS);
        raw.cmd_execute_commands(cb, secondaries);
        if t.plan.kind == PassKind::Subpass {
            raw.cmd_next_subpass(cb, vk::SubpassContents::INLINE);
            post(raw, cb, passes.post, layouts.post_input, t);
        }
        raw.cmd_end_render_pass(cb);
    }
}

/// `dynamic`: `tiled` through vkCmdBeginRendering, with the layout
/// transitions a render pass would have made.
/// SAFETY: `cb` must be recording outside any render pass.
unsafe fn dynamic_pass(
    dev: &Device,
    cb: vk::CommandBuffer,
    t: &Target,
    secondaries: &[vk::CommandBuffer],
    clears: Clears,
    area: vk::Rect2D,
) {
    let raw = &dev.raw;
    let attach = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
    let depth_layout = vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
    let mut before = vec![];
    for img in t.msaa.iter().chain([&t.resolved]) {
        before.push(
            colour_barrier(img.raw, 1)
                .old_layout(vk::ImageLayout::UNDEFINED)
                .new_layout(attach)
                .src_access_mask(vk::AccessFlags::empty())
                .dst_access_mask(
                    vk::AccessFlags::COLOR_ATTACHMENT_READ
                        | vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
                ),
        );
    }
    before.push(
        colour_barrier(t.depth.raw, 1)
            .subresource_range(crate::memory::range(vk::ImageAspectFlags::DEPTH, 1))
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(depth_layout)
            .dst_access_mask(
                vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
    );
    // SAFETY: per the function's contract.
    unsafe {
        raw.cmd_pipeline_barrier(
            cb,
            vk::PipelineStageFlags::TRANSFER
                | vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
                | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS,
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
                | vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
                | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &before,
        );
    }
    // The load/store ops of the main pass's attachments, as a render pass
    // would have them.
    let specs = t.plan.attachments_of(PassId::Main);
    let spec = |role| specs.iter().find(|a| a.role == role);
    let rendering = |role: Role, layout, clear| {
        let a = spec(role);
        vk::RenderingAttachmentInfo::default()
            .image_view(t.image(role).view)
            .image_layout(layout)
            .load_op(conv::load_op(a.map_or(LoadOp::DontCare, |a| a.load)))
            .store_op(conv::store_op(a.map_or(StoreOp::DontCare, |a| a.store)))
            .clear_value(clear)
    };
    let mut colour = rendering(Role::Colour, attach, clears.colour);
    if spec(Role::Resolve).is_some() {
        colour = colour
            .resolve_mode(vk::ResolveModeFlags::AVERAGE)
            .resolve_image_view(t.image(Role::Resolve).view)
            .resolve_image_layout(attach);
    }
    let colours = [colour];
    let depth = rendering(Role::Depth, depth_layout, clears.depth);
    let info = vk::RenderingInfo::default()
        .flags(vk::RenderingFlags::CONTENTS_SECONDARY_COMMAND_BUFFERS)
        .render_area(area)
        .layer_count(1)
        .color_attachments(&colours)
        .depth_attachment(&depth);
    let after = colour_barrier(t.resolved.raw, 1)
        .old_layout(attach)
        .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
        .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
        .dst_access_mask(vk::AccessFlags::TRANSFER_READ);
    // SAFETY: per the function's contract; the attachments are in the
    // layouts the rendering info names.
    unsafe {
        match &dev.dynamic_rendering_khr {
            Some(khr) => khr.cmd_begin_rendering(cb, &info),
            None => raw.cmd_begin_rendering(cb, &info),
        }
        raw.cmd_execute_commands(cb, secondaries);
        match &dev.dynamic_rendering_khr {
            Some(khr) => khr.cmd_end_rendering(cb),
            None => raw.cmd_end_rendering(cb),
        }
        raw.cmd_pipeline_barrier(
            cb,
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
            vk::PipelineStageFlags::TRANSFER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[after],
        );
    }
}

/// `baseline` and `load` at MSAA: `vkCmdResolveImage` of the stored MSAA
/// colour into the single-sample picture, left in TRANSFER_SRC_OPTIMAL for
/// the readback.
/// SAFETY: `cb` must be recording outside any render pass, after the pass
/// that left the MSAA colour in TRANSFER_SRC_OPTIMAL.
pub(crate) unsafe fn resolve(dev: &ash::Device, cb: vk::CommandBuffer, t: &Target) {
    let to_dst = colour_barrier(t.resolved.raw, 1)
        .old_layout(vk::ImageLayout::UNDEFINED)
        .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
        .dst_access_mask(vk::AccessFlags::TRANSFER_WRITE);
    let layers = vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    };
    let region = vk::ImageResolve {
        src_subresource: layers,
        src_offset: vk::Offset3D::default(),
        dst_subresource: layers,
        dst_offset: vk::Offset3D::default(),
        extent: vk::Extent3D {
            width: t.width,
            height: t.height,
            depth: 1,
        },
    };
    let msaa = t.msaa.as_ref().map_or(t.resolved.raw, |m| m.raw);
    let to_src = colour_barrier(t.resolved.raw, 1)
        .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
        .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
        .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
        .dst_access_mask(vk::AccessFlags::TRANSFER_READ);
    // SAFETY: per the function's contract.
    unsafe {
        dev.cmd_pipeline_barrier(
            cb,
            vk::PipelineStageFlags::TOP_OF_PIPE,
            vk::PipelineStageFlags::TRANSFER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[to_dst],
        );
        dev.cmd_resolve_image(
            cb,
            msaa,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            t.resolved.raw,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &[region],
        );
        dev.cmd_pipeline_barrier(
            cb,
            vk::PipelineStageFlags::TRANSFER,
            vk::PipelineStageFlags::TRANSFER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[to_src],
        );
    }
}

/// `two-pass`'s second pass: the post effect reading the resolved picture.
/// SAFETY: `cb` must be recording outside any render pass, after the main
/// pass; the plan is `two-pass` (the post pass and framebuffer exist).
pub(crate) unsafe fn post_pass(
    dev: &ash::Device,
    layouts: &Layouts,
    cb: vk::CommandBuffer,
    t: &Target,
    passes: &PassSet,
    clears: Clears,
    area: vk::Rect2D,
) {
    let values = clears.of(&t.plan, PassId::Post);
    let info = vk::RenderPassBeginInfo::default()
        .render_pass(passes.objects.post)
        .framebuffer(t.post_framebuffer)
        .render_area(area)
        .clear_values(&values);
    // SAFETY: per the function's contract.
    unsafe {
        dev.cmd_begin_render_pass(cb, &info, vk::SubpassContents::INLINE);
        post(dev, cb, passes.post, layouts.post_fetch, t);
        dev.cmd_end_render_pass(cb);
    }
}

/// The full-screen post effect (inline, inside the current subpass).
/// SAFETY: `cb` must be recording inside a subpass compatible with `pipeline`.
pub(crate) unsafe fn post(
    dev: &ash::Device,
    cb: vk::CommandBuffer,
    pipeline: vk::Pipeline,
    layout: vk::PipelineLayout,
    t: &Target,
) {
    let size = [t.width as f32, t.height as f32, 0.0, 0.0];
    // SAFETY: per the function's contract.
    unsafe {
        set_viewport(
            dev,
            cb,
            vk::Extent2D {
                width: t.width,
                height: t.height,
            },
        );
        dev.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, pipeline);
        dev.cmd_bind_descriptor_sets(
            cb,
            vk::PipelineBindPoint::GRAPHICS,
            layout,
            0,
            &[t.post_set],
            &[],
        );
        dev.cmd_push_constants(
            cb,
            layout,
            vk::ShaderStageFlags::VERTEX,
            0,
            &0.0f32.to_ne_bytes(),
        );
        dev.cmd_push_constants(
            cb,
            layout,
            vk::ShaderStageFlags::FRAGMENT,
            16,
            &f32s_bytes(&size),
        );
        dev.cmd_draw(cb, 3, 1, 0, 0);
    }
}

/// Records the copy of the picture into the host-visible readback buffer.
pub(crate) fn readback(dev: &ash::Device, cb: vk::CommandBuffer, t: &Target) -> Result<()> {
    let begin =
        vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
    let region = vk::BufferImageCopy::default()
        .buffer_row_length(t.width)
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D {
            width: t.width,
            height: t.height,
            depth: 1,
        });
    let to_host = vk::BufferMemoryBarrier::default()
        .buffer(t.readback.raw)
        .size(vk::WHOLE_SIZE)
        .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
        .dst_access_mask(vk::AccessFlags::HOST_READ)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED);
    // SAFETY: `cb` belongs to the current slot; the image is in
    // TRANSFER_SRC_OPTIMAL after the render submission (its final layout
    // or last barrier), which this submission waits for.
    unsafe {
        dev.begin_command_buffer(cb, &begin)
            .map_err(vk_err("vkBeginCommandBuffer"))?;
        dev.cmd_copy_image_to_buffer(
            cb,
            t.output().raw,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            t.readback.raw,
            &[region],
        );
        dev.cmd_pipeline_barrier(
            cb,
            vk::PipelineStageFlags::TRANSFER,
            vk::PipelineStageFlags::HOST,
            vk::DependencyFlags::empty(),
            &[],
            &[to_host],
            &[],
        );
        dev.end_command_buffer(cb)
            .map_err(vk_err("vkEndCommandBuffer"))
    }
}

/// The linear value an sRGB attachment encodes back to `c`'s bytes.
pub(crate) fn srgb_to_linear(c: [u8; 4]) -> [f32; 4] {
    let f = |v: u8| {
        let s = v as f32 / 255.0;
        if s <= 0.04045 {
            s / 12.92
        } else {
            ((s + 0.055) / 1.055).powf(2.4)
        }
    };
    [f(c[0]), f(c[1]), f(c[2]), c[3] as f32 / 255.0]
}

fn f32s_bytes(v: &[f32; 4]) -> [u8; 16] {
    let mut out = [0u8; 16];
    for (d, x) in out.chunks_exact_mut(4).zip(v) {
        d.copy_from_slice(&x.to_ne_bytes());
    }
    out
}
