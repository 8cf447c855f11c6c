//! A window's surface and swapchain: sRGB format, FIFO presentation, recreation on resize,
//! out-of-date and suboptimal results, and no swapchain at all while the window has a zero
//! extent (minimised).

use ash::vk;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use super::device::{vk_err, GpuContext, GpuError};

/// The swapchain extent for a window of `size` pixels given the surface's capabilities, or
/// None when there is nothing to present to (a minimised window, or a surface that reports a
/// zero maximum).
pub fn swapchain_extent(
    caps: &vk::SurfaceCapabilitiesKHR,
    size: (u32, u32),
) -> Option<vk::Extent2D> {
    let e = if caps.current_extent.width != u32::MAX {
        caps.current_extent
    } else {
        vk::Extent2D {
            width: size
                .0
                .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
            height: size
                .1
                .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
        }
    };
    (e.width > 0 && e.height > 0 && size.0 > 0 && size.1 > 0).then_some(e)
}

/// The surface format to present in: B8G8R8A8 or R8G8B8A8 sRGB when offered (the final pass
/// then encodes in hardware), else the first format offered.
pub fn choose_format(formats: &[vk::SurfaceFormatKHR]) -> Option<vk::SurfaceFormatKHR> {
    formats
        .iter()
        .find(|f| {
            matches!(
                f.format,
                vk::Format::B8G8R8A8_SRGB | vk::Format::R8G8B8A8_SRGB
            ) && f.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR
        })
        .or_else(|| formats.first())
        .copied()
}

/// One acquired image to draw into.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Acquired {
    pub index: u32,
    pub image: vk::Image,
    pub view: vk::ImageView,
    /// Signalled when the image may be written (wait on it at colour output).
    pub ready: vk::Semaphore,
    /// To signal when rendering is done (presentation waits on it).
    pub done: vk::Semaphore,
}

/// A window's presentation target.
pub struct WindowTarget<'a> {
    ctx: &'a GpuContext,
    surface_loader: ash::khr::surface::Instance,
    swapchain_loader: ash::khr::swapchain::Device,
    surface: vk::SurfaceKHR,
    swapchain: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    views: Vec<vk::ImageView>,
    /// Rendering-done semaphores, one per swapchain image (a presentation may still hold one
    /// when the next frame starts).
    done: Vec<vk::Semaphore>,
    /// Acquire semaphores, one per frame slot.
    ready: Vec<vk::Semaphore>,
    pub(crate) format: vk::Format,
    extent: Option<vk::Extent2D>,
    size: (u32, u32),
    dirty: bool,
    /// How many times the swapchain was (re)created.
    pub recreations: u32,
}

impl<'a> WindowTarget<'a> {
    /// A surface for the window and a swapchain of `size` pixels. The context must have been
    /// created with this display in [`super::ContextOptions::display`].
    pub fn new(
        ctx: &'a GpuContext,
        display: RawDisplayHandle,
        window: RawWindowHandle,
        size: (u32, u32),
    ) -> Result<WindowTarget<'a>, GpuError> {
        // SAFETY: the handles come from a live window of the display the instance was created
        // for (the caller's contract, upheld by `game view` which keeps the window alive until
        // this target is dropped); the surface is destroyed once in Drop.
        let surface =
            unsafe { ash_window::create_surface(&ctx.entry, &ctx.instance, display, window, None) }
                .map_err(vk_err("vkCreate*SurfaceKHR"))?;
        let surface_loader = ash::khr::surface::Instance::new(&ctx.entry, &ctx.instance);
        let swapchain_loader = ash::khr::swapchain::Device::new(&ctx.instance, &ctx.device);
        let mut t = WindowTarget {
            ctx,
            surface_loader,
            swapchain_loader,
            surface,
            swapchain: vk::SwapchainKHR::null(),
            images: Vec::new(),
            views: Vec::new(),
            done: Vec::new(),
            ready: Vec::new(),
            format: vk::Format::UNDEFINED,
            extent: None,
            size,
            dirty: true,
            recreations: 0,
        };
        // SAFETY: a live physical device, queue family and surface.
        let supported = unsafe {
            t.surface_loader.get_physical_device_surface_support(
                ctx.physical,
                ctx.queue_family,
                surface,
            )
        }
        .map_err(vk_err("vkGetPhysicalDeviceSurfaceSupportKHR"))?;
        if !supported {
            return Err(GpuError::Unsupported(
                "presenting from the graphics queue to this window".into(),
            ));
        }
        for _ in 0..crate::frame::view::FRAMES_IN_FLIGHT {
            // SAFETY: a default create info; destroyed in Drop.
            let s = unsafe {
                ctx.device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            }
            .map_err(vk_err("vkCreateSemaphore"))?;
            t.ready.push(s);
        }
        t.recreate()?;
        Ok(t)
    }

    /// The window's new size (from a resize event): the swapchain is remade before the next
    /// frame.
    pub fn resize(&mut self, size: (u32, u32)) {
        if size != self.size {
            self.size = size;
            self.dirty = true;
        }
    }

    /// Remakes the swapchain if the window changed; the extent to draw at, None while there
    /// is nothing to present to.
    pub fn refresh(&mut self) -> Result<Option<(u32, u32)>, GpuError> {
        if self.dirty {
            self.recreate()?;
        }
        Ok(self.extent())
    }

    /// The extent frames are drawn at, None while there is nothing to present to.
    pub fn extent(&self) -> Option<(u32, u32)> {
        self.extent.map(|e| (e.width, e.height))
    }

    fn destroy_images(&mut self) {
        let d = &self.ctx.device;
        // SAFETY: the caller waited for the device to be idle, so no command buffer or
        // presentation uses the views or semaphores; each is destroyed once (the lists are
        // drained).
        unsafe {
            for v in self.views.drain(..) {
                d.destroy_image_view(v, None);
            }
            for s in self.done.drain(..) {
                d.destroy_semaphore(s, None);
            }
        }
        self.images.clear();
    }

    /// Remakes the swapchain for the current size (nothing while the extent is zero).
    fn recreate(&mut self) -> Result<(), GpuError> {
        self.ctx.wait_idle()?;
        self.dirty = false;
        // SAFETY: live physical device and surface.
        let caps = unsafe {
            self.surface_loader
                .get_physical_device_surface_capabilities(self.ctx.physical, self.surface)
        }
        .map_err(vk_err("vkGetPhysicalDeviceSurfaceCapabilitiesKHR"))?;
        let Some(extent) = swapchain_extent(&caps, self.size) else {
            // Minimised: keep the old swapchain (if any) unused until the size comes back.
            self.extent = None;
            self.dirty = true;
            return Ok(());
        };
        // SAFETY: as above.
        let formats = unsafe {
            self.surface_loader
                .get_physical_device_surface_formats(self.ctx.physical, self.surface)
        }
        .map_err(vk_err("vkGetPhysicalDeviceSurfaceFormatsKHR"))?;
        let format = choose_format(&formats)
            .ok_or_else(|| GpuError::Unsupported("a surface with no formats".into()))?;
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let old = self.swapchain;
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(self.surface)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(vk::ImageUsageFlags::COLOR_ATTACHMENT)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(vk::PresentModeKHR::FIFO)
            .clipped(true)
            .old_swapchain(old);
        // SAFETY: the surface is live and supported by the queue (checked in new); `old` is
        // retired by this call and destroyed right after, once, with the device idle.
        let swapchain = unsafe { self.swapchain_loader.create_swapchain(&info, None) }
            .map_err(vk_err("vkCreateSwapchainKHR"))?;
        self.destroy_images();
        if old != vk::SwapchainKHR::null() {
            // SAFETY: retired above; the device is idle so no presentation uses it.
            unsafe { self.swapchain_loader.destroy_swapchain(old, None) };
        }
        self.swapchain = swapchain;
        // SAFETY: a live swapchain.
        self.images = unsafe { self.swapchain_loader.get_swapchain_images(swapchain) }
            .map_err(vk_err("vkGetSwapchainImagesKHR"))?;
        for &image in &self.images {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format.format)
                .subresource_range(super::image::full_range(vk::ImageAspectFlags::COLOR));
            // SAFETY: a swapchain image of this device; destroyed in destroy_images.
            let view = unsafe { self.ctx.device.create_image_view(&view_info, None) }
                .map_err(vk_err("vkCreateImageView"))?;
            self.views.push(view);
            // SAFETY: a default create info; destroyed in destroy_images.
            let s = unsafe {
                self.ctx
                    .device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            }
            .map_err(vk_err("vkCreateSemaphore"))?;
            self.done.push(s);
        }
        self.format = format.format;
        self.extent = Some(extent);
        self.recreations += 1;
        Ok(())
    }

    /// The next image to draw into, or None when there is nothing to present to. Recreates
    /// the swapchain when it is stale.
    pub(crate) fn acquire(&mut self, slot: usize) -> Result<Option<Acquired>, GpuError> {
        for _ in 0..2 {
            if self.dirty {
                self.recreate()?;
            }
            if self.extent.is_none() {
                return Ok(None);
            }
            let ready = self.ready[slot % self.ready.len()];
            // SAFETY: a live swapchain; `ready` is unsignalled: the frame slot that last used
            // it has completed (the renderer waits for the slot's fence before acquiring).
            let r = unsafe {
                self.swapchain_loader.acquire_next_image(
                    self.swapchain,
                    u64::MAX,
                    ready,
                    vk::Fence::null(),
                )
            };
            match r {
                Ok((index, suboptimal)) => {
                    if suboptimal {
                        // Draw this one; remake before the next.
                        self.dirty = true;
                    }
                    let i = index as usize;
                    return Ok(Some(Acquired {
                        index,
                        image: self.images[i],
                        view: self.views[i],
                        ready,
                        done: self.done[i],
                    }));
                }
                Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.dirty = true,
                Err(e) => return Err(vk_err("vkAcquireNextImageKHR")(e)),
            }
        }
        Ok(None)
    }

    /// Presents an image drawn after [`Self::acquire`].
    pub(crate) fn present(&mut self, a: &Acquired) -> Result<(), GpuError> {
        let swapchains = [self.swapchain];
        let indices = [a.index];
        let waits = [a.done];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: the image was acquired from this swapchain and its rendering submitted to
        // signal `done`; the queue is only used from this thread.
        match unsafe { self.swapchain_loader.queue_present(self.ctx.queue, &info) } {
            Ok(false) => Ok(()),
            Ok(true) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.dirty = true;
                Ok(())
            }
            Err(e) => Err(vk_err("vkQueuePresentKHR")(e)),
        }
    }
}

impl Drop for WindowTarget<'_> {
    fn drop(&mut self) {
        let _ = self.ctx.wait_idle();
        self.destroy_images();
        // SAFETY: the device is idle; every object is destroyed once, the swapchain before
        // its surface.
        unsafe {
            for s in self.ready.drain(..) {
                self.ctx.device.destroy_semaphore(s, None);
            }
            if self.swapchain != vk::SwapchainKHR::null() {
                self.swapchain_loader
                    .destroy_swapchain(self.swapchain, None);
            }
            self.surface_loader.destroy_surface(self.surface, None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn caps(current: (u32, u32)) -> vk::SurfaceCapabilitiesKHR {
        vk::SurfaceCapabilitiesKHR {
            current_extent: vk::Extent2D {
                width: current.0,
                height: current.1,
            },
            min_image_extent: vk::Extent2D {
                width: 1,
                height: 1,
            },
            max_image_extent: vk::Extent2D {
                width: 4096,
                height: 4096,
            },
            ..Default::default()
        }
    }

    #[test]
    fn extent_follows_the_surface_or_the_window_and_is_none_when_minimised() {
        let e = swapchain_extent(&caps((800, 600)), (800, 600)).unwrap();
        assert_eq!((e.width, e.height), (800, 600));
        // The surface lets the window decide: clamped to the limits.
        let e = swapchain_extent(&caps((u32::MAX, u32::MAX)), (9000, 300)).unwrap();
        assert_eq!((e.width, e.height), (4096, 300));
        // Minimised: X11 and Windows report a zero extent.
        assert!(swapchain_extent(&caps((0, 0)), (0, 0)).is_none());
        assert!(swapchain_extent(&caps((u32::MAX, u32::MAX)), (0, 480)).is_none());
    }

    #[test]
    fn srgb_formats_are_preferred() {
        let f = |format| vk::SurfaceFormatKHR {
            format,
            color_space: vk::ColorSpaceKHR::SRGB_NONLINEAR,
        };
        let offered = [f(vk::Format::B8G8R8A8_UNORM), f(vk::Format::B8G8R8A8_SRGB)];
        assert_eq!(
            choose_format(&offered).unwrap().format,
            vk::Format::B8G8R8A8_SRGB
        );
        assert_eq!(
            choose_format(&offered[..1]).unwrap().format,
            vk::Format::B8G8R8A8_UNORM
        );
        assert!(choose_format(&[]).is_none());
    }
}
