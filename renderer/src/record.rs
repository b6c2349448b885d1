//! Parallel recording of secondary command buffers, as in the multi-threaded
//! viewer vkgate started from (README, "What vkgate is"): each
//! worker thread owns its command pools (one per frame in flight, reset once
//! the GPU is done with their frame, never freed) and records one secondary
//! command buffer for its contiguous range of draws inside the render pass.
//! Nothing is shared between the threads but read-only handles: no lock, no
//! shared pool.

use crate::chunk::{slow_gpu_redraws, Chunk, IndexWidth};
use crate::error::{vk_err, RenderError, Result};
use crate::pipeline::mesh_flags::HEADLIGHT;
use crate::pipeline::{MESH_FRAGMENT_BYTES, MVP_BYTES};
use ash::vk;
use glam::Mat4;
use serde::Serialize;
use std::ops::Range;
use std::time::Instant;

/// Frames in flight: each worker has a pool per slot.
pub(crate) const FRAMES_IN_FLIGHT: usize = 2;

pub(crate) struct Worker {
    pools: [vk::CommandPool; FRAMES_IN_FLIGHT],
    /// Per slot, the secondaries allocated from its pool so far: a frame
    /// uses as many as the thread records pieces (reset with the pool,
    /// never freed before the worker is destroyed).
    buffers: [Vec<vk::CommandBuffer>; FRAMES_IN_FLIGHT],
    /// Per slot, whether its pool holds commands not yet reset. The
    /// renderer resets a slot's pools as soon as its frame's wait returns
    /// (`Worker::reset`), off the recording's critical path: on lavapipe
    /// the reset frees every command one by one and took 40 % of a
    /// 20,000-draw recording. A pool still holding commands (the frame
    /// failed before its wait) is reset by the next frame's first piece.
    recorded: [bool; FRAMES_IN_FLIGHT],
}

impl Worker {
    pub fn new(dev: &ash::Device, family: u32) -> Result<Worker> {
        let mut w = Worker {
            pools: [vk::CommandPool::null(); FRAMES_IN_FLIGHT],
            buffers: Default::default(),
            recorded: [false; FRAMES_IN_FLIGHT],
        };
        for slot in 0..FRAMES_IN_FLIGHT {
            let info = vk::CommandPoolCreateInfo::default()
                .queue_family_index(family)
                .flags(vk::CommandPoolCreateFlags::TRANSIENT);
            // SAFETY: valid create info; destroyed in `destroy`.
            match unsafe { dev.create_command_pool(&info, None) } {
                Ok(p) => w.pools[slot] = p,
                Err(e) => {
                    w.destroy(dev);
                    return Err(RenderError::vk("vkCreateCommandPool", e));
                }
            }
            if let Err(e) = w.buffer(dev, slot, 0) {
                w.destroy(dev);
                return Err(e);
            }
        }
        Ok(w)
    }

    /// The `n`th secondary of `slot`, allocated from the slot's pool on
    /// first use. Called only by the thread the worker is lent to.
    fn buffer(&mut self, dev: &ash::Device, slot: usize, n: usize) -> Result<vk::CommandBuffer> {
        while self.buffers[slot].len() <= n {
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(self.pools[slot])
                .level(vk::CommandBufferLevel::SECONDARY)
                .command_buffer_count(1);
            // SAFETY: the pool is alive and owned by this worker, which is
            // borrowed mutably: nothing else uses the pool meanwhile.
            let b = unsafe { dev.allocate_command_buffers(&alloc) }
                .map_err(vk_err("vkAllocateCommandBuffers"))?;
            self.buffers[slot].push(b[0]);
        }
        Ok(self.buffers[slot][n])
    }

    /// Resets `slot`'s pool if it holds commands; says whether it did. The
    /// caller guarantees that the GPU is done with them (the frame's
    /// timeline value was reached) and that nothing else uses this worker
    /// meanwhile (`&mut`).
    pub fn reset(&mut self, dev: &ash::Device, slot: usize) -> Result<bool> {
        if self.recorded[slot] {
            // SAFETY: the pool is owned by this worker, externally
            // synchronised by the `&mut` borrow; none of its buffers is
            // pending (the caller's guarantee above).
            unsafe { dev.reset_command_pool(self.pools[slot], vk::CommandPoolResetFlags::empty()) }
                .map_err(vk_err("vkResetCommandPool"))?;
            self.recorded[slot] = false;
            return Ok(true);
        }
        Ok(false)
    }

    pub fn destroy(&self, dev: &ash::Device) {
        // SAFETY: the GPU is done with these buffers (device idle); null
        // pools are ignored. Destroying a pool frees its buffers.
        unsafe {
            for &p in &self.pools {
                dev.destroy_command_pool(p, None);
            }
        }
    }
}

/// One thread's recording in one frame: the worker lent to it, the frame's
/// slot, and how many of the slot's secondaries it has used. The first
/// piece resets the slot's pool if the last frame's wait did not.
pub(crate) struct Recording<'w> {
    worker: &'w mut Worker,
    slot: usize,
    used: usize,
    thread: String,
}

/// A recorded piece: its secondary and when and by whom it was recorded.
pub(crate) struct Recorded {
    pub buffer: vk::CommandBuffer,
    pub span: ThreadSpan,
}

impl<'w> Recording<'w> {
    pub fn new(worker: &'w mut Worker, slot: usize) -> Recording<'w> {
        Recording {
            worker,
            slot,
            used: 0,
            thread: format!("{:?}", std::thread::current().id()),
        }
    }

    /// Records the draws of `range` into this thread's next secondary.
    pub fn piece(
        &mut self,
        dev: &ash::Device,
        range: Range<usize>,
        ctx: &DrawContext<'_>,
        epoch: Instant,
    ) -> Result<Recorded> {
        let (first_draw, draws) = (range.start, range.len());
        self.record(dev, ctx, epoch, first_draw, draws, |cb| {
            // SAFETY: `cb` is recording in this thread only, set up by
            // `record`; all handles in `ctx` stay alive until the frame's
            // timeline value is reached.
            unsafe { record_draws(dev, cb, range, ctx) }
        })
    }

    /// The floor: one range's calls, planned beforehand by [`plan_floor`],
    /// issued into one secondary. Only the issuing is timed, so the span is
    /// what the driver's own calls cost on this device.
    pub fn floor(
        &mut self,
        dev: &ash::Device,
        plan: &FloorPlan,
        ctx: &DrawContext<'_>,
        epoch: Instant,
    ) -> Result<Recorded> {
        self.record(dev, ctx, epoch, plan.first_draw, plan.calls.len(), |cb| {
            for calls in &plan.calls {
                // SAFETY: as in `piece`; the plan's handles are `ctx`'s.
                unsafe { emit(dev, cb, ctx.layout, calls) };
            }
        })
    }

    /// This thread's next secondary, `body` recording its draws between
    /// the setup every secondary needs (viewport, pipeline, vertex buffer,
    /// the fragment push constants, which are not inherited) and its end;
    /// the first one of the frame resets the slot's pool if it still holds
    /// commands (see `Worker::recorded`).
    fn record(
        &mut self,
        dev: &ash::Device,
        ctx: &DrawContext<'_>,
        epoch: Instant,
        first_draw: usize,
        draws: usize,
        body: impl FnOnce(vk::CommandBuffer),
    ) -> Result<Recorded> {
        let start = Instant::now();
        let pool = self.worker.pools[self.slot];
        // The renderer waited on this slot's last timeline value before
        // reusing the slot, so none of the pool's buffers is pending.
        let reset = self.used == 0 && self.worker.reset(dev, self.slot)?;
        let reset_ms = if reset {
            start.elapsed().as_secs_f64() * 1e3
        } else {
            0.0
        };
        let cb = self.worker.buffer(dev, self.slot, self.used)?;
        self.used += 1;
        self.worker.recorded[self.slot] = true;
        begin_secondary(dev, cb, &ctx.inheritance)?;
        // SAFETY: `cb` was just begun, on this thread only; the handles in
        // `ctx` are alive.
        unsafe {
            set_viewport(dev, cb, ctx.extent);
            dev.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, ctx.pipeline);
            dev.cmd_bind_vertex_buffers(cb, 0, &[ctx.vertices], &[0]);
            dev.cmd_push_constants(
                cb,
                ctx.layout,
                vk::ShaderStageFlags::FRAGMENT,
                MVP_BYTES,
                &fragment_constants(ctx),
            );
        }
        body(cb);
        // SAFETY: `cb` is recording on this thread.
        unsafe { dev.end_command_buffer(cb) }.map_err(vk_err("vkEndCommandBuffer"))?;
        let end = Instant::now();
        let ms = |t: Instant| t.duration_since(epoch).as_secs_f64() * 1e3;
        Ok(Recorded {
            buffer: cb,
            span: ThreadSpan {
                thread: self.thread.clone(),
                pool: ash::vk::Handle::as_raw(pool),
                first_draw,
                draws,
                start_ms: ms(start),
                end_ms: ms(end),
                reset_ms,
            },
        })
    }
}

/// Where the secondaries render: a render-pass subpass, or dynamic rendering.
#[derive(Clone, Copy)]
pub(crate) enum Inheritance {
    RenderPass {
        pass: vk::RenderPass,
        subpass: u32,
        framebuffer: vk::Framebuffer,
    },
    Dynamic {
        colour: vk::Format,
        depth: vk::Format,
        samples: crate::sample_count::SampleCount,
    },
}

/// Everything a worker reads while recording (handles are Copy and the
/// device's function table is Sync).
#[derive(Clone, Copy)]
pub(crate) struct DrawContext<'a> {
    pub pipeline: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    pub vertices: vk::Buffer,
    pub indices16: vk::Buffer,
    pub indices32: vk::Buffer,
    pub material_sets: &'a [vk::DescriptorSet],
    pub chunks: &'a [Chunk],
    /// Per instance: its model matrix. Draw item `i` is chunk `i % chunks`
    /// of instance `i / chunks` (instance-major, so the order is fixed).
    pub instances: &'a [Mat4],
    pub view_projection: Mat4,
    pub extent: vk::Extent2D,
    pub inheritance: Inheritance,
    /// `slow-gpu`: after its own draws, each thread redraws those of its
    /// range that the fraction selects.
    pub redraw: Option<Redraw>,
    /// The mesh fragment shader's texel offset (zero when drawing a case).
    pub texel_offset: [f32; 2],
    /// The mesh fragment shader's flags for every material (injected
    /// faults: V flipped, the sRGB encode skipped or doubled)...
    pub flags: u32,
    /// ...and per material: whether it has no texture (the headlight).
    pub untextured: &'a [bool],
    /// The projection's x and y scale (the headlight) and its near and far
    /// distance (the coverage pass's depth).
    pub projection: [f32; 4],
    /// Injected faults: one draw left out; the first and the last
    /// material's sets swapped.
    pub dropped_draw: Option<usize>,
    pub swap_materials: bool,
    /// The coverage pass: each draw in the flat colour of its index + 1.
    pub draw_ids: bool,
}

/// The `slow-gpu` redraws of a frame.
#[derive(Clone, Copy)]
pub(crate) struct Redraw {
    /// The mesh pipeline with LESS_OR_EQUAL (same layout as the mesh's).
    pub pipeline: vk::Pipeline,
    /// P in (0, 1]: see `chunk::slow_gpu_redraws`.
    pub fraction: f32,
}

impl DrawContext<'_> {
    pub fn draw_count(&self) -> usize {
        self.chunks.len() * self.instances.len().max(1)
    }
}

/// Which OS thread recorded which range of draws with which pool, and when.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ThreadSpan {
    pub thread: String,
    pub pool: u64,
    pub first_draw: usize,
    pub draws: usize,
    /// Milliseconds since the frame's recording began.
    pub start_ms: f64,
    pub end_ms: f64,
    /// Of which: resetting the pool, where the last frame's wait did not
    /// (`Worker::recorded`); exactly zero when the pool came empty.
    pub reset_ms: f64,
}

/// Records every worker's secondary for `slot` on its own scoped thread,
/// one contiguous range each: the reference the persistent pool
/// (`record_pool`) is measured against.
pub(crate) fn record_parallel(
    dev: &ash::Device,
    workers: &mut [Worker],
    slot: usize,
    ranges: &[Range<usize>],
    ctx: &DrawContext<'_>,
    epoch: Instant,
) -> Result<Vec<Recorded>> {
    debug_assert_eq!(workers.len(), ranges.len());
    std::thread::scope(|s| {
        let handles: Vec<_> = workers
            .iter_mut()
            .zip(ranges.iter().cloned())
            .map(|(worker, range)| {
                s.spawn(move || Recording::new(worker, slot).piece(dev, range, ctx, epoch))
            })
            .collect();
        join_all(handles)
    })
}

/// The fragment push-constant range every secondary sets once (push
/// constants are not inherited): texel offset, flags, draw id 0 (textured
/// drawing), the projection's parameters.
fn fragment_constants(ctx: &DrawContext<'_>) -> [u8; MESH_FRAGMENT_BYTES as usize] {
    let words: [[u8; 4]; 8] = [
        ctx.texel_offset[0].to_ne_bytes(),
        ctx.texel_offset[1].to_ne_bytes(),
        ctx.flags.to_ne_bytes(),
        0u32.to_ne_bytes(),
        ctx.projection[0].to_ne_bytes(),
        ctx.projection[1].to_ne_bytes(),
        ctx.projection[2].to_ne_bytes(),
        ctx.projection[3].to_ne_bytes(),
    ];
    let mut out = [0u8; MESH_FRAGMENT_BYTES as usize];
    for (dst, w) in out.chunks_exact_mut(4).zip(words) {
        dst.copy_from_slice(&w);
    }
    out
}

/// Records the draws of `range` (and their `slow-gpu` redraws) into `cb`.
/// SAFETY: `cb` must be recording, set up as `Recording::record` does;
/// every handle in `ctx` alive.
unsafe fn record_draws(
    dev: &ash::Device,
    cb: vk::CommandBuffer,
    range: Range<usize>,
    ctx: &DrawContext<'_>,
) {
    let mut bound = Bound::NOTHING;
    // SAFETY: per the function's contract.
    unsafe {
        for item in range.clone().filter(|i| Some(*i) != ctx.dropped_draw) {
            draw_item(dev, cb, ctx, item, &mut bound);
        }
        if let Some(redraw) = ctx.redraw {
            // Same layout: the bound material set and index buffer stay valid.
            dev.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, redraw.pipeline);
            for item in range.filter(|&i| slow_gpu_redraws(i, redraw.fraction)) {
                draw_item(dev, cb, ctx, item, &mut bound);
            }
        }
    }
}

/// What a secondary has bound so far.
struct Bound {
    material: usize,
    width: Option<IndexWidth>,
}

impl Bound {
    /// A fresh secondary: nothing bound (no material has index `MAX`).
    const NOTHING: Bound = Bound {
        material: usize::MAX,
        width: None,
    };
}

/// The calls that draw one item: a material bind where the material changes
/// (its descriptor set and fragment flags), an index-buffer bind where the
/// index width changes, the coverage pass's draw id, then the push constant
/// and the indexed draw SPEC asks for. Deciding them ([`plan_item`]) is the
/// recorder's own work; issuing them ([`emit`]) is the driver's. The floor
/// (`Recording::floor`) issues a plan made beforehand, so the two differ by
/// exactly the deciding.
#[derive(Clone, Copy)]
pub(crate) struct DrawCalls {
    material: Option<(vk::DescriptorSet, u32)>,
    index: Option<(vk::Buffer, vk::IndexType)>,
    draw_id: Option<u32>,
    mvp: [u8; MVP_BYTES as usize],
    index_count: u32,
    first_index: u32,
    vertex_offset: i32,
}

/// The calls for draw item `item` (chunk `item % chunks` of instance
/// `item / chunks`), given what is bound.
fn plan_item(ctx: &DrawContext<'_>, item: usize, bound: &mut Bound) -> DrawCalls {
    let n = ctx.chunks.len().max(1);
    let chunk = &ctx.chunks[item % n];
    let model = ctx
        .instances
        .get(item / n)
        .copied()
        .unwrap_or(Mat4::IDENTITY);
    let mut material = None;
    if chunk.material != bound.material {
        let last = ctx.material_sets.len().saturating_sub(1);
        let set = match chunk.material {
            m if !ctx.swap_materials => m,
            0 => last,
            m if m == last => 0,
            m => m,
        };
        let headlight = if ctx.untextured.get(chunk.material) == Some(&true) {
            HEADLIGHT
        } else {
            0
        };
        material = Some((ctx.material_sets[set], ctx.flags | headlight));
        bound.material = chunk.material;
    }
    let mut index = None;
    if bound.width != Some(chunk.width) {
        let buffer = match chunk.width {
            IndexWidth::U16 => ctx.indices16,
            IndexWidth::U32 => ctx.indices32,
        };
        index = Some((buffer, crate::conv::index_type(chunk.width)));
        bound.width = Some(chunk.width);
    }
    DrawCalls {
        material,
        index,
        draw_id: ctx
            .draw_ids
            .then(|| u32::try_from(item + 1).unwrap_or(u32::MAX)),
        mvp: bytemuck_mat4(&(ctx.view_projection * model)),
        index_count: chunk.index_count,
        first_index: chunk.first_index,
        vertex_offset: chunk.vertex_offset,
    }
}

/// Records draw item `item`, deciding its calls as it goes.
/// SAFETY: as [`emit`].
unsafe fn draw_item(
    dev: &ash::Device,
    cb: vk::CommandBuffer,
    ctx: &DrawContext<'_>,
    item: usize,
    bound: &mut Bound,
) {
    let calls = plan_item(ctx, item, bound);
    // SAFETY: per the function's contract.
    unsafe { emit(dev, cb, ctx.layout, &calls) }
}

/// Issues one item's calls.
/// SAFETY: `cb` must be recording inside the render pass (or dynamic
/// rendering) with a mesh pipeline of `layout` and the vertex buffer bound;
/// every handle in `calls` alive.
unsafe fn emit(
    dev: &ash::Device,
    cb: vk::CommandBuffer,
    layout: vk::PipelineLayout,
    calls: &DrawCalls,
) {
    // SAFETY: per the function's contract.
    unsafe {
        if let Some((set, flags)) = calls.material {
            dev.cmd_bind_descriptor_sets(
                cb,
                vk::PipelineBindPoint::GRAPHICS,
                layout,
                0,
                &[set],
                &[],
            );
            dev.cmd_push_constants(
                cb,
                layout,
                vk::ShaderStageFlags::FRAGMENT,
                MVP_BYTES + 8,
                &flags.to_ne_bytes(),
            );
        }
        if let Some((buffer, kind)) = calls.index {
            dev.cmd_bind_index_buffer(cb, buffer, 0, kind);
        }
        if let Some(id) = calls.draw_id {
            dev.cmd_push_constants(
                cb,
                layout,
                vk::ShaderStageFlags::FRAGMENT,
                MVP_BYTES + 12,
                &id.to_ne_bytes(),
            );
        }
        dev.cmd_push_constants(cb, layout, vk::ShaderStageFlags::VERTEX, 0, &calls.mvp);
        dev.cmd_draw_indexed(
            cb,
            calls.index_count,
            1,
            calls.first_index,
            calls.vertex_offset,
            0,
        );
    }
}

/// The floor's plan: every item's calls, decided before anything is timed,
/// one plan per range (each a secondary of its own, so each starts with
/// nothing bound). Plain frames only: the faults that change which draws
/// are recorded (`drop-draw`, `slow-gpu`) have no floor.
pub(crate) fn plan_floor(ctx: &DrawContext<'_>, ranges: &[Range<usize>]) -> Result<Vec<FloorPlan>> {
    if ctx.dropped_draw.is_some() || ctx.redraw.is_some() {
        return Err(RenderError::NotSupported(
            "the recording floor measures plain frames, without injected faults".into(),
        ));
    }
    Ok(ranges
        .iter()
        .map(|range| {
            let mut bound = Bound::NOTHING;
            FloorPlan {
                first_draw: range.start,
                calls: range
                    .clone()
                    .map(|i| plan_item(ctx, i, &mut bound))
                    .collect(),
            }
        })
        .collect())
}

/// One secondary's planned calls (see [`plan_floor`]).
pub(crate) struct FloorPlan {
    first_draw: usize,
    calls: Vec<DrawCalls>,
}

/// The floor on several threads: each worker issues one plan into its
/// secondary on a scoped thread of its own. The threads' spans are what the
/// driver's calls cost when that many threads issue them at once; the
/// spawn and join fall outside the spans.
pub(crate) fn record_floor(
    dev: &ash::Device,
    workers: &mut [Worker],
    slot: usize,
    plans: &[FloorPlan],
    ctx: &DrawContext<'_>,
    epoch: Instant,
) -> Result<Vec<Recorded>> {
    debug_assert_eq!(workers.len(), plans.len());
    if let ([worker], [plan]) = (&mut *workers, plans) {
        return Ok(vec![
            Recording::new(worker, slot).floor(dev, plan, ctx, epoch)?
        ]);
    }
    std::thread::scope(|s| {
        let handles: Vec<_> = workers
            .iter_mut()
            .zip(plans)
            .map(|(worker, plan)| {
                s.spawn(move || Recording::new(worker, slot).floor(dev, plan, ctx, epoch))
            })
            .collect();
        join_all(handles)
    })
}

/// The scoped recording threads' results, in spawn order.
fn join_all(
    handles: Vec<std::thread::ScopedJoinHandle<'_, Result<Recorded>>>,
) -> Result<Vec<Recorded>> {
    handles
        .into_iter()
        .map(|h| {
            h.join().unwrap_or_else(|_| {
                Err(RenderError::Internal("a recording thread panicked".into()))
            })
        })
        .collect()
}

/// Begins a secondary that continues the render pass (or dynamic rendering).
pub(crate) fn begin_secondary(
    dev: &ash::Device,
    cb: vk::CommandBuffer,
    inh: &Inheritance,
) -> Result<()> {
    let formats;
    let mut rendering;
    let mut inheritance = vk::CommandBufferInheritanceInfo::default();
    match *inh {
        Inheritance::RenderPass {
            pass,
            subpass,
            framebuffer,
        } => {
            inheritance = inheritance
                .render_pass(pass)
                .subpass(subpass)
                .framebuffer(framebuffer);
        }
        Inheritance::Dynamic {
            colour,
            depth,
            samples,
        } => {
            formats = [colour];
            rendering = vk::CommandBufferInheritanceRenderingInfo::default()
                .color_attachment_formats(&formats)
                .depth_attachment_format(depth)
                .rasterization_samples(crate::conv::sample_count_flags(samples));
            inheritance = inheritance.push_next(&mut rendering);
        }
    }
    let begin = vk::CommandBufferBeginInfo::default()
        .flags(
            vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT
                | vk::CommandBufferUsageFlags::RENDER_PASS_CONTINUE,
        )
        .inheritance_info(&inheritance);
    // SAFETY: `cb` was reset with its pool and is recorded by this thread only.
    unsafe { dev.begin_command_buffer(cb, &begin) }.map_err(vk_err("vkBeginCommandBuffer"))
}

/// Viewport and scissor are dynamic state, which secondaries do not inherit.
/// SAFETY: `cb` must be recording.
pub(crate) unsafe fn set_viewport(dev: &ash::Device, cb: vk::CommandBuffer, extent: vk::Extent2D) {
    let viewport = vk::Viewport {
        x: 0.0,
        y: 0.0,
        width: extent.width as f32,
        height: extent.height as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    };
    // SAFETY: per the function's contract.
    unsafe {
        dev.cmd_set_viewport(cb, 0, &[viewport]);
        dev.cmd_set_scissor(
            cb,
            0,
            &[vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent,
            }],
        );
    }
}

fn bytemuck_mat4(m: &Mat4) -> [u8; 64] {
    let mut out = [0u8; 64];
    for (dst, v) in out.chunks_exact_mut(4).zip(m.to_cols_array()) {
        dst.copy_from_slice(&v.to_ne_bytes());
    }
    out
}
