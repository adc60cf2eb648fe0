//! Which of a frame's workgroup tiles can see the scene at all. With the
//! fast method a camera ray is marched only where it comes within a margin
//! of one of the scene's regions (`scene::bounds`, `inc/bounds.glsl`), so a
//! tile none of whose rays comes that near is all misses with no glow. A
//! GPU skips such pixels' work by branching; lavapipe runs every line of a
//! shader for every 8 pixels whichever way its branches go (README, "What
//! lavapipe runs"), so there a pass costs such a tile as much as any other.
//! The host therefore sorts the tiles before each frame, those that may
//! meet a region first: the passes are dispatched over those, and the
//! background pass over the rest, writing what the passes would have.
//!
//! The test is conservative: a tile is empty only where the convex hull of
//! its rays (the eye and its pixels' corner rays carried past the longest
//! ray's length) is separated from every region grown by more than the
//! shaders' margin: on one of a box's axes or of the hull's faces, or, for
//! a half-space, lying wholly outside it.

use glam::DVec3;

use super::params::{BoundParams, Params};

/// A frame's workgroup tiles, as `x | y << 16` in tiles of the dispatched
/// extent: those that may meet a region, then the empty ones.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TileList {
    pub tiles: Vec<u32>,
    /// How many of `tiles` come first, the ones the passes march.
    pub marched: u32,
}

impl TileList {
    /// The tiles of an extent, sorted by the first `regions` of the
    /// uniform block's (all marched where there are none).
    pub fn sorted(params: &Params, regions: u32, extent: [u32; 2], workgroup: [u32; 2]) -> Self {
        let [gx, gy] = [
            extent[0].div_ceil(workgroup[0]),
            extent[1].div_ceil(workgroup[1]),
        ];
        let bounds = &params.bounds[..(regions as usize).min(params.bounds.len())];
        let mut marched = Vec::with_capacity((gx * gy) as usize);
        let mut empty = Vec::new();
        let rays = (!bounds.is_empty()).then(|| Rays::of(params));
        for y in 0..gy {
            for x in 0..gx {
                let tile = x | y << 16;
                let meets = rays.as_ref().is_none_or(|r| {
                    let lo = [x * workgroup[0], y * workgroup[1]];
                    let hi = [lo[0] + workgroup[0], lo[1] + workgroup[1]];
                    r.tile_meets(lo, hi, bounds)
                });
                if meets {
                    marched.push(tile);
                } else {
                    empty.push(tile);
                }
            }
        }
        let count = marched.len() as u32;
        marched.extend(empty);
        Self {
            tiles: marched,
            marched: count,
        }
    }

    /// How many tiles are empty.
    pub fn empty(&self) -> u32 {
        self.tiles.len() as u32 - self.marched
    }
}

/// The camera's rays as the shaders make them (`cameraRay`, frame.glsl),
/// and how near a region must come for a ray to be marched there (the
/// primary march's margin, `march`, march.glsl, made larger).
struct Rays {
    eye: DVec3,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    tan_half_fov: f64,
    origin: [f64; 2],
    image: [f64; 2],
    /// How far the hull reaches: past the longest ray by the slack.
    length: f64,
    /// The margin every region is grown by, and a glowing one's more.
    margin: f64,
    glow: f64,
}

impl Rays {
    fn of(p: &Params) -> Self {
        let v = |a: [f32; 3]| DVec3::from(a.map(f64::from));
        let eye = v(p.eye);
        let max_t = f64::from(p.max_distance);
        let reach = f64::from(p.anchor_reach);
        let width = f64::from(p.image_width.max(1));
        let tan_half_fov = f64::from(p.tan_half_fov);
        // The shaders' margin: two hit tolerances at the ray's end and four
        // float spacings there (`spacingAt`, whose point is at most this far
        // out); then room for float32's rounding in their ray and span
        // arithmetic, a hundred times what it can be, against f64 here.
        let far = eye.abs().max_element() + max_t + reach;
        let footprint = f64::from(p.footprint_epsilon) * 2.0 * tan_half_fov / width;
        let shader = 2.0 * f64::from(p.hit_epsilon).max(footprint * max_t)
            + 4.0 * far * f64::from(f32::EPSILON);
        let largest = p
            .bounds
            .iter()
            .flat_map(|b| b.lo[..3].iter().chain(&b.hi[..3]))
            .fold(0.0f64, |m, c| m.max(f64::from(*c).abs()));
        let slack = 1e-5 * (1.0 + far + largest);
        Self {
            eye,
            forward: v(p.forward),
            right: v(p.right),
            up: v(p.up),
            tan_half_fov,
            origin: [f64::from(p.origin_x), f64::from(p.origin_y)],
            image: [width, f64::from(p.image_height)],
            length: max_t * (1.0 + 1e-5) + slack,
            margin: shader * 1.01 + slack,
            glow: f64::from(p.glow_radius.max(0.0)),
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

    /// Whether a ray through the pixels from `lo` to `hi` (any sample
    /// within them) may come within the margin of one of `bounds`.
    fn tile_meets(&self, lo: [u32; 2], hi: [u32; 2], bounds: &[BoundParams]) -> bool {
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
            return true;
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
        bounds.iter().any(|b| {
            let grow = self.margin + if b.hi[3] > 0.5 { self.glow } else { 0.0 };
            let xyz = |v: [f32; 4]| DVec3::new(v[0].into(), v[1].into(), v[2].into());
            let (lo, hi) = (xyz(b.lo), xyz(b.hi));
            if b.lo[3] > 0.5 {
                // The half-space dot(p, n) <= offset: the hull meets it
                // grown where its lowest corner does.
                let lowest = hull.iter().map(|p| p.dot(lo)).fold(f64::INFINITY, f64::min);
                return lowest.is_nan() || lowest <= f64::from(b.hi[0]) + grow;
            }
            let centre = (lo + hi) * 0.5;
            let half = (hi - lo) * 0.5 + DVec3::splat(grow);
            let separated = |axis: DVec3| {
                let (near, far) =
                    hull.iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                            let d = p.dot(axis);
                            (a.min(d), b.max(d))
                        });
                let c = centre.dot(axis);
                let r = half.dot(axis.abs());
                far < c - r || near > c + r
            };
            !(separated(DVec3::X)
                || separated(DVec3::Y)
                || separated(DVec3::Z)
                || faces.iter().any(|f| separated(*f)))
        })
    }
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
        TileList::sorted(p, 1, [64, 64], [8, 8])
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

    #[test]
    fn without_regions_every_tile_is_marched() {
        let l = TileList::sorted(&params(BoundParams::default()), 0, [20, 9], [8, 8]);
        assert_eq!(l.tiles, vec![0, 1, 2, 1 << 16, 1 | 1 << 16, 2 | 1 << 16]);
        assert_eq!(l.marched, 6);
    }
}
