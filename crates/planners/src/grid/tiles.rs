//! A blocked layout of the search state for big grids: tiles of [`TILE_X`] × [`TILE_Y`] nodes,
//! each stored contiguously.
//!
//! A full Dijkstra search of a big grid advances a wavefront that crosses every row, and the
//! expansion of a node reads and writes three rows around it. Stored by rows, those rows lie
//! `nx` entries apart (64 KiB of costs at 8192²), each on its own page, so the front keeps
//! thousands of pages busy, far more than the TLB holds (and in a VM every TLB miss is a
//! nested page walk). In tiles of 32 × 16 nodes, a tile's 512 costs (f64) fill one 4 KiB page
//! and its parents (u32) half of one: a node's eight neighbours lie in the same tile for 82 %
//! of the nodes, and the front touches about one page per 32 × 16 nodes in place of one per
//! row.
//!
//! The tiles are stored by rows of tiles, and the grid is padded to whole tiles. A strip of
//! [`TILE_Y`] grid rows thus occupies one contiguous range in either layout, which lets
//! [`Tiles::into_rows`] put a tiled array back into row order in place, a strip at a time,
//! with one strip of scratch.

/// Tile width in nodes (a power of two).
pub(crate) const TILE_X: usize = 32;
/// Tile height in nodes (a power of two).
pub(crate) const TILE_Y: usize = 16;
const SHIFT_X: u32 = TILE_X.trailing_zeros();
const SHIFT_Y: u32 = TILE_Y.trailing_zeros();
/// Nodes per tile.
const TILE: usize = TILE_X * TILE_Y;

/// The tiled layout of an `nx` × `ny` grid.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tiles {
    nx: usize,
    ny: usize,
    /// Entries per strip of [`TILE_Y`] rows: `TILE_Y` times `nx` rounded up to whole tiles.
    strip: usize,
    /// Entries of the padded grid (whole tiles).
    len: usize,
}

impl Tiles {
    pub(crate) fn new(nx: usize, ny: usize) -> Self {
        let strip = nx.div_ceil(TILE_X) * TILE;
        Tiles {
            nx,
            ny,
            strip,
            len: ny.div_ceil(TILE_Y) * strip,
        }
    }

    /// Entries a tiled array needs (the grid padded to whole tiles; `nx * ny` when both
    /// sides are multiples of the tile's).
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// The position of node `(ix, iy)` in a tiled array.
    #[inline(always)]
    pub(crate) fn index(&self, ix: usize, iy: usize) -> usize {
        (iy >> SHIFT_Y) * self.strip
            + ((ix >> SHIFT_X) << (SHIFT_X + SHIFT_Y))
            + ((iy & (TILE_Y - 1)) << SHIFT_X)
            + (ix & (TILE_X - 1))
    }

    /// The offset from a node's position to its upper neighbour's when both are in the
    /// same tile (to the right one's, it is 1).
    pub(crate) const ROW: usize = TILE_X;

    /// True when the eight neighbours of node `(ix, iy)` lie in its tile, at the offsets
    /// `±1`, `±ROW` and `±ROW ± 1` from its position.
    #[inline(always)]
    pub(crate) fn inside(ix: usize, iy: usize) -> bool {
        (ix & (TILE_X - 1)).wrapping_sub(1) < TILE_X - 2
            && (iy & (TILE_Y - 1)).wrapping_sub(1) < TILE_Y - 2
    }

    /// Puts an array of [`Tiles::len`] entries in this layout back into row order
    /// (`v[iy * nx + ix]`), in place, and cuts it to `nx * ny` entries. Peak memory: the
    /// array and one strip of [`TILE_Y`] rows.
    pub(crate) fn into_rows<T: Copy>(self, v: &mut Vec<T>) {
        assert_eq!(v.len(), self.len, "a tiled array of {} entries", self.len);
        let mut scratch: Vec<T> = Vec::with_capacity(self.strip);
        let (nx, ny) = (self.nx, self.ny);
        for (s, y0) in (0..ny).step_by(TILE_Y).enumerate() {
            // Strip `s` starts at `s * strip` tiled and at `y0 * nx <= s * strip` by rows, and
            // ends by rows before the next strip starts tiled: the strips before it are done,
            // the ones after it untouched.
            let start = s * self.strip;
            scratch.clear();
            scratch.extend_from_slice(&v[start..start + self.strip]);
            for r in 0..TILE_Y.min(ny - y0) {
                let row = (y0 + r) * nx;
                for x0 in (0..nx).step_by(TILE_X) {
                    let w = TILE_X.min(nx - x0);
                    let from = (x0 >> SHIFT_X) * TILE + r * TILE_X;
                    v[row + x0..row + x0 + w].copy_from_slice(&scratch[from..from + w]);
                }
            }
        }
        v.truncate(nx * ny);
        if v.capacity() > v.len() {
            v.shrink_to_fit();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIZES: [(usize, usize); 7] = [
        (1, 1),
        (3, 2),
        (32, 16),
        (33, 17),
        (61, 47),
        (64, 48),
        (100, 5),
    ];

    #[test]
    fn index_is_one_to_one_into_the_padded_array() {
        for (nx, ny) in SIZES {
            let t = Tiles::new(nx, ny);
            assert_eq!(
                t.len(),
                nx.div_ceil(TILE_X) * TILE_X * ny.div_ceil(TILE_Y) * TILE_Y
            );
            let mut seen = vec![false; t.len()];
            for iy in 0..ny {
                for ix in 0..nx {
                    let i = t.index(ix, iy);
                    assert!(i < t.len() && !seen[i], "{nx}x{ny}: ({ix}, {iy}) -> {i}");
                    seen[i] = true;
                }
            }
        }
    }

    #[test]
    fn neighbours_inside_a_tile_are_at_the_fixed_offsets() {
        let t = Tiles::new(100, 70);
        let mut inside = 0;
        for iy in 1..69 {
            for ix in 1..99 {
                if !Tiles::inside(ix, iy) {
                    continue;
                }
                inside += 1;
                let k = t.index(ix, iy);
                for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1)] {
                    let j = t.index(ix.wrapping_add_signed(dx), iy.wrapping_add_signed(dy));
                    let want = k as isize + dx + dy * Tiles::ROW as isize;
                    assert_eq!(j as isize, want, "({ix}, {iy}) + ({dx}, {dy})");
                }
                // And the tile's first row and column are not "inside".
                assert!(ix % TILE_X != 0 && iy % TILE_Y != 0);
                assert!(ix % TILE_X != TILE_X - 1 && iy % TILE_Y != TILE_Y - 1);
            }
        }
        assert!(inside > 30 * 14 * 6, "{inside}");
    }

    #[test]
    fn into_rows_restores_row_order() {
        for (nx, ny) in SIZES {
            let t = Tiles::new(nx, ny);
            // Each node's row-major index, at its tiled position; padding holds a marker.
            let mut v = vec![usize::MAX; t.len()];
            for iy in 0..ny {
                for ix in 0..nx {
                    v[t.index(ix, iy)] = iy * nx + ix;
                }
            }
            t.into_rows(&mut v);
            let want: Vec<usize> = (0..nx * ny).collect();
            assert_eq!(v, want, "{nx}x{ny}");
        }
    }
}
