//! Certified slope along a straight segment: the exact decision of a slope limit and the exact
//! maximum slope, for both interpolants.
//!
//! # The argument
//!
//! A segment `a → b` is cut into pieces on which [`Heightfield::sample`] evaluates every point in
//! one cell by one formula: where it crosses a grid line, and where a grid coordinate enters or
//! leaves the band within `SNAP_TOL` (1e-9 of a cell) of a grid line, inside which `sample` puts
//! the coordinate on the line. Inside a cell the gradient is a polynomial in the local
//! coordinates `(u, v)`, and along a piece each is linear in the piece's parameter `s ∈ [0, 1]`
//! (constant, 0 or 1, inside a band), so each component of the gradient is a polynomial in `s`:
//!
//! * bicubic: `∂h/∂u` has degree 2 in `u` and 3 in `v`, `∂h/∂v` degree 3 in `u` and 2 in `v`,
//!   so both have degree at most 5 in `s`;
//! * bilinear: `∂h/∂u` is linear in `v` and `∂h/∂v` linear in `u`: degree at most 1 in `s`.
//!
//! Hence `G(s) = |∇h|² · r²` (`r` the resolution, derivatives in index units) is a polynomial of
//! degree at most 10, and the slope limit `θ` holds on the piece exactly when
//! `G(s) − (r tan θ)² ≤ 0` on `[0, 1]`. Written in the Bernstein basis of degree 10 on an
//! interval, the polynomial lies within the range of its coefficients, and its end values are
//! the first and last coefficient. So:
//!
//! * all coefficients `≤ 0`: the limit holds on the whole interval (certified);
//! * an end value `> 0`: the limit is exceeded there (a witness);
//! * otherwise the interval is halved (de Casteljau) and both halves are decided the same way.
//!
//! The coefficients of a half converge to the polynomial quadratically in the interval's width,
//! so the subdivision ends unless the polynomial touches the limit (a tangency). An interval
//! whose coefficients lie within a relative `4e-12` of `tan² θ` of each other (the polynomial
//! is flat there to the comparison's tolerance) and whose midpoint is within the limit is
//! accepted: no point of it exceeds the limit by more than twice that tolerance, far below
//! `1e-9` degrees. That ends the subdivision near a tangency after a few dozen halvings per
//! crossing of the limit, even where rounding of the coefficients exceeds the tolerance
//! (heights far from 0 with gentle slopes, the limit equal to the segment's largest slope), which
//! would otherwise leave every interval along the limit undecided down to [`MAX_DEPTH`] (40)
//! halvings: about 2⁴⁰ intervals. `MAX_DEPTH` stays as a backstop.
//!
//! Apart from those flat intervals no sampling decides anything: every accepted piece is
//! certified by coefficients, every rejection names a point whose slope, as
//! [`Heightfield::sample`] evaluates it, exceeds the limit. The per-cell gradient bounds decide most cells without building the polynomial.
//! Before any cutting, the cells in which `sample` can evaluate a point of the segment (the
//! segment grown by 1e-8 of a cell, slab by slab) are looked up: when all are certified by
//! their bounds the segment is accepted as it stands, and otherwise the pieces are decided only
//! over the parameters of the slabs with an uncertified cell (see `uncertified_range`).
//!
//! The maximum slope is found by the same bounds as a branch and bound: an interval whose
//! largest coefficient does not exceed the best value found so far (by a relative `4e-12`) is
//! dropped, the others are halved (unless flat to that tolerance); the result is the largest
//! value of `G` at an examined point, and no point of the segment exceeds it by more than twice
//! that tolerance.
//!
//! Bilinear gradients jump across cell borders, and inside a band `sample` may pick a cell the
//! segment never enters (beside a node it passes close to, or across a line it runs along
//! within 1e-9 of a cell). The pieces follow `sample`'s choice, so those points are checked with
//! the gradient `sample` gives them. Every piece is checked as a closed interval, so at a
//! piece's ends both neighbouring formulas are checked (the stricter reading; `sample` attains
//! each of them at points as close to the end as rounding allows).

use nalgebra::Point2;

use std::sync::atomic::Ordering;

use super::{Heightfield, Interpolation, SNAP_TOL, SlopeLimit, UNBUILT};
use crate::TerrainError;

/// Most halvings of a piece's parameter interval.
pub(crate) const MAX_DEPTH: u32 = 40;

/// Pieces shorter than this (in cells) between two band edges are rounding slivers (see
/// `walk_pieces`): a hundredth of the snapping band, above the rounding of grid coordinates up
/// to 10⁴ cells.
const SLIVER: f64 = 1e-11;

/// Relative tolerance of the comparisons of `G` (squared gradient, index units).
const REL_TOL: f64 = 4e-12;

/// A point of a segment and the slope there, in degrees (as [`Heightfield::sample`]
/// evaluates it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlopePoint {
    /// The point.
    pub point: Point2<f64>,
    /// The slope angle there, degrees.
    pub slope_deg: f64,
}

/// Degree of the gradient components along a line (bicubic), and of their squares' sum.
const D: usize = 5;
const N: usize = 2 * D;

/// `C(n, k)` for n <= 10.
const fn binomial(n: usize, k: usize) -> f64 {
    let mut r = 1.0;
    let mut i = 0;
    while i < k {
        r = r * (n - i) as f64 / (i + 1) as f64;
        i += 1;
    }
    r
}

/// `PRODUCT[i][j] = C(5, i) C(5, j) / C(10, i + j)`: the weights of the Bernstein product.
const PRODUCT: [[f64; D + 1]; D + 1] = {
    let mut w = [[0.0; D + 1]; D + 1];
    let mut i = 0;
    while i <= D {
        let mut j = 0;
        while j <= D {
            w[i][j] = binomial(D, i) * binomial(D, j) / binomial(N, i + j);
            j += 1;
        }
        i += 1;
    }
    w
};

/// `TO_BERNSTEIN[k][j] = C(k, j) / C(5, j)` (j <= k): power basis to Bernstein, degree 5.
const TO_BERNSTEIN: [[f64; D + 1]; D + 1] = {
    let mut w = [[0.0; D + 1]; D + 1];
    let mut k = 0;
    while k <= D {
        let mut j = 0;
        while j <= k {
            w[k][j] = binomial(k, j) / binomial(D, j);
            j += 1;
        }
        k += 1;
    }
    w
};

/// Power-basis polynomial of degree <= 5 to its Bernstein coefficients on [0, 1].
#[inline]
fn to_bernstein(p: &[f64; D + 1]) -> [f64; D + 1] {
    let mut b = [0.0; D + 1];
    for (k, bk) in b.iter_mut().enumerate() {
        for j in 0..=k {
            *bk += TO_BERNSTEIN[k][j] * p[j];
        }
    }
    b
}

/// Bernstein coefficients (degree 10, on [0, 1]) of `f² + g²` for `f`, `g` of degree 5.
#[inline]
fn sum_of_squares(f: &[f64; D + 1], g: &[f64; D + 1]) -> [f64; N + 1] {
    let mut c = [0.0; N + 1];
    for i in 0..=D {
        for j in 0..=D {
            c[i + j] += PRODUCT[i][j] * (f[i] * f[j] + g[i] * g[j]);
        }
    }
    c
}

/// De Casteljau at 1/2: the coefficients of the left and right halves.
#[inline]
fn split(c: &[f64; N + 1]) -> ([f64; N + 1], [f64; N + 1]) {
    let mut work = *c;
    let mut left = [0.0; N + 1];
    let mut right = [0.0; N + 1];
    for k in 0..=N {
        left[k] = work[0];
        right[N - k] = work[N - k];
        for i in 0..N - k {
            work[i] = 0.5 * (work[i] + work[i + 1]);
        }
    }
    (left, right)
}

#[inline]
fn max_coefficient(c: &[f64; N + 1]) -> f64 {
    c.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

#[cfg(test)]
thread_local! {
    /// Halvings done by this thread's decisions and maxima (tests bound the work with it).
    static HALVINGS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
    /// A test's budget of halvings: past it, `count_halving` panics (so a regression fails
    /// at once instead of running for hours).
    static BUDGET: std::cell::Cell<u64> = const { std::cell::Cell::new(u64::MAX) };
}

#[inline]
fn count_halving() {
    #[cfg(test)]
    HALVINGS.with(|h| {
        h.set(h.get() + 1);
        assert!(
            h.get() <= BUDGET.with(|b| b.get()),
            "more than {} halvings",
            h.get() - 1
        );
    });
}

/// The spread of the coefficients, `max - min`: the polynomial varies by at most this much on
/// the interval.
#[inline]
fn coefficient_spread(c: &[f64; N + 1]) -> f64 {
    let (lo, hi) = c
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    hi - lo
}

/// `(x0 + dx s)^k` for k = 0..3, as power-basis coefficients in `s`.
#[inline]
fn linear_powers(x0: f64, dx: f64) -> [[f64; 4]; 4] {
    let mut p = [[0.0; 4]; 4];
    p[0][0] = 1.0;
    for k in 1..4 {
        for j in 0..=k {
            let from_x0 = if j < k { p[k - 1][j] * x0 } else { 0.0 };
            let from_dx = if j > 0 { p[k - 1][j - 1] * dx } else { 0.0 };
            p[k][j] = from_x0 + from_dx;
        }
    }
    p
}

/// Power coefficients of the cubic Hermite basis (A0, A1, B0, B1).
const HERMITE_POWER: [[f64; 4]; 4] = [
    [1.0, 0.0, -3.0, 2.0],
    [0.0, 0.0, 3.0, -2.0],
    [0.0, 1.0, -2.0, 1.0],
    [0.0, 0.0, -1.0, 1.0],
];

/// One piece of a segment inside one cell.
#[derive(Debug, Clone, Copy)]
struct Piece {
    ix: usize,
    iy: usize,
    /// Segment parameters of the piece's ends.
    t0: f64,
    t1: f64,
    /// Local coordinates at `t0` and their change to `t1`.
    u0: f64,
    v0: f64,
    du: f64,
    dv: f64,
}

/// Parameters `t` in (0, 1), increasing, where `f0 + t (f1 - f0)` enters or leaves the band of
/// width `2 SNAP_TOL` around an integer (where [`Heightfield::sample`] puts the coordinate on
/// the grid line).
fn band_edges(f0: f64, f1: f64) -> impl Iterator<Item = f64> {
    let d = f1 - f0;
    let (k0, k1) = if d != 0.0 && d.is_finite() {
        (f0.min(f1).floor() as i64 - 1, f0.max(f1).ceil() as i64 + 1)
    } else {
        (0, -1)
    };
    let n = (k1 - k0 + 1).max(0);
    (0..2 * n)
        .map(move |i| {
            // Edges ascending in value (k - tol, k + tol, k + 1 - tol, ...), so ascending in `t`
            // when `d > 0`; descending otherwise.
            let i = if d > 0.0 { i } else { 2 * n - 1 - i };
            let k = (k0 + i / 2) as f64;
            let e = if i % 2 == 0 {
                k - SNAP_TOL
            } else {
                k + SNAP_TOL
            };
            (e - f0) / d
        })
        .filter(|t| *t > 0.0 && *t < 1.0)
}

/// Every parameter: [`Heightfield::walk_pieces`] visits every piece.
const ALL: (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);

/// Outcome of walking the pieces: stop with a value, or go on.
enum Walk<T> {
    Continue,
    Stop(T),
}

impl Heightfield {
    /// Calls `f` for each piece of `a → b` in order from `a`. Errors where a piece has no
    /// height (out of bounds, or an unknown cell), naming a point of it.
    ///
    /// The pieces follow [`Heightfield::sample`] exactly: the segment is cut where it enters or
    /// leaves a cell and where a grid coordinate enters or leaves the band within `SNAP_TOL` of a
    /// grid line. Inside a band `sample` evaluates the point on the line (in the cell it picks
    /// there, which may be neither neighbouring piece's: near a node, or beside a segment that
    /// runs along a line), so there the piece's coordinate is constant.
    fn walk_pieces<T>(
        &self,
        a: Point2<f64>,
        b: Point2<f64>,
        keep: (f64, f64),
        mut f: impl FnMut(&Piece) -> Walk<T>,
    ) -> Result<Option<T>, TerrainError> {
        // Both ends in the (convex) bounds, so every piece is, and there are at most
        // 4 (nx + ny) + 1.
        self.locate(a)?;
        self.locate(b)?;
        let g = &self.grid;
        let o = g.origin();
        let r = g.resolution();
        let (fx0, fx1) = ((a.x - o[0]) / r, (b.x - o[0]) / r);
        let (fy0, fy1) = ((a.y - o[1]) / r, (b.y - o[1]) / r);
        let (dx, dy) = (fx1 - fx0, fy1 - fy0);
        let span = dx.abs().max(dy.abs());
        let mut xs = band_edges(fx0, fx1).peekable();
        let mut ys = band_edges(fy0, fy1).peekable();
        let mut t0 = 0.0;
        loop {
            let t1 = match (xs.peek().copied(), ys.peek().copied()) {
                (Some(x), Some(y)) if x <= y => {
                    xs.next();
                    x
                }
                (_, Some(y)) => {
                    ys.next();
                    y
                }
                (Some(x), None) => {
                    xs.next();
                    x
                }
                (None, None) => 1.0,
            }
            .min(1.0);
            // A piece between two band edges that coincide up to rounding (a grid diagonal
            // enters both bands of its end node at once, up to an ulp) is rounding, not a part
            // of the segment `sample` can be said to evaluate by a formula: it is left to its
            // neighbours' closed ends. The first and the last piece are always kept.
            let sliver = t0 > 0.0 && t1 < 1.0 && (t1 - t0) * span < SLIVER;
            if (t1 > t0 || t1 >= 1.0) && !sliver {
                if t1 < keep.0 || t0 > keep.1 {
                    // Outside the parameters the caller asks for: skipped, not even located.
                    t0 = t1;
                    if t1 >= 1.0 {
                        return Ok(None);
                    }
                    continue;
                }
                let tm = 0.5 * (t0 + t1);
                let q = if tm >= 1.0 { b } else { a + (b - a) * tm };
                let (ix, iy, u, v) = self.locate(q)?;
                // A snapped coordinate is an integer, so 0 or 1 in its cell; a free one is not.
                let (snap_x, snap_y) = (u == 0.0 || u == 1.0, v == 0.0 || v == 1.0);
                let piece = Piece {
                    ix,
                    iy,
                    t0,
                    t1,
                    u0: if snap_x { u } else { fx0 + t0 * dx - ix as f64 },
                    v0: if snap_y { v } else { fy0 + t0 * dy - iy as f64 },
                    du: if snap_x { 0.0 } else { (t1 - t0) * dx },
                    dv: if snap_y { 0.0 } else { (t1 - t0) * dy },
                };
                if let Walk::Stop(v) = f(&piece) {
                    return Ok(Some(v));
                }
                t0 = t1;
            }
            if t1 >= 1.0 {
                return Ok(None);
            }
        }
    }

    /// True when the gradient bound of cell `(ix, iy)` proves `limit` at every point of the
    /// cell (false for an unknown cell, or when the bound is not enough to tell).
    #[inline]
    pub fn cell_within(&self, ix: usize, iy: usize, limit: &SlopeLimit) -> bool {
        self.cell_is_known(ix, iy) && f64::from(self.gradient_bound(ix, iy)) <= limit.fast_below
    }

    /// Bernstein coefficients (degree 10, on the piece's [0, 1]) of `|∇h|² r²` along a piece.
    fn squared_gradient_along(&self, p: &Piece) -> [f64; N + 1] {
        let nx = self.grid.nx();
        let k00 = p.iy * nx + p.ix;
        let corners = [k00, k00 + 1, k00 + nx, k00 + nx + 1];
        let mut fu = [0.0; D + 1];
        let mut fv = [0.0; D + 1];
        match self.interpolation {
            Interpolation::Bilinear => {
                let h = self.grid.heights();
                let [h00, h10, h01, h11] = corners.map(|k| h[k]);
                let (ex0, ex1) = (h10 - h00, h11 - h01);
                let (ey0, ey1) = (h01 - h00, h11 - h10);
                // ∂h/∂u = ex0 + v (ex1 - ex0), ∂h/∂v = ey0 + u (ey1 - ey0).
                fu[0] = ex0 + p.v0 * (ex1 - ex0);
                fu[1] = p.dv * (ex1 - ex0);
                fv[0] = ey0 + p.u0 * (ey1 - ey0);
                fv[1] = p.du * (ey1 - ey0);
            }
            Interpolation::Bicubic => {
                // Power coefficients a[i][j] of h = Σ a_ij u^i v^j, the corner value h00
                // subtracted (it does not change the gradient, and it keeps the sums small).
                let base = self.grid.heights()[k00];
                let mut a = [[0.0; 4]; 4];
                for (c, &k) in corners.iter().enumerate() {
                    let (ca, cb) = (c & 1, c >> 1);
                    let [val, ddx, ddy, ddxy] = self.hermite_node(k);
                    let terms = [
                        (val - base, ca, cb),
                        (ddx, 2 + ca, cb),
                        (ddy, ca, 2 + cb),
                        (ddxy, 2 + ca, 2 + cb),
                    ];
                    for (w, bu, bv) in terms {
                        if w == 0.0 {
                            continue;
                        }
                        let (pu, pv) = (&HERMITE_POWER[bu], &HERMITE_POWER[bv]);
                        for i in 0..4 {
                            for j in 0..4 {
                                a[i][j] += w * pu[i] * pv[j];
                            }
                        }
                    }
                }
                let up = linear_powers(p.u0, p.du);
                let vp = linear_powers(p.v0, p.dv);
                for i in 0..4 {
                    for j in 0..4 {
                        // ∂/∂u of a_ij u^i v^j = i a_ij u^(i-1) v^j, and likewise in v.
                        let cu = if i > 0 { i as f64 * a[i][j] } else { 0.0 };
                        let cv = if j > 0 { j as f64 * a[i][j] } else { 0.0 };
                        if cu != 0.0 {
                            let (x, y) = (&up[i - 1], &vp[j]);
                            for m in 0..i {
                                for n in 0..=j {
                                    fu[m + n] += cu * x[m] * y[n];
                                }
                            }
                        }
                        if cv != 0.0 {
                            let (x, y) = (&up[i], &vp[j - 1]);
                            for m in 0..=i {
                                for n in 0..j {
                                    fv[m + n] += cv * x[m] * y[n];
                                }
                            }
                        }
                    }
                }
            }
        }
        sum_of_squares(&to_bernstein(&fu), &to_bernstein(&fv))
    }

    /// The point at parameter `s` of a piece.
    #[inline]
    fn piece_point(a: Point2<f64>, b: Point2<f64>, p: &Piece, s: f64) -> Point2<f64> {
        let t = p.t0 + s * (p.t1 - p.t0);
        if t >= 1.0 { b } else { a + (b - a) * t }
    }

    /// The slope at `q` in degrees if it exceeds `max_deg`.
    #[inline]
    fn exceeding(&self, q: Point2<f64>, max_deg: f64) -> Option<SlopePoint> {
        let slope_deg = self.sample(q)?.slope().to_degrees();
        (slope_deg > max_deg).then_some(SlopePoint {
            point: q,
            slope_deg,
        })
    }

    /// A point of the closed segment `a → b` where the slope exceeds `limit`, or `None` when the
    /// slope is within the limit everywhere on it; an error (naming a point) when part of the
    /// segment has no height (whatever the slopes).
    ///
    /// Exact, not sampled: the segment is cut at grid lines, a cell whose gradient bound is
    /// within the limit certifies its piece at once, and elsewhere the squared gradient along
    /// the piece (a polynomial of degree at most 10) is decided by Bernstein subdivision; see
    /// the module documentation of `heightfield/segment.rs` in the repository's docs
    /// (`docs/slope-limits.md`). The returned point's slope is as [`Heightfield::sample`]
    /// evaluates it and exceeds the limit. A limit of 90 degrees or more holds everywhere; a
    /// negative or NaN limit nowhere (the witness is then `a`).
    pub fn slope_violation(
        &self,
        a: Point2<f64>,
        b: Point2<f64>,
        limit: &SlopeLimit,
    ) -> Result<Option<SlopePoint>, TerrainError> {
        let max_deg = limit.max_deg();
        let sa = self.try_sample(a)?;
        self.try_sample(b)?;
        if !self.all_known {
            // Part of the segment without height is an error whatever the slopes.
            self.walk_pieces(a, b, ALL, |_| Walk::<()>::Continue)?;
        }
        if !(max_deg >= 0.0) {
            return Ok(Some(SlopePoint {
                point: a,
                slope_deg: sa.slope().to_degrees(),
            }));
        }
        for q in [a, b] {
            if let Some(w) = self.exceeding(q, max_deg) {
                return Ok(Some(w));
            }
        }
        self.slope_violation_between(a, b, limit)
    }

    /// As [`Heightfield::slope_violation`] without checking the ends themselves (the caller has);
    /// the pieces are closed, so points arbitrarily close to the ends are checked. A point
    /// without height is an error only when no violation is found before it.
    pub fn slope_violation_between(
        &self,
        a: Point2<f64>,
        b: Point2<f64>,
        limit: &SlopeLimit,
    ) -> Result<Option<SlopePoint>, TerrainError> {
        let max_deg = limit.max_deg();
        if max_deg >= 90.0 {
            return self.walk_pieces(a, b, ALL, |_| Walk::<SlopePoint>::Continue);
        }
        if !(max_deg >= 0.0) {
            return self.slope_violation(a, b, limit);
        }
        match self.uncertified_range(a, b, limit) {
            None => Ok(None),
            Some(keep) => self.slope_violation_walk(a, b, limit, keep),
        }
    }

    /// Where the cells' gradient bounds leave the segment `a → b` to its pieces: `None` when
    /// every cell in which [`Heightfield::sample`] can evaluate a point of the closed segment
    /// is known and certified within `limit` ([`Heightfield::cell_within`]); else parameters
    /// `(lo, hi)` such that every point at a parameter outside `[lo, hi]` is evaluated in such a
    /// cell (the whole line when that is not proven).
    ///
    /// `sample` evaluates a point of the segment in a cell that contains its grid coordinates
    /// after rounding (far below `1e-8` of a cell here) and snapping (`SNAP_TOL`): a cell within
    /// `eps` of the segment in each coordinate. So the segment, grown by `eps` on every side, is
    /// walked along its major axis slab by slab (one column or row each, grown by `eps`), and
    /// the cells each slab meets are looked up. Both ends in bounds, so every point is, and the
    /// indices are clamped as `sample` clamps them. A point lies in the slab of the cell
    /// `sample` picks for it; outside the parameters of the slabs with an uncertified cell
    /// (grown by `2 eps`), every point is certified. The walk over the pieces skips the pieces
    /// there, which it would have certified by their cells' bounds anyway: the decision is the
    /// same, without cutting the whole segment.
    fn uncertified_range(
        &self,
        a: Point2<f64>,
        b: Point2<f64>,
        limit: &SlopeLimit,
    ) -> Option<(f64, f64)> {
        const WHOLE: Option<(f64, f64)> = Some((f64::NEG_INFINITY, f64::INFINITY));
        let g = &self.grid;
        let (nx, ny) = (g.nx(), g.ny());
        let o = g.origin();
        let r = g.resolution();
        let (fx0, fx1) = ((a.x - o[0]) / r, (b.x - o[0]) / r);
        let (fy0, fy1) = ((a.y - o[1]) / r, (b.y - o[1]) / r);
        let (wx, wy) = ((nx - 1) as f64, (ny - 1) as f64);
        let inside = |f: f64, w: f64| f >= 0.0 && f <= w;
        if !(inside(fx0, wx) && inside(fx1, wx) && inside(fy0, wy) && inside(fy1, wy)) {
            return WHOLE;
        }
        let (dx, dy) = (fx1 - fx0, fy1 - fy0);
        // Rounding of the points `a + (b - a) t` and of their grid coordinates, in cells: a few
        // ulps of the coordinates' magnitude; 64 of them, plus ten snapping bands.
        let m = [a.x, a.y, b.x, b.y, o[0], o[1]]
            .iter()
            .fold(0.0f64, |m, c| m.max(c.abs()));
        let eps = 10.0 * SNAP_TOL + 64.0 * f64::EPSILON * (m / r + dx.abs() + dy.abs());
        // Along the major axis `p` (so the minor one `q` changes by at most one per slab).
        let swap = dy.abs() > dx.abs();
        let (pa, pb, qa, qb) = if swap {
            (fy0, fy1, fx0, fx1)
        } else {
            (fx0, fx1, fy0, fy1)
        };
        let (p0, q0, p1, q1) = if pa <= pb {
            (pa, qa, pb, qb)
        } else {
            (pb, qb, pa, qa)
        };
        let slope = if p1 > p0 { (q1 - q0) / (p1 - p0) } else { 0.0 };
        let (np, nq) = if swap { (ny, nx) } else { (nx, ny) };
        // The bounds looked up directly. Bounds are non-negative f32 (+inf for an unknown
        // cell), and for those the order of the bits is the order of the values, so one integer
        // comparison with the largest f32 within the limit decides a built cell; anything
        // above it is uncertified, or not built yet (`UNBUILT`, above +inf): then built.
        if !(limit.fast_below >= 0.0) {
            return WHOLE;
        }
        let mut within = limit.fast_below as f32;
        if f64::from(within) > limit.fast_below {
            within = within.next_down();
        }
        let within = within.to_bits();
        let gb = &self.gradient_bounds;
        let cells = &gb.store().cells;
        let (step_p, step_q) = if swap { (gb.cx, 1) } else { (1, gb.cx) };
        let certified = |k: usize| {
            let bits = cells[k].load(Ordering::Relaxed);
            bits <= within || (bits == UNBUILT && self.built_bound_within(k, limit))
        };
        let clamp = |c: i64, n: usize| c.clamp(0, n as i64 - 2) as usize;
        // Coordinates here are at least `-eps > -1`, so truncation toward zero differs from
        // the floor only where both clamp to cell 0; slab -1, skipped so, meets no cell that
        // slab 0 does not.
        let (mut first, mut last) = (i64::MAX, i64::MIN);
        for c in (p0 - eps) as i64..=(p1 + eps) as i64 {
            // The segment's points within `eps` of slab `c`, and their minor coordinates.
            let lo = (c as f64 - eps).max(p0);
            let hi = (c as f64 + 1.0 + eps).min(p1);
            let (ql, qh) = (q0 + (lo - p0) * slope, q0 + (hi - p0) * slope);
            let (qmin, qmax) = (ql.min(qh) - eps, ql.max(qh) + eps);
            let base = clamp(c, np) * step_p;
            let (k0, k1) = (clamp(qmin as i64, nq), clamp(qmax as i64, nq));
            if !(k0..=k1).all(|k| certified(base + k * step_q)) {
                first = first.min(c);
                last = c;
            }
        }
        if first > last {
            return None;
        }
        if pb == pa {
            return WHOLE;
        }
        // The parameters of the uncertified slabs' points, grown by `2 eps` (which also covers
        // the rounding of this division).
        let t = |p: f64| (p - pa) / (pb - pa);
        let (t0, t1) = (
            t(first as f64 - 2.0 * eps),
            t(last as f64 + 1.0 + 2.0 * eps),
        );
        Some((t0.min(t1), t0.max(t1)))
    }

    /// Builds the bound of cell `k` (row-major) and tells whether it is within `limit`.
    #[cold]
    #[inline(never)]
    fn built_bound_within(&self, k: usize, limit: &SlopeLimit) -> bool {
        let cx = self.gradient_bounds.cx;
        f64::from(self.gradient_bound(k % cx, k / cx)) <= limit.fast_below
    }

    /// [`Heightfield::slope_violation_between`] by the pieces alone (no shortcut over cells);
    /// for `0 <= limit < 90` degrees.
    fn slope_violation_walk(
        &self,
        a: Point2<f64>,
        b: Point2<f64>,
        limit: &SlopeLimit,
        keep: (f64, f64),
    ) -> Result<Option<SlopePoint>, TerrainError> {
        let max_deg = limit.max_deg();
        let k2 = (self.grid.resolution() * max_deg.to_radians().tan()).powi(2);
        let tol = k2 * (1.0 + REL_TOL);
        self.walk_pieces(a, b, keep, |p| {
            if f64::from(self.gradient_bound(p.ix, p.iy)) <= limit.fast_below {
                return Walk::Continue;
            }
            match self.decide_piece(a, b, p, tol, max_deg) {
                Some(w) => Walk::Stop(w),
                None => Walk::Continue,
            }
        })
    }

    /// Bernstein subdivision of one piece against `G <= tol`: a witness, or `None` when certified.
    fn decide_piece(
        &self,
        a: Point2<f64>,
        b: Point2<f64>,
        p: &Piece,
        tol: f64,
        max_deg: f64,
    ) -> Option<SlopePoint> {
        let c = self.squared_gradient_along(p);
        if max_coefficient(&c) <= tol {
            return None;
        }
        // Ends of the piece first (they are points of the segment like any other).
        for (s, value) in [(0.0, c[0]), (1.0, c[N])] {
            if value > tol
                && let Some(w) = self.exceeding(Self::piece_point(a, b, p, s), max_deg)
            {
                return Some(w);
            }
        }
        let mut stack: Vec<([f64; N + 1], f64, f64, u32)> = vec![(c, 0.0, 1.0, 0)];
        while let Some((c, s0, s1, depth)) = stack.pop() {
            if max_coefficient(&c) <= tol || depth >= MAX_DEPTH {
                continue;
            }
            let (left, right) = split(&c);
            count_halving();
            let sm = 0.5 * (s0 + s1);
            if left[N] > tol
                && let Some(w) = self.exceeding(Self::piece_point(a, b, p, sm), max_deg)
            {
                return Some(w);
            }
            // Flat to the tolerance: the polynomial varies by at most `tol · REL_TOL` here and
            // its midpoint is within the limit (by the polynomial or by `sample`), so the whole
            // interval is, to the tolerance. Without this, a piece that runs along the limit
            // (the limit equal to the segment's largest slope, on heights whose rounding
            // exceeds the tolerance) would be halved down to `MAX_DEPTH` everywhere: 2^40
            // intervals.
            if coefficient_spread(&c) <= tol * REL_TOL {
                continue;
            }
            stack.push((right, sm, s1, depth + 1));
            stack.push((left, s0, sm, depth + 1));
        }
        None
    }

    /// The largest slope on the closed segment `a → b` and a point where it occurs, or an error
    /// (naming a point) when part of the segment has no height.
    ///
    /// Exact to a stated tolerance, not sampled: per piece (cell) the squared gradient is a
    /// polynomial of degree at most 10, maximised by Bernstein branch and bound; cells whose
    /// gradient bound cannot beat the best value found are skipped. No point of the segment has
    /// a slope more than 1e-9 degrees above the returned one (the value's own rounding aside).
    /// The pieces are closed, so where a bilinear gradient jumps (at the edge of a grid line's
    /// band) the value may be the limit from one side; the returned point is then the point of
    /// that side nearest the edge among a few tried, where the slope is within a hair of it.
    pub fn max_slope_along(
        &self,
        a: Point2<f64>,
        b: Point2<f64>,
    ) -> Result<SlopePoint, TerrainError> {
        let sa = self.try_sample(a)?;
        let sb = self.try_sample(b)?;
        let r = self.grid.resolution();
        // Best squared gradient in index units, and where: a point, and the piece and its
        // parameter when it came from a piece's polynomial.
        type Where = (Point2<f64>, Option<(Piece, f64)>);
        let (mut best, mut at): (f64, Where) = if sb.gradient.norm() > sa.gradient.norm() {
            ((sb.gradient.norm() * r).powi(2), (b, None))
        } else {
            ((sa.gradient.norm() * r).powi(2), (a, None))
        };
        let consider = |g2: f64, p: &Piece, s: f64, best: &mut f64, at: &mut Where| {
            if g2 > *best {
                *best = g2;
                *at = (Self::piece_point(a, b, p, s), Some((*p, s)));
            }
        };
        self.walk_pieces(a, b, ALL, |p| {
            let bound = f64::from(self.gradient_bound(p.ix, p.iy)) * r;
            if bound * bound <= best * (1.0 + REL_TOL) {
                return Walk::<()>::Continue;
            }
            let c = self.squared_gradient_along(p);
            consider(c[0], p, 0.0, &mut best, &mut at);
            consider(c[N], p, 1.0, &mut best, &mut at);
            let mut stack: Vec<([f64; N + 1], f64, f64, u32)> = vec![(c, 0.0, 1.0, 0)];
            while let Some((c, s0, s1, depth)) = stack.pop() {
                if max_coefficient(&c) <= best * (1.0 + REL_TOL) || depth >= MAX_DEPTH {
                    continue;
                }
                let (left, right) = split(&c);
                count_halving();
                let sm = 0.5 * (s0 + s1);
                consider(left[N], p, sm, &mut best, &mut at);
                // Flat to the tolerance: nothing here exceeds the midpoint's value (now at
                // most `best`) by more than `best · REL_TOL` (see `decide_piece`).
                if coefficient_spread(&c) <= best * REL_TOL {
                    continue;
                }
                // The half with the larger coefficients first: it raises `best` sooner.
                if max_coefficient(&left) > max_coefficient(&right) {
                    stack.push((right, sm, s1, depth + 1));
                    stack.push((left, s0, sm, depth + 1));
                } else {
                    stack.push((left, s0, sm, depth + 1));
                    stack.push((right, sm, s1, depth + 1));
                }
            }
            Walk::Continue
        })?;
        let slope_deg = (best.max(0.0).sqrt() / r).atan().to_degrees();
        let (mut point, from) = at;
        if let Some((p, s)) = from
            && (s == 0.0 || s == 1.0)
        {
            // The end of a piece: `sample` may evaluate it in the neighbouring piece (a band's
            // edge, where a bilinear gradient jumps). Step into the piece (a band is a few 1e-9
            // of a cell long) until `sample` agrees to 1e-9 degrees, keeping the closest point.
            let slope_at = |q: Point2<f64>| {
                self.sample(q)
                    .map_or(f64::NEG_INFINITY, |x| x.slope().to_degrees())
            };
            let mut off = (slope_at(point) - slope_deg).abs();
            for k in [40, 30, 20, 10, 4, 1] {
                if off <= 1e-9 {
                    break;
                }
                let h = 0.5f64.powi(k);
                let q = Self::piece_point(a, b, &p, if s == 0.0 { h } else { 1.0 - h });
                let d = (slope_at(q) - slope_deg).abs();
                if d < off {
                    (off, point) = (d, q);
                }
            }
        }
        Ok(SlopePoint { point, slope_deg })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ElevationGrid;
    use proptest::prelude::*;
    use rand::{RngExt, SeedableRng};

    /// Brute force: the slope (as `sample` evaluates it) every `1e-4` of the segment's length,
    /// both ends included; `None` where a sample has no height.
    pub(super) fn dense(
        field: &Heightfield,
        a: Point2<f64>,
        b: Point2<f64>,
    ) -> Option<(f64, Point2<f64>)> {
        let n = 10_000;
        let mut best = (f64::NEG_INFINITY, a);
        for i in 0..=n {
            let q = if i == n {
                b
            } else {
                a + (b - a) * (i as f64 / n as f64)
            };
            let d = field.sample(q)?.slope().to_degrees();
            if d > best.0 {
                best = (d, q);
            }
        }
        Some(best)
    }

    /// Brute force around the grid lines, where bilinear gradients jump and `sample` puts points
    /// within 1e-9 of a cell on the line: the parameters where either coordinate crosses a grid
    /// line or is 1e-9 of a cell off it cut the segment into intervals; the slope at three points
    /// inside each (near both ends and in the middle; not in rounding slivers shorter than
    /// `SLIVER` cells, which the exact walk leaves to their neighbours) and at the ends (the
    /// largest, or `-inf`).
    pub(super) fn at_crossings(field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> f64 {
        let g = field.grid();
        let (o, r) = (g.origin(), g.resolution());
        let (fa, fb) = (((a - Point2::from(o)) / r), ((b - Point2::from(o)) / r));
        let mut ts = vec![0.0, 1.0];
        for (f0, f1, n) in [(fa.x, fb.x, g.nx()), (fa.y, fb.y, g.ny())] {
            if f1 == f0 {
                continue;
            }
            for k in 0..n {
                for off in [-1e-9, 0.0, 1e-9] {
                    let t = (k as f64 + off - f0) / (f1 - f0);
                    if t > 0.0 && t < 1.0 {
                        ts.push(t);
                    }
                }
            }
        }
        ts.sort_by(f64::total_cmp);
        let mut best = f64::NEG_INFINITY;
        let mut at = |t: f64| {
            let q = if t >= 1.0 { b } else { a + (b - a) * t };
            if let Some(s) = field.sample(q) {
                best = best.max(s.slope().to_degrees());
            }
        };
        // Not inside rounding slivers, nor within SLIVER of a cell of an edge (a quarter of a
        // short interval): `sample`'s own grid coordinates carry rounding (~1e-14 of a cell),
        // so right at an edge it may take the sliver's cell (see `walk_pieces`).
        let span = (fb - fa).abs().max();
        let margin = SLIVER / span.max(f64::MIN_POSITIVE);
        for w in ts.windows(2) {
            let len = w[1] - w[0];
            let d = (1e-6 * len).max(margin.min(0.25 * len));
            if len * span >= SLIVER {
                for t in [w[0] + d, 0.5 * (w[0] + w[1]), w[1] - d] {
                    at(t);
                }
            }
        }
        at(0.0);
        at(1.0);
        best
    }

    /// Distance from `q` to the segment `a → b`.
    fn off_segment(q: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> f64 {
        let ab = b - a;
        let t = if ab.norm_squared() > 0.0 {
            ((q - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (a + ab * t - q).norm()
    }

    /// A random terrain: rough (independent node heights) or smooth (a few long waves), around
    /// `offset`, with unknown nodes when `holes`.
    pub(super) fn terrain(seed: u64, smooth: bool, offset: f64, holes: bool) -> ElevationGrid {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let (nx, ny) = (rng.random_range(2..12), rng.random_range(2..12));
        let r = rng.random_range(0.05..2.0);
        let amp = rng.random_range(0.0..2.5) * r;
        let waves: Vec<[f64; 4]> = (0..3)
            .map(|_| {
                [
                    rng.random_range(0.0..amp * 4.0),
                    rng.random_range(-0.8..0.8) / r,
                    rng.random_range(-0.8..0.8) / r,
                    rng.random_range(0.0..6.3),
                ]
            })
            .collect();
        let mut h = Vec::with_capacity(nx * ny);
        for iy in 0..ny {
            for ix in 0..nx {
                let (x, y) = (ix as f64 * r, iy as f64 * r);
                let z = if holes && rng.random_bool(0.08) {
                    f64::NAN
                } else if smooth {
                    waves
                        .iter()
                        .map(|w| w[0] * (w[1] * x + w[2] * y + w[3]).sin())
                        .sum::<f64>()
                } else {
                    amp * rng.random_range(-1.0..1.0)
                };
                h.push(offset + z);
            }
        }
        let origin = [rng.random_range(-20.0..20.0), rng.random_range(-20.0..20.0)];
        ElevationGrid::from_heights(h, nx, ny, r, origin).unwrap()
    }

    /// Random segments: anywhere in the bounds, node to node (grid edges, along grid lines and
    /// diagonals), through nodes, and degenerate.
    fn segments(
        grid: &ElevationGrid,
        rng: &mut rand_pcg::Pcg64,
    ) -> Vec<(Point2<f64>, Point2<f64>)> {
        let b = grid.bounds();
        let node = |i: usize, j: usize| {
            let [x, y] = grid.node_position(i, j);
            Point2::new(x, y)
        };
        let mut out = Vec::new();
        for k in 0..12 {
            let anywhere = |rng: &mut rand_pcg::Pcg64| {
                Point2::new(
                    rng.random_range(b.min_x..=b.max_x),
                    rng.random_range(b.min_y..=b.max_y),
                )
            };
            let (i, j) = (
                rng.random_range(0..grid.nx()),
                rng.random_range(0..grid.ny()),
            );
            let seg = match k % 4 {
                0 | 1 => (anywhere(rng), anywhere(rng)),
                2 => {
                    let (di, dj) =
                        [(1, 0), (0, 1), (1, 1), (1, -1), (2, 1)][rng.random_range(0..5)];
                    let i2 = (i as i64 + di).clamp(0, grid.nx() as i64 - 1) as usize;
                    let j2 = (j as i64 + dj).clamp(0, grid.ny() as i64 - 1) as usize;
                    (node(i, j), node(i2, j2))
                }
                _ => {
                    // Through node (i, j) from a random point, extended to the other side.
                    let p = anywhere(rng);
                    let q = node(i, j) + (node(i, j) - p) * rng.random_range(0.0..1.0);
                    let q = Point2::new(q.x.clamp(b.min_x, b.max_x), q.y.clamp(b.min_y, b.max_y));
                    (p, q)
                }
            };
            out.push(seg);
        }
        out.push((node(0, 0), node(0, 0)));
        out
    }

    fn check_terrain(grid: ElevationGrid, seed: u64) -> Result<(), TestCaseError> {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        for interpolation in [Interpolation::Bilinear, Interpolation::Bicubic] {
            let field = Heightfield::new(grid.clone(), interpolation);
            for (a, b) in segments(&grid, &mut rng) {
                let truth = dense(&field, a, b);
                let max = field.max_slope_along(a, b);
                let Some((dense_max, _)) = truth else {
                    // Dense sampling found a point without height: so does the exact walk.
                    prop_assert!(max.is_err(), "{interpolation:?} {a} -> {b}: {max:?}");
                    prop_assert!(field.slope_violation(a, b, &SlopeLimit::new(45.0)).is_err());
                    continue;
                };
                let max = match max {
                    Ok(max) => max,
                    Err(TerrainError::UnknownCell { x, y }) => {
                        // A sliver of unknown cell that the dense samples missed: then a point
                        // without height lies on the segment.
                        prop_assert!(field.sample(Point2::new(x, y)).is_none());
                        continue;
                    }
                    Err(other) => return Err(TestCaseError::fail(format!("{other:?}"))),
                };
                // Bilinear slopes jump at grid lines (and where `sample` puts a point on a line,
                // the cell it picks may be neither neighbouring piece's), so the brute force also
                // samples at and just beside every grid-line crossing.
                let brute = dense_max.max(at_crossings(&field, a, b));
                // The maximum is at least every sample, and attained (to rounding) on the segment.
                // Around the grid lines, 1e-7 degrees: next to a rounding sliver (left to its
                // neighbours), `sample` can be that much steeper a few 1e-9 of a cell away.
                prop_assert!(
                    max.slope_deg >= dense_max - 1e-9 && max.slope_deg >= brute - 1e-7,
                    "{interpolation:?} {a} -> {b}: {} < {dense_max} or {brute}",
                    max.slope_deg
                );
                prop_assert!(
                    max.slope_deg <= brute + 1e-3,
                    "{interpolation:?} {a} -> {b}: {} >> {brute}",
                    max.slope_deg
                );
                prop_assert!(off_segment(max.point, a, b) <= 1e-9 * (1.0 + (b - a).norm()));
                let at = field.sample(max.point).unwrap().slope().to_degrees();
                prop_assert!(
                    (at - max.slope_deg).abs() <= 1e-7,
                    "{interpolation:?} {a} -> {b}: {at} at {} vs {}",
                    max.point,
                    max.slope_deg
                );
                let mut limits = vec![
                    brute,
                    brute + 1e-7,
                    brute - 1e-7,
                    max.slope_deg,
                    max.slope_deg + 1e-8,
                    max.slope_deg - 1e-8,
                    rng.random_range(0.0..brute.max(1e-3) * 1.2),
                    0.0,
                    90.0,
                ];
                limits.retain(|l| *l >= 0.0);
                for max_deg in limits {
                    let limit = SlopeLimit::new(max_deg);
                    match field.slope_violation(a, b, &limit) {
                        Ok(None) => prop_assert!(
                            dense_max <= max_deg + 1e-9 && brute <= max_deg + 1e-7,
                            "{interpolation:?} {a} -> {b}: accepted at {max_deg}, sampled \
                             {dense_max}, {brute} around grid lines"
                        ),
                        Ok(Some(w)) => {
                            prop_assert!(w.slope_deg > max_deg);
                            let at = field.sample(w.point).unwrap().slope().to_degrees();
                            prop_assert_eq!(at, w.slope_deg);
                            prop_assert!(
                                off_segment(w.point, a, b) <= 1e-9 * (1.0 + (b - a).norm())
                            );
                        }
                        Err(e) => return Err(TestCaseError::fail(format!("{a} -> {b}: {e}"))),
                    }
                }
                // Consistent with the maximum: clearly above it passes, clearly below it fails.
                prop_assert_eq!(
                    field.slope_violation(a, b, &SlopeLimit::new(max.slope_deg + 1e-6)),
                    Ok(None)
                );
                // The maximum is attained, so just below it fails.
                if max.slope_deg > 1e-6 {
                    let below = field.slope_violation(a, b, &SlopeLimit::new(max.slope_deg - 1e-6));
                    prop_assert!(
                        matches!(below, Ok(Some(_))),
                        "{interpolation:?} {a:?} -> {b:?}: {max:?} {below:?}"
                    );
                }
            }
        }
        Ok(())
    }

    /// A case the property test below found (2026-12-25) that ran for over half an hour: rough
    /// heights 188 m below 0, slopes under half a degree, so the coefficients' rounding (about
    /// 2e-11 of `tan² θ`) exceeds the comparison's tolerance, and the limit set to a segment's
    /// own largest slope. Every interval along the limit stayed undecided down to `MAX_DEPTH`.
    /// Now flat intervals end the halving: the whole check (every segment, both interpolants,
    /// nine limits each) takes a bounded number of halvings.
    #[test]
    fn a_limit_equal_to_the_largest_slope_on_offset_heights_ends_quickly() {
        let seed = 129268964703244634;
        HALVINGS.with(|h| h.set(0));
        BUDGET.with(|b| b.set(200_000));
        check_terrain(
            terrain(seed, false, -188.5082260023342, false),
            seed ^ 0xabcd,
        )
        .unwrap();
    }

    /// The same on a plane: a bilinear incline at 800 m whose slope is exactly the limit along
    /// whole segments (every interval touches the limit).
    #[test]
    fn a_plane_at_the_limit_is_accepted_without_halving_to_the_end() {
        let (nx, ny, r) = (9, 7, 0.1);
        let grad = 0.004;
        let h: Vec<f64> = (0..nx * ny)
            .map(|k| 800.0 + grad * ((k % nx) as f64 * r) + 0.5 * grad * ((k / nx) as f64 * r))
            .collect();
        let grid = ElevationGrid::from_heights(h, nx, ny, r, [0.0, 0.0]).unwrap();
        for interpolation in [Interpolation::Bilinear, Interpolation::Bicubic] {
            let field = Heightfield::new(grid.clone(), interpolation);
            let (a, b) = (Point2::new(0.05, 0.07), Point2::new(0.73, 0.52));
            let max = field.max_slope_along(a, b).unwrap();
            HALVINGS.with(|h| h.set(0));
            BUDGET.with(|b| b.set(10_000));
            for limit in [
                max.slope_deg,
                max.slope_deg * (1.0 + 1e-13),
                max.slope_deg * (1.0 - 1e-13),
            ] {
                let _ = field
                    .slope_violation(a, b, &SlopeLimit::new(limit))
                    .unwrap();
            }
            // Well inside or well outside, the answer is certain.
            assert!(
                field
                    .slope_violation(a, b, &SlopeLimit::new(max.slope_deg + 1e-6))
                    .unwrap()
                    .is_none()
            );
            assert!(
                field
                    .slope_violation(a, b, &SlopeLimit::new(max.slope_deg - 1e-6))
                    .unwrap()
                    .is_some()
            );
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        /// Accepted ⇒ the slope sampled every 1e-4 of the segment's length never exceeds the
        /// limit (1e-9 degrees); rejected ⇒ the witness is on the segment and exceeds it; the
        /// maximum bounds every sample. Rough and smooth terrains, both interpolants, heights
        /// near 0 and far from it.
        #[test]
        fn certified_check_and_maximum_agree_with_dense_sampling(
            seed: u64,
            smooth: bool,
            offset in prop_oneof![Just(0.0), -300.0..300.0f64],
        ) {
            check_terrain(terrain(seed, smooth, offset, false), seed ^ 0xabcd)?;
        }

        /// The same with unknown nodes: a segment through an unknown cell is an error naming a
        /// point without height.
        #[test]
        fn certified_check_with_holes(seed: u64, smooth: bool) {
            check_terrain(terrain(seed, smooth, 0.0, true), seed ^ 0x1234)?;
        }
    }

    /// The Bernstein machinery against the monomial form: products and halves evaluate to the
    /// same polynomial.
    #[test]
    fn bernstein_sum_of_squares_and_split_evaluate_like_the_polynomial() {
        let f = [0.3, -1.2, 0.7, 2.0, -0.4, 0.1];
        let g = [-0.5, 0.2, 0.9, -1.1, 0.6, 0.05];
        let horner = |p: &[f64], s: f64| p.iter().rev().fold(0.0, |acc, c| acc * s + c);
        let bern = |c: &[f64; N + 1], s: f64| {
            (0..=N)
                .map(|k| c[k] * binomial(N, k) * s.powi(k as i32) * (1.0 - s).powi((N - k) as i32))
                .sum::<f64>()
        };
        let c = sum_of_squares(&to_bernstein(&f), &to_bernstein(&g));
        let (l, r) = split(&c);
        for i in 0..=20 {
            let s = i as f64 / 20.0;
            let want = horner(&f, s).powi(2) + horner(&g, s).powi(2);
            assert!((bern(&c, s) - want).abs() < 1e-12, "{s}");
            assert!((bern(&l, s) - bern(&c, 0.5 * s)).abs() < 1e-12);
            assert!((bern(&r, s) - bern(&c, 0.5 + 0.5 * s)).abs() < 1e-12);
        }
    }

    /// The polynomial of a piece evaluates to the squared gradient that `eval` computes, at
    /// random points of random pieces of random cells.
    #[test]
    fn piece_polynomial_equals_the_evaluated_gradient() {
        let bern = |c: &[f64; N + 1], s: f64| {
            (0..=N)
                .map(|k| c[k] * binomial(N, k) * s.powi(k as i32) * (1.0 - s).powi((N - k) as i32))
                .sum::<f64>()
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        for seed in 0..20 {
            let grid = terrain(seed, seed % 2 == 0, 0.0, false);
            for interpolation in [Interpolation::Bilinear, Interpolation::Bicubic] {
                let field = Heightfield::new(grid.clone(), interpolation);
                let r = grid.resolution();
                for _ in 0..20 {
                    let (ix, iy) = (
                        rng.random_range(0..grid.nx() - 1),
                        rng.random_range(0..grid.ny() - 1),
                    );
                    let (u0, v0, u1, v1) = (
                        rng.random_range(0.0..1.0),
                        rng.random_range(0.0..1.0),
                        rng.random_range(0.0..1.0),
                        rng.random_range(0.0..1.0),
                    );
                    let piece = Piece {
                        ix,
                        iy,
                        t0: 0.0,
                        t1: 1.0,
                        u0,
                        v0,
                        du: u1 - u0,
                        dv: v1 - v0,
                    };
                    let c = field.squared_gradient_along(&piece);
                    for k in 0..=10 {
                        let s = k as f64 / 10.0;
                        let g = field
                            .eval(ix, iy, u0 + s * (u1 - u0), v0 + s * (v1 - v0))
                            .gradient
                            * r;
                        let want = g.norm_squared();
                        assert!(
                            (bern(&c, s) - want).abs() <= 1e-9 * (1.0 + want),
                            "{interpolation:?} seed {seed} cell ({ix}, {iy}) s {s}: {} vs {want}",
                            bern(&c, s)
                        );
                    }
                }
            }
        }
    }

    /// On a plane the slope is its angle everywhere: the check flips exactly at the angle (to
    /// the tolerance), and the maximum is the angle.
    #[test]
    fn a_plane_flips_at_its_angle() {
        let t = 20f64.to_radians().tan();
        let (nx, ny, r) = (8, 6, 0.4);
        let h = (0..nx * ny)
            .map(|k| 100.0 + t * (0.6 * (k % nx) as f64 + 0.8 * (k / nx) as f64) * r)
            .collect();
        let grid = ElevationGrid::from_heights(h, nx, ny, r, [0.0, 0.0]).unwrap();
        for interpolation in [Interpolation::Bilinear, Interpolation::Bicubic] {
            let field = Heightfield::new(grid.clone(), interpolation);
            let (a, b) = (Point2::new(0.1, 0.3), Point2::new(2.7, 1.9));
            let m = field.max_slope_along(a, b).unwrap();
            assert!((m.slope_deg - 20.0).abs() < 1e-9, "{}", m.slope_deg);
            assert_eq!(
                field.slope_violation(a, b, &SlopeLimit::new(20.0 + 1e-8)),
                Ok(None)
            );
            let w = field
                .slope_violation(a, b, &SlopeLimit::new(20.0 - 1e-8))
                .unwrap()
                .unwrap();
            assert_eq!(w.point, a);
            assert!(
                field
                    .slope_violation(a, Point2::new(9.0, 1.0), &SlopeLimit::new(45.0))
                    .is_err()
            );
            assert!(matches!(
                field.slope_violation(a, b, &SlopeLimit::new(-1.0)),
                Ok(Some(SlopePoint { point, .. })) if point == a
            ));
        }
    }

    /// A bump between two sample points: sampling at half a resolution misses it, the
    /// certified check does not.
    #[test]
    fn a_steep_spot_between_samples_is_found() {
        // One raised node in a flat bicubic grid: the slope peaks inside the cells around it.
        let (nx, ny, r) = (9, 9, 1.0);
        let mut h = vec![0.0; nx * ny];
        h[4 * nx + 4] = 0.6;
        let field = Heightfield::new(
            ElevationGrid::from_heights(h, nx, ny, r, [0.0, 0.0]).unwrap(),
            Interpolation::Bicubic,
        );
        let (a, b) = (Point2::new(1.21, 3.7), Point2::new(7.21, 3.7));
        let m = field.max_slope_along(a, b).unwrap();
        let (dense_max, _) = dense(&field, a, b).unwrap();
        assert!(
            (m.slope_deg - dense_max).abs() < 1e-6,
            "{} vs {dense_max}",
            m.slope_deg
        );
        // Samples every half resolution (the former check) stay below the maximum.
        let coarse = (0..=12)
            .map(|i| {
                field
                    .slope(a + (b - a) * (i as f64 / 12.0))
                    .unwrap()
                    .to_degrees()
            })
            .fold(0.0, f64::max);
        assert!(coarse < m.slope_deg - 0.2, "{coarse} vs {}", m.slope_deg);
        let limit = SlopeLimit::new(0.5 * (coarse + m.slope_deg));
        let w = field.slope_violation(a, b, &limit).unwrap().unwrap();
        assert!(w.slope_deg > limit.max_deg());
    }

    /// A rough bilinear terrain (proptest seed 9077843373618749375) and a segment that passes
    /// within 1e-9 of a cell of node (7, 2) and then runs just below the grid line y = 2 at a
    /// shallow angle. `sample` puts those points on the line, so it evaluates them in cell
    /// (6, 2), which the segment never enters: 71.92 degrees there, against 69.51 at the end
    /// `b`. The walk once cut only at grid lines (cell (6, 1) after the node), so the maximum
    /// reported 69.51 and a limit just below 71.92 was accepted although `sample` exceeds it.
    #[test]
    fn a_point_that_sample_snaps_into_a_cell_the_segment_misses_is_checked() {
        let seed = 9_077_843_373_618_749_375;
        let field = Heightfield::new(terrain(seed, false, 0.0, false), Interpolation::Bilinear);
        let a = Point2::new(4.731518870511073, 14.92670153127766);
        let b = Point2::new(2.9360984499497285, 14.924917997895545);
        let brute = dense(&field, a, b)
            .unwrap()
            .0
            .max(at_crossings(&field, a, b));
        assert!(brute > 71.92, "{brute}");
        let max = field.max_slope_along(a, b).unwrap();
        assert!((max.slope_deg - brute).abs() < 1e-6, "{max:?} vs {brute}");
        let at = field.sample(max.point).unwrap().slope().to_degrees();
        assert!((at - max.slope_deg).abs() < 1e-9, "{at} vs {max:?}");
        let w = field
            .slope_violation(a, b, &SlopeLimit::new(max.slope_deg - 1e-6))
            .unwrap()
            .unwrap();
        assert!(w.slope_deg > max.slope_deg - 1e-6);
        assert_eq!(
            field.sample(w.point).unwrap().slope().to_degrees(),
            w.slope_deg
        );
        assert_eq!(
            field.slope_violation(a, b, &SlopeLimit::new(max.slope_deg + 1e-9)),
            Ok(None)
        );
        // The whole proptest case.
        check_terrain(terrain(seed, false, 0.0, false), seed ^ 0xabcd).unwrap();
    }

    /// Brute force for the shortcut over cells: the cell `sample` evaluates in (`locate`) at
    /// points every 1e-4 of the segment's length and where either grid coordinate is at, or
    /// up to 2e-9 of a cell from, a grid line (inside and outside the snapping bands, and on
    /// their edges), at the parameters outside `skip`: true when every such cell is certified
    /// within `limit` by its bound.
    fn sampled_cells_within(
        field: &Heightfield,
        a: Point2<f64>,
        b: Point2<f64>,
        limit: &SlopeLimit,
        skip: (f64, f64),
    ) -> bool {
        let g = field.grid();
        let (o, r) = (g.origin(), g.resolution());
        let (fa, fb) = (((a - Point2::from(o)) / r), ((b - Point2::from(o)) / r));
        let mut ts: Vec<f64> = (0..=10_000).map(|i| i as f64 / 10_000.0).collect();
        for (f0, f1, n) in [(fa.x, fb.x, g.nx()), (fa.y, fb.y, g.ny())] {
            if f1 == f0 {
                continue;
            }
            for k in 0..n {
                for off in [
                    -2e-9, -1.01e-9, -1e-9, -0.99e-9, -0.5e-9, 0.0, 0.5e-9, 0.99e-9, 1e-9, 1.01e-9,
                    2e-9,
                ] {
                    let t = (k as f64 + off - f0) / (f1 - f0);
                    if (0.0..=1.0).contains(&t) {
                        ts.push(t);
                    }
                }
            }
        }
        ts.into_iter()
            .filter(|t| *t < skip.0 || *t > skip.1)
            .all(|t| {
                let q = if t >= 1.0 { b } else { a + (b - a) * t };
                matches!(field.locate(q), Ok((ix, iy, _, _)) if field.cell_within(ix, iy, limit))
            })
    }

    /// Segments that run along grid lines, at and beside them (inside, on the edge of and
    /// outside the snapping band), at shallow angles across them, through nodes, and anywhere.
    fn line_hugging_segments(
        grid: &ElevationGrid,
        rng: &mut rand_pcg::Pcg64,
    ) -> Vec<(Point2<f64>, Point2<f64>)> {
        let (nx, ny) = (grid.nx(), grid.ny());
        let (o, r) = (grid.origin(), grid.resolution());
        let at = |fx: f64, fy: f64| {
            Point2::new(
                o[0] + fx.clamp(0.0, (nx - 1) as f64) * r,
                o[1] + fy.clamp(0.0, (ny - 1) as f64) * r,
            )
        };
        let offsets = [
            0.0, 1e-10, -1e-10, 5e-10, -5e-10, 1e-9, -1e-9, 2e-9, -2e-9, 1e-8, -1e-8, 1e-7, -1e-7,
            1e-3, -1e-3,
        ];
        let mut out = Vec::new();
        for k in 0..24 {
            let off = offsets[rng.random_range(0..offsets.len())];
            let off2 = offsets[rng.random_range(0..offsets.len())];
            let (i, j) = (
                rng.random_range(0..nx) as f64,
                rng.random_range(0..ny) as f64,
            );
            let (s0, s1) = (
                rng.random_range(0.0..(nx - 1) as f64),
                rng.random_range(0.0..(nx - 1) as f64),
            );
            let (w0, w1) = (
                rng.random_range(0.0..(ny - 1) as f64),
                rng.random_range(0.0..(ny - 1) as f64),
            );
            let seg = match k % 6 {
                // Along (or beside) a row line, from anywhere on it to anywhere.
                0 => (at(s0, j + off), at(s1, j + off)),
                // Along (or beside) a column line.
                1 => (at(i + off, w0), at(i + off, w1)),
                // At a shallow angle across a row line: the ends off by different amounts.
                2 => (at(s0, j + off), at(s1, j + off2)),
                3 => (at(i + off, w0), at(i + off2, w1)),
                // From (beside) a node along a diagonal.
                4 => {
                    let d = rng.random_range(1..4) as f64
                        * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                    (at(i + off, j + off2), at(i + off + d, j + off2 + d))
                }
                _ => (at(s0, w0), at(s1, w1)),
            };
            out.push(seg);
        }
        out
    }

    /// The shortcut over cells is exact: where it certifies the whole segment, every cell
    /// `sample` evaluates a point of the segment in is certified by its bound (brute force
    /// along the segment and around every grid line), the walk over all the pieces accepts
    /// too, and the dense and grid-line samples stay within the limit; where it leaves a range
    /// of parameters to the pieces, the points outside it are in certified cells, and the walk
    /// over the pieces in that range gives exactly the answer of the walk over all of them.
    /// Limits at and around the bounds of random cells, so that it must tell a cell across a
    /// line from one beside it.
    #[test]
    fn cells_shortcut_is_exact_along_and_across_grid_lines_and_through_nodes() {
        let (mut whole, mut partial, mut left) = (0, 0, 0);
        for seed in 0..60u64 {
            let mut rng = rand_pcg::Pcg64::seed_from_u64(seed ^ 0x5eed);
            let offset = if seed % 2 == 0 { 0.0 } else { 120.0 };
            let grid = terrain(seed, seed % 3 == 0, offset, seed % 5 == 4);
            for interpolation in [Interpolation::Bilinear, Interpolation::Bicubic] {
                let field = Heightfield::new(grid.clone(), interpolation);
                for (a, b) in line_hugging_segments(&grid, &mut rng) {
                    let (ix, iy) = (
                        rng.random_range(0..grid.nx() - 1),
                        rng.random_range(0..grid.ny() - 1),
                    );
                    let bound = field.cell_slope_bound(ix, iy).min(89.0);
                    for max_deg in [bound + 1e-4, bound - 1e-9, bound + 0.5, 89.0, 5.0] {
                        let limit = SlopeLimit::new(max_deg);
                        let case = format!("{interpolation:?} seed {seed} {a} -> {b} at {max_deg}");
                        let Some(keep) = field.uncertified_range(a, b, &limit) else {
                            whole += 1;
                            assert!(
                                sampled_cells_within(&field, a, b, &limit, ALL),
                                "{case}: a point in an uncertified cell"
                            );
                            assert_eq!(
                                field.slope_violation_walk(a, b, &limit, ALL),
                                Ok(None),
                                "{case}"
                            );
                            let brute = dense(&field, a, b)
                                .unwrap()
                                .0
                                .max(at_crossings(&field, a, b));
                            assert!(brute <= max_deg + 1e-9, "{case}: {brute}");
                            continue;
                        };
                        if keep.0 > 0.0 || keep.1 < 1.0 {
                            partial += 1;
                        } else {
                            left += 1;
                        }
                        assert!(
                            sampled_cells_within(&field, a, b, &limit, keep),
                            "{case}: a point outside {keep:?} in an uncertified cell"
                        );
                        assert_eq!(
                            field.slope_violation_walk(a, b, &limit, keep),
                            field.slope_violation_walk(a, b, &limit, ALL),
                            "{case}: {keep:?}"
                        );
                    }
                }
            }
        }
        // Not vacuous: every outcome occurs often.
        assert!(
            whole > 1000 && partial > 300 && left > 300,
            "{whole} certified, {partial} partly, {left} left to the pieces"
        );
    }

    /// A steep row of cells above a flat plain (bilinear): a segment just below the line
    /// between them, inside the snapping band, is evaluated in the steep cells, so the shortcut
    /// declines and the walk rejects it; outside the band it lies in the flat cells, and both
    /// accept.
    #[test]
    fn cells_shortcut_follows_the_snapping_band_beside_a_steep_row() {
        let (nx, ny, r) = (8, 6, 0.5);
        // Rows 0..=3 flat, row 4 raised by 1 m: cells of row 3 (between y = 3 and 4) are steep.
        let h = (0..nx * ny)
            .map(|k| if k / nx >= 4 { 1.0 } else { 0.0 })
            .collect();
        let grid = ElevationGrid::from_heights(h, nx, ny, r, [0.0, 0.0]).unwrap();
        let field = Heightfield::new(grid, Interpolation::Bilinear);
        let limit = SlopeLimit::new(10.0);
        for (off, in_band) in [(5e-10, true), (0.9e-9, true), (1e-6, false), (1e-3, false)] {
            let y = (3.0 - off) * r;
            let (a, b) = (Point2::new(0.3, y), Point2::new(3.1, y));
            let walk = field.slope_violation_walk(a, b, &limit, ALL).unwrap();
            assert_eq!(walk.is_some(), in_band, "{off}: {walk:?}");
            assert_eq!(field.slope_violation(a, b, &limit).unwrap(), walk);
            // In the band the steep cells are left to the pieces; far enough from it the
            // shortcut decides alone.
            assert_eq!(
                field.uncertified_range(a, b, &limit).is_some(),
                in_band,
                "{off}"
            );
        }
    }
}
