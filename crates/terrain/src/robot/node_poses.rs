//! The robot's poses at grid nodes, a block of nodes at a time: the grid planners' pose cache.
//!
//! At a node the pose's centre has no remainder in the grid (see [`PoseFrame`]), so every
//! sample of a heading lies at the same cell offset and the same fractions from every node.
//! Over a block of nodes each sample's height is then one bilinear interpolation per node with
//! constant weights, computed for a row of nodes in one loop (which vectorises), in exactly
//! the arithmetic of `Heightfield::node_bilinear_located`: the heights, and so the decisions,
//! are bit for bit those of [`Robot::pose_keeps_limits_in`] at the nodes.

use nalgebra::Point2;

use super::PoseBounds;
use super::plane::Plane;
use super::pose::PreparedRobot;
#[cfg(test)]
use super::pose::{BELLY, Belly, Placed};
use super::pose::{NEIGHBOURS, PATCH_ALONG, PATCH_SAMPLES, PoseFrame, SAMPLES, WHEEL_COUNT};
use crate::Heightfield;
use crate::heightfield::floor_i64;

/// Nodes per row of a block computed in one pass.
const ROW: usize = 16;

impl PreparedRobot {
    /// The decisions of [`Robot::pose_keeps_limits_in`] at the nodes `(ix, iy)`,
    /// `ix0 <= ix < ix0 + w`, `iy0 <= iy < iy0 + h` (clipped to the grid), heading as `frame`:
    /// `out[(iy - iy0) * w + ix - ix0]` is `Some([forward, backward])`, or `None` where the
    /// footprint lacks terrain (the pose's error); entries of nodes outside the grid are left
    /// as they are. `out` must hold `w * h` entries.
    ///
    /// For the nodes of the block whose samples all lie inside the grid the heights come from
    /// the batched rows when those samples read known cells only (then true is returned);
    /// every other node's pose is computed alone.
    pub fn node_poses_keep_limits(
        &self,
        field: &Heightfield,
        frame: &PoseFrame,
        origin: [usize; 2],
        size: [usize; 2],
        out: &mut [Option<[bool; 2]>],
    ) -> bool {
        let w = size[0];
        assert!(
            out.len() >= w * size[1],
            "{} entries for {} x {} nodes",
            out.len(),
            size[0],
            size[1]
        );
        let mut keeps = [[false; 2]; ROW];
        let mut scratch = RowScratch {
            tops: [[0.0; ROW]; WHEEL_COUNT],
            planes: [[[0.0; ROW]; 3]; 20],
            gaps: [[0.0; ROW]; WHEEL_COUNT],
        };
        self.each_block_row(field, frame, origin, size, |visit| match visit {
            Visit::Alone([x, y], p) => {
                out[y * w + x] = self.pose_keeps_limits_in(field, p, frame).ok();
            }
            Visit::Row([x0, y], rows, n, batched) => {
                self.row_keeps_limits(rows, n, &mut scratch, &mut keeps);
                for (i, (&keeps, &batched)) in keeps.iter().zip(batched).enumerate() {
                    if batched {
                        out[y * w + x0 + i] = Some(keeps);
                    }
                }
            }
        })
    }

    /// The decisions of `PreparedRobot::placed_keeps_limits` for the nodes of a row from
    /// their samples' heights (`rows[s][i]`: sample `s` of node `i`), computed in loops over
    /// the row's nodes: the wheel centres on their patches, each candidate plane of the
    /// resting plane ([`Facets::row_planes`]), the choice among them per node (the very code
    /// of [`Facets::resting_plane`]), then the gaps, step, tilt and the belly's clearance, by
    /// the rounded operations of [`Placed::new`], [`Placed::pose`] and [`Placed::clearance`];
    /// the limits are judged by [`Robot::bounds_violation`] on the bounds
    /// [`PoseBounds::of`] gives for the pose and its reverse, so each decision is exactly
    /// `violation(&pose).is_none()`. The roughness, which no limit reads, and the rest of the
    /// pose are not computed.
    #[inline(always)]
    fn row_keeps_limits(
        &self,
        rows: &[[f64; ROW]; SAMPLES],
        n: usize,
        scratch: &mut RowScratch,
        keeps: &mut [[bool; 2]; ROW],
    ) {
        let RowScratch { tops, planes, gaps } = scratch;
        const ALONG: usize = PATCH_ALONG.len();
        // Each wheel's centre: the highest of its patch's samples lifted (`Placed::new`).
        for (w, top) in tops.iter_mut().enumerate() {
            *top = [f64::NEG_INFINITY; ROW];
            for (row, lift) in rows[w * ALONG..(w + 1) * ALONG].iter().zip(&self.lifts) {
                for (t, h) in top.iter_mut().zip(row) {
                    *t = above(*t, h + lift);
                }
            }
        }
        // The resting plane: every candidate for the row, then the choice per node.
        self.facets.row_planes(tops, planes);
        let (mut pa, mut pb, mut pc) = ([0.0; ROW], [0.0; ROW], [0.0; ROW]);
        for m in 0..n {
            let z = std::array::from_fn(|w| tops[w][m]);
            let plane = self.facets.choose(&z, |t| Plane {
                a: planes[t][0][m],
                b: planes[t][1][m],
                c: planes[t][2][m],
            });
            (pa[m], pb[m], pc[m]) = (plane.a, plane.b, plane.c);
        }
        // The gaps below the plane and the largest step between neighbours (`Placed::pose`).
        let uv = self.wheel_xy();
        for ((g, top), [u, v]) in gaps.iter_mut().zip(tops.iter()).zip(uv) {
            for m in 0..ROW {
                g[m] = pa[m] + pb[m] * u + pc[m] * v - top[m];
            }
        }
        let mut step = [0.0f64; ROW];
        for &(i, j) in &NEIGHBOURS {
            for m in 0..ROW {
                step[m] = above(step[m], (gaps[i][m] - gaps[j][m]).abs());
            }
        }
        // The belly's clearance (`Placed::clearance` on the heights).
        let mut tilt_cos = [0.0; ROW];
        let mut bottom_offset = [0.0; ROW];
        let lowered = self.ground_clearance - self.wheel_radius;
        for m in 0..ROW {
            tilt_cos[m] = 1.0 / (1.0 + pb[m] * pb[m] + pc[m] * pc[m]).sqrt();
            bottom_offset[m] = lowered / tilt_cos[m];
        }
        let mut clearance = [f64::INFINITY; ROW];
        for (&(u, v), row) in self.belly_uv.iter().zip(&rows[PATCH_SAMPLES..]) {
            for m in 0..ROW {
                let bottom = pa[m] + pb[m] * u + pc[m] * v + bottom_offset[m];
                clearance[m] = below(clearance[m], (bottom - row[m]) * tilt_cos[m]);
            }
        }
        // The limits (`PreparedRobot::placed_keeps_limits`).
        for m in 0..n {
            let (b, c) = (pb[m], pc[m]);
            let roll_deg = (c / (1.0 + b * b).sqrt()).atan().to_degrees();
            let pitch_deg = b.atan().to_degrees();
            let bounds = |clearance: f64| {
                let forward = PoseBounds {
                    roll_deg: roll_deg.abs(),
                    pitch_up_deg: pitch_deg,
                    pitch_down_deg: -pitch_deg,
                    step: step[m],
                    roughness: 0.0,
                    clearance,
                };
                // `PoseBounds::of` the reversed pose: roll and pitch of opposite sign.
                let backward = PoseBounds {
                    roll_deg: (-roll_deg).abs(),
                    pitch_up_deg: -pitch_deg,
                    pitch_down_deg: -(-pitch_deg),
                    ..forward
                };
                [forward, backward]
            };
            let other = bounds(f64::INFINITY).map(|b| self.bounds_violation(&b).is_none());
            keeps[m] = if other == [false, false] {
                other
            } else {
                let [f, r] = bounds(clearance[m]).map(|b| self.bounds_violation(&b).is_none());
                [other[0] && f, other[1] && r]
            };
        }
    }

    /// The block's nodes (clipped to the grid), visited once each: a row of up to [`ROW`]
    /// nodes with the heights of their samples (`Visit::Row`, its nodes marked where they
    /// are batched) or a node to be computed alone (`Visit::Alone`). True when some nodes
    /// were batched.
    #[inline(always)]
    fn each_block_row(
        &self,
        field: &Heightfield,
        frame: &PoseFrame,
        [ix0, iy0]: [usize; 2],
        [w, h]: [usize; 2],
        mut each: impl FnMut(Visit<'_>),
    ) -> bool {
        let g = field.grid();
        let (nx, ny) = (g.nx(), g.ny());
        let (w1, h1) = (w.min(nx.saturating_sub(ix0)), h.min(ny.saturating_sub(iy0)));
        let node = |ix: usize, iy: usize| {
            let [x, y] = g.node_position(ix, iy);
            Point2::new(x, y)
        };
        let frame = self.frame_on(field, frame);
        let frame: &PoseFrame = &frame;
        // Each sample's cell offset and fractions at a node.
        let mut cells = [[0i64; 2]; SAMPLES];
        let mut fracs = [[0.0f64; 2]; SAMPLES];
        for ((d, c), f) in frame.steps.iter().zip(&mut cells).zip(&mut fracs) {
            // `0.0 + d` as the general location computes it for a remainder of zero.
            let (x, y) = (0.0 + d[0], 0.0 + d[1]);
            let (jx, jy) = (floor_i64(x), floor_i64(y));
            *c = [jx, jy];
            *f = [x - jx as f64, y - jy as f64];
        }
        let lo = |a: usize| cells.iter().map(|c| c[a]).min().unwrap_or(0);
        let hi = |a: usize| cells.iter().map(|c| c[a]).max().unwrap_or(0);
        let (x_lo, x_hi, y_lo, y_hi) = (lo(0), hi(0), lo(1), hi(1));
        // The nodes of the block whose samples all lie in the grid's cells: `xs` × `ys`.
        let span = |i0: usize, n: usize, lo: i64, hi: i64, count: usize| {
            let first = (-lo).max(i0 as i64).min((i0 + n) as i64);
            let last = (count as i64 - 2 - hi).min((i0 + n) as i64 - 1);
            (first as usize - i0, (last + 1).max(first) as usize - i0)
        };
        // (A footprint of more than 2^40 cells, absurd as it is, is computed alone.)
        const FAR: u64 = 1 << 40;
        let near = [x_lo, x_hi, y_lo, y_hi]
            .iter()
            .all(|c| c.unsigned_abs() < FAR);
        let (xs, ys) = if near {
            (span(ix0, w1, x_lo, x_hi, nx), span(iy0, h1, y_lo, y_hi, ny))
        } else {
            ((0, 0), (0, 0))
        };
        // Batched where those nodes' samples read known cells only.
        let batched = xs.0 < xs.1
            && ys.0 < ys.1
            && field.unknown_cells_in(
                ((ix0 + xs.0) as i64 + x_lo) as usize,
                ((iy0 + ys.0) as i64 + y_lo) as usize,
                ((ix0 + xs.1) as i64 + x_hi) as usize,
                ((iy0 + ys.1) as i64 + y_hi) as usize,
            ) == 0;
        let (xs, ys) = if batched { (xs, ys) } else { ((0, 0), (0, 0)) };
        // The others alone.
        for y in 0..h1 {
            for x in 0..w1 {
                if !(ys.0 <= y && y < ys.1 && xs.0 <= x && x < xs.1) {
                    each(Visit::Alone([x, y], node(ix0 + x, iy0 + y)));
                }
            }
        }
        if !batched {
            return false;
        }
        let heights = g.heights();
        let mut rows = [[0.0f64; ROW]; SAMPLES];
        for y in ys.0..ys.1 {
            let iy = iy0 + y;
            for x0 in (xs.0..xs.1).step_by(ROW) {
                let n = ROW.min(xs.1 - x0);
                let ix = ix0 + x0;
                for ((c, f), row) in cells.iter().zip(&fracs).zip(&mut rows) {
                    let k = (iy as i64 + c[1]) as usize * nx + (ix as i64 + c[0]) as usize;
                    bilinear_row(heights, k, nx, *f, &mut row[..n]);
                }
                let mut batched = [false; ROW];
                for (i, batched) in batched[..n].iter_mut().enumerate() {
                    let p = node(ix + i, iy);
                    // The general pose's centre must be this node with no remainder (true on
                    // any sane grid; a node too far from the origin for its coordinates to
                    // snap is computed alone).
                    *batched =
                        field.centre_split(p) == Some(([(ix + i) as i64, iy as i64], [0.0, 0.0]));
                    if !*batched {
                        each(Visit::Alone([x0 + i, y], p));
                    }
                }
                each(Visit::Row([x0, y], &rows, n, &batched));
            }
        }
        true
    }
}

/// `t.max(x)` where `t` is not NaN and, if zero, `x` is not a zero of the other sign: `x`
/// where it is greater, else `t` (a NaN `x` leaves `t`, as `max` does). One `maxpd` in a
/// vectorised loop, where `max` also sorts out NaN operands. The row's maxima meet these
/// conditions: they start at −∞ (wheel tops: a sample plus its lift, which is never −0 since
/// the lift is at least +0) or at +0 (the step: absolute values, never −0).
#[inline(always)]
fn above(t: f64, x: f64) -> f64 {
    if x > t { x } else { t }
}

/// `t.min(x)` where `t` is not NaN, up to the sign of a zero result: `x` where it is less,
/// else `t`. The clearance starts at +∞; a zero clearance of either sign is judged alike
/// (`clearance < min_clearance`), so the decisions are `min`'s.
#[inline(always)]
fn below(t: f64, x: f64) -> f64 {
    if x < t { x } else { t }
}

/// The working arrays of [`PreparedRobot::row_keeps_limits`] (kept over a block's rows).
struct RowScratch {
    tops: [[f64; ROW]; WHEEL_COUNT],
    planes: [[[f64; ROW]; 3]; 20],
    gaps: [[f64; ROW]; WHEEL_COUNT],
}

/// A visit of [`PreparedRobot::each_block_row`].
enum Visit<'a> {
    /// A node (its place in the block and its position) whose pose is computed alone.
    Alone([usize; 2], Point2<f64>),
    /// The `n` nodes of a row from the block's place `[x0, y]` on: their samples' heights
    /// (`rows[s][i]`, sample `s` of node `x0 + i`; the entries past `n` are stale) and which
    /// of them are batched (the others are visited alone).
    Row(
        [usize; 2],
        &'a [[f64; ROW]; SAMPLES],
        usize,
        &'a [bool; ROW],
    ),
}

#[cfg(test)]
impl PreparedRobot {
    /// For each node of the block (clipped to the grid), `each([x, y], p, placed)` with its
    /// place in the block, its position and its wheels placed from the batched rows (the way
    /// a single pose places them), or `None` where the node's pose is computed alone. True
    /// when some nodes were batched.
    fn each_node_placed(
        &self,
        field: &Heightfield,
        frame: &PoseFrame,
        origin: [usize; 2],
        size: [usize; 2],
        mut each: impl FnMut([usize; 2], Point2<f64>, Option<&Placed>),
    ) -> bool {
        let g = field.grid();
        self.each_block_row(field, frame, origin, size, |visit| match visit {
            Visit::Alone(at, p) => each(at, p, None),
            Visit::Row([x0, y], rows, n, batched) => {
                for i in (0..n).filter(|&i| batched[i]) {
                    let [x, y] = [x0 + i, y];
                    let [px, py] = g.node_position(origin[0] + x, origin[1] + y);
                    let sample: [f64; SAMPLES] = std::array::from_fn(|s| rows[s][i]);
                    let mut belly = [0.0; BELLY];
                    belly.copy_from_slice(&sample[PATCH_SAMPLES..]);
                    let placed = Placed::new(self, &sample, Belly::Heights(belly));
                    each([x, y], Point2::new(px, py), Some(&placed));
                }
            }
        })
    }
}

/// `out[i]` = the nodes' bilinear interpolant at fractions `(fu, fv)` of the cell whose lower
/// left node is `k + i`: `(1 − fv) · ((1 − fu) h00 + fu h10) + fv · ((1 − fu) h01 + fu h11)`,
/// the operations and their order of `Heightfield::node_bilinear_located`.
#[inline(always)]
fn bilinear_row(h: &[f64], k: usize, nx: usize, [fu, fv]: [f64; 2], out: &mut [f64]) {
    let n = out.len();
    let (r0, r1) = (&h[k..k + n + 1], &h[k + nx..k + nx + n + 1]);
    let (gu, gv) = (1.0 - fu, 1.0 - fv);
    for ((((o, &h00), &h10), &h01), &h11) in out
        .iter_mut()
        .zip(&r0[..n])
        .zip(&r0[1..])
        .zip(&r1[..n])
        .zip(&r1[1..])
    {
        let a = gu * h00 + fu * h10;
        let b = gu * h01 + fu * h11;
        *o = gv * a + fv * b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::unit as rng;
    use crate::{ElevationGrid, Interpolation, Robot, RobotPose};

    fn bits(q: &RobotPose) -> Vec<u64> {
        let mut v = vec![q.x, q.y, q.yaw, q.height, q.roll_deg, q.pitch_deg];
        v.extend([q.step, q.clearance, q.roughness]);
        v.extend(q.wheel_support);
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// The row decisions are [`PreparedRobot::placed_keeps_limits`]'s on the same heights,
    /// node by node, for heights made to tie and to sit on the limits: random; from a handful
    /// of values (equal wheel tops, so resting-plane candidates of equal height and tilt);
    /// planes (every candidate gives the same height over the centre); planes with one wheel
    /// raised by a step near `max_step`; random rows with the limits set to the row's own
    /// roll, pitch, step or clearance at one node (a decision on the boundary). Deliberately
    /// breaking a rounding (`a + (b u + c v)` for a gap, a step scaled by 1 + 1e-15) fails it.
    #[test]
    fn row_decisions_are_the_placed_decisions() {
        let mut rnd = rng(1313);
        let grid = ElevationGrid::from_heights(vec![0.0; 16], 4, 4, 0.1, [0.0, 0.0]).unwrap();
        let field = Heightfield::new(grid, Interpolation::Bilinear);
        let mut scratch = RowScratch {
            tops: [[0.0; ROW]; WHEEL_COUNT],
            planes: [[[0.0; ROW]; 3]; 20],
            gaps: [[0.0; ROW]; WHEEL_COUNT],
        };
        let (mut kept, mut failed, mut boundary) = (0, 0, 0);
        for case in 0..4000 {
            let mut robot = Robot::default();
            if case % 3 == 1 {
                robot.wheelbase *= 0.5 + rnd();
                robot.track_width = robot.wheel_width + 0.4 * rnd() + 0.05;
                robot.wheel_radius *= 0.5 + rnd();
            }
            robot.max_roll_deg = 1.0 + 30.0 * rnd();
            robot.max_pitch_up_deg = 1.0 + 30.0 * rnd();
            robot.max_pitch_down_deg = 1.0 + 30.0 * rnd();
            robot.max_step = 0.001 + 0.1 * rnd();
            robot.min_clearance = robot.ground_clearance * rnd();
            let uv = robot.wheel_xy();
            let prepared = robot.prepare();
            let (a, b, c) = (rnd() - 0.5, rnd() - 0.5, rnd() - 0.5);
            let raised = (rnd() * 6.0) as usize;
            let mut rows = [[0.0f64; ROW]; SAMPLES];
            for (s, row) in rows.iter_mut().enumerate() {
                let (u, v) = if s < PATCH_SAMPLES {
                    let w = s / PATCH_ALONG.len();
                    (uv[w][0], uv[w][1])
                } else {
                    prepared.belly_uv[s - PATCH_SAMPLES]
                };
                for h in row.iter_mut() {
                    *h = match case % 5 {
                        0 | 4 => 0.3 * (rnd() - 0.5),
                        1 => [0.0, 0.05, 0.1][(rnd() * 3.0) as usize],
                        2 => a + b * u + c * v,
                        _ => {
                            let lift = if s / PATCH_ALONG.len() == raised && s < PATCH_SAMPLES {
                                2.0 * robot.max_step * (0.9 + 0.2 * rnd())
                            } else {
                                0.0
                            };
                            a + b * u + c * v + lift
                        }
                    };
                }
            }
            let placed_keeps = |prepared: &PreparedRobot, m: usize| {
                let sample: [f64; SAMPLES] = std::array::from_fn(|s| rows[s][m]);
                let mut belly = [0.0; BELLY];
                belly.copy_from_slice(&sample[PATCH_SAMPLES..]);
                let placed = Placed::new(prepared, &sample, Belly::Heights(belly));
                let c = placed.clearance(prepared, &prepared.belly_uv, &field, None);
                let pose = placed.pose(prepared, Point2::new(0.0, 0.0), 0.0, c);
                (
                    prepared.placed_keeps_limits(&field, &placed, Point2::origin(), 0.0),
                    pose,
                )
            };
            // A limit set to a node's own value: the decision on the boundary.
            let prepared = if case % 5 == 4 {
                let (_, pose) = placed_keeps(&prepared, (rnd() * ROW as f64) as usize);
                let mut robot = robot;
                match case % 4 {
                    0 => robot.max_roll_deg = pose.roll_deg.abs(),
                    1 if pose.pitch_deg > 0.0 => robot.max_pitch_up_deg = pose.pitch_deg,
                    1 => robot.max_pitch_down_deg = -pose.pitch_deg,
                    2 => robot.max_step = pose.step,
                    _ => robot.min_clearance = pose.clearance.max(0.0),
                }
                boundary += 1;
                robot.prepare()
            } else {
                prepared
            };
            let n = 1 + case % ROW;
            let mut keeps = [[true, false]; ROW];
            prepared.row_keeps_limits(&rows, n, &mut scratch, &mut keeps);
            for (m, keeps) in keeps[..n].iter().enumerate() {
                let (plain, _) = placed_keeps(&prepared, m);
                assert_eq!(*keeps, plain, "case {case} node {m}");
                kept += keeps.iter().filter(|&&k| k).count();
                failed += keeps.iter().filter(|&&k| !k).count();
            }
        }
        assert!(
            kept > 3000 && failed > 3000 && boundary > 500,
            "{kept} {failed}"
        );
    }

    /// The batched poses at nodes are bit for bit the general pose at the node's position
    /// (every value of the pose), and the batched decisions the general decisions, on random
    /// rough terrains (both interpolants, unknown nodes, offsets up to 3 km), random robots and
    /// limits, resolutions from 2 cm to 0.3 m, at the four grid axes and at random headings,
    /// for blocks anywhere (inside, across the border, partly outside the grid). A fraction
    /// off by 1e-9 or a cell offset off by one fails it.
    #[test]
    fn batched_node_poses_are_the_general_poses_bit_for_bit() {
        let mut rnd = rng(2026);
        let (mut batched, mut alone, mut kept, mut failed, mut errors) = (0, 0, 0, 0, 0);
        for case in 0..48 {
            let n = 24 + (rnd() * 30.0) as usize;
            let res = [0.02, 0.05, 0.1, 0.3][case % 4];
            let offset = if case % 3 == 0 {
                3000.0 * (rnd() - 0.5)
            } else {
                0.0
            };
            let amp = [0.01, 0.05, 0.15][(case / 4) % 3];
            let (f1, f2, ph) = (1.0 + 6.0 * rnd(), 1.0 + 6.0 * rnd(), 6.0 * rnd());
            let mut hs = Vec::with_capacity(n * n);
            for iy in 0..n {
                for ix in 0..n {
                    let (x, y) = (ix as f64 * res, iy as f64 * res);
                    let z = amp * ((f1 * x + ph).sin() * (f2 * y).cos() + 0.5 * (rnd() - 0.5));
                    hs.push(offset + z);
                }
            }
            if case % 4 == 1 {
                for _ in 0..3 {
                    let k = (rnd() * (n * n) as f64) as usize;
                    hs[k] = f64::NAN;
                }
            }
            let interpolation = if case % 2 == 0 {
                Interpolation::Bicubic
            } else {
                Interpolation::Bilinear
            };
            let origin = [offset * 0.7 + 1.3 * rnd(), -offset * 0.3 + 1.3 * rnd()];
            let grid = ElevationGrid::from_heights(hs, n, n, res, origin).unwrap();
            let field = Heightfield::new(grid, interpolation);
            // Footprints from a few cells to a third of the grid.
            let scale = (n as f64 * res / 3.0).min(2.0) * (0.3 + 0.7 * rnd());
            let mut robot = Robot::default();
            robot.chassis_length *= scale;
            robot.chassis_width *= scale;
            robot.wheelbase *= scale;
            robot.track_width *= scale;
            robot.wheel_radius *= scale * (0.5 + rnd());
            robot.ground_clearance = robot.wheel_radius * (0.2 + rnd());
            robot.max_roll_deg = 2.0 + 20.0 * rnd();
            robot.max_pitch_up_deg = 2.0 + 20.0 * rnd();
            robot.max_pitch_down_deg = 2.0 + 20.0 * rnd();
            robot.max_step = amp * rnd();
            robot.min_clearance = robot.ground_clearance * (1.2 * rnd() - 0.1);
            let robot = robot.prepare();
            for k in 0..6 {
                let yaw = if k < 4 {
                    std::f64::consts::FRAC_PI_4 * k as f64
                } else {
                    (rnd() - 0.5) * 8.0
                };
                let frame = robot.pose_frame(&field, yaw);
                let (bw, bh) = (1 + (rnd() * 20.0) as usize, 1 + (rnd() * 20.0) as usize);
                let ix0 = (rnd() * n as f64) as usize;
                let iy0 = (rnd() * n as f64) as usize;
                let (ix0, iy0) = if k % 2 == 0 {
                    (ix0.min(n - bw.min(n)), iy0.min(n - bh.min(n)))
                } else {
                    (ix0, iy0)
                };
                let (mut seen, mut in_rows) = (0, 0);
                let was_batched = robot.each_node_placed(
                    &field,
                    &frame,
                    [ix0, iy0],
                    [bw, bh],
                    |[x, y], p, placed| {
                        seen += 1;
                        let [gx, gy] = field.grid().node_position(ix0 + x, iy0 + y);
                        assert_eq!((p.x, p.y), (gx, gy));
                        if let Some(placed) = placed {
                            in_rows += 1;
                            let c = placed.clearance(&robot, &robot.belly_uv, &field, None);
                            let fast = placed.pose(&robot, p, frame.yaw(), c);
                            let plain = robot.pose_unchecked(&field, p, yaw).unwrap();
                            assert_eq!(bits(&fast), bits(&plain), "case {case} yaw {yaw} at {p:?}");
                        }
                    },
                );
                let (w1, h1) = (bw.min(n.saturating_sub(ix0)), bh.min(n.saturating_sub(iy0)));
                assert_eq!(seen, w1 * h1);
                assert_eq!(was_batched, in_rows > 0);
                batched += in_rows;
                alone += seen - in_rows;
                let mut out = vec![Some([false, true]); bw * bh];
                robot.node_poses_keep_limits(&field, &frame, [ix0, iy0], [bw, bh], &mut out);
                for y in 0..h1 {
                    for x in 0..w1 {
                        let [gx, gy] = field.grid().node_position(ix0 + x, iy0 + y);
                        let plain = robot
                            .pose_keeps_limits(&field, Point2::new(gx, gy), yaw)
                            .ok();
                        assert_eq!(out[y * bw + x], plain, "case {case} yaw {yaw}");
                        match plain {
                            Some(d) => {
                                kept += d.iter().filter(|&&k| k).count();
                                failed += d.iter().filter(|&&k| !k).count();
                            }
                            None => errors += 1,
                        }
                    }
                }
            }
        }
        // Both paths, decisions both ways and errors were all exercised.
        assert!(
            batched > 3000 && alone > 1000,
            "{batched} batched, {alone} alone"
        );
        assert!(
            kept > 2000 && failed > 2000 && errors > 500,
            "{kept} {failed} {errors}"
        );
    }
}
