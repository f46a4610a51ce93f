use agrivib_model::exact::Discretisation;
use agrivib_model::state_space::{Input, INPUT_COUNT, STATE_COUNT};
use agrivib_model::{Model, Parameters, Simulator};
use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;
const H: f64 = 1.0 / 2560.0;
const STEPS: usize = 200_000;
fn t(mut f: impl FnMut()) -> f64 {
    let mut v: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() / STEPS as f64 * 1e9
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[3]
}
#[inline(never)]
fn plain(
    phi: &[[f64; STATE_COUNT]],
    g0: &[[f64; STATE_COUNT]],
    g1: &[[f64; STATE_COUNT]],
    x: &[f64; STATE_COUNT],
    u: &[f64],
    du: &[f64],
) -> [f64; STATE_COUNT] {
    let mut y = [0.0; STATE_COUNT];
    for (m, v) in [(phi, &x[..]), (g0, u), (g1, du)] {
        for (col, &vj) in m.iter().zip(v) {
            for i in 0..STATE_COUNT {
                y[i] += col[i] * vj;
            }
        }
    }
    y
}
fn main() {
    for (name, p) in [
        ("none", Parameters::default()),
        (
            "tones",
            Parameters {
                engine_excitation: 1.0,
                motor_excitation: 1.0,
                ..Default::default()
            },
        ),
        (
            "road",
            Parameters {
                road_grade: 4.0,
                ..Default::default()
            },
        ),
        (
            "road+tones",
            Parameters {
                road_grade: 4.0,
                engine_excitation: 1.0,
                motor_excitation: 1.0,
                ..Default::default()
            },
        ),
    ] {
        let model = Arc::new(Model::new(&p).unwrap());
        let d = Discretisation::new(&model.space.a, &model.space.b, &model.sources, H);
        let cols = |m: &dyn Fn(usize, usize) -> f64, n: usize| -> Vec<[f64; STATE_COUNT]> {
            (0..n).map(|j| std::array::from_fn(|i| m(i, j))).collect()
        };
        let phi = cols(&|i, j| d.phi[(i, j)], STATE_COUNT);
        let g0 = cols(&|i, j| d.gamma0[(i, j)], INPUT_COUNT);
        let g1 = cols(&|i, j| d.gamma1[(i, j)], INPUT_COUNT);
        let u = Input::from_element(1e-3);
        let du = Input::from_element(2e-3);
        let zero = Input::zeros();
        let mut xp = [0.0; STATE_COUNT];
        let mut sim = Simulator::new(model.clone());
        let mut ratios = Vec::new();
        let mut pl = Vec::new();
        let mut st = Vec::new();
        for _ in 0..31 {
            let a = Instant::now();
            for _ in 0..20000 {
                xp = plain(
                    &phi,
                    &g0,
                    &g1,
                    black_box(&xp),
                    black_box(u.as_slice()),
                    black_box(du.as_slice()),
                );
            }
            let a = a.elapsed().as_secs_f64();
            let b = Instant::now();
            for _ in 0..20000 {
                sim.step(H, black_box(&u), black_box(&zero)).unwrap();
            }
            let b = b.elapsed().as_secs_f64();
            ratios.push(b / a);
            pl.push(a / 20000.0 * 1e9);
            st.push(b / 20000.0 * 1e9);
        }
        let med = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (plain_ns, step_ns, ratio) = (med(pl), med(st), med(ratios));
        let w = model.sources.state_at(0.3);
        let mut x = *sim.state();
        let fused_ns = t(|| {
            for _ in 0..STEPS {
                x = d.step_fused(
                    black_box(&x),
                    &w,
                    black_box(u.as_slice()),
                    black_box(du.as_slice()),
                );
            }
        });
        let nal_ns = t(|| {
            for _ in 0..STEPS {
                x = d.step(black_box(&x), &w, black_box(&u), black_box(&du));
            }
        });
        let mut acc = 0.0;
        let sc_ns = t(|| {
            for k in 0..STEPS {
                let (s, c) = agrivib_model::exact::sin_cos(black_box(754.0) * k as f64 * H);
                acc += s + c;
            }
        });
        let road_ns = match &model.road {
            Some(r) => t(|| {
                for k in 0..STEPS {
                    let (q, qd) = r.wheel_inputs(black_box(k as f64 * H));
                    acc += q[3] + qd[2];
                }
            }),
            None => 0.0,
        };
        black_box((xp, x, acc));
        println!("{name:>10}: plain {plain_ns:6.1}  step {step_ns:6.1} ({ratio:.2}x, {:.2})  fused kernel {fused_ns:6.1}  nalgebra step {nal_ns:6.1}  one sin_cos {sc_ns:5.1}  road {road_ns:5.1}", step_ns / plain_ns);
    }
}
