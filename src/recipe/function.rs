//! The catalogue of the ten cooking functions a recipe is written in, and the kinds of
//! object their parameters take.

use std::fmt;

/// The type of an object of the kitchen domain, as far as recipes care about it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// Something that can be poured, heated or cooked (`egg`, `butter`, `water`).
    Ingredient,
    /// An ingredient made by mixing two others (`egg-mixture`); a kind of ingredient.
    Mixture,
    /// A container (`frying-pan`, `pot`, `bowl`).
    Vessel,
    /// A utensil held while working (`spoon`, `whisk`, `spatula`).
    Tool,
    /// A target state or duration (`melt`, `three-minutes`).
    State,
    /// A heat level (`low`, `middle`, `high`); a kind of state.
    Level,
    /// A place the robot stands at (`stove`, `kitchen`, `sink`).
    Spot,
    /// One of the robot's arms.
    Arm,
}

impl Kind {
    /// Every kind, parents before children.
    pub const ALL: [Kind; 8] = [
        Kind::Ingredient,
        Kind::Mixture,
        Kind::Vessel,
        Kind::Tool,
        Kind::State,
        Kind::Level,
        Kind::Spot,
        Kind::Arm,
    ];

    /// The PDDL type name.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Ingredient => "ingredient",
            Kind::Mixture => "mixture",
            Kind::Vessel => "vessel",
            Kind::Tool => "tool",
            Kind::State => "state",
            Kind::Level => "level",
            Kind::Spot => "spot",
            Kind::Arm => "arm",
        }
    }

    /// The kind named by a PDDL type name (lower case), if it is one of the domain's.
    pub(crate) fn from_name(name: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The direct parent kind in the domain's type hierarchy, if any (`object` is not a
    /// kind).
    pub fn parent(self) -> Option<Kind> {
        match self {
            Kind::Mixture => Some(Kind::Ingredient),
            Kind::Level => Some(Kind::State),
            _ => None,
        }
    }

    /// True when an object of this kind may stand where `wanted` is asked for (a
    /// mixture is an ingredient, a level is a state).
    pub(crate) fn is_a(self, wanted: Kind) -> bool {
        self == wanted || self.parent() == Some(wanted)
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One of the ten cooking functions of the recipe language.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CookingFunction {
    Pour,
    Mix,
    TurnOnStove,
    SetStove,
    TurnOffStove,
    Stir,
    Heat,
    Cook,
    Boil,
    StirFry,
}

/// One parameter of a cooking function: what it is called and which kind it takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Param {
    /// The role of the argument, e.g. `ingredient`, `mixture`, `tool`.
    pub role: &'static str,
    /// The kind of object the argument must be.
    pub kind: Kind,
}

const fn param(role: &'static str, kind: Kind) -> Param {
    Param { role, kind }
}

impl CookingFunction {
    /// All ten functions in catalogue order.
    pub const ALL: [CookingFunction; 10] = [
        CookingFunction::Pour,
        CookingFunction::Mix,
        CookingFunction::TurnOnStove,
        CookingFunction::SetStove,
        CookingFunction::TurnOffStove,
        CookingFunction::Stir,
        CookingFunction::Heat,
        CookingFunction::Cook,
        CookingFunction::Boil,
        CookingFunction::StirFry,
    ];

    /// The name used in sequences and as the PDDL action name.
    pub fn name(self) -> &'static str {
        match self {
            CookingFunction::Pour => "pour",
            CookingFunction::Mix => "mix",
            CookingFunction::TurnOnStove => "turn-on-stove",
            CookingFunction::SetStove => "set-stove",
            CookingFunction::TurnOffStove => "turn-off-stove",
            CookingFunction::Stir => "stir",
            CookingFunction::Heat => "heat",
            CookingFunction::Cook => "cook",
            CookingFunction::Boil => "boil",
            CookingFunction::StirFry => "stir-fry",
        }
    }

    /// The function with this exact (lower-case) name.
    pub(crate) fn from_name(name: &str) -> Option<CookingFunction> {
        CookingFunction::ALL.into_iter().find(|f| f.name() == name)
    }

    /// The parameters in call order.
    pub(crate) fn params(self) -> &'static [Param] {
        use Kind::*;
        const INGREDIENT: Param = param("ingredient", Ingredient);
        const STATE: Param = param("state", State);
        const VESSEL: Param = param("vessel", Vessel);
        const TOOL: Param = param("tool", Tool);
        const MIX: [Param; 5] = [
            param("first ingredient", Ingredient),
            param("second ingredient", Ingredient),
            param("mixture", Mixture),
            VESSEL,
            TOOL,
        ];
        const SET_STOVE: [Param; 2] = [param("level", Level), VESSEL];
        match self {
            CookingFunction::Pour => &[INGREDIENT, VESSEL],
            CookingFunction::Mix => &MIX,
            CookingFunction::TurnOnStove | CookingFunction::TurnOffStove => &[VESSEL],
            CookingFunction::SetStove => &SET_STOVE,
            CookingFunction::Stir | CookingFunction::StirFry => &[INGREDIENT, STATE, TOOL],
            CookingFunction::Heat | CookingFunction::Cook | CookingFunction::Boil => {
                &[INGREDIENT, STATE]
            }
        }
    }

    /// The number of arguments a call takes.
    pub(crate) fn arity(self) -> usize {
        self.params().len()
    }

    /// What the function does, in one sentence (shown in prompts and help).
    pub(crate) fn doc(self) -> &'static str {
        match self {
            CookingFunction::Pour => "put the ingredient into the vessel",
            CookingFunction::Mix => {
                "mix the two ingredients in the vessel with the tool, making the mixture"
            }
            CookingFunction::TurnOnStove => "light the burner under the vessel",
            CookingFunction::SetStove => {
                "set the burner under the vessel to the heat level (low, middle or high)"
            }
            CookingFunction::TurnOffStove => "switch off the burner under the vessel",
            CookingFunction::Stir => "stir the ingredient with the tool until the state",
            CookingFunction::Heat => "heat the ingredient until the state",
            CookingFunction::Cook => "cook the ingredient in the frying pan until the state",
            CookingFunction::Boil => "boil the ingredient in the pot until the state",
            CookingFunction::StirFry => "stir-fry the ingredient with the tool until the state",
        }
    }

    /// The catalogue line in the recipe language's four argument kinds, e.g.
    /// `pour(ingredient, vessel)` (a heat level is written as a state there).
    pub(crate) fn signature(self) -> String {
        let kinds: Vec<&str> = self
            .params()
            .iter()
            .map(|p| match p.kind {
                Kind::Level => "state",
                Kind::Mixture => "mixture",
                other => other.name(),
            })
            .collect();
        format!("{}({})", self.name(), kinds.join(", "))
    }

    /// Positions whose argument may be an object the scene does not have yet: a target
    /// state, or the mixture that `mix` makes. Such arguments become new objects.
    pub(crate) fn creates_object_at(self, position: usize) -> bool {
        match self.params().get(position) {
            Some(p) => matches!(p.kind, Kind::State | Kind::Mixture),
            None => false,
        }
    }
}

impl fmt::Display for CookingFunction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The optimal-string-alignment distance between two strings (edits are insertions,
/// deletions, substitutions and swaps of neighbours), counted in characters.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let width = b.len() + 1;
    let mut d = vec![0usize; (a.len() + 1) * width];
    for i in 0..=a.len() {
        d[i * width] = i;
    }
    for (j, cell) in d.iter_mut().enumerate().take(width) {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (d[(i - 1) * width + j] + 1)
                .min(d[i * width + j - 1] + 1)
                .min(d[(i - 1) * width + j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[(i - 2) * width + j - 2] + 1);
            }
            d[i * width + j] = best;
        }
    }
    d[a.len() * width + b.len()]
}

/// The candidate closest to `word`, if it is close enough to be a likely misspelling
/// (at most a third of the word's length in edits, and at least one).
pub(crate) fn closest<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    candidates
        .into_iter()
        .map(|c| (edit_distance(word, c), c))
        .filter(|&(d, _)| d <= limit)
        .min_by_key(|&(d, c)| (d, c))
        .map(|(_, c)| c)
}

/// The cooking function whose name is closest to `word`, if any is close.
pub(crate) fn closest_function(word: &str) -> Option<CookingFunction> {
    closest(word, CookingFunction::ALL.iter().map(|f| f.name()))
        .and_then(CookingFunction::from_name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catalogue_has_the_ten_signatures() {
        let sigs: Vec<String> = CookingFunction::ALL.iter().map(|f| f.signature()).collect();
        assert_eq!(
            sigs,
            [
                "pour(ingredient, vessel)",
                "mix(ingredient, ingredient, mixture, vessel, tool)",
                "turn-on-stove(vessel)",
                "set-stove(state, vessel)",
                "turn-off-stove(vessel)",
                "stir(ingredient, state, tool)",
                "heat(ingredient, state)",
                "cook(ingredient, state)",
                "boil(ingredient, state)",
                "stir-fry(ingredient, state, tool)",
            ]
        );
        for f in CookingFunction::ALL {
            assert_eq!(CookingFunction::from_name(f.name()), Some(f));
        }
    }

    #[test]
    fn kinds_follow_the_type_hierarchy() {
        assert!(Kind::Mixture.is_a(Kind::Ingredient));
        assert!(Kind::Level.is_a(Kind::State));
        assert!(!Kind::Ingredient.is_a(Kind::Vessel));
        assert!(!Kind::Ingredient.is_a(Kind::Mixture));
        assert_eq!(Kind::from_name("level"), Some(Kind::Level));
    }

    #[test]
    fn typos_find_the_intended_function() {
        assert_eq!(edit_distance("sitr-fry", "stir-fry"), 1);
        assert_eq!(closest_function("sitr-fry"), Some(CookingFunction::StirFry));
        assert_eq!(closest_function("pur"), Some(CookingFunction::Pour));
        assert_eq!(
            closest_function("turn-on-stvoe"),
            Some(CookingFunction::TurnOnStove)
        );
        assert_eq!(closest_function("serve"), None);
        assert_eq!(closest_function("garnish"), None);
    }

    #[test]
    fn new_objects_are_allowed_only_for_states_and_mixtures() {
        assert!(CookingFunction::Heat.creates_object_at(1));
        assert!(!CookingFunction::Heat.creates_object_at(0));
        assert!(CookingFunction::Mix.creates_object_at(2));
        assert!(
            !CookingFunction::SetStove.creates_object_at(0),
            "levels are fixed"
        );
        assert!(!CookingFunction::Pour.creates_object_at(5));
    }
}
