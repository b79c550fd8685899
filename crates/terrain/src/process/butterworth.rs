//! Digital Butterworth low-pass design and zero-phase filtering (`filtfilt`).
//!
//! The design follows the classic recipe also used by Matlab's and scipy's `butter`: the analog
//! prototype's poles `exp(iπ(2k + n − 1) / (2n))`, `k = 1..n`, are scaled to the prewarped
//! cutoff `c = tan(π·Wn / 2)` and mapped to the z-plane with the bilinear transform
//! `z = (1 + s) / (1 − s)`; the `n` zeros land on `z = −1` and the gain is set so that the DC gain
//! is exactly 1.
//!
//! [`IirFilter::filtfilt`] has Matlab's semantics: odd reflection padding of
//! `3·(max(len(a), len(b)) − 1)` samples, initial conditions from the filter's steady state to
//! a unit step (scipy's `lfilter_zi`) scaled by the first sample, a forward pass, a reverse pass,
//! and the padding cut off again. Signals shorter than the padding get a shorter padding
//! (`len − 1`, down to 0) instead of an error.

use nalgebra::Complex;

use crate::TerrainError;

/// Largest Butterworth order accepted: beyond it the transfer-function form loses accuracy.
pub const MAX_BUTTERWORTH_ORDER: usize = 8;

/// A causal IIR filter in transfer-function form,
/// `H(z) = (b₀ + b₁z⁻¹ + … ) / (1 + a₁z⁻¹ + …)`, normalised so that `a[0] = 1`.
///
/// [`IirFilter::butterworth_lowpass`] designs Matlab's and scipy's `butter`: the analog
/// prototype's poles `exp(iπ(2k + n − 1) / (2n))`, `k = 1..n`, scaled to the prewarped cutoff
/// `tan(π·Wn / 2)` and mapped by the bilinear transform `z = (1 + s) / (1 − s)`; the zeros lie
/// at `z = −1`. [`IirFilter::filtfilt`] has Matlab's `filtfilt` semantics: odd reflection
/// padding of `3·(len − 1)` samples, initial conditions from the step steady state
/// ([`IirFilter::lfilter_zi`]) scaled by the first sample, forward pass, reverse pass.
///
/// ```
/// use roughplan_terrain::IirFilter;
///
/// let f = IirFilter::butterworth_lowpass(3, 0.8).unwrap(); // the paper's filter
/// assert!((f.b()[0] - 0.52762438).abs() < 1e-8 && (f.a()[1] - 1.76004188).abs() < 1e-8);
/// assert!((f.gain(0.0) - 1.0).abs() < 1e-12 && f.gain(1.0) < 1e-12);
/// let y = f.filtfilt(&[1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0]);
/// assert_eq!(y.len(), 12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct IirFilter {
    b: Vec<f64>,
    a: Vec<f64>,
}

impl IirFilter {
    /// Builds a filter from numerator `b` and denominator `a` coefficients (normalised by
    /// `a[0]`; both are padded with zeros to a common length).
    pub fn new(b: Vec<f64>, a: Vec<f64>) -> Result<Self, TerrainError> {
        if b.is_empty() || a.is_empty() {
            return Err(TerrainError::InvalidShape {
                name: "filter coefficients",
                got: format!(
                    "{} numerator and {} denominator coefficients",
                    b.len(),
                    a.len()
                ),
                expected: "at least one of each".into(),
            });
        }
        if let Some(v) = b.iter().chain(&a).find(|v| !v.is_finite()) {
            return Err(TerrainError::invalid(
                "filter coefficient",
                v,
                "finite numbers",
            ));
        }
        if a[0] == 0.0 {
            return Err(TerrainError::invalid(
                "a[0]",
                a[0],
                "a non-zero leading denominator coefficient",
            ));
        }
        let n = a.len().max(b.len());
        let a0 = a[0];
        let mut bn: Vec<f64> = b.iter().map(|v| v / a0).collect();
        let mut an: Vec<f64> = a.iter().map(|v| v / a0).collect();
        bn.resize(n, 0.0);
        an.resize(n, 0.0);
        Ok(IirFilter { b: bn, a: an })
    }

    /// Digital Butterworth low-pass of `order` (1..=8) with the cutoff `cutoff` given as a
    /// fraction of the Nyquist frequency, in the open interval (0, 1) (Matlab's and scipy's
    /// `butter(order, cutoff)`). The gain is exactly 1 at DC, 0 at Nyquist and `1/√2` (−3 dB)
    /// at the cutoff.
    pub fn butterworth_lowpass(order: usize, cutoff: f64) -> Result<Self, TerrainError> {
        if !(1..=MAX_BUTTERWORTH_ORDER).contains(&order) {
            return Err(TerrainError::invalid(
                "Butterworth order",
                order,
                format!("an integer in 1..={MAX_BUTTERWORTH_ORDER}"),
            ));
        }
        if !(cutoff > 0.0 && cutoff < 1.0) {
            return Err(TerrainError::invalid(
                "Butterworth cutoff",
                cutoff,
                "a fraction of the Nyquist frequency strictly between 0 and 1",
            ));
        }
        let n = order as f64;
        let c = (std::f64::consts::FRAC_PI_2 * cutoff).tan();
        // z-plane poles; the zeros are all at -1.
        let mut poles = Vec::with_capacity(order);
        let mut gain = Complex::new(c.powi(order as i32), 0.0);
        for k in 1..=order {
            let theta = std::f64::consts::PI * (2.0 * k as f64 + n - 1.0) / (2.0 * n);
            let s = Complex::new(c * theta.cos(), c * theta.sin());
            let one = Complex::new(1.0, 0.0);
            poles.push((one + s) / (one - s));
            gain /= one - s;
        }
        let a = real_poly_from_roots(&poles);
        let zeros = vec![Complex::new(-1.0, 0.0); order];
        let b: Vec<f64> = real_poly_from_roots(&zeros)
            .into_iter()
            .map(|v| v * gain.re)
            .collect();
        // Fix the DC gain to exactly 1 against rounding (sum(b) = sum(a) in exact arithmetic).
        let (sb, sa): (f64, f64) = (b.iter().sum(), a.iter().sum());
        let b = b.into_iter().map(|v| v * sa / sb).collect();
        IirFilter::new(b, a)
    }

    /// Numerator coefficients `b`.
    pub fn b(&self) -> &[f64] {
        &self.b
    }

    /// Denominator coefficients `a` (`a[0] = 1`).
    pub fn a(&self) -> &[f64] {
        &self.a
    }

    /// Number of coefficients of each polynomial, `max(len(a), len(b))`.
    pub fn len(&self) -> usize {
        self.a.len()
    }

    /// True when the filter has no coefficient (never, for a constructed filter).
    pub fn is_empty(&self) -> bool {
        self.a.is_empty()
    }

    /// Matlab's `filtfilt` padding length `3·(len − 1)`.
    pub fn default_padding(&self) -> usize {
        3 * (self.len() - 1)
    }

    /// The complex frequency response `H(e^{iω})` at `ω = π·w`, `w` a fraction of Nyquist.
    pub fn frequency_response(&self, w: f64) -> Complex<f64> {
        let z_inv = Complex::from_polar(1.0, -std::f64::consts::PI * w);
        let eval = |c: &[f64]| {
            c.iter()
                .rev()
                .fold(Complex::new(0.0, 0.0), |acc, &v| acc * z_inv + v)
        };
        eval(&self.b) / eval(&self.a)
    }

    /// The gain `|H|` at a fraction `w` of Nyquist.
    pub fn gain(&self, w: f64) -> f64 {
        self.frequency_response(w).norm()
    }

    /// The poles (roots of `a`), by Durand-Kerner iteration.
    pub fn poles(&self) -> Vec<Complex<f64>> {
        let a: Vec<f64> = {
            let mut a = self.a.clone();
            while a.len() > 1 && *a.last().unwrap() == 0.0 {
                a.pop();
            }
            a
        };
        let deg = a.len() - 1;
        if deg == 0 {
            return Vec::new();
        }
        // Monic polynomial in z: z^deg + a1 z^(deg-1) + ... + a_deg.
        let eval = |z: Complex<f64>| a.iter().fold(Complex::new(0.0, 0.0), |acc, &v| acc * z + v);
        let seed = Complex::new(0.4, 0.9);
        let mut roots: Vec<Complex<f64>> = (0..deg).map(|k| seed.powu(k as u32)).collect();
        for _ in 0..500 {
            let mut change: f64 = 0.0;
            for i in 0..deg {
                let zi = roots[i];
                let denom = (0..deg)
                    .filter(|&j| j != i)
                    .fold(Complex::new(1.0, 0.0), |acc, j| acc * (zi - roots[j]));
                if denom.norm() == 0.0 {
                    continue;
                }
                let step = eval(zi) / denom;
                roots[i] = zi - step;
                change = change.max(step.norm());
            }
            if change < 1e-15 {
                break;
            }
        }
        roots
    }

    /// Steady-state state vector of [`IirFilter::lfilter`] for a unit step input (scipy's
    /// `lfilter_zi`): filtering a constant `x₀` from the state `x₀·zi` outputs `H(1)·x₀` at once.
    pub fn lfilter_zi(&self) -> Vec<f64> {
        let n = self.len();
        if n < 2 {
            return Vec::new();
        }
        let (b, a) = (&self.b, &self.a);
        let dc = b.iter().sum::<f64>() / a.iter().sum::<f64>();
        // Transposed direct form II with x = 1 and y = dc, solved from the last state backwards.
        let mut zi = vec![0.0; n - 1];
        zi[n - 2] = b[n - 1] - a[n - 1] * dc;
        for j in (0..n - 2).rev() {
            zi[j] = b[j + 1] + zi[j + 1] - a[j + 1] * dc;
        }
        zi
    }

    /// Filters `x` in place (transposed direct form II) from the state `state` (length
    /// `len − 1`), which is updated (Matlab's `filter(b, a, x, zi)`).
    fn lfilter_in_place(&self, x: &mut [f64], state: &mut [f64]) {
        let n = self.len();
        let (b, a) = (&self.b, &self.a);
        if n == 1 {
            x.iter_mut().for_each(|v| *v *= b[0]);
            return;
        }
        for v in x.iter_mut() {
            let xi = *v;
            let yi = b[0] * xi + state[0];
            for j in 0..n - 2 {
                state[j] = b[j + 1] * xi + state[j + 1] - a[j + 1] * yi;
            }
            state[n - 2] = b[n - 1] * xi - a[n - 1] * yi;
            *v = yi;
        }
    }

    /// Causal filtering of `x` from the zero state (Matlab's `filter(b, a, x)`).
    pub fn lfilter(&self, x: &[f64]) -> Vec<f64> {
        let mut y = x.to_vec();
        let mut state = vec![0.0; self.len().saturating_sub(1)];
        self.lfilter_in_place(&mut y, &mut state);
        y
    }

    /// Zero-phase filtering with Matlab's `filtfilt` semantics (see the module documentation);
    /// the padding is `min(3·(len − 1), x.len() − 1)`.
    pub fn filtfilt(&self, x: &[f64]) -> Vec<f64> {
        let mut y = x.to_vec();
        let mut scratch = Vec::new();
        self.filtfilt_in_place(&mut y, &mut scratch);
        y
    }

    /// [`IirFilter::filtfilt`] in place, using `scratch` as working memory.
    pub(crate) fn filtfilt_in_place(&self, x: &mut [f64], scratch: &mut Vec<f64>) {
        let len = x.len();
        if len == 0 {
            return;
        }
        let pad = self.default_padding().min(len - 1);
        scratch.clear();
        scratch.reserve(len + 2 * pad);
        let (first, last) = (x[0], x[len - 1]);
        scratch.extend((1..=pad).rev().map(|i| 2.0 * first - x[i]));
        scratch.extend_from_slice(x);
        scratch.extend((1..=pad).map(|i| 2.0 * last - x[len - 1 - i]));
        let zi = self.lfilter_zi();
        let mut state: Vec<f64> = zi.iter().map(|z| z * scratch[0]).collect();
        self.lfilter_in_place(scratch, &mut state);
        scratch.reverse();
        let start = scratch[0];
        state.iter_mut().zip(&zi).for_each(|(s, z)| *s = z * start);
        self.lfilter_in_place(scratch, &mut state);
        scratch.reverse();
        x.copy_from_slice(&scratch[pad..pad + len]);
    }
}

/// Real coefficients (highest power first, leading 1) of `∏ (z − r)` over roots that come in
/// conjugate pairs.
fn real_poly_from_roots(roots: &[Complex<f64>]) -> Vec<f64> {
    let mut c = vec![Complex::new(1.0, 0.0)];
    for &r in roots {
        let mut next = vec![Complex::new(0.0, 0.0); c.len() + 1];
        for (i, &ci) in c.iter().enumerate() {
            next[i] += ci;
            next[i + 1] -= ci * r;
        }
        c = next;
    }
    c.into_iter().map(|v| v.re).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Polynomial helpers in powers of z⁻¹ (index = power).
    fn pmul(p: &[f64], q: &[f64]) -> Vec<f64> {
        let mut r = vec![0.0; p.len() + q.len() - 1];
        for (i, a) in p.iter().enumerate() {
            for (j, b) in q.iter().enumerate() {
                r[i + j] += a * b;
            }
        }
        r
    }

    fn ppow(p: &[f64], k: usize) -> Vec<f64> {
        (0..k).fold(vec![1.0], |acc, _| pmul(&acc, p))
    }

    /// Butterworth by substituting s = (1 − z⁻¹) / (c (1 + z⁻¹)) into the analog prototype
    /// polynomial (highest power first), an independent route to the same coefficients.
    fn by_substitution(analog: &[f64], cutoff: f64) -> (Vec<f64>, Vec<f64>) {
        let n = analog.len() - 1;
        let c = (std::f64::consts::FRAC_PI_2 * cutoff).tan();
        let mut den = vec![0.0; n + 1];
        for (k, coef) in analog.iter().enumerate() {
            // coef · s^(n-k) · c^n (1+z⁻¹)^n = coef · c^k (1−z⁻¹)^(n−k) (1+z⁻¹)^k
            let term = pmul(&ppow(&[1.0, -1.0], n - k), &ppow(&[1.0, 1.0], k));
            for (d, t) in den.iter_mut().zip(term) {
                *d += coef * c.powi(k as i32) * t;
            }
        }
        let num: Vec<f64> = ppow(&[1.0, 1.0], n)
            .into_iter()
            .map(|v| v * c.powi(n as i32) / den[0])
            .collect();
        let den0 = den[0];
        (num, den.into_iter().map(|v| v / den0).collect())
    }

    #[test]
    fn matches_the_substituted_analog_prototypes() {
        let prototypes: [&[f64]; 3] = [
            &[1.0, 1.0],
            &[1.0, std::f64::consts::SQRT_2, 1.0],
            &[1.0, 2.0, 2.0, 1.0],
        ];
        for proto in prototypes {
            for cutoff in [0.05, 0.3, 0.5, 0.8, 0.95] {
                let f = IirFilter::butterworth_lowpass(proto.len() - 1, cutoff).unwrap();
                let (b, a) = by_substitution(proto, cutoff);
                for (x, y) in f.b().iter().zip(&b).chain(f.a().iter().zip(&a)) {
                    assert!(
                        (x - y).abs() < 1e-12,
                        "order {} cutoff {cutoff}: {x} vs {y}",
                        proto.len() - 1
                    );
                }
            }
        }
    }

    #[test]
    fn paper_filter_coefficients() {
        // butter(3, 0.8), derived by hand from H(s) = 1 / (s³ + 2s² + 2s + 1) and
        // s = (1 − z⁻¹) / (c (1 + z⁻¹)), c = tan(0.4π): b = c³ (1, 3, 3, 1) / D with
        // D = 1 + 2c + 2c² + c³; printed to 8 digits (scipy.signal.butter(3, 0.8) agrees).
        let f = IirFilter::butterworth_lowpass(3, 0.8).unwrap();
        let b = [0.52762438, 1.58287315, 1.58287315, 0.52762438];
        let a = [1.0, 1.76004188, 1.18289326, 0.27805992];
        for (x, y) in f.b().iter().zip(&b).chain(f.a().iter().zip(&a)) {
            assert!((x - y).abs() < 5e-8, "{:?} {:?}", f.b(), f.a());
        }
    }

    #[test]
    fn gains_at_dc_nyquist_and_cutoff_and_stable_poles() {
        for order in 1..=MAX_BUTTERWORTH_ORDER {
            for cutoff in [0.1, 0.25, 0.5, 0.8, 0.9] {
                let f = IirFilter::butterworth_lowpass(order, cutoff).unwrap();
                let sum_b: f64 = f.b().iter().sum();
                let sum_a: f64 = f.a().iter().sum();
                assert!(
                    (sum_b / sum_a - 1.0).abs() < 1e-14,
                    "DC gain of order {order}"
                );
                assert!(
                    f.gain(1.0) < 1e-9,
                    "Nyquist gain of order {order}: {}",
                    f.gain(1.0)
                );
                assert!((f.gain(cutoff) - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9);
                // Monotone magnitude (maximally flat, no ripple).
                let mut prev = 1.0 + 1e-12;
                for k in 0..=100 {
                    let g = f.gain(k as f64 / 100.0);
                    assert!(
                        g <= prev + 1e-9,
                        "order {order} cutoff {cutoff} w {k}: {g} > {prev}"
                    );
                    prev = g;
                }
                let poles = f.poles();
                assert_eq!(poles.len(), order);
                assert!(
                    poles.iter().all(|p| p.norm() < 1.0),
                    "order {order} cutoff {cutoff}: {poles:?}"
                );
            }
        }
    }

    #[test]
    fn rejects_bad_parameters() {
        for (order, cutoff) in [
            (0, 0.5),
            (9, 0.5),
            (3, 0.0),
            (3, 1.0),
            (3, -0.2),
            (3, f64::NAN),
        ] {
            assert!(matches!(
                IirFilter::butterworth_lowpass(order, cutoff),
                Err(TerrainError::InvalidParameter { .. })
            ));
        }
        assert!(IirFilter::new(vec![1.0], vec![0.0, 1.0]).is_err());
        assert!(IirFilter::new(vec![], vec![1.0]).is_err());
    }

    #[test]
    fn lfilter_zi_is_the_step_steady_state() {
        let f = IirFilter::butterworth_lowpass(3, 0.8).unwrap();
        let zi = f.lfilter_zi();
        let mut x = vec![2.5; 20];
        let mut state: Vec<f64> = zi.iter().map(|z| z * 2.5).collect();
        f.lfilter_in_place(&mut x, &mut state);
        assert!(x.iter().all(|y| (y - 2.5).abs() < 1e-12));
    }

    /// Straightforward filtfilt: explicit odd padding and the direct-form difference equation
    /// y[n] = Σ b_k x[n−k] − Σ a_k y[n−k], whose history before the first sample is the
    /// steady state of a constant input equal to the first sample.
    fn reference_filtfilt(b: &[f64], a: &[f64], x: &[f64]) -> Vec<f64> {
        let n = x.len();
        let pad = (3 * (a.len().max(b.len()) - 1)).min(n - 1);
        let mut ext = Vec::new();
        for i in (1..=pad).rev() {
            ext.push(2.0 * x[0] - x[i]);
        }
        ext.extend_from_slice(x);
        for i in 1..=pad {
            ext.push(2.0 * x[n - 1] - x[n - 1 - i]);
        }
        let dc = b.iter().sum::<f64>() / a.iter().sum::<f64>();
        let direct = |input: &[f64]| -> Vec<f64> {
            let x0 = input[0];
            let mut out: Vec<f64> = Vec::with_capacity(input.len());
            for i in 0..input.len() {
                let mut acc = 0.0;
                for k in 0..b.len() {
                    acc += b[k] * if i >= k { input[i - k] } else { x0 };
                }
                for k in 1..a.len() {
                    acc -= a[k] * if i >= k { out[i - k] } else { dc * x0 };
                }
                out.push(acc / a[0]);
            }
            out
        };
        let forward = direct(&ext);
        let rev: Vec<f64> = forward.into_iter().rev().collect();
        let backward: Vec<f64> = direct(&rev).into_iter().rev().collect();
        backward[pad..pad + n].to_vec()
    }

    proptest! {
        #[test]
        fn filtfilt_matches_reference(
            x in prop::collection::vec(-5.0f64..5.0, 1..120),
            order in 1usize..=4,
            cutoff in 0.1f64..0.9,
        ) {
            let f = IirFilter::butterworth_lowpass(order, cutoff).unwrap();
            let got = f.filtfilt(&x);
            let want = reference_filtfilt(f.b(), f.a(), &x);
            prop_assert_eq!(got.len(), x.len());
            // Two exact algorithms that round differently: agreement to a few ulps of the
            // signal's scale (the transfer-function form amplifies rounding for extreme cutoffs).
            let scale = 1.0 + x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (g, w) in got.iter().zip(&want) {
                prop_assert!((g - w).abs() < 1e-11 * scale, "{} vs {}", g, w);
            }
        }
    }

    #[test]
    fn filtfilt_of_random_signal_matches_reference_for_paper_filter() {
        let f = IirFilter::butterworth_lowpass(3, 0.8).unwrap();
        let mut unit = crate::test_rng::unit(0x1234_5678);
        let x: Vec<f64> = (0..500).map(|_| unit() - 0.5).collect();
        let got = f.filtfilt(&x);
        let want = reference_filtfilt(f.b(), f.a(), &x);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-12);
        }
    }

    #[test]
    fn filtfilt_keeps_constants_and_kills_nyquist() {
        let f = IirFilter::butterworth_lowpass(3, 0.8).unwrap();
        for len in [1, 2, 3, 5, 9, 10, 64] {
            let y = f.filtfilt(&vec![-1.75; len]);
            assert!(
                y.iter().all(|v| (v + 1.75).abs() < 1e-12),
                "len {len}: {y:?}"
            );
        }
        let x: Vec<f64> = (0..200)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let y = f.filtfilt(&x);
        assert!(
            y[30..170].iter().all(|v| v.abs() < 0.01),
            "{:?}",
            &y[30..40]
        );
    }
}
