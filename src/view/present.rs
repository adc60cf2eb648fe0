//! Putting frames on the window: the swapchain, the blit of the renderer's
//! image (scaled) into it, the egui panel drawn over it in a render pass,
//! and screenshots copied back out. One frame in flight: each frame waits
//! for its fence, which keeps the viewer simple and its memory flat.

use std::sync::Arc;

use anyhow::{Context as _, Result};
use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::render::{Params, Renderer, Target};
use crate::vulkan::{
    Buffer, BufferDesc, Commands, Device, Image, Surface, Swapchain, TimestampPool,
};

/// How a frame gets into the window.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PresentPath {
    /// The renderer writes its own image, which is blitted (and scaled) to
    /// the swapchain image.
    Blit,
    /// The composite pass writes the swapchain image itself: no blit and no
    /// copy, where the swapchain allows storage writes and the render scale
    /// is 1.
    Direct,
    /// Direct where it can be, the blit otherwise.
    Auto,
}

pub struct Presenter {
    // The UI renderer (it shares the allocator) is dropped by hand in
    // `drop`, and not at all once the device is abandoned; the rest go in
    // declaration order, everything on the swapchain before the swapchain
    // and the surface.
    pub ui: std::mem::ManuallyDrop<
        egui_ash_renderer::Renderer<egui_ash_renderer::allocator::GpuAllocator>,
    >,
    framebuffers: Vec<vk::Framebuffer>,
    /// The UI's render pass after a blit, and after a direct write (the
    /// two are compatible, so one set of framebuffers and pipelines serves).
    render_pass: vk::RenderPass,
    render_pass_direct: vk::RenderPass,
    commands: Commands,
    /// Around the blit, the viewer's own pass.
    blit_stamps: Option<TimestampPool>,
    image_available: vk::Semaphore,
    render_finished: Vec<vk::Semaphore>,
    pub swapchain: Swapchain,
    pub surface: Surface,
    vsync: bool,
    path: PresentPath,
    device: Arc<Device>,
}

/// What a frame drew, for the caller's bookkeeping.
pub enum Drawn {
    Shown(Shown),
    /// The swapchain no longer fits the window: remake it and draw again.
    Stale,
}

/// A frame on screen.
pub struct Shown {
    /// The RGBA pixels of a screenshot, if one was asked for.
    pub shot: Option<(u32, u32, Vec<u8>)>,
    /// Wall-clock milliseconds of the renderer's submission.
    pub render_ms: f64,
    /// The blit's GPU time, where there was a blit and it was timed.
    pub blit_ms: Option<f64>,
    /// The frame was written directly into the swapchain image.
    pub direct: bool,
}

impl Presenter {
    pub fn new(
        device: &Arc<Device>,
        surface: Surface,
        size: (u32, u32),
        vsync: bool,
        path: PresentPath,
    ) -> Result<Self> {
        let swapchain = Swapchain::new(
            device,
            &surface,
            size.0,
            size.1,
            vsync,
            vk::SwapchainKHR::null(),
        )?;
        if path == PresentPath::Direct && !swapchain.storage {
            anyhow::bail!(
                "--present direct: this window's swapchain images ({:?}) do not allow storage \
                 writes on {}; use --present blit",
                swapchain.format,
                device.adapter.name
            );
        }
        let render_pass = make_render_pass(device, swapchain.format, false)?;
        let render_pass_direct = make_render_pass(device, swapchain.format, true)?;
        let commands = Commands::new(device, "viewer commands")?;
        // SAFETY: plain create calls on a live device.
        let image_available = unsafe {
            device
                .raw
                .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
        }
        .context("creating a semaphore")?;
        let ui = egui_ash_renderer::Renderer::with_gpu_allocator(
            device.shared_allocator(),
            device.raw.clone(),
            egui_ash_renderer::RenderMode::RenderPass(render_pass),
            egui_ash_renderer::Options {
                in_flight_frames: 1,
                srgb_framebuffer: false,
                ..Default::default()
            },
        )
        .context("creating the UI renderer")?;
        let mut this = Self {
            ui: std::mem::ManuallyDrop::new(ui),
            framebuffers: Vec::new(),
            render_pass,
            render_pass_direct,
            commands,
            blit_stamps: TimestampPool::new(device, "blit timestamps", 2)?,
            image_available,
            render_finished: Vec::new(),
            swapchain,
            surface,
            vsync,
            path,
            device: device.clone(),
        };
        this.make_targets()?;
        Ok(this)
    }

    fn make_targets(&mut self) -> Result<()> {
        let d = &self.device.raw;
        for view in &self.swapchain.views {
            let attachments = [*view];
            let info = vk::FramebufferCreateInfo::default()
                .render_pass(self.render_pass)
                .attachments(&attachments)
                .width(self.swapchain.extent.width)
                .height(self.swapchain.extent.height)
                .layers(1);
            // SAFETY: the view and the render pass are alive and compatible.
            self.framebuffers.push(
                unsafe { d.create_framebuffer(&info, None) }.context("creating a framebuffer")?,
            );
            self.render_finished.push(
                // SAFETY: a plain create on the live device; the info is a default.
                unsafe { d.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }
                    .context("creating a semaphore")?,
            );
        }
        Ok(())
    }

    fn drop_targets(&mut self) {
        // SAFETY: the device is idle (callers wait first).
        unsafe {
            for f in self.framebuffers.drain(..) {
                self.device.raw.destroy_framebuffer(f, None);
            }
            for s in self.render_finished.drain(..) {
                self.device.raw.destroy_semaphore(s, None);
            }
        }
    }

    /// Remakes the swapchain for a new window size.
    pub fn resize(&mut self, width: u32, height: u32) -> Result<()> {
        self.device.wait_idle()?;
        self.drop_targets();
        let old = self.swapchain.raw;
        let new = Swapchain::new(&self.device, &self.surface, width, height, self.vsync, old)?;
        if new.format != self.swapchain.format {
            anyhow::bail!("the window's surface format changed; restart the viewer");
        }
        self.swapchain = new;
        self.make_targets()
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.swapchain.extent
    }

    /// Renders, blits, draws the UI, presents; with `screenshot`, also
    /// copies the finished image back.
    pub fn draw(
        &mut self,
        renderer: &mut Renderer,
        params: &[Params],
        ui: Option<(&[egui::ClippedPrimitive], f32)>,
        screenshot: bool,
    ) -> Result<Drawn> {
        let Some(index) = self.swapchain.acquire(self.image_available)? else {
            return Ok(Drawn::Stale);
        };
        let i = index as usize;
        let target = self.swapchain.images[i];
        let extent = self.swapchain.extent;
        let screenshot = screenshot && self.swapchain.can_copy_out(&self.surface);
        let shot = if screenshot {
            Some(Buffer::new(
                &self.device,
                &BufferDesc {
                    name: "screenshot",
                    size: u64::from(extent.width) * u64::from(extent.height) * 4,
                    usage: vk::BufferUsageFlags::TRANSFER_DST,
                    location: MemoryLocation::GpuToCpu,
                },
            )?)
        } else {
            None
        };

        let direct = self.path != PresentPath::Blit
            && self.swapchain.storage
            && renderer.image().extent == extent;
        let render_ms = if direct {
            let into = Target {
                image: target,
                view: self.swapchain.views[i],
                extent,
            };
            renderer.render_at(params, Some(into), Some(self.image_available))?
        } else {
            renderer.render_at(params, None, None)?
        };
        let cmd = self.commands.begin()?;
        let timed = !direct && self.blit_stamps.is_some();
        if !direct {
            if let Some(t) = self.blit_stamps.as_ref().filter(|_| timed) {
                t.reset(cmd);
                t.write(cmd, 0, vk::PipelineStageFlags::TOP_OF_PIPE);
            }
            self.record_blit(cmd, renderer, target);
            if let Some(t) = self.blit_stamps.as_ref().filter(|_| timed) {
                t.write(cmd, 1, vk::PipelineStageFlags::TRANSFER);
            }
        }
        self.record_ui(cmd, i, ui, direct)?;
        if let Some(buffer) = &shot {
            self.record_copy_out(cmd, target, buffer.raw);
        }
        // The acquisition was waited for by the renderer's submission when
        // it wrote the image, else here, before the blit.
        let (waits, stages) = if direct {
            (vec![], vec![])
        } else {
            (
                vec![self.image_available],
                vec![vk::PipelineStageFlags::TRANSFER],
            )
        };
        self.commands
            .submit_and_wait_with(&waits, &stages, &[self.render_finished[i]])
            .context("drawing a frame")?;
        let pixels = shot.map(|b| {
            let bgra = &b.mapped()[..(extent.width * extent.height * 4) as usize];
            let bgr = matches!(
                self.swapchain.format,
                vk::Format::B8G8R8A8_UNORM | vk::Format::B8G8R8A8_SRGB
            );
            let rgba = bgra
                .chunks(4)
                .flat_map(|p| {
                    if bgr {
                        [p[2], p[1], p[0], 255]
                    } else {
                        [p[0], p[1], p[2], 255]
                    }
                })
                .collect();
            (extent.width, extent.height, rgba)
        });
        let blit_ms = match self.blit_stamps.as_ref().filter(|_| timed) {
            Some(t) => {
                let ns = t.read_ns()?;
                Some(TimestampPool::elapsed_ns(&ns, 0, 1) / 1e6)
            }
            None => None,
        };
        if !self.swapchain.present(index, self.render_finished[i])? {
            return Ok(Drawn::Stale);
        }
        Ok(Drawn::Shown(Shown {
            shot: pixels,
            render_ms,
            blit_ms,
            direct,
        }))
    }

    fn record_blit(&self, cmd: vk::CommandBuffer, renderer: &Renderer, target: vk::Image) {
        let d = &self.device.raw;
        let src = renderer.image();
        let extent = self.swapchain.extent;
        // The renderer's submission finished (it waits), so only the layout
        // changes here.
        let src_barrier = renderer.image_barrier(
            vk::AccessFlags::empty(),
            vk::AccessFlags::TRANSFER_READ,
            vk::ImageLayout::GENERAL,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        );
        let dst_barrier = Image::barrier(
            target,
            vk::AccessFlags::empty(),
            vk::AccessFlags::TRANSFER_WRITE,
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
        );
        let layers = vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        };
        let corner = |w: u32, h: u32| vk::Offset3D {
            x: w as i32,
            y: h as i32,
            z: 1,
        };
        let blit = vk::ImageBlit {
            src_subresource: layers,
            src_offsets: [
                vk::Offset3D::default(),
                corner(src.extent.width, src.extent.height),
            ],
            dst_subresource: layers,
            dst_offsets: [vk::Offset3D::default(), corner(extent.width, extent.height)],
        };
        let filter = if src.extent == extent {
            vk::Filter::NEAREST
        } else {
            vk::Filter::LINEAR
        };
        // SAFETY: cmd is recording; both images are alive.
        unsafe {
            d.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TOP_OF_PIPE,
                vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[src_barrier, dst_barrier],
            );
            d.cmd_blit_image(
                cmd,
                src.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                target,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[blit],
                filter,
            );
        }
    }

    fn record_ui(
        &mut self,
        cmd: vk::CommandBuffer,
        i: usize,
        ui: Option<(&[egui::ClippedPrimitive], f32)>,
        direct: bool,
    ) -> Result<()> {
        let extent = self.swapchain.extent;
        let pass = if direct {
            self.render_pass_direct
        } else {
            self.render_pass
        };
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(pass)
            .framebuffer(self.framebuffers[i])
            .render_area(vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent,
            });
        // SAFETY: cmd is recording outside a render pass; the framebuffer
        // is compatible with both passes, and the image is in the layout
        // the chosen one expects (TRANSFER_DST after the blit, GENERAL
        // after the compute pass wrote it).
        unsafe {
            self.device
                .raw
                .cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
        }
        if let Some((primitives, pixels_per_point)) = ui {
            self.device.begin_label(cmd, "ui");
            self.ui
                .cmd_draw(cmd, extent, pixels_per_point, primitives)
                .context("drawing the panel")?;
            self.device.end_label(cmd);
        }
        // SAFETY: as above.
        unsafe { self.device.raw.cmd_end_render_pass(cmd) };
        Ok(())
    }

    fn record_copy_out(&self, cmd: vk::CommandBuffer, target: vk::Image, buffer: vk::Buffer) {
        let d = &self.device.raw;
        let to_src = Image::barrier(
            target,
            vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
            vk::AccessFlags::TRANSFER_READ,
            vk::ImageLayout::PRESENT_SRC_KHR,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        );
        let back = Image::barrier(
            target,
            vk::AccessFlags::TRANSFER_READ,
            vk::AccessFlags::empty(),
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            vk::ImageLayout::PRESENT_SRC_KHR,
        );
        let host = vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ);
        let copy = Image::whole_copy(self.swapchain.extent);
        // SAFETY: cmd is recording after the render pass left the image in
        // PRESENT_SRC; it goes back there before the present.
        unsafe {
            d.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
                vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[to_src],
            );
            d.cmd_copy_image_to_buffer(
                cmd,
                target,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer,
                &[copy],
            );
            d.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::HOST | vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                vk::DependencyFlags::empty(),
                &[host],
                &[],
                &[back],
            );
        }
    }

    /// Uploads the UI's new textures (before a frame) and frees old ones
    /// (after it; one frame in flight, so right away).
    pub fn update_textures(&mut self, delta: &mut egui::TexturesDelta) -> Result<()> {
        for (id, deltas) in std::mem::take(&mut delta.set) {
            for image in &deltas {
                self.ui
                    .set_texture(self.device.queue, self.commands.pool(), id, image)
                    .context("uploading a UI texture")?;
            }
        }
        Ok(())
    }

    pub fn free_textures(&mut self, delta: &mut egui::TexturesDelta) -> Result<()> {
        for id in std::mem::take(&mut delta.free) {
            self.ui.free_texture(id).context("freeing a UI texture")?;
        }
        Ok(())
    }
}

/// The UI's render pass: it loads what the blit (or, `direct`, the compute
/// pass) wrote, draws over it, and leaves the image ready to present.
fn make_render_pass(device: &Device, format: vk::Format, direct: bool) -> Result<vk::RenderPass> {
    let layout = if direct {
        vk::ImageLayout::GENERAL
    } else {
        vk::ImageLayout::TRANSFER_DST_OPTIMAL
    };
    // The same dependency in both (passes that differ in one are not
    // compatible): on the blit's writes or the compute pass's.
    let attachments = [vk::AttachmentDescription::default()
        .format(format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(vk::AttachmentLoadOp::LOAD)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(layout)
        .final_layout(vk::ImageLayout::PRESENT_SRC_KHR)];
    let refs = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let subpasses = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&refs)];
    let deps = [vk::SubpassDependency {
        src_subpass: vk::SUBPASS_EXTERNAL,
        dst_subpass: 0,
        src_stage_mask: vk::PipelineStageFlags::TRANSFER | vk::PipelineStageFlags::COMPUTE_SHADER,
        dst_stage_mask: vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
        src_access_mask: vk::AccessFlags::TRANSFER_WRITE | vk::AccessFlags::SHADER_WRITE,
        dst_access_mask: vk::AccessFlags::COLOR_ATTACHMENT_READ
            | vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
        dependency_flags: vk::DependencyFlags::empty(),
    }];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&attachments)
        .subpasses(&subpasses)
        .dependencies(&deps);
    // SAFETY: valid create info on a live device.
    let pass = unsafe { device.raw.create_render_pass(&info, None) }
        .context("creating the UI render pass")?;
    device.set_name(
        pass,
        if direct {
            "ui render pass (after a direct write)"
        } else {
            "ui render pass (after the blit)"
        },
    );
    Ok(pass)
}

impl Drop for Presenter {
    fn drop(&mut self) {
        if self.device.abandoned() {
            return; // see Device::abandon
        }
        let _ = self.device.wait_idle();
        self.drop_targets();
        // SAFETY: the device is idle, and the UI renderer is not used again.
        // A pipeline does not need its render pass after creation, so it
        // may go after the passes.
        unsafe {
            std::mem::ManuallyDrop::drop(&mut self.ui);
            self.device
                .raw
                .destroy_semaphore(self.image_available, None);
            self.device.raw.destroy_render_pass(self.render_pass, None);
            self.device
                .raw
                .destroy_render_pass(self.render_pass_direct, None);
        }
    }
}
