//! The one error type of the core: small, `Copy`, and usable without an allocator.

use core::fmt;

/// Every way a core computation can refuse its input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Error {
    /// A vehicle parameter or gain is non-finite, or non-positive where it must be positive.
    InvalidParameter {
        /// The name of the offending field.
        name: &'static str,
    },
    /// An input (state, time, torque, flat-output sample) is NaN or infinite.
    NonFinite {
        /// What was not finite.
        what: &'static str,
    },
    /// The reference speed |u1r| is at or below the configured minimum: the flatness map (7)–(10)
    /// and the kinematic law (18) need u1r ≠ 0 (Property 1).
    ReferenceSpeedTooLow,
    /// |e_θ1| reached the law's limit near π/2, where z3 = tan e_θ1 and 1/cos³ e_θ1 in (15) blow up.
    TrailerHeadingErrorLimit,
    /// |ψ| = |θ0 − θ1| reached the limit near π/2 (jackknife): tan ψ in (4) and (15) blows up.
    HitchAngleLimit,
    /// A matrix that must be invertible is (numerically) singular.
    Singular {
        /// Which matrix.
        what: &'static str,
    },
    /// The kinematic law (15)–(18) is derived for an on-axle hitch; the controller's model must have d0 = 0.
    OffAxleModel,
    /// A time went back where times must not decrease (an estimator's events and estimates).
    OutOfOrder {
        /// Which time.
        what: &'static str,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter { name } => {
                write!(
                    f,
                    "invalid parameter `{name}`: must be finite (and positive where a length, mass, inertia or gain)"
                )
            }
            Error::NonFinite { what } => write!(f, "non-finite input: {what}"),
            Error::ReferenceSpeedTooLow => write!(
                f,
                "reference speed |u1r| is (nearly) zero: the flatness map and the kinematic law need a moving reference (Property 1)"
            ),
            Error::TrailerHeadingErrorLimit => write!(
                f,
                "trailer heading error |e_theta1| reached its limit near pi/2: outside the kinematic law's domain"
            ),
            Error::HitchAngleLimit => {
                write!(f, "hitch angle |theta0 - theta1| reached its limit near pi/2 (jackknife)")
            }
            Error::Singular { what } => write!(f, "singular matrix: {what}"),
            Error::OutOfOrder { what } => write!(f, "out of order: {what} went back"),
            Error::OffAxleModel => write!(
                f,
                "the kinematic law is derived for an on-axle hitch: the controller model needs d0 = 0"
            ),
        }
    }
}

impl core::error::Error for Error {}
