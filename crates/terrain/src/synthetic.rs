//! Seeded synthetic terrains, for tests, benchmarks and demonstrations.
//!
//! Every kind is a function of the position in metres, sampled at the grid's nodes, so the same
//! `(kind, size, seed)` gives the same surface at any resolution. The seeded kinds use a
//! hash-based gradient noise computed with `+ − × ÷`, `floor` and `sqrt` only (all exactly
//! rounded in IEEE-754), so the same seed gives bit-identical heights on any machine.
//!
//! Grid frames:
//! * [`SyntheticKind::Flat`] and [`SyntheticKind::Incline`]: node `(0, 0)` at the origin,
//!   the terrain covers `x ∈ [0, width]`, `y ∈ [0, depth]`.
//! * [`SyntheticKind::Hills`], [`SyntheticKind::Ridges`] and [`SyntheticKind::Motocross`]:
//!   centred on `(0, 0)`, covering `x ∈ [−width/2, width/2]`, `y ∈ [−depth/2, depth/2]`
//!   (for the motocross field's default 38 m × 27 m: x in −19..19, y in −13.5..13.5, the frame
//!   of the paper's start (13.8, −4.1) and goal (−15, 1.25)).

use std::fmt;
use std::str::FromStr;

use crate::grid::{check_resolution, check_size};
use crate::{DEFAULT_MAX_CELLS, ElevationGrid, TerrainError};

/// The kinds of synthetic terrain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SyntheticKind {
    /// A flat plane at height 0.
    Flat,
    /// A plane rising along +x at `angle_deg`, height 0 at `x = 0` (the origin).
    Incline {
        /// Slope angle in degrees, in `[0, 89]`.
        angle_deg: f64,
    },
    /// Rolling hills: fractional Brownian motion (5 octaves of gradient noise, base
    /// wavelength 16 m), heights within about ±1.5 m, slopes mostly below 25°.
    Hills,
    /// Ridged multifractal noise: sharp crests up to about 2 m high between smooth valleys.
    Ridges,
    /// A motocross-like field of the paper's size: a looping track (a tabletop jump, a double
    /// jump, whoops and rollers on its straights) on gently rolling ground with mounds and a
    /// pond, heights in about −2.5..1.8 m, ramps up to 35-45°. The straight route between the
    /// paper's start (13.8, −4.1) and goal (−15, 1.25) crosses both jumps and an infield
    /// mound. For another size the layout is stretched to fit; the features keep their size.
    Motocross,
}

impl SyntheticKind {
    /// The size `[width, depth]` in metres the kind is designed for: 38 × 27 m for
    /// Motocross (the paper's field), 40 × 40 m for Hills and Ridges, 20 × 20 m otherwise.
    pub fn default_size(&self) -> [f64; 2] {
        match self {
            SyntheticKind::Flat | SyntheticKind::Incline { .. } => [20.0, 20.0],
            SyntheticKind::Hills | SyntheticKind::Ridges => [40.0, 40.0],
            SyntheticKind::Motocross => [38.0, 27.0],
        }
    }

    /// True for the kinds centred on `(0, 0)`.
    pub fn is_centred(&self) -> bool {
        matches!(
            self,
            SyntheticKind::Hills | SyntheticKind::Ridges | SyntheticKind::Motocross
        )
    }
}

impl FromStr for SyntheticKind {
    type Err = TerrainError;

    /// Parses `"flat"`, `"incline:ANGLE"` (degrees; plain `"incline"` means 15°), `"hills"`,
    /// `"ridges"` or `"motocross"` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.trim().to_ascii_lowercase();
        let expected = "one of \"flat\", \"incline:DEGREES\", \"hills\", \"ridges\", \"motocross\"";
        let (name, arg) = match lower.split_once(':') {
            Some((n, a)) => (n.trim(), Some(a.trim())),
            None => (lower.as_str(), None),
        };
        let kind = match (name, arg) {
            ("flat", None) => SyntheticKind::Flat,
            ("hills", None) => SyntheticKind::Hills,
            ("ridges", None) => SyntheticKind::Ridges,
            ("motocross", None) => SyntheticKind::Motocross,
            ("incline", None) => SyntheticKind::Incline { angle_deg: 15.0 },
            ("incline", Some(a)) => {
                let angle_deg: f64 = a.parse().map_err(|_| {
                    TerrainError::invalid("incline angle", format!("{a:?}"), "a number of degrees")
                })?;
                check_angle(angle_deg)?;
                SyntheticKind::Incline { angle_deg }
            }
            _ => {
                return Err(TerrainError::invalid(
                    "synthetic terrain kind",
                    format!("{s:?}"),
                    expected,
                ));
            }
        };
        Ok(kind)
    }
}

impl fmt::Display for SyntheticKind {
    /// The [`FromStr`] spelling, e.g. `incline:15`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SyntheticKind::Flat => write!(f, "flat"),
            SyntheticKind::Incline { angle_deg } => write!(f, "incline:{angle_deg}"),
            SyntheticKind::Hills => write!(f, "hills"),
            SyntheticKind::Ridges => write!(f, "ridges"),
            SyntheticKind::Motocross => write!(f, "motocross"),
        }
    }
}

fn check_angle(angle_deg: f64) -> Result<(), TerrainError> {
    if !(0.0..=89.0).contains(&angle_deg) {
        return Err(TerrainError::invalid(
            "incline angle_deg",
            angle_deg,
            "degrees in [0, 89]",
        ));
    }
    Ok(())
}

/// Generates a synthetic terrain of `size = [width, depth]` metres at `resolution`, with
/// `round(width / resolution) + 1` × `round(depth / resolution) + 1` nodes (see the module
/// documentation for the frames). `seed` selects the noise of Hills, Ridges and Motocross
/// (Flat and Incline ignore it).
///
/// Errors: a non-finite or non-positive size or resolution, a size smaller than one
/// resolution step, an incline angle outside `[0, 89]`, or a grid above
/// [`DEFAULT_MAX_CELLS`] nodes.
pub fn synthetic(
    kind: SyntheticKind,
    size: [f64; 2],
    resolution: f64,
    seed: u64,
) -> Result<ElevationGrid, TerrainError> {
    check_resolution(resolution)?;
    if !(size[0].is_finite() && size[1].is_finite() && size[0] > 0.0 && size[1] > 0.0) {
        return Err(TerrainError::invalid(
            "size",
            format!("[{}, {}]", size[0], size[1]),
            "a finite width and depth in metres > 0",
        ));
    }
    if let SyntheticKind::Incline { angle_deg } = kind {
        check_angle(angle_deg)?;
    }
    let span_x = (size[0] / resolution).round();
    let span_y = (size[1] / resolution).round();
    if !(span_x < 1e15 && span_y < 1e15) {
        return Err(TerrainError::GridTooLarge {
            nx: span_x + 1.0,
            ny: span_y + 1.0,
            limit: DEFAULT_MAX_CELLS,
        });
    }
    let (nx, ny) = (span_x as u64 + 1, span_y as u64 + 1);
    check_size(nx, ny, DEFAULT_MAX_CELLS)?;
    if nx < 2 || ny < 2 {
        return Err(TerrainError::invalid(
            "size",
            format!("[{}, {}]", size[0], size[1]),
            format!("at least one resolution step ({resolution} m) in width and depth"),
        ));
    }
    let (nx, ny) = (nx as usize, ny as usize);
    let origin = if kind.is_centred() {
        [
            -((nx - 1) as f64) * resolution / 2.0,
            -((ny - 1) as f64) * resolution / 2.0,
        ]
    } else {
        [0.0, 0.0]
    };
    let motocross = (kind == SyntheticKind::Motocross).then(|| Motocross::new(size, seed));
    let tan = match kind {
        SyntheticKind::Incline { angle_deg } => angle_deg.to_radians().tan(),
        _ => 0.0,
    };
    let mut heights = Vec::with_capacity(nx * ny);
    for iy in 0..ny {
        let y = origin[1] + iy as f64 * resolution;
        for ix in 0..nx {
            let x = origin[0] + ix as f64 * resolution;
            heights.push(match kind {
                SyntheticKind::Flat => 0.0,
                SyntheticKind::Incline { .. } => tan * x,
                SyntheticKind::Hills => hills(x, y, seed),
                SyntheticKind::Ridges => ridges(x, y, seed),
                SyntheticKind::Motocross => motocross.as_ref().map_or(0.0, |m| m.height(x, y)),
            });
        }
    }
    ElevationGrid::from_heights(heights, nx, ny, resolution, origin)
}

// ---------------------------------------------------------------------------------------------
// Noise

/// SplitMix64's finaliser: a bijective 64-bit mix.
#[inline]
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[inline]
fn lattice_hash(ix: i64, iy: i64, seed: u64) -> u64 {
    mix(mix(seed ^ (ix as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93))
        ^ (iy as u64).wrapping_mul(0xA076_1D64_78BD_642F))
}

/// A uniform number in `[0, 1)` from a hash.
#[inline]
fn unit(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Unit gradient directions at multiples of 22.5°.
const GRADIENTS: [(f64, f64); 16] = {
    const C1: f64 = 0.923_879_532_511_286_7; // cos 22.5°
    const S1: f64 = 0.382_683_432_365_089_8; // sin 22.5°
    const H: f64 = std::f64::consts::FRAC_1_SQRT_2;
    [
        (1.0, 0.0),
        (C1, S1),
        (H, H),
        (S1, C1),
        (0.0, 1.0),
        (-S1, C1),
        (-H, H),
        (-C1, S1),
        (-1.0, 0.0),
        (-C1, -S1),
        (-H, -H),
        (-S1, -C1),
        (0.0, -1.0),
        (S1, -C1),
        (H, -H),
        (C1, -S1),
    ]
};

#[inline]
fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

/// 2-D gradient (Perlin) noise with unit lattice spacing, in about [−1, 1], 0 at lattice points.
fn gradient_noise(x: f64, y: f64, seed: u64) -> f64 {
    let (fx, fy) = (x.floor(), y.floor());
    let (ix, iy) = (fx as i64, fy as i64);
    let (u, v) = (x - fx, y - fy);
    let corner = |cx: i64, cy: i64, dx: f64, dy: f64| {
        let (gx, gy) = GRADIENTS[(lattice_hash(cx, cy, seed) >> 60) as usize];
        gx * dx + gy * dy
    };
    let n00 = corner(ix, iy, u, v);
    let n10 = corner(ix + 1, iy, u - 1.0, v);
    let n01 = corner(ix, iy + 1, u, v - 1.0);
    let n11 = corner(ix + 1, iy + 1, u - 1.0, v - 1.0);
    let (su, sv) = (fade(u), fade(v));
    let a = n00 + su * (n10 - n00);
    let b = n01 + su * (n11 - n01);
    std::f64::consts::SQRT_2 * (a + sv * (b - a))
}

/// Per-octave seed and lattice offset, so that octaves are independent and not all zero at
/// the origin.
#[inline]
fn octave(seed: u64, k: u64) -> (u64, f64, f64) {
    let s = mix(seed.wrapping_add(k.wrapping_mul(0x632B_E59B_D9B4_E019)));
    (s, 64.0 * unit(mix(s ^ 1)), 64.0 * unit(mix(s ^ 2)))
}

/// Fractional Brownian motion: `Σ gainᵏ · noise(2ᵏ p / wavelength)`, divided by `Σ gainᵏ`.
fn fbm(x: f64, y: f64, seed: u64, octaves: u64, wavelength: f64, gain: f64) -> f64 {
    let (mut sum, mut amp, mut norm, mut freq) = (0.0, 1.0, 0.0, 1.0 / wavelength);
    for k in 0..octaves {
        let (s, ox, oy) = octave(seed, k);
        sum += amp * gradient_noise(x * freq + ox, y * freq + oy, s);
        norm += amp;
        amp *= gain;
        freq *= 2.0;
    }
    sum / norm
}

fn hills(x: f64, y: f64, seed: u64) -> f64 {
    2.6 * fbm(x, y, seed, 5, 16.0, 0.45)
}

/// Ridged multifractal (after Musgrave): octaves of `(1 − |noise|)²`, each weighted by the
/// previous one, so crests are sharp and valleys smooth.
fn ridges(x: f64, y: f64, seed: u64) -> f64 {
    let (mut sum, mut amp, mut freq, mut weight) = (0.0, 1.0, 1.0 / 18.0, 1.0);
    for k in 0..5 {
        let (s, ox, oy) = octave(seed ^ 0x5249_4447_4553, k);
        let r = 1.0 - gradient_noise(x * freq + ox, y * freq + oy, s).abs();
        let signal = r * r * weight;
        weight = (signal * 1.5).clamp(0.0, 1.0);
        sum += signal * amp;
        amp *= 0.45;
        freq *= 2.0;
    }
    1.5 * sum - 0.5
}

// ---------------------------------------------------------------------------------------------
// Motocross

/// Quintic smoothstep on [0, 1] (C², maximum slope 15/8 at t = 1/2), clamped outside.
#[inline]
fn smoothstep(t: f64) -> f64 {
    if t <= 0.0 {
        0.0
    } else if t >= 1.0 {
        1.0
    } else {
        fade(t)
    }
}

/// Horizontal length of a smoothstep ramp of height `h` whose steepest slope is `tan_max`.
#[inline]
fn ramp_length(h: f64, tan_max: f64) -> f64 {
    1.875 * h / tan_max
}

/// 1 on `|d| ≤ flat`, smoothly down to 0 at `|d| = flat + falloff`.
#[inline]
fn plateau(d: f64, flat: f64, falloff: f64) -> f64 {
    1.0 - smoothstep((d.abs() - flat) / falloff)
}

/// A jump (or bump) across a straight piece of track, in its local frame.
struct Jump {
    centre: [f64; 2],
    /// Unit direction of travel.
    dir: [f64; 2],
    height: f64,
    /// Ramp lengths before and after the top, and the top's length, in metres.
    up: f64,
    top: f64,
    down: f64,
    half_width: f64,
    side: f64,
}

impl Jump {
    fn new(
        centre: [f64; 2],
        dir: [f64; 2],
        height: f64,
        up_tan: f64,
        top: f64,
        down_tan: f64,
    ) -> Self {
        let n = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
        Jump {
            centre,
            dir: [dir[0] / n, dir[1] / n],
            height,
            up: ramp_length(height, up_tan),
            top,
            down: ramp_length(height, down_tan),
            half_width: 2.0,
            side: 2.5,
        }
    }

    /// Sets the half-width of the full-height part and the width of the side slopes.
    fn with_sides(mut self, half_width: f64, side: f64) -> Self {
        self.half_width = half_width;
        self.side = side;
        self
    }

    fn height(&self, x: f64, y: f64) -> f64 {
        let (dx, dy) = (x - self.centre[0], y - self.centre[1]);
        let s = dx * self.dir[0] + dy * self.dir[1];
        let d = -dx * self.dir[1] + dy * self.dir[0];
        let lateral = plateau(d, self.half_width, self.side);
        if lateral == 0.0 {
            return 0.0;
        }
        let t = self.top / 2.0;
        let along = if s < -t {
            smoothstep((s + t + self.up) / self.up)
        } else if s <= t {
            1.0
        } else {
            1.0 - smoothstep((s - t) / self.down)
        };
        self.height * along * lateral
    }
}

/// Periodic bumps `16 t² (1 − t)²` along a straight piece of track (whoops, rollers).
struct Bumps {
    start: [f64; 2],
    dir: [f64; 2],
    period: f64,
    count: f64,
    amplitude: f64,
}

impl Bumps {
    fn height(&self, x: f64, y: f64) -> f64 {
        let (dx, dy) = (x - self.start[0], y - self.start[1]);
        let s = (dx * self.dir[0] + dy * self.dir[1]) / self.period;
        let d = -dx * self.dir[1] + dy * self.dir[0];
        if !(0.0..self.count).contains(&s) {
            return 0.0;
        }
        let t = s - s.floor();
        let b = 16.0 * t * t * (1.0 - t) * (1.0 - t);
        self.amplitude * b * plateau(d, 2.0, 2.0)
    }
}

/// A round mound (positive height) or pit (negative), flat-topped over `flat` metres.
struct Mound {
    centre: [f64; 2],
    height: f64,
    flat: f64,
    falloff: f64,
}

impl Mound {
    fn height(&self, x: f64, y: f64) -> f64 {
        let (dx, dy) = (x - self.centre[0], y - self.centre[1]);
        let r2 = dx * dx + dy * dy;
        let reach = self.flat + self.falloff;
        if r2 >= reach * reach {
            return 0.0;
        }
        self.height * plateau(r2.sqrt(), self.flat, self.falloff)
    }
}

/// The motocross field: rolling ground, a looping track slightly below it, features.
struct Motocross {
    seed: u64,
    /// Closed track centre line (last point = first point).
    track: Vec<[f64; 2]>,
    /// For each coarse bucket, the indices of the track segments that may be within reach.
    buckets: Vec<Vec<u32>>,
    bucket_origin: [f64; 2],
    bucket_size: f64,
    bucket_nx: usize,
    bucket_ny: usize,
    jumps: Vec<Jump>,
    bumps: Vec<Bumps>,
    mounds: Vec<Mound>,
}

/// Track half-width and the width of the groomed shoulder, metres.
const TRACK_HALF_WIDTH: f64 = 1.75;
const TRACK_SHOULDER: f64 = 1.5;
/// How deep the groomed track lies below the surrounding ground.
const TRACK_DEPTH: f64 = 0.15;

impl Motocross {
    fn new(size: [f64; 2], seed: u64) -> Self {
        let (sx, sy) = (size[0] / 38.0, size[1] / 27.0);
        let at = |x: f64, y: f64| [x * sx, y * sy];
        // Counter-clockwise loop: east straight northwards, top westwards, west straight
        // southwards, bottom eastwards. Collinear control points keep the straights straight.
        let control = [
            at(9.0, -9.5),
            at(9.0, -4.0),
            at(9.0, 1.0),
            at(9.0, 7.0),
            at(7.0, 10.5),
            at(0.0, 11.0),
            at(-8.0, 10.5),
            at(-11.0, 7.5),
            at(-11.0, 2.0),
            at(-11.0, -3.0),
            at(-11.0, -8.0),
            at(-8.0, -11.5),
            at(-4.0, -11.5),
            at(3.0, -11.5),
            at(7.0, -11.5),
        ];
        let track = chaikin_closed(&control, 4);
        let t35 = 0.700_207_538_209_71; // tan 35°
        let t30 = 0.577_350_269_189_625_8; // tan 30°
        let t25 = 0.466_307_658_154_998_6; // tan 25°
        let jumps = vec![
            // Tabletop on the east straight, travelling north.
            Jump::new(at(9.0, -2.2), [0.0, 1.0], 1.7, t35, 2.5, t25),
            // A double on the west straight, travelling south.
            Jump::new(at(-11.0, 2.2), [0.0, -1.0], 1.0, t35, 0.5, t30).with_sides(1.75, 2.0),
            Jump::new(at(-11.0, -3.6), [0.0, -1.0], 0.8, t30, 0.3, t30).with_sides(1.75, 2.0),
        ];
        let bumps = vec![
            // Whoops on the bottom straight (eastwards), rollers on the top (westwards).
            Bumps {
                start: at(-6.0, -11.5),
                dir: [1.0, 0.0],
                period: 2.5,
                count: 4.0,
                amplitude: 0.5,
            },
            Bumps {
                start: at(7.0, 10.9),
                dir: [-1.0, 0.0],
                period: 4.0,
                count: 3.0,
                amplitude: 0.6,
            },
        ];
        // Mounds and pits, jittered by the seed by up to ±0.5 m.
        let jitter = |k: u64, x: f64, y: f64| {
            let h = mix(seed ^ 0x004D_4F55_4E44 ^ k.wrapping_mul(0x9E37_79B9));
            [x * sx + unit(mix(h)) - 0.5, y * sy + unit(mix(h ^ 7)) - 0.5]
        };
        let mounds = vec![
            Mound {
                centre: jitter(0, -1.0, -0.5),
                height: 0.9,
                flat: 0.8,
                falloff: 3.0,
            },
            Mound {
                centre: jitter(1, -15.0, -9.0),
                height: -2.1,
                flat: 1.0,
                falloff: 4.5,
            },
            Mound {
                centre: jitter(2, 15.0, 9.5),
                height: -0.8,
                flat: 0.5,
                falloff: 3.5,
            },
            Mound {
                centre: jitter(3, -15.5, 10.5),
                height: 0.9,
                flat: 0.5,
                falloff: 2.8,
            },
            Mound {
                centre: jitter(4, 15.0, -10.0),
                height: 0.6,
                flat: 0.5,
                falloff: 2.5,
            },
            Mound {
                centre: jitter(5, 2.5, 5.5),
                height: 0.5,
                flat: 0.5,
                falloff: 2.5,
            },
        ];
        let mut m = Motocross {
            seed,
            track,
            buckets: Vec::new(),
            bucket_origin: [0.0, 0.0],
            // 2 m buckets, coarser on huge fields so that there are at most ~512 x 512.
            bucket_size: (size[0].max(size[1]) / 512.0).max(2.0),
            bucket_nx: 0,
            bucket_ny: 0,
            jumps,
            bumps,
            mounds,
        };
        m.build_buckets(size);
        m
    }

    /// Buckets the track segments on a coarse grid over the field (plus a margin), so that a
    /// height query only measures the distance to nearby segments.
    fn build_buckets(&mut self, size: [f64; 2]) {
        let reach = TRACK_HALF_WIDTH + TRACK_SHOULDER;
        let b = self.bucket_size;
        let origin = [-size[0] / 2.0 - b, -size[1] / 2.0 - b];
        let nx = ((size[0] + 2.0 * b) / b).ceil() as usize + 1;
        let ny = ((size[1] + 2.0 * b) / b).ceil() as usize + 1;
        let mut buckets = vec![Vec::new(); nx * ny];
        for (i, w) in self.track.windows(2).enumerate() {
            let lo = [w[0][0].min(w[1][0]) - reach, w[0][1].min(w[1][1]) - reach];
            let hi = [w[0][0].max(w[1][0]) + reach, w[0][1].max(w[1][1]) + reach];
            let cx = |v: f64| (((v - origin[0]) / b).floor().max(0.0) as usize).min(nx - 1);
            let cy = |v: f64| (((v - origin[1]) / b).floor().max(0.0) as usize).min(ny - 1);
            for by in cy(lo[1])..=cy(hi[1]) {
                for bx in cx(lo[0])..=cx(hi[0]) {
                    buckets[by * nx + bx].push(i as u32);
                }
            }
        }
        self.buckets = buckets;
        self.bucket_origin = origin;
        self.bucket_nx = nx;
        self.bucket_ny = ny;
    }

    /// Distance from `(x, y)` to the track's centre line, if within the groomed band's reach.
    fn track_distance(&self, x: f64, y: f64) -> Option<f64> {
        let b = self.bucket_size;
        let fx = ((x - self.bucket_origin[0]) / b).floor();
        let fy = ((y - self.bucket_origin[1]) / b).floor();
        if !(fx >= 0.0
            && fy >= 0.0
            && (fx as usize) < self.bucket_nx
            && (fy as usize) < self.bucket_ny)
        {
            return None;
        }
        let mut best = f64::INFINITY;
        for &i in &self.buckets[fy as usize * self.bucket_nx + fx as usize] {
            let (p, q) = (self.track[i as usize], self.track[i as usize + 1]);
            let (ex, ey) = (q[0] - p[0], q[1] - p[1]);
            let len2 = ex * ex + ey * ey;
            let t = if len2 > 0.0 {
                (((x - p[0]) * ex + (y - p[1]) * ey) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (dx, dy) = (x - p[0] - t * ex, y - p[1] - t * ey);
            best = best.min(dx * dx + dy * dy);
        }
        best.is_finite().then(|| best.sqrt())
    }

    fn height(&self, x: f64, y: f64) -> f64 {
        // Rolling ground with a gentle tilt.
        let mut h = 0.35 * fbm(x, y, self.seed, 3, 11.0, 0.4) + 0.012 * x + 0.018 * y;
        if let Some(d) = self.track_distance(x, y) {
            h -= TRACK_DEPTH * plateau(d, TRACK_HALF_WIDTH, TRACK_SHOULDER);
        }
        h += self.jumps.iter().map(|j| j.height(x, y)).sum::<f64>();
        h += self.bumps.iter().map(|b| b.height(x, y)).sum::<f64>();
        h += self.mounds.iter().map(|m| m.height(x, y)).sum::<f64>();
        h
    }
}

/// Chaikin corner cutting of a closed polygon, `iterations` times; returns the closed
/// polyline with its first point repeated at the end.
fn chaikin_closed(points: &[[f64; 2]], iterations: usize) -> Vec<[f64; 2]> {
    let mut p = points.to_vec();
    for _ in 0..iterations {
        let n = p.len();
        let mut next = Vec::with_capacity(2 * n);
        for i in 0..n {
            let (a, b) = (p[i], p[(i + 1) % n]);
            next.push([0.75 * a[0] + 0.25 * b[0], 0.75 * a[1] + 0.25 * b[1]]);
            next.push([0.25 * a[0] + 0.75 * b[0], 0.25 * a[1] + 0.75 * b[1]]);
        }
        p = next;
    }
    p.push(p[0]);
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Heightfield, Interpolation};
    use nalgebra::Point2;

    fn slopes_deg(g: &ElevationGrid) -> Vec<f64> {
        let hf = Heightfield::new(g.clone(), Interpolation::Bicubic);
        let b = hf.bounds();
        let mut out = Vec::new();
        let steps = 200;
        for i in 0..=steps {
            for j in 0..=steps {
                let p = Point2::new(
                    b.min_x + b.width() * i as f64 / steps as f64,
                    b.min_y + b.height() * j as f64 / steps as f64,
                );
                out.push(hf.slope(p).unwrap().to_degrees());
            }
        }
        out
    }

    fn percentile(v: &[f64], q: f64) -> f64 {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        s[((s.len() - 1) as f64 * q) as usize]
    }

    #[test]
    fn node_counts_and_frames() {
        for kind in [
            SyntheticKind::Flat,
            SyntheticKind::Incline { angle_deg: 10.0 },
            SyntheticKind::Hills,
            SyntheticKind::Ridges,
            SyntheticKind::Motocross,
        ] {
            let g = synthetic(kind, [12.0, 7.5], 0.25, 3).unwrap();
            assert_eq!((g.nx(), g.ny()), (49, 31), "{kind}");
            assert_eq!(g.known_count(), 49 * 31);
            let b = g.bounds();
            if kind.is_centred() {
                assert!((b.min_x + 6.0).abs() < 1e-12 && (b.max_x - 6.0).abs() < 1e-12);
                assert!((b.min_y + 3.75).abs() < 1e-12 && (b.max_y - 3.75).abs() < 1e-12);
            } else {
                assert_eq!(g.origin(), [0.0, 0.0]);
                assert!((b.max_x - 12.0).abs() < 1e-12 && (b.max_y - 7.5).abs() < 1e-12);
            }
        }
        let g = synthetic(
            SyntheticKind::Motocross,
            SyntheticKind::Motocross.default_size(),
            0.1,
            0,
        )
        .unwrap();
        assert_eq!((g.nx(), g.ny()), (381, 271));
        let b = g.bounds();
        assert!((b.min_x + 19.0).abs() < 1e-9 && (b.max_y - 13.5).abs() < 1e-9);
    }

    #[test]
    fn deterministic_and_seed_dependent() {
        for kind in [
            SyntheticKind::Hills,
            SyntheticKind::Ridges,
            SyntheticKind::Motocross,
        ] {
            let a = synthetic(kind, [20.0, 16.0], 0.2, 42).unwrap();
            let b = synthetic(kind, [20.0, 16.0], 0.2, 42).unwrap();
            let c = synthetic(kind, [20.0, 16.0], 0.2, 43).unwrap();
            assert_eq!(a, b);
            let diff = a
                .heights()
                .iter()
                .zip(c.heights())
                .filter(|(x, y)| x != y)
                .count();
            assert!(
                diff > a.heights().len() / 2,
                "{kind}: only {diff} nodes differ"
            );
        }
    }

    #[test]
    fn golden_values_pin_the_noise() {
        // Bit-exact values (only + - * /, floor and sqrt are involved, all exactly rounded):
        // they change only if the definition of a terrain changes.
        let golden = [
            (
                SyntheticKind::Hills,
                [
                    -0.43917676777727144,
                    -0.4107118648901207,
                    -0.6494361679820863,
                    -0.9288207921227176,
                ],
            ),
            (
                SyntheticKind::Ridges,
                [
                    0.28312879525495194,
                    0.12698846641079697,
                    -0.09248809923985768,
                    0.1457139285680782,
                ],
            ),
            (
                SyntheticKind::Motocross,
                [
                    -0.4619443324118382,
                    2.4519508245286,
                    3.4230180342016814,
                    1.1234826503458062,
                ],
            ),
        ];
        for (kind, want) in golden {
            let h = synthetic(kind, [4.0, 4.0], 1.0, 7).unwrap().into_heights();
            assert_eq!([h[0], h[6], h[12], h[24]], want, "{kind}");
        }
        assert_eq!(gradient_noise(3.0, -2.0, 99), 0.0);
        assert_eq!(mix(0), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn same_surface_at_any_resolution() {
        for kind in [
            SyntheticKind::Hills,
            SyntheticKind::Ridges,
            SyntheticKind::Motocross,
        ] {
            let fine = synthetic(kind, [36.0, 27.0], 0.1, 5).unwrap();
            let coarse = synthetic(kind, [36.0, 27.0], 0.3, 5).unwrap();
            for iy in 0..coarse.ny() {
                for ix in 0..coarse.nx() {
                    let (a, b) = (
                        coarse.height_at_node(ix, iy).unwrap(),
                        fine.height_at_node(3 * ix, 3 * iy).unwrap(),
                    );
                    assert!((a - b).abs() < 1e-9, "{kind} at ({ix}, {iy}): {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn incline_slope_equals_its_angle_everywhere() {
        for angle_deg in [0.0, 7.5, 15.0, 30.0, 45.0] {
            let g = synthetic(SyntheticKind::Incline { angle_deg }, [10.0, 6.0], 0.2, 0).unwrap();
            assert_eq!(g.height_at_node(0, 3), Some(0.0));
            for s in slopes_deg(&g) {
                assert!((s - angle_deg).abs() < 1e-9, "{angle_deg}: {s}");
            }
        }
        let g = synthetic(SyntheticKind::Flat, [3.0, 3.0], 0.5, 0).unwrap();
        assert_eq!(g.height_range(), (0.0, 0.0));
    }

    #[test]
    fn hills_and_ridges_are_plausible() {
        for seed in 0..4 {
            let g = synthetic(SyntheticKind::Hills, [40.0, 40.0], 0.1, seed).unwrap();
            let (lo, hi) = g.height_range();
            assert!(
                lo > -2.5 && hi < 2.5 && hi - lo > 1.0,
                "hills {seed}: {lo}..{hi}"
            );
            let s = slopes_deg(&g);
            assert!(
                percentile(&s, 0.95) < 30.0 && percentile(&s, 0.5) > 3.0,
                "hills {seed}: {}",
                percentile(&s, 0.95)
            );
            let g = synthetic(SyntheticKind::Ridges, [40.0, 40.0], 0.1, seed).unwrap();
            let (lo, hi) = g.height_range();
            assert!(
                lo > -1.5 && hi < 3.5 && hi - lo > 1.0,
                "ridges {seed}: {lo}..{hi}"
            );
            let s = slopes_deg(&g);
            let max = s.iter().copied().fold(0.0, f64::max);
            assert!(
                percentile(&s, 0.95) < 40.0 && max > 20.0,
                "ridges {seed}: {} {max}",
                percentile(&s, 0.95)
            );
        }
    }

    #[test]
    fn motocross_has_the_papers_range_and_obstacles_on_the_straight_route() {
        for seed in 0..4 {
            let g = synthetic(SyntheticKind::Motocross, [38.0, 27.0], 0.1, seed).unwrap();
            let (lo, hi) = g.height_range();
            assert!(
                (-3.2..=-1.8).contains(&lo) && (1.2..=2.4).contains(&hi),
                "seed {seed}: {lo}..{hi}"
            );
            let s = slopes_deg(&g);
            let max = s.iter().copied().fold(0.0, f64::max);
            assert!((30.0..=60.0).contains(&max), "seed {seed}: max slope {max}");
            assert!(
                percentile(&s, 0.5) < 10.0,
                "seed {seed}: median slope {}",
                percentile(&s, 0.5)
            );
            // The straight route from the paper's start to its goal climbs over obstacles.
            let hf = Heightfield::new(g, Interpolation::Bicubic);
            let (start, goal) = (Point2::new(13.8, -4.1), Point2::new(-15.0, 1.25));
            let line: Vec<(f64, f64)> = (0..=1000)
                .map(|i| {
                    let p = start + (goal - start) * (i as f64 / 1000.0);
                    (hf.height(p).unwrap(), hf.slope(p).unwrap().to_degrees())
                })
                .collect();
            let steep = line.iter().filter(|(_, s)| *s > 20.0).count();
            let rise = line
                .iter()
                .map(|(h, _)| *h)
                .fold(f64::NEG_INFINITY, f64::max)
                - line.iter().map(|(h, _)| *h).fold(f64::INFINITY, f64::min);
            assert!(
                steep > 50 && rise > 1.0,
                "seed {seed}: {steep} steep samples, rise {rise}"
            );
            // Start and goal themselves are on gentle ground.
            assert!(hf.slope(start).unwrap().to_degrees() < 15.0);
            assert!(hf.slope(goal).unwrap().to_degrees() < 15.0);
        }
    }

    #[test]
    fn parses_and_prints_kinds() {
        for s in [
            "flat",
            "incline:15",
            "hills",
            "ridges",
            "motocross",
            "incline:7.5",
        ] {
            let k: SyntheticKind = s.parse().unwrap();
            assert_eq!(k.to_string(), s);
        }
        assert_eq!(
            "Incline".parse::<SyntheticKind>().unwrap(),
            SyntheticKind::Incline { angle_deg: 15.0 }
        );
        assert_eq!(
            " HILLS ".parse::<SyntheticKind>().unwrap(),
            SyntheticKind::Hills
        );
        for bad in [
            "",
            "mountains",
            "incline:",
            "incline:abc",
            "incline:90",
            "incline:-1",
            "flat:3",
        ] {
            assert!(
                matches!(
                    bad.parse::<SyntheticKind>(),
                    Err(TerrainError::InvalidParameter { .. })
                ),
                "{bad}"
            );
        }
    }

    #[test]
    fn rejects_bad_parameters() {
        let k = SyntheticKind::Hills;
        for size in [
            [0.0, 1.0],
            [1.0, -1.0],
            [f64::NAN, 1.0],
            [1.0, f64::INFINITY],
        ] {
            assert!(matches!(
                synthetic(k, size, 0.1, 0),
                Err(TerrainError::InvalidParameter { name: "size", .. })
            ));
        }
        assert!(matches!(
            synthetic(k, [0.04, 1.0], 0.1, 0),
            Err(TerrainError::InvalidParameter { name: "size", .. })
        ));
        for r in [0.0, -0.1, f64::NAN] {
            assert!(matches!(
                synthetic(k, [1.0, 1.0], r, 0),
                Err(TerrainError::InvalidParameter {
                    name: "resolution",
                    ..
                })
            ));
        }
        assert!(matches!(
            synthetic(k, [1e5, 1e5], 0.001, 0),
            Err(TerrainError::GridTooLarge { .. })
        ));
        assert!(matches!(
            synthetic(k, [1e300, 1e300], 1e-300, 0),
            Err(TerrainError::GridTooLarge { .. })
        ));
        for angle_deg in [-1.0, 89.5, f64::NAN] {
            assert!(matches!(
                synthetic(SyntheticKind::Incline { angle_deg }, [1.0, 1.0], 0.1, 0),
                Err(TerrainError::InvalidParameter { .. })
            ));
        }
        // Extreme but valid extents stay cheap (the motocross track index is capped).
        for size in [[1e7, 2e6], [0.3, 0.2]] {
            let g = synthetic(SyntheticKind::Motocross, size, size[1] / 20.0, 0).unwrap();
            assert!(g.heights().iter().all(|h| h.is_finite()));
        }
    }
}
