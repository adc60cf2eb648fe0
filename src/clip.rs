//! Clips: a sequence's frames as one animated GIF (encoded here) or one
//! video (MP4 or WebM, encoded by `ffmpeg` reading raw frames from a
//! pipe). Either is written into a `output::Pending` file and moved into
//! place only when its last frame is in: an error or Ctrl-C leaves no
//! partial clip.

use std::io::Write as _;
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};

use anyhow::{Context as _, Result};

use crate::error::bad_input;
use crate::output::Pending;

/// What an output's extension makes of a render's frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// One PNG, or a numbered PNG sequence.
    Png,
    Gif,
    Mp4,
    Webm,
}

impl Format {
    /// The format of an output file name; an unknown extension is an error
    /// naming `-o` and the ones there are.
    pub fn of(path: &Path) -> Result<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            // A name without an extension gets a PNG, as it always has.
            Some("png") | None => Ok(Format::Png),
            Some("gif") => Ok(Format::Gif),
            Some("mp4") => Ok(Format::Mp4),
            Some("webm") => Ok(Format::Webm),
            Some(other) => Err(bad_input(format!(
                "-o `{}`: unknown extension `.{other}`; marcher writes .png (a frame, or a \
                 sequence with --frames), .gif, .mp4 and .webm (clips)",
                path.display(),
            ))),
        }
    }

    /// Whether the format holds many frames in one file.
    pub fn is_clip(self) -> bool {
        self != Format::Png
    }
}

/// A clip being written, frame by frame.
pub enum Clip {
    Gif(GifClip),
    Video(VideoClip),
}

/// What a clip is to be: where, in which format, its frames' size and
/// rate, and whether it may replace a file there.
#[derive(Clone, Copy, Debug)]
pub struct Spec<'a> {
    pub path: &'a Path,
    pub format: Format,
    pub width: u32,
    pub height: u32,
    pub fps: f64,
    pub force: bool,
}

impl Clip {
    /// Starts a clip.
    pub fn create(spec: &Spec) -> Result<Self> {
        match spec.format {
            Format::Gif => Ok(Clip::Gif(GifClip::create(spec)?)),
            Format::Mp4 | Format::Webm => Ok(Clip::Video(VideoClip::create(spec)?)),
            Format::Png => anyhow::bail!("a PNG is not a clip"),
        }
    }

    /// Appends a frame of RGBA8 pixels.
    pub fn push(&mut self, rgba: &[u8]) -> Result<()> {
        match self {
            Clip::Gif(g) => g.push(rgba),
            Clip::Video(v) => v.push(rgba),
        }
    }

    /// Ends the clip and moves it into place.
    pub fn finish(self) -> Result<()> {
        match self {
            Clip::Gif(g) => g.finish(),
            Clip::Video(v) => v.finish(),
        }
    }
}

/// GIF's limit on a side.
const GIF_MAX_SIDE: u32 = u16::MAX as u32;

/// An animated GIF, looping forever, each frame with its own 256-colour
/// palette (NeuQuant) and Floyd-Steinberg error diffusion onto it, so the
/// glow's smooth gradients dither rather than band.
pub struct GifClip {
    encoder: gif::Encoder<std::io::BufWriter<std::fs::File>>,
    pending: Pending,
    size: (u16, u16),
    /// Frames so far, and frames a second: each frame's delay is what
    /// brings the clip's time in hundredths of a second (GIF's unit) to
    /// the nearest of frames / fps, so the clip keeps time on average.
    frames: u64,
    fps: f64,
}

impl GifClip {
    fn create(spec: &Spec) -> Result<Self> {
        let (width, height) = (spec.width, spec.height);
        if width > GIF_MAX_SIDE || height > GIF_MAX_SIDE {
            return Err(bad_input(format!(
                "a GIF is at most {GIF_MAX_SIDE} pixels a side, not {width}x{height}"
            )));
        }
        let pending = Pending::new(spec.path, spec.force)?;
        let file = pending
            .file()
            .try_clone()
            .with_context(|| pending.writing())?;
        let size = (width as u16, height as u16);
        let mut encoder = gif::Encoder::new(std::io::BufWriter::new(file), size.0, size.1, &[])
            .with_context(|| pending.writing())?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .with_context(|| pending.writing())?;
        Ok(Self {
            encoder,
            pending,
            size,
            frames: 0,
            fps: spec.fps,
        })
    }

    fn push(&mut self, rgba: &[u8]) -> Result<()> {
        let (w, h) = self.size;
        let (palette, indices) = quantize(rgba, usize::from(w), usize::from(h));
        let mut frame = gif::Frame::from_palette_pixels(w, h, indices, palette, None);
        let centis = |n: u64| (n as f64 * 100.0 / self.fps).round() as u64;
        frame.delay = (centis(self.frames + 1) - centis(self.frames)).clamp(1, 65535) as u16;
        self.encoder
            .write_frame(&frame)
            .with_context(|| self.pending.writing())?;
        self.frames += 1;
        Ok(())
    }

    fn finish(self) -> Result<()> {
        let writing = self.pending.writing();
        let mut w = self.encoder.into_inner().context(writing.clone())?;
        w.flush().context(writing)?;
        drop(w);
        self.pending.commit()
    }
}

/// One frame's palette (RGB, up to 256 entries) and its pixels' indices:
/// NeuQuant picks the palette, Floyd-Steinberg diffuses each pixel's error
/// onto its unvisited neighbours.
pub fn quantize(rgba: &[u8], width: usize, height: usize) -> (Vec<u8>, Vec<u8>) {
    // NeuQuant learns from every n-th pixel: about 100 000 of them (fewer
    // left a 64x36 frame's palette 6 levels off on average, against 2.7
    // with every pixel; a 320x180 one 1.7 against 1.2).
    let samplefac = (width * height / 100_000).clamp(1, 10) as i32;
    let nq = color_quant::NeuQuant::new(samplefac, 256, rgba);
    let palette = nq.color_map_rgb();
    // The error carried to the current row and the next, per channel.
    let mut here = vec![[0f32; 3]; width + 2];
    let mut below = vec![[0f32; 3]; width + 2];
    let mut indices = Vec::with_capacity(width * height);
    for y in 0..height {
        for x in 0..width {
            let i = (y * width + x) * 4;
            let mut want = [0u8; 4];
            for c in 0..3 {
                want[c] = (f32::from(rgba[i + c]) + here[x + 1][c])
                    .round()
                    .clamp(0.0, 255.0) as u8;
            }
            want[3] = 255;
            let k = nq.index_of(&want);
            indices.push(k as u8);
            for c in 0..3 {
                let err = f32::from(want[c]) - f32::from(palette[k * 3 + c]);
                here[x + 2][c] += err * 7.0 / 16.0;
                below[x][c] += err * 3.0 / 16.0;
                below[x + 1][c] += err * 5.0 / 16.0;
                below[x + 2][c] += err * 1.0 / 16.0;
            }
        }
        std::mem::swap(&mut here, &mut below);
        below.iter_mut().for_each(|e| *e = [0.0; 3]);
    }
    (palette, indices)
}

/// A video encoded by `ffmpeg` from raw RGBA frames on its standard input,
/// into the pending file (the container named explicitly, as the
/// temporary file's name has no extension ffmpeg knows).
pub struct VideoClip {
    child: Child,
    stdin: Option<ChildStdin>,
    /// What ffmpeg says on stderr, read as it says it (an unread pipe that
    /// fills blocks ffmpeg, and marcher with it): its last `SAID_KEPT`
    /// bytes.
    said: Option<std::thread::JoinHandle<String>>,
    /// Taken by `finish`.
    pending: Option<Pending>,
}

/// How much of what ffmpeg says is kept for an error.
const SAID_KEPT: usize = 4096;

/// Reads all of `from`, keeping its last `SAID_KEPT` bytes.
fn drain(mut from: impl std::io::Read) -> String {
    let mut kept: Vec<u8> = Vec::new();
    let mut buf = [0u8; 8192];
    while let Ok(n) = from.read(&mut buf) {
        if n == 0 {
            break;
        }
        kept.extend_from_slice(&buf[..n]);
        if kept.len() > 2 * SAID_KEPT {
            kept.drain(..kept.len() - SAID_KEPT);
        }
    }
    let start = kept.len().saturating_sub(SAID_KEPT);
    String::from_utf8_lossy(&kept[start..]).into_owned()
}

/// How to get ffmpeg, said when it is missing.
const FFMPEG_MISSING: &str =
    "writing .mp4 or .webm needs `ffmpeg` on the PATH, and there is none; \
     install it (Debian/Ubuntu: `sudo apt-get install ffmpeg`, or `scripts/setup.sh --video`) or \
     write a .gif";

impl VideoClip {
    fn create(spec: &Spec) -> Result<Self> {
        let pending = Pending::new(spec.path, spec.force)?;
        let codec: &[&str] = match spec.format {
            // yuv420p (what players expect) needs even sides: pad by one.
            Format::Mp4 => &[
                "-c:v",
                "libx264",
                "-crf",
                "18",
                "-pix_fmt",
                "yuv420p",
                "-movflags",
                "+faststart",
                "-f",
                "mp4",
            ],
            _ => &[
                "-c:v",
                "libvpx-vp9",
                "-crf",
                "30",
                "-b:v",
                "0",
                "-pix_fmt",
                "yuv420p",
                "-f",
                "webm",
            ],
        };
        let mut command = Command::new("ffmpeg");
        command
            .args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgba"])
            .arg("-s")
            .arg(format!("{}x{}", spec.width, spec.height))
            .arg("-framerate")
            .arg(format!("{}", spec.fps))
            .args(["-i", "pipe:0", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
            .args(codec)
            .arg(pending.temp_path())
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        // Its own process group: Ctrl-C in the terminal reaches marcher,
        // which ends the clip (and ffmpeg) itself.
        std::os::unix::process::CommandExt::process_group(&mut command, 0);
        let mut child = match command.spawn() {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(bad_input(FFMPEG_MISSING))
            }
            r => r.context("starting ffmpeg")?,
        };
        let stdin = child.stdin.take();
        let said = child
            .stderr
            .take()
            .map(|err| std::thread::spawn(move || drain(err)));
        Ok(Self {
            child,
            stdin,
            said,
            pending: Some(pending),
        })
    }

    fn push(&mut self, rgba: &[u8]) -> Result<()> {
        let stdin = self.stdin.as_mut().context("ffmpeg's input is closed")?;
        if stdin.write_all(rgba).is_err() {
            // ffmpeg stopped reading: why is what it said and how it ended.
            self.stdin = None;
            let why = match self.wait_output() {
                Err(e) => format!("{e:#}"),
                Ok(said) => format!("it exited early, saying: {}", last_line(&said)),
            };
            anyhow::bail!("ffmpeg stopped taking frames: {why}");
        }
        Ok(())
    }

    /// Waits for ffmpeg and returns what it wrote on stderr; an error
    /// that says how it ended and its last line where it failed.
    fn wait_output(&mut self) -> Result<String> {
        let status = self.child.wait().context("waiting for ffmpeg")?;
        let said = self
            .said
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_default();
        if !status.success() {
            anyhow::bail!("ffmpeg failed ({status}): {}", last_line(&said));
        }
        Ok(said)
    }

    fn finish(mut self) -> Result<()> {
        // Closing its input ends ffmpeg's stream.
        self.stdin = None;
        let pending = self.pending.take().context("a clip finished twice")?;
        let said = self.wait_output().with_context(|| pending.writing())?;
        let written = std::fs::metadata(pending.temp_path()).map_or(0, |m| m.len());
        if written == 0 {
            anyhow::bail!(
                "{}: ffmpeg exited as if it had, but wrote nothing{}",
                pending.writing(),
                match last_line(&said).as_str() {
                    "" => String::new(),
                    l => format!(" (it said: {l})"),
                }
            );
        }
        pending.commit()
    }
}

/// The last line a program said, cut to one short line.
fn last_line(said: &str) -> String {
    const LONGEST: usize = 300;
    let line = said
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .trim();
    let n = line.chars().count();
    // Cut as every long echoed text is, saying how long it was.
    if n > LONGEST {
        crate::scene::source::cut(line, LONGEST, n)
    } else {
        line.to_string()
    }
}

impl Drop for VideoClip {
    /// A clip dropped unfinished stops its ffmpeg (its file is discarded
    /// with the pending one).
    fn drop(&mut self) {
        if self.stdin.take().is_some() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
        if let Some(h) = self.said.take() {
            let _ = h.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_line_is_cut_as_echoed_text_is() {
        assert_eq!(last_line("one\n  two  \n\n"), "two");
        let long = "x".repeat(1000);
        let l = last_line(&format!("first\n{long}\n"));
        assert!(l.ends_with("... (1000 characters)"), "{l}");
        assert_eq!(l.chars().count(), 300 + "... (1000 characters)".len());
    }

    #[test]
    fn formats_come_from_the_extension() {
        assert_eq!(Format::of(Path::new("a/orbit.GIF")).unwrap(), Format::Gif);
        assert_eq!(Format::of(Path::new("x.webm")).unwrap(), Format::Webm);
        let err = format!("{:#}", Format::of(Path::new("x.avi")).unwrap_err());
        assert!(
            err.contains("-o") && err.contains(".avi") && err.contains(".gif"),
            "{err}"
        );
        assert_eq!(Format::of(Path::new("noext")).unwrap(), Format::Png);
    }

    /// A smooth dark gradient (the glow's kind) beside colourful noise that
    /// claims much of the palette: the quantised gradient keeps its local
    /// means (8x8 blocks) within a level, and the palette is NeuQuant's of
    /// every pixel at this size. (Nearest-colour mapping measured about
    /// the same here, 0.51 against 0.49: diffusion's gain is in the look
    /// of the steps, which this does not measure.)
    #[test]
    fn a_gradient_dithers_rather_than_bands() {
        // The right half a dark gradient, the left colourful noise that
        // claims most of the palette (as a scene's lit shapes do).
        let (w, h) = (256usize, 64usize);
        let mut rgba = Vec::with_capacity(w * h * 4);
        let mut seed = 12345u32;
        for y in 0..h {
            for x in 0..w {
                if x < w / 2 {
                    for _ in 0..3 {
                        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                        rgba.push((seed >> 24) as u8);
                    }
                } else {
                    let v = (x - w / 2) as f32 / (w / 2) as f32;
                    rgba.extend_from_slice(&[
                        (v * 40.0) as u8,
                        (v * 30.0 + y as f32 * 0.1) as u8,
                        (v * 110.0) as u8,
                    ]);
                }
                rgba.push(255);
            }
        }
        let (palette, dithered) = quantize(&rgba, w, h);
        assert_eq!(dithered.len(), w * h);
        let nq = color_quant::NeuQuant::new(1, 256, &rgba);
        assert_eq!(nq.color_map_rgb(), palette);
        // The mean over the gradient's 8x8 blocks and channels of how far
        // each block's mean colour moved.
        let block_error = |idx: &[u8]| {
            let mut sum = 0f32;
            for by in 0..h / 8 {
                for bx in w / 16..w / 8 {
                    for c in 0..3 {
                        let (mut a, mut b) = (0f32, 0f32);
                        for y in by * 8..by * 8 + 8 {
                            for x in bx * 8..bx * 8 + 8 {
                                a += f32::from(rgba[(y * w + x) * 4 + c]);
                                b += f32::from(palette[usize::from(idx[y * w + x]) * 3 + c]);
                            }
                        }
                        sum += (a - b).abs() / 64.0;
                    }
                }
            }
            sum / ((w / 16) * (h / 8) * 3) as f32
        };
        let d = block_error(&dithered);
        assert!(d < 1.0, "the gradient's blocks moved by {d} levels");
    }
}
