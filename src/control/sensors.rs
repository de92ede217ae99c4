//! The sampled sensors: position and interaction force, read every `sensor.Ts` and held, with
//! zero-mean Gaussian noise from a seeded generator. Sample k always takes the k-th pair of
//! normal draws, so the sequence does not depend on the master's communication step.

use crate::math;
use serde::{Deserialize, Serialize};

/// xoshiro256++ (Blackman and Vigna), seeded through splitmix64. Small, fast, and its whole
/// state is four words, so it serializes with the FMU state.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        Rng {
            s: [next(), next(), next(), next()],
        }
    }

    /// The all-zero state, which no seed gives (for tests of the checks that refuse it).
    #[cfg(test)]
    pub fn zero_for_tests() -> Self {
        Rng { s: [0; 4] }
    }

    /// False for the all-zero state, the one state the generator can never be in.
    pub fn is_valid(&self) -> bool {
        self.s.iter().any(|&w| w != 0)
    }

    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in (0, 1]: the top 53 bits, never 0.
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Two independent standard normal draws (Box-Muller).
    #[inline(always)]
    pub fn normal_pair(&mut self) -> [f64; 2] {
        let r = (-2.0 * math::ln(self.uniform())).sqrt();
        let (s, c) = math::sin_cos(2.0 * std::f64::consts::PI * self.uniform());
        [r * c, r * s]
    }
}

/// Sensor settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorParams {
    /// Sampling period (s).
    pub ts: f64,
    /// Noise variances of position (m^2) and force (N^2).
    pub var: [f64; 2],
    pub noise: bool,
    pub seed: i32,
}

impl Default for SensorParams {
    fn default() -> Self {
        SensorParams {
            ts: 1e-3,
            var: [8e-10, 1e-4],
            noise: true,
            seed: 1,
        }
    }
}

/// One sample of [delta, F_int], with noise when enabled.
#[inline(always)]
pub fn sample(p: &SensorParams, rng: &mut Rng, truth: [f64; 2]) -> [f64; 2] {
    if !p.noise {
        return truth;
    }
    let z = rng.normal_pair();
    [
        truth[0] + p.var[0].sqrt() * z[0],
        truth[1] + p.var[1].sqrt() * z[1],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The generator's normals have the right mean and variance, and seeds differ.
    #[test]
    fn normal_statistics() {
        let mut r = Rng::new(42);
        let n = 200_000;
        let (mut s1, mut s2, mut s12) = (0.0, 0.0, 0.0);
        for _ in 0..n / 2 {
            let [a, b] = r.normal_pair();
            s1 += a + b;
            s2 += a * a + b * b;
            s12 += a * b;
        }
        let mean = s1 / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.01, "{var}");
        assert!((s12 / (n / 2) as f64).abs() < 0.01);
        assert_ne!(Rng::new(1).next_u64(), Rng::new(2).next_u64());
        assert_eq!(Rng::new(7), Rng::new(7));
    }
}
