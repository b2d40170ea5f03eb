//! Scalars shared by real and complex code.
//!
//! [`Scalar`] is the small trait every generic numerical routine is written against
//! (sparse products now; the Lanczos eigensolver and the regularized functional-map solve
//! later). It is implemented for `f32`, `f64` and [`Complex64`]. `conj` is the identity on
//! real types, so algorithms never branch on "is this complex?".

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};
use num_complex::Complex64;

/// A real or complex field element.
pub trait Scalar:
    Copy
    + Default
    + Debug
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// The real type underneath (`Self` for real scalars).
    type Real: Real;
    /// The additive identity.
    const ZERO: Self;
    /// The multiplicative identity.
    const ONE: Self;
    /// Whether the type is complex (imaginary parts are meaningful).
    const COMPLEX: bool;
    /// Embeds a real number.
    fn from_real(r: Self::Real) -> Self;
    /// Builds `re + i·im` (the imaginary part is dropped for real types).
    fn from_parts(re: Self::Real, im: Self::Real) -> Self;
    /// The real part.
    fn re(self) -> Self::Real;
    /// The imaginary part (zero for reals).
    fn im(self) -> Self::Real;
    /// The complex conjugate (identity for reals).
    fn conj(self) -> Self;
    /// `|x|²`.
    fn abs2(self) -> Self::Real;
    /// Multiplication by a real.
    fn scale(self, r: Self::Real) -> Self;
    /// Whether every component is finite.
    fn is_finite(self) -> bool;
    /// The components of a slice as reals, interleaved (`re, im, re, im, …` for complex;
    /// the slice itself for reals): lets kernels vectorise complex arithmetic by hand.
    fn as_parts(s: &[Self]) -> &[Self::Real];
    /// [`Scalar::as_parts`] for a mutable slice.
    fn as_parts_mut(s: &mut [Self]) -> &mut [Self::Real];
}

/// A real scalar: ordered, with a square root.
pub trait Real: Scalar<Real = Self> + PartialOrd {
    /// The square root.
    fn sqrt(self) -> Self;
    /// The absolute value.
    fn abs(self) -> Self;
    /// Machine epsilon.
    fn eps() -> Self;
    /// Conversion from `f64` (rounding for `f32`).
    fn from_f64(x: f64) -> Self;
    /// Conversion to `f64`.
    fn to_f64(self) -> f64;
}

macro_rules! impl_real {
    ($t:ty, $sqrt:path, $abs:path) => {
        impl Scalar for $t {
            type Real = $t;
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const COMPLEX: bool = false;
            #[inline]
            fn from_real(r: Self) -> Self {
                r
            }
            #[inline]
            fn from_parts(re: Self, _im: Self) -> Self {
                re
            }
            #[inline]
            fn re(self) -> Self {
                self
            }
            #[inline]
            fn im(self) -> Self {
                0.0
            }
            #[inline]
            fn conj(self) -> Self {
                self
            }
            #[inline]
            fn abs2(self) -> Self {
                self * self
            }
            #[inline]
            fn scale(self, r: Self) -> Self {
                self * r
            }
            #[inline]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            #[inline]
            fn as_parts(s: &[Self]) -> &[Self] {
                s
            }
            #[inline]
            fn as_parts_mut(s: &mut [Self]) -> &mut [Self] {
                s
            }
        }
        impl Real for $t {
            #[inline]
            fn sqrt(self) -> Self {
                $sqrt(self)
            }
            #[inline]
            fn abs(self) -> Self {
                $abs(self)
            }
            #[inline]
            fn eps() -> Self {
                <$t>::EPSILON
            }
            #[inline]
            fn from_f64(x: f64) -> Self {
                x as $t
            }
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
        }
    };
}

impl_real!(f64, libm::sqrt, libm::fabs);
impl_real!(f32, libm::sqrtf, libm::fabsf);

impl Scalar for Complex64 {
    type Real = f64;
    const ZERO: Self = Complex64::new(0.0, 0.0);
    const ONE: Self = Complex64::new(1.0, 0.0);
    const COMPLEX: bool = true;
    #[inline]
    fn from_real(r: f64) -> Self {
        Complex64::new(r, 0.0)
    }
    #[inline]
    fn from_parts(re: f64, im: f64) -> Self {
        Complex64::new(re, im)
    }
    #[inline]
    fn re(self) -> f64 {
        self.re
    }
    #[inline]
    fn im(self) -> f64 {
        self.im
    }
    #[inline]
    fn conj(self) -> Self {
        Complex64::new(self.re, -self.im)
    }
    #[inline]
    fn abs2(self) -> f64 {
        self.re * self.re + self.im * self.im
    }
    #[inline]
    fn scale(self, r: f64) -> Self {
        Complex64::new(self.re * r, self.im * r)
    }
    #[inline]
    fn is_finite(self) -> bool {
        self.re.is_finite() && self.im.is_finite()
    }
    #[inline]
    fn as_parts(s: &[Self]) -> &[f64] {
        // SAFETY: `Complex<f64>` is `#[repr(C)]` with fields `re, im` (num-complex
        // documents this layout), so `n` complex numbers are `2n` contiguous f64.
        unsafe { core::slice::from_raw_parts(s.as_ptr() as *const f64, 2 * s.len()) }
    }
    #[inline]
    fn as_parts_mut(s: &mut [Self]) -> &mut [f64] {
        // SAFETY: as in `as_parts`; the borrow is exclusive.
        unsafe { core::slice::from_raw_parts_mut(s.as_mut_ptr() as *mut f64, 2 * s.len()) }
    }
}
