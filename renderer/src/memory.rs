//! Buffers and images with their own memory: a gate allocates a handful of
//! resources per scene and per target, so one allocation each is simplest and
//! keeps teardown obvious (no sub-allocator to outlive).

use crate::context::Device;
use crate::error::{vk_err, RenderError, Result};
use ash::vk;

/// Picks a memory type allowed by `bits` with `want`, falling back to `fallback`.
pub(crate) fn memory_type(
    props: &vk::PhysicalDeviceMemoryProperties,
    bits: u32,
    want: vk::MemoryPropertyFlags,
) -> Option<u32> {
    (0..props.memory_type_count).find(|&i| {
        bits & (1 << i) != 0 && props.memory_types[i as usize].property_flags.contains(want)
    })
}

pub(crate) struct Buffer {
    pub raw: vk::Buffer,
    pub memory: vk::DeviceMemory,
    pub size: u64,
    /// Mapped pointer for host-visible buffers.
    pub mapped: Option<*mut u8>,
    pub coherent: bool,
}

// SAFETY: the mapped pointer is only dereferenced by the owner under `&mut`
// or after a host wait on the GPU work that wrote it.
unsafe impl Send for Buffer {}
// SAFETY: shared references never write through the mapping.
unsafe impl Sync for Buffer {}

impl Buffer {
    /// A placeholder whose destruction is a no-op (Vulkan ignores null handles).
    pub fn null() -> Buffer {
        Buffer {
            raw: vk::Buffer::null(),
            memory: vk::DeviceMemory::null(),
            size: 0,
            mapped: None,
            coherent: true,
        }
    }

    pub fn new(dev: &Device, size: u64, usage: vk::BufferUsageFlags, host: bool) -> Result<Buffer> {
        let size = size.max(4);
        let info = vk::BufferCreateInfo::default().size(size).usage(usage);
        // SAFETY: valid create info; the buffer is destroyed in `destroy`.
        let raw =
            unsafe { dev.raw.create_buffer(&info, None) }.map_err(vk_err("vkCreateBuffer"))?;
        // SAFETY: `raw` is alive.
        let req = unsafe { dev.raw.get_buffer_memory_requirements(raw) };
        let (want, fallback) = if host {
            (
                vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT,
                vk::MemoryPropertyFlags::HOST_VISIBLE,
            )
        } else {
            (
                vk::MemoryPropertyFlags::DEVICE_LOCAL,
                vk::MemoryPropertyFlags::empty(),
            )
        };
        let ty = memory_type(&dev.memory, req.memory_type_bits, want)
            .or_else(|| memory_type(&dev.memory, req.memory_type_bits, fallback))
            .ok_or_else(|| RenderError::NotSupported("a memory type for a buffer".into()));
        let ty = match ty {
            Ok(t) => t,
            Err(e) => {
                // SAFETY: not bound or used yet.
                unsafe { dev.raw.destroy_buffer(raw, None) };
                return Err(e);
            }
        };
        let coherent = dev.memory.memory_types[ty as usize]
            .property_flags
            .contains(vk::MemoryPropertyFlags::HOST_COHERENT);
        let memory = allocate(dev, req, ty).inspect_err(|_| {
            // SAFETY: not bound or used yet.
            unsafe { dev.raw.destroy_buffer(raw, None) }
        })?;
        let mut buffer = Buffer {
            raw,
            memory,
            size,
            mapped: None,
            coherent,
        };
        // SAFETY: fresh memory of a compatible type, offset 0.
        if let Err(e) = unsafe { dev.raw.bind_buffer_memory(raw, memory, 0) } {
            buffer.destroy(dev);
            return Err(RenderError::vk("vkBindBufferMemory", e));
        }
        if host {
            // SAFETY: host-visible memory, mapped once for its whole life.
            match unsafe {
                dev.raw
                    .map_memory(memory, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty())
            } {
                Ok(p) => buffer.mapped = Some(p.cast()),
                Err(e) => {
                    buffer.destroy(dev);
                    return Err(RenderError::vk("vkMapMemory", e));
                }
            }
        }
        Ok(buffer)
    }

    /// A host-visible buffer filled with `data`.
    pub fn with_data(dev: &Device, data: &[u8], usage: vk::BufferUsageFlags) -> Result<Buffer> {
        let buffer = Buffer::new(dev, data.len() as u64, usage, true)?;
        buffer.write(dev, 0, data)?;
        Ok(buffer)
    }

    pub fn write(&self, dev: &Device, offset: u64, data: &[u8]) -> Result<()> {
        let ptr = self
            .mapped
            .ok_or_else(|| RenderError::Internal("buffer is not mapped".into()))?;
        assert!(
            offset + data.len() as u64 <= self.size,
            "write past the end of a buffer"
        );
        // SAFETY: the mapping covers `size` bytes; the range is checked above
        // and the GPU is not using the buffer while the host writes it.
        unsafe {
            std::ptr::copy_nonoverlapping(data.as_ptr(), ptr.add(offset as usize), data.len())
        };
        self.flush(dev)
    }

    fn flush(&self, dev: &Device) -> Result<()> {
        if self.coherent {
            return Ok(());
        }
        let range = vk::MappedMemoryRange::default()
            .memory(self.memory)
            .size(vk::WHOLE_SIZE);
        // SAFETY: the memory is mapped.
        unsafe { dev.raw.flush_mapped_memory_ranges(&[range]) }
            .map_err(vk_err("vkFlushMappedMemoryRanges"))
    }

    /// Reads `len` bytes after a host wait on the GPU work that wrote them.
    pub fn read(&self, dev: &Device, len: usize) -> Result<Vec<u8>> {
        let ptr = self
            .mapped
            .ok_or_else(|| RenderError::Internal("buffer is not mapped".into()))?;
        assert!(len as u64 <= self.size, "read past the end of a buffer");
        if !self.coherent {
            let range = vk::MappedMemoryRange::default()
                .memory(self.memory)
                .size(vk::WHOLE_SIZE);
            // SAFETY: the memory is mapped.
            unsafe { dev.raw.invalidate_mapped_memory_ranges(&[range]) }
                .map_err(vk_err("vkInvalidateMappedMemoryRanges"))?;
        }
        let mut out = vec![0u8; len];
        // SAFETY: the mapping covers `len` bytes; the writer finished (caller).
        unsafe { std::ptr::copy_nonoverlapping(ptr, out.as_mut_ptr(), len) };
        Ok(out)
    }

    pub fn destroy(&mut self, dev: &Device) {
        // SAFETY: the GPU is done with the buffer (owners wait first).
        unsafe {
            dev.raw.destroy_buffer(self.raw, None);
            dev.raw.free_memory(self.memory, None);
        }
    }
}

pub(crate) struct Image {
    pub raw: vk::Image,
    pub view: vk::ImageView,
    pub memory: vk::DeviceMemory,
    /// Whether the memory is lazily allocated (transient attachments on tilers).
    pub lazy: bool,
}

pub(crate) struct ImageDesc {
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub samples: crate::sample_count::SampleCount,
    pub mips: u32,
    pub usage: vk::ImageUsageFlags,
    pub aspect: vk::ImageAspectFlags,
}

impl Image {
    /// A placeholder whose destruction is a no-op (Vulkan ignores null handles).
    pub fn null() -> Image {
        Image {
            raw: vk::Image::null(),
            view: vk::ImageView::null(),
            memory: vk::DeviceMemory::null(),
            lazy: false,
        }
    }

    pub fn new(dev: &Device, d: &ImageDesc) -> Result<Image> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(d.format)
            .extent(vk::Extent3D {
                width: d.width,
                height: d.height,
                depth: 1,
            })
            .mip_levels(d.mips)
            .array_layers(1)
            .samples(crate::conv::sample_count_flags(d.samples))
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(d.usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; destroyed in `destroy`.
        let raw = unsafe { dev.raw.create_image(&info, None) }.map_err(vk_err("vkCreateImage"))?;
        // SAFETY: `raw` is alive.
        let req = unsafe { dev.raw.get_image_memory_requirements(raw) };
        let transient = d.usage.contains(vk::ImageUsageFlags::TRANSIENT_ATTACHMENT);
        let lazy_ty = transient
            .then(|| {
                memory_type(
                    &dev.memory,
                    req.memory_type_bits,
                    vk::MemoryPropertyFlags::LAZILY_ALLOCATED,
                )
            })
            .flatten();
        let ty = lazy_ty
            .or_else(|| {
                memory_type(
                    &dev.memory,
                    req.memory_type_bits,
                    vk::MemoryPropertyFlags::DEVICE_LOCAL,
                )
            })
            .or_else(|| {
                memory_type(
                    &dev.memory,
                    req.memory_type_bits,
                    vk::MemoryPropertyFlags::empty(),
                )
            });
        let Some(ty) = ty else {
            // SAFETY: not bound or used yet.
            unsafe { dev.raw.destroy_image(raw, None) };
            return Err(RenderError::NotSupported(
                "a memory type for an image".into(),
            ));
        };
        let memory = allocate(dev, req, ty).inspect_err(|_| {
            // SAFETY: not bound or used yet.
            unsafe { dev.raw.destroy_image(raw, None) }
        })?;
        let mut image = Image {
            raw,
            view: vk::ImageView::null(),
            memory,
            lazy: lazy_ty.is_some(),
        };
        // SAFETY: fresh memory of a compatible type.
        if let Err(e) = unsafe { dev.raw.bind_image_memory(raw, memory, 0) } {
            image.destroy(dev);
            return Err(RenderError::vk("vkBindImageMemory", e));
        }
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(d.format)
            .subresource_range(range(d.aspect, d.mips));
        dev.note_view(&view_info);
        // SAFETY: the image is bound and alive.
        match unsafe { dev.raw.create_image_view(&view_info, None) } {
            Ok(v) => image.view = v,
            Err(e) => {
                image.destroy(dev);
                return Err(RenderError::vk("vkCreateImageView", e));
            }
        }
        Ok(image)
    }

    pub fn destroy(&mut self, dev: &Device) {
        // SAFETY: the GPU is done with the image (owners wait first); a null
        // view is ignored by vkDestroyImageView.
        unsafe {
            dev.raw.destroy_image_view(self.view, None);
            dev.raw.destroy_image(self.raw, None);
            dev.raw.free_memory(self.memory, None);
        }
    }
}

pub(crate) fn range(aspect: vk::ImageAspectFlags, mips: u32) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default()
        .aspect_mask(aspect)
        .level_count(mips)
        .layer_count(1)
}

fn allocate(dev: &Device, req: vk::MemoryRequirements, ty: u32) -> Result<vk::DeviceMemory> {
    let info = vk::MemoryAllocateInfo::default()
        .allocation_size(req.size)
        .memory_type_index(ty);
    // SAFETY: valid allocate info; freed by the owner's `destroy`.
    unsafe { dev.raw.allocate_memory(&info, None) }.map_err(vk_err("vkAllocateMemory"))
}

/// An image barrier on the colour aspect's first `levels` mips, with no
/// queue-family transfer; callers add layouts, stages' accesses.
pub(crate) fn colour_barrier(image: vk::Image, levels: u32) -> vk::ImageMemoryBarrier<'static> {
    vk::ImageMemoryBarrier::default()
        .image(image)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .subresource_range(range(vk::ImageAspectFlags::COLOR, levels))
}
