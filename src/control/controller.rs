//! The discrete-time force controller: on its own clock (k * controller.Ts from the start) it
//! reads the held sensor samples, updates the observer (eq 16, ZOH), computes the electric
//! force command (eq 17), maps it to reciprocal voltages (eq 18), clamps them at V_max, and
//! feeds the observer the electric force of the clamped commands (eq 13).

use super::observer::{DesignError, DiscreteObserver, ObserverParams, V4};
use super::reference;
use super::sensors::{self, Rng, SensorParams};
use crate::math;
use crate::model::dual::Scalar;
use serde::{Deserialize, Serialize};
use std::cell::Cell;

/// Everything fixed (or tunable) about the sensors, observer, controller and reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControlConfig {
    pub sensor: SensorParams,
    pub observer: ObserverParams,
    /// false: V1_in and V2_in drive the drivers; sensors and observer still run.
    pub enabled: bool,
    /// Controller period (s).
    pub ts: f64,
    /// Force error gain G of eq 17 (tunable).
    pub g: f64,
    /// The reference comes from the input F_ref_in instead of the triangle.
    pub reference_from_input: bool,
    pub reference_amplitude: f64,
    pub reference_period: f64,
    /// Plant geometry used by eq 18: d (m) and V_max (V).
    pub d: f64,
    pub v_max: f64,
}

impl ControlConfig {
    /// The electric force of the linear model, eq 13, with this configuration's K_l, d and
    /// V_max. Generic so that a dual argument gives its derivative.
    #[inline]
    pub fn linear_electric_force<T: Scalar>(&self, delta: T, v: [T; 2]) -> T {
        let (k, d, vm) = (self.observer.k_l, self.d, self.v_max);
        let sq = |x: T| {
            let r = x / vm;
            r * r
        };
        ((-delta + d) * sq(v[1]) - (delta + d) * sq(v[0])) * k
    }
}

impl Default for ControlConfig {
    fn default() -> Self {
        ControlConfig {
            sensor: SensorParams::default(),
            observer: ObserverParams::default(),
            enabled: true,
            ts: 1e-3,
            g: 3.0,
            reference_from_input: false,
            reference_amplitude: 1.5,
            reference_period: 6.0,
            d: 0.020,
            v_max: 6700.0,
        }
    }
}

/// The state of the sampled parts: it determines their future.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControlState {
    pub rng: Rng,
    /// Index of the next sensor sample and of the next controller tick.
    pub next_sample: u64,
    pub next_tick: u64,
    /// Held samples [delta_meas, F_int_meas].
    pub meas: [f64; 2],
    /// Observer estimate [delta_dot, delta, F_dist, F_int] at the last tick (eq 15.3).
    pub xhat: [f64; 4],
    /// Electric force and measurement held over the current period (ZOH inputs of eq 16.2).
    pub held_f_em: f64,
    pub held_y: [f64; 2],
    /// Voltage commands sent to the drivers, and their saturation.
    pub v_cmd: [f64; 2],
    pub saturated: [bool; 2],
}

/// The sampled loop: configuration, the derived observer matrices, and the state.
#[derive(Clone, Debug)]
pub struct ControlLoop {
    pub cfg: ControlConfig,
    obs: DiscreteObserver,
    pub state: ControlState,
    t_start: f64,
    /// The triangle reference at the last time it was evaluated at (the tick and the outputs
    /// at the same time need it), keyed by the bits of the time: valid while the reference's
    /// amplitude and period stay those of the configuration the loop was built with (only the
    /// gain G is tuned during a run).
    last_triangle: Cell<Option<(u64, f64)>>,
    /// The shorter of the sample and tick periods, the scale of "due now"
    /// ([`Self::on_events_at`]), computed once (only the gain G is tuned during a run).
    event_scale: f64,
    /// Why the last events that were passed over were ([`Self::on_events_at`]); not part of
    /// the saved state (a run that passes events over ends there).
    passed_over: Option<PassedOver>,
}

/// `k as f64`, bit for bit, through the signed conversion (one instruction on x86-64, where
/// the unsigned one is a branchy sequence) below 2^63, which no sample or tick index reaches.
#[inline(always)]
fn index_f64(k: u64) -> f64 {
    match i64::try_from(k) {
        Ok(i) => i as f64,
        Err(_) => k as f64,
    }
}

/// Relative tolerance for "an event is due now".
const DUE_EPS: f64 = 1e-9;

impl ControlLoop {
    /// Designs the observer (the Riccati solve) and starts the clocks at `t_start`.
    pub fn new(cfg: ControlConfig, t_start: f64) -> Result<Self, DesignError> {
        let obs = DiscreteObserver::design(&cfg.observer, cfg.ts)?;
        let state = ControlState {
            rng: Rng::new(cfg.sensor.seed as i64 as u64),
            next_sample: 0,
            next_tick: 0,
            meas: [0.0; 2],
            xhat: [0.0; 4],
            held_f_em: 0.0,
            held_y: [0.0; 2],
            v_cmd: [0.0; 2],
            saturated: [false; 2],
        };
        Ok(ControlLoop {
            obs,
            state,
            t_start,
            last_triangle: Cell::new(None),
            event_scale: cfg.sensor.ts.min(cfg.ts),
            passed_over: None,
            cfg,
        })
    }

    /// Rebuilds a loop around a saved state (the derived matrices are recomputed).
    pub fn with_state(
        cfg: ControlConfig,
        t_start: f64,
        state: ControlState,
    ) -> Result<Self, DesignError> {
        let mut l = Self::new(cfg, t_start)?;
        l.state = state;
        Ok(l)
    }

    /// The steady-state Kalman gain (eq 19).
    pub fn gain(&self) -> &nalgebra::SMatrix<f64, 4, 2> {
        &self.obs.l
    }

    pub fn t_start(&self) -> f64 {
        self.t_start
    }

    /// The instant of sample `k`: t_start + k sensor.Ts.
    pub fn sample_time(&self, k: u64) -> f64 {
        self.t_start + index_f64(k) * self.cfg.sensor.ts
    }

    /// The instant of tick `k`: t_start + k controller.Ts.
    pub fn tick_time(&self, k: u64) -> f64 {
        self.t_start + index_f64(k) * self.cfg.ts
    }

    /// Checks a restored state against this loop's configuration and start time, with the
    /// clock rule `clocks` ([`ControlState::check`]).
    pub fn check_state(&self, clocks: Clocks) -> Result<(), ControlStateError> {
        self.state.check(&self.cfg, self.t_start, clocks)
    }

    /// The time of the next sample or tick.
    #[inline]
    pub fn next_event(&self) -> f64 {
        let [sample, tick] = self.event_times();
        sample.min(tick)
    }

    /// The instants of the next sample and of the next tick: [`Self::next_event`] is the
    /// earlier, [`Self::on_events_at`] takes them (a step computes them once per substep).
    #[inline(always)]
    pub fn event_times(&self) -> [f64; 2] {
        [
            self.sample_time(self.state.next_sample),
            self.tick_time(self.state.next_tick),
        ]
    }

    fn due(t_event: f64, t: f64, scale: f64) -> bool {
        t_event <= t + DUE_EPS * scale
    }

    /// Whether an event at `t_event` is due at `t`: the test [`Self::on_events_at`] takes
    /// events by, and that a restored state's clocks are checked against.
    #[inline(always)]
    pub fn is_due(&self, t_event: f64, t: f64) -> bool {
        Self::due(t_event, t, self.event_scale)
    }

    /// The reference at time t.
    #[inline]
    pub fn reference(&self, t: f64, f_ref_in: f64) -> f64 {
        if self.cfg.reference_from_input {
            return f_ref_in;
        }
        if let Some((at, f)) = self.last_triangle.get() {
            if at == t.to_bits() {
                return f;
            }
        }
        let f = reference::triangle(self.cfg.reference_amplitude, self.cfg.reference_period, t);
        self.last_triangle.set(Some((t.to_bits(), f)));
        f
    }

    /// The rate of the reference at time t (N/s): the triangle's slope, 0 for the held input.
    pub fn reference_rate(&self, t: f64) -> f64 {
        if self.cfg.reference_from_input {
            0.0
        } else {
            reference::triangle_rate(self.cfg.reference_amplitude, self.cfg.reference_period, t)
        }
    }

    /// The electric force of the linear model, eq 13. Generic so that a dual argument gives
    /// its derivative.
    #[inline]
    pub fn linear_electric_force<T: Scalar>(&self, delta: T, v: [T; 2]) -> T {
        self.cfg.linear_electric_force(delta, v)
    }

    /// Processes the sample and the tick due at time t. `truth` gives the true
    /// [delta, F_int] at t; `v_in` are the open-loop commands, `f_ref_in` the reference input.
    /// Returns false when a sample or an estimate would not be finite ([`Self::on_events_at`]).
    #[inline(always)]
    #[must_use]
    pub fn on_events(&mut self, t: f64, truth: [f64; 2], v_in: [f64; 2], f_ref_in: f64) -> bool {
        self.on_events_at(self.event_times(), t, truth, v_in, f_ref_in)
    }

    /// [`Self::on_events`] with the instants of the next sample and tick,
    /// [`Self::event_times`], already computed (a sample leaves the tick's instant as it is).
    ///
    /// The loop holds only finite values (found by fuzzing: an infinite F_int sampled into it
    /// made every later saved state unrestorable). When the sample or the tick due at t would
    /// produce a value that is not finite, the events due at t are passed over: their clocks
    /// advance, the noise generator has drawn, and nothing else changes; it returns false, and
    /// [`Self::passed_over`] says why. A tick due with the sample checks both at once (eq 16
    /// propagates the sample of the tick before; this one it holds).
    #[inline(always)]
    #[must_use]
    pub fn on_events_at(
        &mut self,
        [t_sample, t_tick]: [f64; 2],
        t: f64,
        truth: [f64; 2],
        v_in: [f64; 2],
        f_ref_in: f64,
    ) -> bool {
        let scale = self.event_scale;
        let sample_due = Self::due(t_sample, t, scale);
        let tick_due = Self::due(t_tick, t, scale);
        let y = if sample_due {
            sensors::sample(&self.cfg.sensor, &mut self.state.rng, truth)
        } else {
            self.state.meas
        };
        let ok = if tick_due {
            self.tick(t_tick, y, v_in, f_ref_in)
        } else {
            // A sum that cannot overflow.
            !(math::zero_if_finite(y[0]) + math::zero_if_finite(y[1])).is_nan()
        };
        if !ok {
            self.pass_over(truth, y);
        } else if sample_due {
            self.state.meas = y;
        }
        self.state.next_sample += u64::from(sample_due);
        self.state.next_tick += u64::from(tick_due);
        ok
    }

    /// Why the last events were passed over ([`Self::on_events_at`]): the sample, when it is
    /// not finite (its true F_int when that is not), else the estimate.
    #[cold]
    #[inline(never)]
    fn pass_over(&mut self, truth: [f64; 2], y: [f64; 2]) {
        self.passed_over = Some(if !truth[1].is_finite() {
            PassedOver::Sample { f_int: truth[1] }
        } else if !(math::zero_if_finite(y[0]) + math::zero_if_finite(y[1])).is_nan() {
            PassedOver::Estimate
        } else {
            PassedOver::Sample { f_int: y[1] }
        });
    }

    /// Why the last events that were passed over were, if any were ([`Self::on_events_at`]).
    pub fn passed_over(&self) -> Option<PassedOver> {
        self.passed_over
    }

    /// One controller tick at `t` from the sample `y` (eqs 16-18). Returns false, with
    /// nothing changed, when the estimate or the electric force it holds would not be finite.
    #[inline(always)]
    fn tick(&mut self, t: f64, y: [f64; 2], v_in: [f64; 2], f_ref_in: f64) -> bool {
        let f_ref = self.reference(t, f_ref_in);
        let st = &self.state;
        let k_l = self.cfg.observer.k_l;
        let x = if st.next_tick == 0 {
            // First tick: start from the measurements, at rest, with eq 14 solved for F_dist.
            V4::new(0.0, y[0], y[1] - k_l * y[0], y[1])
        } else {
            let prev = V4::from(st.xhat);
            self.obs.propagate(&prev, st.held_f_em, st.held_y)
        };
        let (v_max, d) = (self.cfg.v_max, self.cfg.d);
        let (v, sat) = if self.cfg.enabled {
            // Eq 17.
            let f_c = -k_l * x[1] - x[2] + f_ref + self.cfg.g * (f_ref - x[3]);
            // Eq 18: V1 for F_c < 0, V2 for F_c > 0, clamped at V_max.
            let raw = [
                v_max * ((f_c.abs() - f_c) / (2.0 * k_l * (d + x[1]))).sqrt(),
                v_max * ((f_c + f_c.abs()) / (2.0 * k_l * (d - x[1]))).sqrt(),
            ];
            let mut v = [0.0; 2];
            let mut sat = [false; 2];
            for j in 0..2 {
                // NaN (a negative radicand when the estimate leaves the stroke) saturates too.
                if raw[j] <= v_max {
                    v[j] = raw[j];
                } else {
                    v[j] = if f_c == 0.0 { 0.0 } else { v_max };
                    sat[j] = v[j] == v_max;
                }
            }
            (v, sat)
        } else {
            let clamp = |u: f64| u.clamp(0.0, v_max);
            (
                [clamp(v_in[0]), clamp(v_in[1])],
                [v_in[0] > v_max, v_in[1] > v_max],
            )
        };
        // The observer is driven by the force the clamped commands produce (eq 13).
        let held_f_em = self.linear_electric_force(x[1], v);
        // A sum that cannot overflow (`math::zero_if_finite`). The held force stands for x[1],
        // which it contains (NaN when x[1] is not finite, even at zero voltage); the commands
        // are finite whatever the estimate (NaN saturates); the sample is held for the next
        // tick.
        let z = math::zero_if_finite;
        if ((z(x[0]) + z(held_f_em)) + (z(x[2]) + z(x[3])) + (z(y[0]) + z(y[1]))).is_nan() {
            return false;
        }
        let st = &mut self.state;
        st.xhat = [x[0], x[1], x[2], x[3]];
        st.v_cmd = v;
        st.saturated = sat;
        st.held_f_em = held_f_em;
        st.held_y = y;
        true
    }
}

/// Why a controller loop passed its events over ([`ControlLoop::on_events_at`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PassedOver {
    /// The sample is not finite: the true force `f_int` (or, when that is finite, the
    /// sample with its noise) is not.
    Sample { f_int: f64 },
    /// The observer's estimate (eq 16), or the electric force it holds (eq 13), would not be
    /// finite.
    Estimate,
}

impl std::fmt::Display for PassedOver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PassedOver::Sample { f_int } => write!(
                f,
                "the force sensor's sample of F_int = {f_int} is not finite (it is not taken, \
                 and the outputs that are not finite keep their last values): the inputs or \
                 parameters are beyond what the model can evaluate"
            ),
            PassedOver::Estimate => write!(
                f,
                "the observer's estimate est.* (eq 16) would not be finite (the controller \
                 tick is not taken): the inputs or parameters are beyond what the model can \
                 evaluate"
            ),
        }
    }
}

/// How the clocks of a restored controller state must relate to the time of its run
/// ([`ControlState::check`]). `e` below is the due tolerance, 1e-9 of the shorter period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Clocks {
    /// A run stepped to time `t` (Co-Simulation): every sample and tick due at `t` has been
    /// taken, so the next sample and the next tick each lie after `t + e`, and the one before
    /// each was due: at or before `t + e` (within one period of `t`).
    Processed(f64),
    /// A run that stopped at time `t` inside a substep (a Discard at the stroke): the events
    /// at the end of that substep were not reached, so the next ones lie after `t` (the stop
    /// can lie closer than `e` before them), the ones before each at or before `t + e`.
    Stopped(f64),
    /// The events due at `t` are still to be taken (a loop that evaluates them on demand):
    /// the next sample and tick lie at or after `t - e`, the ones before each (if any) at or
    /// before `t + e`.
    Pending(f64),
    /// A run whose time the importer sets (Model Exchange): the time may lie anywhere, even
    /// past a missed event, which the next event update reports. The two clocks only follow
    /// a common instant, the last event update, within one period each, and both have
    /// started (the run takes its first sample and tick at its start).
    EachOther,
}

/// Why a restored controller state is not one the loop could have been in
/// ([`ControlState::check`]). Each names the field of [`ControlState`] and the rule.
#[derive(Clone, Debug, PartialEq)]
pub enum ControlStateError {
    /// The next sample or tick (`what`) at `at` does not lie where `clocks` requires.
    Clock {
        what: &'static str,
        at: f64,
        clocks: Clocks,
    },
    /// The next sample at `sample` and the next tick at `tick` follow no common instant.
    Clocks {
        sample: (u64, f64),
        tick: (u64, f64),
    },
    /// A held value (`field`, e.g. `xhat[2]`) is NaN or infinite.
    NotFinite { field: String, value: f64 },
    /// A voltage command lies outside [0, V_max].
    Command { v_cmd: [f64; 2], v_max: f64 },
    /// `saturated[j]` is set while `v_cmd[j]` is not V_max.
    Saturation {
        j: usize,
        v_cmd: [f64; 2],
        saturated: [bool; 2],
        v_max: f64,
    },
    /// With the controller on, both commands are positive while not both are saturated.
    Reciprocal {
        v_cmd: [f64; 2],
        saturated: [bool; 2],
    },
    /// `held_f_em` is not the electric force of eq 13 at the estimate and the commands.
    HeldForce { held: f64, expected: f64 },
    /// The noise generator's state is unreachable.
    Noise,
}

impl std::fmt::Display for ControlStateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ControlStateError::Clock { what, at, clocks } => {
                let field = if *what == "sample" {
                    "next_sample"
                } else {
                    "next_tick"
                };
                let rule = match clocks {
                    Clocks::Processed(t) => {
                        format!("does not follow the time {t} s within one period")
                    }
                    Clocks::Stopped(t) => format!(
                        "does not follow the time {t} s, where the run stopped, within one period"
                    ),
                    Clocks::Pending(t) => {
                        format!("is neither due at the time {t} s nor within one period after it")
                    }
                    Clocks::EachOther => "is before the first one, at the start".into(),
                };
                write!(f, "the next controller {what} ({field}) at {at} s {rule}")
            }
            ControlStateError::Clocks { sample, tick } => write!(
                f,
                "the next controller sample (next_sample = {}, at {} s) and the next tick \
                 (next_tick = {}, at {} s) do not follow a common instant within one period each",
                sample.0, sample.1, tick.0, tick.1
            ),
            ControlStateError::NotFinite { field, value } => write!(
                f,
                "the controller's {field} = {value} is not finite (a run holds finite samples, \
                 estimates and forces)"
            ),
            ControlStateError::Command { v_cmd, v_max } => write!(
                f,
                "the voltage commands v_cmd = {v_cmd:?} V are outside [0, V_max = {v_max}] V"
            ),
            ControlStateError::Saturation {
                j,
                v_cmd,
                saturated,
                v_max,
            } => write!(
                f,
                "saturated[{j}] = true with v_cmd[{j}] = {} V: a saturated command is V_max = \
                 {v_max} V (commands {v_cmd:?}, saturated {saturated:?})",
                v_cmd[*j]
            ),
            ControlStateError::Reciprocal { v_cmd, saturated } => write!(
                f,
                "v_cmd = {v_cmd:?} V are both positive with saturated = {saturated:?}: \
                 reciprocal activation (eq 18) drives one film at a time, both only when both \
                 saturate"
            ),
            ControlStateError::HeldForce { held, expected } => write!(
                f,
                "held_f_em = {held} N is not the electric force of eq 13 at the estimate xhat[1] \
                 and the commands v_cmd, {expected} N"
            ),
            ControlStateError::Noise => f.write_str(
                "the noise generator's state (rng) is all zero, which xoshiro256++ never reaches",
            ),
        }
    }
}

impl ControlState {
    /// Checks a restored state of a loop with configuration `cfg` started at `t_start`, field
    /// by field, before anything is built from it:
    /// - `rng`: not all zero (the one state xoshiro256++ never reaches);
    /// - `meas`, `xhat`, `held_f_em`, `held_y`: finite. A run holds finite ones: the samples
    ///   are the true position and force of a plant state that is finite wherever a step
    ///   ends (a non-finite one is a Discard at the last finite state), plus finite noise,
    ///   and the observer (eq 16) is a stable linear map of them;
    /// - `v_cmd`: within [0, V_max] (eq 18 clamps them there);
    /// - `saturated`: `saturated[j]` only with `v_cmd[j] = V_max` (a saturated command is
    ///   clamped to V_max, in closed and open loop alike);
    /// - with the controller on (`cfg.enabled`), `v_cmd` both positive only when both are
    ///   saturated: eq 18 drives V1 for F_c < 0 and V2 for F_c > 0;
    /// - `held_f_em`: exactly the electric force of eq 13 at `xhat[1]` and `v_cmd`, which the
    ///   tick computes from them (bit for bit, the same function of the same numbers);
    /// - `next_sample`, `next_tick`: as `clocks` requires.
    ///
    /// `held_y` has no rule beyond finiteness: it is the sample at the last tick, which later
    /// samples may have replaced in `meas`. The observer's covariance is not part of the
    /// state: the observer is the steady-state filter of eq 19, whose covariance (the CARE
    /// solution) and gain are recomputed from the parameters on restore, never read.
    pub fn check(
        &self,
        cfg: &ControlConfig,
        t_start: f64,
        clocks: Clocks,
    ) -> Result<(), ControlStateError> {
        if !self.rng.is_valid() {
            return Err(ControlStateError::Noise);
        }
        let held = [
            ("meas[0]", self.meas[0]),
            ("meas[1]", self.meas[1]),
            ("xhat[0]", self.xhat[0]),
            ("xhat[1]", self.xhat[1]),
            ("xhat[2]", self.xhat[2]),
            ("xhat[3]", self.xhat[3]),
            ("held_f_em", self.held_f_em),
            ("held_y[0]", self.held_y[0]),
            ("held_y[1]", self.held_y[1]),
        ];
        if let Some((field, value)) = held.iter().find(|(_, x)| !x.is_finite()) {
            return Err(ControlStateError::NotFinite {
                field: (*field).into(),
                value: *value,
            });
        }
        let v_max = cfg.v_max;
        if self.v_cmd.iter().any(|v| !(*v >= 0.0 && *v <= v_max)) {
            return Err(ControlStateError::Command {
                v_cmd: self.v_cmd,
                v_max,
            });
        }
        if let Some(j) = (0..2).find(|&j| self.saturated[j] && self.v_cmd[j] != v_max) {
            return Err(ControlStateError::Saturation {
                j,
                v_cmd: self.v_cmd,
                saturated: self.saturated,
                v_max,
            });
        }
        if cfg.enabled && self.v_cmd.iter().all(|&v| v > 0.0) && !self.saturated.iter().all(|&s| s)
        {
            return Err(ControlStateError::Reciprocal {
                v_cmd: self.v_cmd,
                saturated: self.saturated,
            });
        }
        let expected = cfg.linear_electric_force(self.xhat[1], self.v_cmd);
        if self.held_f_em != expected {
            return Err(ControlStateError::HeldForce {
                held: self.held_f_em,
                expected,
            });
        }
        self.check_clocks(cfg, t_start, clocks)
    }

    /// The clock rule of [`ControlState::check`].
    fn check_clocks(
        &self,
        cfg: &ControlConfig,
        t_start: f64,
        clocks: Clocks,
    ) -> Result<(), ControlStateError> {
        let (ts_s, ts_c) = (cfg.sensor.ts, cfg.ts);
        let eps = DUE_EPS * ts_s.min(ts_c);
        // The instants as the loop computes them: t_start + k Ts.
        let at = |k: u64, ts: f64| t_start + k as f64 * ts;
        let clocks_of = [
            ("sample", self.next_sample, ts_s),
            ("tick", self.next_tick, ts_c),
        ];
        // The far side of each rule is "the instant before the next one was due at t", which
        // the loop guarantees in floating point as it stands (it took that one at a time no
        // later than t, and rounding is monotonic): "next <= t + period" is the same in exact
        // arithmetic, but the rounding of t_start + k Ts at large |t_start| or |t| makes two
        // instants one period apart lie further apart than the period plus e.
        let prev_due = |k: u64, ts: f64, t: f64| k >= 1 && at(k - 1, ts) <= t + eps;
        for (what, k, period) in clocks_of {
            let next = at(k, period);
            let ok = match clocks {
                Clocks::Processed(t) => next > t + eps && prev_due(k, period, t),
                Clocks::Stopped(t) => next > t && prev_due(k, period, t),
                Clocks::Pending(t) => next >= t - eps && (k == 0 || prev_due(k, period, t)),
                Clocks::EachOther => k >= 1,
            };
            if !ok {
                return Err(ControlStateError::Clock {
                    what,
                    at: next,
                    clocks,
                });
            }
        }
        // Every rule implies that both clocks follow a common instant (the last time events
        // were taken): each previous instant lies before both next ones.
        let prev = |k: u64, ts: f64| {
            if k == 0 {
                f64::NEG_INFINITY
            } else {
                at(k - 1, ts)
            }
        };
        let (ns, nt) = (self.next_sample, self.next_tick);
        let first_next = at(ns, ts_s).min(at(nt, ts_c));
        // (Written negated so that a NaN instant fails it.)
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let apart = !(prev(ns, ts_s).max(prev(nt, ts_c)) < first_next);
        if apart {
            return Err(ControlStateError::Clocks {
                sample: (ns, at(ns, ts_s)),
                tick: (nt, at(nt, ts_c)),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The index conversion is `k as f64` bit for bit, at small, random, and the largest
    /// indices (both sides of 2^63).
    #[test]
    fn index_conversion_is_as_f64() {
        let mut ks = vec![
            0,
            1,
            2,
            1 << 53,
            (1 << 53) + 1,
            (1 << 63) - 1,
            1 << 63,
            u64::MAX,
        ];
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..10_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            ks.extend([x, x >> 11, x >> 40]);
        }
        for k in ks {
            assert_eq!(index_f64(k).to_bits(), (k as f64).to_bits(), "{k}");
        }
    }

    /// Eq 18 inverts eq 13: the commanded electric force is produced exactly when unsaturated.
    #[test]
    fn reciprocal_activation_inverts_eq_13() {
        let mut l = ControlLoop::new(
            ControlConfig {
                reference_from_input: true,
                ..Default::default()
            },
            0.0,
        )
        .unwrap();
        for f_ref in [-0.8, -0.1, 0.0, 0.3, 0.9] {
            l.state = ControlLoop::new(l.cfg.clone(), 0.0).unwrap().state;
            l.state.meas = [0.0, f_ref];
            assert!(l.on_events(0.0, [0.0, f_ref], [0.0; 2], f_ref));
            let x = l.state.xhat;
            let f_c = -66.5 * x[1] - x[2] + f_ref + 3.0 * (f_ref - x[3]);
            assert!((l.state.held_f_em - f_c).abs() < 1e-12, "{f_ref}");
            assert!(l.state.v_cmd[0] == 0.0 || l.state.v_cmd[1] == 0.0);
        }
        // A force beyond what V_max can give saturates and is reported.
        l.state = ControlLoop::new(l.cfg.clone(), 0.0).unwrap().state;
        assert!(l.on_events(0.0, [0.0, 0.0], [0.0; 2], 5.0));
        assert_eq!(l.state.v_cmd[1], 6700.0);
        assert!(l.state.saturated[1] && !l.state.saturated[0]);
    }

    /// The reference from its one-entry cache is the triangle at that time, bit for bit, at
    /// the time cached and at any other; the input reference bypasses it.
    #[test]
    fn the_cached_reference_is_the_triangle() {
        let l = ControlLoop::new(ControlConfig::default(), 0.0).unwrap();
        for t in [0.0, 1.25, 1.25, 4.5, 0.001, 0.001, 7.3] {
            assert_eq!(l.reference(t, 9.0), reference::triangle(1.5, 6.0, t), "{t}");
            assert_eq!(
                l.last_triangle.get(),
                Some((t.to_bits(), reference::triangle(1.5, 6.0, t)))
            );
        }
        let input = ControlLoop::new(
            ControlConfig {
                reference_from_input: true,
                ..Default::default()
            },
            0.0,
        )
        .unwrap();
        assert_eq!(input.reference(1.25, 9.0), 9.0);
    }

    /// The same seed gives the same samples, however the calls are grouped in time.
    #[test]
    fn samples_follow_the_sample_clock() {
        let cfg = ControlConfig::default();
        let mut a = ControlLoop::new(cfg.clone(), 0.0).unwrap();
        let mut b = ControlLoop::new(cfg, 0.0).unwrap();
        let mut sa = vec![];
        let mut sb = vec![];
        for k in 0..100 {
            let t = k as f64 * 1e-3;
            assert!(a.on_events(t, [0.0, 0.0], [0.0; 2], 0.0));
            sa.push(a.state.meas);
        }
        // b is called at the same event times, plus at off-grid times where nothing is due.
        for k in 0..100 {
            let t = k as f64 * 1e-3;
            assert!(b.on_events(t - 4e-4, [0.0, 0.0], [0.0; 2], 0.0));
            assert!(b.on_events(t, [0.0, 0.0], [0.0; 2], 0.0));
            sb.push(b.state.meas);
        }
        assert_eq!(sa, sb);
        let std = (sa.iter().map(|m| m[1] * m[1]).sum::<f64>() / 100.0).sqrt();
        assert!(std > 0.005 && std < 0.02, "{std}");
    }

    /// A loop after `n` periods of a run at the default configuration, and its time.
    fn run(n: u64, enabled: bool) -> (ControlLoop, f64) {
        let cfg = ControlConfig {
            enabled,
            ..Default::default()
        };
        let mut l = ControlLoop::new(cfg, 0.25).unwrap();
        let mut t = 0.25;
        for k in 0..=n {
            t = l.tick_time(k);
            let truth = [1e-3 * (k as f64).sin(), 0.3 * (k as f64 * 0.1).cos()];
            assert!(l.on_events(t, truth, [1000.0, 8000.0], 0.0));
        }
        (l, t)
    }

    /// A sample whose force is not finite, and a tick whose estimate (eq 16) would not be,
    /// are passed over (found by fuzzing: an infinite F_int sampled into the loop made every
    /// state saved after it unrestorable): on_events says false, the loop keeps every value
    /// it held, its clocks move past the instant, and the state passes the check of a run
    /// that stopped there. The same loop with finite values takes the events.
    /// A sample due alone (sensor.Ts = 0.5 ms, ticks every 1 ms) is checked by itself: a
    /// position or force that is not finite is passed over (the sample's clock advances, the
    /// held sample stays), a finite one is taken.
    #[test]
    fn a_sample_due_alone_that_is_not_finite_is_passed_over() {
        let cfg = ControlConfig {
            sensor: crate::control::sensors::SensorParams {
                ts: 5e-4,
                ..Default::default()
            },
            ..Default::default()
        };
        let mut l = ControlLoop::new(cfg, 0.0).unwrap();
        assert!(l.on_events(0.0, [0.0, 0.1], [0.0; 2], 0.0));
        let t = l.next_event();
        assert!(t < l.tick_time(1), "a sample alone at {t}");
        for truth in [[f64::INFINITY, 0.1], [0.0, f64::NAN], [-f64::INFINITY, 0.1]] {
            let mut m = l.clone();
            assert!(!m.on_events(t, truth, [0.0; 2], 0.0), "{truth:?}");
            assert_eq!(m.state.meas, l.state.meas, "{truth:?}");
            assert_eq!(m.state.next_sample, l.state.next_sample + 1);
            assert_eq!(m.state.next_tick, l.state.next_tick);
        }
        let mut m = l.clone();
        assert!(m.on_events(t, [1e-3, 0.2], [0.0; 2], 0.0));
        assert_ne!(m.state.meas, l.state.meas);
    }

    #[test]
    fn a_sample_or_an_estimate_that_is_not_finite_is_passed_over() {
        let (l, _) = run(3, true);
        let t_next = l.tick_time(4);
        assert!(l.clone().on_events(t_next, [0.0, 0.3], [0.0; 2], 0.0));
        for bad in [f64::INFINITY, f64::NAN, -f64::INFINITY] {
            let mut m = l.clone();
            assert!(!m.on_events(t_next, [0.0, bad], [0.0; 2], 0.0), "{bad}");
            assert_eq!(
                (m.state.meas, m.state.xhat, m.state.v_cmd, m.state.held_f_em),
                (l.state.meas, l.state.xhat, l.state.v_cmd, l.state.held_f_em),
                "{bad}: the loop changed"
            );
            assert!(m.next_event() > t_next, "{bad}: the clocks did not move");
            assert_eq!(m.check_state(Clocks::Stopped(t_next)), Ok(()), "{bad}");
            assert!(
                matches!(m.passed_over(), Some(PassedOver::Sample { f_int }) if f_int.to_bits() == bad.to_bits()),
                "{bad}: {:?}",
                m.passed_over()
            );
        }
        // An estimate that overflows: held values of f64::MAX propagated by eq 16.
        let mut m = l.clone();
        m.state.xhat = [f64::MAX; 4];
        m.state.held_y = [f64::MAX; 2];
        let before = m.state.clone();
        assert!(!m.on_events(t_next, [0.0, 0.3], [0.0; 2], 0.0));
        assert_eq!(
            m.state.xhat, before.xhat,
            "an estimate that is not finite was kept"
        );
        assert_eq!(m.state.v_cmd, before.v_cmd);
        assert!(m.next_event() > t_next);
        assert_eq!(m.passed_over(), Some(PassedOver::Estimate));
    }

    fn refused(l: &ControlLoop, clocks: Clocks) -> (ControlStateError, String) {
        let e = l.check_state(clocks).expect_err("refused");
        let text = e.to_string();
        (e, text)
    }

    /// Every state a run reaches passes, under each clock rule that fits how it was reached,
    /// in closed and open loop (saturated commands included).
    #[test]
    fn states_of_a_run_pass() {
        for enabled in [true, false] {
            for n in [0, 1, 7, 40] {
                let (l, t) = run(n, enabled);
                assert_eq!(l.check_state(Clocks::Processed(t)), Ok(()), "{n}");
                assert_eq!(l.check_state(Clocks::Stopped(t)), Ok(()), "{n}");
                // Whatever the time (Model Exchange, past a missed event), the clocks still
                // follow each other; a stepped run at a later time would have taken them.
                assert_eq!(l.check_state(Clocks::EachOther), Ok(()), "{n}");
                assert!(l.check_state(Clocks::Processed(t + 0.01)).is_err());
            }
        }
        let (l, _) = run(3, false);
        assert!(l.state.saturated[1] && l.state.v_cmd[1] == l.cfg.v_max);
        // A loop that evaluates the events due now on demand: before they are taken.
        let fresh = ControlLoop::new(ControlConfig::default(), 0.25).unwrap();
        assert_eq!(fresh.check_state(Clocks::Pending(0.25)), Ok(()));
        // ... or with them taken already: the next ones one period on, the bound included.
        assert_eq!(fresh.check_state(Clocks::Pending(0.25 - 1e-3)), Ok(()));
    }

    /// rng: the all-zero generator state is refused, naming the field.
    #[test]
    fn rule_rng_not_all_zero() {
        let (mut l, t) = run(5, true);
        l.state.rng = Rng::zero_for_tests();
        let (e, text) = refused(&l, Clocks::Processed(t));
        assert_eq!(e, ControlStateError::Noise);
        assert!(text.contains("(rng) is all zero"), "{text}");
    }

    /// meas, xhat, held_f_em, held_y: finite, each named with its index.
    #[test]
    fn rule_held_values_finite() {
        type Field = fn(&mut ControlState) -> &mut f64;
        let fields: [(&str, Field); 6] = [
            ("meas[1]", |s| &mut s.meas[1]),
            ("xhat[0]", |s| &mut s.xhat[0]),
            ("xhat[3]", |s| &mut s.xhat[3]),
            ("held_f_em", |s| &mut s.held_f_em),
            ("held_y[0]", |s| &mut s.held_y[0]),
            ("held_y[1]", |s| &mut s.held_y[1]),
        ];
        for (name, field) in fields {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let (mut l, t) = run(5, true);
                *field(&mut l.state) = bad;
                let (e, text) = refused(&l, Clocks::Processed(t));
                assert!(
                    matches!(&e, ControlStateError::NotFinite { field, .. } if field == name),
                    "{name}: {e:?}"
                );
                assert!(
                    text.contains(&format!("{name} = {bad} is not finite")),
                    "{text}"
                );
            }
        }
    }

    /// v_cmd: within [0, V_max].
    #[test]
    fn rule_commands_in_range() {
        for bad in [-1.0, 6700.5, f64::NAN] {
            let (mut l, t) = run(5, true);
            l.state.v_cmd[0] = bad;
            let (e, text) = refused(&l, Clocks::Processed(t));
            assert!(matches!(e, ControlStateError::Command { .. }), "{e:?}");
            assert!(
                text.contains("v_cmd") && text.contains("outside [0, V_max"),
                "{text}"
            );
        }
    }

    /// saturated: a saturated command is V_max.
    #[test]
    fn rule_saturation_agrees_with_the_command() {
        let (mut l, t) = run(5, false);
        assert!(l.state.saturated[1]);
        l.state.v_cmd[1] = 6000.0;
        l.state.held_f_em = l.cfg.linear_electric_force(l.state.xhat[1], l.state.v_cmd);
        let (e, text) = refused(&l, Clocks::Processed(t));
        assert!(
            matches!(e, ControlStateError::Saturation { j: 1, .. }),
            "{e:?}"
        );
        assert!(
            text.contains("saturated[1] = true with v_cmd[1] = 6000 V"),
            "{text}"
        );
    }

    /// v_cmd with the controller on: both positive only when both saturate (eq 18).
    #[test]
    fn rule_reciprocal_activation() {
        let (mut l, t) = run(5, true);
        l.state.v_cmd = [100.0, 200.0];
        l.state.saturated = [false, false];
        l.state.held_f_em = l.cfg.linear_electric_force(l.state.xhat[1], l.state.v_cmd);
        let (e, text) = refused(&l, Clocks::Processed(t));
        assert!(matches!(e, ControlStateError::Reciprocal { .. }), "{e:?}");
        assert!(text.contains("reciprocal activation (eq 18)"), "{text}");
        // Both saturated (a NaN force command saturates both) is a state a run can reach.
        l.state.v_cmd = [6700.0, 6700.0];
        l.state.saturated = [true, true];
        l.state.held_f_em = l.cfg.linear_electric_force(l.state.xhat[1], l.state.v_cmd);
        assert_eq!(l.check_state(Clocks::Processed(t)), Ok(()));
    }

    /// held_f_em: the force of eq 13 at xhat[1] and v_cmd, exactly.
    #[test]
    fn rule_held_force_is_eq_13() {
        let (mut l, t) = run(5, true);
        l.state.held_f_em = l.state.held_f_em * (1.0 + 1e-15) + 1e-300;
        let (e, text) = refused(&l, Clocks::Processed(t));
        assert!(matches!(e, ControlStateError::HeldForce { .. }), "{e:?}");
        assert!(
            text.contains("held_f_em = ") && text.contains("eq 13"),
            "{text}"
        );
    }

    /// next_sample, next_tick: where each clock rule puts them, and following each other.
    #[test]
    fn rule_clocks() {
        let (l, t) = run(5, true);
        for (clocks, field) in [
            (Clocks::Processed(t), "next_sample"),
            (Clocks::Stopped(t), "next_sample"),
            (Clocks::Pending(t), "next_sample"),
        ] {
            let mut m = l.clone();
            m.state.next_sample += 2;
            let (e, text) = refused(&m, clocks);
            assert!(
                matches!(e, ControlStateError::Clock { what: "sample", .. }),
                "{e:?}"
            );
            assert!(text.contains(field), "{text}");
        }
        let mut m = l.clone();
        m.state.next_tick -= 1;
        let (_, text) = refused(&m, Clocks::Processed(t));
        assert!(
            text.contains("(next_tick)") && text.contains("does not follow"),
            "{text}"
        );
        // Model Exchange: the time is free, the clocks are not.
        let mut m = l.clone();
        m.state.next_tick += 3;
        let (e, text) = refused(&m, Clocks::EachOther);
        assert!(matches!(e, ControlStateError::Clocks { .. }), "{e:?}");
        assert!(text.contains("do not follow a common instant"), "{text}");
        // A next instant due at t exactly (next = t + 1e-9 of the period, in floating point):
        // the loop takes events due at t, so a stepped run to t cannot hold it pending.
        let next = l
            .sample_time(l.state.next_sample)
            .min(l.tick_time(l.state.next_tick));
        let eps = DUE_EPS * l.cfg.ts.min(l.cfg.sensor.ts);
        let t_due = (-4..=4)
            .map(|i| next - eps + i as f64 * f64::EPSILON * next)
            .find(|&t| t + eps == next)
            .expect("a time with t + eps == next");
        assert!(l.check_state(Clocks::Processed(t_due)).is_err());
        assert!(ControlLoop::due(next, t_due, l.cfg.ts.min(l.cfg.sensor.ts)));
        // A run stops strictly before the end of its substep, where the next events lie.
        assert!(l.check_state(Clocks::Stopped(next)).is_err());
        // One instant for both clocks (equal periods): the tick at it taken, the sample not.
        let mut m = l.clone();
        m.state.next_tick = m.state.next_sample + 1;
        assert_eq!(
            m.tick_time(m.state.next_tick - 1),
            m.sample_time(m.state.next_sample)
        );
        let (e, _) = refused(&m, Clocks::EachOther);
        assert!(matches!(e, ControlStateError::Clocks { .. }), "{e:?}");
        let mut m = l.clone();
        m.state.next_sample = 0;
        m.state.next_tick = 0;
        let (e, _) = refused(&m, Clocks::EachOther);
        assert!(matches!(e, ControlStateError::Clock { .. }), "{e:?}");
    }

    /// The clocks a run holds at any time a step can end, at large and negative start times
    /// (found by fuzzing at t_start = 1,647,098 s; the negative ones by review): at each of
    /// 2,000 times near t, the first instant not due at t is the next one, and the state
    /// passes the rules of a stepped and of a stopped run; one index later is refused (the
    /// previous one, still ahead, cannot have been taken). The instants t_start + k Ts are
    /// rounded at the magnitude of t_start and t, so "next <= t + period" would refuse some.
    #[test]
    fn clocks_of_runs_at_large_and_negative_start_times_pass() {
        let mut refused = vec![];
        for (t_start, ts, near) in [
            (1_647_098.0, 1e-3, 1_647_098.5),
            (1e9, 1e-3, 1e9 + 3.0),
            (-86_400.0, 1e-3, -200.0),
            (-3_600.0, 1e-4, -20.0),
            (-1e9, 1e-3, -1e9 + 7.0),
        ] {
            let mut cfg = ControlConfig {
                ts,
                ..Default::default()
            };
            cfg.sensor.ts = ts;
            let l = ControlLoop::new(cfg, t_start).unwrap();
            let eps = DUE_EPS * ts;
            let mut refused_before = 0;
            let k_near = ((near - t_start) / ts) as u64;
            for j in 0..2_000u64 {
                // A step that ends on an instant, or anywhere (a master's own sums).
                let t = if j % 2 == 0 {
                    l.tick_time(k_near + j / 2)
                } else {
                    near + j as f64 * 0.37e-3
                };
                // The loop's own arithmetic: the first index whose instant is not due at t.
                let mut k = ((t - t_start) / ts).floor().max(0.0) as u64;
                while l.tick_time(k) <= t + eps {
                    k += 1;
                }
                while k > 1 && l.tick_time(k - 1) > t + eps {
                    k -= 1;
                }
                let mut m = l.clone();
                m.state.next_sample = k;
                m.state.next_tick = k;
                let at = (t_start, t, k);
                assert_eq!(m.check_state(Clocks::Processed(t)), Ok(()), "{at:?}");
                assert_eq!(m.check_state(Clocks::Stopped(t)), Ok(()), "{at:?}");
                let next = m.tick_time(k);
                refused_before += usize::from(next > t + ts + eps);
                m.state.next_sample = k + 1;
                assert!(m.check_state(Clocks::Processed(t)).is_err(), "{at:?}");
            }
            refused.push(refused_before);
        }
        // The rule of before ("next <= t + period + e") refused some of them at 1.6e6 s and
        // at the negative start times.
        assert!(
            refused[0] > 0 && refused[2] > 0 && refused[3] > 0,
            "{refused:?}"
        );
    }
}
