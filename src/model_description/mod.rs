//! The one modelDescription writer: modelDescription.xml from a variable table (the plant's or
//! DEController's, each a [`Description`]) in the element style of FMI 2.0 ([`xml2`]) or
//! FMI 3.0 ([`fmi3`]), and the GUID (instantiationToken) derived from it; [`controller`] is
//! DEController's description.

pub mod controller;
pub mod fmi3;

use crate::engine::structure;
use crate::log::LOG_CATEGORIES;
use crate::sim::N_EVENT_INDICATORS;
use crate::variables::{
    Causality, EnumType, Kind, Var, Variability, ENUMERATIONS, UNITS, VARIABLES,
};
use std::fmt::Write;
use std::sync::OnceLock;

pub use crate::variables::MODEL_IDENTIFIER;
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Escapes text for an XML attribute.
pub fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

pub(crate) fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

/// The modelDescription name of a variability.
pub fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// The `initial` attribute, where one is written. The continuous states and their
/// derivatives (locals) are calculated at initialization.
pub(crate) fn initial(v: &Var) -> Option<&'static str> {
    match v.causality {
        Causality::Parameter => Some("exact"),
        Causality::CalculatedParameter | Causality::Output | Causality::Local => Some("calculated"),
        _ => None,
    }
}

/// The state that a derivative variable `der(x)` is the derivative of.
pub(crate) fn derivative_of(v: &Var) -> Option<&'static str> {
    v.name.strip_prefix("der(")?.strip_suffix(')')
}

/// The element style of a modelDescription.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Version {
    /// FMI 2.0: `<ScalarVariable>` with a type element, derivatives by index.
    Fmi2,
    /// FMI 3.0: one element per type, derivatives by value reference, string starts as
    /// child elements.
    Fmi3,
}

/// The type element name, the type attributes (`start` last) and, for an FMI 3.0 String,
/// the start value (a child element there) of variable `v` of table `vars`.
pub(crate) fn type_attributes(
    vars: &[Var],
    v: &Var,
    version: Version,
) -> (&'static str, String, Option<String>) {
    let fmi3 = version == Version::Fmi3;
    let mut s = String::new();
    // Calculated variables carry no start value.
    let calculated = initial(v) == Some("calculated");
    match v.kind {
        Kind::Real {
            start,
            unit,
            display_unit,
            min,
            max,
        } => {
            if !unit.is_empty() {
                let _ = write!(s, " unit=\"{}\"", xml_escape(unit));
            }
            if !display_unit.is_empty() {
                let _ = write!(s, " displayUnit=\"{}\"", xml_escape(display_unit));
            }
            if let Some(x) = min {
                let _ = write!(s, " min=\"{x:?}\"");
            }
            if let Some(x) = max {
                let _ = write!(s, " max=\"{x:?}\"");
            }
            if let Some(x) = start {
                let _ = write!(s, " start=\"{x:?}\"");
            }
            if let Some(state) = derivative_of(v) {
                let _ = match version {
                    Version::Fmi2 => write!(s, " derivative=\"{}\"", index_of_name(vars, state)),
                    Version::Fmi3 => {
                        let vr = vars.iter().find(|x| x.name == state).map_or(0, |x| x.vr);
                        write!(s, " derivative=\"{vr}\"")
                    }
                };
            }
            (if fmi3 { "Float64" } else { "Real" }, s, None)
        }
        Kind::Integer { start, min, max } => {
            if let Some(x) = min {
                let _ = write!(s, " min=\"{x}\"");
            }
            if let Some(x) = max {
                let _ = write!(s, " max=\"{x}\"");
            }
            let _ = write!(s, " start=\"{start}\"");
            (if fmi3 { "Int32" } else { "Integer" }, s, None)
        }
        Kind::Boolean { start } => {
            if !calculated {
                let _ = write!(s, " start=\"{start}\"");
            }
            ("Boolean", s, None)
        }
        Kind::String { start } if fmi3 => ("String", s, Some(xml_escape(start))),
        Kind::String { start } => {
            let _ = write!(s, " start=\"{}\"", xml_escape(start));
            ("String", s, None)
        }
        Kind::Enumeration { ty, start } => {
            let _ = write!(s, " declaredType=\"{ty}\" start=\"{start}\"");
            ("Enumeration", s, None)
        }
    }
}

/// The FMI 2.0 type element of variable `v` of table `vars`.
pub(crate) fn type_element(vars: &[Var], v: &Var) -> String {
    let (el, attrs, _) = type_attributes(vars, v, Version::Fmi2);
    format!("<{el}{attrs}/>")
}

/// What a modelDescription says besides its variables: the model's identity, its interface
/// elements, and the dependencies of its ModelStructure. The plant ([`PLANT`]) and
/// DEController ([`controller::CONTROLLER`]) are two of these; one writer serves both.
pub struct Description {
    pub identifier: &'static str,
    pub description: &'static str,
    pub event_indicators: usize,
    /// The variable table.
    pub variables: &'static [Var],
    /// Writes the FMI 2.0 interface elements (ModelExchange, CoSimulation).
    pub interfaces: fn(&mut String),
    /// The knowns of each output and derivative, by value reference.
    pub dependencies: fn() -> Vec<(u32, Vec<u32>)>,
}

/// The plant, DEActuator.
pub const PLANT: Description = Description {
    identifier: MODEL_IDENTIFIER,
    description: "Agonist-antagonist dielectric-elastomer actuator (two VHB 4905 cone films, Yeoh + QLV, slider-crank bias spring) after Vertechy et al.",
    event_indicators: N_EVENT_INDICATORS,
    variables: VARIABLES,
    interfaces: plant_interfaces,
    dependencies: structure::dependencies,
};

fn plant_interfaces(w: &mut String) {
    let _ = writeln!(
        w,
        "  <ModelExchange modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\" \
         completedIntegratorStepNotNeeded=\"true\" canBeInstantiatedOnlyOncePerProcess=\"false\" \
         canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" \
         providesDirectionalDerivative=\"true\"/>"
    );
    let _ = writeln!(
        w,
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\" \
         canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"true\" maxOutputDerivativeOrder=\"1\" \
         canRunAsynchronuously=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" \
         canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" providesDirectionalDerivative=\"false\"/>"
    );
}

/// UnitDefinitions: the units the variables of `vars` use, the same in both versions.
pub(crate) fn write_units(w: &mut String, vars: &[Var]) {
    let used = |name: &str| {
        vars.iter()
            .any(|v| matches!(v.kind, Kind::Real { unit, .. } if unit == name))
    };
    let _ = writeln!(w, "  <UnitDefinitions>");
    for u in UNITS.iter().filter(|u| used(u.name)) {
        let _ = write!(
            w,
            "    <Unit name=\"{}\">\n      <BaseUnit",
            xml_escape(u.name)
        );
        for (k, e) in [
            ("kg", u.kg),
            ("m", u.m),
            ("s", u.s),
            ("A", u.a),
            ("rad", u.rad),
        ] {
            if e != 0 {
                let _ = write!(w, " {k}=\"{e}\"");
            }
        }
        let _ = writeln!(w, "/>");
        for (name, factor) in u.display {
            let _ = writeln!(
                w,
                "      <DisplayUnit name=\"{}\" factor=\"{factor:?}\"/>",
                xml_escape(name)
            );
        }
        let _ = writeln!(w, "    </Unit>");
    }
    let _ = writeln!(w, "  </UnitDefinitions>");
}

/// The enumeration types the variables of `vars` use.
pub(crate) fn enumerations(vars: &[Var]) -> impl Iterator<Item = &'static EnumType> + '_ {
    ENUMERATIONS.iter().filter(|e| {
        vars.iter()
            .any(|v| matches!(v.kind, Kind::Enumeration { ty, .. } if ty == e.name))
    })
}

/// TypeDefinitions: the enumeration types the variables of `vars` use (nothing when they use
/// none), in the element style of `version`: an FMI 2.0 SimpleType around an Enumeration, an
/// FMI 3.0 EnumerationType.
pub(crate) fn write_type_definitions(w: &mut String, vars: &[Var], version: Version) {
    let types: Vec<_> = enumerations(vars).collect();
    if types.is_empty() {
        return;
    }
    // The element that opens a type, the indent of its items, and what closes it.
    let (open, indent, close) = match version {
        Version::Fmi2 => (
            "    <SimpleType name=\"{}\">\n      <Enumeration>",
            "        ",
            "      </Enumeration>\n    </SimpleType>",
        ),
        Version::Fmi3 => (
            "    <EnumerationType name=\"{}\">",
            "      ",
            "    </EnumerationType>",
        ),
    };
    let _ = writeln!(w, "  <TypeDefinitions>");
    for e in types {
        let _ = writeln!(w, "{}", open.replace("{}", e.name));
        for (name, value, desc) in e.items {
            let _ = writeln!(
                w,
                "{indent}<Item name=\"{name}\" value=\"{value}\" description=\"{}\"/>",
                xml_escape(desc)
            );
        }
        let _ = writeln!(w, "{close}");
    }
    let _ = writeln!(w, "  </TypeDefinitions>");
}

/// LogCategories; `fmi` names the functions in the description of logCalls ("fmi2", "fmi3").
pub(crate) fn write_log_categories(w: &mut String, fmi: &str) {
    let _ = writeln!(w, "  <LogCategories>");
    for (name, desc) in LOG_CATEGORIES {
        let desc = crate::log::describe(desc, fmi);
        let _ = writeln!(
            w,
            "    <Category name=\"{name}\" description=\"{}\"/>",
            xml_escape(&desc)
        );
    }
    let _ = writeln!(w, "  </LogCategories>");
    let _ = writeln!(
        w,
        "  <DefaultExperiment startTime=\"0.0\" stopTime=\"12.0\" stepSize=\"0.001\"/>"
    );
}

/// 1-based index of a variable in ModelVariables.
fn index_of_name(vars: &[Var], name: &str) -> usize {
    vars.iter()
        .position(|v| v.name == name)
        .map_or(0, |i| i + 1)
}

/// The dependencies attribute of FMI 2.0: 1-based indices, sorted, all "dependent".
fn dependencies_attribute(mut idx: Vec<usize>) -> String {
    idx.sort_unstable();
    let kinds = vec!["dependent"; idx.len()];
    let idx: Vec<String> = idx.iter().map(|i| i.to_string()).collect();
    format!(
        "dependencies=\"{}\" dependenciesKind=\"{}\"",
        idx.join(" "),
        kinds.join(" ")
    )
}

/// The FMI 2.0 modelDescription.xml of `d` with the given GUID.
pub fn xml2(d: &Description, guid: &str) -> String {
    let vars = d.variables;
    let mut x = String::new();
    let w = &mut x;
    let _ = writeln!(w, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        w,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{guid}\" \
         description=\"{}\" \
         version=\"{VERSION}\" generationTool=\"de-actuator {VERSION}\" variableNamingConvention=\"structured\" numberOfEventIndicators=\"{}\">",
        d.identifier, d.description, d.event_indicators
    );
    (d.interfaces)(w);
    write_units(w, vars);
    write_type_definitions(w, vars, Version::Fmi2);
    write_log_categories(w, "fmi2");
    let _ = writeln!(w, "  <ModelVariables>");
    for (i, v) in vars.iter().enumerate() {
        let _ = write!(
            w,
            "    <!-- {} --><ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
            i + 1,
            xml_escape(v.name),
            v.vr,
            xml_escape(v.description),
            causality(v.causality),
            variability_name(v.variability)
        );
        if let Some(init) = initial(v) {
            let _ = write!(w, " initial=\"{init}\"");
        }
        let _ = writeln!(
            w,
            ">\n      {}\n    </ScalarVariable>",
            type_element(vars, v)
        );
    }
    let _ = writeln!(w, "  </ModelVariables>");
    let _ = writeln!(w, "  <ModelStructure>");
    let deps = (d.dependencies)();
    let unknown = |v: &Var| {
        let list = deps
            .iter()
            .find(|(u, _)| *u == v.vr)
            .map_or(&[][..], |(_, k)| &k[..]);
        let idx = list
            .iter()
            .filter_map(|&k| vars.iter().position(|x| x.vr == k))
            .map(|i| i + 1)
            .collect();
        dependencies_attribute(idx)
    };
    // Model Exchange dependencies of the outputs on the states and inputs (the sampled
    // outputs change only at events: none). In Co-Simulation the outputs are held between
    // steps, so these over-state its direct feedthrough, which is none.
    let _ = writeln!(w, "    <Outputs>");
    for (i, v) in vars.iter().enumerate() {
        if v.causality == Causality::Output {
            let _ = writeln!(w, "      <Unknown index=\"{}\" {}/>", i + 1, unknown(v));
        }
    }
    let _ = writeln!(w, "    </Outputs>");
    if vars.iter().any(|v| derivative_of(v).is_some()) {
        let _ = writeln!(w, "    <Derivatives>");
        for (i, v) in vars.iter().enumerate() {
            if derivative_of(v).is_some() {
                let _ = writeln!(w, "      <Unknown index=\"{}\" {}/>", i + 1, unknown(v));
            }
        }
        let _ = writeln!(w, "    </Derivatives>");
    }
    let _ = writeln!(w, "    <InitialUnknowns>");
    for (i, v) in vars.iter().enumerate() {
        match v.causality {
            Causality::CalculatedParameter => {
                let idx = v
                    .depends_on
                    .iter()
                    .map(|n| index_of_name(vars, n))
                    .collect();
                let _ = writeln!(
                    w,
                    "      <Unknown index=\"{}\" {}/>",
                    i + 1,
                    dependencies_attribute(idx)
                );
            }
            // The initial outputs, states and derivatives depend on the parameters and
            // inputs in general.
            Causality::Output | Causality::Local => {
                let _ = writeln!(w, "      <Unknown index=\"{}\"/>", i + 1);
            }
            _ => {}
        }
    }
    let _ = writeln!(w, "    </InitialUnknowns>");
    let _ = writeln!(w, "  </ModelStructure>");
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}

/// The plant's modelDescription.xml with the given GUID.
fn xml_with_guid(guid: &str) -> String {
    xml2(&PLANT, guid)
}

pub(crate) const GUID_PLACEHOLDER: &str = "{00000000-0000-0000-0000-000000000000}";

/// The GUID: a 128-bit FNV-1a hash of the modelDescription (with a placeholder GUID), so that
/// any change of the interface changes it, and nothing is copied by hand. Computed once per
/// process (it hashes the whole XML: about 0.1 ms, which fmi2Instantiate would pay each time).
pub fn guid() -> &'static str {
    static CELL: OnceLock<String> = OnceLock::new();
    cached_guid(&CELL, xml_with_guid)
}

/// The GUID, recomputed (the tests check that the cache holds it).
#[cfg(test)]
fn compute_guid() -> String {
    guid_of(&xml_with_guid(GUID_PLACEHOLDER))
}

/// The GUID of the description that `write` writes (hashed with the placeholder GUID),
/// computed once into `cell`.
pub fn cached_guid(cell: &'static OnceLock<String>, write: fn(&str) -> String) -> &'static str {
    cell.get_or_init(|| guid_of(&write(GUID_PLACEHOLDER)))
}

/// The GUID of a modelDescription text written with the placeholder GUID.
pub(crate) fn guid_of(text: &str) -> String {
    let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
    for b in text.bytes() {
        h ^= b as u128;
        h = h.wrapping_mul(0x0000000001000000000000000000013B);
    }
    let s = format!("{h:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &s[0..8],
        &s[8..12],
        &s[12..16],
        &s[16..20],
        &s[20..32]
    )
}

/// The complete modelDescription.xml.
pub fn xml() -> String {
    xml_with_guid(guid())
}

/// The descriptions checked in under `modelDescription/` (path relative to the workspace
/// root, text): the plant in FMI 2.0 and FMI 3.0, and DEController. A test keeps each in
/// sync with the code, and `cargo fmu --write-model-description` writes them.
pub fn checked_in() -> [(&'static str, String); 3] {
    [
        ("modelDescription/modelDescription.xml", xml()),
        ("modelDescription/fmi3/modelDescription.xml", fmi3::xml()),
        (
            "modelDescription/controller/modelDescription.xml",
            controller::xml(),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every checked-in description under modelDescription/ (the plant's FMI 2.0 and FMI 3.0
    /// descriptions, DEController's) is what the code generates.
    #[test]
    fn checked_in_model_descriptions_are_current() {
        for (rel, text) in checked_in() {
            let path = format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"));
            let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
            assert!(
                on_disk == text,
                "{rel} is stale: run `cargo fmu --write-model-description`"
            );
        }
    }

    #[test]
    fn guid_is_stable_and_well_formed() {
        let g = guid();
        // Recomputed, not only cached: the GUID is a function of the description's content.
        assert_eq!(compute_guid(), g);
        // Stable across builds: the checked-in description carries the same GUID.
        let checked_in = include_str!("../../modelDescription/modelDescription.xml");
        assert!(checked_in.contains(&format!("guid=\"{g}\"")), "{g}");
        // {8-4-4-4-12} lowercase hex digits.
        assert_eq!(g.len(), 38);
        for (i, ch) in g.chars().enumerate() {
            match i {
                0 => assert_eq!(ch, '{'),
                37 => assert_eq!(ch, '}'),
                9 | 14 | 19 | 24 => assert_eq!(ch, '-', "{g}"),
                _ => assert!(matches!(ch, '0'..='9' | 'a'..='f'), "{g}"),
            }
        }
        assert!(xml().contains(&format!("guid=\"{g}\"")));
        // Not the placeholder, and not degenerate.
        assert!(!g.contains(GUID_PLACEHOLDER));
        assert!(
            g.chars()
                .filter(|c| c.is_ascii_hexdigit())
                .collect::<std::collections::HashSet<_>>()
                .len()
                > 4
        );
    }
}
