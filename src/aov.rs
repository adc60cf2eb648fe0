//! Passes for compositing (`render --aov`), written: the G-buffer's linear depth,
//! normals and base colour of each pixel's centre sample, written beside
//! the picture as 32-bit float OpenEXR (`NAME.depth.exr` beside
//! `NAME.png`), misses marked: depth infinite, normal zero, albedo with
//! alpha zero.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};

pub use marcher_gpu::render::aov::Buffers;

/// One pass for compositing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Aov {
    /// Linear depth along the view direction (channel Z); infinite where
    /// the ray missed.
    Depth,
    /// World-space unit normal (R, G, B = x, y, z); 0 where it missed.
    Normal,
    /// Base colour, textures applied, before lighting (R, G, B, A); A is 1
    /// on a hit, 0 on a miss.
    Albedo,
}

impl Aov {
    pub fn name(self) -> &'static str {
        match self {
            Aov::Depth => "depth",
            Aov::Normal => "normal",
            Aov::Albedo => "albedo",
        }
    }

    /// Where this pass of the picture at `png` goes: `NAME.depth.exr`.
    pub fn path_beside(self, png: &Path) -> PathBuf {
        let stem = png
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "frame".into());
        png.with_file_name(format!("{stem}.{}.exr", self.name()))
    }

    /// Writes this pass of a `width` x `height` frame to `path` (through a
    /// temporary file, as every output).
    pub fn write(
        self,
        path: &Path,
        width: u32,
        height: u32,
        buffers: &Buffers,
        force: bool,
    ) -> Result<()> {
        use exr::prelude::*;
        let (w, h) = (width as usize, height as usize);
        anyhow::ensure!(
            buffers.albedo.len() >= w * h && buffers.geometry.len() >= w * h,
            "the compositing buffers do not match the image size"
        );
        let at = |p: Vec2<usize>| p.1 * w + p.0;
        let geometry = &buffers.geometry;
        let albedo = &buffers.albedo;
        crate::output::write_atomically(path, force, |out| {
            let written = match self {
                Aov::Depth => Image::from_channels(
                    (w, h),
                    SpecificChannels::build()
                        .with_channel("Z")
                        .with_pixel_fn(|p| {
                            let d = geometry[at(p)][3];
                            (if d < 0.0 { f32::INFINITY } else { d },)
                        }),
                )
                .write()
                .to_buffered(out),
                Aov::Normal => Image::from_channels(
                    (w, h),
                    SpecificChannels::rgb(|p: Vec2<usize>| {
                        let g = geometry[at(p)];
                        (g[0], g[1], g[2])
                    }),
                )
                .write()
                .to_buffered(out),
                Aov::Albedo => Image::from_channels(
                    (w, h),
                    SpecificChannels::rgba(|p: Vec2<usize>| {
                        let a = albedo[at(p)];
                        (a[0], a[1], a[2], a[3])
                    }),
                )
                .write()
                .to_buffered(out),
            };
            written
                .map_err(exr_error)
                .with_context(|| format!("encoding the {} pass as OpenEXR", self.name()))
        })
    }
}

/// An OpenEXR error as one link of the chain: the crate's I/O error shows
/// the OS error and also gives it as its source, which an error line
/// printing the chain would say twice.
fn exr_error(e: exr::error::Error) -> anyhow::Error {
    match e {
        exr::error::Error::Io(io) => io.into(),
        other => anyhow::anyhow!("{other}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_exr_write_error_says_the_os_error_once() {
        let e = exr_error(exr::error::Error::Io(std::io::Error::from_raw_os_error(28)))
            .context("encoding the depth pass as OpenEXR");
        let line = format!("{e:#}");
        assert_eq!(line.matches("No space left on device").count(), 1, "{line}");
        let e = exr_error(exr::error::Error::Invalid("too large".into()));
        assert_eq!(format!("{e:#}"), "invalid: too large");
    }

    #[test]
    fn passes_go_beside_the_picture() {
        assert_eq!(
            Aov::Depth.path_beside(Path::new("out/seed_0003.png")),
            PathBuf::from("out/seed_0003.depth.exr")
        );
    }

    #[test]
    fn a_written_pass_reads_back_with_misses_marked() {
        let dir = tempfile::tempdir().unwrap();
        let buffers = Buffers {
            albedo: vec![[0.5, 0.25, 1.0, 1.0], [0.0; 4]],
            geometry: vec![[0.0, 1.0, 0.0, 7.5], [0.0, 0.0, 0.0, -1.0]],
        };
        let path = dir.path().join("f.depth.exr");
        Aov::Depth.write(&path, 2, 1, &buffers, false).unwrap();
        let image = exr::prelude::read_first_flat_layer_from_file(&path).unwrap();
        let z = &image.layer_data.channel_data.list[0];
        assert_eq!(z.name, exr::prelude::Text::from("Z"));
        let values: Vec<f32> = z.sample_data.values_as_f32().collect();
        assert_eq!(values[0], 7.5);
        assert!(values[1].is_infinite());
    }
}
