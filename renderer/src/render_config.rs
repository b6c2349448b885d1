//! What to render: one configuration of a frame (size, threads, samples,
//! pass, camera, the faults and variations a case may inject), as plain
//! data the renderer reads.

use crate::camera::Camera;
use crate::mesh_state::MeshState;
use crate::pass::PassKind;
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
    /// The `slow-gpu` fault, for calibrating the timing gate: a fraction P
    /// in (0, 1] of the draws (every one whose index × P crosses an integer,
    /// spread over the mesh) is drawn a second time, after each recording
    /// thread's own draws, with a mesh pipeline whose depth test is
    /// LESS_OR_EQUAL (depth write on, colour writes on). The redrawn
    /// fragments win exactly where the first draw won, with the same depth
    /// and colour, so the picture is bit-identical (wherever no two
    /// fragments of a sample have exactly equal depth) while the GPU does
    /// the work again. `None`: no redraws.
    pub slow_gpu: Option<f32>,
    /// A deliberately wrong variant: the last recording thread's secondary
    /// is recorded but not executed, so its range of draws is missing. Only
    /// with more than one thread (at one thread nothing would be drawn), so
    /// that the equivalence check across thread counts must catch it.
    pub drop_last_secondary: bool,
    /// Envelope variations of the blessing device (legal freedoms, never a
    /// case's own setting): the whole picture shifted by this many pixels
    /// (sub-pixel vertex precision, sample positions)...
    pub subpixel_jitter: [f32; 2],
    /// ...and every texture coordinate moved by this many texels of the
    /// level sampled (sub-texel precision).
    pub texel_offset: [f32; 2],
    /// Injected fault: texture V flipped in the fragment shader.
    pub flip_v: bool,
    /// Injected fault: the draw in the middle of the draw order is left out.
    pub drop_middle_draw: bool,
    /// The coverage pass of derived MSAA envelopes: every draw in a flat
    /// colour of its index instead of its texture.
    pub draw_ids: bool,
    /// The mesh pipeline's depth test and culling: a fixture's culling, or
    /// an injected fault.
    pub mesh_state: MeshState,
    /// Injected fault: the mesh's colour reaches the sRGB attachment
    /// without its encode, or encoded twice.
    pub srgb_fault: Option<SrgbFault>,
    /// Injected fault: the first and the last material draw with each
    /// other's texture.
    pub swap_materials: bool,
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
            dont_care_poison: None,
            sync_fault: None,
            recorder: Recorder::default(),
            texture_override: None,
            frame_timeout: Duration::from_secs(60),
            slow_gpu: None,
            drop_last_secondary: false,
            subpixel_jitter: [0.0, 0.0],
            texel_offset: [0.0, 0.0],
            flip_v: false,
            drop_middle_draw: false,
            draw_ids: false,
            mesh_state: MeshState::default(),
            srgb_fault: None,
            swap_materials: false,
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
