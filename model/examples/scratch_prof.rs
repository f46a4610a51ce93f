use agrivib_model::state_space::Input;
use agrivib_model::{Model, Parameters, Simulator};
use std::hint::black_box;
use std::sync::Arc;
fn main() {
    let p = Parameters {
        road_grade: 4.0,
        engine_excitation: 1.0,
        motor_excitation: 1.0,
        ..Default::default()
    };
    let model = Arc::new(Model::new(&p).unwrap());
    let mut sim = Simulator::new(model);
    let u = Input::from_element(1e-3);
    let zero = Input::zeros();
    for _ in 0..3_000_000 {
        sim.step(1.0 / 2560.0, black_box(&u), black_box(&zero))
            .unwrap();
    }
    black_box(sim.state());
}
