//! The attachments of one configuration at one resolution, their
//! framebuffers, and the host buffer the picture is read back into.

use crate::context::Device;
use crate::conv::COLOUR_FORMAT;
use crate::error::{vk_err, Result};
use crate::memory::{Buffer, Image, ImageDesc};
use crate::pipeline::Layouts;
use crate::render_pass::{PassId, PassObjects, Plan, Role};
use crate::sample_count::SampleCount;
use ash::vk;

pub(crate) struct Target {
    pub plan: Plan,
    pub width: u32,
    pub height: u32,
    pub msaa: Option<Image>,
    pub depth: Image,
    /// The single-sample picture (resolve destination, or drawn directly).
    pub resolved: Image,
    /// The post-processed picture (`two-pass`, `subpass`).
    pub post: Option<Image>,
    pub framebuffer: vk::Framebuffer,
    pub post_framebuffer: vk::Framebuffer,
    pub poison_framebuffer: vk::Framebuffer,
    descriptor_pool: vk::DescriptorPool,
    /// Binds `resolved` for the post effect.
    pub post_set: vk::DescriptorSet,
    sampler: vk::Sampler,
    pub readback: Buffer,
    /// Whether every transient attachment got lazily allocated memory.
    pub lazy: bool,
    pub has_transient: bool,
}

impl Target {
    pub fn new(
        dev: &Device,
        layouts: &Layouts,
        passes: &PassObjects,
        plan: Plan,
        width: u32,
        height: u32,
    ) -> Result<Target> {
        let mut target = Target {
            plan,
            width,
            height,
            msaa: None,
            depth: Image::null(),
            resolved: Image::null(),
            post: None,
            framebuffer: vk::Framebuffer::null(),
            post_framebuffer: vk::Framebuffer::null(),
            poison_framebuffer: vk::Framebuffer::null(),
            descriptor_pool: vk::DescriptorPool::null(),
            post_set: vk::DescriptorSet::null(),
            sampler: vk::Sampler::null(),
            readback: Buffer::null(),
            lazy: false,
            has_transient: false,
        };
        // On failure, destroy what was made: null handles are ignored.
        if let Err(e) = target.finish(dev, layouts, passes) {
            target.destroy(dev);
            return Err(e);
        }
        Ok(target)
    }

    fn finish(&mut self, dev: &Device, layouts: &Layouts, passes: &PassObjects) -> Result<()> {
        let plan = self.plan;
        let (width, height) = (self.width, self.height);
        let desc = |samples, usage, format, aspect| ImageDesc {
            width,
            height,
            format,
            samples,
            mips: 1,
            usage,
            aspect,
        };
        let colour = vk::ImageAspectFlags::COLOR;
        if plan.has_msaa() {
            self.msaa = Some(Image::new(
                dev,
                &desc(plan.samples, plan.msaa_usage(), COLOUR_FORMAT, colour),
            )?);
        }
        self.depth = Image::new(
            dev,
            &desc(
                plan.samples,
                plan.depth_usage(),
                crate::conv::depth_format(plan.depth_format),
                vk::ImageAspectFlags::DEPTH,
            ),
        )?;
        self.resolved = Image::new(
            dev,
            &desc(
                SampleCount::X1,
                plan.resolved_usage(),
                COLOUR_FORMAT,
                colour,
            ),
        )?;
        if plan.has_post() {
            let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
            self.post = Some(Image::new(
                dev,
                &desc(SampleCount::X1, usage, COLOUR_FORMAT, colour),
            )?);
        }
        self.readback = Buffer::new(
            dev,
            width as u64 * height as u64 * 4,
            vk::BufferUsageFlags::TRANSFER_DST,
            true,
        )?;
        let transient: Vec<bool> = [
            self.msaa.as_ref().map(|i| (plan.msaa_transient(), i.lazy)),
            Some((plan.depth_transient(), self.depth.lazy)),
            Some((plan.resolved_transient(), self.resolved.lazy)),
        ]
        .into_iter()
        .flatten()
        .filter(|(transient, _)| *transient)
        .map(|(_, lazy)| lazy)
        .collect();
        self.has_transient = !transient.is_empty();
        self.lazy = self.has_transient && transient.iter().all(|&l| l);
        // Each framebuffer's views in its pass's attachment order.
        for (pass, id) in [
            (passes.main, PassId::Main),
            (passes.poison, PassId::Poison),
            (passes.post, PassId::Post),
        ] {
            if pass == vk::RenderPass::null() {
                continue;
            }
            let views: Vec<_> = plan
                .attachments_of(id)
                .iter()
                .map(|a| self.image(a.role).view)
                .collect();
            let fb = framebuffer(dev, pass, &views, self.width, self.height)?;
            match id {
                PassId::Main => self.framebuffer = fb,
                PassId::Poison => self.poison_framebuffer = fb,
                PassId::Post => self.post_framebuffer = fb,
            }
        }
        if self.plan.has_post() {
            let subpass = self.plan.kind == crate::PassKind::Subpass;
            let ty = if subpass {
                vk::DescriptorType::INPUT_ATTACHMENT
            } else {
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER
            };
            let sizes = [vk::DescriptorPoolSize {
                ty,
                descriptor_count: 1,
            }];
            let info = vk::DescriptorPoolCreateInfo::default()
                .max_sets(1)
                .pool_sizes(&sizes);
            // SAFETY: valid create info; destroyed in `destroy`.
            self.descriptor_pool = unsafe { dev.raw.create_descriptor_pool(&info, None) }
                .map_err(vk_err("vkCreateDescriptorPool"))?;
            let set_layout = [if subpass {
                layouts.post_input_set
            } else {
                layouts.post_fetch_set
            }];
            let alloc = vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(self.descriptor_pool)
                .set_layouts(&set_layout);
            // SAFETY: the pool has room for this one set.
            self.post_set = unsafe { dev.raw.allocate_descriptor_sets(&alloc) }
                .map_err(vk_err("vkAllocateDescriptorSets"))?[0];
            if !subpass {
                // texelFetch ignores filtering; a sampler is still required.
                let info = vk::SamplerCreateInfo::default()
                    .mag_filter(vk::Filter::NEAREST)
                    .min_filter(vk::Filter::NEAREST)
                    .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                    .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE);
                dev.note_sampler(&info);
                // SAFETY: valid create info; destroyed in `destroy`.
                self.sampler = unsafe { dev.raw.create_sampler(&info, None) }
                    .map_err(vk_err("vkCreateSampler"))?;
            }
            let image = [vk::DescriptorImageInfo {
                sampler: self.sampler,
                image_view: self.resolved.view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }];
            let write = vk::WriteDescriptorSet::default()
                .dst_set(self.post_set)
                .descriptor_type(ty)
                .image_info(&image);
            // SAFETY: the set is not in use by any command buffer yet.
            unsafe { dev.raw.update_descriptor_sets(&[write], &[]) };
        }
        Ok(())
    }

    /// The image whose contents are the case's picture.
    pub fn output(&self) -> &Image {
        if self.plan.has_post() {
            self.post_image()
        } else {
            &self.resolved
        }
    }

    /// The image behind an attachment of `role`.
    pub fn image(&self, role: Role) -> &Image {
        match role {
            Role::Colour => self.msaa.as_ref().unwrap_or(&self.resolved),
            Role::Depth => &self.depth,
            Role::Resolve => &self.resolved,
            Role::Post => self.post_image(),
        }
    }

    fn post_image(&self) -> &Image {
        self.post.as_ref().unwrap_or(&self.resolved)
    }

    pub fn destroy(&mut self, dev: &Device) {
        // SAFETY: the GPU is done with the target (the renderer waits on the
        // frame's last timeline value before destroying it, and leaks it
        // instead when that wait fails or the device is lost); null handles
        // are ignored.
        unsafe {
            dev.raw.destroy_framebuffer(self.framebuffer, None);
            dev.raw.destroy_framebuffer(self.post_framebuffer, None);
            dev.raw.destroy_framebuffer(self.poison_framebuffer, None);
            dev.raw.destroy_descriptor_pool(self.descriptor_pool, None);
            dev.raw.destroy_sampler(self.sampler, None);
        }
        for image in self.msaa.iter_mut().chain(self.post.iter_mut()) {
            image.destroy(dev);
        }
        self.depth.destroy(dev);
        self.resolved.destroy(dev);
        self.readback.destroy(dev);
    }
}

fn framebuffer(
    dev: &Device,
    pass: vk::RenderPass,
    views: &[vk::ImageView],
    w: u32,
    h: u32,
) -> Result<vk::Framebuffer> {
    let info = vk::FramebufferCreateInfo::default()
        .render_pass(pass)
        .attachments(views)
        .width(w)
        .height(h)
        .layers(1);
    // SAFETY: views and pass are alive; destroyed in Target::destroy.
    unsafe { dev.raw.create_framebuffer(&info, None) }.map_err(vk_err("vkCreateFramebuffer"))
}
