//! Exact derivatives from the linear system, for masters that couple the FMU both ways:
//!
//! - `fmi2GetDirectionalDerivative`: `Δy = D Δu` for outputs with respect to inputs (the
//!   calculated parameters do not depend on inputs: 0). Exact, no finite differences: the
//!   model is linear and its outputs are `y = C x + D u`, so `∂y/∂u = D` at every state.
//! - `fmi2GetRealOutputDerivatives`: `ẏ = C ẋ + D u̇` and `ÿ = C ẍ + D ü` at the current
//!   communication point, with `ẋ = A x + B u`, `ẍ = A ẋ + B u̇`, `u` the inputs there (external
//!   plus built-in sources), `u̇` the external inputs' derivatives set for the step plus the
//!   built-in tones' exact derivatives, `ü` the tones' (an external input is a ramp over a step,
//!   so its second derivative is 0).
//!
//! With the built-in road on, output derivatives are refused: the stepper holds the road
//! linearly between sub-steps, so its acceleration at a communication point is not defined
//! (drive the road through `z_road_*` / `v_road_*` and their derivatives instead).

use crate::instance::{CallError, Instance};
use crate::variables::{Access, Causality, Source};
use agrivib_model::exact::{HarmonicSources, Harmonics};
use agrivib_model::state_space::{Input, State};

/// The highest output derivative order provided (`maxOutputDerivativeOrder`).
pub const MAX_OUTPUT_DERIVATIVE_ORDER: i32 = 2;

/// First and second time derivatives of the harmonic generator states at `t`.
fn harmonic_derivatives(sources: &HarmonicSources, t: f64) -> (Harmonics, Harmonics) {
    let (we, wd) = (sources.engine_omega, sources.motor_omega);
    let (se, ce) = (we * t).sin_cos();
    let (sd, cd) = (wd * t).sin_cos();
    (
        Harmonics::new(we * ce, -we * se, wd * cd, -wd * sd),
        Harmonics::new(-we * we * se, -we * we * ce, -wd * wd * sd, -wd * wd * cd),
    )
}

impl Instance {
    /// With unilateral tyres (`tyre_contact = 1`) the derivatives above are those of the
    /// linear system only while every tyre is on the road; a wheel in flight changes the
    /// system (and its contact may switch within any perturbation), so they are refused then.
    fn check_all_tyres_on(&self) -> Result<(), CallError> {
        let off: Vec<String> = match &self.data.run {
            Some(run) => (0..6)
                .filter(|i| run.simulator.contact() & (1 << i) == 0)
                .map(|i| (i + 1).to_string())
                .collect(),
            None => Vec::new(),
        };
        if off.is_empty() {
            return Ok(());
        }
        Err(format!(
            "derivatives are refused while wheel(s) {} are off the road (tyre_contact = 1): the \
             unilateral contact is not linear there",
            off.join(", ")
        ))
    }

    /// `dv_unknown(i) = Σ_j ∂unknown_i/∂known_j · dv_known(j)`: every reference is checked
    /// (unknowns: Real outputs or calculated parameters; knowns: Real inputs) before any seed
    /// is read or any result written.
    pub fn directional_derivative_with(
        &mut self,
        n_unknown: usize,
        unknown: impl Fn(usize) -> u32,
        n_known: usize,
        known: impl Fn(usize) -> u32,
        dv_known: impl Fn(usize) -> f64,
        mut write: impl FnMut(usize, f64),
    ) -> Result<(), CallError> {
        for i in 0..n_unknown {
            let v = self.lookup(unknown(i), Access::Real)?;
            if !matches!(
                v.causality,
                Causality::Output | Causality::CalculatedParameter
            ) {
                return Err(format!(
                    "unknown `{}` has causality {}: directional derivatives are of outputs and \
                     calculated parameters",
                    v.name,
                    v.causality.name()
                ));
            }
        }
        self.check_all_tyres_on()?;
        for j in 0..n_known {
            let v = self.lookup(known(j), Access::Real)?;
            if v.causality != Causality::Input {
                return Err(format!(
                    "known `{}` has causality {}: directional derivatives are with respect to \
                     inputs (no parameter is tunable)",
                    v.name,
                    v.causality.name()
                ));
            }
        }
        for j in 0..n_known {
            let seed = dv_known(j);
            if !seed.is_finite() {
                return Err(format!("dvKnown[{j}] = {seed} is not finite"));
            }
        }
        let model = self.model()?;
        let d = &model.space.d;
        for i in 0..n_unknown {
            let value = match self.lookup(unknown(i), Access::Real)?.source {
                Source::Output(r) => {
                    let mut sum = 0.0;
                    for j in 0..n_known {
                        if let Source::Input(c) = self.lookup(known(j), Access::Real)?.source {
                            sum += d[(r, c)] * dv_known(j);
                        }
                    }
                    sum
                }
                // calculated parameters depend on parameters only
                _ => 0.0,
            };
            write(i, value);
        }
        Ok(())
    }

    /// fmi2GetRealOutputDerivatives: `order(k)` ∈ {1, 2} time derivative of output `vr(k)` at
    /// the current communication point, written to `write(k, value)`.
    pub fn output_derivatives_with(
        &mut self,
        n: usize,
        vr: impl Fn(usize) -> u32,
        order: impl Fn(usize) -> i32,
        mut write: impl FnMut(usize, f64),
    ) -> Result<(), CallError> {
        for k in 0..n {
            let v = self.lookup(vr(k), Access::Real)?;
            if !matches!(v.source, Source::Output(_)) {
                return Err(format!(
                    "variable `{}` is not an output: it has no output derivative",
                    v.name
                ));
            }
        }
        for k in 0..n {
            let o = order(k);
            if !(1..=MAX_OUTPUT_DERIVATIVE_ORDER).contains(&o) {
                return Err(format!(
                    "derivative order {o} of output `{}`: orders 1 to \
                     {MAX_OUTPUT_DERIVATIVE_ORDER} are provided",
                    self.lookup(vr(k), Access::Real)?.name
                ));
            }
        }
        let run = self
            .data
            .run
            .as_ref()
            .ok_or("no simulation: output derivatives exist after initialisation")?;
        self.check_all_tyres_on()?;
        let model = run.simulator.model();
        if model.road.is_some() {
            return Err(
                "output derivatives are not provided while the built-in road is on (it is held \
                 linearly between sub-steps, so its acceleration is not defined): feed the road \
                 through z_road_* / v_road_* instead"
                    .into(),
            );
        }
        let ss = &model.space;
        let t = run.simulator.time();
        let x: &State = run.simulator.state();
        let u: Input = self.data.inputs + model.source_inputs(t);
        let (w1, w2) = harmonic_derivatives(&model.sources, t);
        let du: Input = self.data.slopes + model.sources.to_inputs * w1;
        let ddu: Input = model.sources.to_inputs * w2;
        let dx = ss.a * x + ss.b * u;
        let ddx = ss.a * dx + ss.b * du;
        let dy = ss.c * dx + ss.d * du;
        let ddy = ss.c * ddx + ss.d * ddu;
        for k in 0..n {
            let Source::Output(r) = self.lookup(vr(k), Access::Real)?.source else {
                return Err("not an output".into());
            };
            let value = if order(k) == 1 { dy[r] } else { ddy[r] };
            if !value.is_finite() {
                return Err(format!(
                    "derivative of order {} of output `{}` = {value} is not finite",
                    order(k),
                    self.lookup(vr(k), Access::Real)?.name
                ));
            }
            write(k, value);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_derivatives_are_those_of_sine_and_cosine() {
        let s = HarmonicSources {
            engine_omega: 3.0,
            motor_omega: 7.0,
            ..HarmonicSources::none()
        };
        let t = 0.37;
        let h = 1e-6;
        let (d1, d2) = harmonic_derivatives(&s, t);
        let fd1 = (s.state_at(t + h) - s.state_at(t - h)) / (2.0 * h);
        let fd2 = (s.state_at(t + h) - 2.0 * s.state_at(t) + s.state_at(t - h)) / (h * h);
        // central differences: O(h²ω³) ≈ 3e-10 and rounding 1e-16/h² ≈ 1e-4 for the second
        assert!((d1 - fd1).amax() < 1e-8, "{}", (d1 - fd1).amax());
        assert!((d2 - fd2).amax() < 1e-3 * 49.0, "{}", (d2 - fd2).amax());
    }
}
