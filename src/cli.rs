//! Command-line options, turned into a validated `Config` before any Vulkan
//! work, so that a bad flag never costs a device start-up.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand};

use crate::error::bad_input;
use crate::output;
use crate::vulkan::DeviceSelector;

#[derive(Parser, Debug)]
#[command(
    name = "marcher",
    version,
    about = "A ray-marching renderer for SDF scenes, on Vulkan compute"
)]
pub struct Opts {
    /// Device to use: an index or part of a name, as `marcher devices` lists them.
    #[arg(long, global = true, value_name = "NAME|INDEX")]
    pub device: Option<DeviceSelector>,

    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene (the seed scene by default) headless to a PNG, or a numbered PNG sequence.
    Render(RenderOpts),
    /// List the Vulkan devices with their type, API version and timestamp support.
    Devices,
    /// Render every scene in a folder to a thumbnail each (the README's gallery).
    Gallery(GalleryOpts),
}

#[derive(clap::Args, Debug)]
pub struct GalleryOpts {
    /// Folder of scene files (*.ron).
    #[arg(long, default_value = "scenes")]
    pub scenes: PathBuf,
    /// Folder the thumbnails go to, as NAME.png.
    #[arg(short, long, default_value = "docs/gallery")]
    pub out: PathBuf,
    #[arg(long, default_value_t = 320)]
    pub width: u32,
    #[arg(long, default_value_t = 180)]
    pub height: u32,
    /// Scene time in seconds.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub time: f32,
    /// Overwrite existing thumbnails.
    #[arg(long)]
    pub force: bool,
}

/// A gallery job: each scene file and its thumbnail.
#[derive(Clone, Debug)]
pub struct GalleryConfig {
    pub width: u32,
    pub height: u32,
    pub time: f32,
    pub force: bool,
    pub jobs: Vec<(PathBuf, PathBuf)>,
}

impl GalleryOpts {
    pub fn into_config(self) -> Result<GalleryConfig> {
        if self.width == 0 || self.height == 0 {
            return Err(bad_input(format!(
                "the image size {}x{} is empty; --width and --height must be at least 1",
                self.width, self.height
            )));
        }
        if !self.time.is_finite() {
            return Err(bad_input("--time must be a finite number of seconds"));
        }
        let entries = std::fs::read_dir(&self.scenes).map_err(|e| {
            bad_input(format!(
                "cannot read the scene folder `{}`: {e}",
                self.scenes.display()
            ))
        })?;
        let mut scenes: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "ron"))
            .collect();
        scenes.sort();
        if scenes.is_empty() {
            return Err(bad_input(format!(
                "`{}` holds no scene files (*.ron)",
                self.scenes.display()
            )));
        }
        let mut jobs = Vec::new();
        for scene in scenes {
            let name = scene
                .file_stem()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            let out = self.out.join(format!("{name}.png"));
            output::check_writable(&out, self.force)?;
            jobs.push((scene, out));
        }
        Ok(GalleryConfig {
            width: self.width,
            height: self.height,
            time: self.time,
            force: self.force,
            jobs,
        })
    }
}

#[derive(clap::Args, Debug)]
pub struct RenderOpts {
    /// Scene file (RON); the built-in seed scene when absent.
    pub scene: Option<PathBuf>,
    /// Output PNG. With --frames, frames go beside it as NAME_0000.png, NAME_0001.png, ...
    #[arg(short, long, default_value = "frame.png")]
    pub output: PathBuf,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Scene time in seconds (of the first frame, with --frames).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub time: f32,
    /// Render a sequence of this many frames.
    #[arg(long)]
    pub frames: Option<u32>,
    /// Frames per second of the sequence (its time step is 1/fps).
    #[arg(long, default_value_t = 30.0)]
    pub fps: f32,
    /// Overwrite existing files.
    #[arg(long)]
    pub force: bool,
    /// Compute workgroup size, WIDTHxHEIGHT.
    #[arg(long, default_value = "8x8", value_parser = parse_workgroup)]
    pub workgroup: [u32; 2],
}

fn parse_workgroup(s: &str) -> Result<[u32; 2], String> {
    let bad = || format!("`{s}` is not a workgroup size; write WIDTHxHEIGHT, such as 16x8");
    let (x, y) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let x: u32 = x.trim().parse().map_err(|_| bad())?;
    let y: u32 = y.trim().parse().map_err(|_| bad())?;
    if x == 0 || y == 0 {
        return Err(format!(
            "the workgroup `{s}` is empty; both sides must be at least 1"
        ));
    }
    Ok([x, y])
}

/// A render job, checked as far as it can be without a device.
#[derive(Clone, Debug)]
pub struct RenderConfig {
    pub scene: Option<PathBuf>,
    pub width: u32,
    pub height: u32,
    pub workgroup: [u32; 2],
    pub force: bool,
    /// Each frame's time and file.
    pub frames: Vec<(f32, PathBuf)>,
}

impl RenderOpts {
    pub fn into_config(self) -> Result<RenderConfig> {
        if self.width == 0 || self.height == 0 {
            return Err(bad_input(format!(
                "the image size {}x{} is empty; --width and --height must be at least 1",
                self.width, self.height
            )));
        }
        if !self.time.is_finite() {
            return Err(bad_input("--time must be a finite number of seconds"));
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(bad_input(format!(
                "--fps {} must be a positive number",
                self.fps
            )));
        }
        let frames = match self.frames {
            None => vec![(self.time, self.output.clone())],
            Some(0) => return Err(bad_input("--frames must be at least 1")),
            Some(n) => (0..n)
                .map(|i| {
                    (
                        self.time + i as f32 / self.fps,
                        output::sequence_path(&self.output, i),
                    )
                })
                .collect(),
        };
        for (_, path) in &frames {
            output::check_writable(path, self.force)?;
        }
        Ok(RenderConfig {
            scene: self.scene,
            width: self.width,
            height: self.height,
            workgroup: self.workgroup,
            force: self.force,
            frames,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn workgroups_parse_and_reject_nonsense() {
        assert_eq!(parse_workgroup("16x8"), Ok([16, 8]));
        assert_eq!(parse_workgroup("32X4"), Ok([32, 4]));
        assert!(parse_workgroup("0x8").is_err());
        assert!(parse_workgroup("16").is_err());
        assert!(parse_workgroup("ax8").is_err());
    }
}
