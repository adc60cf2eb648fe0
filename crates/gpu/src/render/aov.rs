//! What the compositing passes (`render --aov`, `aov.comp`) leave of a
//! frame, read back for the program to write (`marcher::aov`).

/// The compositing buffers of one frame, read back from the renderer: per
/// pixel, the albedo (rgb, a 1 or 0) and the normal with linear depth
/// (xyz, w; w -1 for a miss).
#[derive(Clone, Debug)]
pub struct Buffers {
    pub albedo: Vec<[f32; 4]>,
    pub geometry: Vec<[f32; 4]>,
}
