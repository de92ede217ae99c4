//! The variables as the FMI 3.0 face declares them, derived from the one variable table
//! ([`crate::variables::VARIABLES`]): each scalar of the table, except that the elements
//! `name[i,j]` of a matrix become one array variable `name` with its dimensions (today
//! `controller.L`, 4x2, row-major: element (i, j) is the table's `controller.L[i,j]`); plus the
//! independent variable `time` and the event indicators, which FMI 3.0 declares as variables.
//!
//! | FMI 3.0 variable | value reference | FMI 2.0 variables |
//! |---|---|---|
//! | `time` | 0 | (implicit in FMI 2.0) |
//! | `controller.L` (`Float64[4,2]`) | 320 | `controller.L[1,1]` .. `controller.L[4,2]`, 320 .. 327, row-major |
//! | `stroke.margin_upper`, `stroke.margin_lower` | 540, 541 | (event indicators 1 and 2) |
//! | every other variable | its FMI 2.0 value reference | the variable of the same name |

use crate::sim::N_EVENT_INDICATORS;
use crate::variables::{Kind, Var, VARIABLES};
use std::sync::OnceLock;

/// Value reference of `time`.
pub const TIME_VR: u32 = 0;
/// Value reference of the first event indicator.
pub const INDICATOR_FIRST: u32 = 540;

/// The names and descriptions of the event indicators, in the order of
/// fmi3GetEventIndicators.
pub const INDICATORS: [(&str, &str); N_EVENT_INDICATORS] = [
    (
        "stroke.margin_upper",
        "event indicator d - delta: crosses 0 where the output leaves the stroke at +d",
    ),
    (
        "stroke.margin_lower",
        "event indicator d + delta: crosses 0 where the output leaves the stroke at -d",
    ),
];

/// The FMI 3.0 types of this FMU's variables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type3 {
    Float64,
    Int32,
    /// Enumerations are read and written as Int64 in FMI 3.0.
    Int64,
    Boolean,
    String,
}

impl Type3 {
    pub fn of(kind: &Kind) -> Type3 {
        match kind {
            Kind::Real { .. } => Type3::Float64,
            Kind::Integer { .. } => Type3::Int32,
            Kind::Enumeration { .. } => Type3::Int64,
            Kind::Boolean { .. } => Type3::Boolean,
            Kind::String { .. } => Type3::String,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Type3::Float64 => "Float64",
            Type3::Int32 => "Int32",
            Type3::Int64 => "Int64 (Enumeration)",
            Type3::Boolean => "Boolean",
            Type3::String => "String",
        }
    }
}

/// One FMI 3.0 variable.
#[derive(Clone, Copy, Debug)]
pub enum Var3 {
    /// A scalar of the table.
    Scalar(&'static Var),
    /// An array of table scalars, row-major, with its dimensions.
    Array {
        name: &'static str,
        elements: &'static [Var],
        dims: [usize; 2],
    },
    Time,
    /// Event indicator k.
    Indicator(usize),
}

impl Var3 {
    pub fn vr(&self) -> u32 {
        match self {
            Var3::Scalar(v) => v.vr,
            Var3::Array { elements, .. } => elements[0].vr,
            Var3::Time => TIME_VR,
            Var3::Indicator(k) => INDICATOR_FIRST + *k as u32,
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            Var3::Scalar(v) => v.name,
            Var3::Array { name, .. } => name,
            Var3::Time => "time",
            Var3::Indicator(k) => INDICATORS[*k].0,
        }
    }
    pub fn ty(&self) -> Type3 {
        match self {
            Var3::Scalar(v) => Type3::of(&v.kind),
            _ => Type3::Float64,
        }
    }
    /// The number of values the variable holds.
    pub fn len(&self) -> usize {
        match self {
            Var3::Array { elements, .. } => elements.len(),
            _ => 1,
        }
    }
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// "controller.L[2,1]" -> ("controller.L", 2, 1).
fn matrix_element(name: &str) -> Option<(&str, usize, usize)> {
    let (base, rest) = name.split_once('[')?;
    let (i, j) = rest.strip_suffix(']')?.split_once(',')?;
    Some((base, i.parse().ok()?, j.parse().ok()?))
}

fn build() -> Vec<Var3> {
    let mut out = vec![Var3::Time];
    let mut k = 0;
    while k < VARIABLES.len() {
        let v = &VARIABLES[k];
        match matrix_element(v.name) {
            Some((base, 1, 1)) => {
                // The run of consecutive elements of this matrix.
                let n = VARIABLES[k..]
                    .iter()
                    .take_while(|w| matrix_element(w.name).is_some_and(|(b, _, _)| b == base))
                    .count();
                let elements = &VARIABLES[k..k + n];
                let (_, rows, cols) = matrix_element(elements[n - 1].name).unwrap_or((base, n, 1));
                out.push(Var3::Array {
                    name: base,
                    elements,
                    dims: [rows, cols],
                });
                k += n;
            }
            _ => {
                out.push(Var3::Scalar(v));
                k += 1;
            }
        }
    }
    out.extend((0..N_EVENT_INDICATORS).map(Var3::Indicator));
    out
}

/// The FMI 3.0 variables, in the order of the modelDescription.
pub fn all() -> &'static [Var3] {
    static ALL: OnceLock<Vec<Var3>> = OnceLock::new();
    ALL.get_or_init(build)
}

/// The FMI 3.0 variable of a value reference; None for value references it does not declare
/// (among them the elements 321..327 of `controller.L`, which FMI 3.0 reaches through 320).
pub fn by_vr(vr: u32) -> Option<&'static Var3> {
    static INDEX: OnceLock<Vec<u16>> = OnceLock::new();
    let index = INDEX.get_or_init(|| {
        let vars = all();
        let limit = vars.iter().map(|v| v.vr()).max().unwrap_or(0) as usize + 1;
        let mut ix = vec![u16::MAX; limit];
        for (i, v) in vars.iter().enumerate() {
            ix[v.vr() as usize] = i as u16;
        }
        ix
    });
    let i = *index.get(vr as usize)?;
    (i != u16::MAX).then(|| &all()[i as usize])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kalman_gain_is_one_row_major_array() {
        let l = by_vr(320).expect("controller.L");
        let Var3::Array {
            name,
            elements,
            dims,
        } = l
        else {
            panic!("controller.L is not an array");
        };
        assert_eq!((*name, *dims), ("controller.L", [4, 2]));
        for (k, e) in elements.iter().enumerate() {
            assert_eq!(e.name, format!("controller.L[{},{}]", k / 2 + 1, k % 2 + 1));
            assert_eq!(e.vr, 320 + k as u32);
        }
        for vr in 321..328 {
            assert!(by_vr(vr).is_none(), "{vr}");
        }
    }

    #[test]
    fn value_references_are_unique_and_every_table_variable_is_reachable() {
        let mut seen = std::collections::BTreeSet::new();
        for v in all() {
            assert!(seen.insert(v.vr()), "{}", v.name());
            assert_eq!(by_vr(v.vr()).map(|w| w.name()), Some(v.name()));
        }
        let covered: usize = all()
            .iter()
            .filter(|v| matches!(v, Var3::Scalar(_) | Var3::Array { .. }))
            .map(|v| v.len())
            .sum();
        assert_eq!(covered, VARIABLES.len());
    }
}
