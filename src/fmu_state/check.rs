//! The one compatibility check of a decoded state against the instance that restores it,
//! over the call-state table of the instance's face.

use super::{Inconsistency, StateError};
use crate::engine::saved::Saved;
use crate::engine::{Interface, Model};

/// A face's call states, as far as a saved state is concerned, for one interface.
#[derive(Clone, Copy, Debug)]
pub struct Entered<'a, S> {
    /// The states an instance of the interface enters (and may save).
    pub mine: &'a [S],
    /// The states in which a run exists.
    pub running: &'a [S],
    /// The states in which a run that ended at the stroke may be.
    pub ended: &'a [S],
    /// The states that only a run that ended at the stroke is in.
    pub only_ended: &'a [S],
}

impl<S> Entered<'_, S> {
    /// An interface that the face does not have: it enters no state.
    pub const NONE: Self = Entered {
        mine: &[],
        running: &[],
        ended: &[],
        only_ended: &[],
    };
}

/// A face's table of call states for saved states.
pub struct CallStates<'a, S> {
    /// The call states by their code in the payload.
    pub coded: &'a [S],
    pub co_simulation: Entered<'a, S>,
    pub model_exchange: Entered<'a, S>,
    /// The state's name, for messages.
    pub name: fn(S) -> &'static str,
    /// What a message puts before an interface's name to name an instance: "a ", "an FMI
    /// 3.0 ".
    pub instance: &'static str,
}

/// The code of call state `s` in a payload: its index in `coded`.
pub fn code_of<S: PartialEq>(coded: &[S], s: S) -> u8 {
    coded.iter().position(|x| *x == s).unwrap_or(0) as u8
}

impl<S: Copy + PartialEq> CallStates<'_, S> {
    fn entered(&self, i: Interface) -> &Entered<'_, S> {
        match i {
            Interface::CoSimulation => &self.co_simulation,
            Interface::ModelExchange => &self.model_exchange,
        }
    }
}

/// The call state of payload code `code` in the face's table.
pub fn call_state_of<S: Copy>(code: u8, table: &CallStates<'_, S>) -> Result<S, Inconsistency> {
    table
        .coded
        .get(code as usize)
        .copied()
        .ok_or(Inconsistency::UnknownCallState(code))
}

/// Checks that call state `state` of an instance of `interface` goes with its model: one the
/// interface enters, one that agrees with a run that ended at the stroke (`failed`) or goes
/// on, and one that has a run (`has_run`) where the table says a run exists.
pub fn check_call_state<S: Copy + PartialEq>(
    state: S,
    failed: bool,
    has_run: bool,
    interface: Interface,
    table: &CallStates<'_, S>,
) -> Result<(), Inconsistency> {
    let e = table.entered(interface);
    let name = (table.name)(state);
    if !e.mine.contains(&state) {
        return Err(Inconsistency::NeverEntered {
            state: name,
            prefix: table.instance,
            interface,
        });
    }
    // A Discard (CS) or a terminate (ME) ends the run; the instance stays in the state that
    // says so until it terminates, resets or restores a state.
    if (failed && !e.ended.contains(&state)) || (!failed && e.only_ended.contains(&state)) {
        return Err(Inconsistency::RunMismatch {
            state: name,
            failed,
        });
    }
    if e.running.contains(&state) && !has_run {
        return Err(Inconsistency::NoRun { state: name });
    }
    Ok(())
}

/// Checks the call state of `saved` against the face's table and the run, and rebuilds the
/// call state and the model for an instance of `interface`: a state that is accepted is one
/// that instance could have been in.
pub fn restore_check<S: Copy + PartialEq>(
    saved: Saved,
    interface: Interface,
    table: &CallStates<'_, S>,
) -> Result<(S, Model), StateError> {
    let state = call_state_of(saved.call_state, table)?;
    let model = saved
        .into_model(interface)
        .map_err(Inconsistency::Content)?;
    check_call_state(
        state,
        model.failed(),
        model.run().is_some(),
        interface,
        table,
    )?;
    Ok((state, model))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Copy, Debug, PartialEq)]
    enum S {
        A,
        B,
    }

    /// A call state that the instance's interface never enters is refused with the face's
    /// name of the instance, carried typed (prefix and interface) and worded once.
    #[test]
    fn a_state_never_entered_names_the_instance() {
        let none = Entered::NONE;
        let table = CallStates {
            coded: &[S::A, S::B],
            co_simulation: Entered {
                mine: &[S::A],
                ..none
            },
            model_exchange: none,
            name: |s| match s {
                S::A => "a",
                S::B => "b",
            },
            instance: "an FMI 3.0 ",
        };
        let cs = Interface::CoSimulation;
        let e = check_call_state(S::B, false, false, cs, &table).unwrap_err();
        assert!(
            matches!(
                e,
                Inconsistency::NeverEntered {
                    state: "b",
                    prefix: "an FMI 3.0 ",
                    interface: Interface::CoSimulation
                }
            ),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "call state b, which an FMI 3.0 Co-Simulation instance of this FMU never enters"
        );
        assert!(check_call_state(S::A, false, false, cs, &table).is_ok());
    }
}
