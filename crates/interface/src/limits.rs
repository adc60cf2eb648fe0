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
/// Top-level bounds a ray is cut to (`scene::regions::regions`); a scene
/// with more is marched plainly.
pub const MAX_BOUNDS: usize = 16;
pub const MAX_MENGER_ITERATIONS: u32 = 8;
pub const MAX_MANDELBULB_ITERATIONS: u32 = 64;
pub const MAX_BOUNCES: u32 = 8;
pub const MAX_AA_SAMPLES: u32 = 64;
pub const MAX_AO_SAMPLES: u32 = 32;
/// Motion blur's sharp frames per frame, and with anti-aliasing's samples
/// the most samples a pixel takes in all.
pub const MAX_BLUR_SAMPLES: u32 = 64;
pub const MAX_PIXEL_SAMPLES: u32 = 256;
/// Uniform slots (four floats each) for the tree's moving values: a
/// translation or a scale takes one, a rotation three.
pub const MAX_MOTION_SLOTS: usize = 64;
/// Uniform slots for the tables of the unions' loops over copies of one
/// shape (`scene::codegen::instance_groups`): a copy takes one, a group in
/// the marching frame three more. Room for every copy a scene of
/// `MAX_NODES` nodes can hold (1023, each a translation and its shape).
pub const MAX_INSTANCE_SLOTS: usize = 1032;
pub const MAX_REPEAT_LIMIT: u32 = 1000;
pub const MAX_POLAR_COUNT: u32 = 1024;
/// The most steps a ray (camera or shadow) may be given.
pub const MAX_STEPS: u32 = 100_000;
/// The Mandelbulb's powers, least and most.
pub const MANDELBULB_POWERS: (f32, f32) = (2.0, 16.0);
/// The most a deformation may divide its distance by: beyond, each step
/// is less than a thousandth of the way, and a hit is taken that many hit
/// epsilons short of the surface.
pub const MAX_STRETCH: f32 = 1000.0;
/// The viewer's largest window side: what Vulkan devices commonly make
/// images up to (`maxImageDimension2D`, 16384 on lavapipe and most GPUs),
/// and within X11's 16-bit sizes.
pub const MAX_WINDOW_SIDE: u32 = 16384;
/// The viewer's largest window, in pixels (its swapchain holds three).
pub const MAX_WINDOW_PIXELS: u64 = 1 << 26;
/// The largest frames `join` takes: a side, and pixels (a frame's size
/// is read from its header before it is decoded).
pub const MAX_JOIN_SIDE: u32 = 16384;
pub const MAX_JOIN_PIXELS: u64 = 1 << 26;
/// Frame rates of sequences and clips: a GIF holds a frame at most 655.35
/// s, and a frame every millisecond is more than any player shows.
pub const MIN_FPS: f64 = 0.01;
pub const MAX_FPS: f64 = 1000.0;
/// How far the scales around a node may together scale it, up or down
/// (`Scale` inside `Scale` multiplies).
pub const MAX_COMPOSED_SCALE: f32 = 1e30;
/// The largest component of a colour (materials, textures, background,
/// fog, glow, lights): far past any HDR colour, and far enough from
/// float's range that lighting sums of them cannot overflow.
pub const MAX_COLOR: f32 = 1e4;
/// The largest component of a light's colour times its intensity: with
/// `MAX_COLOR` surfaces, lighting coefficients and their multipliers (each
/// at most `MAX_COLOR` too) and `MAX_LIGHTS` lights, a lit colour stays
/// below about 1e22, far from float's 3.4e38.
pub const MAX_LIGHT: f32 = 1e9;
/// The largest scene file read.
pub const MAX_SCENE_BYTES: u64 = 4 << 20;
/// The largest `Glsl` file read.
pub const MAX_GLSL_BYTES: u64 = 1 << 20;
/// What a `Glsl` file may give the shader compiler, which recurses on the
/// expression tree (3000 terms in one sum overflowed its stack): brackets
/// nested at most this deep,
pub const MAX_GLSL_NESTING: usize = 64;
/// at most this many tokens in one statement (a sum of 2000 terms, or a
/// `const` array of the most elements written out),
pub const MAX_GLSL_STATEMENT_TOKENS: usize = 4096;
/// at most this many functions,
pub const MAX_GLSL_FUNCTIONS: usize = 256;
/// and arrays of at most this many elements (a size written as a number;
/// one written as a constant expression is the compiler's to refuse).
pub const MAX_GLSL_ARRAY: u64 = 1024;

/// A distance farther than any in a scene (`FAR` in the shaders, and in
/// the code generated for them): no surface, no stretch left, a child that
/// does not glow.
pub const FAR: f32 = 1e30;

/// The limits the shaders size arrays by, as `#define`s.
pub fn shader_defines() -> [(&'static str, String); 6] {
    [
        // `1e30` as GLSL writes it, so the constant folds as before.
        ("FAR", format!("{FAR:e}")),
        ("MAX_BOUNDS", MAX_BOUNDS.to_string()),
        ("MAX_ANCHORS", MAX_ANCHORS.to_string()),
        ("MAX_LIGHTS", MAX_LIGHTS.to_string()),
        ("MAX_MATERIALS", MAX_MATERIALS.to_string()),
        ("MAX_LEVEL_COLORS", MAX_LEVEL_COLORS.to_string()),
    ]
}
