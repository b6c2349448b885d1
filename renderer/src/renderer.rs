//! The renderer: loads scenes, renders a configuration, reads the picture
//! back. Submission order is upload → render → readback, each a timeline
//! semaphore value that the next waits on; the host waits on values, never on
//! device idle (except in teardown).

use crate::camera::Camera;
use crate::chunk::thread_ranges;
use crate::context::{Device, DeviceChoice, Instance, Validation};
use crate::error::{vk_err, RenderError, Result};
use crate::gpu_scene::{GpuScene, Uploader};
use crate::memory::colour_barrier;
use crate::pass::PassKind;
use crate::pipeline::{create_pipeline, Layouts, PipelineKind, PipelineTarget};
use crate::record::{
    begin_secondary, record_parallel, set_viewport, DrawContext, Inheritance, ThreadSpan, Worker,
    FRAMES_IN_FLIGHT,
};
use crate::render_pass::{create_render_passes, PassObjects, Plan, COLOUR_FORMAT, DEPTH_FORMAT};
use crate::scene::Scene;
use crate::target::Target;
use crate::DeviceInfo;
use ash::vk;
use glam::Mat4;
use image::RgbaImage;
use serde::Serialize;
use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What to render.
#[derive(Clone, Debug)]
pub struct RenderConfig {
    pub width: u32,
    pub height: u32,
    /// Recording threads (≥ 1).
    pub threads: usize,
    /// MSAA sample count: 1, 2, 4 or 8.
    pub samples: u32,
    pub pass: PassKind,
    pub camera: Camera,
    /// Model matrices of the instances drawn (the draw-heavy fixture); empty
    /// draws the scene once, untransformed.
    pub instances: Vec<Mat4>,
    /// Bounds the camera frames instead of the scene's own (a grid of
    /// instances is larger than the mesh it repeats).
    pub bounds: Option<crate::scene::Aabb>,
    /// Untimed frames before the timed ones.
    pub warmup: u32,
    /// Timed frames (≥ 1); each one's picture is kept.
    pub frames: u32,
    /// sRGB-encoded clear colour (stored as the linear value the attachment
    /// encodes back to these bytes).
    pub clear: [u8; 4],
    /// `dont-care` only: poison the colour attachment through an earlier
    /// pass and leave out the background draw — a deliberately wrong variant
    /// that the reference and equivalence checks must catch.
    pub dont_care_poison: Option<[u8; 4]>,
    pub recorder: Recorder,
    /// Replaces the materials' texture filtering (accuracy measurements).
    pub texture_override: Option<crate::gpu_scene::TextureOverride>,
    /// A dependency left out on purpose (synchronisation self-tests only).
    #[doc(hidden)]
    pub sync_fault: Option<crate::render_pass::SyncFault>,
    /// How long the host waits for one frame before giving up.
    pub frame_timeout: Duration,
}

impl RenderConfig {
    pub fn new(width: u32, height: u32) -> RenderConfig {
        RenderConfig {
            width,
            height,
            threads: 1,
            samples: 1,
            pass: PassKind::Tiled,
            camera: Camera::FRONT,
            instances: vec![],
            bounds: None,
            warmup: 0,
            frames: 1,
            clear: [40, 44, 52, 255],
            dont_care_poison: None,
            sync_fault: None,
            recorder: Recorder::default(),
            texture_override: None,
            frame_timeout: Duration::from_secs(60),
        }
    }
}

/// How the worker threads that record secondaries are provided.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Recorder {
    /// Threads that live as long as the renderer (no spawn per frame).
    #[default]
    Pool,
    /// `std::thread::scope` threads spawned and joined every frame.
    Scoped,
}

/// Timings of one frame, in milliseconds.
#[derive(Clone, Debug, Default, Serialize)]
pub struct FrameTimings {
    /// Wall time of the parallel recording, spawn to join.
    pub record_ms: f64,
    pub threads: Vec<ThreadSpan>,
    /// The serial part: recording the primary (and the background secondary).
    pub primary_ms: f64,
    pub submit_ms: f64,
    /// Host wait on the frame's last timeline value.
    pub wait_ms: f64,
    /// Copying the mapped readback buffer into the picture.
    pub readback_ms: f64,
    /// The whole frame on the CPU, recording to picture.
    pub frame_ms: f64,
    /// GPU time of the frame's work from timestamps, when the queue has them.
    pub gpu_ms: Option<f64>,
    /// clear, pass, resolve, post (those the configuration has).
    pub gpu_segments: Vec<(String, f64)>,
    /// Process CPU time over wall time during the frame (1.0 = one core
    /// busy): the seed's "total CPU usage". `None` where not measurable.
    pub cpu_utilisation: Option<f64>,
}

/// CPU time of the whole process (all threads), for the utilisation figure.
fn process_cpu_time() -> Option<Duration> {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes one timespec into the valid pointer.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
        (rc == 0).then(|| Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32))
    }
    #[cfg(not(unix))]
    {
        None
    }
}

/// The result of a render: a picture per timed frame and their timings.
pub struct Frame {
    pub pictures: Vec<RgbaImage>,
    pub timings: Vec<FrameTimings>,
    /// Facts about how the configuration was realised on this device.
    pub notes: Vec<String>,
    /// Whether the transient attachments got lazily allocated memory.
    pub lazily_allocated: Option<bool>,
}

impl Frame {
    pub fn picture(&self) -> &RgbaImage {
        self.pictures
            .last()
            .expect("a frame has at least one picture")
    }
}

/// A loaded scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SceneId(usize);

/// Faults injected at the ash call boundary, so that the runner's crash and
/// timeout paths run through real result mapping and real waits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum InjectedFault {
    #[default]
    None,
    /// The next render's `vkQueueSubmit` reports `VK_ERROR_DEVICE_LOST`.
    DeviceLostOnSubmit,
    /// The next render waits on a timeline value that is never signalled.
    WaitForever,
}

struct PassSet {
    objects: PassObjects,
    mesh: vk::Pipeline,
    background: vk::Pipeline,
    post: vk::Pipeline,
}

struct Slot {
    pool: vk::CommandPool,
    primary: vk::CommandBuffer,
    readback: vk::CommandBuffer,
    background: vk::CommandBuffer,
}

pub struct Renderer {
    // Field order is not relied on for teardown: Drop destroys explicitly.
    dev: Device,
    layouts: Layouts,
    passes: HashMap<Plan, PassSet>,
    scenes: Vec<Option<GpuScene>>,
    workers: Vec<Worker>,
    pool: crate::record_pool::RecordPool,
    slots: Vec<Slot>,
    timeline: vk::Semaphore,
    /// The last value submitted for signalling.
    value: u64,
    queries: vk::QueryPool,
    frame_index: usize,
    fault: InjectedFault,
    pub upload_ms: f64,
}

const QUERIES: u32 = 6;

impl Renderer {
    /// Creates the instance and device named by `choice`.
    pub fn new(choice: &DeviceChoice, validation: Validation) -> Result<Renderer> {
        let instance = Arc::new(Instance::new(validation)?);
        let index = instance.choose(choice)?;
        Renderer::with_device(Device::new(instance, index)?)
    }

    pub fn with_device(dev: Device) -> Result<Renderer> {
        let layouts = Layouts::new(&dev)?;
        let mut r = Renderer {
            dev,
            layouts,
            passes: HashMap::new(),
            scenes: vec![],
            workers: vec![],
            pool: Default::default(),
            slots: vec![],
            timeline: vk::Semaphore::null(),
            value: 0,
            queries: vk::QueryPool::null(),
            frame_index: 0,
            fault: InjectedFault::None,
            upload_ms: 0.0,
        };
        let mut type_info = vk::SemaphoreTypeCreateInfo::default()
            .semaphore_type(vk::SemaphoreType::TIMELINE)
            .initial_value(0);
        let info = vk::SemaphoreCreateInfo::default().push_next(&mut type_info);
        // SAFETY: valid create info; destroyed in Drop.
        r.timeline = unsafe { r.dev.raw.create_semaphore(&info, None) }
            .map_err(vk_err("vkCreateSemaphore"))?;
        for _ in 0..FRAMES_IN_FLIGHT {
            let slot = r.new_slot()?;
            r.slots.push(slot);
        }
        if r.dev.info.timestamp_valid_bits > 0 {
            let info = vk::QueryPoolCreateInfo::default()
                .query_type(vk::QueryType::TIMESTAMP)
                .query_count(QUERIES);
            // SAFETY: valid create info; destroyed in Drop.
            r.queries = unsafe { r.dev.raw.create_query_pool(&info, None) }
                .map_err(vk_err("vkCreateQueryPool"))?;
        }
        Ok(r)
    }

    fn new_slot(&self) -> Result<Slot> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(self.dev.queue_family)
            .flags(vk::CommandPoolCreateFlags::TRANSIENT);
        // SAFETY: valid create info; destroyed in Drop.
        let pool = unsafe { self.dev.raw.create_command_pool(&info, None) }
            .map_err(vk_err("vkCreateCommandPool"))?;
        let alloc = |level, n| {
            let info = vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .level(level)
                .command_buffer_count(n);
            // SAFETY: the pool is alive.
            unsafe { self.dev.raw.allocate_command_buffers(&info) }
                .map_err(vk_err("vkAllocateCommandBuffers"))
        };
        let result = alloc(vk::CommandBufferLevel::PRIMARY, 2)
            .and_then(|p| Ok((p, alloc(vk::CommandBufferLevel::SECONDARY, 1)?)));
        match result {
            Ok((p, s)) => Ok(Slot {
                pool,
                primary: p[0],
                readback: p[1],
                background: s[0],
            }),
            Err(e) => {
                // SAFETY: nothing recorded yet.
                unsafe { self.dev.raw.destroy_command_pool(pool, None) };
                Err(e)
            }
        }
    }

    pub fn info(&self) -> &DeviceInfo {
        &self.dev.info
    }

    /// The layer version when validation is on.
    pub fn validation(&self) -> Option<&str> {
        self.dev.instance.validation.as_deref()
    }

    pub fn sync_validation(&self) -> bool {
        self.dev.instance.sync_validation
    }

    /// Validation-layer errors since the last call.
    pub fn take_validation_errors(&self) -> Vec<String> {
        self.dev.take_validation_errors()
    }

    /// Makes one deliberately invalid Vulkan call — vkCreateSampler with
    /// `maxLod < minLod` (VUID-VkSamplerCreateInfo-maxLod-01973) — so that a
    /// test can show the validation messenger reports errors. The sampler, if
    /// the call goes through to the driver, is destroyed at once. For tests
    /// only.
    #[doc(hidden)]
    pub fn provoke_validation_error(&self) {
        let info = vk::SamplerCreateInfo::default().min_lod(1.0).max_lod(0.0);
        // SAFETY: the device is alive; the create info is a valid structure
        // (its values break a valid-usage rule on purpose, which the layer
        // reports; drivers accept it). The sampler is never used.
        if let Ok(sampler) = unsafe { self.dev.raw.create_sampler(&info, None) } {
            // SAFETY: created just above, never used.
            unsafe { self.dev.raw.destroy_sampler(sampler, None) };
        }
    }

    pub fn inject(&mut self, fault: InjectedFault) {
        self.fault = fault;
    }

    /// Uploads a scene; it stays loaded until `unload` or drop.
    pub fn load(&mut self, scene: &Scene) -> Result<SceneId> {
        self.load_chunked(scene, crate::chunk::CHUNK_TRIANGLES)
    }

    /// As `load`, with at most `per_chunk` triangles per draw (a draw-heavy
    /// fixture fixes its draw count this way, whatever the mesh's size).
    pub fn load_chunked(&mut self, scene: &Scene, per_chunk: usize) -> Result<SceneId> {
        let start = Instant::now();
        let layouts = std::mem::replace(&mut self.layouts, Layouts::null());
        let result = GpuScene::upload(self, &layouts, scene, per_chunk);
        self.layouts = layouts;
        self.upload_ms = start.elapsed().as_secs_f64() * 1e3;
        self.scenes.push(Some(result?));
        Ok(SceneId(self.scenes.len() - 1))
    }

    pub fn unload(&mut self, id: SceneId) {
        if let Some(mut s) = self.scenes.get_mut(id.0).and_then(Option::take) {
            // Destroying while the GPU may still read it would be worse than a leak.
            if self.wait_idle_timeline().is_ok() {
                s.destroy(&self.dev);
            }
        }
    }

    /// Draw count of a scene (chunks × instances) for a config.
    pub fn chunk_count(&self, id: SceneId) -> usize {
        self.scenes
            .get(id.0)
            .and_then(Option::as_ref)
            .map_or(0, |s| s.mesh.chunks.len())
    }

    /// Checks that the device can render `cfg`, naming the missing capability.
    pub fn check_supported(&self, cfg: &RenderConfig) -> Result<()> {
        if let Some(why) = self.dev.info.samples_unsupported(cfg.samples) {
            return Err(RenderError::NotSupported(why));
        }
        if cfg.pass == PassKind::Dynamic && !self.dev.info.dynamic_rendering {
            return Err(RenderError::NotSupported(
                "dynamicRendering (Vulkan 1.3 core or VK_KHR_dynamic_rendering)".into(),
            ));
        }
        if cfg.width == 0 || cfg.height == 0 || cfg.threads == 0 || cfg.frames == 0 {
            return Err(RenderError::Input(
                "size, threads and frames must be at least 1".into(),
            ));
        }
        Ok(())
    }

    /// Renders `cfg` and reads back each timed frame's picture.
    pub fn render(&mut self, id: SceneId, cfg: &RenderConfig) -> Result<Frame> {
        self.check_supported(cfg)?;
        let poisoned = cfg.pass == PassKind::DontCare && cfg.dont_care_poison.is_some();
        let plan = Plan {
            kind: cfg.pass,
            samples: cfg.samples,
            poisoned,
            sync_fault: cfg.sync_fault,
        };
        self.ensure_pass(plan)?;
        while self.workers.len() < cfg.threads {
            let w = Worker::new(&self.dev.raw, self.dev.queue_family)?;
            self.workers.push(w);
        }
        let passes = &self.passes[&plan];
        let mut target = Target::new(
            &self.dev,
            &self.layouts,
            &passes.objects,
            plan,
            cfg.width,
            cfg.height,
        )?;
        let mut frame = Frame {
            pictures: vec![],
            timings: vec![],
            notes: vec![],
            lazily_allocated: None,
        };
        if target.has_transient {
            frame.lazily_allocated = Some(target.lazy);
            if !target.lazy {
                frame.notes.push(
                    "lazily allocated memory not available: transient attachments use device-local memory".into(),
                );
            }
        }
        let result = (|| {
            for i in 0..cfg.warmup + cfg.frames {
                let (picture, timings) = self.frame(id, cfg, &target)?;
                if i >= cfg.warmup {
                    frame.pictures.push(picture);
                    frame.timings.push(timings);
                }
            }
            Ok(())
        })();
        // The target may be destroyed only once the GPU is done with it.
        let waited = self.wait_idle_timeline();
        if waited.is_ok() || !matches!(result, Err(RenderError::DeviceLost(_))) {
            target.destroy(&self.dev);
        }
        result.and(waited).map(|()| frame)
    }

    /// Waits for everything submitted so far (bounded: teardown must not hang).
    fn wait_idle_timeline(&self) -> Result<()> {
        self.wait_value(self.value, Duration::from_secs(30), "the last submission")
    }

    fn wait_value(&self, value: u64, timeout: Duration, what: &'static str) -> Result<()> {
        let sems = [self.timeline];
        let values = [value];
        let info = vk::SemaphoreWaitInfo::default()
            .semaphores(&sems)
            .values(&values);
        let nanos = u64::try_from(timeout.as_nanos()).unwrap_or(u64::MAX);
        // SAFETY: the semaphore is alive.
        match unsafe { self.dev.raw.wait_semaphores(&info, nanos) } {
            Ok(()) => Ok(()),
            Err(vk::Result::TIMEOUT) => Err(RenderError::Timeout(what)),
            Err(e) => Err(RenderError::vk("vkWaitSemaphores", e)),
        }
    }

    fn ensure_pass(&mut self, plan: Plan) -> Result<()> {
        if self.passes.contains_key(&plan) {
            return Ok(());
        }
        let objects = create_render_passes(&self.dev, plan)?;
        let mut set = PassSet {
            objects,
            mesh: vk::Pipeline::null(),
            background: vk::Pipeline::null(),
            post: vk::Pipeline::null(),
        };
        let result = (|| {
            let main = |subpass| match plan.kind {
                PassKind::Dynamic => PipelineTarget::Dynamic {
                    colour: COLOUR_FORMAT,
                    depth: DEPTH_FORMAT,
                },
                _ => PipelineTarget::RenderPass {
                    pass: set.objects.main,
                    subpass,
                },
            };
            set.mesh = create_pipeline(
                &self.dev,
                &self.layouts,
                PipelineKind::Mesh,
                plan.samples,
                main(0),
            )?;
            if plan.kind == PassKind::DontCare {
                set.background = create_pipeline(
                    &self.dev,
                    &self.layouts,
                    PipelineKind::Background,
                    plan.samples,
                    main(0),
                )?;
            }
            match plan.kind {
                PassKind::TwoPass => {
                    let t = PipelineTarget::RenderPass {
                        pass: set.objects.post,
                        subpass: 0,
                    };
                    set.post =
                        create_pipeline(&self.dev, &self.layouts, PipelineKind::PostFetch, 1, t)?;
                }
                PassKind::Subpass => {
                    set.post = create_pipeline(
                        &self.dev,
                        &self.layouts,
                        PipelineKind::PostInput,
                        1,
                        main(1),
                    )?;
                }
                _ => {}
            }
            Ok(())
        })();
        if let Err(e) = result {
            destroy_pass_set(&self.dev, &set);
            return Err(e);
        }
        self.passes.insert(plan, set);
        Ok(())
    }

    fn frame(
        &mut self,
        id: SceneId,
        cfg: &RenderConfig,
        target: &Target,
    ) -> Result<(RgbaImage, FrameTimings)> {
        let epoch = Instant::now();
        let cpu_start = process_cpu_time();
        let slot = self.frame_index % FRAMES_IN_FLIGHT;
        self.frame_index += 1;
        if let Some(Some(s)) = self.scenes.get_mut(id.0) {
            s.sets_for(&self.dev, &self.layouts, cfg.texture_override)?;
        }
        let scene = self
            .scenes
            .get(id.0)
            .and_then(Option::as_ref)
            .ok_or_else(|| RenderError::Input("scene not loaded".into()))?;
        let passes = &self.passes[&target.plan];
        let extent = vk::Extent2D {
            width: cfg.width,
            height: cfg.height,
        };
        let inheritance = match cfg.pass {
            PassKind::Dynamic => Inheritance::Dynamic {
                colour: COLOUR_FORMAT,
                depth: DEPTH_FORMAT,
                samples: cfg.samples,
            },
            _ => Inheritance::RenderPass {
                pass: passes.objects.main,
                subpass: 0,
                framebuffer: target.framebuffer,
            },
        };
        let ctx = DrawContext {
            pipeline: passes.mesh,
            layout: self.layouts.mesh,
            vertices: scene.vertices.raw,
            indices16: scene.indices16.raw,
            indices32: scene.indices32.raw,
            material_sets: scene.sets(cfg.texture_override),
            chunks: &scene.mesh.chunks,
            instances: &cfg.instances,
            view_projection: cfg
                .camera
                .view_projection(&scene.bounds, cfg.width, cfg.height),
            extent,
            inheritance,
        };
        let ranges = thread_ranges(ctx.draw_count(), cfg.threads);
        let mut timings = FrameTimings::default();
        let rec_start = Instant::now();
        let workers = &mut self.workers[..cfg.threads];
        timings.threads = match cfg.recorder {
            Recorder::Scoped => {
                record_parallel(&self.dev.raw, workers, slot, &ranges, &ctx, epoch)?
            }
            Recorder::Pool => {
                self.pool
                    .record(&self.dev.raw, workers, slot, &ranges, &ctx, epoch)?
            }
        };
        timings.record_ms = rec_start.elapsed().as_secs_f64() * 1e3;

        let primary_start = Instant::now();
        let s = &self.slots[slot];
        let (primary, readback_cb, background_cb) = (s.primary, s.readback, s.background);
        let dev = &self.dev.raw;
        // SAFETY: the slot's previous submission finished (each frame waits
        // for its readback before the next begins).
        unsafe { dev.reset_command_pool(s.pool, vk::CommandPoolResetFlags::empty()) }
            .map_err(vk_err("vkResetCommandPool"))?;
        let background = cfg.pass == PassKind::DontCare && !target.plan.poisoned;
        if background {
            self.record_background(
                background_cb,
                &inheritance,
                extent,
                passes.background,
                cfg.clear,
            )?;
        }
        let mut secondaries = vec![];
        if background {
            secondaries.push(background_cb);
        }
        secondaries.extend(self.workers[..cfg.threads].iter().map(|w| w.buffer(slot)));
        self.record_primary(primary, cfg, target, passes, &secondaries)?;
        self.record_readback(readback_cb, target)?;
        timings.primary_ms = primary_start.elapsed().as_secs_f64() * 1e3;

        let submit_start = Instant::now();
        let render_value = self.submit(primary, self.value, "render")?;
        let done = self.submit(readback_cb, render_value, "readback")?;
        timings.submit_ms = submit_start.elapsed().as_secs_f64() * 1e3;
        let wait_start = Instant::now();
        if std::mem::take(&mut self.fault) == InjectedFault::WaitForever {
            // A real host wait on a value nobody will signal.
            self.wait_value(
                u64::MAX,
                Duration::MAX,
                "a timeline value that is never signalled",
            )?;
        }
        self.wait_value(done, cfg.frame_timeout, "the frame's readback")?;
        timings.wait_ms = wait_start.elapsed().as_secs_f64() * 1e3;

        let rb_start = Instant::now();
        let bytes = target
            .readback
            .read(&self.dev, (cfg.width * cfg.height * 4) as usize)?;
        let picture = RgbaImage::from_raw(cfg.width, cfg.height, bytes)
            .ok_or_else(|| RenderError::Input("readback size mismatch".into()))?;
        timings.readback_ms = rb_start.elapsed().as_secs_f64() * 1e3;
        self.read_timestamps(cfg, target, &mut timings)?;
        timings.frame_ms = epoch.elapsed().as_secs_f64() * 1e3;
        if let (Some(a), Some(b)) = (cpu_start, process_cpu_time()) {
            timings.cpu_utilisation =
                Some(b.saturating_sub(a).as_secs_f64() * 1e3 / timings.frame_ms.max(1e-9));
        }
        Ok((picture, timings))
    }

    fn record_background(
        &self,
        cb: vk::CommandBuffer,
        inheritance: &Inheritance,
        extent: vk::Extent2D,
        pipeline: vk::Pipeline,
        clear: [u8; 4],
    ) -> Result<()> {
        let dev = &self.dev.raw;
        begin_secondary(dev, cb, inheritance)?;
        let colour = srgb_to_linear(clear);
        // SAFETY: `cb` is recording on this thread; handles are alive.
        unsafe {
            set_viewport(dev, cb, extent);
            dev.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, pipeline);
            dev.cmd_push_constants(
                cb,
                self.layouts.background,
                vk::ShaderStageFlags::VERTEX,
                0,
                &1.0f32.to_ne_bytes(),
            );
            dev.cmd_push_constants(
                cb,
                self.layouts.background,
                vk::ShaderStageFlags::FRAGMENT,
                16,
                &f32s_bytes(&colour),
            );
            dev.cmd_draw(cb, 3, 1, 0, 0);
            dev.end_command_buffer(cb)
                .map_err(vk_err("vkEndCommandBuffer"))
        }
    }

    fn record_primary(
        &self,
        cb: vk::CommandBuffer,
        cfg: &RenderConfig,
        t: &Target,
        passes: &PassSet,
        secondaries: &[vk::CommandBuffer],
    ) -> Result<()> {
        let dev = &self.dev.raw;
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        let clear = srgb_to_linear(cfg.clear);
        let colour_clear = vk::ClearValue {
            color: vk::ClearColorValue { float32: clear },
        };
        let depth_clear = vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        };
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent: vk::Extent2D {
                width: t.width,
                height: t.height,
            },
        };
        let q = self.queries;
        let ts = |i: u32, stage| {
            if q != vk::QueryPool::null() {
                // SAFETY: `cb` is recording; the query was reset this frame.
                unsafe { dev.cmd_write_timestamp(cb, stage, q, i) };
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
            ts(0, vk::PipelineStageFlags::TOP_OF_PIPE);
            if cfg.pass == PassKind::Load {
                // `load`: clear through memory outside the pass, then LOAD.
                let to_dst = colour_barrier(colour_image.raw, 1)
                    .old_layout(vk::ImageLayout::UNDEFINED)
                    .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
                    .dst_access_mask(vk::AccessFlags::TRANSFER_WRITE);
                dev.cmd_pipeline_barrier(
                    cb,
                    vk::PipelineStageFlags::TOP_OF_PIPE,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &[to_dst],
                );
                let range = [crate::memory::range(vk::ImageAspectFlags::COLOR, 1)];
                dev.cmd_clear_color_image(
                    cb,
                    colour_image.raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &vk::ClearColorValue { float32: clear },
                    &range,
                );
            }
            if let (true, Some(poison)) = (t.plan.poisoned, cfg.dont_care_poison) {
                let clears = [vk::ClearValue {
                    color: vk::ClearColorValue {
                        float32: srgb_to_linear(poison),
                    },
                }];
                let info = vk::RenderPassBeginInfo::default()
                    .render_pass(passes.objects.poison)
                    .framebuffer(t.poison_framebuffer)
                    .render_area(area)
                    .clear_values(&clears);
                dev.cmd_begin_render_pass(cb, &info, vk::SubpassContents::INLINE);
                dev.cmd_end_render_pass(cb);
            }
            ts(1, vk::PipelineStageFlags::BOTTOM_OF_PIPE);
            if cfg.pass == PassKind::Dynamic {
                self.record_dynamic(cb, t, secondaries, colour_clear, depth_clear, area);
            } else {
                let mut clears = vec![colour_clear, depth_clear];
                if t.msaa.is_some() && !t.plan.resolves_outside() {
                    clears.push(colour_clear);
                }
                if cfg.pass == PassKind::Subpass {
                    clears.push(colour_clear);
                }
                let info = vk::RenderPassBeginInfo::default()
                    .render_pass(passes.objects.main)
                    .framebuffer(t.framebuffer)
                    .render_area(area)
                    .clear_values(&clears);
                dev.cmd_begin_render_pass(
                    cb,
                    &info,
                    vk::SubpassContents::SECONDARY_COMMAND_BUFFERS,
                );
                dev.cmd_execute_commands(cb, secondaries);
                if cfg.pass == PassKind::Subpass {
                    dev.cmd_next_subpass(cb, vk::SubpassContents::INLINE);
                    self.draw_post(cb, passes.post, self.layouts.post_input, t);
                }
                dev.cmd_end_render_pass(cb);
            }
            ts(2, vk::PipelineStageFlags::BOTTOM_OF_PIPE);
            if t.plan.resolves_outside() {
                let to_dst = colour_barrier(t.resolved.raw, 1)
                    .old_layout(vk::ImageLayout::UNDEFINED)
                    .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
                    .dst_access_mask(vk::AccessFlags::TRANSFER_WRITE);
                dev.cmd_pipeline_barrier(
                    cb,
                    vk::PipelineStageFlags::TOP_OF_PIPE,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &[to_dst],
                );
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
                dev.cmd_resolve_image(
                    cb,
                    msaa,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    t.resolved.raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &[region],
                );
                let to_src = colour_barrier(t.resolved.raw, 1)
                    .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
                    .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
                    .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                    .dst_access_mask(vk::AccessFlags::TRANSFER_READ);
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
            ts(3, vk::PipelineStageFlags::BOTTOM_OF_PIPE);
            if cfg.pass == PassKind::TwoPass {
                let clears = [colour_clear];
                let info = vk::RenderPassBeginInfo::default()
                    .render_pass(passes.objects.post)
                    .framebuffer(t.post_framebuffer)
                    .render_area(area)
                    .clear_values(&clears);
                dev.cmd_begin_render_pass(cb, &info, vk::SubpassContents::INLINE);
                self.draw_post(cb, passes.post, self.layouts.post_fetch, t);
                dev.cmd_end_render_pass(cb);
            }
            ts(4, vk::PipelineStageFlags::BOTTOM_OF_PIPE);
            ts(5, vk::PipelineStageFlags::BOTTOM_OF_PIPE);
            dev.end_command_buffer(cb)
                .map_err(vk_err("vkEndCommandBuffer"))
        }
    }

    /// `dynamic`: `tiled` through vkCmdBeginRendering, with the layout
    /// transitions a render pass would have made.
    /// SAFETY: `cb` must be recording outside any render pass.
    unsafe fn record_dynamic(
        &self,
        cb: vk::CommandBuffer,
        t: &Target,
        secondaries: &[vk::CommandBuffer],
        colour_clear: vk::ClearValue,
        depth_clear: vk::ClearValue,
        area: vk::Rect2D,
    ) {
        let dev = &self.dev.raw;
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
            dev.cmd_pipeline_barrier(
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
        let mut colour = vk::RenderingAttachmentInfo::default()
            .image_layout(attach)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .clear_value(colour_clear);
        colour = match &t.msaa {
            Some(m) => colour
                .image_view(m.view)
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                .resolve_image_view(t.resolved.view)
                .resolve_image_layout(attach),
            None => colour
                .image_view(t.resolved.view)
                .store_op(vk::AttachmentStoreOp::STORE),
        };
        let colours = [colour];
        let depth = vk::RenderingAttachmentInfo::default()
            .image_view(t.depth.view)
            .image_layout(depth_layout)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(depth_clear);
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
            match &self.dev.dynamic_rendering_khr {
                Some(khr) => khr.cmd_begin_rendering(cb, &info),
                None => dev.cmd_begin_rendering(cb, &info),
            }
            dev.cmd_execute_commands(cb, secondaries);
            match &self.dev.dynamic_rendering_khr {
                Some(khr) => khr.cmd_end_rendering(cb),
                None => dev.cmd_end_rendering(cb),
            }
            dev.cmd_pipeline_barrier(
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

    /// The full-screen post effect (inline, inside the current subpass).
    /// SAFETY: `cb` must be recording inside a subpass compatible with `pipeline`.
    unsafe fn draw_post(
        &self,
        cb: vk::CommandBuffer,
        pipeline: vk::Pipeline,
        layout: vk::PipelineLayout,
        t: &Target,
    ) {
        let dev = &self.dev.raw;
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

    fn record_readback(&self, cb: vk::CommandBuffer, t: &Target) -> Result<()> {
        let dev = &self.dev.raw;
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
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

    /// Submits `cb` waiting for timeline value `wait`; returns the value it
    /// signals.
    fn submit(&mut self, cb: vk::CommandBuffer, wait: u64, what: &'static str) -> Result<u64> {
        let signal = self.value + 1;
        if self.fault == InjectedFault::DeviceLostOnSubmit {
            self.fault = InjectedFault::None;
            return Err(RenderError::vk(
                "vkQueueSubmit",
                vk::Result::ERROR_DEVICE_LOST,
            ));
        }
        let sems = [self.timeline];
        let (waits, signals) = ([wait], [signal]);
        let stages = [vk::PipelineStageFlags::ALL_COMMANDS];
        let mut timeline = vk::TimelineSemaphoreSubmitInfo::default()
            .wait_semaphore_values(&waits)
            .signal_semaphore_values(&signals);
        let cbs = [cb];
        let info = vk::SubmitInfo::default()
            .wait_semaphores(&sems)
            .wait_dst_stage_mask(&stages)
            .command_buffers(&cbs)
            .signal_semaphores(&sems)
            .push_next(&mut timeline);
        // SAFETY: the queue is used from this thread only; `cb` is fully
        // recorded; the semaphore is alive.
        unsafe {
            self.dev
                .raw
                .queue_submit(self.dev.queue, &[info], vk::Fence::null())
        }
        .map_err(|e| {
            RenderError::vk(
                if what == "render" {
                    "vkQueueSubmit (render)"
                } else {
                    "vkQueueSubmit (readback)"
                },
                e,
            )
        })?;
        self.value = signal;
        Ok(signal)
    }

    fn read_timestamps(
        &self,
        cfg: &RenderConfig,
        t: &Target,
        timings: &mut FrameTimings,
    ) -> Result<()> {
        if self.queries == vk::QueryPool::null() {
            return Ok(());
        }
        let mut data = [0u64; QUERIES as usize];
        // SAFETY: the frame's submission finished (waited above).
        unsafe {
            self.dev.raw.get_query_pool_results(
                self.queries,
                0,
                &mut data,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .map_err(vk_err("vkGetQueryPoolResults"))?;
        let bits = self.dev.info.timestamp_valid_bits;
        let mask = if bits >= 64 {
            u64::MAX
        } else {
            (1u64 << bits) - 1
        };
        let period = self.dev.info.timestamp_period_ns as f64;
        let ms = |a: usize, b: usize| {
            ((data[b] & mask).wrapping_sub(data[a] & mask) & mask) as f64 * period / 1e6
        };
        timings.gpu_ms = Some(ms(0, 5));
        let mut seg = |name: &str, a, b, has: bool| {
            if has {
                timings.gpu_segments.push((name.to_string(), ms(a, b)));
            }
        };
        seg("clear", 0, 1, cfg.pass == PassKind::Load);
        seg("pass", 1, 2, true);
        seg("resolve", 2, 3, t.plan.resolves_outside());
        seg("post", 3, 4, cfg.pass == PassKind::TwoPass);
        Ok(())
    }
}

impl Uploader for Renderer {
    fn device(&self) -> &Device {
        &self.dev
    }

    fn run_once(&mut self, record: &mut dyn FnMut(vk::CommandBuffer)) -> Result<()> {
        let slot = self.frame_index % FRAMES_IN_FLIGHT;
        self.frame_index += 1;
        let (pool, cb) = (self.slots[slot].pool, self.slots[slot].primary);
        let dev = &self.dev.raw;
        // SAFETY: the slot's last submission finished (every submission is
        // waited for before its slot is reused).
        unsafe {
            dev.reset_command_pool(pool, vk::CommandPoolResetFlags::empty())
                .map_err(vk_err("vkResetCommandPool"))?;
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            dev.begin_command_buffer(cb, &begin)
                .map_err(vk_err("vkBeginCommandBuffer"))?;
            record(cb);
            dev.end_command_buffer(cb)
                .map_err(vk_err("vkEndCommandBuffer"))?;
        }
        let value = self.submit(cb, self.value, "upload")?;
        self.wait_value(value, Duration::from_secs(120), "the scene upload")
    }
}

fn destroy_pass_set(dev: &Device, set: &PassSet) {
    // SAFETY: no command buffer using these is in flight; null handles are ignored.
    unsafe {
        for p in [set.mesh, set.background, set.post] {
            dev.raw.destroy_pipeline(p, None);
        }
    }
    set.objects.destroy(dev);
}

impl Drop for Renderer {
    fn drop(&mut self) {
        // SAFETY: teardown waits for the device, then destroys children in
        // reverse creation order; the Device itself goes last (field drop).
        unsafe {
            let _ = self.dev.raw.device_wait_idle();
        }
        for s in self.scenes.iter_mut().flatten() {
            s.destroy(&self.dev);
        }
        for set in self.passes.values() {
            destroy_pass_set(&self.dev, set);
        }
        for w in &self.workers {
            w.destroy(&self.dev.raw);
        }
        // SAFETY: as above.
        unsafe {
            for s in &self.slots {
                self.dev.raw.destroy_command_pool(s.pool, None);
            }
            self.dev.raw.destroy_query_pool(self.queries, None);
            self.dev.raw.destroy_semaphore(self.timeline, None);
        }
        self.layouts.destroy(&self.dev);
    }
}

/// The linear value an sRGB attachment encodes back to `c`'s bytes.
fn srgb_to_linear(c: [u8; 4]) -> [f32; 4] {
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
