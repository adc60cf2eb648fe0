//! The error a render leaves against a reference render of the same scene.

use serde::Serialize;

use crate::render::Frame;

#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct ErrorMetrics {
    /// The mean of NVIDIA's FLIP (LDR-FLIP) over the picture, 0 for equal
    /// pictures, 1 at most: the perceptual error, at `PIXELS_PER_DEGREE`.
    pub flip: f64,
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

/// The viewing condition FLIP assumes: 67 pixels per degree of visual
/// angle, a 0.7 m distance from a 0.7 m wide 4K monitor (FLIP's default).
pub const PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;

/// FLIP's per-pixel error map of `test` against `reference` (row-major,
/// each 0 to 1), and its mean.
pub fn flip_map(test: &Frame, reference: &Frame) -> (Vec<f32>, f64) {
    let rgb =
        |f: &Frame| -> Vec<u8> { f.rgba.chunks(4).flat_map(|c| [c[0], c[1], c[2]]).collect() };
    let (w, h) = (test.width, test.height);
    let map = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(w, h, &rgb(reference)),
        nv_flip::FlipImageRgb8::with_data(w, h, &rgb(test)),
        PIXELS_PER_DEGREE,
    );
    let mean = nv_flip::FlipPool::from_image(&map).mean();
    (map.to_vec(), f64::from(mean))
}

/// The FLIP map coloured as FLIP shows it (magma: black for none, through
/// purple and orange, to pale yellow for the most), as RGBA.
pub fn heatmap(map: &[f32], width: u32, height: u32) -> Vec<u8> {
    let coloured = nv_flip::FlipImageFloat::with_data(width, height, map)
        .apply_color_lut(&nv_flip::magma_lut());
    coloured
        .to_vec()
        .chunks(3)
        .flat_map(|c| [c[0], c[1], c[2], 255])
        .collect()
}

/// Compares two frames of the same size; depth needs both instrumented.
pub fn compare(test: &Frame, reference: &Frame) -> ErrorMetrics {
    compare_with_map(test, reference).0
}

/// `compare`, and FLIP's per-pixel map.
pub fn compare_with_map(test: &Frame, reference: &Frame) -> (ErrorMetrics, Vec<f32>) {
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
    let (map, flip) = if test.rgba == reference.rgba {
        // Equal pictures: FLIP's filters would give 0 too, at a cost.
        (vec![0.0; pixels], 0.0)
    } else {
        flip_map(test, reference)
    };
    let metrics = ErrorMetrics {
        flip,
        psnr_db,
        mean_error: sum / pixels as f64,
        max_error: max,
        hit_miss: flips as f64 / pixels as f64,
        depth_error: if both > 0 {
            depth_sum / both as f64
        } else {
            0.0
        },
    };
    (metrics, map)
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

    /// A 32x32 grey frame with a white square of side `side` in a corner.
    fn square(side: u32) -> Frame {
        let mut f = frame(&vec![[100, 100, 100]; 32 * 32], &[1.0; 32 * 32]);
        (f.width, f.height) = (32, 32);
        for y in 0..side {
            for x in 0..side {
                let i = 4 * (y * 32 + x) as usize;
                f.rgba[i..i + 3].copy_from_slice(&[255, 255, 255]);
            }
        }
        f
    }

    /// FLIP itself (not the shortcut `compare` takes for equal pictures)
    /// gives 0 for equal ones, and more for a larger difference; the map
    /// is where the difference is.
    #[test]
    fn flip_is_zero_for_equal_pictures_and_grows_with_the_difference() {
        let (map, mean) = flip_map(&square(0), &square(0));
        assert_eq!(mean, 0.0);
        assert!(map.iter().all(|v| *v == 0.0));
        let (map, small) = flip_map(&square(4), &square(0));
        let (_, large) = flip_map(&square(12), &square(0));
        assert!(
            0.0 < small && small < large && large <= 1.0,
            "{small} {large}"
        );
        assert!(
            map[0] > 0.3 && map[31 * 32 + 31] == 0.0,
            "{} {}",
            map[0],
            map[1023]
        );
        assert_eq!(compare(&square(4), &square(0)).flip, small);
        let coloured = heatmap(&map, 32, 32);
        assert_eq!(coloured.len(), 32 * 32 * 4);
        // Magma: black where there is no error, bright where there is.
        assert!(coloured[4 * 1023..4 * 1023 + 3].iter().all(|c| *c < 10));
        assert!(coloured[0..3].iter().map(|c| u32::from(*c)).sum::<u32>() > 200);
    }

    #[test]
    fn identical_frames_have_no_error() {
        let a = frame(&[[10, 20, 30], [0, 0, 0]], &[1.0, -1.0]);
        let m = compare(&a, &a);
        assert!(m.psnr_db.is_infinite());
        assert_eq!(
            (m.flip, m.mean_error, m.max_error, m.hit_miss, m.depth_error),
            (0.0, 0.0, 0.0, 0.0, 0.0)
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
