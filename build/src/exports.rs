//! The functions the FMU library must export, and nothing else: the packager checks every
//! name through the driver before it packages the library, and the tests check the library's
//! dynamic symbol table against the same lists. The lists are the driver's function tables,
//! so that every name is written once; when the FMU gains an interface, its table is added
//! here and to [`REQUIRED`].

use de_actuator_driver::fmi2::{CoSimulation, Common, ModelExchange};
use std::collections::BTreeSet;

/// The common functions of the FMI 2.0 headers (the driver's table).
pub const FMI2_COMMON: &[&str] = Common::SYMBOLS;

/// The Co-Simulation functions of the FMI 2.0 headers (the driver's table).
pub const FMI2_CS: &[&str] = CoSimulation::SYMBOLS;

/// The Model Exchange functions of the FMI 2.0 headers (the FMU implements both interfaces).
pub const FMI2_ME: &[&str] = ModelExchange::SYMBOLS;

/// Every list of functions the library implements; the library exports exactly their union.
pub const REQUIRED: &[&[&str]] = &[FMI2_COMMON, FMI2_CS, FMI2_ME];

/// The exported names, in order.
pub fn required() -> impl Iterator<Item = &'static str> {
    REQUIRED.iter().flat_map(|l| l.iter().copied())
}

/// Every function a platform library of the FMU exports: the FMI 2.0 ones ([`required`]) and
/// the FMI 3.0 ones (the driver's table), in order.
pub fn all() -> Vec<&'static str> {
    required()
        .chain(de_actuator_driver::fmi3::FUNCTIONS.iter().copied())
        .collect()
}

/// Compares the exported names `got` of a library with the names it must export, `want`; the
/// error names `what` (`"DLL's export table"`, ...) and lists the missing names and the others.
pub fn compare(what: &str, got: &BTreeSet<String>, want: &BTreeSet<String>) -> Result<(), String> {
    let missing: Vec<&String> = want.difference(got).collect();
    let extra: Vec<&String> = got.difference(want).collect();
    if missing.is_empty() && extra.is_empty() {
        return Ok(());
    }
    Err(format!(
        "the {what} differs from the FMI functions of the interface: missing {missing:?}, not FMI {extra:?}"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(names: &[&str]) -> BTreeSet<String> {
        names.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn compare_names_the_missing_and_the_extra_names() {
        compare("x", &set(&["a", "b"]), &set(&["b", "a"])).unwrap();
        let e = compare("DLL's export table", &set(&["a", "c"]), &set(&["a", "b"])).unwrap_err();
        assert_eq!(
            e,
            "the DLL's export table differs from the FMI functions of the interface: missing [\"b\"], not FMI [\"c\"]"
        );
    }

    #[test]
    fn all_is_the_fmi2_and_the_fmi3_functions_once_each() {
        let names = all();
        assert!(names.contains(&"fmi2DoStep") && names.contains(&"fmi3DoStep"));
        assert_eq!(names.iter().collect::<BTreeSet<_>>().len(), names.len());
        assert_eq!(
            names.len(),
            required().count() + de_actuator_driver::fmi3::FUNCTIONS.len()
        );
    }
}
