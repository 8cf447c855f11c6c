//! Instance, debug messenger, device, queue, allocator and a command pool.

use std::ffi::{c_void, CStr, CString};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpuError {
    #[error("the Vulkan loader (libvulkan.so.1) could not be loaded: {0}")]
    NoLoader(String),
    #[error("no Vulkan 1.3 device with graphics and dynamic rendering{0}")]
    NoDevice(String),
    #[error("the validation layer VK_LAYER_KHRONOS_validation is not installed")]
    NoValidationLayer,
    #[error("{call} failed: {result}")]
    Vulkan { call: &'static str, result: String },
    #[error("GPU memory: {0}")]
    Memory(String),
    #[error("the device does not support {0}")]
    Unsupported(String),
    #[error(transparent)]
    Shader(#[from] crate::material::shader::ShaderError),
    #[error("frame graph: {0}")]
    Graph(#[from] crate::graph::GraphError),
    #[error("post effects: {0}")]
    PostFx(String),
    #[error(transparent)]
    Light(#[from] crate::lighting::punctual::LightError),
    /// A material's parameters its kind refuses (`MaterialKind::check`).
    #[error("material {material} ({kind}): {message}")]
    Material {
        material: String,
        kind: &'static str,
        message: String,
    },
}

pub(crate) fn vk_err(call: &'static str) -> impl Fn(vk::Result) -> GpuError {
    move |r| GpuError::Vulkan {
        call,
        result: format!("{r:?}"),
    }
}

/// Validation messages of severity warning or error, as the layer reported them.
#[derive(Debug, Default)]
pub struct ValidationMessages {
    messages: Mutex<Vec<String>>,
}

impl ValidationMessages {
    pub fn count(&self) -> usize {
        self.messages.lock().map(|m| m.len()).unwrap_or(0)
    }
    pub fn take(&self) -> Vec<String> {
        self.messages
            .lock()
            .map(|mut m| std::mem::take(&mut *m))
            .unwrap_or_default()
    }
    fn push(&self, s: String) {
        if let Ok(mut m) = self.messages.lock() {
            m.push(s);
        }
    }
}

/// Called by the validation layer on its own thread or inside our Vulkan calls.
unsafe extern "system" fn on_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    let serious = severity.intersects(
        vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
            | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
    );
    if !serious || data.is_null() || user.is_null() {
        return vk::FALSE;
    }
    // SAFETY: `data` is a valid callback-data struct for the duration of this call (Vulkan
    // spec for PFN_vkDebugUtilsMessengerCallbackEXT); its message is a NUL-terminated string
    // or null. `user` is the `ValidationMessages` the context owns through an `Arc` that
    // outlives the messenger (the messenger is destroyed first in `Drop`).
    let (text, sink) = unsafe {
        let d = &*data;
        let text = if d.p_message.is_null() {
            String::from("(no message)")
        } else {
            CStr::from_ptr(d.p_message).to_string_lossy().into_owned()
        };
        (text, &*(user as *const ValidationMessages))
    };
    // Also on stderr at once: a driver crash later must not hide what the layer said.
    eprintln!("vulkan validation {severity:?}: {text}");
    sink.push(format!("{severity:?}: {text}"));
    vk::FALSE
}

#[derive(Debug, Clone, Default)]
pub struct ContextOptions {
    /// Enable VK_LAYER_KHRONOS_validation and count its warnings and errors (always in tests).
    pub validation: bool,
    /// Pick the device whose name contains this (case-insensitive) instead of the best one.
    pub device_name: Option<String>,
    /// Present to windows of this display: enables the surface and swapchain extensions and
    /// requires a queue that can present.
    pub display: Option<raw_window_handle::RawDisplayHandle>,
}

pub struct GpuContext {
    pub(crate) entry: ash::Entry,
    pub(crate) instance: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    messages: Arc<ValidationMessages>,
    /// The physical device in use (queried for formats and limits).
    pub(crate) physical: vk::PhysicalDevice,
    pub device_name: String,
    pub(crate) device: ash::Device,
    pub(crate) queue: vk::Queue,
    /// The graphics queue's family.
    pub(crate) queue_family: u32,
    pub(crate) allocator: ManuallyDrop<Mutex<Allocator>>,
    pub(crate) command_pool: vk::CommandPool,
    /// The background pipeline compiler, started on first use.
    compiler: Mutex<Option<super::background::Compiler>>,
    /// Whether depth clamp is enabled (shadow casters are then pancaked per fragment).
    pub(crate) depth_clamp: bool,
    /// `sampleRateShading` is enabled (the device has it): the scene-stage fog with MSAA
    /// shades each sample (it reads the sample's depth).
    pub(crate) sample_rate_shading: bool,
}

impl GpuContext {
    /// Whether colour (the HDR formats) and depth attachments of `samples` samples per pixel
    /// can be rendered to (lavapipe: 1 and 4).
    pub fn supports_samples(&self, samples: u32) -> bool {
        // SAFETY: a plain query on the live instance's physical device.
        let props = unsafe { self.instance.get_physical_device_properties(self.physical) };
        let flag = super::conv::sample_count(samples);
        samples == 1
            || (flag != vk::SampleCountFlags::TYPE_1
                && props.limits.framebuffer_color_sample_counts.contains(flag)
                && props.limits.framebuffer_depth_sample_counts.contains(flag))
    }

    pub fn new(options: &ContextOptions) -> Result<GpuContext, GpuError> {
        // SAFETY: loading the system Vulkan loader runs its initialisation code; it is the
        // documented way to use libvulkan and has no preconditions on our side.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| GpuError::NoLoader(e.to_string()))?;
        let validation_layer = c"VK_LAYER_KHRONOS_validation";
        let mut layers = Vec::new();
        if options.validation {
            // SAFETY: a plain query with no pointers of ours.
            let available = unsafe { entry.enumerate_instance_layer_properties() }
                .map_err(vk_err("vkEnumerateInstanceLayerProperties"))?;
            let found = available
                .iter()
                .any(|l| l.layer_name_as_c_str().ok() == Some(validation_layer));
            if !found {
                return Err(GpuError::NoValidationLayer);
            }
            layers.push(validation_layer.as_ptr());
        }
        let mut extensions = Vec::new();
        if options.validation {
            extensions.push(ash::ext::debug_utils::NAME.as_ptr());
        }
        if let Some(display) = options.display {
            let needed = ash_window::enumerate_required_extensions(display)
                .map_err(|e| GpuError::Unsupported(format!("presenting to this display: {e:?}")))?;
            extensions.extend_from_slice(needed);
        }
        let app_name = CString::new("alone").expect("no NUL");
        let app = vk::ApplicationInfo::default()
            .application_name(&app_name)
            .engine_name(&app_name)
            .api_version(vk::API_VERSION_1_3);
        let messages = Arc::new(ValidationMessages::default());
        let mut debug_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(
                vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                    | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
            )
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            )
            .pfn_user_callback(Some(on_message))
            .user_data(Arc::as_ptr(&messages) as *mut c_void);
        let mut create = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        // Synchronization validation (hazards between commands and submissions) on top of the
        // default checks.
        let enabled_features = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enabled_features);
        if options.validation {
            // Also reports problems during instance creation and destruction.
            create = create.push_next(&mut debug_info).push_next(&mut features);
        }
        // SAFETY: every pointer in `create` refers to locals that live until the call returns.
        let instance =
            unsafe { entry.create_instance(&create, None) }.map_err(vk_err("vkCreateInstance"))?;
        let debug = if options.validation {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &instance);
            // SAFETY: `debug_info`'s user data points into `messages`, which this context keeps
            // alive until after the messenger is destroyed.
            match unsafe { loader.create_debug_utils_messenger(&debug_info, None) } {
                Ok(m) => Some((loader, m)),
                Err(e) => {
                    // SAFETY: the instance has no children yet.
                    unsafe { instance.destroy_instance(None) };
                    return Err(vk_err("vkCreateDebugUtilsMessengerEXT")(e));
                }
            }
        } else {
            None
        };
        // From here on a failure must destroy what exists: build the rest in a helper and
        // clean up on error.
        match Self::device_part(&instance, options) {
            Ok((physical, device_name, device, queue, queue_family, allocator, command_pool)) => {
                // SAFETY: a plain query; device_part enabled depth clamp and sample-rate
                // shading exactly when this says the device has them.
                let features = unsafe { instance.get_physical_device_features(physical) };
                Ok(GpuContext {
                    depth_clamp: features.depth_clamp == vk::TRUE,
                    sample_rate_shading: features.sample_rate_shading == vk::TRUE,
                    entry,
                    instance,
                    debug,
                    messages,
                    physical,
                    device_name,
                    device,
                    queue,
                    queue_family,
                    allocator: ManuallyDrop::new(Mutex::new(allocator)),
                    command_pool,
                    compiler: Mutex::new(None),
                })
            }
            Err(e) => {
                // SAFETY: the device part destroyed whatever it created before failing; only
                // the messenger and the instance remain, destroyed once here.
                unsafe {
                    if let Some((loader, m)) = &debug {
                        loader.destroy_debug_utils_messenger(*m, None);
                    }
                    instance.destroy_instance(None);
                }
                Err(e)
            }
        }
    }

    #[allow(clippy::type_complexity)]
    fn device_part(
        instance: &ash::Instance,
        options: &ContextOptions,
    ) -> Result<
        (
            vk::PhysicalDevice,
            String,
            ash::Device,
            vk::Queue,
            u32,
            Allocator,
            vk::CommandPool,
        ),
        GpuError,
    > {
        // SAFETY: plain queries on a live instance.
        let physicals = unsafe { instance.enumerate_physical_devices() }
            .map_err(vk_err("vkEnumeratePhysicalDevices"))?;
        let mut candidates = Vec::new();
        for &p in &physicals {
            // SAFETY: `p` was returned by the instance above.
            let (props, families) = unsafe {
                (
                    instance.get_physical_device_properties(p),
                    instance.get_physical_device_queue_family_properties(p),
                )
            };
            if props.api_version < vk::API_VERSION_1_3 {
                continue;
            }
            let Some(family) = families
                .iter()
                .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))
            else {
                continue;
            };
            let name = props
                .device_name_as_c_str()
                .map(|c| c.to_string_lossy().into_owned())
                .unwrap_or_default();
            let rank = match props.device_type {
                vk::PhysicalDeviceType::DISCRETE_GPU => 0,
                vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
                vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
                vk::PhysicalDeviceType::CPU => 3,
                _ => 4,
            };
            candidates.push((rank, p, family as u32, name));
        }
        if let Some(want) = &options.device_name {
            let want = want.to_lowercase();
            candidates.retain(|c| c.3.to_lowercase().contains(&want));
        }
        candidates.sort_by_key(|c| c.0);
        let (_, physical, queue_family, device_name) =
            candidates.into_iter().next().ok_or_else(|| {
                GpuError::NoDevice(match &options.device_name {
                    Some(n) => format!(" named like {n:?}"),
                    None => String::new(),
                })
            })?;
        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        let mut features13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true);
        // Depth clamp (exact shadow pancaking) where the device has it.
        // SAFETY: a plain query on the chosen physical device.
        let supported = unsafe { instance.get_physical_device_features(physical) };
        let depth_clamp = supported.depth_clamp == vk::TRUE;
        let core = vk::PhysicalDeviceFeatures::default()
            .depth_clamp(depth_clamp)
            .sample_rate_shading(supported.sample_rate_shading == vk::TRUE);
        let device_extensions = [ash::khr::swapchain::NAME.as_ptr()];
        let mut create = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_features(&core)
            .push_next(&mut features13);
        if options.display.is_some() {
            create = create.enabled_extension_names(&device_extensions);
        }
        // SAFETY: `create` points at locals alive for the call; the features requested are core
        // in Vulkan 1.3, which the device reports.
        let device = unsafe { instance.create_device(physical, &create, None) }
            .map_err(vk_err("vkCreateDevice"))?;
        // SAFETY: queue 0 of a family we created with one queue.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let allocator = match Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        }) {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: the device has no children yet.
                unsafe { device.destroy_device(None) };
                return Err(GpuError::Memory(e.to_string()));
            }
        };
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: a live device and a valid family index.
        let command_pool = match unsafe { device.create_command_pool(&pool_info, None) } {
            Ok(p) => p,
            Err(e) => {
                drop(allocator);
                // SAFETY: the allocator (which held no memory) is gone; the device has no
                // other children.
                unsafe { device.destroy_device(None) };
                return Err(vk_err("vkCreateCommandPool")(e));
            }
        };
        Ok((
            physical,
            device_name,
            device,
            queue,
            queue_family,
            allocator,
            command_pool,
        ))
    }

    /// Validation warnings and errors so far (none when validation is off). The handle stays
    /// valid after the context is dropped, to check what the layer said at shutdown (leaked
    /// objects are reported by vkDestroyDevice).
    pub fn validation_messages(&self) -> Arc<ValidationMessages> {
        self.messages.clone()
    }

    /// Whether `format` can be a colour attachment with optimal tiling on this device.
    pub fn supports_attachment(&self, format: vk::Format) -> bool {
        // SAFETY: a plain query on the context's physical device.
        let props = unsafe {
            self.instance
                .get_physical_device_format_properties(self.physical, format)
        };
        props
            .optimal_tiling_features
            .contains(vk::FormatFeatureFlags::COLOR_ATTACHMENT)
    }

    /// The optimal-tiling features of `format` on this device.
    pub fn format_features(&self, format: vk::Format) -> vk::FormatFeatureFlags {
        // SAFETY: a plain query on the context's physical device.
        let props = unsafe {
            self.instance
                .get_physical_device_format_properties(self.physical, format)
        };
        props.optimal_tiling_features
    }

    pub fn validation_enabled(&self) -> bool {
        self.debug.is_some()
    }

    /// Waits until the device is idle.
    pub fn wait_idle(&self) -> Result<(), GpuError> {
        // SAFETY: a live device; no other thread submits to it (the context is not shared).
        unsafe { self.device.device_wait_idle() }.map_err(vk_err("vkDeviceWaitIdle"))
    }

    /// Creates a buffer with no usage bits — invalid usage the validation layer reports
    /// (VUID-VkBufferCreateInfo-usage-requiredbitmask) and the driver tolerates — and destroys
    /// it: the tests use it to prove that validation messages are caught.
    pub fn provoke_validation_error(&self) {
        let info = vk::BufferCreateInfo::default()
            .size(16)
            .usage(vk::BufferUsageFlags::empty())
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: the create info is otherwise valid; drivers create a usable (if useless)
        // buffer, which is destroyed at once, unbound and unused.
        unsafe {
            if let Ok(b) = self.device.create_buffer(&info, None) {
                self.device.destroy_buffer(b, None);
            }
        }
    }
}

impl GpuContext {
    /// Hands a job to the background pipeline compiler (started now if it is not yet).
    pub(super) fn background_compile(&self, job: super::background::Job) -> Result<(), GpuError> {
        let mut c = self
            .compiler
            .lock()
            .map_err(|_| GpuError::Memory("compiler lock poisoned".into()))?;
        if c.is_none() {
            *c = Some(super::background::Compiler::start(self.device.clone())?);
        }
        c.as_ref().map_or(Ok(()), |c| c.send(job))
    }
}

impl Drop for GpuContext {
    fn drop(&mut self) {
        // The compiler thread holds a handle to the device: it finishes before the device goes.
        if let Some(c) = self.compiler.get_mut().ok().and_then(|c| c.take()) {
            c.stop();
        }
        // SAFETY: children are destroyed before parents, each once: the command pool (its
        // buffers go with it), the allocator (frees its device memory blocks; every
        // allocation was freed by its owner before, since owners borrow the context), the
        // device, the messenger, the instance. Waiting for idle first means nothing is in use.
        unsafe {
            let _ = self.device.device_wait_idle();
            self.device.destroy_command_pool(self.command_pool, None);
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_device(None);
            if let Some((loader, m)) = &self.debug {
                loader.destroy_debug_utils_messenger(*m, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}
