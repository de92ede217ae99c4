//! The engine over a variable table: what every model of this library (the plant's table,
//! [`crate::variables`], and the controller's) does the same way with values by value
//! reference, written once. A model is its [`Table`] plus what it computes; resolving value
//! references, reading, checking and writing values, which variables may be set when, and the
//! checks of the experiment and of a communication step live here.

use super::config::MAX_START_TIME;
use super::error::{CoreError, NotSettable, StepError, ValueError};
use super::model::Phase;
use super::values::{value_problem, Value, Values};
use crate::variables::{BaseType, Causality, Var, Variability};
use std::ffi::CString;

/// Relative tolerance of the stopTime check: summed communication points may overshoot
/// stopTime by rounding, and that much is allowed.
pub const STOP_TIME_EPS: f64 = 1e-9;

/// A variable table: its variables by value reference, and their index in [`Values`].
#[derive(Clone, Copy)]
pub struct Table {
    pub by_vr: fn(u32) -> Option<&'static Var>,
    pub index_of: fn(u32) -> Option<usize>,
}

impl Table {
    /// Checks that every value reference names a variable of type `ty`.
    #[inline]
    pub fn resolve(&self, vrs: &[u32], ty: BaseType) -> Result<(), ValueError> {
        for &v in vrs {
            match (self.by_vr)(v) {
                None => return Err(ValueError::UnknownVr(v)),
                Some(var) if var.kind.base_type() != ty => {
                    return Err(ValueError::WrongType {
                        name: var.name,
                        vr: v,
                        is: var.kind.base_type(),
                        wanted: ty,
                    })
                }
                Some(_) => {}
            }
        }
        Ok(())
    }

    /// Reads `read(values, index)` for each value reference (already resolved).
    #[inline]
    pub fn read<T>(
        &self,
        values: &Values,
        vrs: &[u32],
        out: &mut [T],
        read: impl Fn(&Values, usize) -> T,
    ) {
        for (o, &v) in out.iter_mut().zip(vrs) {
            *o = read(values, (self.index_of)(v).unwrap_or(0));
        }
    }

    /// Checks values of type `ty` before any is written: each variable exists, has the type,
    /// may be set in `phase`, and `value_at(k)` is in its domain.
    pub fn check_set(
        &self,
        vrs: &[u32],
        value_at: impl Fn(usize) -> Value,
        ty: BaseType,
        phase: Phase,
    ) -> Result<(), CoreError> {
        self.resolve(vrs, ty)?;
        for (k, &v) in vrs.iter().enumerate() {
            let var = (self.by_vr)(v).ok_or(ValueError::UnknownVr(v))?;
            settable(var, phase)?;
            if let Some(problem) = value_problem(var, value_at(k)) {
                return Err(ValueError::Invalid {
                    name: var.name,
                    problem,
                }
                .into());
            }
        }
        Ok(())
    }

    /// Sets string values, all checked first.
    pub fn set_strings(
        &self,
        values: &mut Values,
        vrs: &[u32],
        strings: &[CString],
        phase: Phase,
    ) -> Result<(), CoreError> {
        self.resolve(vrs, BaseType::String)?;
        for &v in vrs {
            let var = (self.by_vr)(v).ok_or(ValueError::UnknownVr(v))?;
            settable(var, phase)?;
        }
        for (&v, s) in vrs.iter().zip(strings) {
            values.strings[(self.index_of)(v).unwrap_or(0)] = s.clone();
        }
        Ok(())
    }
}

/// A model over a variable table: the plant and the controller FMU. Reading and writing
/// values by value reference are provided here, written once; a model gives its [`Table`],
/// its values and three hooks.
pub trait TableModel {
    /// The model's variable table.
    const TABLE: Table;
    fn values(&self) -> &Values;
    fn values_mut(&mut self) -> &mut Values;
    /// Brings what `vrs` (of type `ty`) read up to date in `phase`: builds the run on
    /// demand while configuring, writes the outputs that depend on the inputs.
    fn before_read(&mut self, vrs: &[u32], ty: BaseType, phase: Phase) -> Result<(), CoreError>;
    /// Sees each checked value just before it is written at `index`.
    fn before_write(&mut self, vr: u32, index: usize, value: Value);
    /// Values were set while configuring: the run is rebuilt on the next read.
    fn set_dirty(&mut self);
    /// Stores a checked experiment (start time, stop time when given).
    fn set_experiment(&mut self, start: f64, stop: Option<f64>);

    /// Start time, and stop time when given.
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), CoreError> {
        check_experiment(start, stop)?;
        self.set_experiment(start, stop);
        self.set_dirty();
        Ok(())
    }

    /// Reads values: `read(values, index)` for each value reference, after the outputs are
    /// brought up to date.
    fn get<T>(
        &mut self,
        vrs: &[u32],
        out: &mut [T],
        ty: BaseType,
        phase: Phase,
        read: impl Fn(&Values, usize) -> T,
    ) -> Result<(), CoreError> {
        Self::TABLE.resolve(vrs, ty)?;
        self.before_read(vrs, ty, phase)?;
        Self::TABLE.read(self.values(), vrs, out, read);
        Ok(())
    }

    /// Writes values after checking all of them: on any error nothing is changed.
    /// `value_at(k)` gives the k-th value (read from the caller's array, no copy).
    fn set(
        &mut self,
        vrs: &[u32],
        value_at: impl Fn(usize) -> Value,
        ty: BaseType,
        phase: Phase,
    ) -> Result<(), CoreError> {
        Self::TABLE.check_set(vrs, &value_at, ty, phase)?;
        for (k, &v) in vrs.iter().enumerate() {
            let i = (Self::TABLE.index_of)(v).unwrap_or(0);
            let x = value_at(k);
            self.before_write(v, i, x);
            let values = self.values_mut();
            match x {
                Value::Real(r) => values.reals[i] = r,
                Value::Int(n) => values.ints[i] = n,
                Value::Bool(b) => values.bools[i] = b,
            }
        }
        if phase == Phase::Configuring {
            self.set_dirty();
        }
        Ok(())
    }

    /// Sets string values (checked first, as for the other types).
    fn set_strings(
        &mut self,
        vrs: &[u32],
        strings: &[CString],
        phase: Phase,
    ) -> Result<(), CoreError> {
        Self::TABLE.set_strings(self.values_mut(), vrs, strings, phase)
    }
}

/// Implements [`TableModel`] for a model struct with the fields `values`, `dirty`,
/// `start_time` and `stop_time`, over the table `$table`, with the model's `before_read` and
/// `before_write`.
macro_rules! table_model {
    ($model:ty, $table:expr; $($hook:item)*) => {
        impl $crate::engine::table::TableModel for $model {
            const TABLE: $crate::engine::table::Table = $table;
            fn values(&self) -> &Values {
                &self.values
            }
            fn values_mut(&mut self) -> &mut Values {
                &mut self.values
            }
            fn set_dirty(&mut self) {
                self.dirty = true;
            }
            fn set_experiment(&mut self, start: f64, stop: Option<f64>) {
                self.start_time = start;
                self.stop_time = stop;
            }
            $($hook)*
        }
    };
}
pub(crate) use table_model;

/// May the variable be set in this phase?
pub fn settable(var: &Var, phase: Phase) -> Result<(), ValueError> {
    let ok = match (var.causality, phase) {
        (Causality::Input, Phase::ContinuousTime) => var.variability == Variability::Continuous,
        (Causality::Input, _) => true,
        (Causality::Parameter, Phase::Configuring) => var.variability != Variability::Constant,
        (Causality::Parameter, Phase::Running) => var.variability == Variability::Tunable,
        _ => false,
    };
    if ok {
        return Ok(());
    }
    let why = match (var.causality, phase) {
        (Causality::Output, _) => NotSettable::Output,
        (Causality::CalculatedParameter, _) => NotSettable::CalculatedParameter,
        (Causality::Parameter, Phase::ContinuousTime) => NotSettable::NotInContinuousTime,
        (Causality::Input, _) => NotSettable::NotInContinuousTime,
        (Causality::Parameter, _) => NotSettable::FixedAfterInitialization,
        _ => NotSettable::Other,
    };
    Err(ValueError::NotSettable {
        name: var.name,
        why,
    })
}

/// Checks an experiment: |start| <= [`MAX_START_TIME`], and a stop time, if given, finite and
/// not before the start.
pub fn check_experiment(start: f64, stop: Option<f64>) -> Result<(), CoreError> {
    if !start.is_finite() || start.abs() > MAX_START_TIME {
        return Err(CoreError::StartTime {
            value: start,
            max: MAX_START_TIME,
        });
    }
    if let Some(stop) = stop {
        // Negated so that a NaN fails.
        if !(stop.is_finite() && stop >= start) {
            return Err(CoreError::StopTime { start, stop });
        }
    }
    Ok(())
}

/// Checks a communication step [t, t + h] of a run at time `now` with stop time `stop`:
/// finite, positive, from the current time, and not past the stop time.
#[inline(always)]
pub fn check_step(t: f64, h: f64, now: f64, stop: Option<f64>) -> Result<(), StepError> {
    if !t.is_finite() || !h.is_finite() {
        return Err(StepError::NotFinite { t, h });
    }
    if h <= 0.0 {
        return Err(StepError::NotPositive(h));
    }
    if (t - now).abs() > 1e-9 * now.abs().max(1.0) {
        return Err(StepError::Time { t, now });
    }
    if let Some(stop) = stop {
        if t + h > stop + STOP_TIME_EPS * stop.abs().max(1.0) {
            return Err(StepError::PastStop {
                t,
                end: t + h,
                stop,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::Kind;

    fn var(causality: Causality, variability: Variability) -> Var {
        Var {
            name: "x",
            vr: 1,
            kind: Kind::Real {
                start: Some(0.0),
                unit: "",
                display_unit: "",
                min: None,
                max: None,
            },
            causality,
            variability,
            description: "",
            depends_on: &[],
        }
    }

    fn why(var: &Var, phase: Phase) -> Option<NotSettable> {
        match settable(var, phase) {
            Ok(()) => None,
            Err(ValueError::NotSettable { why, .. }) => Some(why),
            Err(e) => panic!("{e:?}"),
        }
    }

    /// Which variables may be set in which phase (in Continuous-Time Mode only continuous
    /// inputs), and the reason given otherwise.
    #[test]
    fn settable_follows_causality_variability_and_phase() {
        use Causality::*;
        use Phase::*;
        use Variability::*;
        let ct = ContinuousTime;
        assert_eq!(why(&var(Input, Continuous), ct), None);
        assert_eq!(
            why(&var(Input, Discrete), ct),
            Some(NotSettable::NotInContinuousTime)
        );
        assert_eq!(why(&var(Input, Discrete), Running), None);
        assert_eq!(
            why(&var(Parameter, Tunable), ct),
            Some(NotSettable::NotInContinuousTime)
        );
        assert_eq!(why(&var(Parameter, Tunable), Running), None);
        assert_eq!(
            why(&var(Parameter, Fixed), Running),
            Some(NotSettable::FixedAfterInitialization)
        );
        assert_eq!(why(&var(Parameter, Fixed), Configuring), None);
        assert_eq!(
            why(&var(Parameter, Constant), Configuring),
            Some(NotSettable::FixedAfterInitialization)
        );
        assert_eq!(
            why(&var(Output, Continuous), Configuring),
            Some(NotSettable::Output)
        );
        assert_eq!(
            why(&var(CalculatedParameter, Fixed), Configuring),
            Some(NotSettable::CalculatedParameter)
        );
        assert_eq!(
            why(&var(Local, Continuous), Running),
            Some(NotSettable::Other)
        );
    }

    /// |startTime| <= MAX_START_TIME, finite; the stop time finite and not before the start.
    #[test]
    fn experiment_bounds() {
        assert!(check_experiment(MAX_START_TIME, None).is_ok());
        assert!(check_experiment(-MAX_START_TIME, Some(0.0)).is_ok());
        assert!(check_experiment(5.0, Some(5.0)).is_ok());
        for bad in [
            f64::NAN,
            f64::INFINITY,
            2.0 * MAX_START_TIME,
            -2.0 * MAX_START_TIME,
        ] {
            assert!(
                matches!(
                    check_experiment(bad, None),
                    Err(CoreError::StartTime { .. })
                ),
                "{bad}"
            );
        }
        for stop in [4.0, f64::NAN, f64::INFINITY] {
            assert!(
                matches!(
                    check_experiment(5.0, Some(stop)),
                    Err(CoreError::StopTime { .. })
                ),
                "{stop}"
            );
        }
    }

    /// A step is refused when it is not finite, not positive, not from the current time
    /// (within 1e-9 relative), or past the stop time (within 1e-9 relative); the error names
    /// the step.
    #[test]
    fn step_bounds() {
        assert!(check_step(0.0, 1.0, 0.0, None).is_ok());
        // At the tolerances exactly, the step is taken.
        assert!(check_step(1e-9, 1.0, 0.0, None).is_ok());
        assert!(check_step(1000.0 + 5e-7, 1.0, 1000.0, None).is_ok());
        assert!(check_step(0.0, 1.0 + 1e-9, 0.0, Some(1.0)).is_ok());
        assert!(check_step(0.0, 1000.0 + 5e-7, 0.0, Some(1000.0)).is_ok());
        assert_eq!(
            check_step(1000.0 + 5e-6, 1.0, 1000.0, None),
            Err(StepError::Time {
                t: 1000.0 + 5e-6,
                now: 1000.0
            })
        );
        assert_eq!(
            check_step(0.5, 1.0, 0.5, Some(1.0)),
            Err(StepError::PastStop {
                t: 0.5,
                end: 1.5,
                stop: 1.0
            })
        );
        assert_eq!(
            check_step(0.0, 0.0, 0.0, None),
            Err(StepError::NotPositive(0.0))
        );
        assert!(matches!(
            check_step(f64::NAN, 1.0, 0.0, None),
            Err(StepError::NotFinite { .. })
        ));
    }
}
