//! The commands, run on a parsed and validated configuration.

use anyhow::{Context as _, Result};

use crate::cli::{Command, GalleryConfig, Opts, RenderConfig};
use crate::error::bad_input;
use crate::render::{check_extent, check_workgroup, RenderDesc, Renderer};
use crate::scene::Scene;
use crate::vulkan::{adapters, choose, Device, DeviceSelector, Instance, InstanceDesc};
use crate::{output, vulkan};

pub fn run(opts: Opts) -> Result<()> {
    match opts.command {
        Command::Devices => devices(opts.device.as_ref()),
        Command::Render(render_opts) => {
            let config = render_opts.into_config()?;
            render(&config, opts.device.as_ref())
        }
        Command::Gallery(gallery_opts) => {
            let config = gallery_opts.into_config()?;
            gallery(&config, opts.device.as_ref())
        }
    }
}

fn devices(selector: Option<&DeviceSelector>) -> Result<()> {
    let instance = Instance::new(&InstanceDesc::default())?;
    let all = adapters(&instance)?;
    if all.is_empty() {
        return Err(vulkan::VkError::NoDevice.into());
    }
    let chosen = choose(&all, selector).ok().map(|a| a.index);
    for a in &all {
        println!(
            "{}: {}  [{}, Vulkan {}, timestamps {}{}]{}",
            a.index,
            a.name,
            a.kind_name(),
            a.api_version_string(),
            if a.timestamps { "yes" } else { "no" },
            if a.timestamps {
                format!(", {} ns/tick", a.limits.timestamp_period)
            } else {
                String::new()
            },
            if chosen == Some(a.index) {
                "  (chosen)"
            } else {
                ""
            },
        );
    }
    Ok(())
}

/// The scene a command names, or the seed scene.
pub fn load_scene(path: Option<&std::path::Path>) -> Result<Scene> {
    match path {
        None => Ok(Scene::seed()),
        Some(p) => Scene::load(p).map_err(|e| crate::error::BadInput(e.to_string()).into()),
    }
}

fn render(config: &RenderConfig, selector: Option<&DeviceSelector>) -> Result<()> {
    // Everything the user wrote is checked before the device starts.
    let scene = load_scene(config.scene.as_deref())?;
    let device = Device::open(selector)?;
    check_extent(&device, config.width, config.height).map_err(bad_input)?;
    check_workgroup(&device, config.workgroup).map_err(bad_input)?;
    let mut desc = RenderDesc::for_scene(&scene, config.width, config.height)?;
    desc.workgroup = config.workgroup;
    let mut renderer = Renderer::new(&device, &desc)?;
    for (time, path) in &config.frames {
        let frame = renderer
            .frame(&scene.params(*time, config.width, config.height))
            .with_context(|| format!("rendering t = {time}"))?;
        output::write_png(path, frame.width, frame.height, &frame.rgba, config.force)?;
        match frame.gpu_ms {
            Some(ms) => println!(
                "wrote {} ({}x{}, t = {time:.3} s, GPU {ms:.2} ms on {})",
                path.display(),
                frame.width,
                frame.height,
                device.adapter.name
            ),
            None => println!(
                "wrote {} ({}x{}, t = {time:.3} s; this device has no timestamps)",
                path.display(),
                frame.width,
                frame.height
            ),
        }
    }
    Ok(())
}

fn gallery(config: &GalleryConfig, selector: Option<&DeviceSelector>) -> Result<()> {
    // Every scene is read and checked before the device starts.
    let scenes = config
        .jobs
        .iter()
        .map(|(path, _)| load_scene(Some(path)))
        .collect::<Result<Vec<_>>>()?;
    let device = Device::open(selector)?;
    check_extent(&device, config.width, config.height).map_err(bad_input)?;
    for (scene, (path, out)) in scenes.iter().zip(&config.jobs) {
        let desc = RenderDesc::for_scene(scene, config.width, config.height)?;
        let mut renderer = Renderer::new(&device, &desc)?;
        let frame = renderer
            .frame(&scene.params(config.time, config.width, config.height))
            .with_context(|| format!("rendering {}", path.display()))?;
        if frame.invalid_pixels() > 0 {
            log::warn!(
                "{}: {} pixels came out NaN or infinite (transparent in the PNG)",
                path.display(),
                frame.invalid_pixels()
            );
        }
        output::write_png(out, frame.width, frame.height, &frame.rgba, config.force)?;
        println!(
            "wrote {} from {}{}",
            out.display(),
            path.display(),
            frame
                .gpu_ms
                .map(|ms| format!(" (GPU {ms:.1} ms)"))
                .unwrap_or_default()
        );
    }
    Ok(())
}
