//! The compliant slider-crank bias spring: closed-form position analysis (eq 10) and the
//! force of the three legs (eq 11). A negative-stiffness spring around the central position.

use super::dual::Scalar;
use super::params::Params;
use std::f64::consts::PI;

/// The mechanism cannot be assembled at `x`: the crank circle and the rod circle do not meet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AssemblyError {
    /// Platform position x (m).
    pub x: f64,
    /// The cosine of the crank offset angle that came out beyond ±1.
    pub cos_arg: f64,
}

impl std::fmt::Display for AssemblyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the slider-crank cannot be assembled at x = {} m (acos argument {} is outside [-1, 1])",
            self.x, self.cos_arg
        )
    }
}

/// One leg of the bias spring (the force law multiplies by three legs).
#[derive(Clone, Debug, PartialEq)]
pub struct SliderCrank {
    e: f64,
    r_c: f64,
    r_r: f64,
    k: [f64; 3],
    theta_c0: f64,
    theta_p0: f64,
}

/// Joint angles of the slider-crank at one position (rad).
#[derive(Clone, Copy, Debug)]
pub struct Angles<T> {
    pub theta_c: T,
    pub theta_p: T,
}

/// The angles at one position, with the sines and cosines that eq 11 needs.
#[derive(Clone, Copy, Debug)]
struct Configuration<T> {
    angles: Angles<T>,
    cos_c: T,
    sin_c: T,
    cos_p: T,
    sin_p: T,
}

impl SliderCrank {
    pub fn new(p: &Params) -> Self {
        let s = &p.spring;
        SliderCrank {
            e: s.e,
            r_c: s.r_c,
            r_r: s.r_r,
            k: s.k,
            theta_c0: s.theta_c0,
            theta_p0: s.theta_p0,
        }
    }

    /// Position analysis, eq 10, the paper's branch: the crank tip is on the circle of
    /// radius r_c about O and at distance r_r from P = (x, e).
    #[inline]
    pub fn angles<T: Scalar>(&self, x: T) -> Result<Angles<T>, AssemblyError> {
        Ok(self.configuration(x)?.angles)
    }

    /// The angles of eq 10 with their sines and cosines. These come from the same right
    /// triangles as the angles (sqrt instead of sin/cos/atan calls), which makes eq 11 cost
    /// three inverse trigonometric calls instead of a dozen trigonometric ones.
    #[inline]
    fn configuration<T: Scalar>(&self, x: T) -> Result<Configuration<T>, AssemblyError> {
        let (cos_arg, rho) = self.crank_offset_cos(x)?;
        // theta_c = beta + gamma, beta = atan2(e, x) (the direction of P), gamma = acos(cos_arg).
        let (cos_b, sin_b) = (x / rho, T::cst(self.e) / rho);
        let sin_g = (-(cos_arg * cos_arg) + 1.0).sqrt();
        let cos_c = cos_b * cos_arg - sin_b * sin_g;
        let sin_c = sin_b * cos_arg + cos_b * sin_g;
        // theta_c in (0, pi), where the mechanism works (91.75 deg at x = d), from its cosine
        // and sine: pi/2 - atan(cot theta_c), one atan instead of atan2 and acos; the
        // sum of the two angles elsewhere.
        let theta_c = if sin_c.value() > 0.0 {
            -(cos_c / sin_c).atan() + PI / 2.0
        } else {
            T::cst(self.e).atan2(x) + cos_arg.acos()
        };
        // theta_p = pi - asin(s): sin theta_p = s, cos theta_p = -sqrt(1 - s^2).
        let sin_p = (sin_c * self.r_c - self.e) / self.r_r;
        let theta_p = -sin_p.asin() + PI;
        let cos_p = -(-(sin_p * sin_p) + 1.0).sqrt();
        Ok(Configuration {
            angles: Angles { theta_c, theta_p },
            cos_c,
            sin_c,
            cos_p,
            sin_p,
        })
    }

    /// The cosine of the angle between OP and the crank (law of cosines in eq 10), or the
    /// error when it lies outside [-1, 1]: then the circles do not meet. Also gives rho = |OP|.
    #[inline]
    fn crank_offset_cos<T: Scalar>(&self, x: T) -> Result<(T, T), AssemblyError> {
        let rho2 = x * x + self.e * self.e;
        let rho = rho2.sqrt();
        let cos_arg =
            (rho2 + (self.r_c * self.r_c - self.r_r * self.r_r)) / (rho * (2.0 * self.r_c));
        let c = cos_arg.value();
        // NaN fails this test too.
        if !(-1.0..=1.0).contains(&c) {
            return Err(AssemblyError {
                x: x.value(),
                cos_arg: c,
            });
        }
        Ok((cos_arg, rho))
    }

    /// Checks that the mechanism assembles at `x`: the same test as [`Self::angles`], without
    /// computing the angles.
    #[inline]
    pub fn check_assembly(&self, x: f64) -> Result<(), AssemblyError> {
        self.crank_offset_cos(x).map(|_| ())
    }

    /// Whether the mechanism assembles at every x in [x_lo, x_hi] (0 <= x_lo) with the acos
    /// argument at least 1e-9 inside [-1, 1], so that no rounding of its evaluation can take
    /// it out: then [`Self::check_assembly`] passes at every x of the range and need not be
    /// called. The argument g = (rho^2 + k) / (2 r_c rho), k = r_c^2 - r_r^2, with
    /// rho = |OP| = sqrt(x^2 + e^2) increasing in x >= 0, is increasing in rho for k <= 0 and
    /// convex with a positive minimum for k > 0 (eq 10): its largest value is at an end, and
    /// its smallest is at an end or positive, so the two ends bound it.
    pub fn assembles_with_margin(&self, x_lo: f64, x_hi: f64) -> bool {
        const MARGIN: f64 = 1e-9;
        let inside = |x: f64| {
            let rho2 = x * x + self.e * self.e;
            let c = (rho2 + (self.r_c * self.r_c - self.r_r * self.r_r))
                / (rho2.sqrt() * (2.0 * self.r_c));
            c.abs() <= 1.0 - MARGIN
        };
        x_lo >= 0.0 && x_hi >= x_lo && inside(x_lo) && inside(x_hi)
    }

    /// Joint deflections Psi_1..3 (rad), below eq 11.
    #[inline]
    fn deflections<T: Scalar>(&self, a: &Angles<T>) -> [T; 3] {
        let psi1 = a.theta_c - self.theta_c0;
        let psi3 = a.theta_p - self.theta_p0;
        [psi1, psi3 - psi1, psi3]
    }

    /// Bias spring force F_s(x) of the three legs (N), eq 11.
    #[inline]
    pub fn force<T: Scalar>(&self, x: T) -> Result<T, AssemblyError> {
        let g = self.configuration(x)?;
        let [psi1, psi2, psi3] = self.deflections(&g.angles);
        let (cos_c, sin_c, cos_p, sin_p) = (g.cos_c, g.sin_c, g.cos_p, g.sin_p);
        // alpha = atan(e / x): cos alpha = 1 / sqrt(1 + (e/x)^2), sin alpha = (e/x) cos alpha.
        let u = T::cst(self.e) / x;
        let cos_a = T::cst(1.0) / (u * u + 1.0).sqrt();
        let sin_a = u * cos_a;
        // sin(theta_p - theta_c) and sin(theta_c - alpha) by the subtraction formulas.
        let sin_pc = sin_p * cos_c - cos_p * sin_c;
        let sin_ca = sin_c * cos_a - cos_c * sin_a;
        let f1 = psi1 * cos_p * (3.0 * self.k[0]) / (sin_pc * self.r_c);
        let f2 = psi2 * cos_a * (3.0 * self.k[1]) / (sin_ca * self.r_c);
        let f3 = psi3 * cos_c * (3.0 * self.k[2]) / (x * sin_c - cos_c * self.e);
        Ok(f1 + f2 + f3)
    }

    /// Strain energy of the joints of the three legs, 3 * sum_j k_j Psi_j^2 / 2 (J).
    /// Its derivative in x equals eq 11.
    pub fn energy<T: Scalar>(&self, x: T) -> Result<T, AssemblyError> {
        let a = self.angles(x)?;
        let psi = self.deflections(&a);
        let mut w = T::cst(0.0);
        for (p, k) in psi.iter().zip(self.k) {
            w = w + *p * *p * (1.5 * k);
        }
        Ok(w)
    }

    /// Checks that the mechanism assembles for every x in [x_lo, x_hi]: the acos argument is a
    /// smooth function of rho = |P|, so a dense sample plus both ends covers the range.
    pub fn check_range(&self, x_lo: f64, x_hi: f64) -> Result<(), AssemblyError> {
        const N: usize = 400;
        for i in 0..=N {
            let x = x_lo + (x_hi - x_lo) * i as f64 / N as f64;
            self.check_assembly(x)?;
        }
        // The acos argument is extremal at rho^2 = r_c^2 - r_r^2 (when that lies in the range).
        let k = self.r_c * self.r_c - self.r_r * self.r_r;
        if k > self.e * self.e {
            let x_star = (k - self.e * self.e).sqrt();
            if x_star > x_lo && x_star < x_hi {
                self.check_assembly(x_star)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::dual::Dual;

    fn crank() -> SliderCrank {
        SliderCrank::new(&Params::default())
    }

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// docs/model.md bias-spring checks: angles at x = d, F_s at 10/20/30 mm, dF_s/dx at 20 mm.
    #[test]
    fn spring_checks() {
        let s = crank();
        let a = s.angles(0.020).unwrap();
        assert!(
            rel(a.theta_c.to_degrees(), 91.751) < 5e-5,
            "{}",
            a.theta_c.to_degrees()
        );
        assert!(
            rel(a.theta_p.to_degrees(), 173.27) < 5e-5,
            "{}",
            a.theta_p.to_degrees()
        );
        for (x, want) in [(0.010, 2.10625), (0.020, -0.05190), (0.030, -2.13674)] {
            let f = s.force(x).unwrap();
            assert!(rel(f, want) < 5e-5, "F_s({x}) = {f}, want {want}");
        }
        let k = s.force(Dual::new(0.020, 1.0)).unwrap().d;
        assert!(rel(k, -221.19) < 5e-5, "dF_s/dx = {k}");
    }

    /// Eq 11 is the derivative of the joint strain energy (central difference and dual number).
    #[test]
    fn force_is_energy_derivative() {
        let s = crank();
        for i in 1..40 {
            let x = 0.001 * i as f64;
            let f = s.force(x).unwrap();
            let h = 1e-7;
            let fd = (s.energy(x + h).unwrap() - s.energy(x - h).unwrap()) / (2.0 * h);
            assert!(
                (f - fd).abs() < 1e-6 * (1.0 + f.abs()),
                "x={x}: {f} vs {fd}"
            );
            let ad = s.energy(Dual::new(x, 1.0)).unwrap().d;
            assert!(
                (f - ad).abs() < 1e-10 * (1.0 + f.abs()),
                "x={x}: {f} vs {ad}"
            );
        }
    }

    /// The force law with sines and cosines from the triangles agrees with eq 11 written with
    /// the trigonometric functions of the angles, in value and in its dual-number derivative.
    #[test]
    fn matches_the_trigonometric_form_of_eq_11() {
        fn direct<T: Scalar>(s: &SliderCrank, x: T) -> T {
            let rho2 = x * x + s.e * s.e;
            let cos_arg = (rho2 + (s.r_c * s.r_c - s.r_r * s.r_r)) / (rho2.sqrt() * (2.0 * s.r_c));
            let tc = T::cst(s.e).atan2(x) + cos_arg.acos();
            let tp = -((tc.sin() * s.r_c - s.e) / s.r_r).asin() + PI;
            let (psi1, psi3) = (tc - s.theta_c0, tp - s.theta_p0);
            let alpha = (T::cst(s.e) / x).atan();
            let f1 = psi1 * tp.cos() * (3.0 * s.k[0]) / ((tp - tc).sin() * s.r_c);
            let f2 = (psi3 - psi1) * alpha.cos() * (3.0 * s.k[1]) / ((tc - alpha).sin() * s.r_c);
            let f3 = psi3 * tc.cos() * (3.0 * s.k[2]) / (x * tc.sin() - tc.cos() * s.e);
            f1 + f2 + f3
        }
        let s = crank();
        let (mut worst_f, mut worst_k) = (0.0f64, 0.0f64);
        for i in 1..4000 {
            let x = 1e-5 * i as f64;
            let (a, b) = (
                s.force(Dual::new(x, 1.0)).unwrap(),
                direct(&s, Dual::new(x, 1.0)),
            );
            worst_f = worst_f.max((a.v - b.v).abs() / (1.0 + b.v.abs()));
            worst_k = worst_k.max((a.d - b.d).abs() / (1.0 + b.d.abs()));
        }
        assert!(
            worst_f < 1e-13 && worst_k < 1e-11,
            "{worst_f:e}, {worst_k:e}"
        );
    }

    /// theta_c from its cosine and sine (pi/2 - atan(cot theta_c)) is the sum of eq 10's two
    /// angles, atan2(e, x) + acos(cos_arg), to rounding over the whole stroke 0 < x < 2 d.
    #[test]
    fn theta_c_by_its_cotangent_is_eq_10() {
        let s = crank();
        for i in 1..4000 {
            let x = 1e-5 * i as f64;
            let rho2 = x * x + s.e * s.e;
            let c = (rho2 + (s.r_c * s.r_c - s.r_r * s.r_r)) / (rho2.sqrt() * (2.0 * s.r_c));
            let sum = s.e.atan2(x) + c.acos();
            let got = s.angles(x).unwrap().theta_c;
            assert!((got - sum).abs() < 4e-15, "x = {x}: {got} vs {sum}");
        }
    }

    /// Beyond the geometric range the position analysis reports an error, never NaN.
    #[test]
    fn unreachable_position_is_an_error() {
        let s = crank();
        assert!(s.check_range(0.0, 0.040).is_ok());
        let err = s.force(0.2).unwrap_err();
        assert!(err.cos_arg > 1.0);
        assert!(s.force(f64::NAN).is_err());
        let mut p = Params::default();
        p.spring.r_r = 0.002;
        assert!(SliderCrank::new(&p).check_range(0.0, 0.04).is_err());
    }
}
