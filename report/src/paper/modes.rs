//! The modes of the default vehicle.

use super::format::*;
use super::Output;
use crate::ReportError;
use agrivib_model::response::{damped_modes, natural_frequencies};
use agrivib_model::vehicle::DOFS;
use agrivib_model::{Parameters, StateSpace, Vehicle};

/// Share of each DOF in a mode's kinetic energy, `v_j (M v)_j / vᵀ M v`, of the undamped modes.
fn mode_shapes(v: &Vehicle) -> Vec<(f64, Vec<(usize, f64)>)> {
    let l = v.mass.cholesky().expect("M positive definite").l();
    let l_inv = l.try_inverse().expect("L invertible");
    let reduced = l_inv * v.stiffness * l_inv.transpose();
    let reduced = (reduced + reduced.transpose()) * 0.5;
    let eigen = reduced.symmetric_eigen();
    let mut modes: Vec<(f64, Vec<(usize, f64)>)> = (0..eigen.eigenvalues.len())
        .map(|i| {
            let f = eigen.eigenvalues[i].max(0.0).sqrt() / (2.0 * std::f64::consts::PI);
            let shape = l_inv.transpose() * eigen.eigenvectors.column(i);
            let momentum = v.mass * shape;
            let energy: f64 = shape.dot(&momentum);
            let mut shares: Vec<(usize, f64)> = (0..shape.len())
                .map(|j| (j, shape[j] * momentum[j] / energy))
                .collect();
            shares.sort_by(|a, b| b.1.total_cmp(&a.1));
            (f, shares)
        })
        .collect();
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    modes
}

pub(super) fn modes_section(out: &mut Output) -> Result<(), ReportError> {
    let p = Parameters::default();
    let v = Vehicle::new(&p)?;
    let f = natural_frequencies(&v);
    let space = StateSpace::new(&p)?;
    let damped = damped_modes(&space);
    let shapes = mode_shapes(&v);
    out.heading("Modes of the default vehicle");
    out.text(
        "The paper gives no parameters and no modes. Ours, from the defaults of docs/model.md: \
         undamped (K v = ω² M v) with the DOFs that hold most of each mode's kinetic energy, \
         and the damped modes (eigenvalues of A). docs/model.md lists the same undamped frequencies \
         and a test holds them. The cab sits on the centre line, so of the body modes it feels \
         bounce and pitch (modes 1 and 4), not the frames' roll (modes 2 and 3); the paper's cab \
         PSD peaks (1.75 Hz measured, 1.98 Hz simulated, about 2 Hz in Fig. 8) are near our \
         mode 1.",
    );
    let mut rows = Vec::new();
    for (i, (fi, shares)) in shapes.iter().enumerate() {
        let main: Vec<String> = shares
            .iter()
            .filter(|(_, s)| *s >= 0.1)
            .take(3)
            .map(|(j, s)| format!("`{}` {} %", DOFS[*j].0, num_digits(100.0 * s, 2)))
            .collect();
        rows.push([format!("{}", i + 1), num(f[i]), main.join(", ")]);
        debug_assert!((fi - f[i]).abs() < 1e-6 * f[i]);
    }
    out.table(&["mode", "undamped, Hz", "kinetic energy (≥ 10 %)"], &rows);
    let rows: Vec<[String; 4]> = damped
        .iter()
        .enumerate()
        .map(|(i, m)| {
            [
                format!("{}", i + 1),
                num(m.natural_frequency_hz),
                num(m.damped_frequency_hz),
                num_digits(m.damping_ratio, 3),
            ]
        })
        .collect();
    out.table(
        &["damped mode", "|λ|/2π, Hz", "damped, Hz", "damping ratio"],
        &rows,
    );
    out.summary(
        "Modes",
        "—",
        &format!(
            "the paper gives none; ours: bounce with pitch at {} Hz (damped {} Hz, ζ {}), the cab's PSD peak; the paper's peaks are at 1.75–2 Hz",
            num(f[0]),
            num(damped[0].damped_frequency_hz),
            num_digits(damped[0].damping_ratio, 2)
        ),
    );
    Ok(())
}
