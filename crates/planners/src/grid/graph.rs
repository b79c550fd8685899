//! The implicit 8-connected grid graph of a query: which nodes and edges are traversable.

use std::sync::atomic::{AtomicU16, Ordering};

use nalgebra::Point2;
use std::sync::Arc;

use roughplan_terrain::{Heightfield, PoseFrame, PreparedRobot, RobotCertificate};

use crate::limits::{PreparedLimits, robot_pose_violation};
use crate::{Limits, PlanError};

const ALLOWED: u8 = 1;
/// Side of the square blocks of nodes whose poses along one axis are computed together.
const POSE_TILE: usize = 16;
const NEAR_NO_GO: u8 = 2;

/// The 8 neighbour offsets `(dx, dy)`.
pub(crate) const NEIGHBOURS: [(isize, isize); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, 1),
    (1, -1),
    (-1, -1),
];

/// The grid graph of one query: node `k = iy * nx + ix` is traversable when its position is
/// ([`PreparedLimits::point_allowed`]); the edge between two traversable 8-neighbours is
/// traversable when the segment between them is ([`PreparedLimits::segment_allowed`]).
///
/// Per-node flags are computed once (one byte per node); edges are checked on demand with
/// shortcuts that give the same answer as `segment_allowed`: the known-area test reads the
/// one or two cells the edge runs through or along, and the no-go test only runs for edges
/// whose end lies in a zone's bounding box grown by one resolution. When the field is fully
/// known and there are no limits, everything is traversable and nothing is stored.
///
/// With a robot, an edge also needs every robot pose along it at its heading to keep the
/// robot's limits (the poses of `PreparedLimits::robot_violation`). The poses at the nodes
/// themselves are cached, computed lazily: a node has 8 edge headings, and the pose at yaw + π
/// stands on the same footprint as at yaw (the robot is symmetric), with roll and pitch of
/// opposite sign, so 4 poses per node answer all 8 headings (2 bytes per node).
#[derive(Debug)]
pub(crate) struct Graph<'a> {
    field: &'a Heightfield,
    nx: usize,
    ny: usize,
    limits: PreparedLimits,
    /// Empty when `trivial`.
    flags: Vec<u8>,
    trivial: bool,
    /// Per node, with a robot: bit `8 + axis` set once the pose along `axis` (0..4: headings
    /// 0, 45, 90 and 135 degrees) is known, bit `heading` (0..8, `axis + 4` for the opposite
    /// heading) set when the pose at that heading keeps the limits.
    poses: Vec<AtomicU16>,
    /// With a robot: the field's certificate of it (poses between nodes centred in a certified
    /// tile keep its limits at every heading and are not computed).
    certificate: Option<Arc<RobotCertificate>>,
    /// With a robot: the pose frames of the four axes.
    frames: Option<Box<[PoseFrame; 4]>>,
}

/// The heading index (0..8) of the grid step `(dx, dy)`: `axis + 4 * flip`.
#[inline]
fn heading_index(dx: isize, dy: isize) -> usize {
    match (dx.signum(), dy.signum()) {
        (1, 0) => 0,
        (1, 1) => 1,
        (0, 1) => 2,
        (-1, 1) => 3,
        (-1, 0) => 4,
        (-1, -1) => 5,
        (0, -1) => 6,
        _ => 7,
    }
}

impl<'a> Graph<'a> {
    /// Prepares the graph of `field` under `limits` (validated here).
    pub(crate) fn new(field: &'a Heightfield, limits: &Limits) -> Result<Self, PlanError> {
        let limits = limits.prepare()?;
        let g = field.grid();
        let (nx, ny) = (g.nx(), g.ny());
        if (nx as u64) * (ny as u64) >= u32::MAX as u64 {
            return Err(PlanError::invalid(
                "grid size",
                format!("{nx} x {ny} nodes"),
                format!("fewer than {} nodes (node indices are 32-bit)", u32::MAX),
            ));
        }
        let trivial = limits.is_unlimited() && field.is_fully_known();
        let mut flags = Vec::new();
        if !trivial {
            flags = vec![0u8; nx * ny];
            let margin = g.resolution() * (1.0 + 1e-9);
            for iy in 0..ny {
                for ix in 0..nx {
                    let [x, y] = g.node_position(ix, iy);
                    let p = Point2::new(x, y);
                    let allowed = if limits.max_slope_deg().is_none() {
                        // Same answer as `point_allowed`, without evaluating the interpolant: a
                        // node has a height when it is known and one of its cells is.
                        g.is_known(ix, iy)
                            && (field.cell_is_known(ix, iy)
                                || (ix > 0 && field.cell_is_known(ix - 1, iy))
                                || (iy > 0 && field.cell_is_known(ix, iy - 1))
                                || (ix > 0 && iy > 0 && field.cell_is_known(ix - 1, iy - 1)))
                            && limits.no_go_at(p).is_none()
                    } else {
                        g.is_known(ix, iy) && limits.point_allowed(field, p)
                    };
                    let near = limits.has_no_go() && limits.near_no_go(p, margin);
                    flags[iy * nx + ix] = ((allowed as u8) * ALLOWED) | ((near as u8) * NEAR_NO_GO);
                }
            }
        }
        let poses = if limits.robot().is_some() {
            (0..nx * ny).map(|_| AtomicU16::new(0)).collect()
        } else {
            Vec::new()
        };
        let certificate = limits.robot().map(|r| field.robot_certificate(r));
        let frames = limits.robot().map(|r| {
            Box::new(std::array::from_fn(|axis| {
                r.pose_frame(field, std::f64::consts::FRAC_PI_4 * axis as f64)
            }))
        });
        Ok(Graph {
            field,
            nx,
            ny,
            limits,
            flags,
            trivial,
            poses,
            certificate,
            frames,
        })
    }

    /// True when the robot's pose at node `k` = `(ix, iy)`, heading `heading` (0..8, in steps
    /// of 45 degrees from +x), keeps its limits (cached). The poses along one axis are computed
    /// for the node's whole block of `POSE_TILE`² nodes at once
    /// ([`PreparedRobot::node_poses_keep_limits`]: the decisions of `Robot::pose_keeps_limits` at the
    /// nodes, bit for bit).
    fn node_pose_allowed(
        &self,
        robot: &PreparedRobot,
        k: usize,
        (ix, iy): (usize, usize),
        heading: usize,
    ) -> bool {
        let axis = heading % 4;
        let bits = self.poses[k].load(Ordering::Relaxed);
        if bits & (1 << (8 + axis)) != 0 {
            return bits & (1 << heading) != 0;
        }
        let frames = self.frames.as_ref().expect("frames are built with a robot");
        let (x0, y0) = (ix - ix % POSE_TILE, iy - iy % POSE_TILE);
        let mut out = [None; POSE_TILE * POSE_TILE];
        robot.node_poses_keep_limits(
            self.field,
            &frames[axis],
            [x0, y0],
            [POSE_TILE, POSE_TILE],
            &mut out,
        );
        let (x1, y1) = ((x0 + POSE_TILE).min(self.nx), (y0 + POSE_TILE).min(self.ny));
        for y in y0..y1 {
            for x in x0..x1 {
                let mut new = 1u16 << (8 + axis);
                // The heading and the opposite one (the same footprint, roll and pitch change
                // sign); none where the footprint lacks terrain.
                if let Some([forward, back]) = out[(y - y0) * POSE_TILE + x - x0] {
                    new |= u16::from(forward) << axis | u16::from(back) << (axis + 4);
                }
                self.poses[y * self.nx + x].fetch_or(new, Ordering::Relaxed);
            }
        }
        self.poses[k].load(Ordering::Relaxed) & (1 << heading) != 0
    }

    /// The robot's poses along the edge `a → b` keep its limits: the two nodes' (cached) at
    /// the edge's heading, and any in between when the edge is longer than the pose spacing.
    fn edge_poses_allowed(
        &self,
        robot: &PreparedRobot,
        ka: usize,
        kb: usize,
        a: (usize, usize),
        b: (usize, usize),
    ) -> bool {
        let (dx, dy) = (b.0 as isize - a.0 as isize, b.1 as isize - a.1 as isize);
        let heading = heading_index(dx, dy);
        if !self.node_pose_allowed(robot, ka, a, heading)
            || !self.node_pose_allowed(robot, kb, b, heading)
        {
            return false;
        }
        let g = self.field.grid();
        let [ax, ay] = g.node_position(a.0, a.1);
        let [bx, by] = g.node_position(b.0, b.1);
        let (pa, pb) = (Point2::new(ax, ay), Point2::new(bx, by));
        let mut poses = Limits::robot_poses(robot, pa, pb);
        let n = poses.size_hint().0;
        // The first and the last pose are the nodes'.
        poses.next();
        // Every pose of the edge has its heading: one frame for them all.
        let mut frame = None;
        poses.take(n.saturating_sub(2)).all(|(p, yaw)| {
            self.certificate
                .as_ref()
                .is_some_and(|c| c.certifies(self.field, p))
                || robot_pose_violation(
                    robot,
                    self.field,
                    p,
                    frame.get_or_insert_with(|| robot.pose_frame(self.field, yaw)),
                )
                .is_none()
        })
    }

    /// Columns.
    #[inline]
    pub(crate) fn nx(&self) -> usize {
        self.nx
    }

    /// Rows.
    #[inline]
    pub(crate) fn ny(&self) -> usize {
        self.ny
    }

    /// The prepared limits.
    pub(crate) fn limits(&self) -> &PreparedLimits {
        &self.limits
    }

    /// True when every node and edge is traversable.
    #[inline]
    pub(crate) fn is_trivial(&self) -> bool {
        self.trivial
    }

    /// True when node `k` is traversable.
    #[inline]
    pub(crate) fn node_allowed(&self, k: usize) -> bool {
        self.trivial || self.flags[k] & ALLOWED != 0
    }

    /// True when the edge between the traversable 8-neighbours `a` (index `ka`) and `b`
    /// (index `kb`) is traversable.
    #[inline]
    pub(crate) fn edge_allowed(
        &self,
        ka: usize,
        kb: usize,
        a: (usize, usize),
        b: (usize, usize),
    ) -> bool {
        if self.trivial {
            return true;
        }
        let f = self.field;
        if !f.is_fully_known() {
            let (cx, cy) = (a.0.min(b.0), a.1.min(b.1));
            let known = if a.0 != b.0 && a.1 != b.1 {
                f.cell_is_known(cx, cy)
            } else if a.1 == b.1 {
                f.cell_is_known(cx, cy) || (cy > 0 && f.cell_is_known(cx, cy - 1))
            } else {
                f.cell_is_known(cx, cy) || (cx > 0 && f.cell_is_known(cx - 1, cy))
            };
            if !known {
                return false;
            }
        }
        if !self.point_limits_allow_edge(ka, kb, a, b) {
            return false;
        }
        match self.limits.robot() {
            Some(robot) => self.edge_poses_allowed(robot, ka, kb, a, b),
            None => true,
        }
    }

    /// The slope limit and the no-go zones allow the edge (the known area checked already).
    #[inline]
    fn point_limits_allow_edge(
        &self,
        ka: usize,
        kb: usize,
        a: (usize, usize),
        b: (usize, usize),
    ) -> bool {
        let f = self.field;
        let near = (self.flags[ka] | self.flags[kb]) & NEAR_NO_GO != 0;
        if self.limits.max_slope_deg().is_none() && !near {
            return true;
        }
        if !near
            && let Some(limit) = self.limits.slope_limit()
            && self.edge_cell_within(a, b, limit)
        {
            return true;
        }
        let g = f.grid();
        let [ax, ay] = g.node_position(a.0, a.1);
        let [bx, by] = g.node_position(b.0, b.1);
        let (pa, pb) = (Point2::new(ax, ay), Point2::new(bx, by));
        self.limits.slope_between_allowed(f, pa, pb) && !(near && self.limits.crosses_no_go(pa, pb))
    }

    /// True when the cell in which the heightfield evaluates the edge `a → b` (its own cell for
    /// a diagonal; for an edge along a grid line the cell above or right of it, else the one
    /// below or left, as `Heightfield::sample` picks) is proven within `limit` by its
    /// gradient bound. False means "not proven here", not "exceeds".
    #[inline]
    fn edge_cell_within(
        &self,
        a: (usize, usize),
        b: (usize, usize),
        limit: &roughplan_terrain::SlopeLimit,
    ) -> bool {
        let f = self.field;
        let (cx, cy) = (a.0.min(b.0), a.1.min(b.1));
        if a.0 != b.0 && a.1 != b.1 {
            return f.cell_within(cx, cy, limit);
        }
        // Along a grid line: the cell `locate` picks (clamped at the last row or column), or
        // its neighbour across the line when that one is unknown.
        let (px, py, ox, oy) = if a.1 == b.1 {
            let py = cy.min(self.ny - 2);
            (cx, py, cx, cy.wrapping_sub(1))
        } else {
            let px = cx.min(self.nx - 2);
            (px, cy, cx.wrapping_sub(1), cy)
        };
        if f.cell_is_known(px, py) {
            f.cell_within(px, py, limit)
        } else {
            (ox, oy) != (px, py) && f.cell_within(ox, oy, limit)
        }
    }

    /// Calls `f(a, b)` once for every traversable edge, in one of its two directions.
    pub(crate) fn for_each_edge(
        &self,
        field: &Heightfield,
        mut f: impl FnMut((usize, usize), (usize, usize)),
    ) {
        debug_assert!(std::ptr::eq(field, self.field));
        let nx = self.nx;
        for iy in 0..self.ny {
            for ix in 0..nx {
                let ka = iy * nx + ix;
                if !self.node_allowed(ka) {
                    continue;
                }
                for (dx, dy) in [(1isize, 0isize), (0, 1), (1, 1), (-1, 1)] {
                    let (Some(jx), jy) = (ix.checked_add_signed(dx), iy + dy as usize) else {
                        continue;
                    };
                    if jx >= nx || jy >= self.ny {
                        continue;
                    }
                    let kb = jy * nx + jx;
                    if self.node_allowed(kb) && self.edge_allowed(ka, kb, (ix, iy), (jx, jy)) {
                        f((ix, iy), (jx, jy));
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::test_support::field_of;
    use roughplan_terrain::{ElevationGrid, Interpolation, Robot};

    /// With a robot, the cached per-node, per-heading poses give every edge the same answer as
    /// the public segment check, direction by direction (uphill and downhill differ).
    #[test]
    fn robot_edges_agree_with_the_segment_check() {
        let field = field_of(
            |x, y| 0.25 * (1.3 * x).sin() * (0.9 * y).cos() + 0.3 * x,
            31,
            0.1,
            [0.0, 0.0],
            Interpolation::Bicubic,
        );
        let robot = Robot {
            max_pitch_up_deg: 22.0,
            max_pitch_down_deg: 30.0,
            max_roll_deg: 12.0,
            ..Robot::default()
        };
        let limits = Limits::none().with_robot(robot).unwrap();
        let graph = Graph::new(&field, &limits).unwrap();
        let g = field.grid();
        let pos = |ix: usize, iy: usize| {
            let [x, y] = g.node_position(ix, iy);
            Point2::new(x, y)
        };
        let (mut allowed, mut refused, mut one_way) = (0, 0, 0);
        for iy in 0..g.ny() {
            for ix in 0..g.nx() {
                for (dx, dy) in NEIGHBOURS {
                    let (Some(jx), Some(jy)) =
                        (ix.checked_add_signed(dx), iy.checked_add_signed(dy))
                    else {
                        continue;
                    };
                    if jx >= g.nx() || jy >= g.ny() {
                        continue;
                    }
                    let (ka, kb) = (g.index(ix, iy), g.index(jx, jy));
                    let fast = graph.edge_allowed(ka, kb, (ix, iy), (jx, jy));
                    assert_eq!(
                        fast,
                        limits.segment_allowed(&field, pos(ix, iy), pos(jx, jy)),
                        "edge ({ix}, {iy}) -> ({jx}, {jy})"
                    );
                    if fast {
                        allowed += 1;
                        if !graph.edge_allowed(kb, ka, (jx, jy), (ix, iy)) {
                            one_way += 1;
                        }
                    } else {
                        refused += 1;
                    }
                }
            }
        }
        assert!(
            allowed > 100 && refused > 100 && one_way > 10,
            "{allowed} {refused} {one_way}"
        );
    }

    /// Every node flag and every edge answer equals the public, unoptimised limit checks.
    #[test]
    fn shortcuts_agree_with_the_limit_checks() {
        let (nx, ny, r) = (13usize, 11usize, 0.5);
        let mut h = Vec::new();
        for iy in 0..ny {
            for ix in 0..nx {
                let (x, y) = (ix as f64 * r, iy as f64 * r);
                h.push(if (ix * 7 + iy * 3) % 11 == 0 {
                    f64::NAN
                } else {
                    (1.7 * x).sin() * (1.1 * y).cos() * 0.8
                });
            }
        }
        let field = Heightfield::new(
            ElevationGrid::from_heights(h, nx, ny, r, [1.0, -2.0]).unwrap(),
            Interpolation::Bicubic,
        );
        let zone = vec![
            Point2::new(2.6, -0.4),
            Point2::new(4.1, 0.3),
            Point2::new(3.0, 1.7),
        ];
        let full = field_of(
            |x, y| 0.3 * (x * y).sin(),
            9,
            0.5,
            [0.0, 0.0],
            Interpolation::Bilinear,
        );
        for (field, limits) in [
            (&field, Limits::none()),
            (&field, Limits::new(Some(35.0), vec![]).unwrap()),
            (&field, Limits::new(None, vec![zone.clone()]).unwrap()),
            (&field, Limits::new(Some(40.0), vec![zone]).unwrap()),
            (&full, Limits::none()),
            (&full, Limits::new(Some(20.0), vec![]).unwrap()),
        ] {
            let graph = Graph::new(field, &limits).unwrap();
            let g = field.grid();
            let pos = |ix: usize, iy: usize| {
                let [x, y] = g.node_position(ix, iy);
                Point2::new(x, y)
            };
            let (mut nodes, mut edges) = (0, 0);
            for iy in 0..g.ny() {
                for ix in 0..g.nx() {
                    let ka = g.index(ix, iy);
                    assert_eq!(
                        graph.node_allowed(ka),
                        limits.point_allowed(field, pos(ix, iy)),
                        "node ({ix}, {iy})"
                    );
                    nodes += graph.node_allowed(ka) as usize;
                    if !graph.node_allowed(ka) {
                        continue;
                    }
                    for (dx, dy) in NEIGHBOURS {
                        let (Some(jx), Some(jy)) =
                            (ix.checked_add_signed(dx), iy.checked_add_signed(dy))
                        else {
                            continue;
                        };
                        if jx >= g.nx() || jy >= g.ny() || !graph.node_allowed(g.index(jx, jy)) {
                            continue;
                        }
                        let fast = graph.edge_allowed(ka, g.index(jx, jy), (ix, iy), (jx, jy));
                        assert_eq!(
                            fast,
                            limits.segment_allowed(field, pos(ix, iy), pos(jx, jy)),
                            "edge ({ix}, {iy}) -> ({jx}, {jy})"
                        );
                        edges += fast as usize;
                    }
                }
            }
            let mut once = 0;
            graph.for_each_edge(field, |_, _| once += 1);
            assert_eq!(2 * once, edges);
            assert!(nodes > 10 && edges > 10, "{limits:?}: {nodes} {edges}");
        }
    }
}
