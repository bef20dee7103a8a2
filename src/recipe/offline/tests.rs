use super::*;

fn calls(recipe: &str) -> Vec<String> {
    let out = convert(recipe, None);
    assert!(out.unmapped.is_empty(), "{:?}", out.unmapped);
    out.calls.iter().map(|c| c.to_string()).collect()
}

#[test]
fn melt_in_a_pan_is_pour_then_heat() {
    assert_eq!(
        calls("Melt the butter in a skillet."),
        ["pour(butter, frying-pan)", "heat(butter, melt)"]
    );
}

#[test]
fn cooking_in_the_pot_is_boiling() {
    assert_eq!(
        calls("Boil water in the pot and cook the broccoli in it for 3 minutes."),
        [
            "boil(water, boiled-water)",
            "pour(broccoli, pot)",
            "boil(broccoli, three-minutes)"
        ]
    );
    assert_eq!(
        calls("Put the egg in the pot. Cook it in the pot for three minutes."),
        ["pour(egg, pot)", "boil(egg, three-minutes)"]
    );
}

#[test]
fn unmapped_sentences_are_named_with_their_position() {
    let out = convert("Melt the butter in the pan.\nServe on a warm plate.", None);
    assert_eq!(out.calls.len(), 2);
    assert_eq!(out.unmapped.len(), 1);
    assert_eq!(out.unmapped[0].span, Span::new(2, 1));
    assert!(
        out.unmapped[0].reason.contains("serve"),
        "{}",
        out.unmapped[0]
    );
}

#[test]
fn the_heat_is_the_last_heated_burner() {
    assert_eq!(
        calls("Bring the water in the pot to a boil, then lower the heat."),
        ["boil(water, boiled-water)", "set-stove(low, pot)"]
    );
    assert_eq!(
        calls("Fry the egg in the pan until done. Turn off the heat."),
        [
            "pour(egg, frying-pan)",
            "cook(egg, cooked-egg)",
            "turn-off-stove(frying-pan)"
        ]
    );
}

#[test]
fn the_stove_turned_on_is_the_one_the_next_step_heats() {
    assert_eq!(
        calls("Turn on the stove and bring the water to a boil."),
        ["turn-on-stove(pot)", "boil(water, boiled-water)"]
    );
    let out = convert("Turn on the stove.", None);
    assert!(out.calls.is_empty());
    assert!(
        out.unmapped[0].reason.contains("which burner"),
        "{:?}",
        out.unmapped
    );
}

#[test]
fn heat_in_passing_is_a_set_stove() {
    assert_eq!(
        calls("Put the butter in the pan. Melt it over low heat."),
        [
            "pour(butter, frying-pan)",
            "set-stove(low, frying-pan)",
            "heat(butter, melt)"
        ]
    );
    assert_eq!(
        calls("Put butter in the pan. Turn the stove on high."),
        [
            "pour(butter, frying-pan)",
            "turn-on-stove(frying-pan)",
            "set-stove(high, frying-pan)"
        ]
    );
}

#[test]
fn keep_stirring_with_a_spoon_is_a_stir() {
    assert_eq!(
        calls("Pour the egg mixture into the pan. Keep stirring with the spoon until softly set."),
        [
            "pour(egg-mixture, frying-pan)",
            "stir(egg-mixture, softly-set, spoon)"
        ]
    );
}

#[test]
fn two_ingredients_are_mixed_into_the_named_mixture() {
    assert_eq!(
        calls("Whisk the egg and the milk together in the bowl to make the egg mixture."),
        ["mix(egg, milk, egg-mixture, bowl, whisk)"]
    );
}

#[test]
fn an_ingredient_the_kitchen_lacks_is_an_error_naming_it() {
    let out = convert("Boil the water in the pot.\nAdd the spaghetti.", None);
    assert_eq!(out.calls.len(), 1);
    assert_eq!(out.unmapped.len(), 1);
    let e = &out.unmapped[0];
    assert_eq!(e.span, Span::new(2, 9));
    assert!(e.reason.contains("\"spaghetti\""), "{e}");
    assert!(e.reason.contains("egg"), "{e}");
}

#[test]
fn fronted_clauses_give_their_parts_to_the_instruction() {
    assert_eq!(
        calls("Using the spoon, stir the water until it swirls."),
        ["stir(water, vortexed-water, spoon)"]
    );
    assert_eq!(
        calls("Melt the butter in the pan. When it foams, break in the egg."),
        [
            "pour(butter, frying-pan)",
            "heat(butter, melt)",
            "pour(egg, frying-pan)"
        ]
    );
}
