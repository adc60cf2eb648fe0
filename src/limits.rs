//! Every limit on a scene, in one place. Those that size GPU arrays reach
//! the shaders as `#define`s (`shader_compile` passes them to every
//! compile, at build time and at run time), so GLSL never writes them.

/// More nodes than this would make a `map()` too slow to be useful and
/// too long to compile quickly.
pub const MAX_NODES: usize = 2048;
pub const MAX_DEPTH: usize = 64;
pub const MAX_LIGHTS: usize = 8;
pub const MAX_MATERIALS: usize = 16;
pub const MAX_LEVEL_COLORS: usize = 6;
/// Nodes that take the camera-relative point into their own frame through
/// an offset (`scene::frame`); past these, a node uses the world point.
pub const MAX_ANCHORS: usize = 32;
/// Top-level bounds a ray is cut to (`scene::bounds::regions`); a scene
/// with more is marched plainly.
pub const MAX_BOUNDS: usize = 16;
pub const MAX_MENGER_ITERATIONS: u32 = 8;
pub const MAX_MANDELBULB_ITERATIONS: u32 = 64;
pub const MAX_BOUNCES: u32 = 8;
pub const MAX_AA_SAMPLES: u32 = 64;
pub const MAX_AO_SAMPLES: u32 = 32;
pub const MAX_REPEAT_LIMIT: u32 = 1000;
pub const MAX_POLAR_COUNT: u32 = 1024;

/// The limits the shaders size arrays by, as `#define`s.
pub fn shader_defines() -> [(&'static str, String); 5] {
    [
        ("MAX_BOUNDS", MAX_BOUNDS.to_string()),
        ("MAX_ANCHORS", MAX_ANCHORS.to_string()),
        ("MAX_LIGHTS", MAX_LIGHTS.to_string()),
        ("MAX_MATERIALS", MAX_MATERIALS.to_string()),
        ("MAX_LEVEL_COLORS", MAX_LEVEL_COLORS.to_string()),
    ]
}
