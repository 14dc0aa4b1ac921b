//! The chain at run time: N = 1, 2 or 3 dispatched to the const-generic models, with the one
//! flatness map of [`ChainReference::at`] evaluated on a planned path.

use nalgebra::SVector;

use super::error::PlanError;
use super::num::{atan, sin_cos, sqrt, wrap};
use crate::ntrailer::flat::{ChainReference, ChainReferenceConfig, FlatJet};
use crate::ntrailer::{Chain1, Chain2, Chain3, NTrailerModel, NTrailerParams};
use crate::reference::Direction;

/// The chain's configuration at one point of a path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainState {
    /// q = (x, y, θ_N, …, θ_0), the first N + 3 entries used.
    pub q: [f64; 6],
    /// Every body's axle midpoint and heading (x, y, θ), body 0 the tractor, the first N + 1
    /// entries used.
    pub bodies: [[f64; 3]; 4],
    /// ψ_i = θ_{i−1} − θ_i at `hitch_rad[i − 1]`, the first N used \[rad\].
    pub hitch_rad: [f64; 3],
}

/// A validated chain of 1 to 3 trailers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ChainModel {
    One(Chain1<f64>),
    Two(Chain2<f64>),
    Three(Chain3<f64>),
}

/// The first N trailers of `p`.
fn first<const N: usize>(p: &NTrailerParams<f64, 3>) -> NTrailerParams<f64, N> {
    NTrailerParams { tractor: p.tractor, trailers: core::array::from_fn(|i| p.trailers[i]) }
}

fn state_of<const N: usize, const D: usize>(
    model: &NTrailerModel<f64, N, D>,
    flat: &dyn FlatJet<f64>,
    s_m: f64,
    direction: Direction,
) -> Option<ChainState> {
    let cfg = ChainReferenceConfig { min_speed_mps: 1e-6, direction };
    let r = ChainReference::<f64, D>::at(model, flat, s_m, &cfg).ok()?;
    Some(state_from_q(model, &r.q))
}

fn state_from_q<const N: usize, const D: usize>(
    model: &NTrailerModel<f64, N, D>,
    q: &SVector<f64, D>,
) -> ChainState {
    let mut out = ChainState { q: [0.0; 6], bodies: [[0.0; 3]; 4], hitch_rad: [0.0; 3] };
    for (k, v) in q.iter().enumerate() {
        out.q[k] = *v;
    }
    for body in 0..=N {
        out.bodies[body] = model.body_pose(q, body).unwrap_or([0.0; 3]);
    }
    for i in 1..=N {
        out.hitch_rad[i - 1] = wrap(out.bodies[i - 1][2] - out.bodies[i][2]);
    }
    out
}

impl ChainModel {
    /// The model of the first `trailers` trailers of `params`.
    pub fn new(params: &NTrailerParams<f64, 3>, trailers: usize) -> Result<Self, PlanError> {
        let err = |e: crate::Error| match e {
            crate::Error::InvalidParameter { name } => PlanError::InvalidChain { field: name },
            _ => PlanError::Internal { what: "chain model" },
        };
        match trailers {
            1 => Ok(Self::One(NTrailerModel::new(first::<1>(params)).map_err(err)?)),
            2 => Ok(Self::Two(NTrailerModel::new(first::<2>(params)).map_err(err)?)),
            3 => Ok(Self::Three(NTrailerModel::new(first::<3>(params)).map_err(err)?)),
            _ => Err(PlanError::TrailerCount { trailers }),
        }
    }

    /// N.
    pub fn trailers(&self) -> usize {
        match self {
            Self::One(_) => 1,
            Self::Two(_) => 2,
            Self::Three(_) => 3,
        }
    }

    /// L_i of trailer i at index i − 1 \[m\].
    pub fn lengths(&self) -> [f64; 3] {
        let mut out = [0.0; 3];
        let n = self.trailers();
        for (i, l) in out.iter_mut().enumerate().take(n) {
            *l = match self {
                Self::One(m) => m.params().trailers[i].length_m,
                Self::Two(m) => m.params().trailers[i].length_m,
                Self::Three(m) => m.params().trailers[i].length_m,
            };
        }
        out
    }

    /// The chain where the last axle follows `flat` (its "time" the arc length, speed 1) at
    /// `s_m`, moving in `direction`; `None` where the flatness map refuses the point.
    pub fn state(&self, flat: &dyn FlatJet<f64>, s_m: f64, direction: Direction) -> Option<ChainState> {
        match self {
            Self::One(m) => state_of(m, flat, s_m, direction),
            Self::Two(m) => state_of(m, flat, s_m, direction),
            Self::Three(m) => state_of(m, flat, s_m, direction),
        }
    }

    /// The chain at rest with the last axle at `pose` (x, y, θ_N) and hitch angles `hitch_rad`.
    pub fn state_at_rest(&self, pose: [f64; 3], hitch_rad: &[f64; 3]) -> ChainState {
        let n = self.trailers();
        let lengths = self.lengths();
        let mut out = ChainState { q: [0.0; 6], bodies: [[0.0; 3]; 4], hitch_rad: [0.0; 3] };
        out.bodies[n] = pose;
        for i in (1..=n).rev() {
            let [x, y, th] = out.bodies[i];
            let (s, c) = sin_cos(th);
            out.bodies[i - 1] = [x + lengths[i - 1] * c, y + lengths[i - 1] * s, wrap(th + hitch_rad[i - 1])];
            out.hitch_rad[i - 1] = hitch_rad[i - 1];
        }
        out.q[0] = pose[0];
        out.q[1] = pose[1];
        for body in 0..=n {
            out.q[2 + n - body] = out.bodies[body][2];
        }
        out
    }

    /// The steady-state hitch angles of the chain whose last axle runs on a circle of signed
    /// curvature `kappa_per_m` (either direction): tan ψ_N = L_N·κ_N, and each axle ahead runs
    /// on the circle of radius √(R_i² + L_i²) about the same centre.
    pub fn steady_hitch(&self, kappa_per_m: f64) -> [f64; 3] {
        let n = self.trailers();
        let lengths = self.lengths();
        let mut out = [0.0; 3];
        let mut kappa = kappa_per_m;
        for i in (1..=n).rev() {
            let l = lengths[i - 1];
            out[i - 1] = atan(l * kappa);
            kappa /= sqrt(1.0 + l * l * kappa * kappa);
        }
        out
    }
}
