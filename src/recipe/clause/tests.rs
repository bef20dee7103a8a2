use super::*;
use crate::recipe::segment::sentences;

fn lexicon() -> Lexicon {
    Lexicon::builtin()
}

fn nouns() -> Nouns {
    let objects: Vec<(String, Kind)> = [
        ("egg", Kind::Ingredient),
        ("milk", Kind::Ingredient),
        ("butter", Kind::Ingredient),
        ("water", Kind::Ingredient),
        ("egg-mixture", Kind::Mixture),
        ("frying-pan", Kind::Vessel),
        ("pot", Kind::Vessel),
        ("bowl", Kind::Vessel),
        ("spoon", Kind::Tool),
        ("whisk", Kind::Tool),
    ]
    .iter()
    .map(|(n, k)| (n.to_string(), *k))
    .collect();
    Nouns::new(&objects, &lexicon())
}

fn split(text: &str) -> Vec<(Role, String)> {
    let sentence = &sentences(text)[0];
    clauses(&sentence.tokens, &lexicon())
        .into_iter()
        .map(|c| {
            let words: Vec<&str> = c.tokens.iter().map(|t| t.text.as_str()).collect();
            (c.role, words.join(" "))
        })
        .collect()
}

#[test]
fn clauses_split_at_then_and_new_verbs() {
    assert_eq!(
        split("Whisk the egg and the milk, then melt the butter and add it"),
        [
            (Role::Main, "whisk the egg and the milk".to_string()),
            (Role::Main, "melt the butter".to_string()),
            (Role::Main, "add it".to_string()),
        ]
    );
    assert_eq!(
        split("When it foams, break in the egg; fry until set and turn off the heat"),
        [
            (Role::Condition, "when it foams".to_string()),
            (Role::Main, "break in the egg".to_string()),
            (Role::Main, "fry until set".to_string()),
            (Role::Main, "turn off the heat".to_string()),
        ]
    );
    assert_eq!(
        split("Using the spoon, stir the water until it swirls"),
        [
            (Role::Fronted, "using the spoon".to_string()),
            (Role::Main, "stir the water until it swirls".to_string()),
        ]
    );
    assert_eq!(
        split("Add the mixture and cook, stirring with a spoon, until just set"),
        [
            (Role::Main, "add the mixture".to_string()),
            (Role::Main, "cook".to_string()),
            (Role::Manner, "stirring with a spoon".to_string()),
            (Role::Until, "until just set".to_string()),
        ]
    );
    assert_eq!(
        split("Once the butter has melted crack the egg into the pan"),
        [
            (Role::Condition, "once the butter has melted".to_string()),
            (Role::Main, "crack the egg into the pan".to_string()),
        ]
    );
}

#[test]
fn frames_hold_objects_heat_and_time() {
    let sentence =
        &sentences("Whisk the egg and the milk together in the bowl to make the egg mixture")[0];
    let clause = &clauses(&sentence.tokens, &lexicon())[0];
    let frame = read(clause, &lexicon(), &nouns());
    let named: Vec<(Slot, String)> = frame
        .mentions
        .iter()
        .filter_map(|(s, m)| match m {
            Mention::Object { name, .. } => Some((*s, name.clone())),
            _ => None,
        })
        .collect();
    assert_eq!(
        named,
        [
            (Slot::Object, "egg".to_string()),
            (Slot::Object, "milk".to_string()),
            (Slot::Into, "bowl".to_string()),
            (Slot::Product, "egg-mixture".to_string()),
        ]
    );
    let sentence = &sentences("Let it melt over low heat for about 2-3 minutes")[0];
    let clause = &clauses(&sentence.tokens, &lexicon())[0];
    let frame = read(clause, &lexicon(), &nouns());
    assert_eq!(frame.verb.unwrap().meaning, Meaning::Melt);
    assert!(frame.waiting);
    assert_eq!(frame.level, Some(Level::Low));
    assert_eq!(frame.duration.as_deref(), Some("three-minutes"));
    let sentence = &sentences("Add 200 g spaghetti")[0];
    let clause = &clauses(&sentence.tokens, &lexicon())[0];
    let frame = read(clause, &lexicon(), &nouns());
    assert_eq!(frame.unknown.len(), 1);
    assert_eq!(frame.unknown[0].words, "spaghetti");
    assert_eq!(frame.unknown[0].span, Span::new(1, 11));
}

#[test]
fn durations_are_spelled_out() {
    let d = |s: &str| {
        let w: Vec<&str> = s.split(' ').collect();
        duration_at(&w, 0, &lexicon()).map(|(d, _)| d)
    };
    assert_eq!(d("3 minutes").as_deref(), Some("three-minutes"));
    assert_eq!(d("for twenty seconds").as_deref(), Some("twenty-seconds"));
    assert_eq!(d("half a minute").as_deref(), Some("thirty-seconds"));
    assert_eq!(d("45 s").as_deref(), Some("forty-five-seconds"));
    assert_eq!(d("a minute").as_deref(), Some("one-minute"));
    assert_eq!(d("about 3 to 4 min").as_deref(), Some("four-minutes"));
    assert_eq!(d("90 seconds").as_deref(), Some("ninety-seconds"));
    assert_eq!(d("120 seconds").as_deref(), Some("two-minutes"));
    assert_eq!(d("a couple of minutes").as_deref(), Some("two-minutes"));
    assert_eq!(d("a while"), None);
}
