//! Which of a frame's workgroup tiles can see what. With the fast method a
//! ray is marched only where it comes within a margin of one of the
//! scene's regions (`scene::regions`, `inc/bounds.glsl`). A GPU skips a
//! pixel's needless work by branching; lavapipe runs every line of a
//! shader for every 8 pixels whichever way its branches go (docs/speed.md, "What
//! lavapipe runs"), so there only what is not dispatched is saved. The
//! host therefore sorts the tiles before each frame (`TileList::sorted`):
//!
//! - a tile none of whose camera rays comes near a region is all misses
//!   with no glow: only the background pass runs on it, writing what the
//!   passes would have;
//! - a tile whose camera rays come near half-spaces only (a floor) gets
//!   the primary and composite passes' variants, built without the boxes'
//!   ray tests, which would find nothing there, and without the members
//!   within boxes whose distance holds outside them
//!   (`scene::regions::left_out_of_half_space_tiles`): every point those
//!   passes evaluate there, a march step, a normal's tap or a hit, is
//!   nearer a half-space than the margin, and such a member farther, so the
//!   least distance and the surface are a half-space's either way;
//! - and where also every shadow ray from where those rays can stop passes
//!   every box, the variant of the composite, which marches the shadow
//!   rays, built the same way.
//!
//! Each test is conservative, so a variant runs only where the full pass
//! would have computed the same, to the bit. Camera rays: the convex hull
//! of a tile's rays (the eye and its pixels' corner rays carried past the
//! longest ray's length) must be separated from a region grown by more than
//! the shaders' margin, on one of a box's axes or of the hull's faces, or
//! for a half-space lie wholly outside it. Shadow rays: the tile's hits lie
//! in that hull within a hit's tolerance of a half-space's plane; from a
//! point light the directions to them and to a box (grown by the shadow
//! march's margin) must not overlap, seen from the light (from a
//! directional light, along its direction).

use glam::{DVec2, DVec3};

use super::params::{BoundParams, Params};

/// What the host needs of a scene to sort a frame's tiles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sorting {
    /// How many of the uniform block's regions rays are cut to: 0 where
    /// every tile is marched (plain sphere tracing, a debug view).
    pub regions: u32,
    /// How many lights the shadow rays are marched toward: 0 where the
    /// scene has no shadows.
    pub shadow_lights: u32,
    /// Whether the shadows are soft (their rays kept farther from a box,
    /// by the penumbra's reach).
    pub soft_shadows: bool,
}

/// A frame's workgroup tiles, as `x | y << 16` in tiles of the dispatched
/// extent, in four runs: camera rays that may meet a box; that meet only
/// half-spaces, with shadow rays that may meet a box; that meet only
/// half-spaces, with shadow rays that meet none; that meet nothing.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TileList {
    pub tiles: Vec<u32>,
    /// Where the first run ends.
    pub boxes: u32,
    /// Where the second ends.
    pub shadowed: u32,
    /// Where the third ends: the tiles before are the ones marched.
    pub marched: u32,
}

/// What a tile's rays may come near, in the order of `TileList`'s runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Seen {
    Boxes,
    HalfSpaces,
    HalfSpacesUnshadowed,
    Nothing,
}

/// Whether a device's frames have their tiles sorted: on a CPU
/// implementation (lavapipe), where a tile not dispatched is the only work
/// saved; not on a GPU, whose branches skip most of that work anyway, and
/// for which the host's sorting (the seed's: 0.9 ms for a 640x360 frame,
/// 5.3 ms for 1920x1080 on 2 cores, `examples/sort_tiles.rs`) is not
/// measured to pay. `MARCHER_SORT_TILES=1`
/// or `=0` decides instead.
pub fn sorted_on(kind: ash::vk::PhysicalDeviceType) -> bool {
    // `app::run` has refused a value that is neither.
    crate::vulkan::env_switch("MARCHER_SORT_TILES")
        .ok()
        .flatten()
        .unwrap_or(kind == ash::vk::PhysicalDeviceType::CPU)
}

impl TileList {
    /// The tiles of an extent, sorted (every one marched, in the first run,
    /// where `sorting` has no regions).
    pub fn sorted(
        params: &Params,
        sorting: Sorting,
        extent: [u32; 2],
        workgroup: [u32; 2],
    ) -> Self {
        let [gx, gy] = [
            extent[0].div_ceil(workgroup[0]),
            extent[1].div_ceil(workgroup[1]),
        ];
        let bounds = &params.bounds[..(sorting.regions as usize).min(params.bounds.len())];
        let mut runs: [Vec<u32>; 4] = Default::default();
        match (!bounds.is_empty()).then(|| Rays::of(params, sorting)) {
            None => runs[Seen::Boxes as usize]
                .extend((0..gy).flat_map(|y| (0..gx).map(move |x| x | y << 16))),
            Some(rays) => {
                let sort = Sort {
                    rays: &rays,
                    bounds,
                    grid: [gx, gy],
                    workgroup,
                };
                // Rows of blocks dealt out to threads in turn where there
                // are many (a 3840x2160 frame has 130,000 tiles; the sky's
                // rows cost less than the floor's); each thread's runs
                // joined in order.
                let rows = gy.div_ceil(BLOCK);
                let threads = if gx * gy < 8192 {
                    1
                } else {
                    std::thread::available_parallelism().map_or(1, |n| n.get().min(8)) as u32
                };
                let band = |b: u32| {
                    let mut runs: [Vec<u32>; 4] = Default::default();
                    for row in (b..rows).step_by(threads as usize) {
                        for x in (0..gx).step_by(BLOCK as usize) {
                            sort.block([x, row * BLOCK], BLOCK, None, &mut runs);
                        }
                    }
                    runs
                };
                let bands: Vec<[Vec<u32>; 4]> = if threads == 1 {
                    vec![band(0)]
                } else {
                    std::thread::scope(|s| {
                        let handles: Vec<_> =
                            (0..threads).map(|b| s.spawn(move || band(b))).collect();
                        handles
                            .into_iter()
                            .map(|h| h.join().expect("a tile-sorting thread panicked"))
                            .collect()
                    })
                };
                for b in bands {
                    for (run, part) in runs.iter_mut().zip(b) {
                        run.extend(part);
                    }
                }
            }
        }
        let ends: Vec<u32> = runs
            .iter()
            .scan(0, |end, run| {
                *end += run.len() as u32;
                Some(*end)
            })
            .collect();
        Self {
            tiles: runs.concat(),
            boxes: ends[0],
            shadowed: ends[1],
            marched: ends[2],
        }
    }

    /// The tiles sorted for every one of a frame's times at once (motion
    /// blur's): each tile in the run of the most it needs at any of them
    /// (the runs are nested: a tile marched with the boxes is right
    /// whatever it sees, one marched with the half-spaces alone is right
    /// where it sees nothing), in the first time's order.
    pub fn sorted_over(
        all: &[Params],
        sorting: Sorting,
        extent: [u32; 2],
        workgroup: [u32; 2],
    ) -> Self {
        let first = Self::sorted(&all[0], sorting, extent, workgroup);
        if all.len() == 1 {
            return first;
        }
        let class = |list: &TileList| {
            let mut of = std::collections::HashMap::with_capacity(list.tiles.len());
            for (i, &t) in list.tiles.iter().enumerate() {
                let i = i as u32;
                let c = if i < list.boxes {
                    0
                } else if i < list.shadowed {
                    1
                } else if i < list.marched {
                    2
                } else {
                    3
                };
                of.insert(t, c);
            }
            of
        };
        let mut least = class(&first);
        for p in &all[1..] {
            for (t, c) in class(&Self::sorted(p, sorting, extent, workgroup)) {
                let l = least.entry(t).or_insert(c);
                *l = (*l).min(c);
            }
        }
        let mut runs: [Vec<u32>; 4] = Default::default();
        for t in &first.tiles {
            runs[least[t] as usize].push(*t);
        }
        let (a, b, c) = (
            runs[0].len() as u32,
            runs[1].len() as u32,
            runs[2].len() as u32,
        );
        Self {
            tiles: runs.concat(),
            boxes: a,
            shadowed: a + b,
            marched: a + b + c,
        }
    }

    /// How many tiles are empty.
    pub fn empty(&self) -> u32 {
        self.tiles.len() as u32 - self.marched
    }
}

/// Tiles are sorted a block of BLOCK x BLOCK at a time, each block tested
/// whole first and split in four only where that leaves its tiles'
/// sorting open: what a block's rays cannot see, none of its tiles' can.
const BLOCK: u32 = 8;

/// The least block (in tiles across) whose shadow rays are tested on their
/// own: below it, a block whose larger block's shadow rays may meet a box
/// is taken to as well, the test costing the host more than it saves the
/// device on such small pieces (on the seed at 640x360, 911 floor tiles'
/// shadow rays found clear for 0.5 ms of the host's time; tested down to
/// single tiles, 1052 for 2.4 ms).
const SHADOW_BLOCK: u32 = 4;

/// What a block's shadow rays are taken to do.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Shadows {
    /// To be tested.
    Test,
    /// To pass every box (a larger block's do).
    Clear,
    /// To be marched, untested.
    Marched,
}

/// A frame's sorting under way.
struct Sort<'a> {
    rays: &'a Rays,
    bounds: &'a [BoundParams],
    grid: [u32; 2],
    workgroup: [u32; 2],
}

impl Sort<'_> {
    /// Sorts the tiles of the block of `size` from tile `at` into `runs`,
    /// `outer` being what the block around it was found to see.
    fn block(&self, at: [u32; 2], size: u32, outer: Option<Seen>, runs: &mut [Vec<u32>; 4]) {
        let end = [
            (at[0] + size).min(self.grid[0]),
            (at[1] + size).min(self.grid[1]),
        ];
        if at[0] >= end[0] || at[1] >= end[1] {
            return;
        }
        let [wx, wy] = self.workgroup;
        let lo = [at[0] * wx, at[1] * wy];
        let hi = [end[0] * wx, end[1] * wy];
        let shadows = match outer {
            Some(Seen::HalfSpacesUnshadowed) => Shadows::Clear,
            Some(Seen::HalfSpaces) if size < SHADOW_BLOCK => Shadows::Marched,
            _ => Shadows::Test,
        };
        let seen = self.rays.tile_sees(lo, hi, self.bounds, shadows);
        if seen == Seen::Nothing || size == 1 || end[0] - at[0] == 1 && end[1] - at[1] == 1 {
            let run = &mut runs[seen as usize];
            for y in at[1]..end[1] {
                run.extend((at[0]..end[0]).map(|x| x | y << 16));
            }
            return;
        }
        let h = size / 2;
        for [dx, dy] in [[0, 0], [h, 0], [0, h], [h, h]] {
            self.block([at[0] + dx, at[1] + dy], h, Some(seen), runs);
        }
    }
}

/// A light as the shadow rays are marched toward it (`toLight`, frame.glsl).
enum Light {
    At(DVec3),
    /// The unit direction toward it.
    Along(DVec3),
}

/// The camera's rays as the shaders make them (`cameraRay`, frame.glsl),
/// how near a region must come for a ray to be marched there (the primary
/// march's margin, `march`, march.glsl, made larger), and what the shadow
/// rays' margin takes (`shadow`, march.glsl).
struct Rays {
    eye: DVec3,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    tan_half_fov: f64,
    origin: [f64; 2],
    image: [f64; 2],
    /// The longest ray.
    max_t: f64,
    /// How far the hull reaches: past the longest ray by the slack.
    length: f64,
    /// The margin every region is grown by, and a glowing one's more.
    margin: f64,
    glow: f64,
    /// How far above a plane a ray can stop as a hit (a tolerance at the
    /// ray's end, or an exhausted ray's two pixel widths).
    hit_band: f64,
    lights: Vec<Light>,
    shadow_epsilon: f64,
    /// Soft shadows' penumbra factor (none for hard shadows).
    penumbra_k: Option<f64>,
    /// A shadow ray's start is the hit moved this far along the normal.
    shadow_offset: f64,
    reach: f64,
    /// Room for float32's rounding in the shaders' arithmetic, a hundred
    /// times what it can be, against f64 here.
    slack: f64,
}

/// float32's spacing at 1 (`spacingAt`, march.glsl).
const SPACING: f64 = f32::EPSILON as f64;

impl Rays {
    fn of(p: &Params, sorting: Sorting) -> Self {
        let v = |a: [f32; 3]| DVec3::from(a.map(f64::from));
        let eye = v(p.eye);
        let max_t = f64::from(p.max_distance);
        let reach = f64::from(p.anchor_reach);
        let width = f64::from(p.image_width.max(1));
        let tan_half_fov = f64::from(p.tan_half_fov);
        // The shaders' margin: two hit tolerances at the ray's end and four
        // float spacings there (`spacingAt`, whose point is at most this far
        // out).
        let far = eye.abs().max_element() + max_t + reach;
        let pixel = 2.0 * tan_half_fov / width;
        let footprint = f64::from(p.footprint_epsilon) * pixel;
        let hit_epsilon = f64::from(p.hit_epsilon);
        let shader = 2.0 * hit_epsilon.max(footprint * max_t) + 4.0 * far * SPACING;
        // And the normal's taps (`estimateNormal`, march.glsl), at most h
        // sqrt 3 from a hit, h the normal epsilon, the footprint's at the
        // ray's end or two float spacings there: on a tile whose variant
        // leaves out the members within boxes (codegen), every tap must
        // still be nearer a half-space than any of them, so the boxes are
        // kept a hit's tolerance and twice that reach farther.
        let normal = f64::from(p.normal_epsilon)
            .max(footprint * max_t)
            .max(2.0 * far * SPACING);
        let shader = shader + 2.0 * 3f64.sqrt() * normal;
        let largest = p
            .bounds
            .iter()
            .flat_map(|b| b.lo[..3].iter().chain(&b.hi[..3]))
            .chain(p.lights.iter().flat_map(|l| &l.position))
            .fold(0.0f64, |m, c| m.max(f64::from(*c).abs()));
        let slack = 1e-5 * (1.0 + far + largest);
        let hit_band = hit_epsilon
            .max(footprint * max_t)
            .max(far * SPACING)
            .max(2.0 * pixel * max_t);
        let shadow_epsilon = f64::from(p.shadow_epsilon);
        let lights = p.lights[..(sorting.shadow_lights as usize).min(p.lights.len())]
            .iter()
            .map(|l| {
                if l.directional > 0.5 {
                    Light::Along(-v(l.position).normalize_or_zero())
                } else {
                    Light::At(v(l.position))
                }
            })
            .collect();
        Self {
            eye,
            forward: v(p.forward),
            right: v(p.right),
            up: v(p.up),
            tan_half_fov,
            origin: [f64::from(p.origin_x), f64::from(p.origin_y)],
            image: [width, f64::from(p.image_height)],
            max_t,
            length: max_t * (1.0 + 1e-5) + slack,
            margin: shader * 1.01 + slack,
            glow: f64::from(p.glow_radius.max(0.0)),
            hit_band: hit_band * 1.01 + slack,
            lights,
            shadow_epsilon,
            penumbra_k: sorting
                .soft_shadows
                .then(|| f64::from(p.shadow_k).max(1e-6)),
            shadow_offset: 4.0 * hit_epsilon.max(shadow_epsilon).max(2.0 * far * SPACING),
            reach,
            slack,
        }
    }

    /// The direction (not unit) through a point of the image, in pixels
    /// of the dispatched extent.
    fn direction(&self, x: f64, y: f64) -> DVec3 {
        let [w, h] = self.image;
        let u = (2.0 * (x + self.origin[0]) - w) / w;
        let v = -(2.0 * (y + self.origin[1]) - h) / w;
        self.forward + self.tan_half_fov * (u * self.right + v * self.up)
    }

    /// What the rays through the pixels from `lo` to `hi` (any sample
    /// within them) may come within the margin of, the shadow rays from
    /// their hits tested or taken as `shadows` says.
    fn tile_sees(
        &self,
        lo: [u32; 2],
        hi: [u32; 2],
        bounds: &[BoundParams],
        shadows: Shadows,
    ) -> Seen {
        let [x0, y0, x1, y1] = [lo[0], lo[1], hi[0], hi[1]].map(f64::from);
        let corners = [
            self.direction(x0, y0),
            self.direction(x1, y0),
            self.direction(x1, y1),
            self.direction(x0, y1),
        ];
        // Every direction of the tile is a blend of the corners'; a point
        // t along one, t up to `length`, is the eye plus at most `scale`
        // times that blend, as no unit direction's share along the view
        // is more than 1. So the pyramid of the eye and the corners
        // carried `scale` out holds every ray of the tile.
        let forward = self.forward.normalize_or_zero();
        let least = corners
            .iter()
            .map(|c| c.dot(forward))
            .fold(f64::INFINITY, f64::min);
        // (NaN anywhere: marched, as everything it cannot rule out.)
        if least.is_nan() || least <= 1e-3 || !self.eye.is_finite() {
            return Seen::Boxes;
        }
        let scale = self.length / least;
        let hull = [
            self.eye,
            self.eye + scale * corners[0],
            self.eye + scale * corners[1],
            self.eye + scale * corners[2],
            self.eye + scale * corners[3],
        ];
        let faces = [
            corners[0].cross(corners[1]),
            corners[1].cross(corners[2]),
            corners[2].cross(corners[3]),
            corners[3].cross(corners[0]),
            forward,
        ];
        let meets = |b: &BoundParams| {
            let grow = self.margin + if b.hi[3] > 0.5 { self.glow } else { 0.0 };
            if let Some((n, offset)) = half_space(b) {
                // dot(p, n) <= offset: the hull meets it grown where its
                // lowest corner does.
                // (Its slack, hi[2], how far float32 may have put it from
                // the scene's plane, as the shaders take it.)
                let lowest = hull.iter().map(|p| p.dot(n)).fold(f64::INFINITY, f64::min);
                return lowest.is_nan() || lowest <= offset + grow + f64::from(b.hi[2]);
            }
            let (centre, half) = box_of(b, grow);
            !(separated(&hull, centre, half, DVec3::X)
                || separated(&hull, centre, half, DVec3::Y)
                || separated(&hull, centre, half, DVec3::Z)
                || faces.iter().any(|f| separated(&hull, centre, half, *f)))
        };
        if bounds.iter().any(|b| half_space(b).is_none() && meets(b)) {
            return Seen::Boxes;
        }
        let planes: Vec<&BoundParams> = bounds
            .iter()
            .filter(|b| half_space(b).is_some() && meets(b))
            .collect();
        if planes.is_empty() {
            return Seen::Nothing;
        }
        match shadows {
            Shadows::Clear => return Seen::HalfSpacesUnshadowed,
            Shadows::Marched => return Seen::HalfSpaces,
            Shadows::Test => {}
        }
        match self.hits_near(&hull, &planes) {
            Some(hits) if self.shadows_pass_boxes(&hits, bounds) => Seen::HalfSpacesUnshadowed,
            _ => Seen::HalfSpaces,
        }
    }

    /// Points whose hull holds every hit of rays within `hull` that meet
    /// only these half-spaces: each plane's surface lies within twice what
    /// the nodes above it add below its offset, and a ray stops as a hit
    /// within `hit_band` above it, coming down to it from the eye. `None`
    /// where the eye is not above them all.
    fn hits_near(&self, hull: &[DVec3; 5], planes: &[&BoundParams]) -> Option<Vec<DVec3>> {
        let edges = [
            (0, 1),
            (0, 2),
            (0, 3),
            (0, 4),
            (1, 2),
            (2, 3),
            (3, 4),
            (4, 1),
        ];
        let mut points = Vec::new();
        for b in planes {
            let (n, offset) = half_space(b)?;
            let slack = f64::from(b.hi[2]).max(0.0);
            let top = offset + self.hit_band + slack;
            let bottom = offset - 2.0 * f64::from(b.hi[1]).max(0.0) - self.hit_band - slack;
            let eye = self.eye.dot(n);
            if eye.is_nan() || eye <= top {
                return None;
            }
            let d: Vec<f64> = hull.iter().map(|p| p.dot(n)).collect();
            for (k, p) in hull.iter().enumerate() {
                if d[k] >= bottom && d[k] <= top {
                    points.push(*p);
                }
            }
            for &(i, j) in &edges {
                for level in [bottom, top] {
                    if (d[i] - level) * (d[j] - level) < 0.0 {
                        let f = (level - d[i]) / (d[j] - d[i]);
                        points.push(hull[i] + (hull[j] - hull[i]) * f);
                    }
                }
            }
        }
        Some(points)
    }

    /// Whether every shadow ray from these points (their hull) toward each
    /// light keeps clear of every box by more than the shadow march's
    /// margin.
    fn shadows_pass_boxes(&self, hits: &[DVec3], bounds: &[BoundParams]) -> bool {
        if hits.is_empty() {
            return true;
        }
        if hits.iter().any(|p| !p.is_finite()) {
            return false;
        }
        let widest = hits
            .iter()
            .map(|p| p.abs().max_element())
            .fold(0.0, f64::max);
        self.lights.iter().all(|light| {
            // The shadow ray's length, and where it ends (for the float
            // spacing there).
            let (length, end) = match light {
                Light::At(l) => (
                    hits.iter().map(|p| (*l - *p).length()).fold(0.0, f64::max),
                    l.abs().max_element().max(widest),
                ),
                Light::Along(_) => (self.max_t, widest + self.max_t),
            };
            let penumbra = self.penumbra_k.map_or(0.0, |k| length / k);
            let margin = (2.0 * self.shadow_epsilon.max((end + self.reach) * SPACING) + penumbra)
                * 1.01
                + self.shadow_offset
                + self.slack;
            let Some(view) = LightView::of(light, hits) else {
                return false;
            };
            bounds.iter().filter(|b| half_space(b).is_none()).all(|b| {
                let (centre, half) = box_of(b, margin);
                view.apart_from(centre, half)
            })
        })
    }
}

/// A region's half-space, `dot(p, n) <= offset`, where it is one.
fn half_space(b: &BoundParams) -> Option<(DVec3, f64)> {
    (b.lo[3] > 0.5).then(|| {
        (
            DVec3::new(b.lo[0].into(), b.lo[1].into(), b.lo[2].into()),
            f64::from(b.hi[0]),
        )
    })
}

/// A box region's centre and half-size, grown by `grow`.
fn box_of(b: &BoundParams, grow: f64) -> (DVec3, DVec3) {
    let xyz = |v: [f32; 4]| DVec3::new(v[0].into(), v[1].into(), v[2].into());
    let (lo, hi) = (xyz(b.lo), xyz(b.hi));
    ((lo + hi) * 0.5, (hi - lo) * 0.5 + DVec3::splat(grow))
}

/// Whether the points' hull and the box lie apart along `axis`.
fn separated(points: &[DVec3], centre: DVec3, half: DVec3, axis: DVec3) -> bool {
    let (near, far) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            let d = p.dot(axis);
            (a.min(d), b.max(d))
        });
    let c = centre.dot(axis);
    let r = half.dot(axis.abs());
    far < c - r || near > c + r
}

/// Points seen from a light (a point, or along a direction): each through
/// the light onto a plane across the view (or along the direction onto a
/// plane across it), and their outline there.
struct LightView {
    apex: Option<DVec3>,
    axis: DVec3,
    e1: DVec3,
    e2: DVec3,
    outline: Vec<DVec2>,
    /// The outline's bounding rectangle.
    bounds: (DVec2, DVec2),
}

impl LightView {
    /// `None` where no such plane shows all the points.
    fn of(light: &Light, points: &[DVec3]) -> Option<Self> {
        let (axis, apex) = match light {
            Light::At(l) => {
                let mean = points.iter().copied().sum::<DVec3>() / points.len() as f64;
                (mean - *l, Some(*l))
            }
            Light::Along(d) => (*d, None),
        };
        let axis = axis.normalize_or_zero();
        if axis == DVec3::ZERO {
            return None;
        }
        let e1 = axis.any_orthonormal_vector();
        let mut view = Self {
            apex,
            axis,
            e1,
            e2: axis.cross(e1),
            outline: Vec::new(),
            bounds: (DVec2::INFINITY, DVec2::NEG_INFINITY),
        };
        let seen: Option<Vec<DVec2>> = points.iter().map(|p| view.project(*p)).collect();
        view.outline = convex_hull(seen?);
        view.bounds = view
            .outline
            .iter()
            .fold(view.bounds, |(a, b), c| (a.min(*c), b.max(*c)));
        Some(view)
    }

    fn project(&self, x: DVec3) -> Option<DVec2> {
        match self.apex {
            Some(l) => {
                let r = x - l;
                let z = r.dot(self.axis);
                // Beside or behind the light: no plane shows both.
                (z > 1e-9 * r.length().max(1e-30))
                    .then(|| DVec2::new(r.dot(self.e1), r.dot(self.e2)) / z)
            }
            None => Some(DVec2::new(x.dot(self.e1), x.dot(self.e2))),
        }
    }

    /// Whether no segment from the points' hull toward the light passes
    /// through the box: the box's corners, seen the same way, must cover a
    /// part of the view apart from the points'.
    fn apart_from(&self, centre: DVec3, half: DVec3) -> bool {
        let mut corners = Vec::with_capacity(8);
        for k in 0..8 {
            let s = DVec3::new(
                if k & 1 == 0 { -1.0 } else { 1.0 },
                if k & 2 == 0 { -1.0 } else { 1.0 },
                if k & 4 == 0 { -1.0 } else { 1.0 },
            );
            match self.project(centre + half * s) {
                Some(c) => corners.push(c),
                None => return false,
            }
        }
        // Most boxes are seen far from a tile's hits: their bounding
        // rectangles settle it before the outlines are compared.
        let (lo, hi) = (self.bounds.0, self.bounds.1);
        let (clo, chi) = corners
            .iter()
            .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(a, b), c| {
                (a.min(*c), b.max(*c))
            });
        if chi.x < lo.x || chi.y < lo.y || clo.x > hi.x || clo.y > hi.y {
            return true;
        }
        polygons_apart(&self.outline, &convex_hull(corners))
    }
}

/// The convex hull of points in the plane, counter-clockwise (Andrew's
/// monotone chain).
fn convex_hull(mut p: Vec<DVec2>) -> Vec<DVec2> {
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let turn = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut h: Vec<DVec2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = h.len();
        let order: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in order {
            while h.len() >= start + 2 && turn(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

/// Whether two convex polygons (counter-clockwise hulls; a point or a
/// segment too) lie apart along the normal of one of their edges.
fn polygons_apart(a: &[DVec2], b: &[DVec2]) -> bool {
    if a.is_empty() || b.is_empty() {
        return true;
    }
    let apart_along = |axis: DVec2| {
        let range = |p: &[DVec2]| {
            p.iter()
                .map(|q| q.dot(axis))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| {
                    (lo.min(d), hi.max(d))
                })
        };
        let ((a0, a1), (b0, b1)) = (range(a), range(b));
        a1 < b0 || b1 < a0
    };
    [a, b].iter().any(|poly| {
        (0..poly.len()).any(|i| {
            let edge = poly[(i + 1) % poly.len()] - poly[i];
            edge != DVec2::ZERO && (apart_along(edge.perp()) || apart_along(edge))
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The eye at the origin looking down -z, 90 degrees wide, a 64x64
    /// image, rays 10 long, one region.
    fn params(bound: BoundParams) -> Params {
        let mut p = Params {
            eye: [0.0; 3],
            forward: [0.0, 0.0, -1.0],
            right: [1.0, 0.0, 0.0],
            up: [0.0, 1.0, 0.0],
            tan_half_fov: 1.0,
            max_distance: 10.0,
            hit_epsilon: 1e-3,
            image_width: 64,
            image_height: 64,
            ..Default::default()
        };
        p.bounds[0] = bound;
        p
    }

    fn cube(centre: [f32; 3], h: f32, glows: bool) -> BoundParams {
        BoundParams {
            lo: [centre[0] - h, centre[1] - h, centre[2] - h, 0.0],
            hi: [
                centre[0] + h,
                centre[1] + h,
                centre[2] + h,
                if glows { 1.0 } else { 0.0 },
            ],
        }
    }

    fn sorted(p: &Params) -> TileList {
        TileList::sorted(
            p,
            Sorting {
                regions: 1,
                ..Default::default()
            },
            [64, 64],
            [8, 8],
        )
    }

    /// The marched tiles as (x, y).
    fn marched(l: &TileList) -> Vec<(u32, u32)> {
        l.tiles[..l.marched as usize]
            .iter()
            .map(|t| (t & 0xffff, t >> 16))
            .collect()
    }

    #[test]
    fn a_box_ahead_is_marched_where_it_is_seen_and_nowhere_else() {
        // A cube of side 0.5 at 5 ahead, a little right of the centre: it
        // covers x from 0.05 to 0.15 of the way out (pixels 33.6 to 36.8
        // of 64) and y within 0.05 (pixels 30.4 to 33.6).
        let l = sorted(&params(cube([0.5, 0.0, -5.0], 0.25, false)));
        assert_eq!(l.tiles.len(), 64);
        assert_eq!(marched(&l), vec![(4, 3), (4, 4)]);
        assert_eq!(l.empty(), 62);
    }

    #[test]
    fn the_glow_and_the_length_of_the_rays_count() {
        // Grown by a glow radius of 1, the same cube is seen from pixel 24
        // to 44 across and 22 to 42 down.
        let mut p = params(cube([0.5, 0.0, -5.0], 0.25, true));
        p.glow_radius = 1.0;
        let m = marched(&sorted(&p));
        assert!(m.contains(&(3, 3)) && m.contains(&(5, 5)), "{m:?}");
        assert!(!m.contains(&(2, 2)) && !m.contains(&(6, 6)), "{m:?}");
        // Out of reach (15 ahead, rays 10 long): nothing is marched; in
        // reach of rays 16 long, it is.
        let mut p = params(cube([0.0, 0.0, -15.0], 0.25, false));
        assert_eq!(sorted(&p).marched, 0);
        p.max_distance = 16.0;
        assert!(sorted(&p).marched > 0);
    }

    #[test]
    fn the_margin_keeps_every_normal_tap_nearer_a_half_space_than_a_box() {
        // A hit within its tolerance of a floor, on a tile whose rays pass
        // every box by the margin: a tap h sqrt 3 away (tetrahedral) is
        // within tolerance + h sqrt 3 of the floor and more than margin -
        // h sqrt 3 from any box, so where codegen leaves the boxes'
        // members out the least distance is still the floor's.
        for (hit, normal, relative) in [(1e-3, 1e-3, 0.0), (1e-3, 2e-2, 0.0), (1e-4, 1e-4, 1.0)] {
            let mut p = params(cube([0.0, 0.0, -5.0], 0.25, false));
            p.hit_epsilon = hit;
            p.normal_epsilon = normal;
            p.footprint_epsilon = relative;
            let rays = Rays::of(&p, Sorting::default());
            let footprint = f64::from(relative) * 2.0 / 64.0 * 10.0;
            let tolerance = f64::from(hit).max(footprint);
            let h = f64::from(normal).max(footprint);
            assert!(
                rays.margin >= tolerance + 2.0 * 3f64.sqrt() * h,
                "{hit} {normal} {relative}: margin {}",
                rays.margin
            );
        }
    }

    #[test]
    fn a_box_behind_or_around_the_eye() {
        assert_eq!(
            sorted(&params(cube([0.0, 0.0, 5.0], 1.0, false))).marched,
            0
        );
        assert_eq!(
            sorted(&params(cube([0.0, 0.0, 0.0], 1.0, false))).marched,
            64
        );
    }

    #[test]
    fn a_ground_is_marched_below_its_horizon() {
        // y <= -1: the rays that fall reach it within 10 below the middle
        // row and a little above it (the margin, and its far corners).
        let ground = BoundParams {
            lo: [0.0, 1.0, 0.0, 1.0],
            hi: [-1.0, 0.0, 0.0, 0.0],
        };
        let l = sorted(&params(ground));
        let m = marched(&l);
        assert!(m.iter().all(|&(_, y)| y >= 4), "{m:?}");
        assert!((0..8).all(|x| m.contains(&(x, 7))), "{m:?}");
        assert!(l.empty() >= 32);
    }

    /// A floor (y <= -1) and a cube of side 1 standing on it 5 ahead, a
    /// light 4 above the cube, rays 10 long (so that an exhausted ray's
    /// two pixel widths at its end, 0.6, keep the eye above the floor's
    /// hits): how many tiles fall in each run.
    fn floor_and_cube(change: impl FnOnce(&mut Params, &mut Sorting)) -> TileList {
        let mut p = params(cube([0.0, -0.5, -5.0], 0.5, false));
        p.bounds[1] = BoundParams {
            lo: [0.0, 1.0, 0.0, 1.0],
            hi: [-1.0, 0.0, 0.0, 0.0],
        };
        p.lights[0].position = [0.0, 4.0, -5.0];
        let mut sorting = Sorting {
            regions: 2,
            shadow_lights: 1,
            soft_shadows: false,
        };
        change(&mut p, &mut sorting);
        TileList::sorted(&p, sorting, [64, 64], [8, 8])
    }

    #[test]
    fn floor_tiles_whose_shadow_rays_pass_the_cube_are_told_apart() {
        let l = floor_and_cube(|_, _| ());
        let (boxes, shadowed, unshadowed) = (l.boxes, l.shadowed - l.boxes, l.marched - l.shadowed);
        assert!(boxes > 0 && shadowed > 0 && unshadowed > 0, "{l:?}");
        // The floor just below the eye, far from the cube's shadow, is
        // lit; the floor behind the cube, where its shadow falls, not.
        let run = |x: u32, y: u32| {
            let k = l.tiles.iter().position(|&t| t == (x | y << 16)).unwrap() as u32;
            if k < l.boxes {
                "box"
            } else if k < l.shadowed {
                "shadowed"
            } else if k < l.marched {
                "unshadowed"
            } else {
                "empty"
            }
        };
        assert_eq!(run(0, 7), "unshadowed");
        assert_eq!(run(7, 7), "unshadowed");
        // A wide penumbra keeps more tiles' shadow rays marched; so does a
        // second light low on the other side.
        let soft = floor_and_cube(|p, s| {
            s.soft_shadows = true;
            p.shadow_k = 4.0;
        });
        assert!(soft.marched - soft.shadowed < unshadowed, "{soft:?}");
        let two = floor_and_cube(|p, s| {
            s.shadow_lights = 2;
            p.lights[1].position = [0.0, -0.5, -30.0];
        });
        assert!(two.marched - two.shadowed < unshadowed, "{two:?}");
        // With no shadows, no floor tile is shadowed.
        let none = floor_and_cube(|_, s| s.shadow_lights = 0);
        assert_eq!(none.shadowed, none.boxes, "{none:?}");
        // The eye below the floor, inside it: every ray hits where it
        // starts, and no tile's shadow rays are taken for clear.
        let below = floor_and_cube(|p, _| p.eye = [0.0, -2.0, 0.0]);
        assert_eq!(below.marched, below.shadowed, "{below:?}");
    }

    #[test]
    fn without_regions_every_tile_is_marched() {
        let l = TileList::sorted(
            &params(BoundParams::default()),
            Sorting::default(),
            [20, 9],
            [8, 8],
        );
        assert_eq!(l.tiles, vec![0, 1, 2, 1 << 16, 1 | 1 << 16, 2 | 1 << 16]);
        assert_eq!(l.marched, 6);
    }
}
