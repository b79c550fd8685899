//! The chassis plane: the lowest plane that no wheel centre lies above, over the chassis'
//! centre. [`resting_plane`] finds it from the six centres alone (the reference);
//! [`Facets::resting_plane`] finds the same plane, bit for bit, with what depends only on the
//! wheels' layout worked out once per robot.

use super::pose::WHEEL_COUNT;

/// The plane `z = a + b u + c v`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Plane {
    pub a: f64,
    pub b: f64,
    pub c: f64,
}

impl Plane {
    pub(crate) fn at(&self, u: f64, v: f64) -> f64 {
        self.a + self.b * u + self.c * v
    }

    /// The plane through three points, `None` when their projections are collinear.
    fn through(p: [f64; 3], q: [f64; 3], r: [f64; 3]) -> Option<Plane> {
        let (du1, dv1, dz1) = (q[0] - p[0], q[1] - p[1], q[2] - p[2]);
        let (du2, dv2, dz2) = (r[0] - p[0], r[1] - p[1], r[2] - p[2]);
        let det = du1 * dv2 - du2 * dv1;
        let scale = (du1.abs() + dv1.abs()) * (du2.abs() + dv2.abs());
        if det.abs() <= 1e-9 * scale || scale == 0.0 {
            return None;
        }
        let b = (dz1 * dv2 - dz2 * dv1) / det;
        let c = (du1 * dz2 - du2 * dz1) / det;
        Some(Plane {
            a: p[2] - b * p[0] - c * p[1],
            b,
            c,
        })
    }
}

/// True when the origin's projection lies in the triangle (border included, with a relative
/// tolerance).
fn triangle_holds_origin(p: [f64; 3], q: [f64; 3], r: [f64; 3]) -> bool {
    let cross = |a: [f64; 3], b: [f64; 3]| a[0] * b[1] - a[1] * b[0];
    let (d1, d2, d3) = (cross(p, q), cross(q, r), cross(r, p));
    let tol = 1e-12 * (d1.abs() + d2.abs() + d3.abs());
    (d1 >= -tol && d2 >= -tol && d3 >= -tol) || (d1 <= tol && d2 <= tol && d3 <= tol)
}

/// The lowest plane at the origin that no point lies above: the facet of the points' upper
/// convex hull over the origin (which must lie inside the points' projected hull). Among
/// facets of equal height there (the origin on a hull edge) the least tilted one.
pub(crate) fn resting_plane(points: &[[f64; 3]; WHEEL_COUNT]) -> Plane {
    let scale = points.iter().fold(1.0f64, |m, p| {
        m.max(p[0].abs()).max(p[1].abs()).max(p[2].abs())
    });
    let tol = 1e-9 * scale;
    let mut best: Option<Plane> = None;
    for i in 0..WHEEL_COUNT {
        for j in i + 1..WHEEL_COUNT {
            for k in j + 1..WHEEL_COUNT {
                let (p, q, r) = (points[i], points[j], points[k]);
                if !triangle_holds_origin(p, q, r) {
                    continue;
                }
                let Some(plane) = Plane::through(p, q, r) else {
                    continue;
                };
                if points.iter().any(|s| s[2] > plane.at(s[0], s[1]) + tol) {
                    continue;
                }
                let better = match best {
                    None => true,
                    Some(b) => {
                        plane.a < b.a - tol
                            || (plane.a <= b.a + tol && plane.b.hypot(plane.c) < b.b.hypot(b.c))
                    }
                };
                if better {
                    best = Some(plane);
                }
            }
        }
    }
    // The origin lies inside the wheels' rectangle, so some facet holds it; should rounding
    // reject them all, fall back to the least-squares plane.
    best.unwrap_or_else(|| least_squares_plane(points))
}

fn least_squares_plane(points: &[[f64; 3]; WHEEL_COUNT]) -> Plane {
    let n = WHEEL_COUNT as f64;
    let (mu, mv, mz) = points.iter().fold((0.0, 0.0, 0.0), |(a, b, c), p| {
        (a + p[0] / n, b + p[1] / n, c + p[2] / n)
    });
    let (mut suu, mut svv, mut suv, mut suz, mut svz) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for p in points {
        let (u, v, z) = (p[0] - mu, p[1] - mv, p[2] - mz);
        suu += u * u;
        svv += v * v;
        suv += u * v;
        suz += u * z;
        svz += v * z;
    }
    let det = suu * svv - suv * suv;
    let (b, c) = if det.abs() > 0.0 {
        ((suz * svv - svz * suv) / det, (svz * suu - suz * suv) / det)
    } else {
        (0.0, 0.0)
    };
    Plane {
        a: mz - b * mu - c * mv,
        b,
        c,
    }
}

/// A triangle of wheel centres that can hold the chassis' centre: the wheels' indices and the
/// parts of [`Plane::through`] that depend only on the layout (the first wheel's `(u, v)` and
/// the differences to the other two, and their determinant).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Facet {
    wheels: [usize; 3],
    pu: f64,
    pv: f64,
    du1: f64,
    dv1: f64,
    du2: f64,
    dv2: f64,
    det: f64,
}

/// What the resting plane needs of a wheel layout, prepared once: the triangles of wheel centres
/// whose projection holds the origin and is not degenerate (in the order [`resting_plane`]
/// tries them: both tests use only the centres' `(u, v)`, so they are the same for every
/// height), and the layout's coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Facets {
    uv: [[f64; 2]; WHEEL_COUNT],
    /// The largest of 1 and the layout's |u| and |v| (the heights' part of [`resting_plane`]'s
    /// scale is added per call).
    uv_scale: f64,
    facets: [Facet; 20],
    len: usize,
}

impl Facets {
    /// The facets of the layout `uv` (the wheel centres' positions, the origin the chassis'
    /// centre).
    pub(crate) fn new(uv: [[f64; 2]; WHEEL_COUNT]) -> Facets {
        let uv_scale = uv
            .iter()
            .fold(1.0f64, |m, p| m.max(p[0].abs()).max(p[1].abs()));
        let empty = Facet {
            wheels: [0; 3],
            pu: 0.0,
            pv: 0.0,
            du1: 0.0,
            dv1: 0.0,
            du2: 0.0,
            dv2: 0.0,
            det: 0.0,
        };
        let mut facets = [empty; 20];
        let mut len = 0;
        let flat = |i: usize| [uv[i][0], uv[i][1], 0.0];
        for i in 0..WHEEL_COUNT {
            for j in i + 1..WHEEL_COUNT {
                for k in j + 1..WHEEL_COUNT {
                    let (p, q, r) = (flat(i), flat(j), flat(k));
                    if !triangle_holds_origin(p, q, r) || Plane::through(p, q, r).is_none() {
                        continue;
                    }
                    // The same differences and determinant `Plane::through` computes.
                    let (du1, dv1) = (q[0] - p[0], q[1] - p[1]);
                    let (du2, dv2) = (r[0] - p[0], r[1] - p[1]);
                    facets[len] = Facet {
                        wheels: [i, j, k],
                        pu: p[0],
                        pv: p[1],
                        du1,
                        dv1,
                        du2,
                        dv2,
                        det: du1 * dv2 - du2 * dv1,
                    };
                    len += 1;
                }
            }
        }
        Facets {
            uv,
            uv_scale,
            facets,
            len,
        }
    }

    /// How many triangles can hold the centre.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// [`resting_plane`] of the wheel centres at this layout with heights `z`, bit for bit:
    /// the same candidates in the same order, each plane by the same rounded operations, the
    /// same tests. A candidate's "no centre above it" test is only made when it would be the
    /// better plane (both tests are pure, so the order of the two does not matter).
    #[inline]
    pub(crate) fn resting_plane(&self, z: &[f64; WHEEL_COUNT]) -> Plane {
        self.choose(z, |t| self.facet_plane(t, z))
    }

    /// The plane of candidate `t` through the wheel centres of heights `z`: the rounded
    /// operations of [`Plane::through`] on the layout's part.
    #[inline(always)]
    fn facet_plane(&self, t: usize, z: &[f64; WHEEL_COUNT]) -> Plane {
        let t = &self.facets[t];
        let [i, j, k] = t.wheels;
        let (dz1, dz2) = (z[j] - z[i], z[k] - z[i]);
        let b = (dz1 * t.dv2 - dz2 * t.dv1) / t.det;
        let c = (t.du1 * dz2 - t.du2 * dz1) / t.det;
        Plane {
            a: z[i] - b * t.pu - c * t.pv,
            b,
            c,
        }
    }

    /// The planes of every candidate for `N` sets of heights at once: `out[t][0..3][m]` is
    /// the `a`, `b`, `c` of candidate `t`'s plane for the heights `z[..][m]`, bit for bit
    /// [`Facets::facet_plane`] (the same rounded operations, in loops over `m` that
    /// vectorise).
    #[inline(always)]
    pub(crate) fn row_planes<const N: usize>(
        &self,
        z: &[[f64; N]; WHEEL_COUNT],
        out: &mut [[[f64; N]; 3]; 20],
    ) {
        for (t, o) in self.facets[..self.len].iter().zip(out.iter_mut()) {
            let [i, j, k] = t.wheels;
            let (zi, zj, zk) = (&z[i], &z[j], &z[k]);
            let [oa, ob, oc] = o;
            for m in 0..N {
                let (dz1, dz2) = (zj[m] - zi[m], zk[m] - zi[m]);
                let b = (dz1 * t.dv2 - dz2 * t.dv1) / t.det;
                let c = (t.du1 * dz2 - t.du2 * dz1) / t.det;
                oa[m] = zi[m] - b * t.pu - c * t.pv;
                ob[m] = b;
                oc[m] = c;
            }
        }
    }

    /// The choice of [`Facets::resting_plane`] among the candidates' planes `plane_of(t)`
    /// (which must be [`Facets::facet_plane`]'s for the heights `z`), the fallback included.
    #[inline(always)]
    pub(crate) fn choose(
        &self,
        z: &[f64; WHEEL_COUNT],
        plane_of: impl Fn(usize) -> Plane,
    ) -> Plane {
        let scale = z.iter().fold(self.uv_scale, |m, z| m.max(z.abs()));
        let tol = 1e-9 * scale;
        // The best plane so far, its b² + c² and (once asked for) its tilt `hypot(b, c)`.
        let mut best: Option<(Plane, f64, Option<f64>)> = None;
        for t in 0..self.len {
            let plane = plane_of(t);
            let (b, c) = (plane.b, plane.c);
            let square = b * b + c * c;
            let mut tilt = None;
            if let Some((best, best_square, best_tilt)) = &mut best {
                // Better when lower beyond the tolerance, or as high and less tilted.
                if plane.a < best.a - tol {
                } else if plane.a <= best.a + tol {
                    // As high over the centre: the better is the less tilted by `hypot`. That
                    // is within an ulp of √(b² + c²), and the rounded sum of squares, when a
                    // normal number, within a few ulps of b² + c²: squares 1e-12 apart
                    // (relative) order the hypots the same way.
                    let by_squares = if square.is_normal() && best_square.is_normal() {
                        if square < *best_square * (1.0 - 1e-12) {
                            Some(true)
                        } else if square > *best_square * (1.0 + 1e-12) {
                            Some(false)
                        } else {
                            None
                        }
                    } else {
                        None
                    };
                    let less = match by_squares {
                        Some(less) => less,
                        None => {
                            let own = plane.b.hypot(plane.c);
                            tilt = Some(own);
                            own < *best_tilt.get_or_insert_with(|| best.b.hypot(best.c))
                        }
                    };
                    if !less {
                        continue;
                    }
                } else {
                    continue;
                }
            }
            if (0..WHEEL_COUNT).any(|s| z[s] > plane.at(self.uv[s][0], self.uv[s][1]) + tol) {
                continue;
            }
            best = Some((plane, square, tilt));
        }
        match best {
            Some((plane, _, _)) => plane,
            None => least_squares_plane(&std::array::from_fn(|i| {
                [self.uv[i][0], self.uv[i][1], z[i]]
            })),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Robot;
    use crate::test_rng::unit as rng;

    fn bits(p: Plane) -> [u64; 3] {
        [p.a.to_bits(), p.b.to_bits(), p.c.to_bits()]
    }

    /// The candidates' planes for a row of height sets are each [`Facets::facet_plane`]'s
    /// bit for bit, and the choice among them the prepared plane, on random layouts and
    /// heights (random, from a handful of values, planes).
    #[test]
    fn row_planes_are_the_facet_planes_bit_for_bit() {
        let mut rnd = rng(1314);
        for case in 0..500 {
            let mut robot = Robot::default();
            if case % 2 == 1 {
                robot.wheelbase = 0.01 + 2.0 * rnd();
                robot.track_width = 0.01 + 2.0 * rnd();
            }
            let uv = robot.wheel_xy();
            let facets = Facets::new(uv);
            let mut z = [[0.0; 8]; WHEEL_COUNT];
            let (a, b, c) = (rnd() - 0.5, rnd() - 0.5, rnd() - 0.5);
            for (w, row) in z.iter_mut().enumerate() {
                for h in row.iter_mut() {
                    *h = match case % 3 {
                        0 => rnd() - 0.5,
                        1 => [0.0, 0.05, 0.1][(rnd() * 3.0) as usize],
                        _ => a + b * uv[w][0] + c * uv[w][1],
                    };
                }
            }
            let mut out = [[[f64::NAN; 8]; 3]; 20];
            facets.row_planes(&z, &mut out);
            for m in 0..8 {
                let zm = std::array::from_fn(|w| z[w][m]);
                for (t, o) in out[..facets.len()].iter().enumerate() {
                    let p = facets.facet_plane(t, &zm);
                    assert_eq!(bits(p), [o[0][m], o[1][m], o[2][m]].map(f64::to_bits));
                }
                let chosen = facets.choose(&zm, |t| Plane {
                    a: out[t][0][m],
                    b: out[t][1][m],
                    c: out[t][2][m],
                });
                assert_eq!(
                    bits(chosen),
                    bits(resting_plane(&std::array::from_fn(|w| {
                        [uv[w][0], uv[w][1], zm[w]]
                    })))
                );
            }
        }
    }

    /// The prepared facets give the reference's plane bit for bit: random robots (from a
    /// sliver a millionth as long as it is wide to the reverse, and at 1 km from the origin's
    /// scale), random heights, and heights with ties on purpose: planes (every facet holding
    /// the centre gives the same height there), heights from a handful of values (equal
    /// heights, the centre on the middle axle and on the diagonals of a symmetric layout),
    /// one wheel far above the others, NaN and infinite heights. Each result is also the
    /// lowest plane over the centre that no centre lies above (to the reference's tolerance),
    /// which [`resting_plane`]'s brute-force test checks on its own.
    #[test]
    fn prepared_facets_give_the_reference_plane_bit_for_bit() {
        let mut rnd = rng(2113);
        let (mut cases, mut tilted_ties) = (0, 0);
        for case in 0..3000 {
            let mut robot = Robot::default();
            match case % 6 {
                0 => {}
                1 => {
                    robot.wheelbase = 0.01 + 2.0 * rnd();
                    robot.track_width = 0.01 + 2.0 * rnd();
                }
                2 => robot.wheelbase = 1e-6 * robot.track_width * (1.0 + rnd()),
                3 => robot.track_width = 1e-6 * robot.wheelbase * (1.0 + rnd()),
                4 => {
                    robot.wheelbase = 1000.0 * (0.5 + rnd());
                    robot.track_width = 1000.0 * (0.5 + rnd());
                }
                _ => {
                    robot.wheelbase = 1e-3 * (0.5 + rnd());
                    robot.track_width = 1e-3 * (0.5 + rnd());
                }
            }
            let uv = robot.wheel_xy();
            let facets = Facets::new(uv);
            let z: [f64; WHEEL_COUNT] = match (case / 6) % 6 {
                0 => std::array::from_fn(|_| 0.4 * (rnd() - 0.5)),
                1 => {
                    let (a, b, c) = (rnd() - 0.5, 3.0 * (rnd() - 0.5), 3.0 * (rnd() - 0.5));
                    std::array::from_fn(|i| a + b * uv[i][0] + c * uv[i][1])
                }
                2 => std::array::from_fn(|_| [0.0, 0.05, 0.1][(rnd() * 3.0) as usize]),
                3 => {
                    let mut z = [0.0; WHEEL_COUNT];
                    z[(rnd() * 6.0) as usize] = 1e3 * rnd();
                    z
                }
                4 => std::array::from_fn(|_| 3000.0 + 0.01 * (rnd() - 0.5)),
                _ => {
                    let mut z: [f64; WHEEL_COUNT] = std::array::from_fn(|_| rnd());
                    z[(rnd() * 6.0) as usize] =
                        [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][case % 3];
                    z
                }
            };
            let centres: [[f64; 3]; WHEEL_COUNT] =
                std::array::from_fn(|i| [uv[i][0], uv[i][1], z[i]]);
            let reference = resting_plane(&centres);
            let fast = facets.resting_plane(&z);
            assert_eq!(
                bits(fast),
                bits(reference),
                "case {case}: {robot:?} {z:?}: {fast:?} vs {reference:?}"
            );
            cases += 1;
            // Ties between facets that hold the centre and differ in tilt were exercised.
            if (case / 6) % 6 == 2 && fast.b.hypot(fast.c) > 0.0 {
                tilted_ties += 1;
            }
        }
        assert!(cases == 3000 && tilted_ties > 100, "{tilted_ties}");
        // The symmetric layout puts the centre on the middle axle and on both diagonals: 14 of
        // the 20 triangles hold it, every one of them on an edge but two.
        assert_eq!(Facets::new(Robot::default().wheel_xy()).len(), 14);
    }
}
