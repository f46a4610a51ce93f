//! The random profile evaluated on the grid by inverse FFTs and read between nodes by cubic
//! Hermite interpolation (module doc of [`crate::road`], "Evaluation").

use std::fmt;

use num_complex::Complex64;

use super::pruned::PrunedInverse;
use super::{grade_gq_n0, patch_factor, Harmonics, ROAD_GRID_POINTS, ROAD_GRID_STEP};

/// One track of the random profile, evaluated on the grid and interpolated between nodes.
#[derive(Clone)]
pub struct RoadTrack {
    /// `q(s_j) + i dq/ds(s_j)` on the grid, m and m/m: the inverse FFT's output as it is,
    /// height and slope side by side so that one evaluation reads one cache line.
    grid: Vec<Complex64>,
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
    /// one per harmonic), by the pruned inverse DFT `pruned` (its plan and buffers shared by
    /// the tracks of a profile).
    fn from_harmonics(
        harmonics: &Harmonics,
        phase: &[f64],
        contact_length: f64,
        pruned: &mut PrunedInverse,
    ) -> Self {
        // Height and slope are both real, so one inverse DFT carries both: with X_k = A_k e^{iθ_k},
        // the Hermitian spectrum H_k = X_k / 2i, H_{N-k} = conj(H_k) transforms to
        // Σ A_k sin(2π n_k s + θ_k), and S_k = π n_k X_k, S_{N-k} = conj(S_k) to
        // Σ 2π n_k A_k cos(2π n_k s + θ_k) = dq/ds; H + iS then transforms to q + i dq/ds.
        // (The unnormalised inverse DFT is Σ_k Z_k e^{i 2π k j / N}, and k j / N = n_k s_j.)
        let i = Complex64::new(0.0, 1.0);
        let spectrum: Vec<(Complex64, Complex64)> = harmonics
            .n
            .iter()
            .zip(&harmonics.amplitude)
            .zip(phase)
            .map(|((&n, &a), &theta)| {
                // The point contact keeps the amplitude untouched (bit for bit).
                let a = if contact_length > 0.0 {
                    a * patch_factor(n, contact_length)
                } else {
                    a
                };
                let x = Complex64::from_polar(a, theta);
                let h = x / (2.0 * i);
                let s = x * (std::f64::consts::PI * n);
                (h + i * s, h.conj() + i * s.conj())
            })
            .collect();
        RoadTrack {
            grid: pruned.transform(harmonics.k_min, &spectrum),
        }
    }

    /// Height `q(s)` (m) and slope `dq/ds` (m/m) at road coordinate s (m; any real s: the
    /// profile is periodic). Always inlined, as [`super::Road::wheel_inputs`].
    #[inline(always)]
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
        let Complex64 { re: q0, im: m0 } = self.grid[j];
        let Complex64 { re: q1, im: m1 } = self.grid[j1];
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
        self.grid.iter().map(|g| g.re).collect()
    }

    /// The slopes on the grid, m/m.
    pub fn grid_slopes(&self) -> Vec<f64> {
        self.grid.iter().map(|g| g.im).collect()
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
    ///
    /// The pruned inverse DFT of [`PrunedInverse`] for each track: its plan of `M` points
    /// (131 072 for the default band) is planned here and dropped with the buffers, so the
    /// profile holds nothing but its grids.
    pub fn from_harmonics_seen_through(harmonics: &Harmonics, contact_length: f64) -> RandomRoad {
        let k_max = (harmonics.k_min + harmonics.n.len()).saturating_sub(1);
        let mut pruned = PrunedInverse::new(k_max);
        let mut track = |phase: &[f64]| -> RoadTrack {
            RoadTrack::from_harmonics(harmonics, phase, contact_length, &mut pruned)
        };
        RandomRoad {
            left: track(&harmonics.phase_left),
            right: track(&harmonics.phase_right),
        }
    }
}
