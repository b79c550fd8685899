//! The terrain as a rapier heightfield collider, in the project's frame (world z up).
//!
//! parry's 3D heightfield is y-up: node `(i, j)` of its column-major height matrix sits at local
//! `x = (−1/2 + j/(ncols−1)) sx`, `z = (−1/2 + i/(nrows−1)) sz`, `y = height`. We give it one row
//! per grid column `ix` (rows along the world's x) and one column per grid row `iy` (columns
//! along the world's y), so its column-major data *is* the grid's row-major height array, and
//! rotate it by the cyclic rotation local (x, y, z) → world (y, z, x) (the quaternion
//! `(0.5, 0.5, 0.5, 0.5)`, exact in floating point), then translate it so that its centre is the
//! grid's centre. Node `(ix, iy)` of the grid then lands exactly on world
//! `(origin.x + ix r, origin.y + iy r, h)`.
//!
//! Between nodes the collider is piecewise linear: each cell is split into two triangles along
//! the diagonal from node `(ix + 1, iy)` to node `(ix, iy + 1)`.
//!
//! **Unknown nodes** become a pit: their height is set [`UNKNOWN_PIT_DEPTH`] below the lowest
//! known height, so the terrain drops off steeply wherever it is unknown and a robot driving
//! there falls in (the run then ends with [`Outcome::LeftTerrain`](crate::Outcome::LeftTerrain)
//! as soon as its centre is over an unknown cell).

use nalgebra::Point2;
use rapier3d_f64::parry::shape::HeightFieldFlags;
use rapier3d_f64::parry::utils::Array2;
use rapier3d_f64::prelude::*;
use roughplan_terrain::Heightfield;

use crate::SimError;

/// How far below the lowest known height the unknown nodes are put, metres.
pub const UNKNOWN_PIT_DEPTH: f64 = 2.0;

/// Collision group of the terrain; the robot's parts are in group 2 and collide with group 1
/// only (never with each other).
pub(crate) const TERRAIN_GROUP: Group = Group::GROUP_1;
/// Collision group of the robot's parts.
pub(crate) const ROBOT_GROUP: Group = Group::GROUP_2;

/// Node heights of the collider: `(nx', ny', resolution', heights row-major along y)`, with
/// each grid cell split into `subdivision²` cells sampled from the heightfield's interpolant.
pub(crate) struct ColliderGrid {
    pub nx: usize,
    pub ny: usize,
    pub resolution: f64,
    pub origin: [f64; 2],
    pub heights: Vec<f64>,
}

impl ColliderGrid {
    pub fn new(field: &Heightfield, subdivision: usize) -> Result<Self, SimError> {
        let g = field.grid();
        let k = subdivision.max(1);
        let nx = (g.nx() - 1) * k + 1;
        let ny = (g.ny() - 1) * k + 1;
        if nx.checked_mul(ny).is_none_or(|n| n > 50_000_000) {
            return Err(SimError::invalid(
                "terrain_subdivision",
                subdivision,
                format!(
                    "a collider of at most 50 million nodes (the {} x {} grid would give {} x {})",
                    g.nx(),
                    g.ny(),
                    nx,
                    ny
                ),
            ));
        }
        let resolution = g.resolution() / k as f64;
        let origin = g.origin();
        let mut heights = Vec::with_capacity(nx * ny);
        if k == 1 {
            heights.extend_from_slice(g.heights());
        } else {
            for iy in 0..ny {
                for ix in 0..nx {
                    let h = if ix % k == 0 && iy % k == 0 {
                        g.height_at_node(ix / k, iy / k)
                    } else {
                        let p = Point2::new(
                            origin[0] + ix as f64 * resolution,
                            origin[1] + iy as f64 * resolution,
                        );
                        field.height(p)
                    };
                    heights.push(h.unwrap_or(f64::NAN));
                }
            }
        }
        let (lo, _) = g.height_range();
        let pit = lo - UNKNOWN_PIT_DEPTH;
        for h in &mut heights {
            if h.is_nan() {
                *h = pit;
            }
        }
        Ok(ColliderGrid {
            nx,
            ny,
            resolution,
            origin,
            heights,
        })
    }

    /// The collider, with friction 0 and the `Max` combine rule: the contact friction is the
    /// robot part's own coefficient.
    pub fn collider(&self) -> Collider {
        let sx = (self.ny - 1) as f64 * self.resolution; // local x = world y
        let sz = (self.nx - 1) as f64 * self.resolution; // local z = world x
        let heights = Array2::new(self.nx, self.ny, self.heights.clone());
        let rotation = Rotation::from_xyzw(0.5, 0.5, 0.5, 0.5);
        let translation = Vector::new(self.origin[0] + 0.5 * sz, self.origin[1] + 0.5 * sx, 0.0);
        ColliderBuilder::heightfield_with_flags(
            heights,
            Vector::new(sx, 1.0, sz),
            HeightFieldFlags::FIX_INTERNAL_EDGES,
        )
        .position(Pose::from_parts(translation, rotation))
        .friction(0.0)
        .friction_combine_rule(CoefficientCombineRule::Max)
        .collision_groups(InteractionGroups::new(
            TERRAIN_GROUP,
            Group::ALL,
            InteractionTestMode::And,
        ))
        .build()
    }

    /// Height of the collider's triangle surface at `(x, y)` (the reference for the mapping
    /// test), `None` outside.
    #[cfg(test)]
    pub fn triangle_height(&self, x: f64, y: f64) -> Option<f64> {
        let fx = (x - self.origin[0]) / self.resolution;
        let fy = (y - self.origin[1]) / self.resolution;
        if !(fx >= 0.0 && fy >= 0.0 && fx <= (self.nx - 1) as f64 && fy <= (self.ny - 1) as f64) {
            return None;
        }
        let ix = (fx.floor() as usize).min(self.nx - 2);
        let iy = (fy.floor() as usize).min(self.ny - 2);
        let (u, v) = (fx - ix as f64, fy - iy as f64);
        let h = |i: usize, j: usize| self.heights[j * self.nx + i];
        let (h00, h10, h01, h11) = (h(ix, iy), h(ix + 1, iy), h(ix, iy + 1), h(ix + 1, iy + 1));
        Some(if u + v <= 1.0 {
            h00 + u * (h10 - h00) + v * (h01 - h00)
        } else {
            h11 + (1.0 - u) * (h01 - h11) + (1.0 - v) * (h10 - h11)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use roughplan_terrain::{ElevationGrid, Interpolation};

    fn rough_field(interp: Interpolation) -> Heightfield {
        // 6.3 m x 4.2 m at 0.3 m, origin off zero, a non-separable surface with an unknown node.
        let (nx, ny, r, o) = (22, 15, 0.3, [-2.7, 10.4]);
        let mut h = Vec::new();
        for iy in 0..ny {
            for ix in 0..nx {
                let (x, y) = (o[0] + ix as f64 * r, o[1] + iy as f64 * r);
                h.push(0.4 * (1.3 * x).sin() * (0.9 * y).cos() + 0.05 * x * y + 7.0);
            }
        }
        h[5 * nx + 17] = f64::NAN;
        Heightfield::new(
            ElevationGrid::from_heights(h, nx, ny, r, o).unwrap(),
            interp,
        )
    }

    /// Down-casts rays onto the collider in a world and returns (x, y, hit height) triples.
    fn ray_heights(collider: Collider, points: &[(f64, f64)]) -> Vec<Option<f64>> {
        let mut world = PhysicsWorld::new();
        world.colliders.insert(collider);
        world.step();
        points
            .iter()
            .map(|&(x, y)| {
                let top = 1000.0;
                let ray = Ray::new(Vector::new(x, y, top), Vector::new(0.0, 0.0, -1.0));
                world
                    .cast_ray(&ray, 2000.0, true, QueryFilter::default())
                    .map(|(_, toi)| top - toi)
            })
            .collect()
    }

    fn random_points(n: usize, field: &Heightfield, seed: u64) -> Vec<(f64, f64)> {
        let b = field.bounds();
        let mut state = seed;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| (b.min_x + b.width() * rnd(), b.min_y + b.height() * rnd()))
            .collect()
    }

    #[test]
    fn ray_casts_hit_the_grid_triangles_exactly() {
        let field = rough_field(Interpolation::Bilinear);
        let grid = ColliderGrid::new(&field, 1).unwrap();
        let pts = random_points(2000, &field, 7);
        let hits = ray_heights(grid.collider(), &pts);
        let mut known = 0;
        for (&(x, y), hit) in pts.iter().zip(&hits) {
            let hit = hit.unwrap_or_else(|| panic!("no hit at ({x}, {y})"));
            let reference = grid.triangle_height(x, y).unwrap();
            assert!(
                (hit - reference).abs() < 1e-9,
                "({x}, {y}): ray {hit}, triangles {reference}"
            );
            // Where the cell is known, the triangles are within the bilinear patch's twist of
            // the heightfield, and equal to it at the nodes.
            if let Some(h) = field.height(Point2::new(x, y)) {
                known += 1;
                assert!(
                    (hit - h).abs() < 0.02,
                    "({x}, {y}): ray {hit}, bilinear {h}"
                );
            }
        }
        assert!(known > 1800);
        // At the nodes the collider has the node heights. (The rays are cast 1e-6 m off the
        // node: a ray exactly through a vertex shared by six triangles may slip between them.)
        let g = field.grid();
        let e = 1e-6;
        let nodes: Vec<(usize, usize)> = (1..g.ny() - 1)
            .flat_map(|iy| (1..g.nx() - 1).map(move |ix| (ix, iy)))
            .collect();
        let probes: Vec<(f64, f64)> = nodes
            .iter()
            .map(|&(ix, iy)| {
                let p = g.node_position(ix, iy);
                (p[0] + e, p[1] + 0.5 * e)
            })
            .collect();
        let hits = ray_heights(grid.collider(), &probes);
        let pit = g.height_range().0 - UNKNOWN_PIT_DEPTH;
        for (&(ix, iy), hit) in nodes.iter().zip(&hits) {
            let expected = g.height_at_node(ix, iy).unwrap_or(pit);
            let hit = hit.unwrap_or_else(|| panic!("no hit near node ({ix}, {iy})"));
            // The pit's walls are steep (2 m over 0.3 m).
            assert!(
                (hit - expected).abs() < 1e-4,
                "node ({ix}, {iy}): {hit} vs {expected}"
            );
        }
    }

    #[test]
    fn subdivided_collider_follows_the_smooth_heightfield() {
        let field = rough_field(Interpolation::Bicubic);
        let pts: Vec<(f64, f64)> = random_points(1500, &field, 99)
            .into_iter()
            .filter(|&(x, y)| field.height(Point2::new(x, y)).is_some())
            .collect();
        let coarse = ColliderGrid::new(&field, 1).unwrap();
        let fine = ColliderGrid::new(&field, 4).unwrap();
        let err = |grid: &ColliderGrid| {
            let hits = ray_heights(grid.collider(), &pts);
            let mut worst: f64 = 0.0;
            for (&(x, y), hit) in pts.iter().zip(&hits) {
                let hit = hit.unwrap();
                assert!((hit - grid.triangle_height(x, y).unwrap()).abs() < 1e-9);
                // Known cells never touch the pit node, so the bound holds everywhere.
                let b = field.height(Point2::new(x, y)).unwrap();
                worst = worst.max((hit - b).abs());
            }
            worst
        };
        let (e1, e4) = (err(&coarse), err(&fine));
        assert!(e4 < 0.004, "subdivided: {e4}");
        assert!(e4 < e1 / 4.0, "coarse {e1}, subdivided {e4}");
    }

    #[test]
    fn oversized_subdivision_is_refused() {
        let field = rough_field(Interpolation::Bilinear);
        assert!(matches!(
            ColliderGrid::new(&field, 100_000),
            Err(SimError::InvalidParameter {
                name: "terrain_subdivision",
                ..
            })
        ));
    }
}
