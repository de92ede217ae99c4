//! The run configuration: its bounds, and the check of every parameter and of the constraints
//! between them before a run starts.

use super::error::{ConfigError, FilmForces};
use crate::model::spring::SliderCrank;
use crate::sim::{Config, MotionMode};

/// Largest |start time| accepted (s): time then still resolves 1e-6 s to 1e-7 relative.
pub const MAX_START_TIME: f64 = 1e9;

/// Highest profile frequency accepted (Hz): far above the film's bandwidth, low enough that
/// the profile's acceleration stays finite.
pub const MAX_FREQUENCY: f64 = 1e3;

/// Shortest substep and sampling period accepted (s).
pub const MIN_PERIOD: f64 = 1e-6;

/// Longest substep and sampling period accepted (s).
pub const MAX_PERIOD: f64 = 1.0;

/// Checks the domain of every parameter and the constraints between them; the error names
/// the parameter, its value and the bound. The comparisons are written negated so that a NaN
/// fails them.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn validate(cfg: &Config) -> Result<(), ConfigError> {
    let p = &cfg.params;
    let positive = [
        ("r_M", p.r_major),
        ("r_m", p.r_minor),
        ("d", p.d),
        ("m", p.m),
        ("V_max", p.v_max),
        ("film.t0", p.film.t0),
        ("film.lambda_r", p.film.lambda_r),
        ("film.eps_r", p.film.eps_r),
        ("film.chi", p.film.chi),
        ("film.xi", p.film.xi),
        ("film.C1", p.film.yeoh[0]),
        ("spring.e", p.spring.e),
        ("spring.r_c", p.spring.r_c),
        ("spring.r_r", p.spring.r_r),
        ("spring.k1", p.spring.k[0]),
        ("spring.k2", p.spring.k[1]),
        ("spring.k3", p.spring.k[2]),
        ("driver.f_c", p.driver.f_c),
        ("solver.max_step", cfg.max_step),
        ("sensor.Ts", cfg.control.sensor.ts),
        ("controller.Ts", cfg.control.ts),
        ("reference.period", cfg.control.reference_period),
    ];
    for (name, value) in positive {
        if !(value > 0.0) {
            return Err(ConfigError::NotPositive { name, value });
        }
    }
    let non_negative = [
        ("qlv.nu1", p.qlv.nu[0]),
        ("qlv.nu2", p.qlv.nu[1]),
        ("qlv.c0", p.qlv.c0),
        ("motion.amplitude", cfg.amplitude),
        ("motion.frequency", cfg.frequency),
        ("sensor.var_pos", cfg.control.sensor.var[0]),
        ("sensor.var_force", cfg.control.sensor.var[1]),
        ("controller.G", cfg.control.g),
    ];
    for (name, value) in non_negative {
        if !(value >= 0.0) {
            return Err(ConfigError::Negative { name, value });
        }
    }
    if !(p.r_minor < p.r_major) {
        return Err(ConfigError::Order {
            name: "r_m",
            value: p.r_minor,
            relation: "<",
            bound_name: "r_M",
            bound: p.r_major,
        });
    }
    if !(p.film.lambda_p > p.film.lambda_r) {
        return Err(ConfigError::Order {
            name: "film.lambda_p",
            value: p.film.lambda_p,
            relation: ">",
            bound_name: "film.lambda_r",
            bound: p.film.lambda_r,
        });
    }
    // g(0) = 1 by construction (c2 = 1 - c0 - c1, negative as printed); the relaxed fraction
    // c0 = g(inf) must lie in [0, 1]. (c0 + c1 <= 1 would reject the paper's own values.)
    if !(p.qlv.c0 <= 1.0) {
        return Err(ConfigError::Range {
            name: "qlv.c0",
            value: p.qlv.c0,
            lo: 0.0,
            hi: 1.0,
            unit: "",
        });
    }
    if !(cfg.frequency <= MAX_FREQUENCY) {
        return Err(ConfigError::Range {
            name: "motion.frequency",
            value: cfg.frequency,
            lo: 0.0,
            hi: MAX_FREQUENCY,
            unit: " Hz",
        });
    }
    // Periods: short enough to resolve the dynamics, long enough that a step of the master
    // cannot need an absurd number of substeps or events.
    let periods = [
        ("solver.max_step", cfg.max_step),
        ("sensor.Ts", cfg.control.sensor.ts),
        ("controller.Ts", cfg.control.ts),
    ];
    for (name, value) in periods {
        if !((MIN_PERIOD..=MAX_PERIOD).contains(&value)) {
            return Err(ConfigError::Range {
                name,
                value,
                lo: MIN_PERIOD,
                hi: MAX_PERIOD,
                unit: " s",
            });
        }
    }
    // The film's derived constants and its elastic force at rest (eqs 2 and 9) must be finite:
    // extreme stretches or sizes overflow them (found by fuzzing).
    let film = crate::model::film::Film::new(p);
    let (f_e, k_e) = film.elastic_force_and_stiffness(p.d);
    if ![film.vol, film.k_em, f_e, k_e]
        .iter()
        .all(|v| v.is_finite())
    {
        return Err(ConfigError::FilmForces(Box::new(FilmForces {
            r_major: p.r_major,
            r_minor: p.r_minor,
            d: p.d,
            film: p.film.clone(),
            vol: film.vol,
            k_em: film.k_em,
            f_e,
            k_e,
        })));
    }
    // Every voltage of a run lies in [0, V_max] and every position in 0 < x < 2 d: the Maxwell
    // force (eq 2) is largest at V_max and x = 2 d, and must be finite there (x V_max^2
    // overflows above about 6.7e154 V at the default d; found by fuzzing).
    let x = 2.0 * p.d;
    if !film.maxwell_force(x, p.v_max).is_finite() {
        return Err(ConfigError::MaxwellForce {
            v_max: p.v_max,
            k_em: film.k_em,
            x,
        });
    }
    // The profile's acceleration is at most A (2 pi f)^2 (an amplitude above d leaves the
    // stroke first): its inertial force in F_int (eq 14) must be finite.
    let omega = 2.0 * std::f64::consts::PI * cfg.frequency;
    if cfg.mode == MotionMode::Profile
        && !(p.m * cfg.amplitude.min(p.d) * omega * omega).is_finite()
    {
        return Err(ConfigError::InertialForce {
            m: p.m,
            amplitude: cfg.amplitude,
            frequency: cfg.frequency,
        });
    }
    check_reference_period(cfg.control.reference_period)?;
    let crank = SliderCrank::new(p);
    if let Err(cause) = crank.check_range(0.0, 2.0 * p.d) {
        return Err(ConfigError::Assembly {
            cause,
            stroke: 2.0 * p.d,
        });
    }
    if cfg.mode == MotionMode::Force && !(cfg.delta_start.abs() < p.d) {
        return Err(ConfigError::Order {
            name: "|motion.delta_start|",
            value: cfg.delta_start.abs(),
            relation: "<",
            bound_name: "d",
            bound: p.d,
        });
    }
    Ok(())
}

/// The triangle reference's phase t / P must stay finite at every time of a run:
/// `reference.period >= MIN_PERIOD` (found by fuzzing, first the plant's states, then
/// DEController's). The one rule of both models, the plant's [`validate`] and DEController's.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn check_reference_period(period: f64) -> Result<(), ConfigError> {
    if !(period >= MIN_PERIOD) {
        return Err(ConfigError::Order {
            name: "reference.period",
            value: period,
            relation: ">=",
            bound_name: "the shortest period",
            bound: MIN_PERIOD,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::values::Values;

    /// The reference period's rule, of both models: 1 us and more pass; less, NaN and the
    /// subnormal periods fuzzing found are refused, naming the period and the bound.
    #[test]
    fn reference_period_below_a_microsecond_is_refused() {
        for ok in [MIN_PERIOD, 6.0, 1e9] {
            assert!(check_reference_period(ok).is_ok(), "{ok}");
        }
        for bad in [
            9.99e-7,
            1e-300,
            5.4e-312,
            2.90116612e-315,
            0.0,
            -1.0,
            f64::NAN,
        ] {
            let e = check_reference_period(bad)
                .expect_err("refused")
                .to_string();
            assert!(
                e.starts_with("reference.period = ")
                    && e.ends_with("violates reference.period >= the shortest period = 0.000001"),
                "{bad:e}: {e}"
            );
        }
        let mut cfg = Values::start().config();
        cfg.control.reference_period = 5.4e-312;
        assert!(validate(&cfg)
            .expect_err("the plant refuses it")
            .to_string()
            .contains("reference.period >= the shortest period"));
    }

    /// Yeoh constants that overflow the elastic force at rest (eq 9) are refused with the
    /// numbers the force is made of, worded as the message always was.
    #[test]
    fn non_finite_film_forces_name_their_parameters() {
        let mut cfg = Values::start().config();
        cfg.params.film.yeoh = [1e308, 1e308, 1e308];
        let e = validate(&cfg).expect_err("refused");
        let ConfigError::FilmForces(ff) = &e else {
            panic!("{e:?}")
        };
        assert_eq!(ff.film.yeoh, [1e308; 3]);
        assert!(!(ff.f_e.is_finite() && ff.k_e.is_finite()));
        let p = &cfg.params;
        let f = &p.film;
        let want = format!(
            "r_M = {}, r_m = {}, d = {}, film.t0 = {}, film.lambda_p = {}, film.lambda_r = {}, film.eps_r = {}, film.chi = {}, film.xi = {}, film.C1..C3 = [1e308, 1e308, 1e308]: the film's forces at rest are not finite (volume {} m3, Maxwell coefficient {} of eq 2, F_e = {} N and K_e = {} N/m of eq 9)",
            p.r_major, p.r_minor, p.d, f.t0, f.lambda_p, f.lambda_r, f.eps_r, f.chi, f.xi, ff.vol, ff.k_em, ff.f_e, ff.k_e
        );
        assert_eq!(e.to_string(), want);
    }
}
