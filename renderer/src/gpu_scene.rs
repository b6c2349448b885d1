//! A scene on the GPU: one vertex buffer, one index buffer per index width,
//! the textures with their CPU-built mip chains, samplers and one descriptor
//! set per material.

use crate::chunk::{chunk_scene, ChunkedMesh};
use crate::context::Device;
use crate::error::{vk_err, RenderError, Result};
use crate::memory::{colour_barrier, Buffer, Image, ImageDesc};
use crate::pipeline::Layouts;
use crate::scene::{Aabb, Filter, MipmapMode, SamplerDesc, Scene};
use ash::vk;
use std::collections::HashMap;

pub(crate) struct GpuScene {
    pub vertices: Buffer,
    pub indices16: Buffer,
    pub indices32: Buffer,
    pub textures: Vec<Image>,
    pub samplers: Vec<vk::Sampler>,
    pub descriptor_pool: vk::DescriptorPool,
    /// One per material, in material order.
    pub material_sets: Vec<vk::DescriptorSet>,
    /// Per material: whether it has no texture (drawn with a headlight).
    pub untextured: Vec<bool>,
    pub mesh: ChunkedMesh,
    pub bounds: Aabb,
    /// Per material: its sampler, texture index and mip count, kept to build
    /// the descriptor sets of a texture-filtering override.
    materials: Vec<(SamplerDesc, usize, f32)>,
    /// Descriptor sets per texture override (accuracy measurements).
    variants: HashMap<TextureOverride, Variant>,
}

/// Replaces every material's filtering (wrap modes stay as the file asks),
/// with a LOD bias: what the speed-against-accuracy measurement varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TextureOverride {
    pub filter: TextureFilter,
    /// Mip LOD bias in thousandths (a ground truth rendered at 4x the size
    /// samples with +2000 to keep the same texture level of detail).
    pub lod_bias_milli: i32,
}

/// Texture filtering knob of the accuracy measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TextureFilter {
    /// Nearest texel, level 0 only.
    Nearest,
    /// Bilinear, level 0 only.
    Linear,
    /// Trilinear through the CPU-built mip chain.
    Mipmapped,
    /// The file's own filters: only the LOD bias changes (the envelope's
    /// sweep of the level-of-detail freedom the specification allows).
    AsFile,
}

impl TextureFilter {
    pub fn name(self) -> &'static str {
        match self {
            TextureFilter::Nearest => "nearest",
            TextureFilter::Linear => "linear",
            TextureFilter::Mipmapped => "mipmapped",
            TextureFilter::AsFile => "as-file",
        }
    }
}

struct Variant {
    pool: vk::DescriptorPool,
    sets: Vec<vk::DescriptorSet>,
    samplers: Vec<vk::Sampler>,
}

/// What an upload needs from the renderer: a command buffer to record into
/// and a way to submit it and wait on the timeline.
pub(crate) trait Uploader {
    fn device(&self) -> &Device;
    /// Runs `record` in a one-off command buffer, submits it (signalling the
    /// timeline) and waits for it on the host.
    fn run_once(&mut self, record: &mut dyn FnMut(vk::CommandBuffer)) -> Result<()>;
}

impl GpuScene {
    pub fn upload(
        up: &mut dyn Uploader,
        layouts: &Layouts,
        scene: &Scene,
        per_chunk: usize,
    ) -> Result<GpuScene> {
        let mesh = chunk_scene(scene, per_chunk);
        if mesh.chunks.is_empty() {
            return Err(RenderError::Input(format!(
                "{}: no triangles to draw",
                scene.source.display()
            )));
        }
        let mut gpu = GpuScene {
            vertices: Buffer::null(),
            indices16: Buffer::null(),
            indices32: Buffer::null(),
            textures: vec![],
            samplers: vec![],
            descriptor_pool: vk::DescriptorPool::null(),
            material_sets: vec![],
            mesh,
            bounds: scene.bounds,
            materials: vec![],
            untextured: vec![],
            variants: HashMap::new(),
        };
        match gpu.fill(up, layouts, scene) {
            Ok(()) => Ok(gpu),
            Err(e) => {
                // Only what the GPU cannot be using any more (see `fill`).
                if !up.device().is_wedged() {
                    gpu.destroy(up.device());
                }
                Err(e)
            }
        }
    }

    fn fill(&mut self, up: &mut dyn Uploader, layouts: &Layouts, scene: &Scene) -> Result<()> {
        let dev = up.device();
        let usage = |u| u | vk::BufferUsageFlags::TRANSFER_DST;
        let bytes16: &[u8] = bytes_of(&self.mesh.indices16);
        let bytes32: &[u8] = bytes_of(&self.mesh.indices32);
        let vertex_bytes: &[u8] = vertex_bytes(&self.mesh.vertices);
        self.vertices = Buffer::new(
            dev,
            vertex_bytes.len() as u64,
            usage(vk::BufferUsageFlags::VERTEX_BUFFER),
            false,
        )?;
        self.indices16 = Buffer::new(
            dev,
            bytes16.len() as u64,
            usage(vk::BufferUsageFlags::INDEX_BUFFER),
            false,
        )?;
        self.indices32 = Buffer::new(
            dev,
            bytes32.len() as u64,
            usage(vk::BufferUsageFlags::INDEX_BUFFER),
            false,
        )?;
        let mut staging = vec![];
        let mut copies = vec![];
        for (data, dst) in [
            (vertex_bytes, self.vertices.raw),
            (bytes16, self.indices16.raw),
            (bytes32, self.indices32.raw),
        ] {
            if data.is_empty() {
                continue;
            }
            let buf = Buffer::with_data(dev, data, vk::BufferUsageFlags::TRANSFER_SRC)?;
            copies.push((buf.raw, dst, data.len() as u64));
            staging.push(buf);
        }
        // Textures: every mip level from the CPU-built chain.
        let mut tex_copies = vec![];
        for tex in &scene.textures {
            check_mip_chain(tex)?;
            let levels = tex.mips.len().max(1) as u32;
            let image = Image::new(
                dev,
                &ImageDesc {
                    width: tex.width,
                    height: tex.height,
                    format: crate::conv::TEXTURE_FORMAT,
                    samples: crate::sample_count::SampleCount::X1,
                    mips: levels,
                    usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
                    aspect: vk::ImageAspectFlags::COLOR,
                },
            )?;
            let all: Vec<u8> = tex.mips.concat();
            let buf = Buffer::with_data(dev, &all, vk::BufferUsageFlags::TRANSFER_SRC)?;
            let mut offset = 0u64;
            let regions: Vec<vk::BufferImageCopy> = tex
                .mips
                .iter()
                .enumerate()
                .map(|(level, data)| {
                    let region = vk::BufferImageCopy::default()
                        .buffer_offset(offset)
                        .image_subresource(vk::ImageSubresourceLayers {
                            aspect_mask: vk::ImageAspectFlags::COLOR,
                            mip_level: level as u32,
                            base_array_layer: 0,
                            layer_count: 1,
                        })
                        .image_extent(vk::Extent3D {
                            width: (tex.width >> level).max(1),
                            height: (tex.height >> level).max(1),
                            depth: 1,
                        });
                    offset += data.len() as u64;
                    region
                })
                .collect();
            tex_copies.push((buf.raw, image.raw, levels, regions));
            staging.push(buf);
            self.textures.push(image);
        }
        let raw = dev.raw.clone();
        let result = up.run_once(&mut |cb| {
            // SAFETY: `cb` is recording; every handle is alive until the
            // host wait in run_once returns.
            unsafe {
                for &(src, dst, size) in &copies {
                    raw.cmd_copy_buffer(
                        cb,
                        src,
                        dst,
                        &[vk::BufferCopy {
                            src_offset: 0,
                            dst_offset: 0,
                            size,
                        }],
                    );
                }
                for (src, image, levels, regions) in &tex_copies {
                    let to_dst = colour_barrier(*image, *levels)
                        .old_layout(vk::ImageLayout::UNDEFINED)
                        .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
                        .dst_access_mask(vk::AccessFlags::TRANSFER_WRITE);
                    raw.cmd_pipeline_barrier(
                        cb,
                        vk::PipelineStageFlags::TOP_OF_PIPE,
                        vk::PipelineStageFlags::TRANSFER,
                        vk::DependencyFlags::empty(),
                        &[],
                        &[],
                        &[to_dst],
                    );
                    raw.cmd_copy_buffer_to_image(
                        cb,
                        *src,
                        *image,
                        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                        regions,
                    );
                    let to_read = colour_barrier(*image, *levels)
                        .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
                        .new_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
                        .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                        .dst_access_mask(vk::AccessFlags::SHADER_READ);
                    raw.cmd_pipeline_barrier(
                        cb,
                        vk::PipelineStageFlags::TRANSFER,
                        vk::PipelineStageFlags::FRAGMENT_SHADER,
                        vk::DependencyFlags::empty(),
                        &[],
                        &[],
                        &[to_read],
                    );
                }
                // Vertex and index data are read by later submissions.
                let mem = vk::MemoryBarrier::default()
                    .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                    .dst_access_mask(
                        vk::AccessFlags::VERTEX_ATTRIBUTE_READ | vk::AccessFlags::INDEX_READ,
                    );
                raw.cmd_pipeline_barrier(
                    cb,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::PipelineStageFlags::VERTEX_INPUT,
                    vk::DependencyFlags::empty(),
                    &[mem],
                    &[],
                    &[],
                );
            }
        });
        let dev = up.device();
        // After a timed-out or lost upload the copies may still read the
        // staging buffers: leak them.
        if !dev.is_wedged() {
            for mut buf in staging {
                buf.destroy(dev);
            }
        }
        result?;
        self.create_materials(dev, layouts, scene)
    }

    /// The material descriptor sets to draw with: the file's samplers, or a
    /// texture override's (created on first use, kept with the scene).
    pub fn sets_for(
        &mut self,
        dev: &Device,
        layouts: &Layouts,
        ov: Option<TextureOverride>,
    ) -> Result<&[vk::DescriptorSet]> {
        let Some(ov) = ov else {
            return Ok(&self.material_sets);
        };
        if !self.variants.contains_key(&ov) {
            let mut v = Variant {
                pool: vk::DescriptorPool::null(),
                sets: vec![],
                samplers: vec![],
            };
            let built = self.build_variant(dev, layouts, ov, &mut v);
            if let Err(e) = built {
                destroy_variant(dev, &v);
                return Err(e);
            }
            self.variants.insert(ov, v);
        }
        Ok(&self.variants[&ov].sets)
    }

    /// The sets `sets_for` made (the file's when the override is unknown).
    pub fn sets(&self, ov: Option<TextureOverride>) -> &[vk::DescriptorSet] {
        ov.and_then(|o| self.variants.get(&o))
            .map_or(&self.material_sets, |v| &v.sets)
    }

    fn build_variant(
        &self,
        dev: &Device,
        layouts: &Layouts,
        ov: TextureOverride,
        v: &mut Variant,
    ) -> Result<()> {
        let filters = match ov.filter {
            TextureFilter::Nearest => Some((Filter::Nearest, MipmapMode::None)),
            TextureFilter::Linear => Some((Filter::Linear, MipmapMode::None)),
            TextureFilter::Mipmapped => Some((Filter::Linear, MipmapMode::Linear)),
            TextureFilter::AsFile => None,
        };
        for (desc, _, levels) in &self.materials {
            let d = match filters {
                Some((filter, mipmap)) => SamplerDesc {
                    mag: filter,
                    min: filter,
                    mipmap,
                    ..*desc
                },
                None => *desc,
            };
            let bias = ov.lod_bias_milli as f32 / 1000.0;
            v.samplers
                .push(create_sampler_biased(dev, &d, *levels, bias)?);
        }
        let samplers = v.samplers.clone();
        self.write_sets(dev, layouts, &samplers, v)
    }

    /// A descriptor pool and one set per material, each binding the
    /// material's texture with `samplers[material]`; shared by the file's
    /// samplers and every texture override.
    fn write_sets(
        &self,
        dev: &Device,
        layouts: &Layouts,
        samplers: &[vk::Sampler],
        v: &mut Variant,
    ) -> Result<()> {
        let count = self.materials.len().max(1) as u32;
        let sizes = [vk::DescriptorPoolSize {
            ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            descriptor_count: count,
        }];
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(count)
            .pool_sizes(&sizes);
        // SAFETY: valid create info; destroyed with the scene.
        v.pool = unsafe { dev.raw.create_descriptor_pool(&info, None) }
            .map_err(vk_err("vkCreateDescriptorPool"))?;
        let layouts_v = vec![layouts.material_set; self.materials.len()];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(v.pool)
            .set_layouts(&layouts_v);
        // SAFETY: the pool was sized for one set per material.
        v.sets = unsafe { dev.raw.allocate_descriptor_sets(&alloc) }
            .map_err(vk_err("vkAllocateDescriptorSets"))?;
        for (i, (_, texture, _)) in self.materials.iter().enumerate() {
            let image = [vk::DescriptorImageInfo {
                sampler: samplers[i],
                image_view: self.textures[*texture].view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }];
            let write = vk::WriteDescriptorSet::default()
                .dst_set(v.sets[i])
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(&image);
            // SAFETY: the set is not in use yet.
            unsafe { dev.raw.update_descriptor_sets(&[write], &[]) };
        }
        Ok(())
    }

    fn create_materials(&mut self, dev: &Device, layouts: &Layouts, scene: &Scene) -> Result<()> {
        if scene.materials.is_empty() {
            return Err(RenderError::Input(format!(
                "{}: no materials",
                scene.source.display()
            )));
        }
        for m in &scene.materials {
            if m.texture >= self.textures.len() {
                return Err(RenderError::Input(format!(
                    "{}: material {} names a missing texture",
                    scene.source.display(),
                    m.name
                )));
            }
        }
        for c in &self.mesh.chunks {
            if c.material >= scene.materials.len() {
                return Err(RenderError::Input(format!(
                    "{}: a draw group names material {} of {}",
                    scene.source.display(),
                    c.material,
                    scene.materials.len()
                )));
            }
        }
        // The file's samplers, one per distinct description.
        let mut by_desc: HashMap<SamplerDesc, vk::Sampler> = HashMap::new();
        let mut per_material = vec![];
        for m in &scene.materials {
            let levels = scene
                .textures
                .get(m.texture)
                .map_or(1, |t| t.mips.len().max(1));
            let sampler = match by_desc.get(&m.sampler) {
                Some(&s) => s,
                None => {
                    let s = create_sampler(dev, &m.sampler, levels as f32)?;
                    self.samplers.push(s);
                    by_desc.insert(m.sampler, s);
                    s
                }
            };
            per_material.push(sampler);
            self.materials.push((m.sampler, m.texture, levels as f32));
            self.untextured.push(m.untextured);
        }
        let mut v = Variant {
            pool: vk::DescriptorPool::null(),
            sets: vec![],
            samplers: vec![],
        };
        let written = self.write_sets(dev, layouts, &per_material, &mut v);
        // The samplers stay in `self.samplers`; the pool is freed in `destroy`.
        self.descriptor_pool = v.pool;
        self.material_sets = v.sets;
        written
    }

    pub fn destroy(&mut self, dev: &Device) {
        for b in [&mut self.vertices, &mut self.indices16, &mut self.indices32] {
            b.destroy(dev);
        }
        for t in &mut self.textures {
            t.destroy(dev);
        }
        for v in self.variants.values() {
            destroy_variant(dev, v);
        }
        // SAFETY: device idle for this scene (the renderer waits first).
        unsafe {
            for &s in &self.samplers {
                dev.raw.destroy_sampler(s, None);
            }
            dev.raw.destroy_descriptor_pool(self.descriptor_pool, None);
        }
    }
}

/// The sampler a file asks for, mapped exactly. No anisotropy: it is
/// optional and implementation-specific, and would make devices disagree.
/// A hand-built `Scene` (its fields are public) may carry any mip chain;
/// `Scene::load` checks files, `Renderer::load` must not pass a wrong one to
/// Vulkan: more levels than the full chain is invalid usage, a short level
/// makes the copy read past its staging buffer. A partial chain (level 0
/// and some levels below) is valid and allowed.
fn check_mip_chain(tex: &crate::scene::Texture) -> Result<()> {
    let expected = crate::scene::mip_level_count(tex.width, tex.height) as usize;
    let level_bytes =
        |l: usize| ((tex.width >> l).max(1) as usize) * ((tex.height >> l).max(1) as usize) * 4;
    let sizes_ok = tex
        .mips
        .iter()
        .enumerate()
        .all(|(l, data)| data.len() == level_bytes(l));
    if tex.width == 0
        || tex.height == 0
        || tex.mips.is_empty()
        || tex.mips.len() > expected
        || !sizes_ok
    {
        return Err(RenderError::Input(format!(
            "texture {}: a {}x{} texture takes 1 to {expected} mip levels of the right sizes, got {} ({:?} bytes)",
            tex.name,
            tex.width,
            tex.height,
            tex.mips.len(),
            tex.mips.iter().map(Vec::len).collect::<Vec<_>>()
        )));
    }
    Ok(())
}

fn destroy_variant(dev: &Device, v: &Variant) {
    // SAFETY: the GPU is done with the scene; null handles are ignored.
    unsafe {
        for &s in &v.samplers {
            dev.raw.destroy_sampler(s, None);
        }
        dev.raw.destroy_descriptor_pool(v.pool, None);
    }
}

fn create_sampler(dev: &Device, d: &SamplerDesc, levels: f32) -> Result<vk::Sampler> {
    create_sampler_biased(dev, d, levels, 0.0)
}

fn create_sampler_biased(
    dev: &Device,
    d: &SamplerDesc,
    levels: f32,
    lod_bias: f32,
) -> Result<vk::Sampler> {
    use crate::conv::{address_mode, filter, mipmap_mode};
    let max_lod = match d.mipmap {
        // GL's non-mipmapped minification: level 0 only (maxLod 0.25 is the
        // spec's recommended emulation; 0 selects level 0 exactly).
        MipmapMode::None => 0.0,
        MipmapMode::Nearest | MipmapMode::Linear => levels,
    };
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter(d.mag))
        .min_filter(filter(d.min))
        .mipmap_mode(mipmap_mode(d.mipmap))
        .address_mode_u(address_mode(d.wrap_u))
        .address_mode_v(address_mode(d.wrap_v))
        .address_mode_w(vk::SamplerAddressMode::REPEAT)
        .mip_lod_bias(lod_bias)
        .max_lod(max_lod);
    dev.note_sampler(&info);
    // SAFETY: valid create info; destroyed with the scene.
    unsafe { dev.raw.create_sampler(&info, None) }.map_err(vk_err("vkCreateSampler"))
}

fn bytes_of<T: Copy>(v: &[T]) -> &[u8] {
    // SAFETY: u16/u32 slices have no padding; the byte view has the same
    // lifetime and covers exactly the slice's memory.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast(), std::mem::size_of_val(v)) }
}

fn vertex_bytes(v: &[crate::scene::Vertex]) -> &[u8] {
    // `Vertex` is repr(C) of five f32: no padding.
    bytes_of(v)
}
