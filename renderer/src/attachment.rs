//! What an attachment is made of, as plain data: the load and store ops of
//! the plan's attachments and the depth format. The render passes, dynamic
//! rendering and the traffic model all read these; only `conv` turns them
//! into Vulkan's, so the traffic model needs no Vulkan enum to count bytes.

/// What a pass does with an attachment's contents as it begins.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum LoadOp {
    /// Reads what memory holds (a full read of the attachment).
    Load,
    /// Starts from the clear value (no read).
    Clear,
    /// Starts from anything (no read).
    DontCare,
}

/// What a pass does with an attachment's contents as it ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum StoreOp {
    /// Writes them to memory (a full write of the attachment).
    Store,
    /// Drops them (no write).
    DontCare,
}

/// The depth attachments' format: D32_SFLOAT, or D16_UNORM on targets
/// without a D32 depth attachment (`DeviceOptions::depth_d16`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) enum DepthFormat {
    #[default]
    D32Sfloat,
    D16Unorm,
}

impl DepthFormat {
    /// Bytes per sample, for the traffic model.
    pub fn bytes(self) -> u32 {
        match self {
            DepthFormat::D32Sfloat => 4,
            DepthFormat::D16Unorm => 2,
        }
    }
}
