//! What the viewer's frames took: the panel's statistics, and `--report`'s
//! frame times and resident memory, printed at exit.

use std::time::Instant;

use super::panel::Stats;
use super::Running;

/// What the frames took: the panel's statistics, `--report`'s timings and
/// memory, the last view.
pub(super) struct Record {
    pub(super) stats: Stats,
    /// Whether slow frames were said on stderr (once a run).
    pub(super) said_slow: bool,
    pub(super) last_instant: Instant,
    pub(super) frame: u64,
    pub(super) rss_after_warmup: Option<u64>,
    /// With `--report`: what each frame after the first few took.
    pub(super) timings: Vec<FrameTiming>,
    /// The view of the last frame drawn.
    pub(super) last_view: Option<crate::scene::motion::View>,
}

/// Milliseconds of one frame, for `--report`.
pub(super) struct FrameTiming {
    /// From this frame's start to the next's: what the frame rate counts.
    pub(super) interval: f64,
    pub(super) render: f64,
    pub(super) blit: Option<f64>,
    pub(super) direct: bool,
}

/// Resident memory of this process, in KiB (Linux).
pub(super) fn rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Frames after which resident memory counts as warmed up.
pub(super) const WARMUP_FRAMES: u64 = 300;
/// Frames left out of `--report`'s times (first compiles, window setup).
pub(super) const TIMING_SKIP: u64 = 30;

impl Record {
    /// Starts a frame: the time since the last one (for `--report`), and
    /// the time step, at most a quarter second.
    pub(super) fn tick(&mut self) -> f32 {
        let now = Instant::now();
        let interval = (now - self.last_instant).as_secs_f64();
        self.last_instant = now;
        if let Some(last) = self.timings.last_mut() {
            last.interval = interval * 1e3;
        }
        (interval as f32).min(0.25)
    }
}

/// `--report`: medians of the frame times after the first few, and
/// resident memory after warm-up and now.
pub(super) fn print(r: &Running) {
    fn median(mut v: Vec<f64>) -> Option<f64> {
        v.retain(|x| x.is_finite());
        v.sort_by(f64::total_cmp);
        (!v.is_empty()).then(|| v[v.len() / 2])
    }
    let show = |v: Option<f64>| v.map_or("-".into(), |ms| format!("{ms:.3} ms"));
    let t = &r.record.timings;
    let direct = t.iter().filter(|f| f.direct).count();
    let path = match direct {
        _ if t.is_empty() => "-",
        0 => "blit",
        n if n == t.len() => "direct",
        _ => "blit and direct",
    };
    println!(
        "frames: {} timed of {}, presented by {path}: median frame {}, render {} (wall), blit {} (GPU)",
        t.len(),
        r.record.frame,
        show(median(t.iter().map(|f| f.interval).collect())),
        show(median(t.iter().map(|f| f.render).collect())),
        show(median(t.iter().filter_map(|f| f.blit).collect())),
    );
    println!(
        "resident memory: {} KiB after {WARMUP_FRAMES} frames, {} KiB after {} frames",
        r.record
            .rss_after_warmup
            .map_or("-".into(), |v| v.to_string()),
        rss_kib().map_or("-".into(), |v| v.to_string()),
        r.record.frame
    );
    if let Some(flip) = r.error_view.as_ref().and_then(|e| e.last()) {
        println!("error view: FLIP {flip:.4} against the reference, on the last frame measured");
    }
    if let Some(v) = r.record.last_view {
        let [ex, ey, ez] = v.eye.to_array();
        let [fx, fy, fz] = v.forward.to_array();
        println!("camera: eye ({ex}, {ey}, {ez}), looking along ({fx}, {fy}, {fz})");
        // The same view as a scene file writes it, ready to paste.
        if let crate::scene::types::Camera::LookAt { eye, target, fov } = v.to_look_at() {
            let v3 = |p: [f32; 3]| format!("({}, {}, {})", p[0], p[1], p[2]);
            println!(
                "camera: LookAt(eye: {}, target: {}, fov: {fov}),",
                v3(eye),
                v3(target)
            );
        }
    }
}
