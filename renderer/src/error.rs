//! Renderer errors, and the one place where `vk::Result` codes are mapped.

use ash::vk;

/// Why a render could not be done.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The device lacks a capability the configuration needs; becomes a `skip`.
    #[error("not supported: {0}")]
    NotSupported(String),
    /// `VK_ERROR_DEVICE_LOST`: becomes a `crash`.
    #[error("device lost during {0}")]
    DeviceLost(&'static str),
    #[error("out of {kind} memory during {call}")]
    OutOfMemory {
        call: &'static str,
        kind: &'static str,
    },
    /// The Vulkan loader or a driver could not be found or started.
    #[error("{0}")]
    NoVulkan(String),
    /// No device matched the requested choice.
    #[error("{0}")]
    NoDevice(String),
    /// Bad input to the renderer (e.g. a scene too large for the device):
    /// the case's fault.
    #[error("{0}")]
    Input(String),
    /// A fault of vkgate itself, not of the case's input: a recording thread
    /// that panicked, could not start or is gone, malformed embedded SPIR-V,
    /// an unmapped buffer, a readback of the wrong size, a scene id that is
    /// not loaded.
    #[error("internal error: {0}")]
    Internal(String),
    /// Any other Vulkan failure.
    #[error("{call} failed: {result:?}")]
    Vulkan {
        call: &'static str,
        result: vk::Result,
    },
    /// A host wait ran past its limit (the GPU did not finish).
    #[error("timed out waiting for {0}")]
    Timeout(&'static str),
}

impl RenderError {
    /// Maps a failed Vulkan call. Device loss and memory exhaustion stay
    /// distinct: the runner turns the first into `crash`, and both are the
    /// driver's or the machine's state rather than a bug of the case.
    pub fn vk(call: &'static str, result: vk::Result) -> RenderError {
        match result {
            vk::Result::ERROR_DEVICE_LOST => RenderError::DeviceLost(call),
            vk::Result::ERROR_OUT_OF_HOST_MEMORY => RenderError::OutOfMemory { call, kind: "host" },
            vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => RenderError::OutOfMemory {
                call,
                kind: "device",
            },
            vk::Result::ERROR_FEATURE_NOT_PRESENT
            | vk::Result::ERROR_FORMAT_NOT_SUPPORTED
            | vk::Result::ERROR_EXTENSION_NOT_PRESENT
            | vk::Result::ERROR_LAYER_NOT_PRESENT => {
                RenderError::NotSupported(format!("{call} returned {result:?}"))
            }
            vk::Result::TIMEOUT => RenderError::Timeout(call),
            _ => RenderError::Vulkan { call, result },
        }
    }

    pub fn is_device_lost(&self) -> bool {
        matches!(self, RenderError::DeviceLost(_))
    }

    /// Whether this is vkgate's own fault rather than the input's or the
    /// device's.
    pub fn is_internal(&self) -> bool {
        matches!(self, RenderError::Internal(_))
    }
}

/// `result.map_err(vk_err("vkQueueSubmit"))`.
pub(crate) fn vk_err(call: &'static str) -> impl Fn(vk::Result) -> RenderError {
    move |r| RenderError::vk(call, r)
}

pub type Result<T, E = RenderError> = std::result::Result<T, E>;
