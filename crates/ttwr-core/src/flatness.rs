//! The flatness map (7)–(10): from a flat output (x_r, y_r) and its derivatives to the
//! [`Reference`] (ERRATA 2): [`Reference::at`], [`Reference::at_without_angles`] and
//! [`Reference::pose_at`]. Apart from the reference's types so that the flat outputs can name
//! those types (their tabulated-reference hook) without importing the map.

use crate::error::Error;
use crate::flat::FlatOutput;
use crate::math::Real;
use crate::math::{lit, wrap_angle};
use crate::reference::{Direction, Reference, ReferenceConfig, ReferencePose};

/// What the pose and the rates of the flatness map share: the checked sample, the pose, the
/// speed v = |Ṗ1|, the yaw rate ω1r = c/v², the direction's sign and tan ψr.
struct Base<T> {
    pose: ReferencePose<T>,
    v: T,
    w: T,
    sign: T,
    tan_psi_r: T,
}

impl<T: Real> Base<T> {
    /// The checked sample and the shared part at `t_s`; θ1r and θ0r only `with_angles` (NaN
    /// otherwise: [`Reference::at_without_angles`]).
    #[inline(always)]
    fn at<F: FlatOutput<T> + ?Sized>(
        flat: &F,
        t_s: T,
        cfg: &ReferenceConfig<T>,
        with_angles: bool,
    ) -> Result<(crate::flat::FlatSample<T>, Self), Error> {
        if !t_s.is_finite() {
            return Err(Error::NonFinite { what: "reference time" });
        }
        let f = flat.sample(t_s);
        if !(f.x.iter().chain(f.y.iter()).all(|v| v.is_finite())) {
            return Err(Error::NonFinite { what: "flat-output sample" });
        }
        let [x0, x1, x2, ..] = f.x;
        let [y0, y1, y2, ..] = f.y;
        let speed = (x1 * x1 + y1 * y1).sqrt();
        // The sample is finite, so the speed is too: a plain comparison suffices.
        if speed <= cfg.min_speed_mps {
            return Err(Error::ReferenceSpeedTooLow);
        }
        let v = speed;
        let w = (x1 * y2 - y1 * x2) / (v * v);
        let sign = match cfg.direction {
            Direction::Forward => T::one(),
            Direction::Reverse => -T::one(),
        };
        let tan_psi_r = cfg.d_m * w / (sign * v);
        let (th1r, th0r) = if with_angles {
            let th1r = (sign * y1).atan2(sign * x1);
            (th1r, wrap_angle(th1r + tan_psi_r.atan()))
        } else {
            (lit::<T>(f64::NAN), lit::<T>(f64::NAN))
        };
        let pose =
            ReferencePose { xr: x0, yr: y0, th1r, sin_th1r: sign * y1 / v, cos_th1r: sign * x1 / v, th0r };
        Ok((f, Self { pose, v, w, sign, tan_psi_r }))
    }
}

impl<T: Real> Reference<T> {
    /// Evaluates the flatness map for `flat` at `t_s`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite time or sample, [`Error::ReferenceSpeedTooLow`] where
    /// |u1r| ≤ `cfg.min_speed_mps`. `cfg` is assumed validated ([`ReferenceConfig::validate`]).
    #[inline(always)]
    pub fn at<F: FlatOutput<T> + ?Sized>(flat: &F, t_s: T, cfg: &ReferenceConfig<T>) -> Result<Self, Error> {
        Self::evaluate(flat, t_s, cfg, true)
    }

    /// [`Reference::at`] without the angles θ1r (7) and θ0r (8), which are NaN; every other
    /// field is the same to the bit. For the inner stages of an RK4 step: the tracking law needs
    /// only the sine and cosine of θ1r (its domain test compares cos e_θ1), and an inner stage's
    /// tracking error is neither recorded nor returned. It saves an atan2 and an atan: 2–3 % of
    /// a continuous run (docs/performance.md).
    ///
    /// # Errors
    /// As [`Reference::at`].
    #[inline(always)]
    pub fn at_without_angles<F: FlatOutput<T> + ?Sized>(
        flat: &F,
        t_s: T,
        cfg: &ReferenceConfig<T>,
    ) -> Result<Self, Error> {
        Self::evaluate(flat, t_s, cfg, false)
    }

    #[inline(always)]
    fn evaluate<F: FlatOutput<T> + ?Sized>(
        flat: &F,
        t_s: T,
        cfg: &ReferenceConfig<T>,
        with_angles: bool,
    ) -> Result<Self, Error> {
        // A flat output that carries the map already evaluated (a sweep's shared table) gives
        // the same bits without the sample and the divisions below.
        if let Some(r) = flat.tabulated_reference(t_s, cfg, with_angles) {
            return Ok(r);
        }
        let (f, base) = Base::at(flat, t_s, cfg, with_angles)?;
        let [_, x1, x2, x3, x4] = f.x;
        let [_, y1, y2, y3, y4] = f.y;
        let Base { pose, v, w, sign, .. } = base;
        let two: T = lit(2.0);
        let d = cfg.d_m;
        // Speed and curvature-rate algebra in v = |Ṗ1| and c = ẋÿ − ẏẍ.
        let p = x1 * x2 + y1 * y2;
        let p_dot = x2 * x2 + y2 * y2 + x1 * x3 + y1 * y3;
        let c_dot = x1 * y3 - y1 * x3;
        let c_ddot = x2 * y3 - y2 * x3 + x1 * y4 - y1 * x4;
        let v2 = v * v;
        let v_dot = p / v;
        let v_ddot = (p_dot - v_dot * v_dot) / v;
        let w_dot = (c_dot - two * w * v * v_dot) / v2;
        let w_ddot =
            (c_ddot - lit::<T>(4.0) * w_dot * v * v_dot - two * w * (v_dot * v_dot + v * v_ddot)) / v2;
        let (u1, u1_dot, u1_ddot) = (sign * v, sign * v_dot, sign * v_ddot);
        // ψr = atan(d·ω/u1) (8), ψ̇r = d·N/Dn with N = ω̇u1 − ωu̇1, Dn = u1² + d²ω².
        let n = w_dot * u1 - w * u1_dot;
        let n_dot = w_ddot * u1 - w * u1_ddot;
        let dn = u1 * u1 + d * d * w * w;
        let dn_dot = two * (u1 * u1_dot + d * d * w * w_dot);
        let psi_r_dot = d * n / dn;
        let psi_r_ddot = d * (n_dot * dn - n * dn_dot) / (dn * dn);
        let u1_sq = u1 * u1;
        Ok(Self {
            t_s,
            xr: pose.xr,
            yr: pose.yr,
            th1r: pose.th1r,
            sin_th1r: pose.sin_th1r,
            cos_th1r: pose.cos_th1r,
            th0r: pose.th0r,
            u1r: u1,
            omega1r: w,
            u2r: w + psi_r_dot,
            du1r: u1_dot,
            domega1r: w_dot,
            du2r: w_dot + psi_r_ddot,
            tan_psi_r: base.tan_psi_r,
            dtan_psi_r: d * n / u1_sq,
            ddtan_psi_r: d * (n_dot / u1_sq - two * n * u1_dot / (u1_sq * u1)),
        })
    }

    /// The reference pose alone at `t_s`: what a plant sample's record and the tracking error
    /// need, without the rates a controller update needs (a sampled loop records every plant
    /// step but updates once per period). The same numbers, to the bit, as the pose of
    /// [`Reference::at`].
    ///
    /// # Errors
    /// As [`Reference::at`].
    #[inline(always)]
    pub fn pose_at<F: FlatOutput<T> + ?Sized>(
        flat: &F,
        t_s: T,
        cfg: &ReferenceConfig<T>,
    ) -> Result<ReferencePose<T>, Error> {
        // The pose of a tabulated full reference is the pose evaluated here, to the bit.
        if let Some(r) = flat.tabulated_reference(t_s, cfg, true) {
            return Ok(r.pose());
        }
        Base::at(flat, t_s, cfg, true).map(|(_, base)| base.pose)
    }
}
