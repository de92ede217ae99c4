//! Forged FMU states for the tests: a mirror of the serialized payload, written here
//! independently of `src/engine/saved.rs` (`tests/state_forgery.rs` checks that it re-encodes
//! a real state byte for byte), the envelope around it (the same for both faces; byte 12 says
//! which interface saved it), and the range of the films' elastic forces (eq 9) over the
//! stroke that bounds the QLV states of eq 8.
#![allow(dead_code)]

use de_actuator::fmu_state::crc32;
use de_actuator::model::{Params, Plant, PlantState};
use serde::{Deserialize, Serialize};

#[derive(Serialize, Deserialize, Debug, Clone)]
pub struct Ctl {
    pub rng: [u64; 4],
    pub next_sample: u64,
    pub next_tick: u64,
    pub meas: [f64; 2],
    pub xhat: [f64; 4],
    pub held_f_em: f64,
    pub held_y: [f64; 2],
    pub v_cmd: [f64; 2],
    pub saturated: [bool; 2],
}
#[derive(Serialize, Deserialize, Debug, Clone)]
pub struct SimS {
    pub time: f64,
    pub plant: PlantState,
    pub control: Ctl,
}
#[derive(Serialize, Deserialize, Debug, Clone)]
pub struct Saved {
    pub state: u8,
    pub reals: Vec<f64>,
    pub ints: Vec<i32>,
    pub bools: Vec<bool>,
    pub strings: Vec<Vec<u8>>,
    pub derivs: Vec<[f64; 2]>,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub sim: Option<SimS>,
    pub dirty: bool,
    pub last_step_status: u8,
    pub terminated: bool,
}

/// Splits an envelope into (header up to payload, payload).
pub fn split(bytes: &[u8]) -> (Vec<u8>, Vec<u8>) {
    // magic 8 | version 4 | interface 1 | GUID length 2 | GUID | payload length 8 | ...
    let glen = u16::from_le_bytes([bytes[13], bytes[14]]) as usize;
    let p0 = 15 + glen + 8;
    (
        bytes[..15 + glen].to_vec(),
        bytes[p0..bytes.len() - 4].to_vec(),
    )
}

/// Seals a payload behind `head` (up to the GUID) with its length and CRC-32.
pub fn envelope(head: &[u8], payload: &[u8]) -> Vec<u8> {
    let mut out = head.to_vec();
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let c = crc32(&out);
    out.extend_from_slice(&c.to_le_bytes());
    out
}

/// The mirror's payload must be used up exactly (as the FMU requires).
pub fn decode(bytes: &[u8]) -> (Vec<u8>, Saved) {
    let (h, p) = split(bytes);
    let (s, rest) = postcard::take_from_bytes(&p).expect("mirror decodes");
    assert!(
        rest.is_empty(),
        "{} bytes left after the mirror",
        rest.len()
    );
    (h, s)
}

/// The envelope of `s` encoded behind `head`.
pub fn encode(head: &[u8], s: &Saved) -> Vec<u8> {
    envelope(head, &postcard::to_allocvec(s).unwrap())
}

/// The least and greatest elastic force (eq 9) of each film over the open stroke, and 0,
/// sampled at 9,999 inner points of it. The FMU samples 4097 points, and the ends where the
/// spring assembles there: its range may be a little wider, by less than the tests' margins
/// (probes 1e-3 of the span beyond the limits and 1e-2 inside, limits compared to 1e-3).
pub fn elastic_range(plant: &Plant) -> ([f64; 2], [f64; 2]) {
    let d = plant.params.d;
    let (mut lo, mut hi) = ([0.0f64; 2], [0.0f64; 2]);
    for k in 1..10_000 {
        let fe = plant.elastic_forces(d * (k as f64 / 5_000.0 - 1.0));
        for j in 0..2 {
            lo[j] = lo[j].min(fe[j]);
            hi[j] = hi[j].max(fe[j]);
        }
    }
    (lo, hi)
}

/// Film and QLV parameters other than the defaults (a stiffer, more prestretched film, other
/// Prony weights and rates, open-loop voltages), and the reals that set them through the API.
pub fn other_film_and_qlv() -> (Params, [(&'static str, f64); 7]) {
    let mut p = Params::default();
    p.film.yeoh[0] *= 1.7;
    p.film.lambda_p *= 1.1;
    p.qlv.c1 = 0.4;
    p.qlv.nu = [20.0, 0.3];
    let reals = [
        ("film.C1", p.film.yeoh[0]),
        ("film.lambda_p", p.film.lambda_p),
        ("qlv.c1", p.qlv.c1),
        ("qlv.nu1", p.qlv.nu[0]),
        ("qlv.nu2", p.qlv.nu[1]),
        ("V1_in", 3000.0),
        ("V2_in", 500.0),
    ];
    (p, reals)
}
