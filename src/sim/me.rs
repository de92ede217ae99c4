//! The run in Model Exchange form: the continuous states, their right-hand side, the event
//! indicators of the stroke, and the sampled parts (sensors, controller ticks, driver
//! commands) as time events. The host's integrator advances the states; this module only
//! evaluates.
//!
//! State vector (all modes, fixed length [`N_STATES`]):
//! `[delta, delta_dot, h_11, h_12, h_21, h_22, V_1, V_2]`.
//! - `h_ji` are the QLV states of eq 8 (film j, Prony term i); always integrated.
//! - `V_j` are the driver outputs (12 Hz low-pass); integrated when `driver.enabled`, else
//!   held at their initial values (derivative 0) while the films see the clamped command.
//! - `delta, delta_dot` are integrated in force mode (m delta_ddot = F_ext - F_act, eq 12
//!   with eq 14 in nonlinear form). In profile and position mode the motion is imposed, so
//!   they are held at their initial values (derivative 0) and the physics uses the profile or
//!   `delta_in`, `delta_dot_in`. Model Exchange gives no input derivatives, so in position
//!   mode delta_ddot is 0 and F_int = F_act.

use super::{MotionMode, Outputs, Simulation};
use crate::control::PassedOver;
use crate::model::dual::{Dual, Scalar};
use crate::model::qlv;
use crate::model::{StrokeError, FILMS, PRONY};

/// Number of continuous states.
pub const N_STATES: usize = 2 + FILMS * PRONY + FILMS;
/// Number of event indicators: the two ends of the stroke, d - delta and d + delta.
pub const N_EVENT_INDICATORS: usize = 2;

/// Index of the first QLV state and of the first driver voltage in the state vector.
const H0: usize = 2;
const V0: usize = H0 + FILMS * PRONY;

/// Nominal magnitudes of the states (m, m/s, N, V): the stroke, a typical speed, a typical
/// QLV force, the voltage range. A nominal is positive (FMI 2.0 section 3.2.2): where the
/// stroke or V_max set so far is not a positive finite number (they are checked only when
/// initialization ends, and the nominals may be asked before), the FMU has no information and
/// gives 1.0, as the standard says.
pub fn nominals(v_max: f64, d: f64) -> [f64; N_STATES] {
    let known = |x: f64| if x > 0.0 && x.is_finite() { x } else { 1.0 };
    let mut n = [1.0; N_STATES];
    n[0] = known(d);
    n[1] = 0.1;
    for x in n.iter_mut().take(V0).skip(H0) {
        *x = 1.0;
    }
    for x in n.iter_mut().skip(V0) {
        *x = known(v_max);
    }
    n
}

/// The continuous inputs of the right-hand side (V, V, m, m/s, N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeInputs<T> {
    pub v_in: [T; FILMS],
    pub delta_in: T,
    pub delta_dot_in: T,
    pub f_ext: T,
}

/// The continuous outputs at one instant, generic for their partial derivatives.
#[derive(Clone, Copy, Debug)]
pub struct ContinuousOutputs<T> {
    pub delta: T,
    pub delta_dot: T,
    pub delta_ddot: T,
    pub f_int: T,
    pub f_act: T,
    pub f_s: T,
    pub v: [T; FILMS],
    pub f_em: [T; FILMS],
    pub f_ve: [T; FILMS],
    pub f_dist: T,
}

/// One evaluation: the state derivatives and the continuous outputs.
#[derive(Clone, Copy, Debug)]
pub struct Evaluation<T> {
    pub der: [T; N_STATES],
    pub out: ContinuousOutputs<T>,
}

/// What an event update found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EventResult {
    /// Samples and ticks due now were processed; the next one is at `next`.
    Continue { next: f64 },
    /// The master integrated past a time event (nextEventTime) without stopping there:
    /// nothing was processed.
    MissedEvent { event: f64 },
    /// The stroke end was reached: the run ends here.
    StrokeLeft(StrokeError),
    /// The controller passed the events due now over (a sample or estimate would not have
    /// been finite): the run ends here.
    PassedOver(PassedOver),
}

/// A command clamped to [0, v_max]; its partial derivative passes only strictly inside.
fn clamp<T: Scalar>(u: T, v_max: f64) -> T {
    let x = u.value();
    if x < 0.0 {
        T::cst(0.0)
    } else if x > v_max {
        T::cst(v_max)
    } else {
        u
    }
}

impl Simulation {
    /// The continuous state vector.
    pub fn me_states(&self) -> [f64; N_STATES] {
        let p = &self.state.plant;
        let mut x = [0.0; N_STATES];
        x[0] = p.delta;
        x[1] = p.delta_dot;
        for j in 0..FILMS {
            for i in 0..PRONY {
                x[H0 + j * PRONY + i] = p.h[j][i];
            }
            x[V0 + j] = p.v[j];
        }
        x
    }

    /// Sets the continuous state vector (values were checked finite by the caller).
    pub fn set_me_states(&mut self, x: &[f64; N_STATES]) {
        let p = &mut self.state.plant;
        p.delta = x[0];
        p.delta_dot = x[1];
        for j in 0..FILMS {
            for i in 0..PRONY {
                p.h[j][i] = x[H0 + j * PRONY + i];
            }
            p.v[j] = x[V0 + j];
        }
    }

    /// Sets the time of the run (Model Exchange: the host's integrator owns it).
    pub fn set_me_time(&mut self, t: f64) {
        self.state.time = t;
    }

    /// The right-hand side and the continuous outputs at the current time for states `x`
    /// and inputs `u`. Generic: with dual numbers it gives the directional derivative along
    /// the seeds of `x` and `u`.
    pub fn me_eval<T: Scalar>(
        &self,
        x: [T; N_STATES],
        u: &MeInputs<T>,
    ) -> Result<Evaluation<T>, StrokeError> {
        let p = &self.cfg.params;
        let plant = &self.plant;
        let t = self.state.time;
        let cmd: [T; FILMS] = if self.cfg.control.enabled {
            self.ctl.state.v_cmd.map(|c| clamp(T::cst(c), p.v_max))
        } else {
            u.v_in.map(|c| clamp(c, p.v_max))
        };
        let driven = p.driver.enabled;
        let mut v = cmd;
        if driven {
            for (j, vj) in v.iter_mut().enumerate() {
                *vj = x[V0 + j];
            }
        }
        // The motion: integrated (force), or imposed with its acceleration.
        let (delta, delta_dot, imposed_accel) = match self.cfg.mode {
            MotionMode::Force => (x[0], x[1], None),
            MotionMode::Profile => {
                let k = Self::sine(&self.cfg).kinematics(t);
                (T::cst(k[0]), T::cst(k[1]), Some(T::cst(k[2])))
            }
            MotionMode::Position => (u.delta_in, u.delta_dot_in, Some(T::cst(0.0))),
        };
        let xf = plant.film_coordinates(delta);
        let mut h = [[T::cst(0.0); PRONY]; FILMS];
        for (j, hj) in h.iter_mut().enumerate() {
            for (i, hji) in hj.iter_mut().enumerate() {
                *hji = x[H0 + j * PRONY + i];
            }
        }
        let mut fe = [T::cst(0.0); FILMS];
        let mut ke = [T::cst(0.0); FILMS];
        for j in 0..FILMS {
            (fe[j], ke[j]) = plant.film.elastic_force_and_stiffness(xf[j]);
        }
        let f = plant.assemble(xf, fe, h, v)?;
        let mut der = [T::cst(0.0); N_STATES];
        // eq 8: film 2's coordinate moves as -delta.
        let rate = [delta_dot, -delta_dot];
        let c = p.qlv.c();
        for j in 0..FILMS {
            let dh = qlv::rates(h[j], c, p.qlv.nu, ke[j], rate[j]);
            for i in 0..PRONY {
                der[H0 + j * PRONY + i] = dh[i];
            }
            if driven {
                der[V0 + j] = (cmd[j] - v[j]) * (2.0 * std::f64::consts::PI * p.driver.f_c);
            }
        }
        let (delta_ddot, f_int) = match imposed_accel {
            None => {
                let a = (u.f_ext - f.f_act) / p.m;
                der[0] = x[1];
                der[1] = a;
                (a, u.f_ext)
            }
            Some(a) => (a, a * p.m + f.f_act),
        };
        let obs = &self.cfg.control.observer;
        let f_dist =
            f_int - delta_ddot * obs.m - delta * obs.k_l - self.ctl.linear_electric_force(delta, v);
        Ok(Evaluation {
            der,
            out: ContinuousOutputs {
                delta,
                delta_dot,
                delta_ddot,
                f_int,
                f_act: f.f_act,
                f_s: f.f_s,
                v,
                f_em: f.f_em,
                f_ve: f.f_ve,
                f_dist,
            },
        })
    }

    /// The inputs of the right-hand side from the held inputs of the step.
    fn me_inputs(inputs: &super::Inputs) -> MeInputs<f64> {
        MeInputs {
            v_in: inputs.v_cmd,
            delta_in: inputs.delta.c[0],
            delta_dot_in: inputs.delta_dot.c[0],
            f_ext: inputs.f_ext.c[0],
        }
    }

    /// The state derivatives at the current time and states.
    pub fn me_derivatives(&self, inputs: &super::Inputs) -> Result<[f64; N_STATES], StrokeError> {
        Ok(self
            .me_eval(self.me_states(), &Self::me_inputs(inputs))?
            .der)
    }

    /// Forward-mode directional derivative: the evaluation with the states seeded by `dx` and
    /// the inputs by `du`.
    pub fn me_directional(
        &self,
        inputs: &super::Inputs,
        dx: &[f64; N_STATES],
        du: &MeInputs<f64>,
    ) -> Result<Evaluation<Dual>, StrokeError> {
        let x0 = self.me_states();
        let u0 = Self::me_inputs(inputs);
        let mut x = [Dual::new(0.0, 0.0); N_STATES];
        for k in 0..N_STATES {
            x[k] = Dual::new(x0[k], dx[k]);
        }
        let u = MeInputs {
            v_in: [
                Dual::new(u0.v_in[0], du.v_in[0]),
                Dual::new(u0.v_in[1], du.v_in[1]),
            ],
            delta_in: Dual::new(u0.delta_in, du.delta_in),
            delta_dot_in: Dual::new(u0.delta_dot_in, du.delta_dot_in),
            f_ext: Dual::new(u0.f_ext, du.f_ext),
        };
        self.me_eval(x, &u)
    }

    /// All outputs at the current time and states (Model Exchange); the sampled ones are
    /// those held by the last event.
    pub fn me_outputs(&self, inputs: &super::Inputs) -> Outputs {
        let mut o = match self.me_eval(self.me_states(), &Self::me_inputs(inputs)) {
            Ok(e) => {
                let c = e.out;
                Outputs {
                    delta: c.delta,
                    delta_dot: c.delta_dot,
                    delta_ddot: c.delta_ddot,
                    f_int: c.f_int,
                    f_act: c.f_act,
                    f_s: c.f_s,
                    v: c.v,
                    f_em: c.f_em,
                    f_ve: c.f_ve,
                    f_dist: c.f_dist,
                    ..Outputs::default()
                }
            }
            // Outside the mechanism's range: only the position is known.
            Err(_) => Outputs {
                delta: f64::NAN,
                ..Outputs::default()
            },
        };
        self.fill_sampled(&mut o, inputs);
        o
    }

    /// The effective position at the current time: the state, the profile or delta_in.
    fn me_position(&self, inputs: &super::Inputs) -> f64 {
        match self.cfg.mode {
            MotionMode::Force => self.state.plant.delta,
            MotionMode::Profile => Self::sine(&self.cfg).kinematics(self.state.time)[0],
            MotionMode::Position => Self::me_inputs(inputs).delta_in,
        }
    }

    /// The event indicators d - delta and d + delta: both positive inside the stroke.
    pub fn me_event_indicators(&self, inputs: &super::Inputs) -> [f64; N_EVENT_INDICATORS] {
        let d = self.cfg.params.d;
        let delta = self.me_position(inputs);
        [d - delta, d + delta]
    }

    /// The time of the next sample or controller tick.
    pub fn me_next_event(&self) -> f64 {
        self.ctl.next_event()
    }

    /// The time event the integrator has passed without stopping at it: the next sample or
    /// tick when it lies before the current time (by more than a relative 1e-9 of the step),
    /// else None.
    pub fn me_passed_event(&self) -> Option<f64> {
        let next = self.ctl.next_event();
        (next < self.state.time - 1e-9 * self.cfg.max_step).then_some(next)
    }

    /// Event mode: ends the run if the stroke end is reached (an indicator at or below a
    /// relative 1e-9 of d), else takes the samples and ticks due now, with the true position
    /// and force of the current states.
    pub fn me_event_update(&mut self, inputs: &super::Inputs) -> EventResult {
        let d = self.cfg.params.d;
        let z = self.me_event_indicators(inputs);
        if z.iter().any(|&zi| zi.is_nan() || zi <= 1e-9 * d) {
            let delta = self.me_position(inputs);
            return EventResult::StrokeLeft(StrokeError::OutOfStroke { delta, d });
        }
        if let Some(event) = self.me_passed_event() {
            return EventResult::MissedEvent { event };
        }
        let t = self.state.time;
        let eps = 1e-9 * self.cfg.max_step;
        let next = self.ctl.next_event();
        if next <= t + eps {
            let o = self.me_outputs(inputs);
            // A sample or estimate that is not finite is not taken: the run ends instead.
            if !self
                .ctl
                .on_events(t, [o.delta, o.f_int], inputs.v_cmd, inputs.f_ref)
            {
                return EventResult::PassedOver(
                    self.ctl.passed_over().unwrap_or(PassedOver::Estimate),
                );
            }
        }
        EventResult::Continue {
            next: self.ctl.next_event(),
        }
    }
}
