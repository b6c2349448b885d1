//! The headless multi-threaded Vulkan renderer of vkgate.
//!
//! `Renderer::new(&DeviceChoice, Validation)`, `renderer.load(&Scene)`,
//! `renderer.render(scene, &RenderConfig) -> Frame`. Scene loading
//! ([`scene`]) and the pure models ([`chunk`], [`traffic`], [`camera`]) need
//! no device.

mod attachment;
pub mod camera;
mod caps;
pub mod chunk;
mod commands;
mod context;
mod conv;
mod error;
mod gpu_scene;
mod memory;
mod mesh_state;
pub mod pass;
mod pipeline;
mod queue_sync;
mod record;
mod record_pool;
mod render_config;
mod render_pass;
mod renderer;
mod sample_count;
pub mod scene;
mod target;
mod timestamps;
pub mod traffic;

pub use camera::Camera;
pub use caps::{canonical_driver_name, DeviceInfo};
pub use context::{CreatedObjects, DeviceChoice, DeviceOptions, Instance, Validation};
pub use error::RenderError;
pub use gpu_scene::{TextureFilter, TextureOverride};
pub use pass::PassKind;
pub use record::ThreadSpan;
#[doc(hidden)]
pub use render_pass::SyncFault;
pub use renderer::{
    Fault, Frame, FrameTimings, Recorder, RenderConfig, Renderer, SceneId, SrgbFault, Variation,
};
pub use sample_count::{InvalidSampleCount, SampleCount};
