//! FMU states, owned by no face: the serialized envelope around the engine's state content
//! ([`envelope`]), the one compatibility check of a decoded state against the call-state table
//! of the face that restores it ([`check`]), the live handles given to importers
//! ([`handles`]), and [`StateError`], the typed reason a state is refused, worded once.
//!
//! Every face instantiates these with its own tables: its interface bytes, its coded call
//! states, and the states in which a run exists or has ended.

pub mod check;
pub mod envelope;
pub mod handles;

pub use check::{restore_check, CallStates};
pub use envelope::{crc32, open, seal, Expected, Identity, FORMAT_VERSION, MAGIC};
pub use handles::{HandleError, Handles, HeldState};

use crate::controller_fmu::saved::ContentError as ControllerContentError;
use crate::engine::saved::ContentError;
use crate::engine::Interface;
use std::fmt;

/// The interface of an instance, as a message names it: "FMI 2.0 Co-Simulation".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct This {
    /// The face: "FMI 2.0", "FMI 3.0".
    pub face: &'static str,
    pub interface: Interface,
}

impl fmt::Display for This {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.face, self.interface.name())
    }
}

/// Why a serialized state cannot be read, or a state cannot be serialized. Worded once, by
/// [`fmt::Display`]; the face prefixes its function name.
#[derive(Debug)]
pub enum StateError {
    /// The bytes end inside a field.
    Truncated {
        len: usize,
        what: &'static str,
        from: usize,
        to: usize,
    },
    /// Not this FMU's magic number.
    Magic,
    /// A format version other than [`FORMAT_VERSION`].
    Version(u32),
    /// Saved by an instance of another interface (byte `saved`).
    Interface { saved: u8, this: This },
    /// Saved by an FMU of another GUID or instantiationToken.
    Guid { saved: String, this: &'static str },
    /// Saved by another model of this library (DEActuator, DEController): by the GUID.
    Model {
        saved: &'static str,
        this: &'static str,
    },
    /// A payload length beyond any state.
    PayloadTooLong { len: u64, max: u64 },
    /// Bytes after the checksum.
    Trailing { len: usize, end: usize },
    /// The checksum does not match the bytes.
    Checksum { stored: u32, computed: u32 },
    /// The payload does not decode.
    Decode(postcard::Error),
    /// The payload decodes with bytes left over.
    DecodeTrailing(usize),
    /// The state does not encode.
    Encode(postcard::Error),
    /// The payload decodes, but is not a state the FMU could have produced.
    Inconsistent(Inconsistency),
    /// The model keeps its states in memory only.
    NotSerializable { model: &'static str },
}

/// Why a decoded state is not one the restoring instance could have been in.
#[derive(Debug)]
pub enum Inconsistency {
    /// A call-state code the face does not have.
    UnknownCallState(u8),
    /// The engine's content checks.
    Content(ContentError),
    /// The content checks of a DEController state.
    Controller(ControllerContentError),
    /// A call state that an instance of `interface` never enters; `prefix` is what the face
    /// puts before the interface's name to name an instance ("a ", "an FMI 3.0 ").
    NeverEntered {
        state: &'static str,
        prefix: &'static str,
        interface: Interface,
    },
    /// A call state that contradicts the run (ended at the stroke, or not).
    RunMismatch { state: &'static str, failed: bool },
    /// A call state of a running instance, without a run.
    NoRun { state: &'static str },
}

impl fmt::Display for Inconsistency {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Inconsistency::UnknownCallState(code) => write!(f, "unknown call state {code}"),
            Inconsistency::Content(e) => e.fmt(f),
            Inconsistency::Controller(e) => e.fmt(f),
            Inconsistency::NeverEntered {
                state,
                prefix,
                interface,
            } => write!(
                f,
                "call state {state}, which {prefix}{} instance of this FMU never enters",
                interface.name()
            ),
            Inconsistency::RunMismatch { state, failed } => write!(
                f,
                "call state {state} and a run that {} do not go together",
                if *failed {
                    "ended at the stroke"
                } else {
                    "goes on"
                }
            ),
            Inconsistency::NoRun { state } => write!(f, "call state {state} without a run"),
        }
    }
}

impl fmt::Display for StateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StateError::Truncated {
                len,
                what,
                from,
                to,
            } => write!(
                f,
                "truncated: {len} bytes end inside the {what} (bytes {from}..{to})"
            ),
            StateError::Magic => f.write_str("not a serialized DEActuator state (wrong magic number)"),
            StateError::Version(1) => write!(
                f,
                "format version 1 is older than this FMU's ({FORMAT_VERSION}), which reads only \
                 version {FORMAT_VERSION}: states of version 1 (bincode payload) are not read; save \
                 the state again with this FMU"
            ),
            StateError::Version(0) => write!(
                f,
                "unknown format version 0 (this FMU reads {FORMAT_VERSION})"
            ),
            StateError::Version(v) => write!(
                f,
                "format version {v} is newer than this FMU's ({FORMAT_VERSION}); use the FMU that wrote it"
            ),
            StateError::Interface { saved, this } => write!(
                f,
                "the state was saved by {}; this instance is {this}",
                envelope::interface_description(*saved)
            ),
            StateError::Guid { saved, this } => write!(
                f,
                "the state was saved by an FMU with GUID {saved}, this FMU's GUID is {this}"
            ),
            StateError::Model { saved, this } => write!(
                f,
                "the state is a {saved} state, given to {this}: a state restores only into the \
                 model that saved it"
            ),
            StateError::PayloadTooLong { len, max } => write!(
                f,
                "payload length {len} exceeds the {max} bytes of any state"
            ),
            StateError::Trailing { len, end } => {
                write!(f, "{len} bytes where the state ends after {end}")
            }
            StateError::Checksum { stored, computed } => write!(
                f,
                "checksum mismatch (stored {stored:#010x}, computed {computed:#010x}): the bytes are corrupt"
            ),
            StateError::Decode(e) => write!(f, "the payload does not decode: {e}"),
            StateError::DecodeTrailing(n) => write!(
                f,
                "the payload does not decode: {n} byte(s) after its last field"
            ),
            StateError::Encode(e) => write!(f, "the state does not serialize: {e}"),
            StateError::Inconsistent(why) => write!(f, "the state is inconsistent: {why}"),
            StateError::NotSerializable { model } => write!(
                f,
                "{model} keeps its FMU states in memory only (canSerializeFMUstate = false)"
            ),
        }
    }
}

impl From<Inconsistency> for StateError {
    fn from(why: Inconsistency) -> Self {
        StateError::Inconsistent(why)
    }
}
