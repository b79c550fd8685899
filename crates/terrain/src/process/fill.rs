//! Hole filling: harmonic (Laplace) interpolation, inverse-distance weighting, and the fill
//! bounded by the data around each node.
//!
//! A *hole* is a 4-connected component of unknown nodes that contains no node on the grid's
//! border: a gap inside the scanned area, enclosed by known nodes (the known nodes around it
//! form an 8-connected ring). Unknown regions connected to the border lie outside the scanned
//! area and stay unknown, except with [`HoleFill::HarmonicAll`]. [`HoleFill::Bounded`] asks
//! instead whether data surrounds each unknown node closely, whether or not its gap reaches
//! the border.
//!
//! Every fill works on deviations from a reference height (the mid-range of the known
//! heights truncated to whole metres), so a datum of 1e8 m costs no precision: the solver's
//! tolerance and the weights see the relief, not the datum.

use crate::{ElevationGrid, TerrainError};

/// How [`ElevationGrid::fill_holes`] fills unknown nodes.
///
/// A *hole* is a 4-connected component of unknown nodes that contains no node on the grid's
/// border: a gap inside the scanned area, enclosed by known nodes (which form an 8-connected
/// ring around it). Unknown regions connected to the border lie outside the scanned area and
/// stay unknown, except with [`HoleFill::HarmonicAll`]. [`ElevationGrid::interior_holes`]
/// lists the holes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HoleFill {
    /// Solve Laplace's equation `∇²h = 0` (5-point stencil) on the nodes of each interior hole,
    /// with the known nodes around it as Dirichlet boundary: the smoothest surface that meets
    /// the data (a plane, and any discrete harmonic function, is filled back exactly). Solved
    /// by Jacobi-preconditioned conjugate gradients to a relative residual of 1e-10.
    Harmonic {
        /// Holes with more nodes than this are left unknown; `None` fills every interior hole.
        max_hole_cells: Option<usize>,
    },
    /// Harmonic filling of *every* unknown node, including regions connected to the border
    /// (zero normal derivative at the grid's edge): the grid ends up fully known.
    HarmonicAll,
    /// Inverse-distance weighting of the known nodes within `radius_m` of each node of an
    /// interior hole, with weights `1 / distance^power`. Hole nodes with no known node within
    /// the radius stay unknown. Cost: each hole node visits the nodes of its radius' window.
    InverseDistance {
        /// Search radius in metres (> 0).
        radius_m: f64,
        /// Distance exponent (≥ 0; 2 is the usual choice, 0 gives the plain mean).
        power: f64,
    },
    /// Fill an unknown node when data surrounds it closely: the plane around it is cut into 8
    /// sectors of 45°, and the node is filled when at least `min_sectors` of them hold a known
    /// node within `radius_m`, whether or not its gap reaches the grid's border. Nodes farther
    /// than `radius_m` from any data always stay unknown; so do nodes at the edge of the scan
    /// (data on one side only: 4 or 5 sectors). The chosen nodes are filled harmonically
    /// (Laplace, the known nodes as boundary, a natural boundary towards nodes left unknown);
    /// a chosen node whose gap touches no known node along the grid's axes gets the
    /// inverse-distance mean (power 2) of the known nodes within the radius.
    ///
    /// With the defaults ([`HoleFill::bounded`]: 1 m, 6 of 8 sectors) this fills the empty
    /// nodes of a sparse scan, gaps up to about 1 m across and occlusion shadows of that size,
    /// and leaves unscanned corners, the outside of the scan and large gaps unknown.
    Bounded {
        /// How far to look for data, metres (> 0).
        radius_m: f64,
        /// How many of the 8 sectors must hold data, 1..=8.
        min_sectors: usize,
    },
}

impl HoleFill {
    /// [`HoleFill::Bounded`] with its defaults: `radius_m` 1, `min_sectors` 6.
    pub fn bounded() -> Self {
        HoleFill::Bounded {
            radius_m: 1.0,
            min_sectors: 6,
        }
    }
}

/// The reference height that fills and smoothing subtract before working: the mid-range of
/// the known heights, truncated to whole metres (0 for terrain within a metre of 0, which is
/// then processed bit for bit as without a reference).
pub(crate) fn reference_height(grid: &ElevationGrid) -> f64 {
    let (lo, hi) = grid.height_range();
    let mid = (0.5 * lo + 0.5 * hi).trunc();
    if mid.is_finite() { mid + 0.0 } else { 0.0 }
}

/// Squared Euclidean distance, in node units, from every node to the nearest known node
/// (Felzenszwalb and Huttenlocher's exact transform: rows, then columns). `f64::INFINITY`
/// when no node is known.
pub(crate) fn squared_distance_to_known(grid: &ElevationGrid) -> Vec<f64> {
    let (nx, ny) = (grid.nx(), grid.ny());
    let mut d: Vec<f64> = grid
        .heights()
        .iter()
        .map(|h| if h.is_nan() { f64::INFINITY } else { 0.0 })
        .collect();
    let mut f = Vec::new();
    let mut out = Vec::new();
    let mut v = Vec::new();
    let mut z = Vec::new();
    let mut pass = |line: &mut [f64]| {
        f.clear();
        f.extend_from_slice(line);
        distance_1d(&f, &mut out, &mut v, &mut z);
        line.copy_from_slice(&out);
    };
    for row in d.chunks_exact_mut(nx) {
        pass(row);
    }
    let mut col = vec![0.0; ny];
    for ix in 0..nx {
        for iy in 0..ny {
            col[iy] = d[iy * nx + ix];
        }
        pass(&mut col);
        for iy in 0..ny {
            d[iy * nx + ix] = col[iy];
        }
    }
    d
}

/// One-dimensional squared distance transform of `f` (0 at sites, +inf elsewhere, or the
/// previous pass's values): `out[q] = min_p (q − p)² + f[p]`, by the lower envelope of parabolas.
fn distance_1d(f: &[f64], out: &mut Vec<f64>, v: &mut Vec<usize>, z: &mut Vec<f64>) {
    let n = f.len();
    out.clear();
    v.clear();
    z.clear();
    for q in 0..n {
        if f[q].is_finite() {
            let fq = f[q] + (q * q) as f64;
            loop {
                let Some(&p) = v.last() else {
                    v.push(q);
                    z.push(f64::NEG_INFINITY);
                    break;
                };
                let s = (fq - (f[p] + (p * p) as f64)) / (2.0 * (q - p) as f64);
                if s <= *z.last().expect("z tracks v") {
                    v.pop();
                    z.pop();
                } else {
                    v.push(q);
                    z.push(s);
                    break;
                }
            }
        }
    }
    if v.is_empty() {
        out.resize(n, f64::INFINITY);
        return;
    }
    let mut j = 0;
    for q in 0..n {
        while j + 1 < v.len() && z[j + 1] < q as f64 {
            j += 1;
        }
        let p = v[j];
        let dq = q as f64 - p as f64;
        out.push(dq * dq + f[p]);
    }
}

/// The sector (0..8, 45° each, counter-clockwise from −x) of the offset `(dx, dy) != (0, 0)`.
fn sector(dx: i64, dy: i64) -> u8 {
    let t = ((dy as f64).atan2(dx as f64) + std::f64::consts::PI) / std::f64::consts::FRAC_PI_4;
    (t.floor() as i64).rem_euclid(8) as u8
}

/// Relative residual at which the conjugate-gradient solve of a hole stops.
const CG_TOLERANCE: f64 = 1e-10;

const NONE: u32 = u32::MAX;

impl ElevationGrid {
    /// The 4-connected components of unknown nodes, each as a list of row-major node indices
    /// in ascending order, and whether it touches the grid's border.
    fn unknown_components(&self) -> Vec<(Vec<usize>, bool)> {
        let (nx, ny) = (self.nx(), self.ny());
        let h = self.heights();
        let mut seen = vec![false; nx * ny];
        let mut out = Vec::new();
        let mut stack = Vec::new();
        for start in 0..nx * ny {
            if seen[start] || !h[start].is_nan() {
                continue;
            }
            seen[start] = true;
            stack.push(start);
            let mut comp = Vec::new();
            let mut border = false;
            while let Some(k) = stack.pop() {
                comp.push(k);
                let (ix, iy) = (k % nx, k / nx);
                if ix == 0 || iy == 0 || ix + 1 == nx || iy + 1 == ny {
                    border = true;
                }
                let mut visit = |j: usize| {
                    if !seen[j] && h[j].is_nan() {
                        seen[j] = true;
                        stack.push(j);
                    }
                };
                if ix > 0 {
                    visit(k - 1);
                }
                if ix + 1 < nx {
                    visit(k + 1);
                }
                if iy > 0 {
                    visit(k - nx);
                }
                if iy + 1 < ny {
                    visit(k + nx);
                }
            }
            comp.sort_unstable();
            out.push((comp, border));
        }
        out
    }

    /// The interior holes: 4-connected components of unknown nodes that do not touch the grid's
    /// border, each as the ascending row-major indices of its nodes.
    pub fn interior_holes(&self) -> Vec<Vec<usize>> {
        self.unknown_components()
            .into_iter()
            .filter(|(_, border)| !border)
            .map(|(c, _)| c)
            .collect()
    }

    /// A copy of the grid with holes filled by `method` (see [`HoleFill`]); known nodes keep
    /// their heights exactly.
    pub fn fill_holes(&self, method: HoleFill) -> Result<ElevationGrid, TerrainError> {
        match method {
            HoleFill::Harmonic { max_hole_cells } => {
                if max_hole_cells == Some(0) {
                    return Err(TerrainError::invalid(
                        "max_hole_cells",
                        0,
                        "at least 1 (or None for no limit)",
                    ));
                }
                let limit = max_hole_cells.unwrap_or(usize::MAX);
                let holes: Vec<Vec<usize>> = self
                    .unknown_components()
                    .into_iter()
                    .filter(|(c, border)| !border && c.len() <= limit)
                    .map(|(c, _)| c)
                    .collect();
                Ok(self.fill_harmonic(&holes))
            }
            HoleFill::HarmonicAll => {
                let comps: Vec<Vec<usize>> = self
                    .unknown_components()
                    .into_iter()
                    .map(|(c, _)| c)
                    .collect();
                Ok(self.fill_harmonic(&comps))
            }
            HoleFill::InverseDistance { radius_m, power } => {
                if !(radius_m.is_finite() && radius_m > 0.0) {
                    return Err(TerrainError::invalid(
                        "radius_m",
                        radius_m,
                        "a finite radius in metres > 0",
                    ));
                }
                if !(power.is_finite() && power >= 0.0) {
                    return Err(TerrainError::invalid(
                        "power",
                        power,
                        "a finite exponent >= 0",
                    ));
                }
                Ok(self.fill_inverse_distance(&self.interior_holes(), radius_m, power))
            }
            HoleFill::Bounded {
                radius_m,
                min_sectors,
            } => {
                if !(radius_m.is_finite() && radius_m > 0.0) {
                    return Err(TerrainError::invalid(
                        "radius_m",
                        radius_m,
                        "a finite radius in metres > 0",
                    ));
                }
                if !(1..=8).contains(&min_sectors) {
                    return Err(TerrainError::invalid(
                        "min_sectors",
                        min_sectors,
                        "a number of sectors in 1..8",
                    ));
                }
                Ok(self.fill_bounded(radius_m, min_sectors))
            }
        }
    }

    /// The unknown nodes that [`HoleFill::Bounded`] fills: ascending row-major indices of the
    /// nodes with known nodes within `radius_m` in at least `min_sectors` of 8 sectors.
    pub fn surrounded_unknown_nodes(&self, radius_m: f64, min_sectors: usize) -> Vec<usize> {
        let (nx, ny) = (self.nx(), self.ny());
        let h = self.heights();
        let reach_f = (radius_m / self.resolution()).min((nx.max(ny)) as f64);
        let reach = reach_f.floor() as i64;
        let r2 = reach_f * reach_f;
        // The window's offsets within the radius, nearest first, with their sectors.
        let mut offsets: Vec<(i64, i64, u8)> = Vec::new();
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                if (dx, dy) != (0, 0) && ((dx * dx + dy * dy) as f64) <= r2 {
                    offsets.push((dx, dy, sector(dx, dy)));
                }
            }
        }
        offsets.sort_by_key(|&(dx, dy, _)| dx * dx + dy * dy);
        let dist2 = squared_distance_to_known(self);
        let mut out = Vec::new();
        for k in 0..nx * ny {
            if !h[k].is_nan() || dist2[k] > r2 {
                continue;
            }
            let (ix, iy) = ((k % nx) as i64, (k / nx) as i64);
            let mut seen = 0u8;
            for &(dx, dy, sec) in &offsets {
                let (jx, jy) = (ix + dx, iy + dy);
                if jx < 0 || jy < 0 || jx >= nx as i64 || jy >= ny as i64 {
                    continue;
                }
                if !h[jy as usize * nx + jx as usize].is_nan() {
                    seen |= 1 << sec;
                    if seen == u8::MAX {
                        break;
                    }
                }
            }
            if seen.count_ones() as usize >= min_sectors {
                out.push(k);
            }
        }
        out
    }

    fn fill_bounded(&self, radius_m: f64, min_sectors: usize) -> ElevationGrid {
        let (nx, ny) = (self.nx(), self.ny());
        let chosen = self.surrounded_unknown_nodes(radius_m, min_sectors);
        let mut mask = vec![false; nx * ny];
        for &k in &chosen {
            mask[k] = true;
        }
        // 4-connected components of the chosen nodes.
        let mut seen = vec![false; nx * ny];
        let mut comps = Vec::new();
        let mut stack = Vec::new();
        for &start in &chosen {
            if seen[start] {
                continue;
            }
            seen[start] = true;
            stack.push(start);
            let mut comp = Vec::new();
            while let Some(k) = stack.pop() {
                comp.push(k);
                let (ix, iy) = (k % nx, k / nx);
                let nbrs = [
                    (ix > 0).then(|| k - 1),
                    (ix + 1 < nx).then(|| k + 1),
                    (iy > 0).then(|| k - nx),
                    (iy + 1 < ny).then(|| k + nx),
                ];
                for j in nbrs.into_iter().flatten() {
                    if mask[j] && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
            comp.sort_unstable();
            comps.push(comp);
        }
        let filled = self.fill_harmonic(&comps);
        // Chosen nodes of components with no known 4-neighbour: inverse-distance weighting.
        let left: Vec<usize> = chosen
            .into_iter()
            .filter(|&k| filled.heights()[k].is_nan())
            .collect();
        if left.is_empty() {
            return filled;
        }
        let idw = self.fill_inverse_distance(std::slice::from_ref(&left), radius_m, 2.0);
        let mut out = filled;
        let hm = out.heights_mut();
        for k in left {
            hm[k] = idw.heights()[k];
        }
        out
    }

    /// Solves the discrete Laplace equation on each component (natural boundary at the grid's
    /// edge, the known 4-neighbours as Dirichlet values).
    fn fill_harmonic(&self, components: &[Vec<usize>]) -> ElevationGrid {
        let (nx, ny) = (self.nx(), self.ny());
        let mut out = self.clone();
        let mut local = vec![NONE; nx * ny];
        let reference = reference_height(self);
        for comp in components {
            for (i, &k) in comp.iter().enumerate() {
                local[k] = i as u32;
            }
            if let Some(values) = solve_laplace(self, comp, &local, reference) {
                let hm = out.heights_mut();
                for (&k, v) in comp.iter().zip(values) {
                    hm[k] = if reference == 0.0 { v } else { reference + v };
                }
            }
            for &k in comp {
                local[k] = NONE;
            }
        }
        out
    }

    fn fill_inverse_distance(
        &self,
        holes: &[Vec<usize>],
        radius_m: f64,
        power: f64,
    ) -> ElevationGrid {
        let (nx, ny) = (self.nx(), self.ny());
        let r = self.resolution();
        let h = self.heights();
        let reach = (radius_m / r).floor().min((nx.max(ny)) as f64) as usize;
        let r2 = (radius_m / r) * (radius_m / r);
        let reference = reference_height(self);
        let mut out = self.clone();
        let hm = out.heights_mut();
        for hole in holes {
            for &k in hole {
                let (ix, iy) = (k % nx, k / nx);
                let (mut num, mut den) = (0.0, 0.0);
                for jy in iy.saturating_sub(reach)..=(iy + reach).min(ny - 1) {
                    let dy = jy as f64 - iy as f64;
                    for jx in ix.saturating_sub(reach)..=(ix + reach).min(nx - 1) {
                        let v = h[jy * nx + jx];
                        if v.is_nan() {
                            continue;
                        }
                        let dx = jx as f64 - ix as f64;
                        let d2 = dx * dx + dy * dy;
                        if d2 > r2 {
                            continue;
                        }
                        let w = if power == 0.0 {
                            1.0
                        } else {
                            (d2.sqrt() * r).powf(-power)
                        };
                        num += w * (v - reference);
                        den += w;
                    }
                }
                if den > 0.0 && den.is_finite() {
                    hm[k] = if reference == 0.0 {
                        num / den
                    } else {
                        reference + num / den
                    };
                }
            }
        }
        out
    }
}

/// Jacobi-preconditioned conjugate gradients on `deg·u_i − Σ_{j∈comp} u_j = Σ_{j known} h_j`,
/// in deviations from `reference` (the values returned are deviations). Neighbours outside
/// the component that are unknown too are left out (a natural boundary, like the grid's edge).
/// Returns `None` when the component has no known neighbour (nothing to anchor it).
fn solve_laplace(
    grid: &ElevationGrid,
    comp: &[usize],
    local: &[u32],
    reference: f64,
) -> Option<Vec<f64>> {
    let (nx, ny) = (grid.nx(), grid.ny());
    let h = grid.heights();
    let m = comp.len();
    let mut nbr = vec![[NONE; 4]; m];
    let mut deg = vec![0.0; m];
    let mut rhs = vec![0.0; m];
    let mut anchors = 0usize;
    let mut anchor_sum = 0.0;
    for (i, &k) in comp.iter().enumerate() {
        let (ix, iy) = (k % nx, k / nx);
        let candidates = [
            (ix > 0).then(|| k - 1),
            (ix + 1 < nx).then(|| k + 1),
            (iy > 0).then(|| k - nx),
            (iy + 1 < ny).then(|| k + nx),
        ];
        for (slot, j) in candidates.into_iter().enumerate() {
            let Some(j) = j else { continue };
            if local[j] != NONE {
                deg[i] += 1.0;
                nbr[i][slot] = local[j];
            } else if !h[j].is_nan() {
                deg[i] += 1.0;
                let v = h[j] - reference;
                rhs[i] += v;
                anchors += 1;
                anchor_sum += v;
            }
        }
    }
    if anchors == 0 {
        return None;
    }
    let apply = |u: &[f64], out: &mut [f64]| {
        for i in 0..m {
            let mut s = deg[i] * u[i];
            for &j in &nbr[i] {
                if j != NONE {
                    s -= u[j as usize];
                }
            }
            out[i] = s;
        }
    };
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut u = vec![anchor_sum / anchors as f64; m];
    let mut au = vec![0.0; m];
    apply(&u, &mut au);
    let mut r: Vec<f64> = rhs.iter().zip(&au).map(|(b, a)| b - a).collect();
    let rhs_norm = dot(&rhs, &rhs).sqrt().max(f64::MIN_POSITIVE);
    let mut z: Vec<f64> = r.iter().zip(&deg).map(|(r, d)| r / d).collect();
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let mut ap = vec![0.0; m];
    let max_iter = 4 * m + 100;
    for _ in 0..max_iter {
        if dot(&r, &r).sqrt() <= CG_TOLERANCE * rhs_norm {
            break;
        }
        apply(&p, &mut ap);
        let pap = dot(&p, &ap);
        if pap <= 0.0 {
            break;
        }
        let alpha = rz / pap;
        for i in 0..m {
            u[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
            z[i] = r[i] / deg[i];
        }
        let rz_next = dot(&r, &z);
        let beta = rz_next / rz;
        rz = rz_next;
        for i in 0..m {
            p[i] = z[i] + beta * p[i];
        }
    }
    Some(u)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_of(f: impl Fn(f64, f64) -> f64, nx: usize, ny: usize, r: f64) -> ElevationGrid {
        let mut h = Vec::new();
        for iy in 0..ny {
            for ix in 0..nx {
                h.push(f(ix as f64 * r - 1.0, iy as f64 * r - 0.5));
            }
        }
        ElevationGrid::from_heights(h, nx, ny, r, [-1.0, -0.5]).unwrap()
    }

    /// Unknown discs (in index space) at the given centres and radii.
    fn punch(g: &ElevationGrid, discs: &[(f64, f64, f64)]) -> ElevationGrid {
        let mut h = g.heights().to_vec();
        for iy in 0..g.ny() {
            for ix in 0..g.nx() {
                if discs.iter().any(|&(cx, cy, r)| {
                    (ix as f64 - cx).powi(2) + (iy as f64 - cy).powi(2) <= r * r
                }) {
                    h[g.index(ix, iy)] = f64::NAN;
                }
            }
        }
        ElevationGrid::from_heights(h, g.nx(), g.ny(), g.resolution(), g.origin()).unwrap()
    }

    #[test]
    fn plane_and_discrete_harmonic_are_filled_back() {
        let plane = |x: f64, y: f64| 0.4 * x - 1.3 * y + 0.7;
        let saddle = |x: f64, y: f64| x * x - y * y + 0.5 * x * y;
        for f in [&plane as &dyn Fn(f64, f64) -> f64, &saddle] {
            let truth = grid_of(f, 60, 45, 0.05);
            let holed = punch(
                &truth,
                &[(20.0, 20.0, 9.5), (45.0, 30.0, 4.0), (50.0, 8.0, 0.5)],
            );
            assert_eq!(holed.interior_holes().len(), 3);
            let filled = holed
                .fill_holes(HoleFill::Harmonic {
                    max_hole_cells: None,
                })
                .unwrap();
            assert_eq!(filled.known_count(), 60 * 45);
            for (a, b) in filled.heights().iter().zip(truth.heights()) {
                assert!((a - b).abs() < 1e-8, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn smooth_harmonic_function_is_filled_closely() {
        let f = |x: f64, y: f64| x.exp() * y.cos();
        let truth = grid_of(f, 80, 80, 0.025);
        let holed = punch(&truth, &[(40.0, 40.0, 15.0)]);
        let filled = holed
            .fill_holes(HoleFill::Harmonic {
                max_hole_cells: None,
            })
            .unwrap();
        let err = filled
            .heights()
            .iter()
            .zip(truth.heights())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-4, "max error {err}");
    }

    #[test]
    fn border_regions_stay_unknown_and_limit_is_respected() {
        let truth = grid_of(|x, y| x + y, 30, 20, 0.1);
        // A notch through the left border, a big hole and a small hole.
        let mut holed = punch(
            &truth,
            &[(0.0, 10.0, 3.0), (15.0, 10.0, 4.0), (25.0, 5.0, 1.0)],
        );
        let h = holed.heights().to_vec();
        let big = holed
            .interior_holes()
            .iter()
            .map(|c| c.len())
            .max()
            .unwrap();
        let small = holed
            .interior_holes()
            .iter()
            .map(|c| c.len())
            .min()
            .unwrap();
        assert_eq!(holed.interior_holes().len(), 2);
        assert!(small < big);
        let filled = holed
            .fill_holes(HoleFill::Harmonic {
                max_hole_cells: Some(small),
            })
            .unwrap();
        assert_eq!(
            filled.known_count(),
            30 * 20 - h.iter().filter(|v| v.is_nan()).count() + small
        );
        assert!(filled.height_at_node(15, 10).is_none());
        assert!(filled.height_at_node(0, 10).is_none());
        assert!(
            (filled.height_at_node(25, 5).unwrap() - truth.height_at_node(25, 5).unwrap()).abs()
                < 1e-9
        );
        let all = holed
            .fill_holes(HoleFill::Harmonic {
                max_hole_cells: None,
            })
            .unwrap();
        assert!(all.height_at_node(0, 10).is_none() && all.height_at_node(1, 10).is_none());
        assert_eq!(all.interior_holes().len(), 0);
        // Known nodes are untouched.
        for (a, b) in all.heights().iter().zip(&h) {
            assert!(b.is_nan() || a == b);
        }
        // Everything, border notch included.
        let every = holed.fill_holes(HoleFill::HarmonicAll).unwrap();
        assert_eq!(every.known_count(), 30 * 20);
        assert!(every.heights().iter().all(|v| v.is_finite()));
        holed = every;
        assert!(holed.interior_holes().is_empty());
        assert!(matches!(
            truth.fill_holes(HoleFill::Harmonic {
                max_hole_cells: Some(0)
            }),
            Err(TerrainError::InvalidParameter {
                name: "max_hole_cells",
                ..
            })
        ));
    }

    #[test]
    fn diagonal_gap_does_not_connect_to_the_border() {
        // A 5 x 5 grid: the centre is unknown, and so is the corner-adjacent node (1, 1)'s
        // diagonal neighbour (0, 0) on the border. 4-connectivity keeps the centre an interior hole.
        let mut h = vec![1.0; 25];
        h[12] = f64::NAN;
        h[6] = f64::NAN;
        h[0] = f64::NAN;
        let g = ElevationGrid::from_heights(h, 5, 5, 1.0, [0.0, 0.0]).unwrap();
        let holes = g.interior_holes();
        assert_eq!(holes, vec![vec![6], vec![12]]);
        let f = g
            .fill_holes(HoleFill::Harmonic {
                max_hole_cells: None,
            })
            .unwrap();
        assert!(f.height_at_node(0, 0).is_none());
        assert_eq!(f.known_count(), 24);
    }

    #[test]
    fn inverse_distance_fills_within_radius_only() {
        let truth = grid_of(|_, _| 2.5, 40, 40, 0.1);
        let holed = punch(&truth, &[(20.0, 20.0, 8.0)]);
        let filled = holed
            .fill_holes(HoleFill::InverseDistance {
                radius_m: 0.45,
                power: 2.0,
            })
            .unwrap();
        // Constant data gives the constant back; nodes farther than 0.45 m from data stay unknown.
        for iy in 0..40 {
            for ix in 0..40 {
                let d_hole = ((ix as f64 - 20.0).powi(2) + (iy as f64 - 20.0).powi(2)).sqrt();
                match filled.height_at_node(ix, iy) {
                    Some(v) => assert!((v - 2.5).abs() < 1e-12),
                    None => assert!(d_hole <= 8.0 - 4.0 + 0.5, "({ix}, {iy}) at {d_hole}"),
                }
            }
        }
        assert!(filled.height_at_node(20, 20).is_none());
        assert!(filled.height_at_node(20, 13).is_some());
        // Brute-force check of one node on a non-constant field.
        let truth = grid_of(|x, y| x * x + 3.0 * y, 20, 20, 0.1);
        let holed = punch(&truth, &[(10.0, 10.0, 2.0)]);
        let filled = holed
            .fill_holes(HoleFill::InverseDistance {
                radius_m: 0.35,
                power: 1.5,
            })
            .unwrap();
        let (mut num, mut den) = (0.0, 0.0);
        for iy in 0..20 {
            for ix in 0..20 {
                if let Some(v) = holed.height_at_node(ix, iy) {
                    let d = 0.1 * ((ix as f64 - 9.0).powi(2) + (iy as f64 - 10.0).powi(2)).sqrt();
                    if d <= 0.35 {
                        num += v / d.powf(1.5);
                        den += 1.0 / d.powf(1.5);
                    }
                }
            }
        }
        assert!((filled.height_at_node(9, 10).unwrap() - num / den).abs() < 1e-12);
        for (radius_m, power) in [
            (0.0, 2.0),
            (f64::NAN, 2.0),
            (1.0, -1.0),
            (1.0, f64::INFINITY),
        ] {
            assert!(matches!(
                truth.fill_holes(HoleFill::InverseDistance { radius_m, power }),
                Err(TerrainError::InvalidParameter { .. })
            ));
        }
    }

    proptest::proptest! {
        #[test]
        fn random_holes_in_a_plane_are_filled_exactly(
            a in -2.0f64..2.0,
            b in -2.0f64..2.0,
            discs in proptest::collection::vec((0.0f64..30.0, 0.0f64..20.0, 0.5f64..5.0), 1..6),
        ) {
            let truth = grid_of(|x, y| a * x + b * y + 0.3, 30, 20, 0.1);
            let holed = punch(&truth, &discs);
            let filled = holed.fill_holes(HoleFill::Harmonic { max_hole_cells: None }).unwrap();
            let interior: usize = holed.interior_holes().iter().map(|c| c.len()).sum();
            proptest::prop_assert_eq!(filled.known_count(), holed.known_count() + interior);
            for k in 0..truth.heights().len() {
                let (t, h, f) = (truth.heights()[k], holed.heights()[k], filled.heights()[k]);
                if !h.is_nan() {
                    proptest::prop_assert_eq!(f, h);
                } else if !f.is_nan() {
                    proptest::prop_assert!((f - t).abs() < 1e-8, "{} vs {}", f, t);
                }
            }
            proptest::prop_assert!(filled.interior_holes().is_empty());
        }
    }

    #[test]
    fn distance_transform_matches_brute_force() {
        let (nx, ny) = (23, 17);
        let h: Vec<f64> = (0..nx * ny)
            .map(|k| if (k * 7919) % 31 < 2 { 1.0 } else { f64::NAN })
            .collect();
        let g = ElevationGrid::from_heights(h.clone(), nx, ny, 0.1, [0.0, 0.0]).unwrap();
        let d = squared_distance_to_known(&g);
        for k in 0..nx * ny {
            let (ix, iy) = ((k % nx) as f64, (k / nx) as f64);
            let want = (0..nx * ny)
                .filter(|&j| !h[j].is_nan())
                .map(|j| (ix - (j % nx) as f64).powi(2) + (iy - (j / nx) as f64).powi(2))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(d[k], want, "node {k}");
        }
    }

    #[test]
    fn bounded_fill_fills_surrounded_nodes_only() {
        let (nx, ny, r) = (60, 50, 0.1);
        let truth = grid_of(|x, y| 0.3 * x - 0.2 * y + 1.0, nx, ny, r);
        let mut h = truth.heights().to_vec();
        for iy in 0..ny {
            for ix in 0..nx {
                let k = iy * nx + ix;
                let corner = ix >= 40 && iy >= 30; // never scanned
                let big = (ix as f64 - 15.0).powi(2) + (iy as f64 - 25.0).powi(2) < 64.0;
                let sparse = (k * 7919) % 11 == 0; // isolated empty nodes
                if corner || big || sparse {
                    h[k] = f64::NAN;
                }
            }
        }
        let holed = ElevationGrid::from_heights(h.clone(), nx, ny, r, truth.origin()).unwrap();
        let (radius_m, min_sectors) = (0.45, 6);
        let filled = holed
            .fill_holes(HoleFill::Bounded {
                radius_m,
                min_sectors,
            })
            .unwrap();
        // Brute force of the criterion, node by node.
        let reach = 4.5f64;
        let mut want_filled = 0;
        for k in 0..nx * ny {
            if !h[k].is_nan() {
                assert_eq!(filled.heights()[k], h[k], "known node {k} changed");
                continue;
            }
            let (ix, iy) = ((k % nx) as i64, (k / nx) as i64);
            let mut sectors = [false; 8];
            for j in 0..nx * ny {
                let (dx, dy) = ((j % nx) as i64 - ix, (j / nx) as i64 - iy);
                if !h[j].is_nan() && ((dx * dx + dy * dy) as f64) <= reach * reach {
                    let a = (dy as f64).atan2(dx as f64) + std::f64::consts::PI;
                    sectors[((a / std::f64::consts::FRAC_PI_4).floor() as usize) % 8] = true;
                }
            }
            let surrounded = sectors.iter().filter(|s| **s).count() >= min_sectors;
            let v = filled.heights()[k];
            assert_eq!(!v.is_nan(), surrounded, "node ({ix}, {iy})");
            if surrounded {
                want_filled += 1;
                // A plane is harmonic: filled back closely, exactly where all 4 neighbours are known.
                assert!((v - truth.heights()[k]).abs() < 0.05, "({ix}, {iy}): {v}");
            }
        }
        assert!(want_filled > 0);
        // Every isolated empty node of the scanned part is filled; the corner's far nodes and
        // the middle of the big hole are not.
        for iy in 0..ny {
            for ix in 0..nx {
                let k = iy * nx + ix;
                let corner = ix >= 40 && iy >= 30;
                let big = (ix as f64 - 15.0).powi(2) + (iy as f64 - 25.0).powi(2) < 64.0;
                let near_gap =
                    (ix >= 35 && iy >= 25) || (ix as f64 - 15.0).hypot(iy as f64 - 25.0) < 14.0;
                if h[k].is_nan()
                    && !corner
                    && !big
                    && !near_gap
                    && ix > 0
                    && iy > 0
                    && ix + 1 < nx
                    && iy + 1 < ny
                {
                    assert!(
                        !filled.heights()[k].is_nan(),
                        "isolated ({ix}, {iy}) not filled"
                    );
                }
                if corner && (ix < 40 + 5 || iy < 30 + 5) {
                    continue;
                }
                if corner {
                    assert!(filled.heights()[k].is_nan(), "corner ({ix}, {iy}) filled");
                }
            }
        }
        assert!(filled.height_at_node(15, 25).is_none());
        for (radius_m, min_sectors) in [(0.0, 6), (f64::NAN, 6), (1.0, 0), (1.0, 9)] {
            assert!(matches!(
                holed.fill_holes(HoleFill::Bounded {
                    radius_m,
                    min_sectors
                }),
                Err(TerrainError::InvalidParameter { .. })
            ));
        }
    }

    #[test]
    fn a_datum_of_1e8_changes_nothing_but_rounding() {
        let truth = grid_of(|x, y| (3.0 * x).sin() * 0.4 + 0.2 * y * y, 80, 60, 0.05);
        let holed = punch(&truth, &[(30.0, 30.0, 12.0), (0.0, 10.0, 5.0)]);
        let offset = ElevationGrid::from_heights(
            holed.heights().iter().map(|h| h + 1e8).collect(),
            80,
            60,
            0.05,
            holed.origin(),
        )
        .unwrap();
        for fill in [
            HoleFill::Harmonic {
                max_hole_cells: None,
            },
            HoleFill::HarmonicAll,
            HoleFill::bounded(),
            HoleFill::InverseDistance {
                radius_m: 0.5,
                power: 2.0,
            },
        ] {
            let a = holed.fill_holes(fill).unwrap();
            let b = offset.fill_holes(fill).unwrap();
            for smoothing in [crate::Smoothing::None, crate::Smoothing::paper()] {
                let (a, b) = (a.smooth(smoothing).unwrap(), b.smooth(smoothing).unwrap());
                let worst = a
                    .heights()
                    .iter()
                    .zip(b.heights())
                    .map(|(x, y)| {
                        assert_eq!(x.is_nan(), y.is_nan());
                        if x.is_nan() { 0.0 } else { (y - 1e8 - x).abs() }
                    })
                    .fold(0.0, f64::max);
                // A few units in the last place of 1e8 (1.5e-8 m): 1e-14 of the datum.
                assert!(worst < 1e-6, "{fill:?} {smoothing:?}: {worst}");
            }
        }
    }

    #[test]
    fn large_hole_converges() {
        // A 200 x 200 hole in a 240 x 240 plane: CG must still reach the plane.
        let truth = grid_of(|x, y| 0.2 * x + 0.1 * y, 240, 240, 0.05);
        let mut h = truth.heights().to_vec();
        for iy in 20..220 {
            for ix in 20..220 {
                h[iy * 240 + ix] = f64::NAN;
            }
        }
        let holed = ElevationGrid::from_heights(h, 240, 240, 0.05, truth.origin()).unwrap();
        let filled = holed
            .fill_holes(HoleFill::Harmonic {
                max_hole_cells: None,
            })
            .unwrap();
        let err = filled
            .heights()
            .iter()
            .zip(truth.heights())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-7, "max error {err}");
    }
}
