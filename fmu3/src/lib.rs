//! The FMI 3.0 co-simulation FMU `AgriVehicle11Dof` as a shared library: everything is in
//! `agrivib-fmu` (the variable table, the instance and its state machine, the derivatives, the
//! serialization, and the `fmi3*` entry points of its `fmi3` feature); this crate only makes
//! the cdylib that exports them, without the `fmi2*` ones. `fmu/README.md` says which FMU to
//! pick and what differs.

// Linked for its exported `fmi3*` functions (an unused dependency would not be linked).
pub use agrivib_fmu;
