//! The flat output of a run ([`ScenarioFlat`]), and its reference evaluated once on the run's
//! time grid for the runs that share it ([`ReferenceTable`]; docs/sweep-reference-cache.md; the
//! sharing itself is [`crate::run::shared_reference`]). One file, because each holds the other: a
//! table is one kind of flat output, and it keeps the plain flat output it tabulates.
//!
//! A run's reference, the flatness map (7)–(10) of its flat output, depends only on the
//! trajectory, on how the controller's model generates it ([`ReferenceConfig`]: trailer length,
//! minimum speed, direction) and on the instants the loop asks for it. A [`ReferenceTable`] holds
//! it evaluated once on the run's time grid; a run reads it through [`ScenarioFlat::Tabulated`],
//! whose [`FlatOutput::tabulated_reference`] the core's flatness map asks first. An entry is the
//! very value the map gives there ([`ReferenceTable::lookup`] checks the configuration and the
//! time to the bit, and answers `None` for anything else, which is then evaluated as before), so a
//! run gives the same bits with or without the table.

use std::sync::Arc;

use ttwr_core::closed_loop::Timing;
use ttwr_core::flat::{FlatOutput, FlatSample, Trajectory};
use ttwr_core::reference::{Direction, Reference, ReferenceConfig};
use ttwr_core::spline::{Piece, Spline};

use crate::error::SimError;
use crate::scenario::Scenario;

/// The spline of a scenario: its pieces on the heap.
pub type VecSpline = Spline<f64, Vec<Piece<f64>>>;

/// The flat output of a run: a built-in trajectory, or a built spline shared by reference
/// count (cloning a controller does not copy the pieces), or either with its reference already
/// evaluated on the run's time grid (shared by the runs of a batch).
#[derive(Debug, Clone)]
pub enum ScenarioFlat {
    /// A core trajectory.
    Builtin(Trajectory<f64>),
    /// A spline.
    Spline(Arc<VecSpline>),
    /// A scenario's flat output ([`ReferenceTable::flat`]) with its reference tabulated: the
    /// flatness map reads the table where it holds the instant, and samples the flat output
    /// elsewhere, with the same bits either way (docs/sweep-reference-cache.md).
    Tabulated(Arc<ReferenceTable>),
}

impl FlatOutput<f64> for ScenarioFlat {
    #[inline]
    fn sample(&self, t_s: f64) -> FlatSample<f64> {
        match self {
            ScenarioFlat::Builtin(t) => t.sample(t_s),
            ScenarioFlat::Spline(s) => s.sample(t_s),
            ScenarioFlat::Tabulated(r) => r.sample(t_s),
        }
    }

    #[inline(always)]
    fn tabulated_reference(
        &self,
        t_s: f64,
        cfg: &ReferenceConfig<f64>,
        with_angles: bool,
    ) -> Option<Reference<f64>> {
        match self {
            ScenarioFlat::Tabulated(r) => r.lookup(t_s, cfg, with_angles),
            ScenarioFlat::Builtin(_) | ScenarioFlat::Spline(_) => None,
        }
    }
}

/// Everything a run's reference samples depend on, compared exactly: two runs share a table if
/// and only if their keys are equal. The trajectory is its JSON text (distinct numbers have
/// distinct shortest round-trip texts, −0 included); the numbers are compared by their bits.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ReferenceKey {
    /// The `[trajectory]` table as JSON.
    trajectory: String,
    /// The bits of `controller.params.d1_m` (the map's d, and a spline's curvature limit),
    /// `controller.min_ref_speed_mps` (the map's minimum speed, a spline's minimum speed),
    /// `controller.max_abs_psi_rad` (a spline's curvature limit) and `dt_s`.
    bits: [u64; 4],
    /// Whether the trajectory is tracked in reverse.
    reverse: bool,
    /// The plant steps of the run.
    steps: u64,
}

impl ReferenceKey {
    /// The key of `scenario`'s reference, `None` if its trajectory has a non-finite number (JSON
    /// writes NaN and ±∞ alike as `null`; such a run is refused anyway, and never shares).
    pub fn of(scenario: &Scenario) -> Option<Self> {
        let c = &scenario.controller;
        let trajectory = serde_json::to_string(&scenario.trajectory).ok()?;
        // A trajectory writes no `null` otherwise (its optional fields are left out when
        // absent), and any `null` only stops the sharing: it can never make two keys equal.
        if trajectory.contains("null") {
            return None;
        }
        Some(Self {
            trajectory,
            bits: [c.params.d1_m, c.min_ref_speed_mps, c.max_abs_psi_rad, scenario.dt_s].map(f64::to_bits),
            reverse: scenario.direction == Direction::Reverse,
            steps: scenario.steps(),
        })
    }
}

/// The size of one table entry \[bytes\].
const ENTRY_BYTES: usize = std::mem::size_of::<Option<Reference<f64>>>();

/// The entries of a table for `steps` plant steps, with or without the RK4 midpoints.
fn entry_count(steps: u64, midpoints: bool) -> usize {
    let steps = usize::try_from(steps).unwrap_or(usize::MAX);
    steps.saturating_mul(if midpoints { 2 } else { 1 }).saturating_add(1)
}

/// A scenario's reference evaluated on its time grid: the full reference at every plant step
/// t_k = k·dt ([`Timing::time_s`]) and, with midpoints, the reference without angles
/// ([`Reference::at_without_angles`]) at t_k + dt/2, where the continuous loop's inner RK4 stages
/// ask for it. An instant where the map fails has no entry (the run evaluates it, and fails as
/// it would have).
#[derive(Debug)]
pub struct ReferenceTable {
    key: ReferenceKey,
    /// The scenario's own flat output, for whatever the table does not hold.
    flat: ScenarioFlat,
    cfg: ReferenceConfig<f64>,
    midpoints: bool,
    /// Entries per second: 1/dt, or 2/dt with midpoints (entry 2k at t_k, 2k + 1 at its
    /// midpoint).
    per_s: f64,
    entries: Vec<Option<Reference<f64>>>,
}

impl ReferenceTable {
    /// Evaluates `scenario`'s reference on its grid (`midpoints`: also at the RK4 midpoints, for
    /// the continuous loop), with the configuration its controllers use. `scenario` must be
    /// valid ([`Scenario::validate`]): its steps then number at most 10⁹.
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] if its trajectory cannot be built or keyed.
    pub fn build(scenario: &Scenario, midpoints: bool) -> Result<Self, SimError> {
        let key = ReferenceKey::of(scenario)
            .ok_or_else(|| SimError::invalid("trajectory", "must be finite to share its reference"))?;
        let flat = scenario.trajectory.flat(&scenario.controller)?;
        // What `Controller::new` and `RobustController::new`, then `with_direction`, make of
        // the scenario's controller settings (a test checks that they agree).
        let mut cfg = ReferenceConfig::new(scenario.controller.params.d1_m);
        cfg.min_speed_mps = scenario.controller.min_ref_speed_mps;
        cfg.direction = scenario.direction;
        let timing = Timing { dt_s: scenario.dt_s, steps: scenario.steps() };
        let mut entries = Vec::with_capacity(entry_count(timing.steps, midpoints));
        for k in 0..=timing.steps {
            let t = timing.time_s(k);
            entries.push(Reference::at(&flat, t, &cfg).ok());
            if midpoints && k < timing.steps {
                // The midpoint exactly as `run_continuous` computes it, so that its bits match.
                entries.push(Reference::at_without_angles(&flat, t + 0.5 * timing.dt_s, &cfg).ok());
            }
        }
        let per_s = if midpoints { 2.0 } else { 1.0 } / scenario.dt_s;
        Ok(Self { key, flat, cfg, midpoints, per_s, entries })
    }

    /// The key of the scenario the table was built for.
    pub fn key(&self) -> &ReferenceKey {
        &self.key
    }

    /// Whether it holds the RK4 midpoints.
    pub fn has_midpoints(&self) -> bool {
        self.midpoints
    }

    /// Its entries (instants of the grid, the failed ones included).
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether it has no entries (never: a grid has at least t = 0).
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The memory of its entries \[bytes\].
    pub fn bytes(&self) -> usize {
        self.entries.len() * ENTRY_BYTES
    }

    /// The scenario's own flat output (what [`ScenarioFlat::Tabulated`] samples).
    pub fn flat(&self) -> &ScenarioFlat {
        &self.flat
    }

    /// The flat output's sample at `t_s` (the table holds references, not samples).
    #[inline]
    pub fn sample(&self, t_s: f64) -> FlatSample<f64> {
        self.flat.sample(t_s)
    }

    /// The entry for `t_s` and `cfg`, `None` unless the table holds exactly what the flatness
    /// map gives there: the same configuration (bits), an instant of the grid (the entry's time
    /// equal to `t_s` to the bit) of the kind asked for (with angles at the plant steps, without
    /// at the midpoints) where the map succeeded.
    #[inline]
    pub fn lookup(&self, t_s: f64, cfg: &ReferenceConfig<f64>, with_angles: bool) -> Option<Reference<f64>> {
        let same_cfg = cfg.d_m.to_bits() == self.cfg.d_m.to_bits()
            && cfg.min_speed_mps.to_bits() == self.cfg.min_speed_mps.to_bits()
            && cfg.direction == self.cfg.direction;
        if !same_cfg {
            return None;
        }
        // The nearest entry (the cast saturates: NaN and negative times give 0); its own time,
        // compared below, decides whether it is the one asked for.
        let i = (t_s * self.per_s + 0.5) as usize;
        if (!self.midpoints || i.is_multiple_of(2)) != with_angles {
            return None;
        }
        let r = self.entries.get(i)?.as_ref()?;
        (r.t_s.to_bits() == t_s.to_bits()).then_some(*r)
    }
}

impl ReferenceKey {
    /// The memory a table of this key takes \[bytes\], with or without the RK4 midpoints.
    pub fn table_bytes(&self, midpoints: bool) -> usize {
        entry_count(self.steps, midpoints).saturating_mul(ENTRY_BYTES)
    }
}
