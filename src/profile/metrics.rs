//! The error a render leaves against a reference render of the same scene.

use serde::Serialize;

use crate::render::Frame;

#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct ErrorMetrics {
    /// Peak signal-to-noise ratio over RGB, in dB (infinite when identical).
    pub psnr_db: f64,
    /// Mean per-pixel difference, the mean over RGB, in levels of 255.
    pub mean_error: f64,
    /// The largest per-pixel difference, likewise.
    pub max_error: f64,
    /// Share of pixels that hit in one render and missed in the other.
    pub hit_miss: f64,
    /// Mean difference in distance along the centre ray, over the pixels
    /// both renders hit (scene units).
    pub depth_error: f64,
}

/// Compares two frames of the same size; depth needs both instrumented.
pub fn compare(test: &Frame, reference: &Frame) -> ErrorMetrics {
    assert_eq!(
        (test.width, test.height),
        (reference.width, reference.height)
    );
    let mut sq = 0.0f64;
    let mut sum = 0.0f64;
    let mut max = 0.0f64;
    let pixels = (test.width * test.height) as usize;
    for (a, b) in test.rgba.chunks(4).zip(reference.rgba.chunks(4)) {
        let mut px = 0.0;
        for k in 0..3 {
            let d = f64::from(a[k]) - f64::from(b[k]);
            sq += d * d;
            px += d.abs();
        }
        px /= 3.0;
        sum += px;
        max = max.max(px);
    }
    let mse = sq / (pixels as f64 * 3.0);
    let psnr_db = if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    };
    let (mut flips, mut both, mut depth_sum) = (0usize, 0usize, 0.0f64);
    if let (Some(da), Some(db)) = (&test.depth, &reference.depth) {
        for (a, b) in da.iter().zip(db) {
            match (*a >= 0.0, *b >= 0.0) {
                (true, true) => {
                    both += 1;
                    depth_sum += f64::from((a - b).abs());
                }
                (false, false) => {}
                _ => flips += 1,
            }
        }
    }
    ErrorMetrics {
        psnr_db,
        mean_error: sum / pixels as f64,
        max_error: max,
        hit_miss: flips as f64 / pixels as f64,
        depth_error: if both > 0 {
            depth_sum / both as f64
        } else {
            0.0
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(rgb: &[[u8; 3]], depth: &[f32]) -> Frame {
        Frame {
            width: rgb.len() as u32,
            height: 1,
            rgba: rgb.iter().flat_map(|c| [c[0], c[1], c[2], 255]).collect(),
            gpu_ms: None,
            passes: vec![],
            tally: Default::default(),
            evals: None,
            depth: Some(depth.to_vec()),
            aov: None,
        }
    }

    #[test]
    fn identical_frames_have_no_error() {
        let a = frame(&[[10, 20, 30], [0, 0, 0]], &[1.0, -1.0]);
        let m = compare(&a, &a);
        assert!(m.psnr_db.is_infinite());
        assert_eq!(
            (m.mean_error, m.max_error, m.hit_miss, m.depth_error),
            (0.0, 0.0, 0.0, 0.0)
        );
    }

    /// Found by cargo-mutants: the pixel count is width times height (the
    /// other tests' frames are one row), and with no pixel hit in both
    /// frames the depth error is 0, not 0 / 0.
    #[test]
    fn a_frame_of_several_rows_and_one_with_no_hits() {
        let mut a = frame(&[[0, 0, 0], [30, 0, 0], [0, 0, 0], [0, 0, 0]], &[-1.0; 4]);
        let mut b = frame(&[[0, 0, 0]; 4], &[-1.0; 4]);
        for f in [&mut a, &mut b] {
            f.width = 2;
            f.height = 2;
        }
        let m = compare(&a, &b);
        assert_eq!(m.mean_error, 2.5);
        assert!((m.psnr_db - 10.0 * (65025.0f64 / 75.0).log10()).abs() < 1e-9);
        assert_eq!((m.hit_miss, m.depth_error), (0.0, 0.0));
    }

    #[test]
    fn errors_are_measured_as_documented() {
        let a = frame(
            &[[0, 0, 0], [30, 0, 0], [0, 0, 0], [0, 0, 0]],
            &[1.0, 2.0, -1.0, 5.0],
        );
        let b = frame(
            &[[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]],
            &[1.5, 2.0, 3.0, -1.0],
        );
        let m = compare(&a, &b);
        // One pixel off by 30 in one channel: 10 per pixel, a mean of 2.5.
        assert_eq!(m.max_error, 10.0);
        assert_eq!(m.mean_error, 2.5);
        // MSE = 900 / 12 = 75.
        assert!((m.psnr_db - 10.0 * (65025.0f64 / 75.0).log10()).abs() < 1e-9);
        assert_eq!(m.hit_miss, 0.5);
        assert_eq!(m.depth_error, 0.25);
    }
}
