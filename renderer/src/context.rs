//! Instance, validation messenger, device choice and the logical device.

use crate::caps::{self, DeviceInfo};
use crate::error::{vk_err, RenderError, Result};
use ash::{ext, khr, vk};
use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Mutex};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Whether to run with the Khronos validation layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validation {
    Off,
    /// On when the layer is installed.
    On,
    /// On with synchronisation validation, when the layer is installed.
    OnWithSync,
}

/// How to pick a device: by index, by canonical driver name, or by a
/// substring of the device name; `Default` takes the best one found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DeviceChoice {
    Default,
    Index(usize),
    Name(String),
}

/// As the user would type it: `default`, an index, or a name.
impl std::fmt::Display for DeviceChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DeviceChoice::Default => f.write_str("default"),
            DeviceChoice::Index(i) => write!(f, "index {i}"),
            DeviceChoice::Name(n) => write!(f, "`{n}`"),
        }
    }
}

impl DeviceChoice {
    pub fn parse(s: &str) -> DeviceChoice {
        match s.trim() {
            "" | "default" => DeviceChoice::Default,
            t => t
                .parse()
                .map(DeviceChoice::Index)
                .unwrap_or(DeviceChoice::Name(t.to_string())),
        }
    }
}

/// Messages of severity error from the validation layers, collected so that
/// the case that produced them fails (wgpu does the same).
#[derive(Default)]
pub struct ValidationLog {
    errors: Mutex<Vec<String>>,
}

impl ValidationLog {
    pub fn take(&self) -> Vec<String> {
        std::mem::take(&mut *self.errors.lock().unwrap_or_else(|e| e.into_inner()))
    }
    fn push(&self, message: String) {
        self.errors
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(message);
    }
}

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) && !data.is_null() {
        // SAFETY: `user` is the `ValidationLog` that the Instance keeps alive
        // (an Arc held until after the messenger is destroyed); `data` is valid
        // for the duration of the callback per the Vulkan spec.
        let (log, data) = unsafe { (&*(user as *const ValidationLog), &*data) };
        // SAFETY: the layer passes NUL-terminated strings or null.
        let text = |p: *const std::ffi::c_char| unsafe {
            if p.is_null() {
                String::new()
            } else {
                CStr::from_ptr(p).to_string_lossy().into_owned()
            }
        };
        log.push(format!(
            "[{}] {}",
            text(data.p_message_id_name),
            text(data.p_message)
        ));
    }
    vk::FALSE
}

/// The Vulkan instance with its messenger and the devices it sees.
pub struct Instance {
    /// Keeps the loader loaded while the instance lives.
    _entry: ash::Entry,
    pub(crate) raw: ash::Instance,
    debug: Option<(ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    pub(crate) log: Arc<ValidationLog>,
    /// Layer version when validation is on, e.g. "1.3.239".
    pub validation: Option<String>,
    pub sync_validation: bool,
    pub(crate) devices: Vec<(vk::PhysicalDevice, DeviceInfo)>,
}

impl Instance {
    pub fn new(validation: Validation) -> Result<Instance> {
        // SAFETY: loading the system's Vulkan loader; it stays loaded for the
        // lifetime of `entry`, which outlives every object made from it.
        let entry = unsafe { ash::Entry::load() }
            .map_err(|e| RenderError::NoVulkan(format!("cannot load the Vulkan loader: {e}")))?;
        // SAFETY: plain queries on a loaded entry.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }
            .map_err(vk_err("vkEnumerateInstanceLayerProperties"))?;
        let layer = layers
            .iter()
            .find(|l| l.layer_name_as_c_str().ok() == Some(VALIDATION_LAYER))
            .filter(|_| validation != Validation::Off);
        // SAFETY: as above.
        let exts = unsafe { entry.enumerate_instance_extension_properties(None) }
            .map_err(vk_err("vkEnumerateInstanceExtensionProperties"))?;
        let has_ext = |name: &CStr| {
            exts.iter()
                .any(|e| e.extension_name_as_c_str().ok() == Some(name))
        };

        let mut ext_names = vec![];
        let mut flags = vk::InstanceCreateFlags::empty();
        if has_ext(khr::portability_enumeration::NAME) {
            ext_names.push(khr::portability_enumeration::NAME.as_ptr());
            flags |= vk::InstanceCreateFlags::ENUMERATE_PORTABILITY_KHR;
        }
        // The validation layer provides VK_EXT_debug_utils itself.
        let debug_utils = layer.is_some();
        if debug_utils {
            ext_names.push(ext::debug_utils::NAME.as_ptr());
        }
        let layer_names: Vec<*const i8> = layer.iter().map(|_| VALIDATION_LAYER.as_ptr()).collect();
        let sync = layer.is_some() && validation == Validation::OnWithSync;
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let app = vk::ApplicationInfo::default()
            .application_name(c"vkgate")
            .api_version(vk::API_VERSION_1_3);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .flags(flags)
            .enabled_layer_names(&layer_names)
            .enabled_extension_names(&ext_names);
        if sync {
            info = info.push_next(&mut features);
        }
        // SAFETY: every pointer in `info` points at locals alive for this call.
        let raw =
            unsafe { entry.create_instance(&info, None) }.map_err(vk_err("vkCreateInstance"))?;

        let log = Arc::new(ValidationLog::default());
        let debug = if debug_utils {
            let loader = ext::debug_utils::Instance::new(&entry, &raw);
            let info = vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(
                    vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                        | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
                )
                .message_type(
                    vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                        | vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                )
                .pfn_user_callback(Some(debug_callback))
                .user_data(Arc::as_ptr(&log) as *mut c_void);
            // SAFETY: the user data outlives the messenger (destroyed in Drop
            // before `log` is released).
            let messenger = unsafe { loader.create_debug_utils_messenger(&info, None) }
                .map_err(vk_err("vkCreateDebugUtilsMessengerEXT"))?;
            Some((loader, messenger))
        } else {
            None
        };
        let mut instance = Instance {
            validation: layer.map(|l| caps::version_string(l.spec_version)),
            sync_validation: sync,
            _entry: entry,
            raw,
            debug,
            log,
            devices: vec![],
        };
        instance.devices = instance.enumerate()?;
        Ok(instance)
    }

    pub fn devices(&self) -> impl Iterator<Item = &DeviceInfo> {
        self.devices.iter().map(|(_, d)| d)
    }

    pub fn validation_log(&self) -> &Arc<ValidationLog> {
        &self.log
    }

    /// The device a choice names.
    pub fn choose(&self, choice: &DeviceChoice) -> Result<usize> {
        let list = || {
            self.devices()
                .map(|d| format!("{}: {} ({})", d.index, d.name, d.driver))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if self.devices.is_empty() {
            return Err(RenderError::NoDevice(
                "no Vulkan device found (is mesa-vulkan-drivers installed?)".into(),
            ));
        }
        let found = match choice {
            DeviceChoice::Default => self
                .devices()
                .max_by_key(|d| (d.rank, std::cmp::Reverse(d.index)))
                .map(|d| d.index),
            DeviceChoice::Index(i) => self.devices().find(|d| d.index == *i).map(|d| d.index),
            DeviceChoice::Name(n) => {
                let lower = n.to_lowercase();
                self.devices()
                    .find(|d| d.driver == lower)
                    .or_else(|| {
                        self.devices()
                            .find(|d| d.name.to_lowercase().contains(&lower))
                    })
                    .map(|d| d.index)
            }
        };
        found.ok_or_else(|| {
            RenderError::NoDevice(format!("no device matches {choice}; devices: {}", list()))
        })
    }

    fn enumerate(&self) -> Result<Vec<(vk::PhysicalDevice, DeviceInfo)>> {
        // SAFETY: the instance is alive.
        let pds = unsafe { self.raw.enumerate_physical_devices() }
            .map_err(vk_err("vkEnumeratePhysicalDevices"))?;
        let mut out = vec![];
        for (index, pd) in pds.into_iter().enumerate() {
            // SAFETY: `pd` comes from this instance.
            let props = unsafe { self.raw.get_physical_device_properties(pd) };
            if props.api_version < vk::API_VERSION_1_2 {
                continue; // timeline semaphores and driver properties are 1.2 core
            }
            out.push((pd, self.describe(index, pd)));
        }
        Ok(out)
    }

    fn describe(&self, index: usize, pd: vk::PhysicalDevice) -> DeviceInfo {
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut id_props = vk::PhysicalDeviceIDProperties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default()
            .push_next(&mut driver)
            .push_next(&mut id_props);
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default();
        let mut feats = vk::PhysicalDeviceFeatures2::default().push_next(&mut f12);
        // SAFETY: `pd` belongs to this instance; the chains point at locals.
        let (props, mem, queues, exts) = unsafe {
            self.raw.get_physical_device_properties2(pd, &mut props2);
            self.raw.get_physical_device_features2(pd, &mut feats);
            (
                props2.properties,
                self.raw.get_physical_device_memory_properties(pd),
                self.raw.get_physical_device_queue_family_properties(pd),
                self.raw
                    .enumerate_device_extension_properties(pd)
                    .unwrap_or_default(),
            )
        };
        let has_ext = |n: &CStr| {
            exts.iter()
                .any(|e| e.extension_name_as_c_str().ok() == Some(n))
        };
        let dynamic_rendering = if props.api_version >= vk::API_VERSION_1_3 {
            let mut feats = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
            // SAFETY: as above.
            unsafe { self.raw.get_physical_device_features2(pd, &mut feats) };
            f13.dynamic_rendering == vk::TRUE
        } else {
            has_ext(khr::dynamic_rendering::NAME)
        };
        let limits = props.limits;
        let counts =
            limits.framebuffer_color_sample_counts & limits.framebuffer_depth_sample_counts;
        let lazily = mem.memory_types[..mem.memory_type_count as usize]
            .iter()
            .any(|t| {
                t.property_flags
                    .contains(vk::MemoryPropertyFlags::LAZILY_ALLOCATED)
            });
        let graphics = queues
            .iter()
            .find(|q| q.queue_flags.contains(vk::QueueFlags::GRAPHICS));
        let (type_name, rank) = crate::conv::device_type(props.device_type);
        let driver_info = caps::cstr_field(&driver.driver_info);
        DeviceInfo {
            index,
            name: caps::cstr_field(&props.device_name),
            driver: caps::canonical_driver_name(
                driver.driver_id,
                &caps::cstr_field(&driver.driver_name),
            ),
            driver_id: format!("{:?}", driver.driver_id),
            driver_id_code: driver.driver_id.as_raw() as u32,
            driver_version: caps::driver_version_string(
                driver.driver_id,
                props.vendor_id,
                props.driver_version,
                &driver_info,
            ),
            driver_info,
            api_version: caps::version_string(props.api_version),
            vendor_id: props.vendor_id,
            device_id: props.device_id,
            device_type: type_name.to_string(),
            uuid: id_props
                .device_uuid
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect(),
            sample_counts: crate::conv::sample_counts(counts),
            lazily_allocated_memory: lazily,
            timestamp_valid_bits: graphics.map_or(0, |q| q.timestamp_valid_bits),
            timestamp_period_ns: limits.timestamp_period,
            dynamic_rendering,
            portability_subset: has_ext(c"VK_KHR_portability_subset"),
            timeline_semaphore: f12.timeline_semaphore == vk::TRUE,
            raw_api_version: props.api_version,
            rank,
        }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: children (devices) are destroyed first: `Device` holds an
        // Arc<Instance>. The messenger goes before the instance.
        unsafe {
            if let Some((loader, messenger)) = self.debug.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.raw.destroy_instance(None);
        }
    }
}

/// The logical device with its graphics queue.
pub struct Device {
    pub(crate) instance: Arc<Instance>,
    pub(crate) raw: ash::Device,
    pub(crate) queue: vk::Queue,
    pub(crate) queue_family: u32,
    pub(crate) info: DeviceInfo,
    pub(crate) memory: vk::PhysicalDeviceMemoryProperties,
    /// Present when dynamic rendering comes from the KHR extension, not core.
    pub(crate) dynamic_rendering_khr: Option<khr::dynamic_rendering::Device>,
    /// The depth attachments' format (D32_SFLOAT, or D16_UNORM for targets
    /// without a D32 depth attachment).
    pub(crate) depth_format: crate::attachment::DepthFormat,
    /// Whether submissions are ordered by a timeline semaphore (else by
    /// fences and binary semaphores, for targets without one).
    pub(crate) timeline: bool,
    /// Timestamp queries may be used (the queue has them and the target too).
    pub(crate) timestamps: bool,
    /// See [`DeviceOptions::cores`].
    pub(crate) cores: Option<usize>,
    /// What samplers and image views were created with, of what a
    /// portability-subset target may lack (tests read it).
    pub(crate) created: std::sync::Mutex<CreatedObjects>,
    /// Why the device is wedged, if it is (see [`Wedged`]).
    wedged: AtomicU8,
}

/// Why a device is wedged: a host wait on its work timed out, or it was
/// lost. Work submitted to it may never finish, so nothing it may still use
/// is destroyed any more (and neither is the device): it is leaked instead.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Wedged {
    TimedOut = 1,
    Lost = 2,
}

/// Of every sampler and image view a device created, what a portability
/// subset can forbid: `mipLodBias` (`samplerMipLodBias`) and a component
/// swizzle other than the identity (`imageViewFormatSwizzle`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CreatedObjects {
    pub samplers: usize,
    /// The non-zero `mipLodBias` values used.
    pub lod_biases: Vec<f32>,
    pub image_views: usize,
    pub swizzled_views: usize,
}

impl Device {
    pub(crate) fn note_sampler(&self, info: &vk::SamplerCreateInfo) {
        let mut c = self.created.lock().unwrap_or_else(|p| p.into_inner());
        c.samplers += 1;
        if info.mip_lod_bias != 0.0 {
            c.lod_biases.push(info.mip_lod_bias);
        }
    }

    pub(crate) fn note_view(&self, info: &vk::ImageViewCreateInfo) {
        let identity = |s: vk::ComponentSwizzle, own: vk::ComponentSwizzle| {
            s == vk::ComponentSwizzle::IDENTITY || s == own
        };
        let m = info.components;
        let mut c = self.created.lock().unwrap_or_else(|p| p.into_inner());
        c.image_views += 1;
        if !(identity(m.r, vk::ComponentSwizzle::R)
            && identity(m.g, vk::ComponentSwizzle::G)
            && identity(m.b, vk::ComponentSwizzle::B)
            && identity(m.a, vk::ComponentSwizzle::A))
        {
            c.swizzled_views += 1;
        }
    }
}

/// The portability paths a device is created for: what a target lacks is
/// not used, even where the host has it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DeviceOptions {
    /// Order the queue work with a timeline semaphore (`false`: fences and
    /// binary semaphores, and the timelineSemaphore feature is not enabled).
    pub timeline_semaphore: bool,
    /// Depth in D16_UNORM instead of D32_SFLOAT.
    pub depth_d16: bool,
    /// Time the GPU work with timestamp queries where the queue has them
    /// (`false`: CPU-side timings only, as on a target without them).
    pub timestamps: bool,
    /// The host's cores this renderer may use (its share when several
    /// workers run at once); None: all of them. On a GPU, a frame recorded
    /// on at most half of them leaves its threads spinning for the next
    /// frame instead of parking (a parked thread woke up to 1.5 ms late on
    /// the H200, and 8 threads spinning on its 16 cores recorded 1.5x
    /// faster, 16 starved the rest). Never on a CPU device, whose
    /// rasteriser needs the cores while the recording threads wait.
    pub cores: Option<usize>,
}

impl Default for DeviceOptions {
    fn default() -> Self {
        DeviceOptions {
            timeline_semaphore: true,
            depth_d16: false,
            timestamps: true,
            cores: None,
        }
    }
}

impl Device {
    pub fn new(instance: Arc<Instance>, index: usize) -> Result<Device> {
        Device::with_options(instance, index, DeviceOptions::default())
    }

    pub fn with_options(
        instance: Arc<Instance>,
        index: usize,
        options: DeviceOptions,
    ) -> Result<Device> {
        let (physical, info) = instance
            .devices
            .iter()
            .find(|(_, d)| d.index == index)
            .cloned()
            .ok_or_else(|| RenderError::NoDevice(format!("no device with index {index}")))?;
        if options.timeline_semaphore && !info.timeline_semaphore {
            return Err(RenderError::NotSupported(format!(
                "{}: timelineSemaphore (Vulkan 1.2 feature)",
                info.name
            )));
        }
        // SAFETY: `physical` belongs to this instance.
        let queues = unsafe {
            instance
                .raw
                .get_physical_device_queue_family_properties(physical)
        };
        let queue_family = queues
            .iter()
            .position(|q| q.queue_flags.contains(vk::QueueFlags::GRAPHICS))
            .ok_or_else(|| RenderError::NotSupported(format!("{}: a graphics queue", info.name)))?
            as u32;
        let core13 = info.raw_api_version >= vk::API_VERSION_1_3;
        let mut ext_names = vec![];
        if info.portability_subset {
            ext_names.push(c"VK_KHR_portability_subset".as_ptr());
        }
        let khr_dynamic = info.dynamic_rendering && !core13;
        if khr_dynamic {
            ext_names.push(khr::dynamic_rendering::NAME.as_ptr());
        }
        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default()
            .timeline_semaphore(options.timeline_semaphore);
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default().dynamic_rendering(true);
        let mut khr_dr =
            vk::PhysicalDeviceDynamicRenderingFeatures::default().dynamic_rendering(true);
        let mut dinfo = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_extension_names(&ext_names)
            .push_next(&mut f12);
        if info.dynamic_rendering && core13 {
            dinfo = dinfo.push_next(&mut f13);
        } else if khr_dynamic {
            dinfo = dinfo.push_next(&mut khr_dr);
        }
        // SAFETY: the create info points at locals alive for this call.
        let raw = unsafe { instance.raw.create_device(physical, &dinfo, None) }
            .map_err(vk_err("vkCreateDevice"))?;
        // SAFETY: family and index 0 were requested above.
        let queue = unsafe { raw.get_device_queue(queue_family, 0) };
        // SAFETY: plain query.
        let memory = unsafe { instance.raw.get_physical_device_memory_properties(physical) };
        let dynamic_rendering_khr =
            khr_dynamic.then(|| khr::dynamic_rendering::Device::new(&instance.raw, &raw));
        Ok(Device {
            instance,
            raw,
            queue,
            queue_family,
            info,
            memory,
            dynamic_rendering_khr,
            depth_format: if options.depth_d16 {
                crate::attachment::DepthFormat::D16Unorm
            } else {
                crate::attachment::DepthFormat::D32Sfloat
            },
            timeline: options.timeline_semaphore,
            timestamps: options.timestamps,
            cores: options.cores,
            created: Default::default(),
            wedged: AtomicU8::new(0),
        })
    }

    /// Marks the device wedged (the first cause is kept).
    pub(crate) fn mark_wedged(&self, why: Wedged) {
        let _ = self
            .wedged
            .compare_exchange(0, why as u8, Ordering::SeqCst, Ordering::SeqCst);
    }

    pub(crate) fn wedged(&self) -> Option<Wedged> {
        match self.wedged.load(Ordering::SeqCst) {
            0 => None,
            1 => Some(Wedged::TimedOut),
            _ => Some(Wedged::Lost),
        }
    }

    pub(crate) fn is_wedged(&self) -> bool {
        self.wedged().is_some()
    }

    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// Validation errors since the last call.
    pub fn take_validation_errors(&self) -> Vec<String> {
        self.instance.log.take()
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        if self.is_wedged() {
            // Submitted work may never finish: waiting for idle could hang,
            // and destroying the device (or its instance, which this Arc
            // would free) under pending work is undefined. Leak both; the
            // children were leaked by their owner for the same reason.
            std::mem::forget(Arc::clone(&self.instance));
            return;
        }
        // SAFETY: owners of device children (Renderer) drop before the Device
        // and, unless the device is wedged (handled above), have waited
        // (bounded) for every submission they made, so this wait returns at
        // once; nothing else uses the device now.
        unsafe {
            let _ = self.raw.device_wait_idle();
            self.raw.destroy_device(None);
        }
    }
}
