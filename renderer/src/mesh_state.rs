//! The mesh pipeline's fixed state as plain data: its depth test and
//! culling, which the pipelines are keyed by. Apart from `pipeline` (which
//! turns it into Vulkan state through `conv`) so that `conv` can map it
//! without importing what imports `conv`.

/// The fixed state of a mesh pipeline: the default, the `slow-gpu`
/// redraws' or one that a fault sets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) struct MeshState {
    pub depth: DepthTest,
    pub culling: Culling,
}

/// The mesh's depth test.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) enum DepthTest {
    /// LESS with depth cleared to 1: the nearest surface wins.
    #[default]
    Less,
    /// LESS_OR_EQUAL (the `slow-gpu` redraws): a redrawn fragment wins
    /// exactly where the first draw of it did, with the same colour, so the
    /// picture does not change but the work is done.
    LessOrEqual,
    /// Injected fault: no depth test, so the draw order decides.
    Off,
    /// Injected fault: GREATER with depth cleared to 0, so the farthest
    /// surface wins (a reversed-Z convention applied halfway).
    Reversed,
}

/// Which triangles the mesh pipeline culls.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) enum Culling {
    /// None: photogrammetric meshes do not promise a consistent winding.
    #[default]
    None,
    /// Injected fault: back-face culling with the front face taken as
    /// clockwise, so the faces towards the camera are the ones culled.
    BackWrongFrontFace,
}

impl DepthTest {
    /// The depth the attachment is cleared to.
    pub(crate) fn clear_depth(self) -> f32 {
        if self == DepthTest::Reversed {
            0.0
        } else {
            1.0
        }
    }
}
