//! Scenes: the kitchen before cooking, as a PDDL problem fragment (objects and initial
//! facts, no goal; an empty `(:goal (and))` is accepted) that an operator can copy and
//! edit. The burners are facts of the scene, `(has-burner pot)`: a recipe that heats
//! in a vessel without one is told how to declare it.

use std::collections::BTreeMap;

use super::function::{CookingFunction, Kind};
use super::sequence::FunctionCall;
use super::sexpr::{self, Sexpr};
use super::{RecipeError, Span};

/// The objects the kitchen domain declares as constants, with their kinds.
pub(crate) const DOMAIN_CONSTANTS: [(&str, Kind); 12] = [
    ("water", Kind::Ingredient),
    ("frying-pan", Kind::Vessel),
    ("pot", Kind::Vessel),
    ("measuring-cup", Kind::Vessel),
    ("low", Kind::Level),
    ("middle", Kind::Level),
    ("high", Kind::Level),
    ("stove", Kind::Spot),
    ("kitchen", Kind::Spot),
    ("sink", Kind::Spot),
    ("arm1", Kind::Arm),
    ("arm2", Kind::Arm),
];

/// The vessels that stand on a burner of the stove (a burner is named by its vessel).
pub(crate) const BURNER_VESSELS: [&str; 2] = ["pot", "frying-pan"];

/// A ground atom such as `(at egg stove)`: the planner's own, so that facts cross
/// from the scene to the planner and back without conversion.
pub use crate::pddl::ground::GroundAtom as Atom;

/// The kitchen before cooking: the objects besides the domain's constants, and the facts
/// that hold initially (everything not listed is false).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Scene {
    /// The problem name of the fragment (e.g. `sunny-side-up-person-set`).
    pub name: String,
    objects: BTreeMap<String, Kind>,
    /// The true facts, in file order.
    pub init: Vec<Atom>,
}

impl Scene {
    /// An empty scene of the given name: no objects beyond the constants, no facts.
    pub fn new(name: &str) -> Scene {
        Scene {
            name: name.to_string(),
            objects: BTreeMap::new(),
            init: Vec::new(),
        }
    }

    /// Reads a scene from PDDL problem text: `(define (problem NAME) (:domain kitchen)
    /// (:objects ...) (:init ...))`; a `:goal` is not part of a scene.
    pub fn parse(text: &str, file: &str) -> Result<Scene, RecipeError> {
        let err = |span: Span, message: String| RecipeError::Scene {
            file: file.to_string(),
            line: span.line,
            column: span.column,
            message,
        };
        let forms = sexpr::parse(text).map_err(|(span, m)| err(span, m))?;
        let [define] = forms.as_slice() else {
            let span = forms.get(1).map_or(Span::new(1, 1), |f| f.span());
            return Err(err(
                span,
                "expected exactly one (define (problem ...) ...)".into(),
            ));
        };
        let items = define
            .list()
            .ok_or_else(|| err(define.span(), "expected (define ...)".into()))?;
        if items.first().and_then(Sexpr::atom) != Some("define") {
            return Err(err(
                define.span(),
                "expected (define (problem NAME) ...)".into(),
            ));
        }
        let name = match items.get(1).and_then(Sexpr::list) {
            Some([head, name]) if head.atom() == Some("problem") && name.atom().is_some() => {
                name.atom().unwrap_or_default().to_string()
            }
            _ => {
                return Err(err(
                    define.span(),
                    "expected (problem NAME) after define".into(),
                ));
            }
        };
        let mut scene = Scene::new(&name);
        for section in &items[2..] {
            let parts = section
                .list()
                .ok_or_else(|| err(section.span(), "expected a (:section ...)".into()))?;
            match parts.first().and_then(Sexpr::atom) {
                Some(":domain") => match parts.get(1).and_then(Sexpr::atom) {
                    Some("kitchen") => {}
                    Some(other) => {
                        return Err(err(
                            section.span(),
                            format!("scene is for domain `{other}`, expected `kitchen`"),
                        ));
                    }
                    None => return Err(err(section.span(), "expected (:domain kitchen)".into())),
                },
                Some(":objects") => scene.read_objects(&parts[1..], &err)?,
                Some(":init") => {
                    for fact in &parts[1..] {
                        let atom = read_atom(fact, &err)?;
                        if let Some(arg) = atom.args.iter().find(|a| scene.kind_of(a).is_none()) {
                            return Err(err(
                                fact.span(),
                                format!(
                                    "fact {atom} names `{arg}`, which is not an object of the scene"
                                ),
                            ));
                        }
                        scene.init.push(atom);
                    }
                }
                Some(":goal") if is_empty_goal(&parts[1..]) => {}
                Some(":goal") => {
                    return Err(err(
                        section.span(),
                        "a scene has no goal: the recipe's functions give the goals \
                         (leave the goal out, or write it empty: (:goal (and)))"
                            .into(),
                    ));
                }
                _ => {
                    return Err(err(
                        section.span(),
                        "unknown section: a scene has :domain, :objects and :init".into(),
                    ));
                }
            }
        }
        Ok(scene)
    }

    fn read_objects(
        &mut self,
        parts: &[Sexpr],
        err: &dyn Fn(Span, String) -> RecipeError,
    ) -> Result<(), RecipeError> {
        let mut pending: Vec<(&str, Span)> = Vec::new();
        let mut i = 0;
        while i < parts.len() {
            let word = parts[i]
                .atom()
                .ok_or_else(|| err(parts[i].span(), "expected an object name".into()))?;
            if word == "-" {
                let kind_form = parts
                    .get(i + 1)
                    .ok_or_else(|| err(parts[i].span(), "expected a type after `-`".into()))?;
                let kind_name = kind_form.atom().unwrap_or("");
                let kind = Kind::from_name(kind_name).ok_or_else(|| {
                    err(
                        kind_form.span(),
                        format!(
                            "unknown type `{kind_name}`: the kitchen's types are {}",
                            Kind::ALL.map(Kind::name).join(", ")
                        ),
                    )
                })?;
                for (name, span) in pending.drain(..) {
                    self.declare(name, kind, span, err)?;
                }
                i += 2;
            } else {
                pending.push((word, parts[i].span()));
                i += 1;
            }
        }
        if let Some((name, span)) = pending.first() {
            return Err(err(
                *span,
                format!("object `{name}` has no type (add `- TYPE`)"),
            ));
        }
        Ok(())
    }

    fn declare(
        &mut self,
        name: &str,
        kind: Kind,
        span: Span,
        err: &dyn Fn(Span, String) -> RecipeError,
    ) -> Result<(), RecipeError> {
        if let Some(constant) = constant_kind(name) {
            return Err(err(
                span,
                format!("`{name}` is a constant of the domain ({constant}); do not declare it"),
            ));
        }
        if let Some(previous) = self.objects.insert(name.to_string(), kind)
            && previous != kind
        {
            return Err(err(
                span,
                format!("`{name}` is declared twice, as {previous} and as {kind}"),
            ));
        }
        Ok(())
    }

    /// The kind of an object of the scene or of a domain constant.
    pub(crate) fn kind_of(&self, name: &str) -> Option<Kind> {
        constant_kind(name).or_else(|| self.objects.get(name).copied())
    }

    /// The objects the scene declares (constants left out), by name.
    pub fn objects(&self) -> impl Iterator<Item = (&str, Kind)> {
        self.objects.iter().map(|(n, k)| (n.as_str(), *k))
    }

    /// Every object name usable in a recipe: declared objects and the constants.
    pub fn all_names(&self) -> impl Iterator<Item = &str> {
        self.objects
            .keys()
            .map(String::as_str)
            .chain(DOMAIN_CONSTANTS.iter().map(|(n, _)| *n))
    }

    /// Adds an object (a new target state or mixture named by the recipe). Returns false
    /// when the name is already an object of another kind.
    pub(crate) fn add_object(&mut self, name: &str, kind: Kind) -> bool {
        match self.kind_of(name) {
            Some(existing) => existing == kind,
            None => {
                self.objects.insert(name.to_string(), kind);
                true
            }
        }
    }

    /// Whether the scene says that `vessel` stands over a burner (`(has-burner VESSEL)`).
    pub(crate) fn has_burner(&self, vessel: &str) -> bool {
        self.init
            .iter()
            .any(|a| a.predicate == "has-burner" && a.args.len() == 1 && a.args[0] == vessel)
    }

    /// Why `vessel` cannot be heated in this scene, and how to declare its burner, when
    /// the scene has no `(has-burner VESSEL)` fact for it.
    pub(crate) fn missing_burner(&self, vessel: &str) -> Option<String> {
        if self.has_burner(vessel) {
            return None;
        }
        let mut message = format!(
            "scene `{}` has no burner under the {vessel}: add the fact (has-burner {vessel}) \
             to its (:init ...)",
            self.name
        );
        if !BURNER_VESSELS.contains(&vessel) {
            message.push_str(&format!(
                " (the kitchen's burners are under the {}; a {vessel} on the stove needs one of its own)",
                BURNER_VESSELS.join(" and the ")
            ));
        }
        Some(message)
    }

    /// The steps of `calls` that heat in a vessel the scene gives no burner, each with
    /// its position and the message of [`Scene::missing_burner`]. The vessel of a step is
    /// the one its function names (stove functions), the frying pan (`cook`), the pot
    /// (`boil`), or where the earlier steps and the scene put the ingredient.
    pub fn burner_problems(&self, calls: &[FunctionCall]) -> Vec<(Span, String)> {
        let mut location: BTreeMap<String, String> = self
            .init
            .iter()
            .filter(|a| a.predicate == "in" && a.args.len() == 2)
            .map(|a| (a.args[0].clone(), a.args[1].clone()))
            .collect();
        let mut out = Vec::new();
        let mut told: Vec<String> = Vec::new();
        for call in calls {
            let vessel = match call.function {
                CookingFunction::Pour => {
                    location.insert(call.arg(0).to_string(), call.arg(1).to_string());
                    None
                }
                CookingFunction::Mix => {
                    location.insert(call.arg(2).to_string(), call.arg(3).to_string());
                    None
                }
                CookingFunction::TurnOnStove | CookingFunction::TurnOffStove => {
                    Some(call.arg(0).to_string())
                }
                CookingFunction::SetStove => Some(call.arg(1).to_string()),
                CookingFunction::Cook => Some("frying-pan".to_string()),
                CookingFunction::Boil => Some("pot".to_string()),
                CookingFunction::Heat | CookingFunction::StirFry => {
                    location.get(call.arg(0)).cloned()
                }
                CookingFunction::Stir => None,
            };
            if let Some(vessel) = vessel
                && !told.contains(&vessel)
                && let Some(message) = self.missing_burner(&vessel)
            {
                out.push((call.span, format!("`{call}`: {message}")));
                told.push(vessel);
            }
        }
        out
    }

    /// The scene as PDDL problem text with the given goal lines (each a literal), using
    /// `problem_name`; with no goals the text is a fragment like the scene files.
    pub(crate) fn to_problem(&self, problem_name: &str, goal: &[String]) -> String {
        let mut out = format!("(define (problem {problem_name})\n  (:domain kitchen)\n");
        out.push_str("  (:objects");
        for kind in Kind::ALL {
            let names: Vec<&str> = self
                .objects()
                .filter(|&(_, k)| k == kind)
                .map(|(n, _)| n)
                .collect();
            if !names.is_empty() {
                out.push_str(&format!("\n    {} - {}", names.join(" "), kind));
            }
        }
        out.push_str(")\n  (:init");
        for atom in &self.init {
            out.push_str(&format!("\n    {atom}"));
        }
        out.push(')');
        if !goal.is_empty() {
            out.push_str("\n  (:goal (and");
            for g in goal {
                out.push_str(&format!("\n    {g}"));
            }
            out.push_str("))");
        }
        out.push_str(")\n");
        out
    }
}

/// Whether the parts of a `(:goal ...)` section are nothing, `(and)` or `()`.
fn is_empty_goal(parts: &[Sexpr]) -> bool {
    match parts {
        [] => true,
        [goal] => goal.list().is_some_and(|items| match items {
            [] => true,
            [head] => head.atom() == Some("and"),
            _ => false,
        }),
        _ => false,
    }
}

/// The kind of a domain constant.
pub(crate) fn constant_kind(name: &str) -> Option<Kind> {
    DOMAIN_CONSTANTS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, k)| *k)
}

fn read_atom(form: &Sexpr, err: &dyn Fn(Span, String) -> RecipeError) -> Result<Atom, RecipeError> {
    let parts = form
        .list()
        .ok_or_else(|| err(form.span(), "expected a fact such as (at egg stove)".into()))?;
    let mut words = Vec::with_capacity(parts.len());
    for p in parts {
        match p.atom() {
            Some(w) => words.push(w.to_string()),
            None => {
                return Err(err(
                    form.span(),
                    "a fact is (predicate object ...); the initial state lists only true facts, \
                     so leave out (not ...) and anything nested"
                        .into(),
                ));
            }
        }
    }
    if words.first().is_some_and(|w| w == "not") || words.is_empty() {
        return Err(err(
            form.span(),
            "the initial state lists only true facts: leave out (not ...)".into(),
        ));
    }
    let predicate = words.remove(0);
    Ok(Atom {
        predicate,
        args: words,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = "; test\n(define (problem t)\n (:domain kitchen)\n (:objects egg - ingredient bowl - vessel done - state)\n (:init (robot-at stove) (in egg bowl) (at bowl stove)))\n";

    #[test]
    fn reads_objects_and_facts() {
        let scene = Scene::parse(SCENE, "t.pddl").unwrap();
        assert_eq!(scene.name, "t");
        assert_eq!(scene.kind_of("egg"), Some(Kind::Ingredient));
        assert_eq!(scene.kind_of("pot"), Some(Kind::Vessel));
        assert_eq!(scene.kind_of("nothing"), None);
        assert_eq!(scene.init[1].to_string(), "(in egg bowl)");
        let again = Scene::parse(&scene.to_problem("t", &[]), "x").unwrap();
        assert_eq!(again, scene);
    }

    #[test]
    fn rejects_negative_facts_with_position() {
        let text = "(define (problem t) (:domain kitchen)\n (:init (not (tap-open))))";
        let e = Scene::parse(text, "s.pddl").unwrap_err().to_string();
        assert!(e.starts_with("s.pddl:2:9:"), "{e}");
        assert!(e.contains("only true facts"), "{e}");
    }

    #[test]
    fn an_empty_goal_is_accepted_and_a_real_one_is_not() {
        for goal in ["(:goal (and))", "(:goal ())", "(:goal)"] {
            let text =
                format!("(define (problem t) (:domain kitchen) (:init (robot-at stove)) {goal})");
            let scene = Scene::parse(&text, "s.pddl").unwrap_or_else(|e| panic!("{goal}: {e}"));
            assert_eq!(scene.init.len(), 1);
        }
        let e = Scene::parse(
            "(define (problem t) (:domain kitchen)\n (:goal (and (tap-open))))",
            "s.pddl",
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("s.pddl:2:2:"), "{e}");
        assert!(e.contains("(:goal (and))"), "{e}");
    }

    #[test]
    fn a_vessel_without_a_burner_fact_says_how_to_declare_one() {
        let scene = Scene::parse(
            "(define (problem hand) (:domain kitchen) (:init (has-burner frying-pan)))",
            "s",
        )
        .unwrap();
        assert!(scene.has_burner("frying-pan"));
        assert_eq!(scene.missing_burner("frying-pan"), None);
        let message = scene.missing_burner("pot").unwrap();
        assert!(
            message.contains("add the fact (has-burner pot)"),
            "{message}"
        );
        assert!(message.contains("scene `hand`"), "{message}");
    }

    #[test]
    fn rejects_unknown_types_and_objects() {
        let e = Scene::parse("(define (problem t) (:objects x - food))", "s")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown type `food`"), "{e}");
        let e = Scene::parse("(define (problem t) (:init (at egg stove)))", "s")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`egg`"), "{e}");
        let e = Scene::parse("(define (problem t) (:objects pot - vessel))", "s")
            .unwrap_err()
            .to_string();
        assert!(e.contains("constant"), "{e}");
    }
}
