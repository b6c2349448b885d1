//! The renderer: loads scenes, renders a configuration, reads the picture
//! back. Submission order is upload → render → readback, each a timeline
//! semaphore value that the next waits on; the host waits on values, never on
//! device idle (except in teardown).

use crate::chunk::{pieces, thread_ranges};
use crate::commands;
use crate::context::{Device, DeviceChoice, Instance, Validation, Wedged};
use crate::conv::{self, COLOUR_FORMAT};
use crate::error::{vk_err, RenderError, Result};
use crate::gpu_scene::{GpuScene, Uploader};
use crate::mesh_state::MeshState;
use crate::pass::PassKind;
use crate::pipeline::{create_pipeline, Layouts, PipelineKind, PipelineTarget};
use crate::record::{
    plan_floor, record_floor, record_parallel, DrawContext, Inheritance, Redraw, Worker,
    FRAMES_IN_FLIGHT,
};
use crate::render_pass::{create_render_passes, PassSet, Plan};
use crate::sample_count::SampleCount;
use crate::scene::Scene;
use crate::target::Target;
use crate::timestamps::{self, QUERIES};
use crate::DeviceInfo;
use ash::vk;
use glam::Mat4;
use image::RgbaImage;
use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

pub use crate::render_config::{Fault, Recorder, RenderConfig, SrgbFault, Variation};

use output::process_cpu_time;
pub use output::{Frame, FrameTimings};

mod draw_state;
mod faults;
mod output;
mod submit;
mod teardown;
use draw_state::{jitter, main_target};
use faults::{Faults, SubmitFault};
use submit::Submission;

/// A loaded scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SceneId(usize);

struct Slot {
    pool: vk::CommandPool,
    primary: vk::CommandBuffer,
    readback: vk::CommandBuffer,
    background: vk::CommandBuffer,
}

pub struct Renderer {
    // Drop destroys the device's children explicitly; fields then drop in
    // this order, so the recording pool's threads are joined before the
    // Device (last) calls vkDestroyDevice.
    layouts: Layouts,
    passes: HashMap<Plan, PassSet>,
    scenes: Vec<Option<GpuScene>>,
    workers: Vec<Worker>,
    pool: crate::record_pool::RecordPool,
    slots: Vec<Slot>,
    /// Orders the submissions: a timeline semaphore, or fences and binary
    /// semaphores on targets without one.
    sync: crate::queue_sync::QueueSync,
    /// The last value submitted for signalling.
    value: u64,
    queries: vk::QueryPool,
    frame_index: usize,
    /// The timeline semaphore that `Fault::GpuHang` makes the GPU
    /// wait on and that nothing signals (created on first use).
    hang: vk::Semaphore,
    pub upload_ms: f64,
    /// Last: dropped after everything that uses it (see the top).
    dev: Device,
}

/// How long teardown waits for the last submission before giving up and
/// leaking what the GPU may still use.
const TEARDOWN_TIMEOUT: Duration = Duration::from_secs(5);

/// Draws per recording thread from which the pool's threads reset their own
/// pools in parallel after the wait; below it the caller resets them (see
/// `Renderer::reset_recording_pools`). A thousand draws is about where a
/// lavapipe reset (some 60 ns a draw) costs what waking a thread does.
const PARALLEL_RESET_DRAWS: usize = 1000;

impl Renderer {
    /// Creates the instance and device named by `choice`.
    pub fn new(choice: &DeviceChoice, validation: Validation) -> Result<Renderer> {
        Renderer::with_options(choice, validation, crate::DeviceOptions::default())
    }

    /// [`Renderer::new`] on the portability paths `options` asks for.
    pub fn with_options(
        choice: &DeviceChoice,
        validation: Validation,
        options: crate::DeviceOptions,
    ) -> Result<Renderer> {
        let instance = Arc::new(Instance::new(validation)?);
        let index = instance.choose(choice)?;
        Renderer::with_device(Device::with_options(instance, index, options)?)
    }

    /// Frames of at most this many recording threads leave them spinning
    /// for the next frame (see [`crate::DeviceOptions::cores`]).
    pub fn spin_threads(&self) -> usize {
        self.pool.spin_threads()
    }

    /// Overrides [`Renderer::spin_threads`], even on a CPU device (tests
    /// and experiments: there it takes cores from the rasteriser).
    pub fn set_spin_threads(&mut self, threads: usize) {
        self.pool.set_spin_threads(threads);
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
            sync: crate::queue_sync::QueueSync::Fences(Default::default()),
            value: 0,
            queries: vk::QueryPool::null(),
            frame_index: 0,
            hang: vk::Semaphore::null(),
            upload_ms: 0.0,
        };
        // A CPU device's rasteriser needs every core while the recording
        // threads wait for it: they do not spin there.
        let cpu = r.dev.info.device_type == "cpu";
        let host = std::thread::available_parallelism().map_or(1, |n| n.get());
        r.pool.set_idle_spin(!cpu);
        let cores = r.dev.cores.unwrap_or(host).clamp(1, host);
        r.pool.set_cores(cores);
        r.pool.set_spin_threads(if cpu { 0 } else { cores / 2 });
        r.sync = crate::queue_sync::QueueSync::new(&r.dev)?;
        for _ in 0..FRAMES_IN_FLIGHT {
            let slot = r.new_slot()?;
            r.slots.push(slot);
        }
        if r.dev.info.timestamp_valid_bits > 0 && r.dev.timestamps {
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

    /// Whether a wait on the GPU timed out or the device was lost. Work
    /// submitted before may never finish, so a wedged renderer destroys
    /// nothing the GPU may still use (it leaks it, in teardown as well:
    /// dropping it does not wait) and refuses further work with the error
    /// that wedged it.
    pub fn is_wedged(&self) -> bool {
        self.dev.is_wedged()
    }

    /// The timeline values reached and submitted, for tests that check that
    /// the GPU really is (or is not) blocked.
    #[doc(hidden)]
    pub fn timeline_progress(&mut self) -> Result<(u64, u64)> {
        let reached = self.sync.reached(&self.dev)?;
        Ok((reached, self.value))
    }

    /// What the device's samplers and image views were created with, of
    /// what a portability subset can forbid.
    #[doc(hidden)]
    pub fn created_objects(&self) -> crate::context::CreatedObjects {
        self.dev
            .created
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    /// The validation log, which outlives the renderer: tests read what
    /// teardown raised through it.
    #[doc(hidden)]
    pub fn validation_log(&self) -> Arc<crate::context::ValidationLog> {
        Arc::clone(&self.dev.instance.log)
    }

    /// Marks the renderer wedged when `e` says the GPU may still be busy
    /// with what it was given (a timed-out wait or a lost device).
    fn wedge_on(&self, e: &RenderError) {
        match e {
            RenderError::Timeout(_) => self.dev.mark_wedged(Wedged::TimedOut),
            RenderError::DeviceLost(_) => self.dev.mark_wedged(Wedged::Lost),
            _ => {}
        }
    }

    /// The error a wedged renderer refuses new work with.
    fn refuse_if_wedged(&self) -> Result<()> {
        match self.dev.wedged() {
            None => Ok(()),
            Some(Wedged::TimedOut) => Err(RenderError::Timeout(
                "an earlier submission, which never finished (the renderer is wedged)",
            )),
            Some(Wedged::Lost) => Err(RenderError::DeviceLost(
                "an earlier submission (the renderer is wedged)",
            )),
        }
    }

    /// Uploads a scene; it stays loaded until `unload` or drop.
    pub fn load(&mut self, scene: &Scene) -> Result<SceneId> {
        self.load_chunked(scene, crate::chunk::CHUNK_TRIANGLES)
    }

    /// As `load`, with at most `per_chunk` triangles per draw (a draw-heavy
    /// fixture fixes its draw count this way, whatever the mesh's size).
    pub fn load_chunked(&mut self, scene: &Scene, per_chunk: usize) -> Result<SceneId> {
        self.refuse_if_wedged()?;
        let start = Instant::now();
        let layouts = std::mem::replace(&mut self.layouts, Layouts::null());
        let result = GpuScene::upload(self, &layouts, scene, per_chunk);
        self.layouts = layouts;
        self.upload_ms = start.elapsed().as_secs_f64() * 1e3;
        if let Err(e) = &result {
            self.wedge_on(e);
        }
        self.scenes.push(Some(result?));
        Ok(SceneId(self.scenes.len() - 1))
    }

    pub fn unload(&mut self, id: SceneId) {
        if let Some(mut s) = self.scenes.get_mut(id.0).and_then(Option::take) {
            // Destroying while the GPU may still read it would be worse than a
            // leak: a wedged renderer (or a wait that times out now) leaks it.
            if !self.is_wedged() && self.wait_idle_timeline().is_ok() {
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
        if let Some(why) = self.dev.info.samples_unsupported(cfg.samples.get()) {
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
        if let Some(p) = Faults::of(&cfg.faults).slow_gpu {
            // Also refuses NaN.
            if !(p > 0.0 && p <= 1.0) {
                return Err(RenderError::Input(format!(
                    "slow-gpu fraction {p} is not in (0, 1]"
                )));
            }
        }
        Ok(())
    }

    /// Renders `cfg` and reads back each timed frame's picture.
    pub fn render(&mut self, id: SceneId, cfg: &RenderConfig) -> Result<Frame> {
        self.refuse_if_wedged()?;
        self.check_supported(cfg)?;
        let faults = Faults::of(&cfg.faults);
        let poisoned = cfg.pass == PassKind::DontCare && faults.poison.is_some();
        let plan = Plan {
            kind: cfg.pass,
            samples: cfg.samples,
            poisoned,
            sync_fault: faults.sync,
            depth_format: self.dev.depth_format,
        };
        self.ensure_pass(plan)?;
        self.ensure_mesh(plan, faults.mesh)?;
        if faults.slow_gpu.is_some() {
            self.ensure_mesh(plan, faults.redraw_state())?;
        }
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
            traffic: crate::traffic::of_plan(&plan, cfg.width, cfg.height),
        };
        if target.has_transient {
            frame.lazily_allocated = Some(target.lazy);
            if !target.lazy {
                frame.notes.push(
                    "lazily allocated memory not available: transient attachments use device-local memory".into(),
                );
            }
        }
        if let Some(p) = faults.slow_gpu {
            let draws = self.chunk_count(id) * cfg.instances.len().max(1);
            let redrawn = (0..draws)
                .filter(|&i| crate::chunk::slow_gpu_redraws(i, p))
                .count();
            frame.notes.push(format!(
                "slow-gpu {p}: {redrawn} of {draws} draws redrawn with LESS_OR_EQUAL"
            ));
        }
        let result = (|| {
            for i in 0..cfg.warmup + cfg.frames {
                let (picture, timings) = self.frame(id, cfg, &faults, &target)?;
                if i >= cfg.warmup {
                    frame.pictures.push(picture);
                    frame.timings.push(timings);
                }
            }
            Ok(())
        })();
        if let Err(e) = &result {
            self.wedge_on(e);
        }
        // The target may be destroyed only once the GPU is done with it. After
        // a timed-out wait or a lost device it may never be: leak it (and do
        // not wait again, which would only time out once more).
        let waited = if self.is_wedged() {
            Ok(())
        } else {
            self.wait_idle_timeline()
        };
        if !self.is_wedged() {
            target.destroy(&self.dev);
        }
        result.and(waited).map(|()| frame)
    }

    /// Waits for everything submitted so far (bounded: teardown must not hang).
    fn wait_idle_timeline(&mut self) -> Result<()> {
        self.wait_value(self.value, Duration::from_secs(30), "the last submission")
    }

    fn wait_value(&mut self, value: u64, timeout: Duration, what: &'static str) -> Result<()> {
        let result = match self.sync.wait(&self.dev, value, timeout) {
            Ok(true) => Ok(()),
            Ok(false) => Err(RenderError::Timeout(what)),
            Err(e) => Err(e),
        };
        if let Err(e) = &result {
            self.wedge_on(e);
        }
        result
    }

    fn ensure_pass(&mut self, plan: Plan) -> Result<()> {
        if self.passes.contains_key(&plan) {
            return Ok(());
        }
        let objects = create_render_passes(&self.dev, plan)?;
        let mut set = PassSet {
            objects,
            meshes: HashMap::new(),
            background: vk::Pipeline::null(),
            post: vk::Pipeline::null(),
        };
        let result = (|| {
            if plan.kind == PassKind::DontCare {
                set.background = create_pipeline(
                    &self.dev,
                    &self.layouts,
                    PipelineKind::Background,
                    plan.samples,
                    main_target(plan, &set),
                )?;
            }
            match plan.kind {
                PassKind::TwoPass => {
                    let t = PipelineTarget::RenderPass {
                        pass: set.objects.post,
                        subpass: 0,
                    };
                    set.post = create_pipeline(
                        &self.dev,
                        &self.layouts,
                        PipelineKind::PostFetch,
                        SampleCount::X1,
                        t,
                    )?;
                }
                PassKind::Subpass => {
                    let t = PipelineTarget::RenderPass {
                        pass: set.objects.main,
                        subpass: 1,
                    };
                    set.post = create_pipeline(
                        &self.dev,
                        &self.layouts,
                        PipelineKind::PostInput,
                        SampleCount::X1,
                        t,
                    )?;
                }
                _ => {}
            }
            Ok(())
        })();
        if let Err(e) = result {
            set.destroy(&self.dev);
            return Err(e);
        }
        self.passes.insert(plan, set);
        Ok(())
    }

    /// The mesh pipeline of an existing pass set with `state` (made on
    /// first use).
    fn ensure_mesh(&mut self, plan: Plan, state: MeshState) -> Result<vk::Pipeline> {
        let set = &self.passes[&plan];
        if let Some(&p) = set.meshes.get(&state) {
            return Ok(p);
        }
        let pipeline = create_pipeline(
            &self.dev,
            &self.layouts,
            PipelineKind::Mesh(state),
            plan.samples,
            main_target(plan, set),
        )?;
        if let Some(set) = self.passes.get_mut(&plan) {
            set.meshes.insert(state, pipeline);
        }
        Ok(pipeline)
    }

    fn frame(
        &mut self,
        id: SceneId,
        cfg: &RenderConfig,
        faults: &Faults,
        target: &Target,
    ) -> Result<(RgbaImage, FrameTimings)> {
        let epoch = Instant::now();
        let cpu_start = process_cpu_time();
        let spun_start = self.pool.spun_ns();
        let slot = self.frame_index % FRAMES_IN_FLIGHT;
        self.frame_index += 1;
        if let Some(Some(s)) = self.scenes.get_mut(id.0) {
            s.sets_for(&self.dev, &self.layouts, cfg.texture_override)?;
        }
        let scene = self
            .scenes
            .get(id.0)
            .and_then(Option::as_ref)
            .ok_or_else(|| RenderError::Internal("scene not loaded".into()))?;
        let passes = &self.passes[&target.plan];
        let extent = vk::Extent2D {
            width: cfg.width,
            height: cfg.height,
        };
        let inheritance = match cfg.pass {
            PassKind::Dynamic => Inheritance::Dynamic {
                colour: COLOUR_FORMAT,
                depth: conv::depth_format(target.plan.depth_format),
                samples: cfg.samples,
            },
            _ => Inheritance::RenderPass {
                pass: passes.objects.main,
                subpass: 0,
                framebuffer: target.framebuffer,
            },
        };
        // A grid of instances is framed by its own bounds (it was framed by
        // the one mesh it repeats: four boxes of a 300x300 grid in view).
        let framed = cfg.bounds.as_ref().unwrap_or(&scene.bounds);
        let mut ctx = DrawContext {
            pipeline: passes.meshes[&faults.mesh],
            layout: self.layouts.mesh,
            vertices: scene.vertices.raw,
            indices16: scene.indices16.raw,
            indices32: scene.indices32.raw,
            material_sets: scene.sets(cfg.texture_override),
            chunks: &scene.mesh.chunks,
            instances: &cfg.instances,
            view_projection: jitter(cfg)
                * cfg.camera.view_projection(framed, cfg.width, cfg.height),
            texel_offset: cfg.variation.texel_offset,
            flags: faults.fragment_flags,
            untextured: &scene.untextured,
            projection: cfg.camera.projection_params(framed, cfg.width, cfg.height),
            dropped_draw: None,
            swap_materials: faults.swap_materials,
            draw_ids: cfg.variation.draw_ids,
            extent,
            inheritance,
            redraw: faults.slow_gpu.map(|fraction| Redraw {
                pipeline: passes.meshes[&faults.redraw_state()],
                fraction,
            }),
        };
        let draws = ctx.draw_count();
        if faults.drop_middle_draw {
            ctx.dropped_draw = Some(draws / 2);
        }
        let floor_plans = match cfg.recorder {
            Recorder::Floor => plan_floor(&ctx, &thread_ranges(draws, cfg.threads))?,
            _ => vec![],
        };
        let mut timings = FrameTimings::default();
        let rec_start = Instant::now();
        let workers = &mut self.workers[..cfg.threads];
        if cfg.recorder != Recorder::Pool {
            // Threads of their own record: the pool's spinners park.
            self.pool.quiet();
        }
        let recorded = match cfg.recorder {
            Recorder::Scoped => {
                let ranges = thread_ranges(ctx.draw_count(), cfg.threads);
                record_parallel(&self.dev.raw, workers, slot, &ranges, &ctx, epoch)?
            }
            Recorder::Pool => {
                let pieces = pieces(ctx.draw_count(), cfg.threads);
                self.pool
                    .record(&self.dev.raw, workers, slot, &pieces, &ctx, epoch)?
            }
            Recorder::Floor => {
                record_floor(&self.dev.raw, workers, slot, &floor_plans, &ctx, epoch)?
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
            commands::background(
                dev,
                &self.layouts,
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
        secondaries.extend(recorded.iter().map(|r| r.buffer));
        timings.threads = recorded.into_iter().map(|r| r.span).collect();
        if faults.drop_last_secondary && cfg.threads > 1 {
            secondaries.pop();
        }
        let inputs = commands::Primary {
            dev: &self.dev,
            layouts: &self.layouts,
            target,
            passes,
            queries: self.queries,
            clear: cfg.clear,
            clear_depth: faults.mesh.depth.clear_depth(),
            poison: faults.poison,
        };
        commands::primary(&inputs, primary, &secondaries)?;
        commands::readback(dev, readback_cb, target)?;
        timings.primary_ms = primary_start.elapsed().as_secs_f64() * 1e3;

        let submit_start = Instant::now();
        let render = Submission::Render {
            fault: faults.submit,
        };
        let render_value = self.submit(primary, self.value, render)?;
        let done = self.submit(readback_cb, render_value, Submission::Readback)?;
        timings.submit_ms = submit_start.elapsed().as_secs_f64() * 1e3;
        let wait_start = Instant::now();
        if faults.submit == Some(SubmitFault::WaitForever) {
            // A real host wait on a value nobody will signal.
            self.wait_value(
                u64::MAX,
                Duration::MAX,
                "a timeline value that is never signalled",
            )?;
        }
        self.wait_value(done, cfg.frame_timeout, "the frame's readback")?;
        timings.wait_ms = wait_start.elapsed().as_secs_f64() * 1e3;

        let reset_start = Instant::now();
        self.reset_recording_pools(cfg, slot, draws)?;
        timings.reset_ms = reset_start.elapsed().as_secs_f64() * 1e3;

        let rb_start = Instant::now();
        let bytes = target
            .readback
            .read(&self.dev, (cfg.width * cfg.height * 4) as usize)?;
        let picture = RgbaImage::from_raw(cfg.width, cfg.height, bytes)
            .ok_or_else(|| RenderError::Internal("readback size mismatch".into()))?;
        timings.readback_ms = rb_start.elapsed().as_secs_f64() * 1e3;
        self.read_timestamps(target, &mut timings)?;
        timings.frame_ms = epoch.elapsed().as_secs_f64() * 1e3;
        if let (Some(a), Some(b)) = (cpu_start, process_cpu_time()) {
            // Less what the idle recording threads spun (waiting, not work;
            // a spin that began in the last frame counts here, and the
            // difference is clamped at zero).
            let spun = Duration::from_nanos(self.pool.spun_ns().saturating_sub(spun_start));
            let busy = b.saturating_sub(a).saturating_sub(spun);
            timings.cpu_utilisation = Some(busy.as_secs_f64() * 1e3 / timings.frame_ms.max(1e-9));
        }
        Ok((picture, timings))
    }

    /// Resets the recording threads' pools of `slot`, whose frame the GPU
    /// has finished, while the recording threads are idle; the next frame
    /// on this slot then records into empty pools, and its recording time
    /// is recording alone. Large pools are reset in parallel, on this
    /// thread and the pool's, each claiming the next: on lavapipe a reset
    /// frees every command, 1–2 ms for 20,000 draws. Small ones are reset
    /// on this thread, one after another: waking 8 threads for pools of a
    /// few commands cost more than the resets (the default suite rendered
    /// 0.3–0.5 s slower that way on 2 vCPUs).
    fn reset_recording_pools(
        &mut self,
        cfg: &RenderConfig,
        slot: usize,
        draws: usize,
    ) -> Result<()> {
        let workers = &mut self.workers[..cfg.threads];
        // One pool is reset here: waking its thread would only add a wake-up.
        if cfg.recorder == Recorder::Pool
            && cfg.threads > 1
            && draws / cfg.threads >= PARALLEL_RESET_DRAWS
        {
            return self.pool.reset(&self.dev.raw, workers, slot);
        }
        workers
            .iter_mut()
            .try_for_each(|w| w.reset(&self.dev.raw, slot).map(|_| ()))
    }

    /// The frame's GPU time and segments, from its timestamps (see
    /// `timestamps`), where the queue has them.
    fn read_timestamps(&self, t: &Target, timings: &mut FrameTimings) -> Result<()> {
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
        let info = &self.dev.info;
        let (gpu_ms, segments) = timestamps::decode(
            &data,
            info.timestamp_valid_bits,
            info.timestamp_period_ns,
            &t.plan,
        );
        timings.gpu_ms = Some(gpu_ms);
        timings.gpu_segments = segments;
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
        let value = self.submit(cb, self.value, Submission::Upload)?;
        self.wait_value(value, Duration::from_secs(120), "the scene upload")
    }
}
