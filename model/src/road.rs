//! Road excitation: the random profile of paper eq. 20 and the blocks of the pulse test
//! (`docs/model.md`, "Excitation sources").
//!
//! The same seed must give the same profile on every platform and in every part of the project
//! (FMU, server, CLI), so everything that decides the profile is written down here, and
//! `tests/python/test_road.py` rebuilds it from this text alone.
//!
//! # Spectrum
//!
//! One-sided spatial PSD `Sq(n) = Gq(n0) (n/n0)^-2`, `n0 = 0.1 1/m`, for `n_min <= n <= n_max`,
//! zero outside ([`road_psd`], computed as `r = n0 / n; Gq(n0) * r * r`). `Gq(n0)` by grade
//! ([`grade_gq_n0`]), m³: A 16e-6, B 64e-6, C 256e-6, D 1024e-6, E 4096e-6, F 16384e-6,
//! G 65536e-6, H 262144e-6 (ISO 8608 / GB 7031 geometric means).
//!
//! # Band layout
//!
//! Harmonics sit at `n_k = k Δn`, `Δn = 1 / ROAD_PERIOD`, [`ROAD_PERIOD`] = 16384 m, for every
//! integer `k >= 1` with `n_min <= k Δn <= n_max` and `k Δn < ROAD_N_LIMIT` (16 1/m, the grid's
//! Nyquist frequency, see below). Because Δn is a power of two, `k_min = ceil(n_min * 16384)`
//! and `k_max = floor(n_max * 16384)` are exact. Amplitudes are `A_k = sqrt(2 Sq(n_k) Δn)` and
//! each track is
//!
//! ```text
//! q(s) = Σ_k A_k sin(2π n_k s + θ_k)        [m], s the road coordinate [m]
//! ```
//!
//! so the profile is periodic with period 16384 m (16.4 km: 33 min of driving at 30 km/h, far
//! longer than any analysis window), and its variance over one period is exactly `Σ A_k² / 2`,
//! the Riemann sum of `∫ Sq dn`. With the default band (0.011 to 2.83 1/m) that is k = 181 ..=
//! 46366, 46186 harmonics per track.
//!
//! # Phases
//!
//! SplitMix64 (Steele, Lea, Flood, "Fast splittable pseudorandom number generators", OOPSLA
//! 2014), 64-bit wrapping arithmetic, initial state = the seed:
//!
//! ```text
//! state += 0x9E3779B97F4A7C15
//! z = state
//! z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9
//! z = (z ^ (z >> 27)) * 0x94D049BB133111EB
//! return z ^ (z >> 31)
//! ```
//!
//! `θ = 2π · ((next_u64 >> 11) · 2^-53)` (uniform on [0, 2π); the product in brackets is exact,
//! so θ carries one rounding). Draws: the left track's phases for k ascending from `k_min` to
//! `k_max`, then the right track's in the same order. Left track = wheels 1, 3, 5, right =
//! wheels 2, 4, 6. Phases and amplitudes use only integer arithmetic and correctly rounded IEEE
//! operations (+, ×, /, sqrt), so they are bit-for-bit the same everywhere.
//!
//! # Evaluation
//!
//! Not a sum of 46 000 sines per sample: each track is evaluated once on the grid
//! `s_j = j Δs`, [`ROAD_GRID_STEP`] Δs = 1/32 m, j = 0 .. N, N = 16384 / Δs = 524288, by two
//! inverse FFTs: spectrum `A_k e^{iθ_k}` at bin k gives `q(s_j)` as the imaginary part, spectrum
//! `2π n_k A_k e^{iθ_k}` gives `dq/ds(s_j)` (the exact derivative of the sum) as the real part.
//! Between nodes the height is the cubic Hermite interpolant of `q` and `dq/ds` at the two
//! nodes, and the slope returned is the derivative of that cubic, so slope is the exact
//! derivative of the height returned (the road velocity `u dq/ds` is consistent with the
//! displacement, and the profile is C¹). Positions wrap into [0, 16384) m, negative ones
//! included (the rear wheels start behind s = 0).
//!
//! Interpolation error (the cubic Hermite bounds `h⁴/384 max|q⁗|` and, for the slope,
//! `h³/(72√3) max|q⁗|`): for a harmonic at n it is at most `(2π n Δs)⁴/384` of its amplitude in
//! height and `(2π n Δs)³/(72√3)` of its slope amplitude. At n = 2.83 1/m that is 2.5e-4 and
//! 1.4e-3, at 1 1/m 3.9e-6 and 6.1e-5; the PSD is small there, so on the whole profile the
//! error bound `Σ_k A_k (2π n_k Δs)⁴/384` is about 0.1 % of the RMS height (grade D: 3.6e-5 m
//! against 0.030 m) and the actual error is far below the bound. Harmonics at or above 16 1/m
//! (wavelengths under 6.25 cm, shorter than any tyre's contact patch) cannot be carried by the
//! grid and are left out.
//!
//! On the grid the values are the harmonic sum to rounding (~1e-15 of the RMS); `sin`, `cos`
//! and the FFT may round differently on another platform, so profiles there agree to that
//! level, not bit for bit. Building a road takes four FFTs of 524288 points (about 0.1 s in
//! release) and stores 4 arrays of N values (16 MB); a [`Road`] holds its profile in an `Arc`, so
//! roads of the same [`RoadProfileKey`] can share one (the scenario engine's cache does).
//!
//! # Blocks
//!
//! Across both tracks, with `ξ = s - position`, `e` the edge length and `H` the height:
//! `H (1 - cos(π ξ / e)) / 2` for `0 <= ξ < e`, `H` on the flat top `e <= ξ < e + length`,
//! `H (1 + cos(π (ξ - e - length) / e)) / 2` over the next `e`, 0 elsewhere ([`Block`]).
//!
//! # Wheels
//!
//! Wheel i at distance `D_i` behind the front axle is at `s = u t - D_i` (exact, not rounded to
//! a sample) and sees `q_i = q_track(s) + Σ blocks(s)` and `q̇_i = u (dq_track/ds + Σ
//! dblock/ds)` ([`Road::wheel_inputs`]).

use std::f64::consts::{PI, TAU};
use std::fmt;
use std::sync::Arc;

use num_complex::Complex;
use rustfft::FftPlanner;

use crate::Parameters;

/// Period of the random profile, m. `Δn = 1 / ROAD_PERIOD` is the harmonics' spacing.
pub const ROAD_PERIOD: f64 = 16384.0;

/// Step of the grid the profile is evaluated on, m.
pub const ROAD_GRID_STEP: f64 = 1.0 / 32.0;

/// Number of grid points in one period, `ROAD_PERIOD / ROAD_GRID_STEP`.
pub const ROAD_GRID_POINTS: usize = 524_288;

/// Harmonics must lie below this spatial frequency (the grid's Nyquist frequency), 1/m.
pub const ROAD_N_LIMIT: f64 = 0.5 / ROAD_GRID_STEP;

/// Reference spatial frequency `n0` of the PSD, 1/m.
pub const ROAD_N0: f64 = 0.1;

/// Spacing of the harmonics, 1/m (exact: a power of two).
const DELTA_N: f64 = 1.0 / ROAD_PERIOD;

/// `Gq(n0)` of grades A..H, m³.
const GRADE_GQ_N0: [f64; 8] = [
    16e-6, 64e-6, 256e-6, 1024e-6, 4096e-6, 16384e-6, 65536e-6, 262144e-6,
];

/// `Gq(n0)` of a grade code (0 none, 1 A … 8 H), m³: 0 for none, NaN for a code that is not a
/// grade (callers validate with [`Parameters::validate`]).
pub fn grade_gq_n0(grade_code: f64) -> f64 {
    if grade_code == 0.0 {
        0.0
    } else if grade_code.fract() == 0.0 && (1.0..=8.0).contains(&grade_code) {
        GRADE_GQ_N0[grade_code as usize - 1]
    } else {
        f64::NAN
    }
}

/// One-sided spatial PSD `Sq(n)`, m³, for `Gq(n0)` = `gq_n0` (m³) and n (1/m): zero outside
/// `[n_min, n_max]`.
pub fn road_psd(gq_n0: f64, n: f64, n_min: f64, n_max: f64) -> f64 {
    if n >= n_min && n <= n_max {
        let r = ROAD_N0 / n;
        gq_n0 * r * r
    } else {
        0.0
    }
}

/// The harmonic indices k of the band (`n_k = k / ROAD_PERIOD`), `None` when it holds none.
pub fn harmonic_range(n_min: f64, n_max: f64) -> Option<(usize, usize)> {
    // Multiplying by a power of two is exact, so these are exactly the k with
    // n_min <= k Δn <= n_max; k = 0 (n = 0) and k >= N/2 (at or above the grid's Nyquist
    // frequency) are left out.
    let k_min = ((n_min * ROAD_PERIOD).ceil().max(1.0)) as usize;
    let k_max = ((n_max * ROAD_PERIOD).floor() as usize).min(ROAD_GRID_POINTS / 2 - 1);
    (k_min <= k_max).then_some((k_min, k_max))
}

/// Number of harmonics per track in the band `[n_min, n_max]` (1/m).
pub fn harmonic_count(n_min: f64, n_max: f64) -> usize {
    harmonic_range(n_min, n_max).map_or(0, |(k_min, k_max)| k_max - k_min + 1)
}

/// The portable generator of the road phases, SplitMix64 (Steele, Lea, Flood 2014).
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64 { state: seed }
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on [0, 1): the top 53 bits times 2^-53 (exact).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The harmonics of both tracks: frequencies, amplitudes and phases, as laid out in the module
/// doc.
#[derive(Debug, Clone, PartialEq)]
pub struct Harmonics {
    /// Index of the first harmonic (`n[0] = k_min / ROAD_PERIOD`); 0 when there is none.
    pub k_min: usize,
    /// Spatial frequencies `n_k`, 1/m, ascending.
    pub n: Vec<f64>,
    /// Amplitudes `sqrt(2 Sq(n_k) Δn)`, m (the same on both tracks).
    pub amplitude: Vec<f64>,
    /// Phases of the left track, rad.
    pub phase_left: Vec<f64>,
    /// Phases of the right track, rad.
    pub phase_right: Vec<f64>,
}

impl Harmonics {
    /// The harmonics of a grade code (0 none, 1 A … 8 H; none gives zero amplitudes), a seed and
    /// a band `[n_min, n_max]` (1/m).
    pub fn new(grade_code: f64, seed: u64, n_min: f64, n_max: f64) -> Harmonics {
        let gq_n0 = grade_gq_n0(grade_code);
        // An empty band has no harmonic and makes no draw.
        let range = harmonic_range(n_min, n_max);
        let k_min = range.map_or(0, |(k_min, _)| k_min);
        let n: Vec<f64> = range.map_or_else(Vec::new, |(k_min, k_max)| {
            (k_min..=k_max).map(|k| k as f64 * DELTA_N).collect()
        });
        let amplitude = n
            .iter()
            .map(|&nk| (2.0 * road_psd(gq_n0, nk, n_min, n_max) * DELTA_N).sqrt())
            .collect();
        let mut rng = SplitMix64::new(seed);
        let mut phases =
            |count: usize| -> Vec<f64> { (0..count).map(|_| TAU * rng.next_f64()).collect() };
        let phase_left = phases(n.len());
        let phase_right = phases(n.len());
        Harmonics {
            k_min,
            n,
            amplitude,
            phase_left,
            phase_right,
        }
    }

    /// Variance of each track over one period, `Σ A_k² / 2`, m².
    pub fn variance(&self) -> f64 {
        self.amplitude.iter().map(|a| a * a / 2.0).sum()
    }
}

/// The exact factor by which averaging over a contact patch of length ℓ (m) scales a
/// harmonic of spatial frequency n (1/m): `(1/ℓ) ∫ sin(2π n σ + θ) dσ` over `[s - ℓ/2,
/// s + ℓ/2]` is `sin(π n ℓ)/(π n ℓ) · sin(2π n s + θ)`. 1 for ℓ = 0 (a point contact).
pub fn patch_factor(n: f64, contact_length: f64) -> f64 {
    let x = PI * n * contact_length;
    if x == 0.0 {
        1.0
    } else {
        x.sin() / x
    }
}

/// One track of the random profile, evaluated on the grid and interpolated between nodes.
#[derive(Clone)]
pub struct RoadTrack {
    /// `[q(s_j), dq/ds(s_j)]` on the grid, m and m/m, side by side so that one evaluation
    /// reads one cache line.
    grid: Vec<[f64; 2]>,
}

impl fmt::Debug for RoadTrack {
    // The grid is 2 × 524288 numbers: show its size, not its values.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("RoadTrack")
            .field("grid_points", &self.grid.len())
            .field("grid_step", &ROAD_GRID_STEP)
            .finish()
    }
}

impl RoadTrack {
    /// The track with the harmonics' amplitudes, each times its contact-patch factor
    /// [`patch_factor`]`(n_k, contact_length)` (1 for a point contact), and these phases (rad,
    /// one per harmonic).
    fn from_harmonics(
        harmonics: &Harmonics,
        phase: &[f64],
        contact_length: f64,
        planner: &mut FftPlanner<f64>,
    ) -> Self {
        let fft = planner.plan_fft_inverse(ROAD_GRID_POINTS);
        let mut spectrum = vec![Complex::new(0.0, 0.0); ROAD_GRID_POINTS];
        // Height and slope are both real, so one inverse DFT carries both: with X_k = A_k e^{iθ_k},
        // the Hermitian spectrum H_k = X_k / 2i, H_{N-k} = conj(H_k) transforms to
        // Σ A_k sin(2π n_k s + θ_k), and S_k = π n_k X_k, S_{N-k} = conj(S_k) to
        // Σ 2π n_k A_k cos(2π n_k s + θ_k) = dq/ds; H + iS then transforms to q + i dq/ds.
        // (The unnormalised inverse DFT is Σ_k Z_k e^{i 2π k j / N}, and k j / N = n_k s_j.)
        let i = Complex::new(0.0, 1.0);
        for (index, ((&n, &a), &theta)) in harmonics
            .n
            .iter()
            .zip(&harmonics.amplitude)
            .zip(phase)
            .enumerate()
        {
            // The point contact keeps the amplitude untouched (bit for bit).
            let a = if contact_length > 0.0 {
                a * patch_factor(n, contact_length)
            } else {
                a
            };
            let x = Complex::from_polar(a, theta);
            let h = x / (2.0 * i);
            let s = x * (std::f64::consts::PI * n);
            let k = harmonics.k_min + index;
            spectrum[k] += h + i * s;
            spectrum[ROAD_GRID_POINTS - k] += h.conj() + i * s.conj();
        }
        let mut scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        fft.process_with_scratch(&mut spectrum, &mut scratch);
        RoadTrack {
            grid: spectrum.iter().map(|z| [z.re, z.im]).collect(),
        }
    }

    /// Height `q(s)` (m) and slope `dq/ds` (m/m) at road coordinate s (m; any real s: the
    /// profile is periodic).
    #[inline]
    pub fn height_and_slope(&self, s: f64) -> (f64, f64) {
        // Δs is a power of two, so x and t are exact and a node gives t = 0 exactly; the
        // grid size is a power of two too, so the wrap is a mask of the integer node index.
        // 1/Δs is a power of two: the product is exact, like the division.
        let x = s * (1.0 / ROAD_GRID_STEP);
        // floor by truncation and a correction: f64::floor is a libm call on baseline x86-64.
        let mut node = x as i64;
        if (node as f64) > x {
            node -= 1;
        }
        let t = x - node as f64;
        const MASK: i64 = ROAD_GRID_POINTS as i64 - 1;
        let j = (node & MASK) as usize;
        let j1 = (j + 1) & MASK as usize;
        let h = ROAD_GRID_STEP;
        let [q0, m0] = self.grid[j];
        let [q1, m1] = self.grid[j1];
        // Cubic Hermite in powers of t: q0 + c1 t + c2 t² + c3 t³.
        let d = q1 - q0;
        let c1 = h * m0;
        let c2 = 3.0 * d - h * (2.0 * m0 + m1);
        let c3 = h * (m0 + m1) - 2.0 * d;
        let height = q0 + t * (c1 + t * (c2 + t * c3));
        let slope = (c1 + t * (2.0 * c2 + t * 3.0 * c3)) / h;
        (height, slope)
    }

    /// The heights on the grid, m (for tests of the synthesis).
    pub fn grid_heights(&self) -> Vec<f64> {
        self.grid.iter().map(|g| g[0]).collect()
    }

    /// The slopes on the grid, m/m.
    pub fn grid_slopes(&self) -> Vec<f64> {
        self.grid.iter().map(|g| g[1]).collect()
    }

    /// Height `q(s)` at road coordinate s, m.
    pub fn height(&self, s: f64) -> f64 {
        self.height_and_slope(s).0
    }

    /// Slope `dq/ds` at road coordinate s, m/m (the exact derivative of [`RoadTrack::height`]).
    pub fn slope(&self, s: f64) -> f64 {
        self.height_and_slope(s).1
    }
}

/// The random profile of both tracks (left: wheels 1, 3, 5; right: wheels 2, 4, 6).
#[derive(Debug, Clone)]
pub struct RandomRoad {
    pub left: RoadTrack,
    pub right: RoadTrack,
}

impl RandomRoad {
    /// The profile of a grade code (0 none … 8 H), a seed and a band `[n_min, n_max]` (1/m).
    ///
    /// Panics on a grade code that is not one (validate the parameters first).
    pub fn new(grade_code: f64, seed: u64, n_min: f64, n_max: f64) -> RandomRoad {
        RandomRoad::seen_through(grade_code, seed, n_min, n_max, 0.0)
    }

    /// [`RandomRoad::new`] as a tyre with contact length ℓ (m, 0 a point contact) sees it:
    /// averaged over `[s - ℓ/2, s + ℓ/2]`, each harmonic times its exact factor
    /// [`patch_factor`].
    pub fn seen_through(
        grade_code: f64,
        seed: u64,
        n_min: f64,
        n_max: f64,
        contact_length: f64,
    ) -> RandomRoad {
        assert!(
            !grade_gq_n0(grade_code).is_nan(),
            "road_grade = {grade_code} is not a grade code 0 ..= 8"
        );
        let harmonics = Harmonics::new(grade_code, seed, n_min, n_max);
        RandomRoad::from_harmonics_seen_through(&harmonics, contact_length)
    }

    /// The profile of given harmonics.
    pub fn from_harmonics(harmonics: &Harmonics) -> RandomRoad {
        RandomRoad::from_harmonics_seen_through(harmonics, 0.0)
    }

    /// The profile of given harmonics averaged over a contact patch of length ℓ, m.
    pub fn from_harmonics_seen_through(harmonics: &Harmonics, contact_length: f64) -> RandomRoad {
        let mut planner = FftPlanner::new();
        let track = |phase: &[f64], planner: &mut FftPlanner<f64>| -> RoadTrack {
            RoadTrack::from_harmonics(harmonics, phase, contact_length, planner)
        };
        RandomRoad {
            left: track(&harmonics.phase_left, &mut planner),
            right: track(&harmonics.phase_right, &mut planner),
        }
    }
}

/// A block across both tracks (the paper's pulse test); all lengths in m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    /// Height H of the flat top, m (negative for a dip).
    pub height: f64,
    /// Road coordinate where the rising edge starts, m.
    pub position: f64,
    /// Length of the flat top, m.
    pub length: f64,
    /// Length e of each raised-cosine edge, m (0 makes a rectangular block, whose slope is 0).
    pub edge: f64,
}

impl Block {
    /// Height at road coordinate s, m.
    pub fn height(&self, s: f64) -> f64 {
        let (e, xi) = (self.edge, s - self.position);
        if xi < 0.0 {
            0.0
        } else if xi < e {
            self.height * (1.0 - (PI * xi / e).cos()) / 2.0
        } else if xi < e + self.length {
            self.height
        } else if xi < e + self.length + e {
            self.height * (1.0 + (PI * (xi - e - self.length) / e).cos()) / 2.0
        } else {
            0.0
        }
    }

    /// `∫ height dσ` from -∞ to s, m²: the exact antiderivative of [`Block::height`] (each
    /// raised-cosine edge integrates to `H (ξ ∓ (e/π) sin(π ξ / e)) / 2`).
    pub fn integral(&self, s: f64) -> f64 {
        let (e, l, h, xi) = (self.edge, self.length, self.height, s - self.position);
        let edge_area = h * e / 2.0;
        if xi <= 0.0 {
            0.0
        } else if xi < e {
            h / 2.0 * (xi - e / PI * (PI * xi / e).sin())
        } else if xi < e + l {
            edge_area + h * (xi - e)
        } else if xi < e + l + e {
            let eta = xi - e - l;
            edge_area + h * l + h / 2.0 * (eta + e / PI * (PI * eta / e).sin())
        } else {
            h * (e + l)
        }
    }

    /// Height and slope seen by a tyre of contact length ℓ > 0 (m) at s: the exact mean
    /// `(I(s + ℓ/2) - I(s - ℓ/2)) / ℓ` of the height over the patch ([`Block::integral`] I)
    /// and its derivative `(h(s + ℓ/2) - h(s - ℓ/2)) / ℓ`.
    pub fn seen_through(&self, s: f64, contact_length: f64) -> (f64, f64) {
        let (ahead, behind) = (s + contact_length / 2.0, s - contact_length / 2.0);
        (
            (self.integral(ahead) - self.integral(behind)) / contact_length,
            (self.height(ahead) - self.height(behind)) / contact_length,
        )
    }

    /// Slope d(height)/ds at road coordinate s, m/m.
    pub fn slope(&self, s: f64) -> f64 {
        let (e, xi) = (self.edge, s - self.position);
        if xi < 0.0 {
            0.0
        } else if xi < e {
            self.height * PI / (2.0 * e) * (PI * xi / e).sin()
        } else if xi < e + self.length {
            0.0
        } else if xi < e + self.length + e {
            -self.height * PI / (2.0 * e) * (PI * (xi - e - self.length) / e).sin()
        } else {
            0.0
        }
    }
}

/// What decides a random profile's grids: the grade code, the seed and the band (1/m), as
/// [`RandomRoad::new`] takes them. Not the speed, nor the axles: the grids are in road
/// coordinates, and the wheels read them at `u t - D_i`. Equal keys (bit for bit) give the
/// same profile bit for bit, so a profile built once can serve every later run with the key
/// ([`Road::with_random`]).
#[derive(Debug, Clone, Copy)]
pub struct RoadProfileKey {
    pub grade_code: f64,
    pub seed: u64,
    pub n_min: f64,
    pub n_max: f64,
    /// the tyres' contact length ℓ, m (0: a point contact), which filters the harmonics
    pub contact_length: f64,
}

impl RoadProfileKey {
    /// The key of a parameter set's random profile, `None` for grade none.
    pub fn of(p: &Parameters) -> Option<RoadProfileKey> {
        (p.road_grade != 0.0).then_some(RoadProfileKey {
            grade_code: p.road_grade,
            seed: p.road_seed as u64,
            n_min: p.road_n_min,
            n_max: p.road_n_max,
            contact_length: p.tyre_contact_length,
        })
    }

    /// The profile of the key, built afresh (four FFTs of [`ROAD_GRID_POINTS`], 16 MB).
    pub fn build(&self) -> RandomRoad {
        RandomRoad::seen_through(
            self.grade_code,
            self.seed,
            self.n_min,
            self.n_max,
            self.contact_length,
        )
    }

    fn bits(&self) -> (u64, u64, u64, u64, u64) {
        (
            self.grade_code.to_bits(),
            self.seed,
            self.n_min.to_bits(),
            self.n_max.to_bits(),
            self.contact_length.to_bits(),
        )
    }
}

impl PartialEq for RoadProfileKey {
    fn eq(&self, other: &Self) -> bool {
        self.bits() == other.bits()
    }
}

impl Eq for RoadProfileKey {}

impl std::hash::Hash for RoadProfileKey {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.bits().hash(state);
    }
}

/// Everything the wheels roll on: the random profile, the blocks, the speed and the axles.
#[derive(Debug, Clone)]
pub struct Road {
    /// The random profile (`None` for grade none), shared: read only, and the same for every
    /// road of its [`RoadProfileKey`].
    pub random: Option<Arc<RandomRoad>>,
    /// The blocks of non-zero height.
    pub blocks: Vec<Block>,
    /// Vehicle speed u, m/s.
    pub speed: f64,
    /// `D_i`, distance of wheel i's axle behind the front axle, m (index i - 1).
    pub axle_distance: [f64; 6],
    /// The tyres' contact length ℓ, m: 0 a point contact; else the blocks are averaged over
    /// the patch (the random profile's grids already are).
    pub contact_length: f64,
}

impl Road {
    /// The road of a parameter set (assumed valid), `None` when there is neither a random
    /// profile nor a block.
    pub fn from_parameters(p: &Parameters) -> Option<Road> {
        Road::with_random(p, |key| Arc::new(key.build()))
    }

    /// [`Road::from_parameters`] with the random profile from `profile(key)` (called once,
    /// only when the grade is not none): a cache's, or a fresh one. The profile must be the
    /// one of the key ([`RoadProfileKey::build`]).
    pub fn with_random(
        p: &Parameters,
        profile: impl FnOnce(&RoadProfileKey) -> Arc<RandomRoad>,
    ) -> Option<Road> {
        let random = RoadProfileKey::of(p).map(|key| profile(&key));
        let blocks: Vec<Block> = [
            (p.block_1_height, p.block_1_position, p.block_1_length),
            (p.block_2_height, p.block_2_position, p.block_2_length),
        ]
        .into_iter()
        .filter(|&(height, _, _)| height != 0.0)
        .map(|(height, position, length)| Block {
            height,
            position,
            length,
            edge: p.block_edge,
        })
        .collect();
        if random.is_none() && blocks.is_empty() {
            return None;
        }
        Some(Road {
            random,
            blocks,
            speed: p.speed,
            axle_distance: std::array::from_fn(|i| p.axle_distance(i + 1)),
            contact_length: p.tyre_contact_length,
        })
    }

    /// Road displacements `q_i` (m) and velocities `q̇_i` (m/s) under wheels 1..6 (index i - 1)
    /// at time t (s) since the start time.
    pub fn wheel_inputs(&self, t: f64) -> ([f64; 6], [f64; 6]) {
        let mut q = [0.0; 6];
        let mut slope = [0.0; 6];
        let travelled = self.speed * t;
        if let Some(random) = &self.random {
            // Odd wheels (index 0, 2, 4) are on the left track.
            for (i, track) in [&random.left, &random.right].into_iter().enumerate() {
                for k in (i..6).step_by(2) {
                    (q[k], slope[k]) = track.height_and_slope(travelled - self.axle_distance[k]);
                }
            }
        }
        for block in &self.blocks {
            for k in 0..6 {
                let s = travelled - self.axle_distance[k];
                if self.contact_length > 0.0 {
                    let (height, block_slope) = block.seen_through(s, self.contact_length);
                    q[k] += height;
                    slope[k] += block_slope;
                } else {
                    q[k] += block.height(s);
                    slope[k] += block.slope(s);
                }
            }
        }
        (q, slope.map(|v| self.speed * v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::OnceLock;

    const GRADE_D: f64 = 4.0;
    const N_MIN: f64 = 0.011;
    const N_MAX: f64 = 2.83;

    /// The grade-D road with the default band and seed, built once for the tests.
    /// Simpson's rule of `f` over `[a, b]` with `intervals` (even) intervals.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, intervals: usize) -> f64 {
        let h = (b - a) / intervals as f64;
        let inner: f64 = (1..intervals)
            .map(|j| f(a + j as f64 * h) * if j % 2 == 1 { 4.0 } else { 2.0 })
            .sum();
        (f(a) + inner + f(b)) * h / 3.0
    }

    #[test]
    fn the_random_road_seen_through_a_patch_is_the_average_of_the_point_profile() {
        // Against a direct numerical average (Simpson, 2 mm steps) of the unfiltered profile
        // over [s - l/2, s + l/2], at grid nodes, where the filtered profile is the harmonic sum
        // to rounding: what remains is the interpolation of the unfiltered profile between its
        // nodes, bounded by 0.1 % of the RMS height (module doc).
        let (h, point) = grade_d();
        let rms = h.variance().sqrt();
        for contact_length in [0.3, 0.5] {
            let patch = RandomRoad::from_harmonics_seen_through(h, contact_length);
            let (mut worst, mut worst_slope, mut moved) = (0.0f64, 0.0f64, 0.0f64);
            for j in (0..4000).map(|j| j * 131 + 7) {
                let s = j as f64 * ROAD_GRID_STEP;
                let (a, b) = (s - contact_length / 2.0, s + contact_length / 2.0);
                let intervals = (contact_length / 0.002).round() as usize;
                let mean = simpson(|x| point.left.height(x), a, b, intervals) / contact_length;
                let (height, slope) = patch.left.height_and_slope(s);
                worst = worst.max((height - mean).abs());
                // the slope of the mean is the difference of the heights at the patch's ends
                let ends = (point.left.height(b) - point.left.height(a)) / contact_length;
                worst_slope = worst_slope.max((slope - ends).abs());
                moved = moved.max((height - point.left.height(s)).abs());
            }
            assert!(
                worst < 1e-3 * rms,
                "l = {contact_length}: {worst} m, rms {rms}"
            );
            // the slope's scale is the profile's slope RMS, about 2π n_max times the height's
            assert!(
                worst_slope < 1e-3 * rms * TAU * N_MAX,
                "l = {contact_length}: {worst_slope}"
            );
            // and the patch does filter: the mean differs from the point's height
            assert!(moved > 100.0 * worst, "l = {contact_length}: {moved}");
        }
        // l = 0 is the point contact, bit for bit
        let same = RandomRoad::from_harmonics_seen_through(h, 0.0);
        assert_eq!(same.left.grid_heights(), point.left.grid_heights());
        assert_eq!(patch_factor(1.0, 0.0), 1.0);
        assert!(
            (patch_factor(2.0, 0.5) - 0.0).abs() < 1e-15,
            "a whole wavelength averages out"
        );
    }

    #[test]
    fn a_block_seen_through_a_patch_is_the_average_of_its_shape() {
        let block = Block {
            height: 0.09,
            position: 12.5,
            length: 0.3,
            edge: 0.05,
        };
        for contact_length in [0.02, 0.3, 0.5, 1.2] {
            for k in 0..400 {
                let s = 11.8 + k as f64 * 0.0037;
                let (a, b) = (s - contact_length / 2.0, s + contact_length / 2.0);
                let mean = simpson(|x| block.height(x), a, b, 40_000) / contact_length;
                let (height, slope) = block.seen_through(s, contact_length);
                assert!(
                    (height - mean).abs() < 1e-9 * block.height,
                    "l = {contact_length}, s = {s}: {height} vs {mean}"
                );
                // the slope is the derivative of the mean height
                let d = 1e-6;
                let numeric = (block.seen_through(s + d, contact_length).0
                    - block.seen_through(s - d, contact_length).0)
                    / (2.0 * d);
                assert!(
                    (slope - numeric).abs() < 1e-5 * block.height / block.edge,
                    "l = {contact_length}, s = {s}: {slope} vs {numeric}"
                );
            }
        }
        // far behind and far past the block
        assert_eq!(block.seen_through(0.0, 0.5), (0.0, 0.0));
        let past = block.seen_through(20.0, 0.5);
        assert!(past.0.abs() < 1e-15 && past.1 == 0.0);
    }

    fn grade_d() -> &'static (Harmonics, RandomRoad) {
        static ROAD: OnceLock<(Harmonics, RandomRoad)> = OnceLock::new();
        ROAD.get_or_init(|| {
            let h = Harmonics::new(GRADE_D, 1, N_MIN, N_MAX);
            let road = RandomRoad::from_harmonics(&h);
            (h, road)
        })
    }

    /// The harmonic sum at s, term by term: (height, slope). `turns(i)` is `n_k s` mod 1.
    fn direct_sum(h: &Harmonics, phase: &[f64], turns: impl Fn(usize) -> f64) -> (f64, f64) {
        let mut height = 0.0;
        let mut slope = 0.0;
        for (i, ((&n, &a), &theta)) in h.n.iter().zip(&h.amplitude).zip(phase).enumerate() {
            let arg = TAU * turns(i) + theta;
            height += a * arg.sin();
            slope += a * TAU * n * arg.cos();
        }
        (height, slope)
    }

    /// Bounds of the Hermite interpolation error: Σ_k A_k (2π n_k Δs)⁴/384 for the height and
    /// Σ_k A_k 2π n_k (2π n_k Δs)³/(72√3) for the slope.
    fn hermite_bounds(h: &Harmonics) -> (f64, f64) {
        let mut height = 0.0;
        let mut slope = 0.0;
        for (&n, &a) in h.n.iter().zip(&h.amplitude) {
            let w = TAU * n * ROAD_GRID_STEP;
            height += a * w.powi(4) / 384.0;
            slope += a * TAU * n * w.powi(3) / (72.0 * 3f64.sqrt());
        }
        (height, slope)
    }

    #[test]
    fn splitmix64_matches_the_reference_outputs() {
        let mut rng = SplitMix64::new(0);
        assert_eq!(rng.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(rng.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(rng.next_u64(), 0x06C4_5D18_8009_454F);
        let mut rng = SplitMix64::new(0);
        assert_eq!(
            rng.next_f64(),
            (0xE220_A839_7B1D_CDAFu64 >> 11) as f64 / 2f64.powi(53)
        );
        let mut rng = SplitMix64::new(12345);
        for _ in 0..10_000 {
            let x = rng.next_f64();
            assert!((0.0..1.0).contains(&x));
        }
    }

    #[test]
    fn grades_and_psd() {
        assert_eq!(grade_gq_n0(0.0), 0.0);
        assert_eq!(grade_gq_n0(1.0), 16e-6);
        assert_eq!(grade_gq_n0(4.0), 1024e-6);
        assert_eq!(grade_gq_n0(8.0), 262144e-6);
        assert!(grade_gq_n0(9.0).is_nan() && grade_gq_n0(2.5).is_nan());
        for g in 1..8 {
            let ratio = grade_gq_n0(g as f64 + 1.0) / grade_gq_n0(g as f64);
            assert!((ratio - 4.0).abs() < 1e-12);
        }
        assert_eq!(road_psd(1024e-6, 0.1, N_MIN, N_MAX), 1024e-6);
        assert!((road_psd(1024e-6, 1.0, N_MIN, N_MAX) - 1024e-8).abs() < 1e-20);
        assert_eq!(road_psd(1024e-6, 0.01, N_MIN, N_MAX), 0.0);
        assert_eq!(road_psd(1024e-6, 2.9, N_MIN, N_MAX), 0.0);
    }

    #[test]
    fn band_layout() {
        // 0.011 * 16384 = 180.2, 2.83 * 16384 = 46366.7
        assert_eq!(harmonic_range(N_MIN, N_MAX), Some((181, 46366)));
        assert_eq!(harmonic_count(N_MIN, N_MAX), 46186);
        // Band edges that are harmonics are included.
        assert_eq!(harmonic_range(0.125, 0.25), Some((2048, 4096)));
        assert_eq!(harmonic_count(0.5, 0.4), 0);
        // k = 0 and frequencies at or above the grid's Nyquist frequency are left out.
        assert_eq!(
            harmonic_range(0.0, 100.0),
            Some((1, ROAD_GRID_POINTS / 2 - 1))
        );
        let h = Harmonics::new(GRADE_D, 7, 0.125, 0.25);
        assert_eq!(h.k_min, 2048);
        assert_eq!(h.n.len(), 2049);
        assert_eq!(h.n[0], 0.125);
        assert_eq!(*h.n.last().unwrap(), 0.25);
        let sq = road_psd(1024e-6, 0.125, 0.125, 0.25);
        assert_eq!(h.amplitude[0], (2.0 * sq / ROAD_PERIOD).sqrt());
        // Draw order: all left phases, then all right phases.
        let mut rng = SplitMix64::new(7);
        let draws: Vec<f64> = (0..2 * 2049).map(|_| TAU * rng.next_f64()).collect();
        assert_eq!(h.phase_left[..], draws[..2049]);
        assert_eq!(h.phase_right[..], draws[2049..]);
        let none = Harmonics::new(0.0, 7, 0.125, 0.25);
        assert!(none.amplitude.iter().all(|&a| a == 0.0));
    }

    #[test]
    fn same_seed_same_profile_different_seed_differs() {
        let (_, road) = grade_d();
        let again = RandomRoad::new(GRADE_D, 1, N_MIN, N_MAX);
        assert_eq!(road.left.grid_heights(), again.left.grid_heights());
        assert_eq!(road.right.grid_slopes(), again.right.grid_slopes());
        let other = RandomRoad::new(GRADE_D, 2, N_MIN, N_MAX);
        let rms = grade_d().0.variance().sqrt();
        let diff = |a: &RoadTrack, b: &RoadTrack| {
            let (a, b) = (a.grid_heights(), b.grid_heights());
            let sum: f64 = a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum();
            (sum / a.len() as f64).sqrt()
        };
        // Independent profiles: the RMS of the difference is about sqrt(2) times the RMS.
        assert!(diff(&road.left, &other.left) > rms, "another seed");
        assert!(diff(&road.left, &road.right) > rms, "left and right tracks");
    }

    #[test]
    fn grid_values_equal_the_harmonic_sum() {
        let (h, road) = grade_d();
        for (track, phase) in [(&road.left, &h.phase_left), (&road.right, &h.phase_right)] {
            for j in [
                0usize,
                1,
                7,
                1000,
                33_333,
                262_144,
                400_001,
                ROAD_GRID_POINTS - 1,
            ] {
                // n_k s_j = k j / N exactly: reduce with integers.
                let turns = |i: usize| ((h.k_min + i) * j % ROAD_GRID_POINTS) as f64 / 524_288.0;
                let (height, slope) = direct_sum(h, phase, turns);
                let s = j as f64 * ROAD_GRID_STEP;
                assert!((track.height(s) - height).abs() < 1e-12, "height at {s}");
                assert!((track.slope(s) - slope).abs() < 1e-12, "slope at {s}");
            }
        }
    }

    #[test]
    fn off_grid_values_equal_the_harmonic_sum_within_the_interpolation_bound() {
        let (h, road) = grade_d();
        let (height_bound, slope_bound) = hermite_bounds(h);
        // The bound is about 0.1 % of the RMS height (see the module doc).
        assert!(height_bound < 2e-3 * h.variance().sqrt(), "{height_bound}");
        let mut worst = 0.0f64;
        for m in 0..24 {
            let s = 0.3 + 517.123_456_7 * m as f64 + 0.0137 * (m % 5) as f64;
            // n_k s mod 1 in two parts, so the large s loses no digits: s = whole + frac.
            let (whole, frac) = (s.floor(), s - s.floor());
            let turns = |i: usize| {
                let k = h.k_min + i;
                let from_whole = ((k as u64 * whole as u64) % ROAD_PERIOD as u64) as f64;
                (from_whole / ROAD_PERIOD + h.n[i] * frac).fract()
            };
            let (height, slope) = direct_sum(h, &h.phase_left, turns);
            let (hq, hs) = road.left.height_and_slope(s);
            assert!((hq - height).abs() < height_bound + 1e-12, "height at {s}");
            assert!((hs - slope).abs() < slope_bound + 1e-12, "slope at {s}");
            worst = worst.max((hq - height).abs());
        }
        // The actual error is far below the worst-case bound.
        assert!(worst < height_bound / 10.0, "{worst} vs {height_bound}");
    }

    #[test]
    fn variance_over_one_period() {
        let (h, road) = grade_d();
        let gq = grade_gq_n0(GRADE_D);
        let integral = gq * ROAD_N0 * ROAD_N0 * (1.0 / N_MIN - 1.0 / N_MAX);
        for track in [&road.left, &road.right] {
            let heights = track.grid_heights();
            let n = heights.len() as f64;
            let mean = heights.iter().sum::<f64>() / n;
            let variance = heights.iter().map(|q| q * q).sum::<f64>() / n;
            assert!(mean.abs() < 1e-12);
            assert!((variance / h.variance() - 1.0).abs() < 1e-9, "Parseval");
            assert!(
                (variance / integral - 1.0).abs() < 0.01,
                "{variance} vs {integral}"
            );
        }
    }

    #[test]
    fn slope_is_the_derivative_of_height() {
        let (_, road) = grade_d();
        // s and s ± ds are multiples of 2^-20, so they carry no rounding, and they stay 3/8 to
        // 6/8 of a grid step away from the nodes, where the cubic changes.
        let ds = 2f64.powi(-20);
        for m in 0..200 {
            let s = 3.0 + 0.75 * m as f64 + (3 + m % 4) as f64 / 256.0;
            let fd = (road.left.height(s + ds) - road.left.height(s - ds)) / (2.0 * ds);
            assert!((road.left.slope(s) - fd).abs() < 1e-8, "at {s}");
        }
        // C¹ at the nodes: both neighbouring cubics meet with the same height and slope.
        for j in [3.0, 1000.0, 77_777.0] {
            let s = j * ROAD_GRID_STEP;
            let (a, b) = (s - 1e-9, s + 1e-9);
            assert!((road.right.height(a) - road.right.height(b)).abs() < 1e-10);
            assert!((road.right.slope(a) - road.right.slope(b)).abs() < 1e-7);
        }
    }

    #[test]
    fn positions_wrap_with_the_period() {
        let (_, road) = grade_d();
        for s in [-0.3, -4.5, -1e-20, 0.123, 100.7] {
            let (a, b) = (road.left.height(s), road.left.height(s + ROAD_PERIOD));
            assert!((a - b).abs() < 1e-12, "at {s}");
            assert!((road.left.slope(s) - road.left.slope(s - ROAD_PERIOD)).abs() < 1e-9);
        }
        assert_eq!(road.left.height(-1e-20), road.left.grid_heights()[0]);
    }

    fn grade_d_road(p: &Parameters) -> Road {
        let mut road = Road::from_parameters(p).unwrap();
        // Reuse the profile built once (seed 1, default band) to keep the tests fast.
        road.random = Some(Arc::new(grade_d().1.clone()));
        road
    }

    #[test]
    fn road_from_parameters() {
        let mut p = Parameters::default();
        assert!(Road::from_parameters(&p).is_none());
        p.block_2_height = 0.05;
        let road = Road::from_parameters(&p).unwrap();
        assert!(road.random.is_none());
        assert_eq!(road.blocks.len(), 1);
        assert_eq!(road.blocks[0].position, 22.5);
        assert_eq!(road.blocks[0].edge, 0.05);
        assert_eq!(road.axle_distance, [0.0, 0.0, 3.5, 3.5, 5.0, 5.0]);
        assert_eq!(road.speed, 30.0 / 3.6);
        p.block_2_height = 0.0;
        p.road_grade = GRADE_D;
        let road = Road::from_parameters(&p).unwrap();
        assert!(road.blocks.is_empty());
        let (_, expected) = grade_d();
        assert_eq!(
            road.random.unwrap().right.grid_heights(),
            expected.right.grid_heights()
        );
    }

    #[test]
    fn wheel_velocity_is_speed_times_slope_and_the_time_derivative() {
        let p = Parameters {
            road_grade: GRADE_D,
            block_1_height: 0.04,
            ..Default::default()
        };
        let road = grade_d_road(&p);
        let random = road.random.as_ref().unwrap();
        let u = road.speed;
        for m in 0..50 {
            let t = 0.0123 + 0.1371 * m as f64;
            let (q, q_dot) = road.wheel_inputs(t);
            for i in 0..6 {
                let s = u * t - road.axle_distance[i];
                let track = if i % 2 == 0 {
                    &random.left
                } else {
                    &random.right
                };
                let block = &road.blocks[0];
                assert_eq!(q[i], track.height(s) + block.height(s));
                assert_eq!(q_dot[i], u * (track.slope(s) + block.slope(s)));
                let dt = 1e-7;
                let (qp, _) = road.wheel_inputs(t + dt);
                let (qm, _) = road.wheel_inputs(t - dt);
                let fd = (qp[i] - qm[i]) / (2.0 * dt);
                assert!(
                    (q_dot[i] - fd).abs() < 1e-5 * (1.0 + q_dot[i].abs()),
                    "wheel {i}"
                );
            }
        }
    }

    #[test]
    fn following_axles_see_the_front_track_later() {
        let p = Parameters {
            road_grade: GRADE_D,
            ..Default::default()
        };
        let road = grade_d_road(&p);
        let u = road.speed;
        let d3 = (p.L1 + p.L2) / u;
        let d5 = (p.L1 + p.L2 + p.L3) / u;
        for m in 0..100 {
            let t = 0.917 * m as f64;
            let (q, q_dot) = road.wheel_inputs(t);
            let (q_3, q_dot_3) = road.wheel_inputs(t - d3);
            let (q_5, q_dot_5) = road.wheel_inputs(t - d5);
            for (front, later, earlier) in [(0, 2, &q_3), (1, 3, &q_3), (0, 4, &q_5), (1, 5, &q_5)]
            {
                assert!(
                    (q[later] - earlier[front]).abs() < 1e-12,
                    "t {t} wheel {later}"
                );
            }
            assert!((q_dot[2] - q_dot_3[0]).abs() < 1e-10);
            assert!((q_dot[5] - q_dot_5[1]).abs() < 1e-10);
        }
    }

    #[test]
    fn block_shape() {
        let b = Block {
            height: 0.08,
            position: 12.5,
            length: 0.3,
            edge: 0.05,
        };
        let end = b.position + 2.0 * b.edge + b.length;
        assert_eq!(b.height(b.position - 1e-9), 0.0);
        assert_eq!(b.height(b.position), 0.0);
        assert!((b.height(b.position + b.edge / 2.0) - 0.04).abs() < 1e-15);
        assert_eq!(b.height(b.position + b.edge), 0.08);
        assert_eq!(b.height(b.position + b.edge + 0.2), 0.08);
        assert!((b.height(end - b.edge / 2.0) - 0.04).abs() < 1e-15);
        assert_eq!(b.height(end), 0.0);
        assert_eq!(b.height(end + 3.0), 0.0);
        let mut max = 0.0f64;
        let ds = 1e-7;
        for m in 0..=5000 {
            let s = b.position - 0.1 + m as f64 * 1e-4 + 3e-9;
            let h = b.height(s);
            max = max.max(h);
            assert!((0.0..=0.08).contains(&h));
            // Continuous: no jump over a small step, anywhere (edges included).
            assert!((b.height(s + ds) - h).abs() < 1e-5);
            let fd = (b.height(s + ds) - b.height(s - ds)) / (2.0 * ds);
            assert!((b.slope(s) - fd).abs() < 1e-5, "slope at {s}");
        }
        assert_eq!(max, 0.08);
        // The steepest point is mid-edge, H π / (2 e).
        let steepest = b.slope(b.position + b.edge / 2.0);
        assert!((steepest - 0.08 * PI / 0.1).abs() < 1e-12);
        assert!((b.slope(end - b.edge / 2.0) + steepest).abs() < 1e-12);
    }

    #[test]
    fn following_axles_meet_a_block_later() {
        let mut p = Parameters {
            block_1_height: 0.05,
            speed: 10.0 / 3.6,
            ..Default::default()
        };
        let road = Road::from_parameters(&p).unwrap();
        let u = road.speed;
        // Front wheels on the top, the others still before the block.
        let t_top = (p.block_1_position + p.block_edge + 0.1) / u;
        let (q, _) = road.wheel_inputs(t_top);
        assert_eq!(q, [0.05, 0.05, 0.0, 0.0, 0.0, 0.0]);
        let (q, _) = road.wheel_inputs(t_top + (p.L1 + p.L2) / u);
        assert!((q[2] - 0.05).abs() < 1e-15 && (q[3] - 0.05).abs() < 1e-15);
        assert_eq!([q[0], q[1], q[4], q[5]], [0.0; 4]);
        let (q, q_dot) = road.wheel_inputs(t_top + (p.L1 + p.L2 + p.L3) / u);
        assert!((q[4] - 0.05).abs() < 1e-15 && (q[5] - 0.05).abs() < 1e-15);
        assert_eq!(q_dot, [0.0; 6]);
        // Both blocks add.
        p.block_2_height = 0.02;
        p.block_2_position = p.block_1_position;
        let road = Road::from_parameters(&p).unwrap();
        assert!((road.wheel_inputs(t_top).0[0] - 0.07).abs() < 1e-15);
    }

    /// A minimal Welch estimate: Hann window, 50 % overlap, one-sided PSD at bins m / (len Δs).
    fn welch(x: &[f64], step: f64, len: usize) -> (Vec<f64>, Vec<f64>) {
        let fft = FftPlanner::new().plan_fft_forward(len);
        let window: Vec<f64> = (0..len)
            .map(|i| 0.5 - 0.5 * (TAU * i as f64 / len as f64).cos())
            .collect();
        let power: f64 = window.iter().map(|w| w * w).sum();
        let mut psd = vec![0.0; len / 2 + 1];
        let mut segments = 0;
        let mut start = 0;
        while start + len <= x.len() {
            let mut buf: Vec<Complex<f64>> = (0..len)
                .map(|i| Complex::new(x[start + i] * window[i], 0.0))
                .collect();
            fft.process(&mut buf);
            for (p, z) in psd.iter_mut().zip(&buf) {
                *p += 2.0 * z.norm_sqr() * step / power;
            }
            segments += 1;
            start += len / 2;
        }
        let freq = (0..=len / 2)
            .map(|m| m as f64 / (len as f64 * step))
            .collect();
        (freq, psd.iter().map(|p| p / segments as f64).collect())
    }

    #[test]
    fn welch_psd_follows_sq_per_octave() {
        let (_, road) = grade_d();
        let gq = grade_gq_n0(GRADE_D);
        let (freq, psd) = welch(&road.left.grid_heights(), ROAD_GRID_STEP, 8192);
        for octave in 0..4 {
            let lo = 0.125 * 2f64.powi(octave);
            let hi = 2.0 * lo;
            let (mut estimated, mut model) = (0.0, 0.0);
            for (&f, &p) in freq.iter().zip(&psd) {
                if f >= lo && f < hi {
                    estimated += p;
                    model += road_psd(gq, f, N_MIN, N_MAX);
                }
            }
            let ratio = estimated / model;
            assert!(
                (ratio - 1.0).abs() < 0.1,
                "octave {lo}..{hi} 1/m: ratio {ratio}"
            );
        }
    }

    #[test]
    fn roads_are_send_and_sync() {
        fn check<T: Send + Sync + Clone>() {}
        check::<RandomRoad>();
        check::<Road>();
    }

    /// `cargo test --release -p agrivib-model road::tests::time_grade_d -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn time_grade_d() {
        let mut times = Vec::new();
        for seed in 0..5 {
            let start = std::time::Instant::now();
            let road = RandomRoad::new(GRADE_D, seed, N_MIN, N_MAX);
            times.push(start.elapsed().as_secs_f64() * 1e3);
            std::hint::black_box(road);
        }
        println!("RandomRoad::new, grade D, default band: {times:.1?} ms");
    }
}
