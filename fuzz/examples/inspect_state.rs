//! Prints the variables of a serialized FMU state that differ from a fresh instance's
//! (`inspect_state <file> [--flags] [--dump]`; with --flags the first byte is the fuzz flags
//! byte; with --dump the decoded payload is printed too, as the envelope opens it).
use de_actuator::fmi2::exports::*;
use de_actuator::fmi2::types::*;
use de_actuator::variables::{Kind, VARIABLES};
use de_actuator_fuzz::{common::Fmu, reseal};
use std::ptr;

fn main() {
    let path = std::env::args().nth(1).expect("file");
    let mut b = std::fs::read(path).expect("read");
    if std::env::args().any(|a| a == "--flags") {
        let flags = b.remove(0);
        println!("flags {flags:#010b}");
        if flags & 1 == 1 {
            reseal(&mut b);
        }
    }
    if std::env::args().any(|a| a == "--dump") {
        let expected = de_actuator::fmu_state::Expected {
            guid: de_actuator::model_description::guid(),
            model: de_actuator::unit::Kind::Plant.name(),
            model_of: de_actuator::face::boundary::model_of,
        };
        let opened = de_actuator::fmu_state::open(
            &b,
            &expected,
            &de_actuator::fmu_state::Identity::new("FMI 2.0", 0, 1),
            match b.get(12) {
                Some(1) => de_actuator::engine::Interface::ModelExchange,
                _ => de_actuator::engine::Interface::CoSimulation,
            },
        );
        println!("{opened:?}");
    }
    let f = Fmu::new();
    let g = Fmu::started(&[], &[]);
    let mut s: Fmi2FmuState = ptr::null_mut();
    let st =
        unsafe { fmi2DeSerializeFMUstate(f.c, b.as_ptr() as *const Fmi2Byte, b.len(), &mut s) };
    println!("deserialize: {st:?} {:?}", f.messages().last());
    if st != Status::Ok {
        return;
    }
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, Status::Ok);
    if unsafe { fmi2EnterInitializationMode(f.c) } == Status::Ok {
        println!("(was instantiated: now in initialization mode)");
    }
    for v in VARIABLES {
        if let Kind::Real { .. } = v.kind {
            let (mut x, mut y) = (0.0, 0.0);
            let a = unsafe { fmi2GetReal(f.c, &v.vr, 1, &mut x) };
            unsafe { fmi2GetReal(g.c, &v.vr, 1, &mut y) };
            if a != Status::Ok || x.to_bits() != y.to_bits() {
                println!("{} = {x:e} ({a:?}; default run {y:e})", v.name);
            }
        } else if let Kind::Boolean { .. } = v.kind {
            let (mut x, mut y) = (0, 0);
            unsafe { fmi2GetBoolean(f.c, &v.vr, 1, &mut x) };
            unsafe { fmi2GetBoolean(g.c, &v.vr, 1, &mut y) };
            if x != y {
                println!("{} = {x} (default {y})", v.name);
            }
        } else if let Kind::Integer { .. } | Kind::Enumeration { .. } = v.kind {
            let (mut x, mut y) = (0, 0);
            unsafe { fmi2GetInteger(f.c, &v.vr, 1, &mut x) };
            unsafe { fmi2GetInteger(g.c, &v.vr, 1, &mut y) };
            if x != y {
                println!("{} = {x} (default {y})", v.name);
            }
        }
    }
}
