//! The FMI 3.0 element style of the writer: the modelDescription.xml of the FMI 3.0 FMU,
//! generated from the same variable table as the FMI 2.0 one (through
//! [`crate::variables3`], which groups the arrays), and the instantiationToken derived
//! from it.

use crate::engine::structure;
use crate::model_description::{
    self as md, causality, derivative_of, initial, variability_name, write_log_categories,
    write_type_definitions, write_units, xml_escape, Version, VERSION,
};
use crate::variables::{by_name, Causality, Var, MODEL_IDENTIFIER, VARIABLES};
use crate::variables3::{self as v3, Var3, INDICATORS};
use std::fmt::Write;
use std::sync::OnceLock;

/// The element name and the type attributes of a table variable (`start` last).
fn type_attributes(v: &Var) -> (&'static str, String, Option<String>) {
    md::type_attributes(VARIABLES, v, Version::Fmi3)
}

fn common_attributes(name: &str, vr: u32, description: &str, v: &Var) -> String {
    let mut s = format!(
        "name=\"{}\" valueReference=\"{vr}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
        xml_escape(name),
        xml_escape(description),
        causality(v.causality),
        variability_name(v.variability)
    );
    if let Some(init) = initial(v) {
        let _ = write!(s, " initial=\"{init}\"");
    }
    s
}

fn write_variable(w: &mut String, var: &Var3) {
    match var {
        Var3::Time => {
            let _ = writeln!(
                w,
                "    <Float64 name=\"time\" valueReference=\"{}\" description=\"simulation time\" causality=\"independent\" variability=\"continuous\" unit=\"s\"/>",
                v3::TIME_VR
            );
        }
        Var3::Indicator(k) => {
            let _ = writeln!(
                w,
                "    <Float64 name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"local\" variability=\"continuous\" initial=\"calculated\" unit=\"m\"/>",
                INDICATORS[*k].0,
                var.vr(),
                xml_escape(INDICATORS[*k].1)
            );
        }
        Var3::Scalar(v) => {
            let (el, attrs, string_start) = type_attributes(v);
            let common = common_attributes(v.name, v.vr, v.description, v);
            match string_start {
                Some(start) => {
                    let _ = writeln!(
                        w,
                        "    <{el} {common}{attrs}>\n      <Start value=\"{start}\"/>\n    </{el}>"
                    );
                }
                None => {
                    let _ = writeln!(w, "    <{el} {common}{attrs}/>");
                }
            }
        }
        Var3::Array {
            name,
            elements,
            dims,
        } => {
            let first = &elements[0];
            let (el, attrs, _) = type_attributes(first);
            // The elements' descriptions differ only in the row and column they name.
            let description = format!(
                "{} ({}x{}, row-major; the FMI 2.0 FMU has the scalars {name}[i,j])",
                first
                    .description
                    .split(':')
                    .next()
                    .unwrap_or(first.description),
                dims[0],
                dims[1]
            );
            let common = common_attributes(name, first.vr, &description, first);
            let _ = writeln!(w, "    <{el} {common}{attrs}>");
            for d in dims {
                let _ = writeln!(w, "      <Dimension start=\"{d}\"/>");
            }
            let _ = writeln!(w, "    </{el}>");
        }
    }
}

/// The dependencies attribute: value references, sorted; FMI 3.0 writes no kinds where all
/// are "dependent".
fn dependencies(vrs: &[u32]) -> String {
    let mut v = vrs.to_vec();
    v.sort_unstable();
    v.dedup();
    let list: Vec<String> = v.iter().map(|x| x.to_string()).collect();
    let kinds = vec!["dependent"; v.len()];
    format!(
        " dependencies=\"{}\" dependenciesKind=\"{}\"",
        list.join(" "),
        kinds.join(" ")
    )
}

fn xml_with_token(token: &str) -> String {
    let mut x = String::new();
    let w = &mut x;
    let _ = writeln!(w, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        w,
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{MODEL_IDENTIFIER}\" instantiationToken=\"{token}\" \
         description=\"Agonist-antagonist dielectric-elastomer actuator (two VHB 4905 cone films, Yeoh + QLV, slider-crank bias spring) after Vertechy et al.\" \
         version=\"{VERSION}\" generationTool=\"de-actuator {VERSION}\" variableNamingConvention=\"structured\">"
    );
    let _ = writeln!(
        w,
        "  <ModelExchange modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" \
         providesDirectionalDerivatives=\"true\" providesAdjointDerivatives=\"false\" providesPerElementDependencies=\"false\" \
         needsCompletedIntegratorStep=\"false\" providesEvaluateDiscreteStates=\"false\"/>"
    );
    let _ = writeln!(
        w,
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" \
         providesDirectionalDerivatives=\"false\" providesAdjointDerivatives=\"false\" providesPerElementDependencies=\"false\" \
         maxOutputDerivativeOrder=\"1\" providesIntermediateUpdate=\"false\" mightReturnEarlyFromDoStep=\"true\" \
         canReturnEarlyAfterIntermediateUpdate=\"false\" hasEventMode=\"false\" canHandleVariableCommunicationStepSize=\"true\"/>"
    );
    write_units(w, VARIABLES);
    // The plant uses enumerations: its TypeDefinitions are never empty.
    write_type_definitions(w, VARIABLES, Version::Fmi3);
    write_log_categories(w, "fmi3");
    let _ = writeln!(w, "  <ModelVariables>");
    for var in v3::all() {
        write_variable(w, var);
    }
    let _ = writeln!(w, "  </ModelVariables>");
    let _ = writeln!(w, "  <ModelStructure>");
    let deps = structure::dependencies();
    let deps_of = |v: &Var| {
        let list = deps
            .iter()
            .find(|(u, _)| *u == v.vr)
            .map_or(&[][..], |(_, k)| &k[..]);
        dependencies(list)
    };
    // As in the FMI 2.0 FMU: the Model Exchange dependencies of the outputs on the states and
    // inputs (sampled outputs: none).
    for v in VARIABLES {
        if v.causality == Causality::Output {
            let _ = writeln!(w, "    <Output valueReference=\"{}\"{}/>", v.vr, deps_of(v));
        }
    }
    for v in VARIABLES {
        if derivative_of(v).is_some() {
            let _ = writeln!(
                w,
                "    <ContinuousStateDerivative valueReference=\"{}\"{}/>",
                v.vr,
                deps_of(v)
            );
        }
    }
    for var in v3::all() {
        let v = match var {
            Var3::Scalar(v) => v,
            Var3::Array { elements, .. } => &elements[0],
            _ => continue,
        };
        match v.causality {
            Causality::CalculatedParameter => {
                let vrs: Vec<u32> = v
                    .depends_on
                    .iter()
                    .filter_map(|n| by_name(n))
                    .map(|d| d.vr)
                    .collect();
                let _ = writeln!(
                    w,
                    "    <InitialUnknown valueReference=\"{}\"{}/>",
                    var.vr(),
                    dependencies(&vrs)
                );
            }
            // The initial outputs, states and derivatives depend on the parameters and inputs.
            Causality::Output | Causality::Local => {
                let _ = writeln!(w, "    <InitialUnknown valueReference=\"{}\"/>", v.vr);
            }
            _ => {}
        }
    }
    for k in 0..INDICATORS.len() {
        let _ = writeln!(
            w,
            "    <EventIndicator valueReference=\"{}\"/>",
            v3::INDICATOR_FIRST + k as u32
        );
    }
    let _ = writeln!(w, "  </ModelStructure>");
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}

/// The instantiationToken: a 128-bit FNV-1a hash of the FMI 3.0 modelDescription (with a
/// placeholder token), so that any change of the interface changes it. Computed once.
pub fn instantiation_token() -> &'static str {
    static CELL: OnceLock<String> = OnceLock::new();
    super::cached_guid(&CELL, xml_with_token)
}

/// The complete FMI 3.0 modelDescription.xml.
pub fn xml() -> String {
    xml_with_token(instantiation_token())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn token_differs_from_the_fmi2_guid_and_is_in_the_xml() {
        let t = instantiation_token();
        assert_eq!(t.len(), 38);
        assert_ne!(t, crate::model_description::guid());
        assert!(xml().contains(t));
    }

    #[test]
    fn the_kalman_gain_is_one_array_variable() {
        let x = xml();
        assert!(x.contains("name=\"controller.L\" valueReference=\"320\""));
        assert!(!x.contains("controller.L[1,1]\" valueReference"));
        assert_eq!(x.matches("<Dimension start=").count(), 2);
    }
}
