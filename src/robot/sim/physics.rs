//! Heat physics of the two burners and what cooks on them.
//!
//! Each vessel has a temperature that follows its burner with a first-order lag (the
//! pan's surface heats fast, a pot of water slowly and stops at 100 °C). Each
//! ingredient integrates a progress quantity from that temperature: butter's melted
//! fraction, the egg white's set fraction, broccoli's blanching and browning. Rates
//! carry per-run random factors drawn from the seed, so two runs of the same recipe
//! cross their thresholds at different times. The first time a quantity crosses its
//! threshold is recorded (interpolated within the step): that is the ground truth a
//! recogniser is judged against.

use std::time::Duration;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Kitchen air temperature (°C).
pub(crate) const AMBIENT_C: f64 = 22.0;
/// Longest integration step; longer advances are split.
const MAX_STEP_S: f64 = 0.05;

/// A burner heat level of the domain (`low`, `middle`, `high`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Level {
    Low,
    Middle,
    High,
}

impl Level {
    /// The level named by a PDDL object or a command-line value.
    pub fn from_name(name: &str) -> Option<Level> {
        match name {
            "low" => Some(Level::Low),
            "middle" | "medium" => Some(Level::Middle),
            "high" => Some(Level::High),
            _ => None,
        }
    }

    /// The PDDL name.
    pub fn name(self) -> &'static str {
        match self {
            Level::Low => "low",
            Level::Middle => "middle",
            Level::High => "high",
        }
    }

    /// Relative burner power.
    fn power(self) -> f64 {
        match self {
            Level::Low => 0.55,
            Level::Middle => 1.0,
            Level::High => 1.6,
        }
    }
}

/// The two vessels on the cooktop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VesselKind {
    FryingPan,
    Pot,
}

impl VesselKind {
    /// The vessel named by a PDDL object.
    pub fn from_name(name: &str) -> Option<VesselKind> {
        match name {
            "frying-pan" => Some(VesselKind::FryingPan),
            "pot" => Some(VesselKind::Pot),
            _ => None,
        }
    }

    /// The PDDL name.
    pub fn name(self) -> &'static str {
        match self {
            VesselKind::FryingPan => "frying-pan",
            VesselKind::Pot => "pot",
        }
    }
}

/// What the simulator knows how to cook; other ingredients sit in the vessel unchanged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Food {
    Butter,
    Water,
    Egg,
    Broccoli,
    Oil,
    Other,
}

impl Food {
    /// Recognises an ingredient by its PDDL name (`egg`, `eggs`, `salad-oil`, ...).
    pub fn from_name(name: &str) -> Food {
        if name.contains("butter") {
            Food::Butter
        } else if name == "water" || name.ends_with("-water") {
            Food::Water
        } else if name.contains("egg") {
            Food::Egg
        } else if name.contains("broccoli") {
            Food::Broccoli
        } else if name.contains("oil") {
            Food::Oil
        } else {
            Food::Other
        }
    }
}

/// A physical quantity whose threshold crossing is a recognisable state change.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Change {
    /// Butter's melted fraction reaches [`BUTTER_MELTED`].
    ButterMelting,
    /// Water reaches a rolling boil.
    WaterBoiling,
    /// The egg white's set fraction reaches [`EGG_WHITE_SET`].
    EggCooking,
    /// Broccoli's blanching reaches [`BROCCOLI_BLANCHED`].
    BroccoliBoiling,
    /// Broccoli's browning reaches [`BROCCOLI_SAUTEED`].
    BroccoliSauteing,
}

impl Change {
    /// The label name used in recordings and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Change::ButterMelting => "butter-melting",
            Change::WaterBoiling => "water-boiling",
            Change::EggCooking => "egg-cooking",
            Change::BroccoliBoiling => "broccoli-boiling",
            Change::BroccoliSauteing => "broccoli-sauteing",
        }
    }

    /// The change named `name`.
    pub fn from_name(name: &str) -> Option<Change> {
        [
            Change::ButterMelting,
            Change::WaterBoiling,
            Change::EggCooking,
            Change::BroccoliBoiling,
            Change::BroccoliSauteing,
        ]
        .into_iter()
        .find(|c| c.name() == name)
    }
}

/// Melted fraction at which butter counts as melted.
pub(crate) const BUTTER_MELTED: f64 = 0.9;
/// Water temperature of a rolling boil (°C).
pub(crate) const WATER_BOILING_C: f64 = 99.5;
/// Set fraction at which the egg white counts as cooked (opaque).
pub(crate) const EGG_WHITE_SET: f64 = 0.85;
/// Blanching at which broccoli counts as boiled.
pub(crate) const BROCCOLI_BLANCHED: f64 = 0.8;
/// Browning at which broccoli counts as sauteed.
pub(crate) const BROCCOLI_SAUTEED: f64 = 0.5;

/// The physical state of one ingredient in a vessel.
#[derive(Debug, Clone, PartialEq)]
pub struct Portion {
    /// The PDDL object name.
    pub name: String,
    pub food: Food,
    /// Progress in [0, 1]: melted, set, blanched (depends on the food).
    pub progress: f64,
    /// Browning in [0, 1] (broccoli in the pan).
    pub browning: f64,
    /// Per-run rate factor.
    rate: f64,
    /// Time in the vessel (s).
    pub age_s: f64,
}

/// One vessel: temperature, burner and contents.
#[derive(Debug, Clone)]
pub struct VesselState {
    pub kind: VesselKind,
    /// Temperature of the pan surface or of the pot's contents (°C).
    pub temp_c: f64,
    /// The burner under it, when lit.
    pub burner: Option<Level>,
    pub contents: Vec<Portion>,
    /// Per-run burner efficiency.
    efficiency: f64,
}

impl VesselState {
    /// The portion of the given food, if there is one.
    pub(crate) fn portion(&self, food: Food) -> Option<&Portion> {
        self.contents.iter().find(|p| p.food == food)
    }

    fn has_water(&self) -> bool {
        self.portion(Food::Water).is_some()
    }
}

/// A threshold crossing: which change, in which vessel, when (simulation time).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Crossing {
    pub change: Change,
    pub vessel: VesselKind,
    pub ingredient: String,
    pub at: Duration,
}

/// The heat physics of the cooktop.
#[derive(Debug, Clone)]
pub struct Physics {
    pub pan: VesselState,
    pub pot: VesselState,
    /// Simulation time.
    pub now: Duration,
    crossings: Vec<Crossing>,
    rng: ChaCha8Rng,
}

impl Physics {
    /// A cold cooktop with empty vessels; `rng` draws the per-run variations.
    pub fn new(mut rng: ChaCha8Rng) -> Self {
        let pan_eff = rng.random_range(0.88..1.12);
        let pot_eff = rng.random_range(0.88..1.12);
        let vessel = |kind, efficiency| VesselState {
            kind,
            temp_c: AMBIENT_C,
            burner: None,
            contents: Vec::new(),
            efficiency,
        };
        Physics {
            pan: vessel(VesselKind::FryingPan, pan_eff),
            pot: vessel(VesselKind::Pot, pot_eff),
            now: Duration::ZERO,
            crossings: Vec::new(),
            rng,
        }
    }

    /// The vessel of the given kind.
    pub fn vessel(&self, kind: VesselKind) -> &VesselState {
        match kind {
            VesselKind::FryingPan => &self.pan,
            VesselKind::Pot => &self.pot,
        }
    }

    fn vessel_mut(&mut self, kind: VesselKind) -> &mut VesselState {
        match kind {
            VesselKind::FryingPan => &mut self.pan,
            VesselKind::Pot => &mut self.pot,
        }
    }

    /// Lights, changes or (with `None`) turns off the burner under a vessel.
    pub fn set_burner(&mut self, kind: VesselKind, level: Option<Level>) {
        self.vessel_mut(kind).burner = level;
    }

    /// Puts an ingredient into a vessel (no effect when it is already there).
    pub fn add(&mut self, kind: VesselKind, name: &str) {
        let food = Food::from_name(name);
        let rate = self.rng.random_range(0.85..1.15);
        let vessel = self.vessel_mut(kind);
        if vessel.contents.iter().any(|p| p.name == name) {
            return;
        }
        if food == Food::Water && !vessel.has_water() && vessel.kind == VesselKind::Pot {
            // Tap water is cooler than the air; the pot's contents are now the water.
            vessel.temp_c = 16.0;
        }
        if food == Food::Egg {
            // A cold egg takes heat out of the pan.
            vessel.temp_c = AMBIENT_C + (vessel.temp_c - AMBIENT_C) * 0.8;
        }
        vessel.contents.push(Portion {
            name: name.to_string(),
            food,
            progress: 0.0,
            browning: 0.0,
            rate,
            age_s: 0.0,
        });
    }

    /// Takes an ingredient out of a vessel, returning its physical state.
    pub fn remove(&mut self, kind: VesselKind, name: &str) -> Option<Portion> {
        let vessel = self.vessel_mut(kind);
        let index = vessel.contents.iter().position(|p| p.name == name)?;
        Some(vessel.contents.remove(index))
    }

    /// Puts a portion taken from another vessel in, keeping its state.
    pub fn insert(&mut self, kind: VesselKind, portion: Portion) {
        let vessel = self.vessel_mut(kind);
        vessel.contents.retain(|p| p.name != portion.name);
        vessel.contents.push(portion);
    }

    /// Makes the present time zero and forgets the crossings so far, keeping every
    /// temperature and ingredient as it is: a scene prepared by running the physics
    /// then starts its own clock.
    pub(crate) fn restart_clock(&mut self) {
        self.now = Duration::ZERO;
        self.crossings.clear();
    }

    /// Every threshold crossing so far, in time order.
    pub(crate) fn crossings(&self) -> &[Crossing] {
        &self.crossings
    }

    /// Advances the physics to `until` (no effect when it is not later than now).
    pub fn advance_to(&mut self, until: Duration) {
        while self.now < until {
            let left = (until - self.now).as_secs_f64();
            let dt = left.min(MAX_STEP_S);
            let step = Duration::from_secs_f64(dt).min(until - self.now);
            let start = self.now;
            self.now += step;
            for kind in [VesselKind::FryingPan, VesselKind::Pot] {
                let found = step_vessel(self.vessel_mut(kind), step.as_secs_f64());
                for (change, ingredient, fraction) in found {
                    let at = start + step.mul_f64(fraction);
                    self.record(change, kind, ingredient, at);
                }
            }
        }
    }

    fn record(&mut self, change: Change, vessel: VesselKind, ingredient: String, at: Duration) {
        let known = self
            .crossings
            .iter()
            .any(|c| c.change == change && c.vessel == vessel && c.ingredient == ingredient);
        if !known {
            self.crossings.push(Crossing {
                change,
                vessel,
                ingredient,
                at,
            });
        }
    }
}

/// Temperature the burner drives a dry vessel towards (°C).
fn target_temp(level: Option<Level>, efficiency: f64) -> f64 {
    match level {
        None => AMBIENT_C,
        Some(l) => AMBIENT_C + 150.0 * l.power() * efficiency,
    }
}

/// One integration step of a vessel; returns the crossings within it as (change,
/// ingredient, fraction of the step at which it happened).
fn step_vessel(vessel: &mut VesselState, dt: f64) -> Vec<(Change, String, f64)> {
    let mut found = Vec::new();
    if vessel.has_water() {
        // A pot of water: the burner's power against losses, capped at the boil.
        let power = vessel.burner.map_or(0.0, |l| l.power()) * vessel.efficiency;
        let heating = 0.95 * power - 0.0025 * (vessel.temp_c - AMBIENT_C);
        let before = vessel.temp_c;
        vessel.temp_c = (vessel.temp_c + heating * dt).min(100.0);
        if before < WATER_BOILING_C && vessel.temp_c >= WATER_BOILING_C {
            let fraction = (WATER_BOILING_C - before) / (vessel.temp_c - before);
            found.push((Change::WaterBoiling, water_name(vessel), fraction));
        }
    } else {
        let target = target_temp(vessel.burner, vessel.efficiency);
        let tau = if vessel.burner.is_some() { 35.0 } else { 90.0 };
        vessel.temp_c += (target - vessel.temp_c) * (dt / tau).min(1.0);
    }
    let temp = vessel.temp_c;
    let in_water = vessel.has_water();
    for portion in &mut vessel.contents {
        portion.age_s += dt;
        let (before, rate, threshold, change) = match portion.food {
            Food::Butter => (
                portion.progress,
                0.0004 * (temp - 32.0).max(0.0),
                BUTTER_MELTED,
                Change::ButterMelting,
            ),
            Food::Egg => (
                portion.progress,
                0.00018 * (temp - 62.0).max(0.0),
                EGG_WHITE_SET,
                Change::EggCooking,
            ),
            Food::Broccoli if in_water => (
                portion.progress,
                0.0003 * (temp - 70.0).max(0.0),
                BROCCOLI_BLANCHED,
                Change::BroccoliBoiling,
            ),
            Food::Broccoli => {
                let before = portion.browning;
                let rate = 0.0006 * (temp - 110.0).max(0.0) * portion.rate;
                portion.browning = (portion.browning + rate * dt).min(1.0);
                if before < BROCCOLI_SAUTEED && portion.browning >= BROCCOLI_SAUTEED {
                    let fraction = (BROCCOLI_SAUTEED - before) / (portion.browning - before);
                    found.push((Change::BroccoliSauteing, portion.name.clone(), fraction));
                }
                continue;
            }
            _ => continue,
        };
        // Progress slows as it nears completion, as the last bits take longest.
        let slowing = 1.0 - 0.5 * before;
        portion.progress = (before + rate * portion.rate * slowing * dt).min(1.0);
        if before < threshold && portion.progress >= threshold {
            let fraction = (threshold - before) / (portion.progress - before);
            found.push((change, portion.name.clone(), fraction));
        }
    }
    found
}

fn water_name(vessel: &VesselState) -> String {
    vessel
        .portion(Food::Water)
        .map_or_else(|| "water".to_string(), |p| p.name.clone())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn crossing_time(level: Level, seed: u64, setup: impl Fn(&mut Physics)) -> f64 {
        let mut physics = Physics::new(ChaCha8Rng::seed_from_u64(seed));
        setup(&mut physics);
        physics.set_burner(VesselKind::FryingPan, Some(level));
        physics.set_burner(VesselKind::Pot, Some(level));
        physics.advance_to(Duration::from_secs(900));
        physics.crossings()[0].at.as_secs_f64()
    }

    #[test]
    fn butter_melts_faster_on_higher_heat_and_varies_by_seed() {
        let butter = |p: &mut Physics| p.add(VesselKind::FryingPan, "butter");
        let low = crossing_time(Level::Low, 1, butter);
        let middle = crossing_time(Level::Middle, 1, butter);
        let high = crossing_time(Level::High, 1, butter);
        assert!(low > middle && middle > high, "{low} {middle} {high}");
        assert!(
            (20.0..120.0).contains(&middle),
            "middle heat melts in {middle} s"
        );
        let other_seed = crossing_time(Level::Middle, 2, butter);
        assert!((other_seed - middle).abs() > 0.1, "seeds vary the run");
    }

    #[test]
    fn water_boils_at_its_threshold_and_stays_at_100() {
        let mut physics = Physics::new(ChaCha8Rng::seed_from_u64(3));
        physics.add(VesselKind::Pot, "water");
        physics.set_burner(VesselKind::Pot, Some(Level::Middle));
        physics.advance_to(Duration::from_secs(400));
        let boil = &physics.crossings()[0];
        assert_eq!(boil.change, Change::WaterBoiling);
        assert!(
            (40.0..200.0).contains(&boil.at.as_secs_f64()),
            "{:?}",
            boil.at
        );
        assert!(physics.pot.temp_c <= 100.0 && physics.pot.temp_c > 99.0);
        assert_eq!(physics.crossings().len(), 1, "a crossing is recorded once");
    }

    #[test]
    fn nothing_cooks_on_a_cold_burner_and_crossing_times_interpolate() {
        let mut physics = Physics::new(ChaCha8Rng::seed_from_u64(4));
        physics.add(VesselKind::FryingPan, "butter");
        physics.advance_to(Duration::from_secs(300));
        assert!(physics.crossings().is_empty());
        assert_eq!(physics.pan.portion(Food::Butter).unwrap().progress, 0.0);

        // The same run advanced in coarse and fine calls crosses at the same time.
        let run = |chunk: f64| {
            let mut p = Physics::new(ChaCha8Rng::seed_from_u64(5));
            p.add(VesselKind::FryingPan, "egg");
            p.pan.temp_c = 150.0;
            p.set_burner(VesselKind::FryingPan, Some(Level::Middle));
            let mut t = 0.0;
            while p.crossings().is_empty() && t < 600.0 {
                t += chunk;
                p.advance_to(Duration::from_secs_f64(t));
            }
            p.crossings()[0].at.as_secs_f64()
        };
        let coarse = run(7.3);
        let fine = run(0.01);
        assert!((coarse - fine).abs() < 0.06, "{coarse} vs {fine}");
    }

    #[test]
    fn an_egg_keeps_setting_in_the_pan_after_the_burner_goes_off() {
        let mut physics = Physics::new(ChaCha8Rng::seed_from_u64(7));
        physics.pan.temp_c = 160.0;
        physics.add(VesselKind::FryingPan, "egg");
        physics.set_burner(VesselKind::FryingPan, Some(Level::Middle));
        let mut t = 0.0;
        while physics.pan.portion(Food::Egg).unwrap().progress < 0.75 {
            t += 0.5;
            physics.advance_to(Duration::from_secs_f64(t));
        }
        physics.set_burner(VesselKind::FryingPan, None);
        physics.advance_to(Duration::from_secs_f64(t + 60.0));
        // The pan cools slowly, so the white goes on to set from the residual heat.
        assert!(
            physics.pan.temp_c > 62.0,
            "pan at {} °C",
            physics.pan.temp_c
        );
        let crossing = physics.crossings().first().expect("the egg set");
        assert_eq!(crossing.change, Change::EggCooking);
        assert!(crossing.at.as_secs_f64() > t);
    }

    #[test]
    fn broccoli_blanches_in_boiling_water_and_browns_in_a_hot_pan() {
        let mut physics = Physics::new(ChaCha8Rng::seed_from_u64(6));
        physics.add(VesselKind::Pot, "water");
        physics.add(VesselKind::Pot, "broccoli");
        physics.pot.temp_c = 100.0;
        physics.set_burner(VesselKind::Pot, Some(Level::High));
        physics.advance_to(Duration::from_secs(240));
        let changes: Vec<Change> = physics.crossings().iter().map(|c| c.change).collect();
        assert!(changes.contains(&Change::BroccoliBoiling), "{changes:?}");
        let broccoli = physics.remove(VesselKind::Pot, "broccoli").unwrap();
        physics.insert(VesselKind::FryingPan, broccoli);
        physics.pan.temp_c = 170.0;
        physics.set_burner(VesselKind::FryingPan, Some(Level::High));
        physics.advance_to(Duration::from_secs(400));
        let browning = physics.pan.portion(Food::Broccoli).unwrap().browning;
        assert!(browning > 0.3, "browning {browning}");
    }
}
