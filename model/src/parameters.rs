//! The parameter set: every name, unit, default and rule of the model's table (`docs/model.md`, "Parameters").
//!
//! This table is the single source of truth: the FMU's variable list and modelDescription, the
//! server's `/v1/model`, scenario overrides and the docs all read [`PARAMETER_TABLE`].
//! Every value is stored as `f64` (integers, Booleans and the grade enumeration included), so a
//! parameter can be read and written by name with one code path.
//!
//! # Ranges
//!
//! Besides its rule (> 0, ≥ 0, a whole number, ...), every parameter has a physical range
//! `[min, max]` (inclusive, in its unit), so that a typing mistake or a hostile value (a mass of
//! 5e-324 kg, a speed of 1e6 m/s) is refused by name instead of producing a model that takes
//! hours to step or overflows. The ranges are wide: they admit every real vehicle of the class
//! and every preset, and refuse only values no ride model of it would use.
//!
//! | parameters | range | why |
//! |---|---|---|
//! | `M0` | 1 kg ..= 1e6 kg | the sprung mass of a 1000 t machine at most |
//! | `M1`..`M6`, `Me` | 1 kg ..= 1e5 kg | wheels and engines of 100 t at most |
//! | inertias `I1`, `I2`, `I3`, `I_beam`, `Ie1`, `Ie2` | 0.01 ..= 1e7 kg m² | |
//! | stiffnesses `K1`, `K2`, `K7`..`K12`, `Ke` | 10 ..= 1e10 N/m | |
//! | dampings `C1`, `C2`, `C7`..`C12`, `Ce` | 0 ..= 1e8 N s/m | |
//! | lengths `L1`..`L9`, `Lf`, `Lr`, `L_hitch` | 0.01 m ..= 100 m | |
//! | `speed` | 0 ..= [`MAX_SPEED`] = 60 m/s (216 km/h) | the server allows 100 km/h |
//! | `road_n_min`, `road_n_max` | 1e-4 ..= 16 1/m | 16 1/m is the road grid's Nyquist frequency |
//! | block heights | -1 m ..= 1 m | |
//! | block positions | -1e5 m ..= 1e5 m | |
//! | block lengths | 0 ..= 1000 m | |
//! | `block_edge` | 1 mm ..= 100 m | a step is cut into sub-steps of an eighth of it |
//! | `engine_speed` | 0 ..= 20000 rpm | |
//! | `engine_order` | 0.01 ..= 100 | |
//! | `engine_cylinders` | 1 ..= 64 | |
//! | `engine_strokes` | 1 ..= 8 | |
//! | `motor_speed` | 0 ..= 50000 rpm | |
//! | `motor_pole_pairs` | 1 ..= 100 | |
//! | `engine_force`, `motor_force` | 0 ..= 1e7 N | |
//! | phases | -100 rad ..= 100 rad ([`MAX_PHASE`]) | |
//! | `road_grade`, `road_seed`, flags | their codes | |
//! | `gravity` | 0 ..= 100 m/s² | 0 leaves every static load 0; 100 is ten times the Earth's |
//! | `tyre_contact_length` | 0 ..= 5 m | agricultural tyres: 0.3–0.5 m |
//! | `tyre_contact` | 0 (linear) or 1 (unilateral) | see [`crate::contact`] |

use std::fmt;

/// How a parameter is typed at the boundaries (FMI type, JSON type).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum ParameterKind {
    Real,
    Integer,
    Boolean,
    /// The road grade: none = 0, A = 1 … H = 8.
    RoadGrade,
}

/// The rule a single value must obey (rules between parameters are in [`Parameters::validate`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Rule {
    /// finite and > 0 (masses, inertias, lengths, stiffnesses)
    Positive,
    /// finite and ≥ 0 (dampings, force amplitudes, speeds of rotation, block tops)
    NonNegative,
    /// any finite value (phases, block positions and heights)
    Finite,
    /// a whole number ≥ 1 (cylinders, strokes, pole pairs)
    Count,
    /// a whole number in 0 ..= `MAX_SEED`
    Seed,
    /// 0 or 1
    Flag,
    /// a whole number in 0 ..= 8
    Grade,
    /// 0 (linear) or 1 (unilateral): `tyre_contact`
    TyreContact,
}

/// The largest road seed: the FMI `Integer` type is a 32-bit signed integer.
pub const MAX_SEED: f64 = 2_147_483_647.0;
/// The highest vehicle speed, m/s (216 km/h: far above any agricultural vehicle; the cost of
/// a step on the built-in road grows with the speed, see `simulation::substep_count`).
pub const MAX_SPEED: f64 = 60.0;
/// The largest phase magnitude, rad (16 turns: a larger one is a unit mistake).
pub const MAX_PHASE: f64 = 100.0;

/// One row of the parameter table.
#[derive(Debug, Clone, Copy, serde::Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ParameterInfo {
    pub name: &'static str,
    pub kind: ParameterKind,
    /// SI unit (or `rpm`, `1/m`), empty when dimensionless.
    pub unit: &'static str,
    /// The unit users read the value in, where it differs from `unit`.
    pub display_unit: Option<&'static str>,
    pub default: f64,
    /// Smallest accepted value (inclusive), in `unit`: see [the ranges](self#ranges).
    pub min: f64,
    /// Largest accepted value (inclusive), in `unit`.
    pub max: f64,
    pub rule: Rule,
    pub description: &'static str,
}

/// A parameter that breaks its rule; the message names the parameter and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter `{name}` = {value}: {reason}")]
pub struct ParameterError {
    pub name: String,
    pub value: f64,
    pub reason: String,
}

impl ParameterError {
    pub fn new(name: &str, value: f64, reason: impl Into<String>) -> Self {
        ParameterError {
            name: name.to_string(),
            value,
            reason: reason.into(),
        }
    }
}

macro_rules! parameters {
    ($( $field:ident : $kind:ident, $unit:expr, $display:expr, $default:expr, [$min:expr, $max:expr], $rule:ident, $desc:expr; )*) => {
        /// Every parameter of the model, in SI units (speeds of rotation in rpm).
        #[allow(non_snake_case)]
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct Parameters {
            $( #[doc = $desc] pub $field: f64, )*
        }

        /// The parameter table, in the order of the spec.
        pub const PARAMETER_TABLE: &[ParameterInfo] = &[
            $( ParameterInfo {
                name: stringify!($field),
                kind: ParameterKind::$kind,
                unit: $unit,
                display_unit: $display,
                default: $default,
                min: $min,
                max: $max,
                rule: Rule::$rule,
                description: $desc,
            }, )*
        ];

        impl Default for Parameters {
            fn default() -> Self {
                Parameters { $( $field: $default, )* }
            }
        }

        impl Parameters {
            /// The value of the parameter at `index` in [`PARAMETER_TABLE`].
            pub fn get_index(&self, index: usize) -> f64 {
                let values = [$( self.$field, )*];
                values[index]
            }

            /// Sets the parameter at `index` in [`PARAMETER_TABLE`] without checking it.
            pub fn set_index(&mut self, index: usize, value: f64) {
                let fields = [$( &mut self.$field, )*];
                *fields.into_iter().nth(index).expect("parameter index in range") = value;
            }
        }
    };
}

const M: &str = "m";
const KG: &str = "kg";
const KGM2: &str = "kg.m2";
const N_PER_M: &str = "N/m";
const NS_PER_M: &str = "N.s/m";
const RAD: &str = "rad";
const DEG: Option<&str> = Some("deg");

parameters! {
    M0: Real, KG, None, 11000.0, [1.0, 1e6], Positive, "sprung mass of both frames (no engine, no wheels, no beams)";
    I1: Real, KGM2, None, 40000.0, [0.01, 1e7], Positive, "pitch inertia of the sprung mass about G";
    I2: Real, KGM2, None, 3500.0, [0.01, 1e7], Positive, "roll inertia of the front frame";
    I3: Real, KGM2, None, 6000.0, [0.01, 1e7], Positive, "roll inertia of the rear frame";
    M1: Real, KG, None, 550.0, [1.0, 1e5], Positive, "mass of wheel 1 (front left) with its in-wheel motor";
    M2: Real, KG, None, 550.0, [1.0, 1e5], Positive, "mass of wheel 2 (front right) with its in-wheel motor";
    M3: Real, KG, None, 550.0, [1.0, 1e5], Positive, "mass of wheel 3 (middle left) with its in-wheel motor";
    M4: Real, KG, None, 550.0, [1.0, 1e5], Positive, "mass of wheel 4 (middle right) with its in-wheel motor";
    M5: Real, KG, None, 550.0, [1.0, 1e5], Positive, "mass of wheel 5 (rear left) with its in-wheel motor";
    M6: Real, KG, None, 550.0, [1.0, 1e5], Positive, "mass of wheel 6 (rear right) with its in-wheel motor";
    I_beam: Real, KGM2, None, 50.0, [0.01, 1e7], Positive, "inertia of one balance beam about its pivot, wheels excluded";
    Me: Real, KG, None, 800.0, [1.0, 1e5], Positive, "engine mass";
    Ie1: Real, KGM2, None, 120.0, [0.01, 1e7], Positive, "engine pitch inertia (about its lateral axis)";
    Ie2: Real, KGM2, None, 50.0, [0.01, 1e7], Positive, "engine roll inertia (about its longitudinal axis)";
    K1: Real, N_PER_M, None, 400e3, [10.0, 1e10], Positive, "front-left hydro-pneumatic spring, linearised";
    K2: Real, N_PER_M, None, 400e3, [10.0, 1e10], Positive, "front-right hydro-pneumatic spring, linearised";
    C1: Real, NS_PER_M, None, 30e3, [0.0, 1e8], NonNegative, "front-left hydro-pneumatic damping";
    C2: Real, NS_PER_M, None, 30e3, [0.0, 1e8], NonNegative, "front-right hydro-pneumatic damping";
    K7: Real, N_PER_M, None, 1.0e6, [10.0, 1e10], Positive, "tyre stiffness, wheel 1 (front left)";
    K8: Real, N_PER_M, None, 1.0e6, [10.0, 1e10], Positive, "tyre stiffness, wheel 2 (front right)";
    K9: Real, N_PER_M, None, 1.0e6, [10.0, 1e10], Positive, "tyre stiffness, wheel 3 (middle left)";
    K10: Real, N_PER_M, None, 1.0e6, [10.0, 1e10], Positive, "tyre stiffness, wheel 4 (middle right)";
    K11: Real, N_PER_M, None, 1.0e6, [10.0, 1e10], Positive, "tyre stiffness, wheel 5 (rear left)";
    K12: Real, N_PER_M, None, 1.0e6, [10.0, 1e10], Positive, "tyre stiffness, wheel 6 (rear right)";
    C7: Real, NS_PER_M, None, 8e3, [0.0, 1e8], NonNegative, "tyre damping, wheel 1 (front left)";
    C8: Real, NS_PER_M, None, 8e3, [0.0, 1e8], NonNegative, "tyre damping, wheel 2 (front right)";
    C9: Real, NS_PER_M, None, 8e3, [0.0, 1e8], NonNegative, "tyre damping, wheel 3 (middle left)";
    C10: Real, NS_PER_M, None, 8e3, [0.0, 1e8], NonNegative, "tyre damping, wheel 4 (middle right)";
    C11: Real, NS_PER_M, None, 8e3, [0.0, 1e8], NonNegative, "tyre damping, wheel 5 (rear left)";
    C12: Real, NS_PER_M, None, 8e3, [0.0, 1e8], NonNegative, "tyre damping, wheel 6 (rear right)";
    Ke: Real, N_PER_M, None, 500e3, [10.0, 1e10], Positive, "stiffness of each engine mount";
    Ce: Real, NS_PER_M, None, 1.2e3, [0.0, 1e8], NonNegative, "damping of each engine mount";
    L1: Real, M, None, 2.0, [0.01, 100.0], Positive, "front axle ahead of G";
    L2: Real, M, None, 1.5, [0.01, 100.0], Positive, "middle axle behind G";
    L3: Real, M, None, 1.5, [0.01, 100.0], Positive, "middle to rear axle";
    L4: Real, M, None, 2.0, [0.01, 100.0], Positive, "front track width";
    L5: Real, M, None, 2.0, [0.01, 100.0], Positive, "rear track width";
    L6: Real, M, None, 1.2, [0.01, 100.0], Positive, "cab ahead of G";
    L8: Real, M, None, 0.4, [0.01, 100.0], Positive, "engine rear mounts ahead of the cab";
    L9: Real, M, None, 1.0, [0.01, 100.0], Positive, "engine length (rear to front mounts)";
    Lf: Real, M, None, 0.7, [0.01, 100.0], Positive, "lateral spacing of the front engine mounts";
    Lr: Real, M, None, 0.8, [0.01, 100.0], Positive, "lateral spacing of the rear engine mounts";
    speed: Real, "m/s", Some("km/h"), 30.0 / 3.6, [0.0, MAX_SPEED], NonNegative, "vehicle speed u (> 0 while a road or block is on)";
    road_grade: RoadGrade, "", None, 0.0, [0.0, 8.0], Grade, "road grade of ISO 8608 / GB 7031: none = 0, A = 1 … H = 8";
    road_seed: Integer, "", None, 1.0, [0.0, MAX_SEED], Seed, "seed of the road's random phases";
    road_n_min: Real, "1/m", None, 0.011, [1e-4, 16.0], Positive, "lowest spatial frequency of the road";
    road_n_max: Real, "1/m", None, 2.83, [1e-4, 16.0], Positive, "highest spatial frequency of the road";
    block_1_height: Real, M, None, 0.0, [-1.0, 1.0], Finite, "height of block 1";
    block_2_height: Real, M, None, 0.0, [-1.0, 1.0], Finite, "height of block 2";
    block_1_position: Real, M, None, 12.5, [-1e5, 1e5], Finite, "start of block 1, ahead of the front axle at the start time";
    block_2_position: Real, M, None, 22.5, [-1e5, 1e5], Finite, "start of block 2, ahead of the front axle at the start time";
    block_1_length: Real, M, None, 0.3, [0.0, 1000.0], NonNegative, "flat top of block 1";
    block_2_length: Real, M, None, 0.3, [0.0, 1000.0], NonNegative, "flat top of block 2";
    block_edge: Real, M, None, 0.05, [1e-3, 100.0], Positive, "length of each raised-cosine block edge";
    engine_excitation: Boolean, "", None, 0.0, [0.0, 1.0], Flag, "built-in engine force on (paper eq. 1)";
    motor_excitation: Boolean, "", None, 0.0, [0.0, 1.0], Flag, "built-in motor forces on (paper eq. 4)";
    engine_speed: Real, "rpm", None, 1500.0, [0.0, 20000.0], NonNegative, "engine speed n";
    engine_order: Real, "", None, 1.0, [0.01, 100.0], Positive, "excitation order lambda of eq. 1";
    engine_cylinders: Integer, "", None, 6.0, [1.0, 64.0], Count, "cylinder count Z of eq. 1";
    engine_strokes: Integer, "", None, 4.0, [1.0, 8.0], Count, "stroke count tau of eq. 1";
    engine_force: Real, "N", None, 25.3e3, [0.0, 1e7], NonNegative, "engine force amplitude";
    engine_phase: Real, RAD, DEG, 0.0, [-MAX_PHASE, MAX_PHASE], Finite, "engine force phase";
    motor_speed: Real, "rpm", None, 1200.0, [0.0, 50000.0], NonNegative, "drive motor speed";
    motor_pole_pairs: Integer, "", None, 3.0, [1.0, 100.0], Count, "drive motor pole pairs";
    motor_force: Real, "N", None, 15.6e3, [0.0, 1e7], NonNegative, "motor force amplitude, each wheel";
    motor_phase_1: Real, RAD, DEG, 0.0, [-MAX_PHASE, MAX_PHASE], Finite, "phase of motor 1 (front left)";
    motor_phase_2: Real, RAD, DEG, 0.0, [-MAX_PHASE, MAX_PHASE], Finite, "phase of motor 2 (front right)";
    motor_phase_3: Real, RAD, DEG, 0.0, [-MAX_PHASE, MAX_PHASE], Finite, "phase of motor 3 (middle left)";
    motor_phase_4: Real, RAD, DEG, 0.0, [-MAX_PHASE, MAX_PHASE], Finite, "phase of motor 4 (middle right)";
    motor_phase_5: Real, RAD, DEG, 0.0, [-MAX_PHASE, MAX_PHASE], Finite, "phase of motor 5 (rear left)";
    motor_phase_6: Real, RAD, DEG, 0.0, [-MAX_PHASE, MAX_PHASE], Finite, "phase of motor 6 (rear right)";
    // Appended after the paper's parameters, so that no published position (FMU value
    // reference 1000 + index) moves.
    L_hitch: Real, M, None, 0.8, [0.01, 100.0], Positive, "hitch behind the rear axle (coupling port F_hitch)";
    // Validity options (beyond the paper), appended after the coupling port.
    gravity: Real, "m/s2", None, 9.81, [0.0, 100.0], NonNegative, "gravitational acceleration g of the static tyre loads F_static_1..6 (K Y_s = -g M r)";
    tyre_contact_length: Real, M, None, 0.0, [0.0, 5.0], NonNegative, "tyre contact-patch length l: each tyre sees the built-in road and blocks averaged over [s - l/2, s + l/2] (0: point contact)";
    tyre_contact: Integer, "", None, 0.0, [0.0, 1.0], TyreContact, "tyre contact: 0 = linear (the paper's: a tyre may pull on the road), 1 = unilateral (a tyre carries load only while its deflection and its load are positive)";
}

/// Road grade names in the order of their code (index = `road_grade` value).
pub const ROAD_GRADES: [&str; 9] = ["none", "A", "B", "C", "D", "E", "F", "G", "H"];

/// The grade's name for a code 0..=8 (`None` out of range).
pub fn grade_name(code: f64) -> Option<&'static str> {
    if code.fract() == 0.0 && (0.0..=8.0).contains(&code) {
        Some(ROAD_GRADES[code as usize])
    } else {
        None
    }
}

/// The grade's code for a name (`"D"`, `"d"`, `"none"`).
pub fn grade_code(name: &str) -> Option<f64> {
    ROAD_GRADES
        .iter()
        .position(|g| g.eq_ignore_ascii_case(name))
        .map(|i| i as f64)
}

/// The index of a parameter in [`PARAMETER_TABLE`].
pub fn parameter_index(name: &str) -> Option<usize> {
    PARAMETER_TABLE.iter().position(|p| p.name == name)
}

fn check_rule(info: &ParameterInfo, v: f64) -> Result<(), ParameterError> {
    let fail = |reason: &str| Err(ParameterError::new(info.name, v, reason));
    if !v.is_finite() {
        return fail("must be a finite number");
    }
    if !(info.min..=info.max).contains(&v) {
        let unit = if info.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", info.unit)
        };
        return fail(&format!("must be in [{}, {}]{unit}", info.min, info.max));
    }
    let whole = v.fract() == 0.0;
    match info.rule {
        Rule::Positive if v <= 0.0 => fail("must be > 0"),
        Rule::NonNegative if v < 0.0 => fail("must be >= 0"),
        Rule::Count if !(whole && v >= 1.0) => fail("must be a whole number >= 1"),
        Rule::Seed if !(whole && (0.0..=MAX_SEED).contains(&v)) => {
            fail("must be a whole number in 0 ..= 2147483647")
        }
        Rule::Flag if v != 0.0 && v != 1.0 => fail("must be 0 (false) or 1 (true)"),
        Rule::TyreContact if v != 0.0 && v != 1.0 => fail("must be 0 (linear) or 1 (unilateral)"),
        Rule::Grade if grade_name(v).is_none() => {
            fail("must be a grade code 0 (none), 1 (A) ... 8 (H)")
        }
        _ => Ok(()),
    }
}

impl Parameters {
    /// The value of a parameter by name.
    pub fn get(&self, name: &str) -> Option<f64> {
        parameter_index(name).map(|i| self.get_index(i))
    }

    /// Sets a parameter by name, checking its own rule (not the rules between parameters).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParameterError> {
        let index = parameter_index(name)
            .ok_or_else(|| ParameterError::new(name, value, "unknown parameter"))?;
        check_rule(&PARAMETER_TABLE[index], value)?;
        self.set_index(index, value);
        Ok(())
    }

    /// Checks each value's own rule and range (not the rules between values): what a set
    /// checks, for a whole parameter set (a deserialized FMU state, say).
    pub fn validate_each(&self) -> Result<(), ParameterError> {
        for (i, info) in PARAMETER_TABLE.iter().enumerate() {
            check_rule(info, self.get_index(i))?;
        }
        Ok(())
    }

    /// Checks every rule of the spec: each value's own rule, then the rules between values.
    /// Singular M or K is found by the assembly ([`crate::Vehicle::new`]).
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.validate_each()?;
        if self.road_is_on() && self.speed <= 0.0 {
            return Err(ParameterError::new(
                "speed",
                self.speed,
                "must be > 0 while a road or a block is on",
            ));
        }
        if self.road_n_max <= self.road_n_min {
            return Err(ParameterError::new(
                "road_n_max",
                self.road_n_max,
                format!("must be > road_n_min = {}", self.road_n_min),
            ));
        }
        Ok(())
    }

    /// Whether the built-in road (random profile or a block) is on.
    pub fn road_is_on(&self) -> bool {
        self.road_grade != 0.0 || self.block_1_height != 0.0 || self.block_2_height != 0.0
    }

    /// Wheel i's mass (with its motor), i = 1..=6, kg.
    pub fn wheel_mass(&self, i: usize) -> f64 {
        [self.M1, self.M2, self.M3, self.M4, self.M5, self.M6][i - 1]
    }

    /// Tyre stiffness of wheel i = 1..=6 (`K(6+i)`), N/m.
    pub fn tyre_stiffness(&self, i: usize) -> f64 {
        [self.K7, self.K8, self.K9, self.K10, self.K11, self.K12][i - 1]
    }

    /// Tyre damping of wheel i = 1..=6 (`C(6+i)`), N s/m.
    pub fn tyre_damping(&self, i: usize) -> f64 {
        [self.C7, self.C8, self.C9, self.C10, self.C11, self.C12][i - 1]
    }

    /// Phase of motor i = 1..=6, rad.
    pub fn motor_phase(&self, i: usize) -> f64 {
        [
            self.motor_phase_1,
            self.motor_phase_2,
            self.motor_phase_3,
            self.motor_phase_4,
            self.motor_phase_5,
            self.motor_phase_6,
        ][i - 1]
    }

    /// Engine excitation frequency of eq. 1, `n λ Z / (60 τ)`, Hz.
    pub fn engine_frequency(&self) -> f64 {
        self.engine_speed * self.engine_order * self.engine_cylinders / (60.0 * self.engine_strokes)
    }

    /// Motor excitation frequency of eq. 4, `2 n p / 60`, Hz.
    pub fn motor_frequency(&self) -> f64 {
        2.0 * self.motor_speed * self.motor_pole_pairs / 60.0
    }

    /// Distance of wheel i's axle behind the front axle, m (0 for the front wheels).
    pub fn axle_distance(&self, i: usize) -> f64 {
        match i {
            1 | 2 => 0.0,
            3 | 4 => self.L1 + self.L2,
            _ => self.L1 + self.L2 + self.L3,
        }
    }
}

impl fmt::Display for Parameters {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, info) in PARAMETER_TABLE.iter().enumerate() {
            writeln!(f, "{} = {} {}", info.name, self.get_index(i), info.unit)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_give_the_papers_frequencies() {
        let p = Parameters::default();
        p.validate().unwrap();
        for info in PARAMETER_TABLE {
            assert!(
                info.min < info.max && (info.min..=info.max).contains(&info.default),
                "{}: default outside its range",
                info.name
            );
        }
        assert!((p.engine_frequency() - 37.5).abs() < 1e-12);
        assert!((p.motor_frequency() - 120.0).abs() < 1e-12);
    }

    #[test]
    fn table_and_struct_agree() {
        let mut p = Parameters::default();
        for (i, info) in PARAMETER_TABLE.iter().enumerate() {
            assert_eq!(p.get_index(i), info.default, "{}", info.name);
            p.set_index(i, i as f64 + 0.5);
        }
        for i in 0..PARAMETER_TABLE.len() {
            assert_eq!(p.get_index(i), i as f64 + 0.5);
        }
        assert_eq!(p.get("K9"), Some(p.tyre_stiffness(3)));
    }

    #[test]
    fn bad_values_are_named() {
        let mut p = Parameters::default();
        let e = p.set("K1", 0.0).unwrap_err();
        assert_eq!(e.name, "K1");
        assert!(e.to_string().contains("`K1` = 0"), "{e}");
        assert!(p.set("C7", -1.0).is_err());
        assert!(p
            .set("M0", f64::NAN)
            .unwrap_err()
            .to_string()
            .contains("NaN"));
        assert!(p.set("road_grade", 9.0).is_err());
        assert!(p.set("engine_cylinders", 2.5).is_err());
        assert!(p.set("engine_excitation", 0.5).is_err());
        assert!(p.set("no_such", 1.0).is_err());
        // physical ranges
        let e = p.set("M0", 5e-324).unwrap_err();
        assert!(e.to_string().contains("must be in [1, 1000000] kg"), "{e}");
        assert!(p.set("speed", 60.0).is_ok());
        assert!(p.set("speed", 60.000001).is_err());
        assert!(p.set("speed", 1e6).is_err());
        assert!(p.set("motor_phase_3", -101.0).is_err());
        assert!(p.set("engine_cylinders", 65.0).is_err());
        p.road_n_max = 0.001;
        assert_eq!(p.validate().unwrap_err().name, "road_n_max");
    }

    #[test]
    fn grades_round_trip() {
        assert_eq!(grade_code("D"), Some(4.0));
        assert_eq!(grade_code("d"), Some(4.0));
        assert_eq!(grade_name(4.0), Some("D"));
        assert_eq!(grade_name(8.5), None);
    }
}
