//! Low-pass smoothing of elevation grids: the paper's zero-phase Butterworth filter and a
//! Gaussian that ignores unknown nodes.

use super::butterworth::IirFilter;
use crate::{ElevationGrid, TerrainError};

/// How [`ElevationGrid::smooth`] smooths the heights. Unknown nodes always stay unknown.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Smoothing {
    /// No smoothing.
    #[default]
    None,
    /// Zero-phase Butterworth low-pass (Matlab's `filtfilt(butter(order, cutoff), ·)`) along
    /// every row, then along every column. Each maximal run of known nodes of a row or column
    /// is filtered on its own; runs shorter than the padding get a shorter one.
    Butterworth {
        /// Filter order, 1..=8 (the paper: 3).
        order: usize,
        /// Cutoff as a fraction of the Nyquist frequency, in (0, 1) (the paper: 0.8).
        cutoff: f64,
    },
    /// Separable Gaussian, kernel truncated at 3 σ, normalised over the known nodes under it
    /// (normalised convolution), rows then columns.
    Gaussian {
        /// Standard deviation in metres (> 0).
        sigma_m: f64,
    },
}

impl Smoothing {
    /// The paper's preprocessing: Butterworth of order 3, cutoff 0.8 of Nyquist.
    pub fn paper() -> Self {
        Smoothing::Butterworth {
            order: 3,
            cutoff: 0.8,
        }
    }
}

/// Calls `f` on every maximal run of known (non-NaN) values of `line`.
fn for_each_known_run(line: &mut [f64], mut f: impl FnMut(&mut [f64])) {
    let mut i = 0;
    while i < line.len() {
        if line[i].is_nan() {
            i += 1;
            continue;
        }
        let start = i;
        while i < line.len() && !line[i].is_nan() {
            i += 1;
        }
        f(&mut line[start..i]);
    }
}

/// Applies `f` to every row, then to every column, of a row-major `(ny, nx)` array.
fn rows_then_columns(h: &mut [f64], nx: usize, ny: usize, mut f: impl FnMut(&mut [f64])) {
    for row in h.chunks_exact_mut(nx) {
        f(row);
    }
    let mut column = vec![0.0; ny];
    for ix in 0..nx {
        for iy in 0..ny {
            column[iy] = h[iy * nx + ix];
        }
        f(&mut column);
        for iy in 0..ny {
            h[iy * nx + ix] = column[iy];
        }
    }
}

/// Normalised 1-D convolution of `line` with the symmetric `kernel` (`kernel[k]` is the weight
/// at offset ±k), over known values only; unknown values stay unknown.
fn normalised_convolution(line: &mut [f64], kernel: &[f64], out: &mut Vec<f64>) {
    let n = line.len();
    let reach = kernel.len() - 1;
    out.clear();
    for i in 0..n {
        if line[i].is_nan() {
            out.push(f64::NAN);
            continue;
        }
        let (mut num, mut den) = (0.0, 0.0);
        for j in i.saturating_sub(reach)..=(i + reach).min(n - 1) {
            let v = line[j];
            if !v.is_nan() {
                let w = kernel[i.abs_diff(j)];
                num += w * v;
                den += w;
            }
        }
        out.push(num / den);
    }
    line.copy_from_slice(out);
}

impl ElevationGrid {
    /// A smoothed copy of the grid (see [`Smoothing`]); the set of known nodes is unchanged.
    ///
    /// The filters run on deviations from a reference height (the mid-range of the known
    /// heights truncated to whole metres), so a datum of 1e8 m does not cost precision; for
    /// terrain within a metre of 0 the reference is 0 and nothing changes.
    pub fn smooth(&self, smoothing: Smoothing) -> Result<ElevationGrid, TerrainError> {
        if smoothing == Smoothing::None {
            return Ok(self.clone());
        }
        let (nx, ny) = (self.nx(), self.ny());
        let mut out = self.clone();
        let reference = super::fill::reference_height(self);
        if reference != 0.0 {
            out.heights_mut().iter_mut().for_each(|h| *h -= reference);
        }
        match smoothing {
            Smoothing::None => {}
            Smoothing::Butterworth { order, cutoff } => {
                let filter = IirFilter::butterworth_lowpass(order, cutoff)?;
                let mut scratch = Vec::new();
                rows_then_columns(out.heights_mut(), nx, ny, |line| {
                    for_each_known_run(line, |run| filter.filtfilt_in_place(run, &mut scratch));
                });
            }
            Smoothing::Gaussian { sigma_m } => {
                if !(sigma_m.is_finite() && sigma_m > 0.0) {
                    return Err(TerrainError::invalid(
                        "sigma_m",
                        sigma_m,
                        "a finite standard deviation in metres > 0",
                    ));
                }
                let sigma = sigma_m / self.resolution();
                let reach = (3.0 * sigma).floor().min(nx.max(ny) as f64) as usize;
                let kernel: Vec<f64> = (0..=reach)
                    .map(|k| (-0.5 * (k as f64 / sigma) * (k as f64 / sigma)).exp())
                    .collect();
                let mut scratch = Vec::new();
                rows_then_columns(out.heights_mut(), nx, ny, |line| {
                    normalised_convolution(line, &kernel, &mut scratch);
                });
            }
        }
        if reference != 0.0 {
            out.heights_mut().iter_mut().for_each(|h| *h += reference);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(h: Vec<f64>, nx: usize, ny: usize) -> ElevationGrid {
        ElevationGrid::from_heights(h, nx, ny, 0.1, [0.0, 0.0]).unwrap()
    }

    fn holed_pattern(nx: usize, ny: usize) -> Vec<bool> {
        (0..nx * ny)
            .map(|k| (k * 7919) % 13 == 0 || (k % nx > 20 && k % nx < 24))
            .collect()
    }

    #[test]
    fn constants_are_unchanged_and_unknown_stays_unknown() {
        let (nx, ny) = (50, 37);
        let unknown = holed_pattern(nx, ny);
        let h: Vec<f64> = unknown
            .iter()
            .map(|&u| if u { f64::NAN } else { 3.25 })
            .collect();
        let g = grid(h, nx, ny);
        for s in [
            Smoothing::paper(),
            Smoothing::Butterworth {
                order: 5,
                cutoff: 0.2,
            },
            Smoothing::Gaussian { sigma_m: 0.3 },
            Smoothing::None,
        ] {
            let out = g.smooth(s).unwrap();
            for (k, v) in out.heights().iter().enumerate() {
                assert_eq!(v.is_nan(), unknown[k]);
                assert!(v.is_nan() || (v - 3.25).abs() < 1e-12, "{s:?}: {v}");
            }
        }
    }

    #[test]
    fn butterworth_is_separable_filtfilt_of_runs() {
        let (nx, ny) = (30, 20);
        let unknown = holed_pattern(nx, ny);
        let h: Vec<f64> = (0..nx * ny)
            .map(|k| {
                if unknown[k] {
                    f64::NAN
                } else {
                    ((k * 37) % 11) as f64 * 0.1 - (k / nx) as f64 * 0.05
                }
            })
            .collect();
        let out = grid(h.clone(), nx, ny).smooth(Smoothing::paper()).unwrap();
        let f = IirFilter::butterworth_lowpass(3, 0.8).unwrap();
        // Oracle: filtfilt each run of each row, then each run of each column.
        let mut want = h;
        let run_filter = |line: &mut Vec<f64>| {
            let mut i = 0;
            while i < line.len() {
                if line[i].is_nan() {
                    i += 1;
                    continue;
                }
                let s = i;
                while i < line.len() && !line[i].is_nan() {
                    i += 1;
                }
                let y = f.filtfilt(&line[s..i]);
                line[s..i].copy_from_slice(&y);
            }
        };
        for iy in 0..ny {
            let mut row = want[iy * nx..(iy + 1) * nx].to_vec();
            run_filter(&mut row);
            want[iy * nx..(iy + 1) * nx].copy_from_slice(&row);
        }
        for ix in 0..nx {
            let mut col: Vec<f64> = (0..ny).map(|iy| want[iy * nx + ix]).collect();
            run_filter(&mut col);
            for iy in 0..ny {
                want[iy * nx + ix] = col[iy];
            }
        }
        for (a, b) in out.heights().iter().zip(&want) {
            assert!((a.is_nan() && b.is_nan()) || (a - b).abs() < 1e-13);
        }
    }

    #[test]
    fn checkerboard_is_removed_and_slow_sine_kept_in_phase() {
        let (nx, ny) = (80, 60);
        let checker: Vec<f64> = (0..nx * ny)
            .map(|k| {
                if (k % nx + k / nx) % 2 == 0 {
                    1.0
                } else {
                    -1.0
                }
            })
            .collect();
        let out = grid(checker, nx, ny).smooth(Smoothing::paper()).unwrap();
        for iy in 15..ny - 15 {
            for ix in 15..nx - 15 {
                assert!(out.height_at_node(ix, iy).unwrap().abs() < 0.01);
            }
        }
        // A sine along x with a period of 40 nodes: kept, peaks in place.
        let sine: Vec<f64> = (0..nx * ny)
            .map(|k| (2.0 * std::f64::consts::PI * (k % nx) as f64 / 40.0).sin())
            .collect();
        let out = grid(sine.clone(), nx, ny)
            .smooth(Smoothing::paper())
            .unwrap();
        for iy in 0..ny {
            let row = &out.heights()[iy * nx..(iy + 1) * nx];
            for ix in 5..nx - 5 {
                assert!((row[ix] - sine[iy * nx + ix]).abs() < 1e-3);
            }
            let argmax = (0..nx / 2)
                .max_by(|&a, &b| row[a].total_cmp(&row[b]))
                .unwrap();
            assert_eq!(argmax, 10);
        }
    }

    #[test]
    fn gaussian_matches_brute_force_and_preserves_mean() {
        let (nx, ny) = (25, 18);
        let unknown = holed_pattern(nx, ny);
        let h: Vec<f64> = (0..nx * ny)
            .map(|k| {
                if unknown[k] {
                    f64::NAN
                } else {
                    ((k * 31) % 17) as f64 * 0.2
                }
            })
            .collect();
        let g = grid(h.clone(), nx, ny);
        let sigma_m = 0.25; // 2.5 nodes, kernel reach 7
        let out = g.smooth(Smoothing::Gaussian { sigma_m }).unwrap();
        let w = |d: usize| (-0.5 * (d as f64 / 2.5).powi(2)).exp();
        let mut rows = h.clone();
        for iy in 0..ny {
            for ix in 0..nx {
                if unknown[iy * nx + ix] {
                    continue;
                }
                let (mut n, mut d) = (0.0, 0.0);
                for jx in 0..nx {
                    let v = h[iy * nx + jx];
                    if !v.is_nan() && ix.abs_diff(jx) <= 7 {
                        n += w(ix.abs_diff(jx)) * v;
                        d += w(ix.abs_diff(jx));
                    }
                }
                rows[iy * nx + ix] = n / d;
            }
        }
        for iy in 0..ny {
            for ix in 0..nx {
                let k = iy * nx + ix;
                if unknown[k] {
                    assert!(out.heights()[k].is_nan());
                    continue;
                }
                let (mut n, mut d) = (0.0, 0.0);
                for jy in 0..ny {
                    let v = rows[jy * nx + ix];
                    if !v.is_nan() && iy.abs_diff(jy) <= 7 {
                        n += w(iy.abs_diff(jy)) * v;
                        d += w(iy.abs_diff(jy));
                    }
                }
                assert!((out.heights()[k] - n / d).abs() < 1e-12);
            }
        }
        let mean = |v: &[f64]| {
            let known: Vec<f64> = v.iter().copied().filter(|x| !x.is_nan()).collect();
            known.iter().sum::<f64>() / known.len() as f64
        };
        assert!((mean(out.heights()) - mean(&h)).abs() < 0.1);
        let (lo, hi) = g.height_range();
        let (slo, shi) = out.height_range();
        assert!(slo >= lo && shi <= hi && shi - slo < hi - lo);
    }

    #[test]
    fn rejects_bad_parameters() {
        let g = grid(vec![0.0; 9], 3, 3);
        for s in [
            Smoothing::Butterworth {
                order: 0,
                cutoff: 0.5,
            },
            Smoothing::Butterworth {
                order: 3,
                cutoff: 1.0,
            },
            Smoothing::Gaussian { sigma_m: 0.0 },
            Smoothing::Gaussian { sigma_m: f64::NAN },
        ] {
            assert!(
                matches!(g.smooth(s), Err(TerrainError::InvalidParameter { .. })),
                "{s:?}"
            );
        }
    }
}
