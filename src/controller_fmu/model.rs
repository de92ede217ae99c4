//! One DEController instance without its FMI face: the values by value reference of the
//! controller's table, and the run, which is the embedded controller's [`ControlLoop`]
//! driven by the measurements given as inputs.
//!
//! Coupling semantics. The embedded controller samples at t_k and applies the commands from
//! t_k on. Its observer (eq 16.2, zero-order hold) reaches tick k with the measurement held
//! since t_(k-1); only the first tick reads the measurement of its own time (the estimate
//! starts from y_0, at rest). So here the tick due at the current communication point is
//! evaluated from the inputs as they are now, and the commands declare direct feedthrough
//! from `delta_meas`, `F_int_meas` and `F_ref_in` (structurally true: at t_0, and through
//! `F_ref_in` at every tick). fmi2DoStep(t_k, h) commits the tick at t_k with the inputs set
//! at t_k, runs the ticks strictly inside the step with those inputs held, and leaves the
//! tick at t_k + h pending for the inputs of the next communication point.
//!
//! A master that sets the measurements before it reads the commands (Gauss-Seidel, or one
//! that follows the declared feedthrough) reproduces the embedded loop exactly at every
//! tick. A Jacobi master, which reads the commands before it sets the new measurements,
//! differs only where the commands read the measurements of their own time: at the first
//! tick (and at every tick for an `F_ref_in` given by another unit).

use super::variables::{self as cvars, VARIABLES};
use crate::control::sensors::SensorParams;
use crate::control::{ControlConfig, ControlLoop, PassedOver};
use crate::engine::config::{check_reference_period, MAX_PERIOD, MIN_PERIOD};
use crate::engine::error::{ConfigError, CoreError, StepError, ValueError};
use crate::engine::table::{check_step, table_model, Table};
use crate::engine::values::{control_config, Value, Values};
use crate::engine::Phase;
use crate::variables::{vr, BaseType};

/// The controller's variable table.
const CONTROLLER: Table = Table {
    by_vr: cvars::by_vr,
    index_of: cvars::index_of,
};
use std::ffi::CString;

/// A tick within this much of a communication point is at it: the rounding of a master that
/// sums its step sizes (1.2e-12 s after 12 s of 1 ms steps, more in longer runs) must not move
/// a tick to the next step. Relative to the time, and never more than 1e-3 controller.Ts.
pub(super) fn at_tolerance(t: f64, ts: f64) -> f64 {
    (1e-9 * t.abs().max(1.0)).min(1e-3 * ts)
}

/// Longest single step, in controller ticks.
const MAX_TICKS_PER_CALL: f64 = 1e8;

/// The run: the loop with every tick before `time` done, and the current time.
#[derive(Clone, Debug)]
pub(super) struct Run {
    pub(super) committed: ControlLoop,
    pub(super) time: f64,
}

/// A controller instance, protocol-neutral. `Clone` is its FMU state in memory;
/// [`super::saved::ControllerSaved`] is its serialized content.
#[derive(Clone, Debug)]
pub struct ControllerModel {
    pub(super) values: Values,
    pub(super) start_time: f64,
    pub(super) stop_time: Option<f64>,
    pub(super) run: Option<Run>,
    /// Parameters changed since the run was built (initialization): rebuild on read.
    pub(super) dirty: bool,
}

impl Default for ControllerModel {
    fn default() -> Self {
        Self::new()
    }
}

impl ControllerModel {
    pub fn new() -> Self {
        ControllerModel {
            values: Values::start_of(VARIABLES),
            start_time: 0.0,
            stop_time: None,
            run: None,
            dirty: true,
        }
    }

    pub fn reset(&mut self) {
        *self = Self::new();
    }

    fn real(&self, v: u32) -> f64 {
        cvars::index_of(v).map_or(f64::NAN, |i| self.values.reals[i])
    }

    fn bool(&self, v: u32) -> bool {
        cvars::index_of(v).is_some_and(|i| self.values.bools[i])
    }

    fn set_real(&mut self, v: u32, x: f64) {
        if let Some(i) = cvars::index_of(v) {
            self.values.reals[i] = x;
        }
    }

    fn set_bool(&mut self, v: u32, b: bool) {
        if let Some(i) = cvars::index_of(v) {
            self.values.bools[i] = b;
        }
    }

    pub fn label(&self) -> &CString {
        &self.values.strings[cvars::index_of(vr::LABEL).unwrap_or(0)]
    }

    pub fn values(&self) -> &Values {
        &self.values
    }

    /// The configuration of the embedded controller that these values describe: the sensor
    /// stage is the identity, sampled at each tick (the plant's sensors made the samples).
    pub fn config(&self) -> ControlConfig {
        let sensor = SensorParams {
            ts: self.real(vr::CONTROLLER_TS),
            var: [0.0, 0.0],
            noise: false,
            seed: 1,
        };
        control_config(|v| self.real(v), |v| self.bool(v), sensor, true)
    }

    /// The domains the table's bounds do not state, as the plant FMU checks them.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub(super) fn validate(cfg: &ControlConfig) -> Result<(), ConfigError> {
        for (name, value) in [
            ("d", cfg.d),
            ("V_max", cfg.v_max),
            ("controller.Ts", cfg.ts),
            ("reference.period", cfg.reference_period),
        ] {
            if !(value > 0.0) {
                return Err(ConfigError::NotPositive { name, value });
            }
        }
        if !(cfg.g >= 0.0) {
            return Err(ConfigError::Negative {
                name: "controller.G",
                value: cfg.g,
            });
        }
        if !((MIN_PERIOD..=MAX_PERIOD).contains(&cfg.ts)) {
            return Err(ConfigError::Range {
                name: "controller.Ts",
                value: cfg.ts,
                lo: MIN_PERIOD,
                hi: MAX_PERIOD,
                unit: " s",
            });
        }
        // The plant's rule: a period time cannot resolve makes F_ref NaN (fuzz finding
        // controller_state/value_nan_after_steps: reference.period = 2.9e-315 s).
        check_reference_period(cfg.reference_period)
    }

    pub fn enter_initialization(&mut self) {
        self.dirty = true;
    }

    fn build(&self) -> Result<Run, CoreError> {
        let cfg = self.config();
        Self::validate(&cfg)?;
        let committed = ControlLoop::new(cfg, self.start_time)?;
        Ok(Run {
            committed,
            time: self.start_time,
        })
    }

    /// Ends initialization: designs the observer (eq 19) and starts the clock.
    pub fn exit_initialization(&mut self) -> Result<(), CoreError> {
        self.run = Some(self.build()?);
        self.dirty = false;
        self.write_outputs();
        Ok(())
    }

    /// The loop at the current time with the tick due now evaluated from the current inputs.
    /// Err when the tick due now would take a value that is not finite (the loop returned
    /// then holds its last values, which the outputs show).
    fn evaluate(&self, run: &Run) -> (ControlLoop, Result<(), StepError>) {
        let mut l = run.committed.clone();
        let r = self.events_at(&mut l, run.time);
        (l, r)
    }

    /// The sample and tick due at `t`, from the inputs as they are now. A tick within
    /// [`at_tolerance`] of `t` is taken at its own time. Err when the loop would take a value
    /// that is not finite (it then passes the tick over and holds its last values).
    fn events_at(&self, l: &mut ControlLoop, t: f64) -> Result<(), StepError> {
        let meas = [self.real(vr::DELTA_MEAS), self.real(vr::F_INT_MEAS)];
        let next = l.next_event();
        let t = if (next - t).abs() <= at_tolerance(t, l.cfg.ts) {
            next
        } else {
            t
        };
        if l.on_events(t, meas, [0.0; 2], self.real(vr::F_REF_IN)) {
            return Ok(());
        }
        Err(StepError::ControllerNotFinite {
            t,
            cause: l.passed_over().unwrap_or(PassedOver::Estimate),
        })
    }

    /// Writes the calculated parameters and the outputs at the current time.
    fn write_outputs(&mut self) {
        let Some(run) = &self.run else { return };
        let (l, _) = self.evaluate(run);
        let t = run.time;
        let gain = *l.gain();
        for i in 0..4 {
            for j in 0..2 {
                self.set_real(
                    vr::CONTROLLER_L_FIRST + 2 * i as u32 + j as u32,
                    gain[(i, j)],
                );
            }
        }
        let s = &l.state;
        let f_ref = l.reference(t, self.real(vr::F_REF_IN));
        let (v, sat, x) = (s.v_cmd, s.saturated, s.xhat);
        self.set_real(vr::F_REF, f_ref);
        self.set_real(vr::V1_CMD, v[0]);
        self.set_real(vr::V2_CMD, v[1]);
        self.set_bool(vr::V1_SATURATED, sat[0]);
        self.set_bool(vr::V2_SATURATED, sat[1]);
        self.set_real(vr::EST_DELTA_DOT, x[0]);
        self.set_real(vr::EST_DELTA, x[1]);
        self.set_real(vr::EST_F_DIST, x[2]);
        self.set_real(vr::EST_F_INT, x[3]);
    }

    fn refresh(&mut self, phase: Phase) -> Result<(), CoreError> {
        if self.dirty && phase == Phase::Configuring {
            self.run = Some(self.build()?);
            self.dirty = false;
        }
        self.write_outputs();
        Ok(())
    }

    /// Checks that every value reference names a variable of type `ty`.
    pub fn resolve(vrs: &[u32], ty: BaseType) -> Result<(), ValueError> {
        CONTROLLER.resolve(vrs, ty)
    }

    /// One communication step [t, t + h]: commits the tick due at t (inputs as set at t),
    /// runs the ticks inside the step with the inputs held, leaves the tick at t + h pending.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), CoreError> {
        let run = self.run.as_ref().ok_or(CoreError::NoRun)?;
        check_step(t, h, run.time, self.stop_time)?;
        let ts = run.committed.cfg.ts;
        if h / ts > MAX_TICKS_PER_CALL {
            return Err(StepError::TooLong {
                h,
                max_substeps: MAX_TICKS_PER_CALL,
            }
            .into());
        }
        let end = t + h;
        let (mut l, now) = self.evaluate(run);
        now?;
        let tol = at_tolerance(end, ts);
        while l.next_event() < end - tol {
            let te = l.next_event();
            self.events_at(&mut l, te)?;
        }
        // On the tick grid, the time is the tick's own (k Ts), however the master sums: the
        // next tick is at or after `end - tol` (the loop's own comparison, so that a tick one
        // unit in the last place before `end` is never left behind the time it is pending at).
        let next = l.next_event();
        let time = if next <= end + tol { next } else { end };
        self.run = Some(Run { committed: l, time });
        self.write_outputs();
        Ok(())
    }

    pub fn time(&self) -> f64 {
        self.run.as_ref().map_or(self.start_time, |r| r.time)
    }

    pub fn has_run(&self) -> bool {
        self.run.is_some()
    }
}

table_model! {
    ControllerModel, CONTROLLER;

    /// The outputs follow the inputs at once (direct feedthrough).
    fn before_read(&mut self, _: &[u32], _: BaseType, phase: Phase) -> Result<(), CoreError> {
        self.refresh(phase)
    }

    fn before_write(&mut self, vr: u32, _: usize, value: Value) {
        // The one tunable parameter reaches the running loop at once.
        if let (vr::CONTROLLER_G, Value::Real(g), Some(run)) = (vr, value, self.run.as_mut()) {
            run.committed.cfg.g = g;
        }
    }
}

#[cfg(test)]
impl ControllerModel {
    /// Sets the measurements delta_meas and F_int_meas of a running controller (tests).
    pub(crate) fn set_measurements(&mut self, y: [f64; 2]) {
        use crate::engine::table::TableModel;
        self.set(
            &[vr::DELTA_MEAS, vr::F_INT_MEAS],
            |k| Value::Real(y[k]),
            BaseType::Real,
            Phase::Running,
        )
        .unwrap();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::table::TableModel;
    use crate::engine::values::Value;

    fn read(m: &mut ControllerModel, v: u32) -> f64 {
        let mut out = [0.0];
        m.get(&[v], &mut out, BaseType::Real, Phase::Running, |s, i| {
            s.reals[i]
        })
        .unwrap();
        out[0]
    }

    /// The commands at t_k follow the measurements set at t_k (direct feedthrough), and equal
    /// those of the embedded loop fed the same samples.
    #[test]
    fn feedthrough_reproduces_the_embedded_loop() {
        let mut m = ControllerModel::new();
        m.exit_initialization().unwrap();
        let mut embedded = ControlLoop::new(
            ControlConfig {
                sensor: SensorParams {
                    noise: false,
                    ..SensorParams::default()
                },
                ..ControlConfig::default()
            },
            0.0,
        )
        .unwrap();
        for k in 0..400 {
            let t = k as f64 * 1e-3;
            let y = [0.004 * (7.0 * t).sin(), 0.3 * (3.0 * t).cos() - 0.2];
            m.set_measurements(y);
            let v1 = read(&mut m, vr::V1_CMD);
            let v2 = read(&mut m, vr::V2_CMD);
            assert!(embedded.on_events(t, y, [0.0; 2], 0.0));
            assert_eq!(
                [v1, v2],
                embedded.state.v_cmd,
                "t = {t}: the commands must follow the measurements at t"
            );
            m.do_step(t, 1e-3).unwrap();
        }
    }

    /// The commands depend on the measurements set at the same point at the first tick
    /// only (the estimate starts from y_0); from then on the tick at t_k propagates eq 16.2
    /// with the measurement held since t_(k-1), and the one set at t_k is committed by the step.
    #[test]
    fn feedthrough_at_the_first_tick_only() {
        let mut m = ControllerModel::new();
        m.exit_initialization().unwrap();
        let cmds = |m: &mut ControllerModel| [read(m, vr::V1_CMD), read(m, vr::V2_CMD)];
        m.set_measurements([0.0, 1.0]);
        let a = cmds(&mut m);
        m.set_measurements([0.0, -1.0]);
        let b = cmds(&mut m);
        assert_ne!(
            a, b,
            "the first tick starts from the measurement set at t_0"
        );
        m.do_step(0.0, 1e-3).unwrap();
        m.set_measurements([0.0, 1.0]);
        let a = cmds(&mut m);
        m.set_measurements([0.0, -1.0]);
        let b = cmds(&mut m);
        assert_eq!(a, b, "tick 1 uses the measurement held since t_0");
        let mut twin = m.clone();
        twin.set_measurements([0.0, 1.0]);
        m.do_step(1e-3, 1e-3).unwrap();
        twin.do_step(1e-3, 1e-3).unwrap();
        assert_ne!(
            read(&mut m, vr::EST_F_INT),
            read(&mut twin, vr::EST_F_INT),
            "the step commits the inputs set last"
        );
    }

    /// A master that sums its step sizes (and so drifts off the tick grid by rounding) gets
    /// the same commands as one that computes k * h.
    #[test]
    fn summed_communication_points_give_the_same_ticks() {
        let mut a = ControllerModel::new();
        let mut b = ControllerModel::new();
        a.exit_initialization().unwrap();
        b.exit_initialization().unwrap();
        let mut t_sum = 0.0;
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            // Drift well beyond the summation's own: 3e-12 s below and above the grid.
            let t_b = t + if k % 2 == 0 { -3e-12 } else { 3e-12 } * (k > 0) as i32 as f64;
            let y = [0.004 * (7.0 * t).sin(), 0.3 * (3.0 * t).cos() - 0.2];
            a.set_measurements(y);
            b.set_measurements(y);
            assert_eq!(
                read(&mut a, vr::V1_CMD),
                read(&mut b, vr::V1_CMD),
                "k = {k}"
            );
            assert_eq!(
                read(&mut a, vr::EST_F_INT),
                read(&mut b, vr::EST_F_INT),
                "k = {k}"
            );
            a.do_step(t, 1e-3).unwrap();
            let t_b_next = (k + 1) as f64 * 1e-3 + if k % 2 == 1 { -3e-12 } else { 3e-12 };
            b.do_step(t_b, t_b_next - t_b).unwrap();
            t_sum += 1e-3;
        }
        assert!(t_sum > 2.9);
    }

    /// A reference period below 1 us is refused at initialization, as the plant refuses it
    /// (fuzz finding controller_state/value_nan_after_steps: 2.9e-315 s gave F_ref = NaN).
    #[test]
    fn reference_period_below_a_microsecond_is_refused() {
        for (period, ok) in [(2.90116612e-315, false), (9.99e-7, false), (1e-6, true)] {
            let mut m = ControllerModel::new();
            m.set(
                &[vr::REFERENCE_PERIOD],
                |_| Value::Real(period),
                BaseType::Real,
                Phase::Configuring,
            )
            .unwrap();
            let r = m.exit_initialization();
            assert_eq!(r.is_ok(), ok, "{period:e}");
            if let Err(e) = r {
                assert!(
                    e.to_string()
                        .contains("violates reference.period >= the shortest period"),
                    "{e}"
                );
            }
        }
    }

    /// The observer design errors and the domain checks name the parameter.
    #[test]
    fn bad_parameters_are_named() {
        let mut m = ControllerModel::new();
        m.set(
            &[vr::CONTROLLER_W_POS],
            |_| Value::Real(0.0),
            BaseType::Real,
            Phase::Configuring,
        )
        .unwrap();
        let e = m.exit_initialization().unwrap_err().to_string();
        assert!(e.contains("controller.W_pos = 0"), "{e}");
        let mut m = ControllerModel::new();
        let e = m
            .set(
                &[vr::DELTA_MEAS],
                |_| Value::Real(f64::NAN),
                BaseType::Real,
                Phase::Running,
            )
            .unwrap_err()
            .to_string();
        assert!(e.contains("delta_meas = NaN"), "{e}");
    }
}
