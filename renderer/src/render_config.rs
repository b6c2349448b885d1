//! What to render: one configuration of a frame (size, threads, samples,
//! pass, camera, the envelope's variations and the faults a case may
//! inject), as plain data the renderer reads.

use crate::camera::Camera;
use crate::pass::PassKind;
use crate::render_pass::SyncFault;
use crate::sample_count::SampleCount;
use glam::Mat4;
use std::time::Duration;

/// What to render.
#[derive(Clone, Debug)]
pub struct RenderConfig {
    pub width: u32,
    pub height: u32,
    /// Recording threads (≥ 1).
    pub threads: usize,
    pub samples: SampleCount,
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
    pub recorder: Recorder,
    /// Replaces the materials' texture filtering (accuracy measurements).
    pub texture_override: Option<crate::gpu_scene::TextureOverride>,
    /// How long the host waits for one frame before giving up.
    pub frame_timeout: Duration,
    /// Envelope variations of the blessing device: none in a case.
    pub variation: Variation,
    /// Deliberate faults, applied in order: where two set the same thing
    /// (two depth tests, two `slow-gpu` fractions) the later one wins.
    /// Empty draws the configuration correctly.
    pub faults: Vec<Fault>,
}

/// The envelope's variations of a configuration: legal freedoms of a
/// driver (sub-pixel and sub-texel precision) that the blessing device
/// sweeps to bound what a correct picture may be, and the coverage pass of
/// derived MSAA envelopes; never a case's own setting.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Variation {
    /// The whole picture shifted by this many pixels (sub-pixel vertex
    /// precision, sample positions).
    pub subpixel_jitter: [f32; 2],
    /// Every texture coordinate moved by this many texels of the level
    /// sampled (sub-texel precision).
    pub texel_offset: [f32; 2],
    /// Every draw in a flat colour of its index instead of its texture.
    pub draw_ids: bool,
}

/// One deliberate fault of a render: a wrong picture that the checks must
/// catch, extra GPU work the timing gate must see, or a failure at the
/// submission that the runner's crash and timeout paths must meet. One
/// list of them ([`RenderConfig::faults`]) is every fault a render has.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// `dont-care` only: the colour attachment poisoned with this colour
    /// through an earlier pass and the background draw left out — a
    /// deliberately wrong variant that the reference and equivalence
    /// checks must catch.
    DontCarePoison([u8; 4]),
    /// The texture's V coordinate flipped in the fragment shader.
    FlipV,
    /// The draw in the middle of the draw order left out.
    DropMiddleDraw,
    /// The last recording thread's secondary recorded but not executed, so
    /// its range of draws is missing. Only with more than one thread (at
    /// one thread nothing would be drawn), so that the equivalence check
    /// across thread counts must catch it.
    DropLastSecondary,
    /// The mesh's colour reaches the sRGB attachment without its encode,
    /// or encoded twice.
    Srgb(SrgbFault),
    /// The first and the last material draw with each other's texture.
    SwapMaterials,
    /// No depth test, so the draw order decides.
    DepthOff,
    /// GREATER with depth cleared to 0, so the farthest surface wins (a
    /// reversed-Z convention applied halfway).
    DepthReversed,
    /// Back-face culling with the front face taken as clockwise, so the
    /// faces towards the camera are the ones culled.
    CullWrongFace,
    /// `slow-gpu`, for calibrating the timing gate: a fraction P in (0, 1]
    /// of the draws (every one whose index × P crosses an integer, spread
    /// over the mesh) is drawn a second time, after each recording
    /// thread's own draws, with a mesh pipeline whose depth test is
    /// LESS_OR_EQUAL (depth write on, colour writes on). The redrawn
    /// fragments win exactly where the first draw won, with the same depth
    /// and colour, so the picture is bit-identical (wherever no two
    /// fragments of a sample have exactly equal depth) while the GPU does
    /// the work again.
    SlowGpu(f32),
    /// The render's `vkQueueSubmit` reports `VK_ERROR_DEVICE_LOST` (at the
    /// ash call boundary, so that the runner's crash path runs through real
    /// result mapping).
    DeviceLostOnSubmit,
    /// The render waits on a timeline value that is never signalled: a
    /// host wait, with the GPU idle.
    WaitForever,
    /// The render's `vkQueueSubmit` makes the GPU wait (a wait semaphore of
    /// the submission) on a timeline value that is never signalled, so the
    /// queue is really blocked. The host's wait on the frame then runs into
    /// [`RenderConfig::frame_timeout`] and the render fails with
    /// `RenderError::Timeout`; the renderer is wedged after it. Refused at
    /// submission on targets without a timeline semaphore.
    GpuHang,
    /// A dependency of the render passes left out on purpose, so that a
    /// test can prove synchronisation validation sees the hazard it guards
    /// against.
    #[doc(hidden)]
    MissingDependency(SyncFault),
}

/// How an injected fault mistreats the sRGB encode of the mesh's colour.
/// Emulated in the fragment shader, where the stored bytes come out as a
/// driver bug would store them; the clear colour and the background keep
/// their encode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SrgbFault {
    /// Stored as if through a UNORM view: the linear values (darker).
    SkipEncode,
    /// Encoded twice (lighter).
    EncodeTwice,
}

impl RenderConfig {
    pub fn new(width: u32, height: u32) -> RenderConfig {
        RenderConfig {
            width,
            height,
            threads: 1,
            samples: SampleCount::X1,
            pass: PassKind::Tiled,
            camera: Camera::FRONT,
            instances: vec![],
            bounds: None,
            warmup: 0,
            frames: 1,
            clear: [40, 44, 52, 255],
            recorder: Recorder::default(),
            texture_override: None,
            frame_timeout: Duration::from_secs(60),
            variation: Variation::default(),
            faults: vec![],
        }
    }
}

/// How the worker threads that record secondaries are provided.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Recorder {
    /// Threads that live as long as the renderer (no spawn per frame), the
    /// calling thread among them, recording the frame in pieces claimed
    /// from a shared counter; a thread that comes after every piece is
    /// claimed is not waited for (`record_pool`).
    #[default]
    Pool,
    /// `std::thread::scope` threads spawned and joined every frame, one
    /// contiguous range each: the simplest correct recorder, kept as the
    /// reference the pool is measured against.
    Scoped,
    /// The floor of a draw's cost (`vkgate bench --floor`): the same calls
    /// as the others, so the same picture, issued from a plan made before
    /// the timed part, with nothing of the recorder's own work inside the
    /// timing. One thread issues them on the calling thread; several issue
    /// one contiguous range each (as `Scoped`) on scoped threads, whose
    /// spans then say what the driver's calls cost with that many threads
    /// issuing them at once.
    Floor,
}
