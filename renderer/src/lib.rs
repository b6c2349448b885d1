//! The headless multi-threaded Vulkan renderer of vkgate.

pub mod pass;
pub mod scene;
pub mod traffic;

pub use pass::PassKind;
