//! The agonist-antagonist actuator: force assembly (eq 12), HV drivers, and the substep
//! integrators of the nonlinear dynamics (the nonlinear form of eq 14) for imposed motion and
//! for force-driven motion.

use super::dual::Scalar;
use super::film::Film;
use super::params::Params;
use super::qlv::{self, QlvStepFactors, GAUSS_NODES};
use super::spring::{AssemblyError, SliderCrank};
use super::{FILMS, PRONY};
use crate::math;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Why the plant cannot be at a position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StrokeError {
    /// |delta| reached the frame: the platform would touch a ring (m).
    OutOfStroke { delta: f64, d: f64 },
    /// The bias-spring mechanism does not assemble.
    Assembly(AssemblyError),
    /// The state became NaN or infinite.
    NonFinite,
    /// The time can no longer resolve a substep (floating point).
    TimeResolution,
}

impl std::fmt::Display for StrokeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StrokeError::OutOfStroke { delta, d } => {
                write!(f, "delta = {delta} m leaves the stroke |delta| < d = {d} m")
            }
            StrokeError::Assembly(e) => e.fmt(f),
            StrokeError::NonFinite => write!(f, "the plant state became NaN or infinite"),
            StrokeError::TimeResolution => {
                write!(f, "the time cannot advance by a substep in floating point")
            }
        }
    }
}

impl From<AssemblyError> for StrokeError {
    fn from(e: AssemblyError) -> Self {
        StrokeError::Assembly(e)
    }
}

/// The continuous state of the plant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// Output position from the central location (m).
    pub delta: f64,
    /// Output velocity (m/s).
    pub delta_dot: f64,
    /// QLV states h_i of film 1 and film 2 (N), eq 8.
    pub h: [[f64; 2]; 2],
    /// Applied voltages after the drivers (V).
    pub v: [f64; 2],
}

impl PlantState {
    /// Every component is a finite number: 0 x is (+ or -) 0 for a finite x and NaN for an
    /// infinite or NaN one, and a sum of zeros is 0 (one test instead of eight).
    #[inline]
    pub fn is_finite(&self) -> bool {
        let [[a, b], [c, e]] = self.h;
        let z = crate::math::zero_if_finite;
        (z(self.delta) + z(self.delta_dot))
            + (z(a) + z(b))
            + (z(c) + z(e))
            + (z(self.v[0]) + z(self.v[1]))
            == 0.0
    }
}

/// The forces of eq 12 at one instant.
#[derive(Clone, Copy, Debug)]
pub struct Forces<T> {
    /// Total actuator force F_act (N).
    pub f_act: T,
    /// Bias spring force F_s(d + delta) (N).
    pub f_s: T,
    /// Maxwell forces of film 1 and 2 (N).
    pub f_em: [T; 2],
    /// Viscoelastic forces of film 1 and 2 (N).
    pub f_ve: [T; 2],
}

/// A polynomial input over a step: `u(t) = c0 + c1 (t - t0) + c2 (t - t0)^2 / 2`.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct InputPoly {
    pub t0: f64,
    pub c: [f64; 3],
}

impl InputPoly {
    pub fn held(t0: f64, v: f64) -> Self {
        InputPoly {
            t0,
            c: [v, 0.0, 0.0],
        }
    }
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        let s = t - self.t0;
        self.c[0] + s * (self.c[1] + 0.5 * s * self.c[2])
    }
    #[inline]
    pub fn rate(&self, t: f64) -> f64 {
        self.c[1] + (t - self.t0) * self.c[2]
    }
    #[inline]
    pub fn accel(&self) -> f64 {
        self.c[2]
    }
}

/// An imposed output motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// delta(t) = amplitude sin(omega t): the paper's test bench.
    Sine { amplitude: f64, omega: f64 },
    /// delta and delta_dot from the master's inputs (held, or extrapolated with derivatives).
    Inputs {
        delta: InputPoly,
        delta_dot: InputPoly,
    },
}

impl Motion {
    /// Position, velocity, acceleration and jerk at time t.
    #[inline]
    pub fn kinematics(&self, t: f64) -> [f64; 4] {
        match *self {
            Motion::Sine { amplitude, omega } => {
                let (s, c) = math::sin_cos(omega * t);
                Self::sine_kinematics(amplitude, omega, s, c)
            }
            Motion::Inputs { delta, delta_dot } => [
                delta.at(t),
                delta_dot.at(t),
                delta_dot.rate(t),
                delta_dot.accel(),
            ],
        }
    }
    /// The kinematics of the sine `amplitude sin(omega t)` from `s = sin(omega t)` and
    /// `c = cos(omega t)`.
    #[inline]
    pub fn sine_kinematics(amplitude: f64, omega: f64, s: f64, c: f64) -> [f64; 4] {
        let w2 = omega * omega;
        [
            amplitude * s,
            amplitude * omega * c,
            -amplitude * w2 * s,
            -amplitude * w2 * omega * c,
        ]
    }

    #[inline]
    fn position(&self, t: f64) -> f64 {
        match *self {
            Motion::Sine { amplitude, omega } => amplitude * math::sin(omega * t),
            Motion::Inputs { delta, .. } => delta.at(t),
        }
    }
}

/// What the caller of [`Plant::step_imposed_with`] knows about an imposed-motion substep
/// before it: computed once per run or carried over from the previous substep.
#[derive(Clone, Copy, Debug)]
pub struct ImposedSubstep<'a> {
    /// Position and velocity at the end of the substep.
    pub end: [f64; 2],
    /// The QLV factors of its length.
    pub fac: &'a QlvStepFactors,
    /// The drivers' decay factor over it, [`Plant::driver_decay`].
    pub decay: f64,
    /// The elastic forces at its start ([`Plant::elastic_forces`] of the state's delta),
    /// when known.
    pub fe_start: Option<[f64; FILMS]>,
    /// The positions at the Gauss nodes t0 + s_k dt, when known (the profile's, by angle
    /// addition from its sine and cosine at t0); else `motion` gives them.
    pub nodes: Option<[f64; 3]>,
}

/// The plant: parameters plus the derived constants of its parts.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    pub params: Params,
    pub film: Film,
    pub spring: SliderCrank,
    c0: f64,
    c: [f64; 2],
    nu: [f64; 2],
    /// Driver cut-off, 2 pi f_c (rad/s).
    omega_c: f64,
    /// The bias spring assembles, with a margin, at every x = d + delta of the stroke
    /// |delta| <= d: then [`Self::check_stroke`] needs only |delta| < d.
    assembles_over_stroke: bool,
}

/// The intervals over the stroke at whose ends F_e is sampled for the QLV limits of eq 8
/// ([`Plant::qlv_state_limits`]).
const QLV_SAMPLES: usize = 4096;

impl Plant {
    pub fn new(params: Params) -> Self {
        Plant {
            film: Film::new(&params),
            spring: SliderCrank::new(&params),
            c0: params.qlv.c0,
            c: params.qlv.c(),
            nu: params.qlv.nu,
            omega_c: 2.0 * PI * params.driver.f_c,
            assembles_over_stroke: SliderCrank::new(&params)
                .assembles_with_margin(0.0, 2.0 * params.d),
            params,
        }
    }

    /// Whether the bias spring assembles over the whole stroke with a margin, so that the
    /// stroke check is |delta| < d alone.
    pub fn assembles_over_stroke(&self) -> bool {
        self.assembles_over_stroke
    }

    /// The relaxed state at rest at `delta` with the drivers at 0 V.
    pub fn relaxed_state(&self, delta: f64, delta_dot: f64) -> PlantState {
        PlantState {
            delta,
            delta_dot,
            h: [[0.0; 2]; 2],
            v: [0.0; 2],
        }
    }

    /// Decay factors of a QLV substep of length dt.
    pub fn qlv_factors(&self, dt: f64) -> QlvStepFactors {
        QlvStepFactors::new(self.nu, dt)
    }

    /// A voltage command clamped to [0, V_max].
    #[inline]
    pub fn clamp_command(&self, u: f64) -> f64 {
        u.clamp(0.0, self.params.v_max)
    }

    /// Applied voltage after `dt` under a held (clamped) command `u`: the exact solution of the
    /// 12 Hz first-order low-pass. An ideal driver follows the command at once.
    #[inline]
    pub fn driver_step(&self, v: f64, u: f64, dt: f64) -> f64 {
        self.driver_step_by(v, u, self.driver_decay(dt))
    }

    /// The decay factor e^(-2 pi f_c dt) of the drivers over `dt` (an ideal driver does not
    /// use it): one exp for both drivers of a substep.
    #[inline]
    pub fn driver_decay(&self, dt: f64) -> f64 {
        math::exp(-self.omega_c * dt)
    }

    /// [`Self::driver_step`] with the decay factor of the substep, [`Self::driver_decay`].
    #[inline]
    pub fn driver_step_by(&self, v: f64, u: f64, decay: f64) -> f64 {
        if self.params.driver.enabled {
            u + (v - u) * decay
        } else {
            u
        }
    }

    /// dV/dt of a driver under the command `u`.
    #[inline]
    pub fn driver_rate(&self, v: f64, u: f64) -> f64 {
        if self.params.driver.enabled {
            self.omega_c * (u - v)
        } else {
            0.0
        }
    }

    /// Checks that the platform may be at `delta`: inside the frame and assembled.
    #[inline]
    pub fn check_stroke(&self, delta: f64) -> Result<(), StrokeError> {
        if !delta.is_finite() {
            return Err(StrokeError::NonFinite);
        }
        let d = self.params.d;
        if delta.abs() >= d {
            return Err(StrokeError::OutOfStroke { delta, d });
        }
        if !self.assembles_over_stroke {
            self.spring.check_assembly(d + delta)?;
        }
        Ok(())
    }

    /// The forces of eq 12 for a position, QLV states and applied voltages. Generic so that a
    /// [`Dual`](super::dual::Dual) argument yields time derivatives.
    #[inline]
    pub fn forces<T: Scalar>(
        &self,
        delta: T,
        h: [[T; PRONY]; FILMS],
        v: [T; FILMS],
    ) -> Result<Forces<T>, AssemblyError> {
        let x = self.film_coordinates(delta);
        let fe = x.map(|xj| self.film.elastic_force(xj));
        self.assemble(x, fe, h, v)
    }

    /// The cone heights x_j of the films at delta: d + delta and d - delta (eq 12).
    #[inline]
    pub fn film_coordinates<T: Scalar>(&self, delta: T) -> [T; FILMS] {
        let d = self.params.d;
        [delta + d, -delta + d]
    }

    /// Eq 12, the one assembly of the actuator force: per film F_ve = c0 F_e + sum h_i (eq 8)
    /// and the Maxwell force (eq 2), plus the bias spring (eq 11) at x_1.
    #[inline]
    pub fn assemble<T: Scalar>(
        &self,
        x: [T; FILMS],
        fe: [T; FILMS],
        h: [[T; PRONY]; FILMS],
        v: [T; FILMS],
    ) -> Result<Forces<T>, AssemblyError> {
        let mut f_ve = [T::cst(0.0); FILMS];
        let mut f_em = [T::cst(0.0); FILMS];
        for j in 0..FILMS {
            let mut ve = fe[j] * self.c0;
            for hi in h[j] {
                ve = ve + hi;
            }
            f_ve[j] = ve;
            f_em[j] = self.film.maxwell_force(x[j], v[j]);
        }
        let f_s = self.spring.force(x[0])?;
        let f_act = (f_ve[0] - f_em[0]) - (f_ve[1] - f_em[1]) + f_s;
        Ok(Forces {
            f_act,
            f_s,
            f_em,
            f_ve,
        })
    }

    /// QLV and driver rates at a state: (dh/dt per film, dV/dt per driver).
    pub fn state_rates(&self, s: &PlantState, u: [f64; 2]) -> ([[f64; 2]; 2], [f64; 2]) {
        let d = self.params.d;
        let (_, ke1) = self.film.elastic_force_and_stiffness(d + s.delta);
        let (_, ke2) = self.film.elastic_force_and_stiffness(d - s.delta);
        (
            [
                qlv::rates(s.h[0], self.c, self.nu, ke1, s.delta_dot),
                qlv::rates(s.h[1], self.c, self.nu, ke2, -s.delta_dot),
            ],
            [
                self.driver_rate(s.v[0], u[0]),
                self.driver_rate(s.v[1], u[1]),
            ],
        )
    }

    /// One substep [t0, t0 + dt] of imposed motion: exact exponential update of the QLV states
    /// along the known path (eq 8) and of the drivers. `u` are the clamped commands.
    pub fn step_imposed(
        &self,
        s: &PlantState,
        motion: &Motion,
        u: [f64; 2],
        t0: f64,
        dt: f64,
        fac: &QlvStepFactors,
    ) -> Result<PlantState, StrokeError> {
        let [delta1, delta_dot1, _, _] = motion.kinematics(t0 + dt);
        let sub = ImposedSubstep {
            end: [delta1, delta_dot1],
            fac,
            decay: self.driver_decay(dt),
            fe_start: None,
            nodes: None,
        };
        Ok(self.step_imposed_with(s, motion, u, t0, dt, &sub)?.0)
    }

    /// [`Self::step_imposed`] with what the caller already knows about the substep (see
    /// [`ImposedSubstep`]); also returns the elastic forces F_e (eq 9) of both films at its
    /// end, which are those at the start of the next substep. The same numbers as
    /// `step_imposed` when `sub.nodes` is None: every value is the same function of the same
    /// arguments.
    #[inline(always)]
    pub fn step_imposed_with(
        &self,
        s: &PlantState,
        motion: &Motion,
        u: [f64; 2],
        t0: f64,
        dt: f64,
        sub: &ImposedSubstep,
    ) -> Result<(PlantState, [f64; 2]), StrokeError> {
        let d = self.params.d;
        let [delta1, delta_dot1] = sub.end;
        self.check_stroke(delta1)?;
        // The positions at the nodes first (the calls of sin keep few values live), then their
        // checks in order (the first that fails is reported, as when checked one by one).
        let positions = sub
            .nodes
            .unwrap_or_else(|| GAUSS_NODES.map(|sk| motion.position(t0 + sk * dt)));
        let mut nodes = [[0.0; 3]; 2];
        for (k, &dk) in positions.iter().enumerate() {
            self.check_stroke(dk)?;
            nodes[0][k] = self.film.elastic_force(d + dk);
            nodes[1][k] = self.film.elastic_force(d - dk);
        }
        let fe_start = sub.fe_start.unwrap_or_else(|| self.elastic_forces(s.delta));
        let fe_end = self.elastic_forces(delta1);
        let fac = sub.fac;
        let h = [
            qlv::update_imposed(s.h[0], self.c, fac, fe_start[0], nodes[0], fe_end[0]),
            qlv::update_imposed(s.h[1], self.c, fac, fe_start[1], nodes[1], fe_end[1]),
        ];
        let next = PlantState {
            delta: delta1,
            delta_dot: delta_dot1,
            h,
            v: [
                self.driver_step_by(s.v[0], u[0], sub.decay),
                self.driver_step_by(s.v[1], u[1], sub.decay),
            ],
        };
        Ok((next, fe_end))
    }

    /// The elastic forces F_e (eq 9) of film 1 and film 2 at delta: at x = d + delta and
    /// d - delta, the same numbers as in [`Self::forces`] (x + d and -x + d round alike).
    #[inline]
    pub fn elastic_forces(&self, delta: f64) -> [f64; FILMS] {
        let d = self.params.d;
        [
            self.film.elastic_force(d + delta),
            self.film.elastic_force(d - delta),
        ]
    }

    /// The values of the QLV states (eq 8) that a run of imposed motion started relaxed can
    /// reach, at the position `delta`: `limits[j][i] = (low, high)` for h_i of film j.
    ///
    /// Integrating eq 8 by parts from the start (h = 0, [`Self::relaxed_state`]) gives
    /// `h_i = c_i (F_e(delta) - Fbar_i)`, Fbar_i a weighted mean of past elastic forces of the
    /// film: the exact update of imposed motion ([`qlv::update_imposed`]) makes the new Fbar_i
    /// the decay times the old one plus the Gauss weights times F_e at the substep's nodes, all
    /// weights positive with a sum of at most 1 (less at large nu_i dt). So Fbar_i stays in
    /// [lo, hi], the least and greatest F_e of the film over the stroke with 0 (a sum of weights
    /// below 1 pulls it toward 0), and a jump of position keeps that. The limits allow Fbar_i
    /// in [lo - S, hi + S], S = hi - lo, a margin for rounding and for the sampling of F_e. The
    /// set is closed under the update (the hull of [lo - S, hi + S], the nodes' F_e and 0 is
    /// itself), so a state within the limits steps to states within them. F_e is not assumed
    /// monotonic: it is sampled at 4097 points of [-d, d] (the ends only where the spring
    /// assembles over the whole stroke, the others where [`Self::check_stroke`] admits them)
    /// and at `delta`. Force mode integrates eq 8 by RK4, whose error in this relation grows
    /// with the memory 1/nu_i without bound: no such limits hold there. With c_i = 0, h_i stays
    /// 0. About 8000 evaluations of eq 9: for a restore, not the step path.
    pub fn qlv_state_limits(&self, delta: f64) -> [[(f64, f64); PRONY]; FILMS] {
        self.qlv_limits_over(delta, 0..=QLV_SAMPLES)
    }

    /// The same limits from five of those points (both ends, their neighbours, the middle) and
    /// `delta`: within [`Self::qlv_state_limits`], and the same where F_e is monotonic over the
    /// stroke.
    pub fn qlv_state_limits_quick(&self, delta: f64) -> [[(f64, f64); PRONY]; FILMS] {
        const N: usize = QLV_SAMPLES;
        self.qlv_limits_over(delta, [0, 1, N / 2, N - 1, N].into_iter())
    }

    /// The first QLV state `h` at `delta` outside the limits of [`Self::qlv_state_limits`]
    /// (film, state, value, limits), if one is. A state within the quick limits
    /// ([`Self::qlv_state_limits_quick`]) is within the full ones, which are computed (about
    /// 45 us) only for a state beyond: the answer is that of the full limits alone.
    pub fn qlv_state_beyond(
        &self,
        h: [[f64; PRONY]; FILMS],
        delta: f64,
    ) -> Option<(usize, usize, f64, (f64, f64))> {
        let first = |limits: [[(f64, f64); PRONY]; FILMS]| {
            (0..FILMS)
                .flat_map(|j| (0..PRONY).map(move |i| (j, i)))
                .find(|&(j, i)| !(h[j][i] >= limits[j][i].0 && h[j][i] <= limits[j][i].1))
                .map(|(j, i)| (j, i, h[j][i], limits[j][i]))
        };
        first(self.qlv_state_limits_quick(delta))?;
        first(self.qlv_state_limits(delta))
    }

    /// The limits from the sample points `ks` of `0..=QLV_SAMPLES` and `delta`.
    fn qlv_limits_over(
        &self,
        delta: f64,
        ks: impl Iterator<Item = usize>,
    ) -> [[(f64, f64); PRONY]; FILMS] {
        const N: usize = QLV_SAMPLES;
        let d = self.params.d;
        let mut lo = [0.0f64; FILMS];
        let mut hi = [0.0f64; FILMS];
        let samples = ks.map(|k| (k, -d + 2.0 * d * k as f64 / N as f64));
        for (k, x) in samples.chain(std::iter::once((N + 1, delta))) {
            // The ends +-d: the limits of the open stroke, where the spring assembles there.
            let end = k == 0 || k == N;
            let admissible = if end {
                self.assembles_over_stroke
            } else {
                self.check_stroke(x).is_ok()
            };
            if !admissible {
                continue;
            }
            let fe = self.elastic_forces(x);
            for j in 0..FILMS {
                lo[j] = lo[j].min(fe[j]);
                hi[j] = hi[j].max(fe[j]);
            }
        }
        let fe = self.elastic_forces(delta);
        std::array::from_fn(|j| {
            let span = hi[j] - lo[j];
            // Fbar in [lo - S, hi + S]: h = c (F_e - Fbar), ordered by the sign of c.
            let (a, b) = (fe[j] - (hi[j] + span), fe[j] - (lo[j] - span));
            self.c.map(|ci| {
                let (x, y) = (ci * a, ci * b);
                (x.min(y) - 1e-12, x.max(y) + 1e-12)
            })
        })
    }

    /// The forces of eq 12 at f64 values, with the elastic forces `fe` at delta already known
    /// ([`Self::elastic_forces`]): the numbers of [`Self::forces`].
    #[inline]
    pub fn forces_with(
        &self,
        delta: f64,
        fe: [f64; FILMS],
        h: [[f64; PRONY]; FILMS],
        v: [f64; FILMS],
    ) -> Result<Forces<f64>, AssemblyError> {
        self.assemble(self.film_coordinates(delta), fe, h, v)
    }

    /// Right-hand side of the force-driven dynamics: y = [delta, delta_dot, h11, h12, h21, h22],
    /// m delta_ddot = F_ext - F_act (eq 12, eq 14 in nonlinear form).
    #[inline]
    pub fn rhs_force(
        &self,
        y: &[f64; 6],
        v: [f64; FILMS],
        f_ext: f64,
    ) -> Result<[f64; 6], StrokeError> {
        let (delta, vel) = (y[0], y[1]);
        let x = self.film_coordinates(delta);
        let (fe1, ke1) = self.film.elastic_force_and_stiffness(x[0]);
        let (fe2, ke2) = self.film.elastic_force_and_stiffness(x[1]);
        let h = [[y[2], y[3]], [y[4], y[5]]];
        let f = self.assemble(x, [fe1, fe2], h, v)?;
        let [dh11, dh12] = qlv::rates(h[0], self.c, self.nu, ke1, vel);
        let [dh21, dh22] = qlv::rates(h[1], self.c, self.nu, ke2, -vel);
        Ok([
            vel,
            (f_ext - f.f_act) / self.params.m,
            dh11,
            dh12,
            dh21,
            dh22,
        ])
    }

    /// One classical RK4 substep of the force-driven dynamics. The driver voltages follow their
    /// exact solution inside the substep.
    pub fn step_force(
        &self,
        s: &PlantState,
        f_ext: &InputPoly,
        u: [f64; 2],
        t0: f64,
        dt: f64,
    ) -> Result<PlantState, StrokeError> {
        let y0 = [
            s.delta,
            s.delta_dot,
            s.h[0][0],
            s.h[0][1],
            s.h[1][0],
            s.h[1][1],
        ];
        let v_at = |tau: f64| {
            let decay = self.driver_decay(tau);
            [
                self.driver_step_by(s.v[0], u[0], decay),
                self.driver_step_by(s.v[1], u[1], decay),
            ]
        };
        let axpy = |a: f64, k: &[f64; 6]| {
            let mut y = y0;
            for i in 0..6 {
                y[i] += a * k[i];
            }
            y
        };
        let v_mid = v_at(0.5 * dt);
        let f_mid = f_ext.at(t0 + 0.5 * dt);
        let k1 = self.rhs_force(&y0, s.v, f_ext.at(t0))?;
        let y2 = axpy(0.5 * dt, &k1);
        self.check_stroke(y2[0])?;
        let k2 = self.rhs_force(&y2, v_mid, f_mid)?;
        let y3 = axpy(0.5 * dt, &k2);
        self.check_stroke(y3[0])?;
        let k3 = self.rhs_force(&y3, v_mid, f_mid)?;
        let y4 = axpy(dt, &k3);
        self.check_stroke(y4[0])?;
        let v_end = v_at(dt);
        let k4 = self.rhs_force(&y4, v_end, f_ext.at(t0 + dt))?;
        let mut y = y0;
        for i in 0..6 {
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if y.iter().any(|v| !v.is_finite()) {
            return Err(StrokeError::NonFinite);
        }
        self.check_stroke(y[0])?;
        Ok(PlantState {
            delta: y[0],
            delta_dot: y[1],
            h: [[y[2], y[3]], [y[4], y[5]]],
            v: v_end,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The state is finite exactly when each of its eight components is: one infinite or
    /// NaN component, of either sign, anywhere, makes it not finite; the largest finite
    /// values do not.
    #[test]
    fn a_state_is_finite_when_each_component_is() {
        let s = PlantState {
            delta: 1e308,
            delta_dot: -1e308,
            h: [[f64::MAX, f64::MIN], [5e-324, -0.0]],
            v: [6700.0, 0.0],
        };
        assert!(s.is_finite());
        for k in 0..8 {
            for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                let mut t = s;
                match k {
                    0 => t.delta = bad,
                    1 => t.delta_dot = bad,
                    2..=5 => t.h[(k - 2) / 2][(k - 2) % 2] = bad,
                    _ => t.v[k - 6] = bad,
                }
                assert!(!t.is_finite(), "component {k} = {bad}");
            }
        }
    }
    use crate::model::dual::Dual;

    /// docs/model.md: OFF-state stiffness dF_act/d delta at delta = 0 is 58.70 N/m for an
    /// instantaneous displacement (g(0) = 1) and 11.12 N/m fully relaxed (c0 only).
    #[test]
    fn off_state_stiffness() {
        let plant = Plant::new(Params::default());
        let h = [[Dual::cst(0.0); 2]; 2];
        let v = [Dual::cst(0.0); 2];
        // With h held at 0 the films respond with c0 K_e only: the fully relaxed stiffness.
        let k_relaxed = plant.forces(Dual::new(0.0, 1.0), h, v).unwrap().f_act.d;
        assert!((k_relaxed - 11.12).abs() < 0.005, "relaxed {k_relaxed}");
        // The instantaneous response adds the jump (1 - c0) K_e of the h states, per film.
        let (_, ke) = plant.film.elastic_force_and_stiffness(0.020);
        let k_inst = k_relaxed + 2.0 * (1.0 - plant.c0) * ke;
        assert!((k_inst - 58.70).abs() < 0.005, "instantaneous {k_inst}");
        // The same through the integrator: a small position jump held for 1 ns.
        let eps = 1e-6;
        let s0 = plant.relaxed_state(0.0, 0.0);
        let motion = Motion::Inputs {
            delta: InputPoly::held(0.0, eps),
            delta_dot: InputPoly::held(0.0, 0.0),
        };
        let dt = 1e-9;
        let s1 = plant
            .step_imposed(&s0, &motion, [0.0; 2], 0.0, dt, &plant.qlv_factors(dt))
            .unwrap();
        let f = |s: &PlantState| plant.forces(s.delta, s.h, s.v).unwrap().f_act;
        let k_step = (f(&s1) - f(&s0)) / eps;
        assert!((k_step - 58.70).abs() < 0.01, "step {k_step}");
    }

    /// The stroke check without the assembly test (the spring assembles over the stroke with
    /// a margin) answers as the full check: inside, at and beyond the frame; and a mechanism
    /// that does not assemble keeps the full check.
    #[test]
    fn stroke_check_fast_path_agrees_with_the_full_check() {
        let plant = Plant::new(Params::default());
        assert!(plant.assembles_over_stroke());
        let d = plant.params.d;
        for i in -2100..=2100 {
            let delta = d * i as f64 / 2000.0;
            let full = if delta.abs() >= d {
                Err(StrokeError::OutOfStroke { delta, d })
            } else {
                plant
                    .spring
                    .check_assembly(d + delta)
                    .map_err(StrokeError::Assembly)
            };
            assert_eq!(plant.check_stroke(delta), full, "delta = {delta}");
        }
        assert_eq!(plant.check_stroke(f64::NAN), Err(StrokeError::NonFinite));
        let mut p = Params::default();
        p.spring.r_r = 0.002;
        let broken = Plant::new(p);
        assert!(!broken.assembles_over_stroke());
        assert!(matches!(
            broken.check_stroke(0.0),
            Err(StrokeError::Assembly(_))
        ));
        // The margin: a spring whose acos argument reaches 1 - 5e-10 at x = 2 d assembles
        // everywhere, but too close to the limit for the test to be left out.
        let mut p = Params::default();
        let (s, d2) = (&p.spring, 2.0 * p.d);
        let rho = (d2 * d2 + s.e * s.e).sqrt();
        p.spring.r_r = (rho * rho + s.r_c * s.r_c - 2.0 * s.r_c * rho * (1.0 - 5e-10)).sqrt();
        let close = Plant::new(p);
        assert!(close.spring.check_assembly(d2).is_ok());
        assert!(!close.assembles_over_stroke());
        // An e of 0 puts rho = 0 at x = 0, where the argument is unbounded.
        let mut p = Params::default();
        p.spring.e = 0.0;
        assert!(!Plant::new(p).assembles_over_stroke());
        assert!(!plant.spring.assembles_with_margin(-0.001, 0.01));
        assert!(!plant.spring.assembles_with_margin(0.02, 0.01));
    }

    /// A substep given what its caller knows (the end kinematics, the driver decay, F_e at the
    /// start) is the substep of step_imposed, bit for bit, and returns F_e at its end.
    #[test]
    fn step_imposed_with_known_values_is_step_imposed() {
        let plant = Plant::new(Params::default());
        let motion = Motion::Sine {
            amplitude: 0.01,
            omega: PI,
        };
        let s = PlantState {
            delta: motion.kinematics(0.3)[0],
            delta_dot: motion.kinematics(0.3)[1],
            h: [[0.01, -0.02], [0.03, 0.005]],
            v: [1200.0, 300.0],
        };
        let (t0, dt) = (0.3, 7e-4);
        let fac = plant.qlv_factors(dt);
        let want = plant
            .step_imposed(&s, &motion, [2000.0, 0.0], t0, dt, &fac)
            .unwrap();
        let k = motion.kinematics(t0 + dt);
        for fe_start in [None, Some(plant.elastic_forces(s.delta))] {
            let sub = ImposedSubstep {
                end: [k[0], k[1]],
                fac: &fac,
                decay: plant.driver_decay(dt),
                fe_start,
                nodes: None,
            };
            let (got, fe_end) = plant
                .step_imposed_with(&s, &motion, [2000.0, 0.0], t0, dt, &sub)
                .unwrap();
            assert_eq!(got, want);
            assert_eq!(fe_end, plant.elastic_forces(want.delta));
        }
        let f = plant.forces(s.delta, s.h, s.v).unwrap();
        let g = plant
            .forces_with(s.delta, plant.elastic_forces(s.delta), s.h, s.v)
            .unwrap();
        assert_eq!(
            [f.f_act, f.f_s, f.f_em[0], f.f_em[1], f.f_ve[0], f.f_ve[1]],
            [g.f_act, g.f_s, g.f_em[0], g.f_em[1], g.f_ve[0], g.f_ve[1]]
        );
        assert_eq!(
            plant.driver_step_by(100.0, 2000.0, plant.driver_decay(dt)),
            plant.driver_step(100.0, 2000.0, dt)
        );
    }

    /// Film 2 mirrors film 1: with equal voltages and states the films cancel at delta = 0.
    #[test]
    fn symmetric_films_cancel() {
        let plant = Plant::new(Params::default());
        let f = plant.forces(0.0, [[0.1, -0.02]; 2], [3000.0; 2]).unwrap();
        assert!((f.f_act - f.f_s).abs() < 1e-12);
    }

    /// Driver: exact low-pass; the applied voltage reaches 1 - e^-1 of a step after 1/(2 pi f_c).
    #[test]
    fn driver_time_constant() {
        let plant = Plant::new(Params::default());
        let tau = 1.0 / (2.0 * PI * 12.0);
        let v = plant.driver_step(0.0, 6700.0, tau);
        assert!((v / 6700.0 - (1.0 - (-1f64).exp())).abs() < 1e-12);
        assert_eq!(plant.clamp_command(9000.0), 6700.0);
        assert_eq!(plant.clamp_command(-5.0), 0.0);
    }

    /// The QLV limits of eq 8 (`Plant::qlv_state_limits`) against F_e sampled here on its own,
    /// at the defaults and with softening Yeoh films (C2 < 0: F_e may turn over inside the
    /// stroke), other pre-stretches, strokes and positions: the limits are
    /// c (F_e(delta) - Fbar) for Fbar at the ends of [lo - S, hi + S] (to rounding); the quick
    /// limits lie within the full ones, equal at the defaults (F_e monotonic); where they are
    /// narrower, a state between the two is accepted by `qlv_state_beyond` (the full limits
    /// decide), and one just beyond the full limits is refused, named.
    #[test]
    fn qlv_limits_are_those_of_eq_8_and_the_quick_ones_lie_within() {
        let mut cases = vec![Params::default()];
        for (c2, lambda_p, d) in [
            (-2000.0, 4.0, 0.02),
            (151.0, 2.5, 0.03),
            (-800.0, 5.5, 0.01),
        ] {
            let mut p = Params::default();
            p.film.yeoh[1] = c2;
            p.film.lambda_p = lambda_p;
            p.d = d;
            cases.push(p);
        }
        let mut narrower = 0;
        for (n, p) in cases.into_iter().enumerate() {
            let plant = Plant::new(p);
            let d = plant.params.d;
            // F_e of each film over the interior of the stroke, with 0 (the ends may not
            // assemble, and the limits take them only where they do: a slightly wider span).
            let (mut lo, mut hi) = ([0.0f64; 2], [0.0f64; 2]);
            for k in 1..4096 {
                let x = -d + 2.0 * d * k as f64 / 4096.0;
                if plant.check_stroke(x).is_err() {
                    continue;
                }
                let fe = plant.elastic_forces(x);
                for j in 0..2 {
                    lo[j] = lo[j].min(fe[j]);
                    hi[j] = hi[j].max(fe[j]);
                }
            }
            for delta in [0.0, 0.3 * d, -0.9 * d] {
                let quick = plant.qlv_state_limits_quick(delta);
                let full = plant.qlv_state_limits(delta);
                let fe = plant.elastic_forces(delta);
                for j in 0..FILMS {
                    let s = hi[j] - lo[j];
                    for i in 0..PRONY {
                        let c = plant.c[i];
                        let (x, y) = (c * (fe[j] - hi[j] - s), c * (fe[j] - lo[j] + s));
                        let (want_lo, want_hi) = (x.min(y), x.max(y));
                        let (l, h) = full[j][i];
                        let tol = 0.02 * (want_hi - want_lo);
                        assert!(
                            (l - want_lo).abs() <= tol && (h - want_hi).abs() <= tol,
                            "case {n}, delta {delta}, h{}{}: {:?} vs ({want_lo}, {want_hi})",
                            j + 1,
                            i + 1,
                            full[j][i]
                        );
                        let (ql, qh) = quick[j][i];
                        assert!(ql >= l && qh <= h, "case {n}: {quick:?} {full:?}");
                        if n == 0 {
                            assert!((ql - l).abs() + (qh - h).abs() < 1e-9 * (h - l));
                        }
                        if qh < h - 0.01 * (h - l) {
                            narrower += 1;
                            // Between the quick and the full limits: accepted.
                            let mut st = [[0.0; PRONY]; FILMS];
                            st[j][i] = 0.5 * (qh + h);
                            assert_eq!(plant.qlv_state_beyond(st, delta), None, "case {n}");
                            st[j][i] = h + 1e-6 * (h - l) + 1e-9;
                            let (fj, fi, v, lim) = plant.qlv_state_beyond(st, delta).unwrap();
                            assert_eq!((fj, fi, v, lim), (j, i, st[j][i], full[j][i]));
                        }
                    }
                }
            }
        }
        assert!(narrower > 0, "no case where the quick limits are narrower");
    }
}
