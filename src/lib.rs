//! DEActuator: an FMI 2.0 unit (Co-Simulation and Model Exchange) of the agonist-antagonist
//! dielectric-elastomer actuator of Vertechy et al.; equation numbers cited are the paper's.
//!
//! - [`model`]: the plant physics, plain Rust (eqs 2-14).
//! - [`control`]: sensors, Kalman observer and force controller (eqs 15-19).
//! - [`sim`]: one run: motion couplings, the substep loop, stroke limits, outputs, and the
//!   Model Exchange right-hand side.
//! - [`engine`]: the FMI-neutral core: values by value reference, validation, typed errors,
//!   FMU-state content.
//! - [`mod@unit`]: what an instance runs, the plant or the controller (DEController).
//! - [`fmu_state`]: FMU states, owned by no face: the envelope, the compatibility check, the
//!   live handles, and the typed errors.
//! - [`face`]: the boundary every face runs on, written once: handle and argument checks, the
//!   state-table check, logging, FMU-state functions, the panic boundary.
//! - [`variables`]: the variable table, single source of truth of the interface.
//! - [`variables3`]: the same table as FMI 3.0 declares it (arrays, `time`, event indicators).
//! - [`model_description`]: modelDescription.xml and the GUID, generated from the table.
//! - [`fmi2`]: the FMI 2.0 face: C types, state tables, exports, status mapping.
//! - [`log`]: the log categories, as the modelDescription declares them.
//! - [`math`]: portable elementary functions (the same bits on every machine).
//! - [`fmi3`]: the FMI 3.0 face (Co-Simulation and Model Exchange) over the same engine.
//! - [`ffi`]: what the two faces share at the C boundary.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod control;
pub mod controller_fmu;
pub mod documentation;
pub mod engine;
pub mod face;
pub mod ffi;
pub mod fmi2;
pub mod fmi3;
pub mod fmu_state;
pub mod log;
pub mod math;
pub mod model;
pub mod model_description;
pub mod sim;
pub mod unit;
pub mod variables;
pub mod variables3;
