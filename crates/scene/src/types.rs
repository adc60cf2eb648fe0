//! The scene file's types, read with serde from RON. Every field a user
//! writes is here; `docs/scenes.md` shows an example of each node. Ranges
//! are checked after parsing (`validate`), each error located at its node.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

pub type V3 = [f32; 3];

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Scene")]
pub struct SceneFile {
    #[serde(default)]
    pub camera: Camera,
    #[serde(default = "default_lights")]
    pub lights: Vec<Light>,
    #[serde(default, deserialize_with = "unique_materials")]
    pub materials: BTreeMap<String, Material>,
    #[serde(default)]
    pub effects: Vec<Effect>,
    #[serde(default)]
    pub lighting: Lighting,
    #[serde(default)]
    pub march: March,
    /// Colour of rays that hit nothing.
    #[serde(default)]
    pub background: V3,
    /// Named subtrees, used by `Ref("name")` anywhere in the tree (and in
    /// other definitions); expanded when the scene is loaded.
    #[serde(default, deserialize_with = "unique_defs")]
    pub defs: BTreeMap<String, Node>,
    pub root: Node,
    /// A debug view in place of the shaded picture (set by `--debug`, not
    /// by the file).
    #[serde(skip)]
    pub debug: Option<DebugView>,
    /// Whether frames also fill the compositing passes (set by `--aov`,
    /// not by the file).
    #[serde(skip)]
    pub aov: bool,
}

/// What a debug view shows in each pixel instead of its colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum DebugView {
    /// The primary ray's steps, as a heat ramp from none (black) through
    /// blue, green and yellow to the whole budget (white).
    Steps,
    /// Rays that ran out of steps: shown as background (red) or, next to a
    /// surface, shaded as hits (yellow); the rest in grey.
    Exhausted,
    /// The surface normal, its components mapped to RGB; black for a miss.
    Normals,
    /// Non-finite colours (magenta) and rays that met a non-finite
    /// distance (cyan); the rest in grey.
    Nan,
}

impl DebugView {
    /// Its number in the shaders' `DEBUG_VIEW` (0 is none).
    pub fn shader_value(self) -> u32 {
        match self {
            Self::Steps => 1,
            Self::Exhausted => 2,
            Self::Normals => 3,
            Self::Nan => 4,
        }
    }
}

fn default_lights() -> Vec<Light> {
    vec![Light::Point {
        position: Anim::Fixed([5.0, 10.0, 5.0]),
        color: [1.0; 3],
        intensity: 1.0,
    }]
}

// ---------------------------------------------------------------- camera

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum Camera {
    /// Circles the Y axis around `target` (the seed's camera).
    Orbit {
        #[serde(default)]
        target: V3,
        distance: f32,
        /// Radians below the horizontal.
        #[serde(default)]
        pitch: f32,
        /// Radians per second about Y.
        #[serde(default)]
        speed: f32,
        /// Angle about Y at t = 0 (0 puts the eye on +Z).
        #[serde(default)]
        phase: f32,
        #[serde(default = "default_fov")]
        fov: f32,
    },
    /// A fixed eye looking at a fixed point.
    LookAt {
        eye: V3,
        target: V3,
        #[serde(default = "default_fov")]
        fov: f32,
    },
    /// Eye and target interpolated between keys (Catmull-Rom).
    Path {
        keys: Vec<CameraKey>,
        #[serde(default = "default_fov")]
        fov: f32,
        /// Wrap around after the last key.
        #[serde(default)]
        looped: bool,
    },
}

impl Default for Camera {
    fn default() -> Self {
        Camera::Orbit {
            target: [0.0; 3],
            distance: 9.0,
            pitch: 0.5,
            speed: 0.5,
            phase: 0.0,
            fov: default_fov(),
        }
    }
}

/// Horizontal field of view in degrees.
fn default_fov() -> f32 {
    90.0
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraKey {
    pub time: f32,
    pub eye: V3,
    pub target: V3,
}

// ---------------------------------------------------------------- lights

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum Light {
    Point {
        position: Anim<V3>,
        #[serde(default = "white")]
        color: V3,
        #[serde(default = "one")]
        intensity: f32,
    },
    /// Light from infinitely far away, travelling along `direction`.
    Directional {
        direction: Anim<V3>,
        #[serde(default = "white")]
        color: V3,
        #[serde(default = "one")]
        intensity: f32,
    },
}

/// A number or a vector that a scene gives as it is (`1.5`, `(0, 1, 0)`)
/// or as a motion of one (`Swing(...)`, `Keyframes(...)`, ...): the one
/// vocabulary of what moves, for lights and the tree's transforms alike.
/// Where the shape of the code depends on it (a repetition's neighbours, a
/// twist's reach) a value may not move (`validate` says where).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(
    untagged,
    bound(
        deserialize = "T: Deserialize<'de> + Default",
        serialize = "T: Serialize"
    )
)]
pub enum Anim<T> {
    Fixed(T),
    Moving(Motion<T>),
}

impl<T: Copy> Anim<T> {
    /// The value where it does not move, or its value at time 0 (what
    /// needs only the tree's structure reads this; `SceneFile::at` gives
    /// the tree at a frame's time).
    pub fn value(&self) -> T
    where
        T: super::motion::Moves,
    {
        super::motion::at(self, 0.0)
    }

    /// Whether it changes with time.
    pub fn moves(&self) -> bool {
        match self {
            Anim::Fixed(_) | Anim::Moving(Motion::Static(_)) => false,
            Anim::Moving(_) => true,
        }
    }
}

impl<T> From<T> for Anim<T> {
    fn from(v: T) -> Self {
        Anim::Fixed(v)
    }
}

/// A value as a function of time (seconds).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(
    deny_unknown_fields,
    bound(
        deserialize = "T: Deserialize<'de> + Default",
        serialize = "T: Serialize"
    )
)]
pub enum Motion<T> {
    /// Where it does not move (a light's position may be written so).
    Static(T),
    /// A point circling the Y axis through `centre` at `radius`, `speed`
    /// radians per second, starting `phase` radians round (0 on +Z). Only
    /// points orbit.
    Orbit {
        centre: V3,
        radius: f32,
        speed: f32,
        #[serde(default)]
        phase: f32,
    },
    /// `centre + amplitude * sin(rate * t + phase)`: a pendulum's angle, the
    /// seed's light; a period of 2 pi / rate seconds.
    Swing {
        centre: T,
        amplitude: T,
        rate: f32,
        #[serde(default)]
        phase: f32,
    },
    /// Through `(time, value)` keys with increasing times: held at the
    /// first before it and at the last after it or, `looped`, repeated
    /// every (last - first) seconds (the last key should then equal the
    /// first, or the value jumps back; the load notes a jump).
    Keyframes {
        keys: Vec<(f32, T)>,
        #[serde(default)]
        looped: bool,
        #[serde(default)]
        interpolation: Interpolation,
    },
    /// `from + rate * t`: a steady spin (`degrees: Drift(rate: 90)`, a
    /// quarter turn a second) or a drift. It never comes back, so a scene
    /// with one has no loop.
    Drift {
        #[serde(default)]
        from: T,
        rate: T,
    },
}

/// How keyframes go from one key to the next.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
pub enum Interpolation {
    /// Straight, at a steady rate, turning at each key.
    #[default]
    Linear,
    /// A Catmull-Rom curve through the keys (as the camera's path): no
    /// corner at a key, and it may overshoot a key a little between them.
    Smooth,
}

/// A shape in a plane, for `Revolve` and `Extrude`: its distance in the
/// plane's two coordinates (x, y), exact for every one but `Round2D` of a
/// shape whose distance is a bound.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum Shape2D {
    Circle {
        radius: f32,
    },
    /// `size` is the half extent on each axis.
    Rect {
        size: [f32; 2],
    },
    /// A rectangle of half extents `size` with its corners rounded by
    /// `radius` (inside the size).
    RoundRect {
        size: [f32; 2],
        radius: f32,
    },
    /// The polygon through `points` (3 to 64, in order, closed).
    Polygon {
        points: Vec<[f32; 2]>,
    },
    Union2D(Vec<Shape2D>),
    /// The first minus all the others.
    Subtraction2D(Vec<Shape2D>),
    Intersection2D(Vec<Shape2D>),
    Translate2D {
        by: [f32; 2],
        of: Box<Shape2D>,
    },
    /// Grown by `radius`, its corners rounded.
    Round2D {
        radius: f32,
        of: Box<Shape2D>,
    },
    /// A band `thickness` wide about the outline.
    Onion2D {
        thickness: f32,
        of: Box<Shape2D>,
    },
}

// ---------------------------------------------------------------- materials

/// A map of names (materials, definitions) where a name written twice is
/// an error (as a field written twice is) rather than the last one
/// silently winning; `what` names its entries in the error.
fn unique_map<'de, D, V>(d: D, what: &'static str) -> Result<BTreeMap<String, V>, D::Error>
where
    D: serde::Deserializer<'de>,
    V: Deserialize<'de>,
{
    struct Unique<V>(&'static str, std::marker::PhantomData<V>);
    impl<'de, V: Deserialize<'de>> serde::de::Visitor<'de> for Unique<V> {
        type Value = BTreeMap<String, V>;

        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "a map of {} names to {}s", self.0, self.0)
        }

        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut map: A,
        ) -> Result<Self::Value, A::Error> {
            let mut out = BTreeMap::new();
            while let Some(name) = map.next_key::<String>()? {
                if out.contains_key(&name) {
                    return Err(serde::de::Error::custom(format!(
                        "the {} `{}` is defined twice",
                        self.0,
                        super::source::shown(&name)
                    )));
                }
                let v = map.next_value::<V>()?;
                out.insert(name, v);
            }
            Ok(out)
        }
    }
    d.deserialize_map(Unique(what, std::marker::PhantomData))
}

fn unique_materials<'de, D>(d: D) -> Result<BTreeMap<String, Material>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    unique_map(d, "material")
}

fn unique_defs<'de, D>(d: D) -> Result<BTreeMap<String, Node>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    unique_map(d, "definition")
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Material {
    #[serde(default = "white_anim")]
    pub color: Anim<V3>,
    /// Multipliers of the scene's lighting coefficients.
    #[serde(default = "one")]
    pub ambient: f32,
    #[serde(default = "one")]
    pub diffuse: f32,
    #[serde(default = "one")]
    pub specular: f32,
    /// Overrides the scene's shininess.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shininess: Option<f32>,
    /// Light the surface gives off by itself, as a share of its colour.
    #[serde(default = "zero_anim")]
    pub emission: Anim<f32>,
    /// Share of a reflected ray's colour (with the Reflections effect).
    #[serde(default)]
    pub reflectivity: f32,
    /// Whether the Glow effect gathers around surfaces of this material.
    #[serde(default)]
    pub glow: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub texture: Option<Texture>,
}

impl Material {
    /// A material of one colour and every other field as a file's default
    /// (what a `Color` node stands for).
    pub fn of_color(color: V3) -> Self {
        Material {
            color: Anim::Fixed(color),
            ambient: 1.0,
            diffuse: 1.0,
            specular: 1.0,
            shininess: None,
            emission: Anim::Fixed(0.0),
            reflectivity: 0.0,
            glow: false,
            texture: None,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum Texture {
    /// Alternates `color` and `other` in cubes of side `scale`.
    Checker {
        other: V3,
        #[serde(default = "one")]
        scale: f32,
        #[serde(default)]
        space: Space,
    },
    /// Alternates `color` and `other` in slabs of width `scale` across `axis`.
    Stripes {
        other: V3,
        #[serde(default = "one")]
        scale: f32,
        #[serde(default)]
        axis: Axis,
        #[serde(default)]
        space: Space,
    },
    /// Colour by the fractal iteration that carved the surface: `colors[0]`
    /// for the outer surface, `colors[k]` for level k (the seed's sponges).
    FractalLevel { colors: Vec<V3> },
    /// One of `colors` for each cell of the repetition above the material,
    /// by a hash of the cell's index (the material inside the repetition:
    /// `Repeat(of: Material(...))`); outside one, every copy the same colour
    /// (the load notes it).
    PerCell { colors: Vec<V3> },
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
pub enum Space {
    #[default]
    World,
    /// The frame of the node the material is applied to.
    Object,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
pub enum Axis {
    #[default]
    X,
    Y,
    Z,
}

impl Axis {
    pub fn index(self) -> usize {
        self as usize
    }
}

// ---------------------------------------------------------------- effects

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum Effect {
    Shadows(Shadows),
    Reflections {
        bounces: u32,
    },
    Glow {
        #[serde(default = "pink")]
        color: V3,
        #[serde(default = "one")]
        intensity: f32,
        radius: f32,
    },
    /// Exponential fall-off of ambient light with distance to the eye and of
    /// direct light with distance to the light.
    Attenuation {
        coefficient: f32,
    },
    /// Depth fog: a hit's colour goes toward `color` (the background where
    /// not given) as exp(-density * its distance along the camera ray),
    /// whatever lights it; a miss shows the fog as at the longest ray.
    Fog {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        color: Option<V3>,
        density: f32,
    },
    AmbientOcclusion {
        #[serde(default = "five")]
        samples: u32,
        /// How far along the normal the samples reach.
        #[serde(default = "half")]
        distance: f32,
        #[serde(default = "one")]
        strength: f32,
    },
    AntiAliasing {
        samples: u32,
    },
    /// A sky in place of the constant background: `horizon` at the
    /// horizon going to `zenith` overhead and to `ground` below, with the
    /// sun where the first directional light comes from (its colour): a
    /// disc `sun` degrees across and a halo of strength `glow` around it.
    /// Fog without a colour fades to the horizon's; reflections see it.
    Sky {
        zenith: V3,
        horizon: V3,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        ground: Option<V3>,
        #[serde(default = "sun_degrees")]
        sun: f32,
        #[serde(default = "sun_glow")]
        glow: f32,
    },
    /// A lens instead of a pinhole: each of `samples` rays per pixel (per
    /// anti-aliasing sample) starts at its own point of a disc of radius
    /// `aperture` across the view and goes through the point the pinhole's
    /// ray has at `focus` along the view, so the plane `focus` ahead is
    /// sharp and what is nearer or farther blurs.
    DepthOfField {
        aperture: f32,
        focus: f32,
        #[serde(default = "sixteen")]
        samples: u32,
    },
    /// What moves smeared over the time the shutter is open: `samples`
    /// sharp frames (every pass) at the middles of equal parts of the
    /// `shutter` seconds centred on the frame's time, averaged.
    MotionBlur {
        shutter: f32,
        samples: u32,
    },
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum Shadows {
    Hard,
    /// The classic penumbra estimate min(k d / t).
    Soft {
        k: f32,
    },
    /// Quilez's improved soft shadows (2018), fewer banding artefacts.
    Improved {
        k: f32,
    },
}

/// The kinds of effect, as the file names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "clap",
    derive(clap::ValueEnum),
    value(rename_all = "PascalCase")
)]
pub enum EffectKind {
    Shadows,
    Reflections,
    Glow,
    Attenuation,
    Fog,
    AmbientOcclusion,
    AntiAliasing,
    MotionBlur,
    Sky,
    DepthOfField,
}

impl EffectKind {
    /// The name the file writes.
    pub fn name(self) -> &'static str {
        match self {
            EffectKind::Shadows => "Shadows",
            EffectKind::Reflections => "Reflections",
            EffectKind::Glow => "Glow",
            EffectKind::Attenuation => "Attenuation",
            EffectKind::Fog => "Fog",
            EffectKind::AmbientOcclusion => "AmbientOcclusion",
            EffectKind::AntiAliasing => "AntiAliasing",
            EffectKind::MotionBlur => "MotionBlur",
            EffectKind::Sky => "Sky",
            EffectKind::DepthOfField => "DepthOfField",
        }
    }
}

impl Effect {
    pub fn kind(&self) -> EffectKind {
        match self {
            Effect::Shadows(_) => EffectKind::Shadows,
            Effect::Reflections { .. } => EffectKind::Reflections,
            Effect::Glow { .. } => EffectKind::Glow,
            Effect::Attenuation { .. } => EffectKind::Attenuation,
            Effect::Fog { .. } => EffectKind::Fog,
            Effect::AmbientOcclusion { .. } => EffectKind::AmbientOcclusion,
            Effect::AntiAliasing { .. } => EffectKind::AntiAliasing,
            Effect::MotionBlur { .. } => EffectKind::MotionBlur,
            Effect::Sky { .. } => EffectKind::Sky,
            Effect::DepthOfField { .. } => EffectKind::DepthOfField,
        }
    }
}

/// How shadows are marched, without their parameter: one numbering from
/// the scene file to the shaders' `SHADOW_MODE`, the sweep and the panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "clap",
    derive(clap::ValueEnum),
    value(rename_all = "PascalCase")
)]
pub enum ShadowMethod {
    Hard,
    Soft,
    Improved,
}

impl ShadowMethod {
    pub const ALL: [ShadowMethod; 3] = [
        ShadowMethod::Hard,
        ShadowMethod::Soft,
        ShadowMethod::Improved,
    ];

    /// The effect with this method and penumbra factor `k` (unused by Hard).
    pub fn with_k(self, k: f32) -> Shadows {
        match self {
            ShadowMethod::Hard => Shadows::Hard,
            ShadowMethod::Soft => Shadows::Soft { k },
            ShadowMethod::Improved => Shadows::Improved { k },
        }
    }

    /// `SHADOW_MODE` in the shaders (0 is no shadows).
    pub fn shader_mode(self) -> u32 {
        match self {
            ShadowMethod::Hard => 1,
            ShadowMethod::Soft => 2,
            ShadowMethod::Improved => 3,
        }
    }
}

impl Shadows {
    pub fn method(&self) -> ShadowMethod {
        match self {
            Shadows::Hard => ShadowMethod::Hard,
            Shadows::Soft { .. } => ShadowMethod::Soft,
            Shadows::Improved { .. } => ShadowMethod::Improved,
        }
    }

    /// The penumbra factor (None for hard shadows).
    pub fn k(&self) -> Option<f32> {
        match self {
            Shadows::Hard => None,
            Shadows::Soft { k } | Shadows::Improved { k } => Some(*k),
        }
    }
}

// ---------------------------------------------------------------- knobs

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Lighting {
    pub ambient: f32,
    pub diffuse: f32,
    pub specular: f32,
    pub shininess: f32,
}

impl Default for Lighting {
    fn default() -> Self {
        Self {
            ambient: 0.2,
            diffuse: 0.8,
            specular: 0.5,
            shininess: 16.0,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[cfg_attr(
    feature = "clap",
    derive(clap::ValueEnum),
    value(rename_all = "PascalCase")
)]
pub enum NormalEstimator {
    /// Three extra evaluations, one-sided.
    Forward,
    /// Six evaluations.
    Central,
    /// Four evaluations on a tetrahedron.
    #[default]
    Tetrahedral,
}

/// How the march finds its way.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[cfg_attr(
    feature = "clap",
    derive(clap::ValueEnum),
    value(rename_all = "PascalCase")
)]
pub enum Method {
    /// Plain sphere tracing, the seed's: every step at the distance, from
    /// the eye to the ray's length. The yardstick of `marcher bench`.
    Plain,
    /// The same steps, only where the scene can be: each ray (camera,
    /// reflection and shadow rays) is marched from where it first comes
    /// near the bounds of the scene's top-level shapes to where it leaves
    /// the last; a ray that meets none costs nothing.
    #[default]
    Fast,
    /// Fast, with over-relaxed camera and reflection steps (Keinert et al.
    /// 2014): fewer evaluations where distances fall slowly, more work in
    /// each step. On lavapipe the primary pass was slower with it on three
    /// of four scenes measured (docs/speed.md), so it is not the default;
    /// sweep `method` to see it on yours.
    Relaxed,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct March {
    pub method: Method,
    pub max_steps: u32,
    pub max_distance: f32,
    pub hit_epsilon: f32,
    pub normal: NormalEstimator,
    /// Offset of the normal estimate; the hit epsilon when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_epsilon: Option<f32>,
    /// A hit also when the distance is below this many pixel widths at the
    /// ray's distance (0: the absolute epsilon alone).
    pub relative_epsilon: f32,
    pub shadow_steps: u32,
    /// The shadow march's hit epsilon; the hit epsilon when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shadow_epsilon: Option<f32>,
    /// The safeguards that keep hard cases right (on by default): tolerances
    /// floored at the float spacing, rays out of steps next to a surface
    /// shaded as hits, repeated shapes that cross their cell evaluated in
    /// the neighbouring cells too, and a shadow march whose budget reaches
    /// the light. `false` is the naive march of the seed, kept to show (and
    /// test) what each safeguard is for.
    pub robust: bool,
}

impl Default for March {
    fn default() -> Self {
        Self {
            method: Method::default(),
            max_steps: 100,
            max_distance: 40.0,
            hit_epsilon: 0.001,
            normal: NormalEstimator::default(),
            normal_epsilon: None,
            relative_epsilon: 0.0,
            shadow_steps: 64,
            shadow_epsilon: None,
            robust: true,
        }
    }
}

// ---------------------------------------------------------------- nodes

/// The distance function tree.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum Node {
    // Primitives, centred on the origin unless they say otherwise.
    Sphere {
        radius: f32,
    },
    /// `size` is the half extent on each axis.
    Box {
        size: V3,
    },
    RoundBox {
        size: V3,
        radius: f32,
    },
    BoxFrame {
        size: V3,
        thickness: f32,
    },
    /// Solid on the side opposite `normal`, its surface `offset` along it.
    Plane {
        normal: V3,
        #[serde(default)]
        offset: f32,
    },
    /// In the XZ plane.
    Torus {
        major: f32,
        minor: f32,
    },
    /// A torus cut to the arc within `angle` degrees of +Y, either side.
    CappedTorus {
        major: f32,
        minor: f32,
        angle: f32,
    },
    /// Infinite, along Y.
    Cylinder {
        radius: f32,
    },
    /// Along Y, `height` is the half length.
    CappedCylinder {
        radius: f32,
        height: f32,
    },
    Capsule {
        a: V3,
        b: V3,
        radius: f32,
    },
    /// Along Y: `bottom` radius at -height, `top` radius at +height.
    Cone {
        bottom: f32,
        #[serde(default)]
        top: f32,
        height: f32,
    },
    Octahedron {
        size: f32,
    },
    /// Along Z: `radius` is the distance from the axis to a side.
    HexPrism {
        radius: f32,
        height: f32,
    },
    Ellipsoid {
        radii: V3,
    },
    /// Half size `size`, carved `iterations` times.
    Menger {
        size: f32,
        iterations: u32,
    },
    /// Power-`power` Mandelbulb of radius about 1.1.
    Mandelbulb {
        power: f32,
        iterations: u32,
    },
    /// A 2D profile (in the plane of x and y) turned about the Y axis, its
    /// x the distance from the axis less `offset`: columns, vases, rings
    /// (Quilez's revolution; exact where the profile's distance is).
    Revolve {
        #[serde(default)]
        offset: f32,
        of: Shape2D,
    },
    /// A 2D profile (in the plane of x and y) pulled along Z, `height` its
    /// half length: mouldings, lettering, gears (Quilez's extrusion; exact
    /// where the profile's distance is).
    Extrude {
        height: f32,
        of: Shape2D,
    },
    /// A distance function of the user's: the file defines
    /// `float sdf(vec3 p)`, whose Lipschitz constant is at most `lipschitz`.
    Glsl {
        file: PathBuf,
        lipschitz: f32,
    },
    /// The definition of this name in `defs`, in its place (replaced by a
    /// copy of it when the scene is loaded: no loaded tree holds one).
    Ref(String),

    // Combinations.
    Union(Vec<Node>),
    Intersection(Vec<Node>),
    /// The first minus all the others.
    Subtraction(Vec<Node>),
    SmoothUnion {
        radius: Anim<f32>,
        of: Vec<Node>,
    },
    SmoothIntersection {
        radius: Anim<f32>,
        of: Vec<Node>,
    },
    SmoothSubtraction {
        radius: Anim<f32>,
        of: Vec<Node>,
    },
    /// Grows the shape by `radius`, rounding its edges.
    Round {
        radius: f32,
        of: Box<Node>,
    },
    /// A shell of the given thickness around the surface.
    Onion {
        thickness: f32,
        of: Box<Node>,
    },
    /// `(1 - amount) * a + amount * b`, shapes and materials alike.
    Blend {
        amount: Anim<f32>,
        a: Box<Node>,
        b: Box<Node>,
    },

    // Transforms.
    Translate {
        by: Anim<V3>,
        of: Box<Node>,
    },
    Rotate {
        axis: V3,
        degrees: Anim<f32>,
        of: Box<Node>,
    },
    Scale {
        factor: Anim<f32>,
        of: Box<Node>,
    },
    /// A scale by a factor on each axis. A bound: the child's distance
    /// times the smallest factor (the most the stretch can bring a point
    /// nearer), exact only where the factors are equal.
    Stretch {
        by: Anim<V3>,
        of: Box<Node>,
    },

    // Deformations: distances that are bounds, divided by the most the
    // deformation can stretch a length (docs/scenes.md says by how much).
    /// The child twisted about the Y axis: the slice at height y turned by
    /// `rate` × y degrees, right-handed as `Rotate`. Needs a child with
    /// bounds (its reach from the axis sets the bound).
    Twist {
        rate: Anim<f32>,
        of: Box<Node>,
    },
    /// The child bent in the XY plane: the slice at x turned by `rate` × x
    /// degrees about the Z axis (right-handed), so a bar along X curls
    /// towards +Y at both ends for a positive rate. Needs a child with
    /// bounds, as `Twist`.
    Bend {
        rate: Anim<f32>,
        of: Box<Node>,
    },
    /// The child's surface moved out and in by up to `amount`, by a smooth
    /// value noise whose features are `scale` apart.
    Displace {
        amount: f32,
        scale: f32,
        of: Box<Node>,
    },

    // Domain operators.
    /// Copies every `period` on each axis with a non-zero period, forever.
    Repeat {
        period: V3,
        of: Box<Node>,
    },
    /// Copies at `period * k` for `k` in `-limit..=limit` on each axis.
    RepeatBounded {
        period: V3,
        limit: [u32; 3],
        of: Box<Node>,
    },
    /// Mirror symmetry across the planes through the origin normal to `axes`.
    Mirror {
        axes: Vec<Axis>,
        of: Box<Node>,
    },
    /// The child pulled apart at its centre by `by` (half lengths) on each
    /// axis, the gap filled with its cross-section: a sphere becomes a
    /// capsule or a rounded box (Quilez's elongation; exact outside).
    Elongate {
        by: V3,
        of: Box<Node>,
    },
    /// `count` copies around the Y axis.
    Polar {
        count: u32,
        /// The axis the copies turn about (Y by default): about Y the first
        /// copy's wedge is about +X, about X about +Y, about Z about +X.
        #[serde(default = "axis_y")]
        axis: Axis,
        of: Box<Node>,
    },
    /// The child scaled in each cell of the nearest repetition above it by
    /// a factor from `min` to `max`, by a hash of the cell's index (exact,
    /// as `Scale`): a forest of trees of different heights.
    CellScale {
        min: f32,
        max: f32,
        of: Box<Node>,
    },
    /// One of the shapes in each cell of the nearest repetition above it,
    /// chosen by a hash of the cell's index: variety in a repetition (a
    /// street of different houses). Outside a repetition, the first.
    Pick(Vec<Node>),

    /// Gives the shape below a named material.
    Material {
        name: String,
        of: Box<Node>,
    },
    /// A colour straight on a shape: a material of that colour and the
    /// scene's lighting (made into a material when the scene is loaded,
    /// one per colour, counted among the 16).
    Color {
        color: V3,
        of: Box<Node>,
    },
}

/// A node's children as a `Vec` of references, shared or mutable (`iter`
/// and `as_ref`, or `iter_mut` and `as_mut`): one list of the variants for
/// both.
macro_rules! children_of {
    ($node:expr, $iter:ident, $as:ident) => {
        match $node {
            Node::Union(v) | Node::Intersection(v) | Node::Subtraction(v) | Node::Pick(v) => {
                v.$iter().collect()
            }
            Node::SmoothUnion { of, .. }
            | Node::SmoothIntersection { of, .. }
            | Node::SmoothSubtraction { of, .. } => of.$iter().collect(),
            Node::Round { of, .. }
            | Node::Onion { of, .. }
            | Node::Translate { of, .. }
            | Node::Rotate { of, .. }
            | Node::Scale { of, .. }
            | Node::Stretch { of, .. }
            | Node::Repeat { of, .. }
            | Node::RepeatBounded { of, .. }
            | Node::Mirror { of, .. }
            | Node::Elongate { of, .. }
            | Node::Twist { of, .. }
            | Node::Bend { of, .. }
            | Node::Displace { of, .. }
            | Node::Polar { of, .. }
            | Node::CellScale { of, .. }
            | Node::Material { of, .. }
            | Node::Color { of, .. } => vec![of.$as()],
            Node::Blend { a, b, .. } => vec![a.$as(), b.$as()],
            Node::Sphere { .. }
            | Node::Box { .. }
            | Node::RoundBox { .. }
            | Node::BoxFrame { .. }
            | Node::Plane { .. }
            | Node::Torus { .. }
            | Node::CappedTorus { .. }
            | Node::Cylinder { .. }
            | Node::CappedCylinder { .. }
            | Node::Capsule { .. }
            | Node::Cone { .. }
            | Node::Octahedron { .. }
            | Node::HexPrism { .. }
            | Node::Ellipsoid { .. }
            | Node::Menger { .. }
            | Node::Mandelbulb { .. }
            | Node::Revolve { .. }
            | Node::Extrude { .. }
            | Node::Glsl { .. }
            | Node::Ref(_) => vec![],
        }
    };
}

impl Node {
    /// The variant's name, as the file writes it.
    pub fn name(&self) -> &'static str {
        match self {
            Node::Sphere { .. } => "Sphere",
            Node::Box { .. } => "Box",
            Node::RoundBox { .. } => "RoundBox",
            Node::BoxFrame { .. } => "BoxFrame",
            Node::Plane { .. } => "Plane",
            Node::Torus { .. } => "Torus",
            Node::CappedTorus { .. } => "CappedTorus",
            Node::Cylinder { .. } => "Cylinder",
            Node::CappedCylinder { .. } => "CappedCylinder",
            Node::Capsule { .. } => "Capsule",
            Node::Cone { .. } => "Cone",
            Node::Octahedron { .. } => "Octahedron",
            Node::HexPrism { .. } => "HexPrism",
            Node::Ellipsoid { .. } => "Ellipsoid",
            Node::Menger { .. } => "Menger",
            Node::Mandelbulb { .. } => "Mandelbulb",
            Node::Revolve { .. } => "Revolve",
            Node::Extrude { .. } => "Extrude",
            Node::Glsl { .. } => "Glsl",
            Node::Union(_) => "Union",
            Node::Intersection(_) => "Intersection",
            Node::Subtraction(_) => "Subtraction",
            Node::SmoothUnion { .. } => "SmoothUnion",
            Node::SmoothIntersection { .. } => "SmoothIntersection",
            Node::SmoothSubtraction { .. } => "SmoothSubtraction",
            Node::Round { .. } => "Round",
            Node::Onion { .. } => "Onion",
            Node::Blend { .. } => "Blend",
            Node::Translate { .. } => "Translate",
            Node::Rotate { .. } => "Rotate",
            Node::Scale { .. } => "Scale",
            Node::Stretch { .. } => "Stretch",
            Node::Repeat { .. } => "Repeat",
            Node::RepeatBounded { .. } => "RepeatBounded",
            Node::Mirror { .. } => "Mirror",
            Node::Elongate { .. } => "Elongate",
            Node::Twist { .. } => "Twist",
            Node::Bend { .. } => "Bend",
            Node::Displace { .. } => "Displace",
            Node::Polar { .. } => "Polar",
            Node::Pick(_) => "Pick",
            Node::CellScale { .. } => "CellScale",
            Node::Material { .. } => "Material",
            Node::Color { .. } => "Color",
            Node::Ref(_) => "Ref",
        }
    }

    /// The children, in the order the file writes them. Every variant is
    /// listed (in `children_of!`), so a new one cannot be skipped by the
    /// walks silently.
    pub fn children(&self) -> Vec<&Node> {
        children_of!(self, iter, as_ref)
    }

    /// `children`, mutable.
    pub fn children_mut(&mut self) -> Vec<&mut Node> {
        children_of!(self, iter_mut, as_mut)
    }

    /// Visits this node and every node below it, in pre-order (the order
    /// the file writes them).
    pub fn walk(&self, f: &mut dyn FnMut(&Node)) {
        f(self);
        for c in self.children() {
            c.walk(f);
        }
    }

    /// Whether `f` holds for this node or any node below it.
    pub fn any(&self, f: &mut dyn FnMut(&Node) -> bool) -> bool {
        f(self) || self.children().into_iter().any(|c| c.any(f))
    }

    /// `walk`, mutable.
    pub fn walk_mut(&mut self, f: &mut dyn FnMut(&mut Node)) {
        f(self);
        for c in self.children_mut() {
            c.walk_mut(f);
        }
    }
}

fn one() -> f32 {
    1.0
}
fn half() -> f32 {
    0.5
}
fn five() -> u32 {
    5
}
fn white() -> V3 {
    [1.0; 3]
}
fn axis_y() -> Axis {
    Axis::Y
}
fn sixteen() -> u32 {
    16
}
fn sun_degrees() -> f32 {
    0.6
}
fn sun_glow() -> f32 {
    0.3
}
fn white_anim() -> Anim<V3> {
    Anim::Fixed(white())
}
fn zero_anim() -> Anim<f32> {
    Anim::Fixed(0.0)
}
fn pink() -> V3 {
    [1.0, 0.6, 0.8]
}
