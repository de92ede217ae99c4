//! The embedded force controller (eqs 13-19): sensors, Kalman observer, state feedback with
//! reciprocal activation, and the reference force.

pub mod controller;
pub mod observer;
pub mod reference;
pub mod riccati;
pub mod sensors;

pub use controller::{
    Clocks, ControlConfig, ControlLoop, ControlState, ControlStateError, PassedOver,
};
