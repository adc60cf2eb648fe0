//! The frame's descriptor set, binding by binding: one table that the
//! renderer builds the set from and the shaders address through
//! `#define BINDING_GBUFFER 3` and the like (`shader_compile` defines them
//! for every compile, at build time and at run time), so no binding number
//! is written twice. Shared with `build.rs`, so it depends on nothing.

/// What a binding holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The output image the composite pass writes.
    StorageImage,
    /// The uniform block (`blocks::Params`).
    Uniform,
    /// A buffer of `bytes` per pixel.
    PerPixel { bytes: u64 },
    /// A few counters the shaders add to and the host reads back after
    /// every frame (`blocks::Tally`).
    Tally,
    /// The frame's workgroup tiles, which the host writes before every
    /// frame (`render::tiles`): one word each.
    Tiles,
}

/// The bindings of set 0, in binding order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Binding {
    Output,
    Params,
    /// Distance evaluations per pixel, summed over passes (instrumented
    /// renderers only).
    Counts,
    /// One vec4 a pixel: the octahedral normal, the glow, the distance.
    GBuffer,
    Occlusion,
    /// The colour seen in the mirror direction, and how much shows.
    Reflected,
    /// The sum of the anti-aliasing samples so far.
    Accum,
    /// Distance along each pixel's centre ray (instrumented renderers only).
    Depth,
    /// What a frame counts that makes its picture less than trustworthy:
    /// exhausted rays, non-finite pixels.
    Tally,
    /// The centre sample's base colour (rgb; a: 1 for a hit, 0 for a
    /// miss), for compositing (`--aov`).
    Albedo,
    /// The centre sample's world-space normal (xyz) and linear depth along
    /// the view (w; -1 for a miss), for compositing.
    Geometry,
    /// Each workgroup tile a pass is dispatched over, as its x | y << 16
    /// in tiles (`render::tiles`): those whose rays can meet the scene's
    /// regions first, then the others.
    Tiles,
}

impl Binding {
    pub const ALL: [Binding; 12] = [
        Binding::Output,
        Binding::Params,
        Binding::Counts,
        Binding::GBuffer,
        Binding::Occlusion,
        Binding::Reflected,
        Binding::Accum,
        Binding::Depth,
        Binding::Tally,
        Binding::Albedo,
        Binding::Geometry,
        Binding::Tiles,
    ];

    /// The binding number.
    pub fn index(self) -> u32 {
        Binding::ALL
            .iter()
            .position(|b| *b == self)
            .expect("every binding is in ALL") as u32
    }

    pub fn kind(self) -> Kind {
        kind_of(self)
    }

    /// The name the shaders know its number by.
    pub fn define(self) -> &'static str {
        match self {
            Binding::Output => "BINDING_OUTPUT",
            Binding::Params => "BINDING_PARAMS",
            Binding::Counts => "BINDING_COUNTS",
            Binding::GBuffer => "BINDING_GBUFFER",
            Binding::Occlusion => "BINDING_OCCLUSION",
            Binding::Reflected => "BINDING_REFLECTED",
            Binding::Accum => "BINDING_ACCUM",
            Binding::Depth => "BINDING_DEPTH",
            Binding::Tally => "BINDING_TALLY",
            Binding::Albedo => "BINDING_ALBEDO",
            Binding::Geometry => "BINDING_GEOMETRY",
            Binding::Tiles => "BINDING_TILES",
        }
    }

    /// Its name in debug labels and messages.
    pub fn label(self) -> &'static str {
        match self {
            Binding::Output => "frame image",
            Binding::Params => "params",
            Binding::Counts => "evaluation counts",
            Binding::GBuffer => "g-buffer",
            Binding::Occlusion => "occlusion",
            Binding::Reflected => "reflected",
            Binding::Accum => "accumulation",
            Binding::Depth => "depth",
            Binding::Tally => "tally",
            Binding::Albedo => "albedo",
            Binding::Geometry => "geometry",
            Binding::Tiles => "tiles",
        }
    }

    /// Whether only an instrumented renderer fills it (counts, depth).
    pub fn instrumentation(self) -> bool {
        matches!(self, Binding::Counts | Binding::Depth)
    }

    /// Whether the host reads it back after a frame (where it is used).
    pub fn read_back(self) -> bool {
        self.instrumentation() || matches!(self, Binding::Albedo | Binding::Geometry)
    }
}

/// The GLSL block a per-pixel buffer is declared as (the output image is
/// declared in frame.glsl; the uniform block and the tally are generated
/// from their Rust structs, `blocks`).
const fn glsl_block(b: Binding) -> Option<&'static str> {
    match b {
        Binding::Output | Binding::Params | Binding::Tally => None,
        Binding::Counts => Some("buffer Counts { uint counts[]; }"),
        // xy: the surface normal, octahedrally encoded; z: the glow
        // gathered along the ray; w: the distance along it, -1 for a miss.
        Binding::GBuffer => Some("buffer GBuffer { vec4 gbuf[]; }"),
        Binding::Occlusion => Some("buffer Occlusion { float occlusion[]; }"),
        // rgb: the colour seen in the mirror direction; a: how much shows.
        Binding::Reflected => Some("buffer Reflected { vec4 reflected[]; }"),
        // rgb: the sum of the samples so far; a: 1 once one was not finite.
        Binding::Accum => Some("buffer Accum { vec4 accum[]; }"),
        Binding::Depth => Some("writeonly buffer Depth { float depth[]; }"),
        Binding::Albedo => Some("writeonly buffer Albedo { vec4 albedo[]; }"),
        Binding::Geometry => Some("writeonly buffer Geometry { vec4 geometry[]; }"),
        Binding::Tiles => Some("readonly buffer Tiles { uint tiles[]; }"),
    }
}

/// The include name of the generated declarations (`shader_compile`
/// answers it with `glsl_declarations`).
pub const GLSL_INCLUDE: &str = "generated/bindings.glsl";

/// The per-pixel buffers' declarations, one line each, for frame.glsl.
pub fn glsl_declarations() -> String {
    let mut s = String::from("// Generated from marcher-interface's bindings.rs.\n");
    for b in Binding::ALL {
        if let Some(block) = glsl_block(b) {
            s.push_str(&format!(
                "layout(std430, set = 0, binding = {}) {block};\n",
                b.index()
            ));
        }
    }
    s
}

/// The probe's set (`probe.comp`, `render::probe`): the uniform block at
/// `Binding::Params`, as in a frame's, and two buffers of its own.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProbeBinding {
    /// One vec4 a point: what the scene's functions give there.
    Results,
    /// The points, one vec4 each.
    Points,
}

impl ProbeBinding {
    pub const fn index(self) -> u32 {
        match self {
            ProbeBinding::Results => 0,
            ProbeBinding::Points => 2,
        }
    }
}

/// The binding numbers, as `#define`s for the shaders.
pub fn shader_defines() -> Vec<(&'static str, String)> {
    Binding::ALL
        .iter()
        .map(|b| (b.define(), b.index().to_string()))
        .chain([
            (
                "PROBE_BINDING_RESULTS",
                ProbeBinding::Results.index().to_string(),
            ),
            (
                "PROBE_BINDING_POINTS",
                ProbeBinding::Points.index().to_string(),
            ),
        ])
        .collect()
}

/// The most bytes a pixel has in any one per-pixel buffer (each is bound
/// whole, so this is what the device's largest storage buffer must hold).
pub const fn most_bytes_per_pixel() -> u64 {
    let mut most = 0;
    let mut i = 0;
    while i < Binding::ALL.len() {
        if let Kind::PerPixel { bytes } = kind_of(Binding::ALL[i]) {
            if bytes > most {
                most = bytes;
            }
        }
        i += 1;
    }
    most
}

const fn kind_of(b: Binding) -> Kind {
    match b {
        Binding::Output => Kind::StorageImage,
        Binding::Params => Kind::Uniform,
        Binding::Counts | Binding::Occlusion | Binding::Depth => Kind::PerPixel { bytes: 4 },
        Binding::GBuffer
        | Binding::Reflected
        | Binding::Accum
        | Binding::Albedo
        | Binding::Geometry => Kind::PerPixel { bytes: 16 },
        Binding::Tally => Kind::Tally,
        Binding::Tiles => Kind::Tiles,
    }
}
