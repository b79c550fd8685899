//! The robot's poses at grid nodes, a block of nodes at a time: the grid planners' pose cache.
//!
//! At a node the pose's centre has no remainder in the grid (see [`PoseFrame`]), so every
//! sample of a heading lies at the same cell offset and the same fractions from every node.
//! Over a block of nodes each sample's height is then one bilinear interpolation per node with
//! constant weights, computed for a row of nodes in one loop (which vectorises), in exactly
//! the arithmetic of `Heightfield::node_bilinear_located`: the heights, and so the decisions,
//! are bit for bit those of [`Robot::pose_keeps_limits_in`] at the nodes.

use nalgebra::Point2;

use super::pose::PreparedRobot;
use super::pose::{BELLY, Belly, PATCH_SAMPLES, Placed, PoseFrame, SAMPLES};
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
        self.each_node_placed(field, frame, origin, size, |[x, y], p, placed| {
            out[y * w + x] = match placed {
                Some(placed) => Some(self.placed_keeps_limits(field, placed, p, frame.yaw())),
                None => self.pose_keeps_limits_in(field, p, frame).ok(),
            };
        })
    }

    /// For each node of the block (clipped to the grid), `each([x, y], p, placed)` with its
    /// place in the block, its position and its wheels placed from the batched rows, or `None`
    /// where the node's pose must be computed alone. True when some nodes were batched.
    #[inline(always)]
    fn each_node_placed(
        &self,
        field: &Heightfield,
        frame: &PoseFrame,
        [ix0, iy0]: [usize; 2],
        [w, h]: [usize; 2],
        mut each: impl FnMut([usize; 2], Point2<f64>, Option<&Placed>),
    ) -> bool {
        let g = field.grid();
        let (nx, ny) = (g.nx(), g.ny());
        let (w1, h1) = (w.min(nx.saturating_sub(ix0)), h.min(ny.saturating_sub(iy0)));
        let node = |ix: usize, iy: usize| {
            let [x, y] = g.node_position(ix, iy);
            Point2::new(x, y)
        };
        let rebuilt;
        let frame = if frame.fits(field) {
            frame
        } else {
            rebuilt = self.pose_frame(field, frame.yaw());
            &rebuilt
        };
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
                    each([x, y], node(ix0 + x, iy0 + y), None);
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
                for i in 0..n {
                    let p = node(ix + i, iy);
                    // The general pose's centre must be this node with no remainder (true on
                    // any sane grid; a node too far from the origin for its coordinates to
                    // snap is computed alone).
                    if field.centre_split(p) != Some(([(ix + i) as i64, iy as i64], [0.0, 0.0])) {
                        each([x0 + i, y], p, None);
                        continue;
                    }
                    let sample: [f64; SAMPLES] = std::array::from_fn(|s| rows[s][i]);
                    let mut belly = [0.0; BELLY];
                    belly.copy_from_slice(&sample[PATCH_SAMPLES..]);
                    let placed = Placed::new(self, &sample, Belly::Heights(belly));
                    each([x0 + i, y], p, Some(&placed));
                }
            }
        }
        true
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
