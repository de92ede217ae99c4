//! Micro-benchmarks of the model kernels through the rlib: what one doStep must at least
//! compute. Inputs cycle through 64 positions across the stroke and pass through `black_box`,
//! so that nothing is hoisted out of the loop.

use crate::report::Row;
use crate::timing::{chunked, kernel, repeat, Stats};
use de_actuator::control::observer::{DiscreteObserver, ObserverParams, V4};
use de_actuator::model::{InputPoly, Motion, Params, Plant};
use de_actuator::sim::{Config, Inputs, MeInputs, MotionMode, Simulation, N_STATES};
use std::hint::black_box;

/// Positions delta across +-15 mm.
fn deltas() -> [f64; 64] {
    std::array::from_fn(|i| 0.015 * (2.0 * i as f64 / 63.0 - 1.0))
}

/// One simulation step of `h` plus the outputs, through the rlib (no C ABI): ns per step over
/// runs of `n` steps from t = 0 (median over chunks of 100 steps).
fn sim_step(reps: usize, cfg: &Config, inputs: &Inputs, h: f64, n: u64) -> Stats {
    let stats = repeat(reps, || {
        let mut sim = Simulation::new(cfg.clone(), 0.0, inputs).map_err(|e| e.to_string())?;
        chunked(n, 100, |k| {
            sim.do_step((k + 1) as f64 * h, inputs)
                .map_err(|e| format!("the step stopped: {e:?}"))?;
            black_box(sim.outputs(inputs).f_int);
            Ok(())
        })
    });
    stats.unwrap_or_else(|e| panic!("{e}"))
}

pub fn run(reps: usize, scale: u64) -> Vec<Row> {
    let p = Params::default();
    let plant = Plant::new(p.clone());
    let d = p.d;
    let xs = deltas();
    let n = 200_000 / scale;
    let mut rows = vec![];
    let mut row = |name: &str, s: Stats| rows.push(Row::ns("kernels (rlib)", name, s));

    row(
        "elastic force F_e(x), eq 9",
        kernel(reps, n, |i| {
            black_box(plant.film.elastic_force(black_box(d + xs[i as usize & 63])));
        }),
    );
    row(
        "F_e and K_e = dF_e/dx",
        kernel(reps, n, |i| {
            black_box(
                plant
                    .film
                    .elastic_force_and_stiffness(black_box(d + xs[i as usize & 63])),
            );
        }),
    );
    row(
        "bias spring F_s(x), eqs 10-11",
        kernel(reps, n, |i| {
            let _ = black_box(plant.spring.force(black_box(d + xs[i as usize & 63])));
        }),
    );
    row(
        "stroke check (abs(delta) < d, assembly)",
        kernel(reps, n, |i| {
            let _ = black_box(plant.check_stroke(black_box(xs[i as usize & 63])));
        }),
    );
    row(
        "forces of eq 12 (2 films + spring)",
        kernel(reps, n, |i| {
            let _ = black_box(plant.forces(
                black_box(xs[i as usize & 63]),
                [[0.1, -0.02], [0.05, 0.01]],
                [3000.0, 1000.0],
            ));
        }),
    );
    row(
        "one RHS evaluation (force mode)",
        kernel(reps, n, |i| {
            let y = [xs[i as usize & 63], 0.01, 0.1, -0.02, 0.05, 0.01];
            let _ = black_box(plant.rhs_force(black_box(&y), [3000.0, 1000.0], 0.3));
        }),
    );
    let motion = Motion::Sine {
        amplitude: 0.01,
        omega: std::f64::consts::PI,
    };
    let fac = plant.qlv_factors(1e-3);
    let s0 = plant.relaxed_state(0.0, 0.0);
    row(
        "imposed-motion substep, 1 ms (profile)",
        kernel(reps, n, |i| {
            let t0 = black_box((i % 2000) as f64 * 1e-3);
            let _ = black_box(plant.step_imposed(&s0, &motion, [2000.0, 0.0], t0, 1e-3, &fac));
        }),
    );
    row(
        "QLV factors of a partial substep (6 exp)",
        kernel(reps, n, |i| {
            black_box(plant.qlv_factors(black_box(1e-4 + 1e-9 * (i & 63) as f64)));
        }),
    );
    let f_ext = InputPoly::held(0.0, 0.3);
    row(
        "RK4 substep, 1 ms (force mode, 4 RHS)",
        kernel(reps, n, |i| {
            let mut s = s0;
            s.delta = black_box(xs[i as usize & 63]);
            let _ = black_box(plant.step_force(&s, &f_ext, [2000.0, 0.0], 0.0, 1e-3));
        }),
    );
    let op = ObserverParams::default();
    let obs = DiscreteObserver::design(&op, 1e-3).expect("default observer");
    let x = V4::new(0.01, 0.001, 0.2, 0.3);
    row(
        "observer update (4x4 ZOH, eq 16)",
        kernel(reps, n, |i| {
            black_box(obs.propagate(black_box(&x), 0.1, [xs[i as usize & 63], 0.3]));
        }),
    );
    row(
        "observer design (CARE eq 19 + 7x7 expm)",
        kernel(reps, (n / 200).max(10), |_| {
            let _ = black_box(DiscreteObserver::design(black_box(&op), 1e-3));
        }),
    );
    // Whole steps without the FMI layer: the C-ABI figures minus these are the call overhead.
    let closed = Config::default();
    let mut open = Config::default();
    open.control.enabled = false;
    let mut force = open.clone();
    force.mode = MotionMode::Force;
    let v = Inputs {
        v_cmd: [2000.0, 0.0],
        f_ext: InputPoly::held(0.0, 0.3),
        ..Default::default()
    };
    let steps = 6000 / scale;
    row(
        "Simulation::do_step(1 ms) + outputs, closed loop",
        sim_step(reps, &closed, &v, 1e-3, steps),
    );
    row(
        "Simulation::do_step(1 ms) + outputs, open loop",
        sim_step(reps, &open, &v, 1e-3, steps),
    );
    row(
        "Simulation::do_step(1 ms) + outputs, force mode",
        sim_step(reps, &force, &v, 1e-3, steps),
    );
    // Model Exchange: one right-hand side (the derivatives of the 8 states) at varying
    // states, and one directional derivative (a dual-number pass over the same function).
    let mut me = Simulation::new(force.clone(), 0.0, &v).unwrap_or_else(|e| panic!("{e}"));
    row(
        "ME right-hand side (8 derivatives), force mode",
        kernel(reps, n, |i| {
            let mut x = me.me_states();
            x[0] = xs[i as usize & 63];
            x[2] = 0.01 * xs[(i as usize + 7) & 63];
            me.set_me_states(black_box(&x));
            black_box(me.me_derivatives(black_box(&v)).ok());
        }),
    );
    let seeds = MeInputs {
        v_in: [0.0; 2],
        delta_in: 0.0,
        delta_dot_in: 0.0,
        f_ext: 0.0,
    };
    let mut dx = [0.0; N_STATES];
    dx[0] = 1.0;
    row(
        "ME directional derivative (one seed, all unknowns)",
        kernel(reps, n, |i| {
            let mut x = me.me_states();
            x[0] = xs[i as usize & 63];
            me.set_me_states(black_box(&x));
            black_box(me.me_directional(black_box(&v), &dx, &seeds).ok());
        }),
    );
    rows
}
