//! Portable elementary functions: the transcendental functions of the model come from the
//! `libm` crate (a Rust port of musl's libm), compiled into the FMU, never from the C library
//! of the machine that loads it. glibc's `exp`, `log`, `pow`, `sin`, ... differ between
//! releases in the last bit, so results and restored FMU states would depend on the
//! importer's machine; with these, every machine computes the same bits. Only IEEE-exact
//! operations (+ - * /, `sqrt`, `abs`) are left to the hardware.
//!
//! The packaged library is tested to import no function of the system's libm.

use nalgebra::SMatrix;

/// 0 for a finite x, NaN for an infinite or NaN one (IEEE: inf 0 and NaN 0 are NaN). A sum of
/// these is NaN exactly when one x is not finite and never overflows: one test for many
/// values, the finite checks of a run.
#[inline(always)]
pub fn zero_if_finite(x: f64) -> f64 {
    x * 0.0
}

#[inline(always)]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}
#[inline(always)]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}
#[inline(always)]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}
#[inline(always)]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}
#[inline(always)]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}
/// `(sin x, cos x)`.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}
#[inline(always)]
pub fn asin(x: f64) -> f64 {
    libm::asin(x)
}
#[inline(always)]
pub fn acos(x: f64) -> f64 {
    libm::acos(x)
}
#[inline(always)]
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}
/// `atan2(y, x)`, the angle of the point (x, y).
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// `x.floor()`, bit for bit, in a few instructions: below 2^52 in magnitude through the
/// truncating conversion to an integer (exact there), else (integers already, infinities,
/// NaN) `f64::floor` itself. Without SSE4.1 the x86-64 baseline has no rounding instruction,
/// and `f64::floor` is a call of a software floor of some 30 instructions.
#[inline(always)]
pub fn floor(x: f64) -> f64 {
    if x.is_nan() || x.abs() >= 4_503_599_627_370_496.0 {
        return x.floor();
    }
    let i = x as i64 as f64;
    if i == x {
        // An integer (the sign of a zero kept).
        x
    } else if i > x {
        // A negative non-integer: truncation went up.
        i - 1.0
    } else {
        i
    }
}

/// Degree of the Taylor polynomial of [`expm`]: after scaling to a 1-norm <= 1/2 its
/// truncation error is below `0.5^19 / 19! < 2e-23`, far below rounding.
const EXPM_DEGREE: u32 = 18;

/// The matrix exponential `e^A` by scaling and squaring with a Taylor polynomial, with
/// arithmetic only (no libm call, unlike nalgebra's Padé version, whose `powf` and `log2`
/// choose its degree): `A` is halved `s` times until its 1-norm is at most 1/2 (exact
/// scalings by powers of two), the polynomial is evaluated in Horner form, and the result is
/// squared `s` times. Used for the zero-order hold of the observer (eq 16.2).
pub fn expm<const N: usize>(a: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    let norm1 = |m: &SMatrix<f64, N, N>| {
        m.column_iter()
            .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    let mut scaled = *a;
    let mut s = 0;
    while norm1(&scaled) > 0.5 && s < 1100 {
        scaled *= 0.5;
        s += 1;
    }
    let id = SMatrix::<f64, N, N>::identity();
    let mut e = id;
    for k in (1..=EXPM_DEGREE).rev() {
        e = id + scaled * e / f64::from(k);
    }
    for _ in 0..s {
        e = e * e;
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The portable functions agree with the host's to within the few ulps libraries differ by.
    #[test]
    fn close_to_the_host_libm() {
        for i in 0..2000 {
            let x = -20.0 + i as f64 * 0.0173;
            let ulps = |a: f64, b: f64| ((a - b) / (a.abs().max(b.abs()) * f64::EPSILON)).abs();
            assert!(ulps(exp(x), x.exp()) <= 1.0, "exp {x}");
            assert!(
                ulps(sin(x), x.sin()) <= 1.0 || (sin(x) - x.sin()).abs() < 1e-300,
                "sin {x}"
            );
            assert!(
                ulps(cos(x), x.cos()) <= 1.0 || (cos(x) - x.cos()).abs() < 1e-300,
                "cos {x}"
            );
            assert_eq!(sin_cos(x), (sin(x), cos(x)));
            let y = x.abs() + 1e-3;
            assert!(ulps(ln(y), y.ln()) <= 1.0, "ln {y}");
            assert!(ulps(powf(y, -0.125), y.powf(-0.125)) <= 1.0, "pow {y}");
            let u = (x / 20.0).clamp(-1.0, 1.0);
            assert!(ulps(asin(u), u.asin()) <= 1.0, "asin {u}");
            assert!(ulps(acos(u), u.acos()) <= 1.0, "acos {u}");
            assert!(ulps(atan(x), x.atan()) <= 1.0, "atan {x}");
            assert!(ulps(atan2(x, -0.7), x.atan2(-0.7)) <= 1.0, "atan2 {x}");
        }
    }

    /// The fast floor is `f64::floor` bit for bit: integers and half-integers of both signs,
    /// signed zeros, the largest non-integers, 2^52 and beyond, infinities, NaN, random values.
    #[test]
    fn floor_is_f64_floor() {
        let two52 = 4_503_599_627_370_496.0f64;
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            1e-300,
            -1e-300,
            two52,
            -two52,
            two52 - 0.5,
            -(two52 - 0.5),
            2.0 * two52 + 2.0,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..20_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            xs.push(f64::from_bits(s));
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            xs.push((u - 0.5) * 1e4);
            xs.push(((s % 2001) as f64 - 1000.0) * 0.5);
        }
        for x in xs {
            let (a, b) = (floor(x), x.floor());
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{x:e}: {a:e} vs {b:e}"
            );
        }
    }

    /// Against nalgebra's Padé exponential, and the identities e^0 = I, e^diag = diag(e^d),
    /// e^A e^-A = I, on matrices of very different norms.
    #[test]
    fn expm_agrees_with_pade_and_identities() {
        let mut seed = 0x9e3779b97f4a7c15u64;
        let mut r = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for scale in [1e-6, 0.3, 1.0, 7.0, 40.0] {
            let a = SMatrix::<f64, 7, 7>::from_fn(|_, _| r() * scale);
            let e = expm(&a);
            let reference = a.exp();
            let rel = (e - reference).norm() / reference.norm();
            assert!(rel < 1e-12, "scale {scale}: {rel}");
            let inv = expm(&(-a));
            assert!(
                (e * inv - SMatrix::<f64, 7, 7>::identity()).norm() < 1e-10 * e.norm() * inv.norm()
            );
        }
        assert_eq!(
            expm(&SMatrix::<f64, 4, 4>::zeros()),
            SMatrix::<f64, 4, 4>::identity()
        );
        let d = SMatrix::<f64, 3, 3>::from_diagonal(&nalgebra::Vector3::new(-3.0, 0.1, 2.5));
        let e = expm(&d);
        for (i, x) in [-3.0f64, 0.1, 2.5].iter().enumerate() {
            assert!((e[(i, i)] - x.exp()).abs() < 32.0 * f64::EPSILON * x.exp());
        }
    }
}
