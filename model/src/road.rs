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
//! `s_j = j Δs`, [`ROAD_GRID_STEP`] Δs = 1/32 m, j = 0 .. N, N = 16384 / Δs = 524288, by one
//! inverse DFT of N points a track: spectrum `A_k e^{iθ_k}` at bin k gives `q(s_j)` as the
//! imaginary part, spectrum `2π n_k A_k e^{iθ_k}` gives `dq/ds(s_j)` (the exact derivative of
//! the sum) as the real part, and the two real results are carried by one transform as
//! `q + i dq/ds` (its spectrum Hermitian in each part, bins `±k`).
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
//! level, not bit for bit. The spectrum is nonzero only in the bins `-k_max ..= k_max`
//! (k_max = 46366 with the default band, under N/8), so each track's inverse DFT is computed
//! pruned: with `M` the smallest power of two of at least `2 k_max + 1` bins (131072 for the
//! default band) and `P = N / M`, output `j = b + P m` is `Σ_k (Z_k e^{2πi k b / N}) e^{2πi k
//! m / M}`, so the bins times their twiddles, folded to `k mod M`, give outputs `b, b + P, …`
//! by one inverse FFT of M points, P of them a track (4 of 131072 for the default band, in
//! place of one of 524288, with a plan of 2 MiB planned for the build and dropped after it).
//! The same sums as the full transform in another order, equal to rounding (tested against
//! it to 1e-13 of the largest output). A profile stores 2 complex arrays of N values (16 MB);
//! a [`Road`] holds its profile in an `Arc`, so roads of the same [`RoadProfileKey`] can
//! share one (the scenario engine's cache does).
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

use std::sync::Arc;

use crate::Parameters;

mod block;
mod harmonics;
mod pruned;
#[cfg(test)]
mod tests;
mod track;

pub use block::Block;
pub use harmonics::{patch_factor, Harmonics, SplitMix64};
pub use track::{RandomRoad, RoadTrack};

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

    /// The profile of the key, built afresh (the pruned inverse DFTs of the module doc, 16 MB).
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
    /// at time t (s) since the start time. Always inlined: it runs at the vector width of its
    /// dispatched caller (`crate::simd`).
    #[inline(always)]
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
