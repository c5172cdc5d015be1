//! The units that appear at the FMUs' interfaces.
//!
//! Inside, every model works in SI. A variable's value at the FMI interface is in its
//! declared unit; `si = value * factor`. The exponents are those of the SI base units
//! (kg, m, s, A, K, mol, cd, rad) as `<BaseUnit>` in the modelDescription wants them.

/// One unit definition: its name, its base-unit exponents and its factor to SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub name: &'static str,
    pub factor: f64,
    /// Exponents of kg, m, s, A, K, mol, cd, rad.
    pub base: [i8; 8],
}

/// Names of the base units in the order of [`Unit::base`].
pub const BASE_UNIT_NAMES: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];

const fn unit(name: &'static str, factor: f64, base: [i8; 8]) -> Unit {
    Unit { name, factor, base }
}

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

pub const ONE: Unit = unit("1", 1.0, [0; 8]);
pub const BAR: Unit = unit("bar", 1e5, [1, -1, -2, 0, 0, 0, 0, 0]);
pub const PA: Unit = unit("Pa", 1.0, [1, -1, -2, 0, 0, 0, 0, 0]);
pub const RPM: Unit = unit("rpm", TWO_PI / 60.0, [0, 0, -1, 0, 0, 0, 0, 1]);
pub const RAD_PER_S: Unit = unit("rad/s", 1.0, [0, 0, -1, 0, 0, 0, 0, 1]);
/// Frequencies are kept as angular frequencies inside: 1 Hz = 2π rad/s.
pub const HZ: Unit = unit("Hz", TWO_PI, [0, 0, -1, 0, 0, 0, 0, 1]);
pub const S: Unit = unit("s", 1.0, [0, 0, 1, 0, 0, 0, 0, 0]);
pub const M: Unit = unit("m", 1.0, [0, 1, 0, 0, 0, 0, 0, 0]);
pub const M2: Unit = unit("m2", 1.0, [0, 2, 0, 0, 0, 0, 0, 0]);
pub const M3: Unit = unit("m3", 1.0, [0, 3, 0, 0, 0, 0, 0, 0]);
/// Pump displacement per revolution.
pub const CM3: Unit = unit("cm3", 1e-6, [0, 3, 0, 0, 0, 0, 0, 0]);
pub const M_PER_S: Unit = unit("m/s", 1.0, [0, 1, -1, 0, 0, 0, 0, 0]);
pub const M_PER_S2: Unit = unit("m/s2", 1.0, [0, 1, -2, 0, 0, 0, 0, 0]);
pub const L_PER_MIN: Unit = unit("L/min", 1e-3 / 60.0, [0, 3, -1, 0, 0, 0, 0, 0]);
pub const M3_PER_S_PA: Unit = unit("m3/(s.Pa)", 1.0, [-1, 4, 1, 0, 0, 0, 0, 0]);
pub const KG: Unit = unit("kg", 1.0, [1, 0, 0, 0, 0, 0, 0, 0]);
pub const KG_M2: Unit = unit("kg.m2", 1.0, [1, 2, 0, 0, 0, 0, 0, 0]);
pub const N: Unit = unit("N", 1.0, [1, 1, -2, 0, 0, 0, 0, 0]);
pub const N_PER_M: Unit = unit("N/m", 1.0, [1, 0, -2, 0, 0, 0, 0, 0]);
pub const N_S_PER_M: Unit = unit("N.s/m", 1.0, [1, 0, -1, 0, 0, 0, 0, 0]);
pub const N_M: Unit = unit("N.m", 1.0, [1, 2, -2, 0, 0, 0, 0, 0]);
pub const N_M_S_PER_RAD: Unit = unit("N.m.s/rad", 1.0, [1, 2, -1, 0, 0, 0, 0, -1]);
pub const W: Unit = unit("W", 1.0, [1, 2, -3, 0, 0, 0, 0, 0]);
pub const J: Unit = unit("J", 1.0, [1, 2, -2, 0, 0, 0, 0, 0]);
pub const A: Unit = unit("A", 1.0, [0, 0, 0, 1, 0, 0, 0, 0]);
pub const V: Unit = unit("V", 1.0, [1, 2, -3, -1, 0, 0, 0, 0]);
pub const OHM: Unit = unit("Ohm", 1.0, [1, 2, -3, -2, 0, 0, 0, 0]);
pub const H: Unit = unit("H", 1.0, [1, 2, -2, -2, 0, 0, 0, 0]);
pub const WB: Unit = unit("Wb", 1.0, [1, 2, -2, -1, 0, 0, 0, 0]);
pub const BAR_PER_S: Unit = unit("bar/s", 1e5, [1, -1, -3, 0, 0, 0, 0, 0]);
pub const RPM_PER_BAR: Unit = unit("rpm/bar", TWO_PI / 60.0 / 1e5, [-1, 1, 1, 0, 0, 0, 0, 1]);
pub const RPM_PER_BAR_S: Unit = unit("rpm/(bar.s)", TWO_PI / 60.0 / 1e5, [-1, 1, 0, 0, 0, 0, 0, 1]);
pub const RPM_S_PER_BAR: Unit = unit("rpm.s/bar", TWO_PI / 60.0 / 1e5, [-1, 1, 2, 0, 0, 0, 0, 1]);
