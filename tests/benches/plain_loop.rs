//! The stepping anchor the benches share: the plain column-major loop of the model's sizes.

use agrivib_model::exact::Discretisation;
use agrivib_model::state_space::{INPUT_COUNT, STATE_COUNT};

/// The plain loop: column-major `[[f64; N]]` matrices, `y = Φx + Γ0u + Γ1Δu`, no skipping.
pub struct PlainLoop {
    phi: Vec<[f64; STATE_COUNT]>,
    gamma0: Vec<[f64; STATE_COUNT]>,
    gamma1: Vec<[f64; STATE_COUNT]>,
}

impl PlainLoop {
    pub fn new(d: &Discretisation) -> Self {
        let cols = |m: &dyn Fn(usize, usize) -> f64, n: usize| -> Vec<[f64; STATE_COUNT]> {
            (0..n).map(|j| std::array::from_fn(|i| m(i, j))).collect()
        };
        PlainLoop {
            phi: cols(&|i, j| d.phi[(i, j)], STATE_COUNT),
            gamma0: cols(&|i, j| d.gamma0[(i, j)], INPUT_COUNT),
            gamma1: cols(&|i, j| d.gamma1[(i, j)], INPUT_COUNT),
        }
    }

    #[inline(never)]
    pub fn step(&self, x: &[f64; STATE_COUNT], u: &[f64], du: &[f64]) -> [f64; STATE_COUNT] {
        let mut y = [0.0; STATE_COUNT];
        for (m, v) in [(&self.phi, &x[..]), (&self.gamma0, u), (&self.gamma1, du)] {
            for (col, &vj) in m.iter().zip(v) {
                for i in 0..STATE_COUNT {
                    y[i] += col[i] * vj;
                }
            }
        }
        y
    }
}
