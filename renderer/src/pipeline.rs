//! Shaders, layouts and graphics pipelines.

use crate::context::Device;
use crate::error::{vk_err, Result};
use crate::mesh_state::{DepthTest, MeshState};
use crate::scene::Vertex;
use ash::vk;

/// SPIR-V built from `shaders/*.glsl` by `shaders/build.sh` (committed, and
/// checked for staleness by a test).
pub(crate) mod spirv {
    pub const MESH_VERT: &[u8] = include_bytes!("../../shaders/mesh.vert.spv");
    pub const MESH_FRAG: &[u8] = include_bytes!("../../shaders/mesh.frag.spv");
    pub const FULLSCREEN_VERT: &[u8] = include_bytes!("../../shaders/fullscreen.vert.spv");
    pub const BACKGROUND_FRAG: &[u8] = include_bytes!("../../shaders/background.frag.spv");
    pub const POST_FETCH_FRAG: &[u8] = include_bytes!("../../shaders/post_fetch.frag.spv");
    pub const POST_INPUT_FRAG: &[u8] = include_bytes!("../../shaders/post_input.frag.spv");
}

/// Size of the mesh push constants: one column-major mat4.
pub(crate) const MVP_BYTES: u32 = 64;
/// The mesh fragment shader's constants after the MVP: texel offset
/// (vec2), flags, draw id, projection scale and depth range (vec4); see
/// `shaders/mesh.frag`.
pub(crate) const MESH_FRAGMENT_BYTES: u32 = 32;

/// Bits of the mesh fragment shader's `flags` (as `shaders/mesh.frag`).
pub(crate) mod mesh_flags {
    /// Fault: texture V flipped.
    pub const FLIP_V: u32 = 1;
    /// Fault: stored without the sRGB encode.
    pub const SKIP_SRGB: u32 = 2;
    /// Fault: the sRGB encode applied twice.
    pub const DOUBLE_SRGB: u32 = 4;
    /// The material has no texture: a headlight.
    pub const HEADLIGHT: u32 = 8;
}

/// Layouts shared by every pipeline of a device.
pub(crate) struct Layouts {
    pub material_set: vk::DescriptorSetLayout,
    pub post_fetch_set: vk::DescriptorSetLayout,
    pub post_input_set: vk::DescriptorSetLayout,
    pub mesh: vk::PipelineLayout,
    pub background: vk::PipelineLayout,
    pub post_fetch: vk::PipelineLayout,
    pub post_input: vk::PipelineLayout,
}

fn set_layout(dev: &Device, ty: vk::DescriptorType) -> Result<vk::DescriptorSetLayout> {
    let binding = [vk::DescriptorSetLayoutBinding::default()
        .binding(0)
        .descriptor_type(ty)
        .descriptor_count(1)
        .stage_flags(vk::ShaderStageFlags::FRAGMENT)];
    let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&binding);
    // SAFETY: valid create info; destroyed in Layouts::destroy.
    unsafe { dev.raw.create_descriptor_set_layout(&info, None) }
        .map_err(vk_err("vkCreateDescriptorSetLayout"))
}

fn pipeline_layout(
    dev: &Device,
    set: Option<vk::DescriptorSetLayout>,
    ranges: &[vk::PushConstantRange],
) -> Result<vk::PipelineLayout> {
    let sets: Vec<_> = set.into_iter().collect();
    let info = vk::PipelineLayoutCreateInfo::default()
        .set_layouts(&sets)
        .push_constant_ranges(ranges);
    // SAFETY: valid create info; destroyed in Layouts::destroy.
    unsafe { dev.raw.create_pipeline_layout(&info, None) }.map_err(vk_err("vkCreatePipelineLayout"))
}

impl Layouts {
    pub fn new(dev: &Device) -> Result<Layouts> {
        let material_set = set_layout(dev, vk::DescriptorType::COMBINED_IMAGE_SAMPLER)?;
        let post_fetch_set = set_layout(dev, vk::DescriptorType::COMBINED_IMAGE_SAMPLER)?;
        let post_input_set = set_layout(dev, vk::DescriptorType::INPUT_ATTACHMENT)?;
        // The mesh: its transform for the vertex stage, and a texel offset
        // for the fragment stage after it (envelope variations; zero in a case).
        let mvp = [
            vk::PushConstantRange::default()
                .stage_flags(vk::ShaderStageFlags::VERTEX)
                .size(MVP_BYTES),
            vk::PushConstantRange::default()
                .stage_flags(vk::ShaderStageFlags::FRAGMENT)
                .offset(MVP_BYTES)
                .size(MESH_FRAGMENT_BYTES),
        ];
        // Full-screen draws: depth for the vertex stage at 0, a vec4 for the
        // fragment stage at 16.
        let fullscreen = [
            vk::PushConstantRange::default()
                .stage_flags(vk::ShaderStageFlags::VERTEX)
                .size(16),
            vk::PushConstantRange::default()
                .stage_flags(vk::ShaderStageFlags::FRAGMENT)
                .offset(16)
                .size(16),
        ];
        Ok(Layouts {
            mesh: pipeline_layout(dev, Some(material_set), &mvp)?,
            background: pipeline_layout(dev, None, &fullscreen)?,
            post_fetch: pipeline_layout(dev, Some(post_fetch_set), &fullscreen)?,
            post_input: pipeline_layout(dev, Some(post_input_set), &fullscreen)?,
            material_set,
            post_fetch_set,
            post_input_set,
        })
    }

    pub fn destroy(&self, dev: &Device) {
        // SAFETY: no pipeline using these layouts is in flight (device idle).
        unsafe {
            for l in [self.mesh, self.background, self.post_fetch, self.post_input] {
                dev.raw.destroy_pipeline_layout(l, None);
            }
            for s in [self.material_set, self.post_fetch_set, self.post_input_set] {
                dev.raw.destroy_descriptor_set_layout(s, None);
            }
        }
    }
}

/// Which shaders and fixed state a pipeline uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PipelineKind {
    /// The textured mesh.
    Mesh(MeshState),
    /// Full-screen clear-colour triangle, no depth test (`dont-care`).
    Background,
    /// Full-screen post effect reading a sampled image (`two-pass`).
    PostFetch,
    /// Full-screen post effect reading an input attachment (`subpass`).
    PostInput,
}

/// Where a pipeline renders: a subpass of a render pass, or dynamic rendering.
pub(crate) enum PipelineTarget {
    RenderPass {
        pass: vk::RenderPass,
        subpass: u32,
    },
    Dynamic {
        colour: vk::Format,
        depth: vk::Format,
    },
}

pub(crate) fn create_pipeline(
    dev: &Device,
    layouts: &Layouts,
    kind: PipelineKind,
    samples: crate::sample_count::SampleCount,
    target: PipelineTarget,
) -> Result<vk::Pipeline> {
    let (vert, frag, layout) = match kind {
        PipelineKind::Mesh(_) => (spirv::MESH_VERT, spirv::MESH_FRAG, layouts.mesh),
        PipelineKind::Background => (
            spirv::FULLSCREEN_VERT,
            spirv::BACKGROUND_FRAG,
            layouts.background,
        ),
        PipelineKind::PostFetch => (
            spirv::FULLSCREEN_VERT,
            spirv::POST_FETCH_FRAG,
            layouts.post_fetch,
        ),
        PipelineKind::PostInput => (
            spirv::FULLSCREEN_VERT,
            spirv::POST_INPUT_FRAG,
            layouts.post_input,
        ),
    };
    let vs = shader_module(dev, vert)?;
    let fs = match shader_module(dev, frag) {
        Ok(m) => m,
        Err(e) => {
            // SAFETY: unused module.
            unsafe { dev.raw.destroy_shader_module(vs, None) };
            return Err(e);
        }
    };
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vs)
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(fs)
            .name(c"main"),
    ];
    let bindings = [vk::VertexInputBindingDescription::default()
        .binding(0)
        .stride(std::mem::size_of::<Vertex>() as u32)
        .input_rate(vk::VertexInputRate::VERTEX)];
    let attributes = [
        vk::VertexInputAttributeDescription::default()
            .location(0)
            .format(crate::conv::POSITION_FORMAT)
            .offset(0),
        vk::VertexInputAttributeDescription::default()
            .location(1)
            .format(crate::conv::UV_FORMAT)
            .offset(12),
    ];
    let mesh = match kind {
        PipelineKind::Mesh(state) => Some(state),
        _ => None,
    };
    let vertex_input = if mesh.is_some() {
        vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes)
    } else {
        vk::PipelineVertexInputStateCreateInfo::default()
    };
    let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let state = mesh.unwrap_or_default();
    let (cull, front) = crate::conv::cull(state.culling);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(cull)
        .front_face(front)
        .line_width(1.0);
    let multisample = vk::PipelineMultisampleStateCreateInfo::default()
        .rasterization_samples(crate::conv::sample_count_flags(samples));
    let tested = mesh.is_some() && state.depth != DepthTest::Off;
    let depth = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(tested)
        .depth_write_enable(tested)
        .depth_compare_op(crate::conv::compare_op(state.depth));
    let blend_att = [vk::PipelineColorBlendAttachmentState::default()
        .color_write_mask(vk::ColorComponentFlags::RGBA)];
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_att);
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let colour_formats;
    let mut rendering = vk::PipelineRenderingCreateInfo::default();
    let mut info = vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(layout);
    match target {
        PipelineTarget::RenderPass { pass, subpass } => {
            info = info.render_pass(pass).subpass(subpass)
        }
        PipelineTarget::Dynamic { colour, depth } => {
            colour_formats = [colour];
            rendering = rendering
                .color_attachment_formats(&colour_formats)
                .depth_attachment_format(depth);
            info = info.push_next(&mut rendering);
        }
    }
    // SAFETY: every pointer in `info` refers to locals alive for this call.
    let result = unsafe {
        dev.raw
            .create_graphics_pipelines(vk::PipelineCache::null(), &[info], None)
    };
    // SAFETY: modules are no longer needed once the pipeline is created.
    unsafe {
        dev.raw.destroy_shader_module(vs, None);
        dev.raw.destroy_shader_module(fs, None);
    }
    result
        .map(|p| p[0])
        .map_err(|(_, e)| crate::error::RenderError::vk("vkCreateGraphicsPipelines", e))
}

fn shader_module(dev: &Device, spirv: &[u8]) -> Result<vk::ShaderModule> {
    let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv)).map_err(|e| {
        crate::error::RenderError::Internal(format!("embedded SPIR-V is malformed: {e}"))
    })?;
    let info = vk::ShaderModuleCreateInfo::default().code(&words);
    // SAFETY: valid SPIR-V words; the module is destroyed by the caller.
    unsafe { dev.raw.create_shader_module(&info, None) }.map_err(vk_err("vkCreateShaderModule"))
}

impl Layouts {
    /// Placeholder while the real layouts are lent out (null handles).
    pub fn null() -> Layouts {
        Layouts {
            material_set: vk::DescriptorSetLayout::null(),
            post_fetch_set: vk::DescriptorSetLayout::null(),
            post_input_set: vk::DescriptorSetLayout::null(),
            mesh: vk::PipelineLayout::null(),
            background: vk::PipelineLayout::null(),
            post_fetch: vk::PipelineLayout::null(),
            post_input: vk::PipelineLayout::null(),
        }
    }
}
