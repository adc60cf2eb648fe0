//! The blocks the host and the shaders share, each defined here once
//! (`shared_block!`): the uniform block every pass reads (`Params`, with
//! the structs it holds), the frame's counters (`Tally`) and the push
//! constants (`Push`). Their GLSL declarations are generated from these
//! (`glsl_params`, `glsl_tally`, `glsl_push`, included as
//! `<generated/*.glsl>`), and the offsets test compares every member's
//! offset in the compiled SPIR-V with these. Shared with `build.rs`.
//!
//! The layout is std140 without padding rules to remember: members are
//! grouped four 4-byte values to a 16-byte row (a vec3 and a scalar, or
//! four scalars), and structs are whole rows. Every optional value of a
//! scene file is resolved before it reaches here (`render::params`), so the
//! shaders read plain numbers.

use bytemuck::{Pod, Zeroable};

use crate::layout::Block;
pub use crate::limits::{
    MAX_ANCHORS, MAX_BOUNDS, MAX_INSTANCE_SLOTS, MAX_LEVEL_COLORS, MAX_LIGHTS, MAX_MATERIALS,
    MAX_MOTION_SLOTS,
};
use crate::shared_block;

shared_block! {
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct LightParams {
        /// A point light's position, or a directional light's direction of travel.
        pub position: [f32; 3],
        /// 1 for a directional light, 0 for a point light.
        pub directional: f32,
        /// Colour times intensity.
        pub color: [f32; 3],
        pub unused: f32,
    }
}

shared_block! {
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct MaterialParams {
        pub color: [f32; 3],
        pub emission: f32,
        /// A texture's second colour.
        pub second_color: [f32; 3],
        pub reflectivity: f32,
        /// Multipliers of the scene's lighting terms.
        pub ambient: f32,
        pub diffuse: f32,
        pub specular: f32,
        /// The material's, or the scene's where it gives none.
        pub shininess: f32,
        /// A texture's cell width.
        pub texture_scale: f32,
        /// 1 where the Glow effect gathers around it.
        pub glows: f32,
        /// How many of `levels` a fractal-level texture uses.
        pub level_count: f32,
        pub unused: f32,
        /// rgb: the colour of each fractal level.
        pub levels: [[f32; 4]; MAX_LEVEL_COLORS],
    }
}

shared_block! {
    /// A top-level region a ray is cut to (`scene::regions::Region`), in the
    /// marching frame. A box: `lo` and `hi` its corners, `lo.w` 0. A
    /// half-space `dot(p, n) <= offset`: `lo` = (n, 1), `hi.x` the offset,
    /// `hi.y` how much of it the nodes above the plane add (`grown`).
    /// `hi.w` 1 where a glowing material reaches it.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct BoundParams {
        pub lo: [f32; 4],
        pub hi: [f32; 4],
    }
}

shared_block! {
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Pod, Zeroable)]
    pub struct Params {
        /// The eye, in the frame the shaders march in: the origin in the
        /// robust march, which is camera-relative (`scene::frame`).
        pub eye: [f32; 3],
        /// tan(horizontal field of view / 2).
        pub tan_half_fov: f32,
        /// Unit vectors of the view.
        pub right: [f32; 3],
        /// Scene time in seconds.
        pub time: f32,
        pub up: [f32; 3],
        pub hit_epsilon: f32,
        pub forward: [f32; 3],
        /// The longest ray marched.
        pub max_distance: f32,
        /// The scene's lighting terms.
        pub ambient: f32,
        pub diffuse: f32,
        pub specular: f32,
        /// For shapes without a material.
        pub shininess: f32,
        pub glow_color: [f32; 3],
        pub glow_intensity: f32,
        pub background: [f32; 3],
        pub glow_radius: f32,
        /// The normal estimator's offset (the hit epsilon where not given).
        pub normal_epsilon: f32,
        /// Attenuation per unit of distance.
        pub attenuation: f32,
        /// Soft shadows' penumbra factor.
        pub shadow_k: f32,
        pub ao_distance: f32,
        pub ao_strength: f32,
        /// Hit epsilon per unit of pixel footprint (the relative epsilon).
        pub footprint_epsilon: f32,
        /// The shadow march's hit epsilon (the hit epsilon where not given).
        pub shadow_epsilon: f32,
        pub max_steps: u32,
        pub shadow_steps: u32,
        /// The size of what is dispatched (the renderer's, which it writes
        /// in itself).
        pub width: u32,
        pub height: u32,
        pub unused: u32,
        /// Where the dispatched pixels sit in the whole image, and the whole
        /// image's size, which the camera's rays span: a tile of a poster
        /// (`tile`); the renderer makes it the dispatch when the size is 0.
        pub origin_x: u32,
        pub origin_y: u32,
        pub image_width: u32,
        pub image_height: u32,
        /// What the fog fades toward (the background where the scene gives no
        /// colour), and its density per unit of distance along the camera ray.
        pub fog_color: [f32; 3],
        pub fog_density: f32,
        /// The sky (the Sky effect): its colours overhead, at the horizon and
        /// below; the cosine of the sun disc's angular radius, its halo's
        /// strength, and which light is the sun (-1: none).
        pub sky_zenith: [f32; 3],
        pub sun_cos: f32,
        pub sky_horizon: [f32; 3],
        pub sun_glow: f32,
        pub sky_ground: [f32; 3],
        pub sun_light: f32,
        /// The lens (DepthOfField): its radius, and the distance along the
        /// view to the plane in focus.
        pub lens_radius: f32,
        pub focus_distance: f32,
        pub unused_lens: [f32; 2],
        /// The marching frame's origin in the world (rounded to f32).
        pub anchor: [f32; 3],
        /// The largest offset's largest coordinate: a point carries float32's
        /// error at |p| plus this (`scene::frame::Frame::reach`).
        pub anchor_reach: f32,
        pub lights: [LightParams; MAX_LIGHTS],
        pub materials: [MaterialParams; MAX_MATERIALS],
        /// xyz: each anchoring node's offset (`scene::frame::Anchor::offset`),
        /// computed in f64.
        pub anchors: [[f32; 4]; MAX_ANCHORS],
        pub bounds: [BoundParams; MAX_BOUNDS],
        /// The tree's moving values at the frame's time, a node's in its
        /// slots (`scene::motion::slot_values`).
        pub motion: [[f32; 4]; MAX_MOTION_SLOTS],
        /// The unions' tables of copies of one shape
        /// (`scene::codegen::instance_values`).
        pub instances: [[f32; 4]; MAX_INSTANCE_SLOTS],
    }
}

impl Default for Params {
    /// Every member zero (past 32 members an array has no derived default).
    fn default() -> Self {
        Zeroable::zeroed()
    }
}

impl Params {
    pub fn as_bytes(&self) -> &[u8] {
        bytemuck::bytes_of(self)
    }

    /// The same block for the pixels from `origin` of an image of `size`:
    /// every pixel's rays are the ones it has in the whole image.
    pub fn tile(mut self, origin: [u32; 2], size: [u32; 2]) -> Self {
        [self.origin_x, self.origin_y] = origin;
        [self.image_width, self.image_height] = size;
        self
    }
}

shared_block! {
/// What a frame counts as it renders (the pixels' first sample): rays
/// that ran out of steps, and pixels whose colour came out NaN or
/// infinite. A ray that runs out of steps next to a surface (within two
/// pixel widths) is shaded as a hit; the others are shown as misses.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct Tally {
    /// Rays out of steps far from any surface: shown as background.
    pub exhausted_misses: u32,
    /// Rays out of steps next to a surface: shaded as hits.
    pub exhausted_hits: u32,
    pub nonfinite_pixels: u32,
    /// Evaluations of a `Glsl` node that returned NaN or infinity (taken
    /// as no surface there).
    pub nonfinite_distances: u32,
    /// Pixels with a shadow ray out of steps before its light (blocked
    /// next to geometry, lit otherwise).
    pub exhausted_shadows: u32,
    /// Hit pixels whose normal turns by more than 10 degrees, and whose
    /// gradient grows by a third, with taps ten times closer: taps that
    /// straddle a feature thinner than they are apart. Counted only by an
    /// instrumented renderer (`check`, `profile`), 0 otherwise.
    pub unstable_normals: u32,
    /// Rays that hit where they started: the eye inside a solid, or within
    /// the hit epsilon of a surface (an epsilon larger than the scene).
    pub hits_at_start: u32,
}
}

/// The share of pixels (in percent) rays out of steps and shown as
/// background must pass to be warned of after a render: a hole in a
/// picture shows, so the bar is low.
pub const WARN_MISSES_SHARE: f64 = 0.01;

/// The share (in percent) rays out of steps and shaded as hits, or shadow
/// rays out of steps and guessed, must pass to be warned of: each such
/// guess is right nearly always, so few are noise.
pub const WARN_SHARE: f64 = 1.0;

impl Tally {
    /// The frame's warnings, one line each, for `pixels` pixels (empty when
    /// the frame can be trusted on these counts).
    pub fn warnings(&self, pixels: u64) -> Vec<String> {
        let share = |n: u32| 100.0 * f64::from(n) / pixels.max(1) as f64;
        let mut v = Vec::new();
        let out = self.exhausted_misses + self.exhausted_hits;
        // Where it shows: rays shown as background past a pixel in ten
        // thousand (holes), rays shaded as hits (within two pixels of the
        // surface: a shade a little off) or shadow rays guessed past
        // `WARN_SHARE`. Fewer are counted in `profile` and `check`.
        let shows = share(self.exhausted_misses) > WARN_MISSES_SHARE
            || share(self.exhausted_hits) > WARN_SHARE;
        if out > 0 && shows {
            v.push(format!(
                "{out} {} ({:.2}% of pixels) ran out of steps before reaching a surface or their \
                 length: {} next to a surface were shaded as hits, {} shown as background; more \
                 `march.max_steps` (or a larger hit epsilon) would settle them",
                if out == 1 { "ray" } else { "rays" },
                share(out),
                self.exhausted_hits,
                self.exhausted_misses
            ));
        }
        if u64::from(self.hits_at_start) * 2 > pixels {
            v.push(format!(
                "{} rays ({:.2}% of pixels) hit where they started: the eye is inside a solid, or \
                 within the hit epsilon of a surface (an epsilon larger than the scene's \
                 features makes every ray hit at once)",
                self.hits_at_start,
                share(self.hits_at_start)
            ));
        }
        if share(self.exhausted_shadows) > WARN_SHARE {
            v.push(format!(
                "{} {} ({:.2}%) had a shadow ray run out of steps before its light (blocked \
                 next to geometry, lit otherwise); more `march.shadow_steps` would settle them",
                self.exhausted_shadows,
                if self.exhausted_shadows == 1 {
                    "pixel"
                } else {
                    "pixels"
                },
                share(self.exhausted_shadows)
            ));
        }
        if self.nonfinite_distances > 0 {
            v.push(format!(
                "a Glsl node returned NaN or infinity at {} evaluations (taken as no surface \
                 there); its distance function is not defined everywhere",
                self.nonfinite_distances
            ));
        }
        if self.nonfinite_pixels > 0 {
            v.push(format!(
                "{} {} ({:.2}%) came out NaN or infinite (transparent in the PNG)",
                self.nonfinite_pixels,
                if self.nonfinite_pixels == 1 {
                    "pixel"
                } else {
                    "pixels"
                },
                share(self.nonfinite_pixels)
            ));
        }
        v
    }

    /// The sum of two frames' counts.
    pub fn add(&mut self, other: &Tally) {
        let theirs: &[u32] = bytemuck::cast_slice(std::slice::from_ref(other));
        let ours: &mut [u32] = bytemuck::cast_slice_mut(std::slice::from_mut(self));
        for (a, b) in ours.iter_mut().zip(theirs) {
            *a += b;
        }
    }
}

shared_block! {
    /// The push constants of every pass's dispatch (`PC` in the shaders).
    /// Lavapipe runs every line of a shader for every 8 pixels, whichever
    /// way its branches go, so tiles no ray of which can meet the scene are
    /// not dispatched to the passes at all: each dispatch covers a stretch
    /// of the tile list (`render::tiles`), one workgroup a tile.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
    pub struct Push {
        /// The anti-aliasing sample.
        pub sample_index: u32,
        /// The first of the tiles this dispatch covers.
        pub tile_first: u32,
        /// How many.
        pub tile_count: u32,
    }
}

/// The include names of the generated declarations (`shader_compile`
/// answers each with its text).
pub const GLSL_PARAMS: &str = "generated/params.glsl";
pub const GLSL_TALLY: &str = "generated/tally.glsl";
pub const GLSL_PUSH: &str = "generated/push.glsl";

/// The uniform block and the structs in it, `P` in the shaders.
pub fn glsl_params() -> String {
    let mut s = String::from("// Generated from marcher-interface's blocks.rs.\n");
    for nested in [
        LightParams::glsl_struct(),
        MaterialParams::glsl_struct(),
        BoundParams::glsl_struct(),
    ] {
        s.push_str(&nested);
    }
    s.push_str(&format!(
        "layout(std140, set = 0, binding = {}) uniform Params {{\n{}}} P;\n",
        crate::bindings::Binding::Params.index(),
        Params::glsl_members()
    ));
    s
}

/// The counters, `tally[TALLY_NAME]` in the shaders (each a `uint`; the
/// `TALLY_*` indices are `tally_defines`).
pub fn glsl_tally() -> String {
    format!(
        "// Generated from marcher-interface's blocks.rs.\n\
         layout(std430, set = 0, binding = {}) buffer Tally {{ uint tally[{}]; }};\n",
        crate::bindings::Binding::Tally.index(),
        Tally::members().len()
    )
}

/// The push constants, `PC` in the shaders.
pub fn glsl_push() -> String {
    format!(
        "// Generated from marcher-interface's blocks.rs.\n\
         layout(push_constant) uniform Push {{\n{}}} PC;\n",
        Push::glsl_members()
    )
}

/// `TALLY_EXHAUSTED_MISSES` and the like: each counter's index, as
/// `#define`s for every compile.
pub fn tally_defines() -> Vec<(String, String)> {
    Tally::members()
        .iter()
        .map(|m| {
            debug_assert_eq!(m.size, 4, "a counter is one uint");
            (
                format!("TALLY_{}", m.name.to_uppercase()),
                (m.offset / 4).to_string(),
            )
        })
        .collect()
}

/// The tally's size in bytes.
pub const TALLY_BYTES: u64 = std::mem::size_of::<Tally>() as u64;

/// The push constants' size in bytes.
pub const PUSH_BYTES: u32 = std::mem::size_of::<Push>() as u32;

#[cfg(test)]
mod tests {
    use super::*;

    /// Each count the frame can be untrustworthy by has its line.
    #[test]
    fn every_count_is_warned_of() {
        let t = Tally {
            nonfinite_pixels: 3,
            ..Tally::default()
        };
        let w = t.warnings(100);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("3 pixels (3.00%) came out NaN or infinite"),
            "{w:?}"
        );
        let t = Tally {
            exhausted_misses: 1,
            exhausted_hits: 1,
            exhausted_shadows: 5,
            nonfinite_distances: 2,
            hits_at_start: 60,
            ..Tally::default()
        };
        assert_eq!(t.warnings(100).len(), 4, "{:?}", t.warnings(100));
        assert!(Tally::default().warnings(100).is_empty());
        // Below the bars, said in `profile` and `check` only: one hole in
        // 20000 pixels, 1% of them shaded as hits or with a guessed shadow.
        let few = Tally {
            exhausted_misses: 2,
            exhausted_hits: 200,
            exhausted_shadows: 200,
            ..Tally::default()
        };
        assert!(
            few.warnings(20_000).is_empty(),
            "{:?}",
            few.warnings(20_000)
        );
        let holes = Tally {
            exhausted_misses: 3,
            ..few
        };
        assert_eq!(holes.warnings(20_000).len(), 1);
        let shadows = Tally {
            exhausted_shadows: 201,
            ..few
        };
        assert_eq!(shadows.warnings(20_000).len(), 1);
    }

    #[test]
    fn every_counter_is_one_word_in_order() {
        let m = Tally::members();
        for (i, c) in m.iter().enumerate() {
            assert_eq!((c.offset, c.size), (4 * i, 4), "{}", c.name);
        }
        assert_eq!(TALLY_BYTES as usize, 4 * m.len());
        let defines = tally_defines();
        assert!(defines.contains(&("TALLY_NONFINITE_DISTANCES".into(), "3".into())));
    }

    #[test]
    fn tallies_add_counter_by_counter() {
        let mut a = Tally {
            exhausted_misses: 1,
            hits_at_start: 2,
            ..Tally::default()
        };
        let b = Tally {
            exhausted_misses: 10,
            unstable_normals: 5,
            ..Tally::default()
        };
        a.add(&b);
        assert_eq!(
            (a.exhausted_misses, a.unstable_normals, a.hits_at_start),
            (11, 5, 2)
        );
    }

    #[test]
    fn the_generated_block_names_every_member() {
        let glsl = glsl_params();
        for m in Params::members() {
            assert!(
                glsl.contains(&format!("    {};", m.declaration)),
                "{}",
                m.name
            );
        }
        assert!(glsl.contains("struct LightParams {"));
        assert!(glsl_push().contains("uint tile_count;"));
    }
}
