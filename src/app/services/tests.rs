use super::*;
use crate::app::effect::PlanRequest;
use crate::app::saved::SavedError;
use crate::recipe::plan::FactError;

fn bundled_session() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/butter-sunny-side-up")
}

#[test]
fn journal_events_are_on_disk_when_journal_returns() {
    let dir = tempfile::tempdir().unwrap();
    // The scene comes from the directory's name, so the copy keeps the bundled name.
    let session = dir.path().join("butter-sunny-side-up");
    std::fs::create_dir(&session).unwrap();
    for file in ["recipe.md", "functions.txt"] {
        std::fs::copy(bundled_session().join(file), session.join(file)).unwrap();
    }
    let setup = SessionSetup::open(&session, "person-set").unwrap();
    let services = KitchenServices::new(setup);
    for (i, name) in ["command", "approved"].into_iter().enumerate() {
        let event = Event {
            t: i as f64,
            event: name.to_string(),
            detail: serde_json::json!({"n": i}),
        };
        services.journal(&event).unwrap();
    }
    let replay = crate::session::journal::replay(&session.join("journal.jsonl")).unwrap();
    let names: Vec<String> = replay
        .entries
        .iter()
        .map(|entry| match &entry.event {
            JournalEvent::Other { name, payload } => {
                format!("{name}:{}", payload["detail"]["n"])
            }
            other => panic!("unexpected event {other:?}"),
        })
        .collect();
    assert_eq!(names, ["command:0", "approved:1"]);
}

#[test]
fn a_renamed_copy_opens_with_the_name_and_scene_of_its_session_toml() {
    let dir = tempfile::tempdir().unwrap();
    let session = dir.path().join("s1");
    std::fs::create_dir(&session).unwrap();
    for file in ["recipe.md", "functions.txt", "session.toml"] {
        std::fs::copy(bundled_session().join(file), session.join(file)).unwrap();
    }
    let setup = SessionSetup::load(&session, None).unwrap();
    assert_eq!(setup.name, "butter-sunny-side-up");
    assert_eq!(setup.session_view().name, "butter-sunny-side-up");
    assert_eq!(setup.recipe_view().title, "butter-sunny-side-up");
    assert_eq!(setup.scene_name, "all-in-kitchen");
    let scene = setup.scene.as_ref().unwrap();
    assert_eq!(scene.name, "butter-sunny-side-up-all-in-kitchen");
    let services = KitchenServices::new(setup);
    let planned = services
        .plan(&PlanRequest {
            calls: vec!["pour(butter, frying-pan)".into()],
            mode: PlanMode::Stepwise,
            from_step: 0,
            start: None,
        })
        .unwrap();
    assert!(
        planned
            .initial_state
            .contains(&"(at frying-pan kitchen)".to_string()),
        "{:?}",
        planned.initial_state
    );
    // The command line's scene wins, explicitly.
    let chosen = SessionSetup::load(&session, Some("person-set")).unwrap();
    assert_eq!(
        chosen.scene.unwrap().name,
        "butter-sunny-side-up-person-set"
    );
    let err = SessionSetup::load(&session, Some("nowhere")).unwrap_err();
    assert!(err.to_string().starts_with("--scene nowhere:"), "{err}");
}

#[test]
fn a_failed_save_names_the_file_and_keeps_why_the_disk_refused() {
    let mut setup = SessionSetup::open(&bundled_session(), "person-set").unwrap();
    let dir = tempfile::tempdir().unwrap();
    setup.dir = dir.path().to_path_buf();
    // A directory where the sequence file goes: the write cannot replace it.
    std::fs::create_dir(dir.path().join("functions.txt")).unwrap();
    let services = KitchenServices::new(setup);
    let error = services.save(&SavedSession::default()).unwrap_err();
    let ServiceError::Save(SavedError::Io { path, source }) = &error else {
        panic!("not a failed write: {error:?}");
    };
    assert_eq!(path, &dir.path().join("functions.txt"));
    assert_eq!(source.kind(), std::io::ErrorKind::IsADirectory);
    assert!(error.to_string().starts_with("cannot save: "), "{error}");
    assert!(error.to_string().contains("functions.txt"), "{error}");
}

#[test]
fn a_plan_from_a_state_with_a_malformed_fact_names_the_fact() {
    let setup = SessionSetup::open(&bundled_session(), "person-set").unwrap();
    let services = KitchenServices::new(setup);
    let error = services
        .plan(&PlanRequest {
            calls: vec!["pour(butter, frying-pan)".into()],
            mode: PlanMode::Stepwise,
            from_step: 0,
            start: Some(vec!["(robot-at stove)".into(), "robot at stove".into()]),
        })
        .unwrap_err();
    assert!(
        matches!(&error, ServiceError::NotAFact { fact } if fact == "robot at stove"),
        "{error:?}"
    );
}

#[test]
fn the_bundled_session_opens_with_its_scene() {
    let setup = SessionSetup::open(&bundled_session(), "person-set").unwrap();
    assert_eq!(setup.name, "butter-sunny-side-up");
    assert!(setup.scene.is_some());
    assert!(setup.recipe.contains("butter"));
}

#[test]
fn the_offline_converter_turns_the_bundled_recipe_into_valid_calls() {
    let setup = SessionSetup::open(&bundled_session(), "person-set").unwrap();
    let recipe = setup.recipe.clone();
    let services = KitchenServices::new(setup.clone());
    let converted = services.convert(&recipe).unwrap();
    assert_eq!(converted.backend, "offline");
    assert!(converted.calls.len() >= 3, "{:?}", converted.calls);
    assert!(converted.calls.iter().all(|(_, section)| section.is_some()));
    let calls: Vec<String> = converted.calls.iter().map(|(c, _)| c.clone()).collect();
    assert!(
        setup.checker().check(&calls).iter().all(Result::is_ok),
        "{calls:?}"
    );
    assert!(calls[0].starts_with("pour(butter"), "{calls:?}");
    // Each call points at the recipe section it came from: the egg is section 2.
    let sections: Vec<Option<usize>> = converted.calls.iter().map(|(_, s)| *s).collect();
    assert_eq!(sections.first(), Some(&Some(1)), "{:?}", converted.calls);
    assert_eq!(sections.last(), Some(&Some(2)), "{:?}", converted.calls);
}

#[test]
fn the_bundled_recipe_plans_with_filled_in_actions_and_a_safe_shutdown() {
    let setup = SessionSetup::open(&bundled_session(), "person-set").unwrap();
    let recipe = setup.recipe.clone();
    let services = KitchenServices::new(setup);
    let calls: Vec<String> = services
        .convert(&recipe)
        .unwrap()
        .calls
        .into_iter()
        .map(|(c, _)| c)
        .collect();
    for mode in [PlanMode::Stepwise, PlanMode::Whole] {
        let planned = services
            .plan(&PlanRequest {
                calls: calls.clone(),
                mode,
                from_step: 0,
                start: None,
            })
            .unwrap();
        assert_eq!(planned.steps.len(), calls.len() + 1, "{mode:?}");
        assert_eq!(planned.steps.last().unwrap().function, "end");
        let actions: Vec<&PlanAction> = planned.steps.iter().flat_map(|s| &s.actions).collect();
        assert!(actions.iter().any(|a| a.filled_in), "{mode:?}");
        assert!(actions.iter().any(|a| !a.filled_in), "{mode:?}");
        assert!(
            planned
                .initial_state
                .contains(&"(robot-at stove)".to_string())
        );
    }
    // Mid-recipe, with a burner lit: the safe shutdown turns it off.
    let shutdown = services
        .plan_safe_shutdown(&[
            "(robot-at stove)".into(),
            "(arm-free arm1)".into(),
            "(arm-free arm2)".into(),
            "(at frying-pan stove)".into(),
            "(stove-on frying-pan)".into(),
            "(heat-level frying-pan middle)".into(),
        ])
        .unwrap();
    assert!(
        shutdown
            .actions
            .iter()
            .any(|a| a.action.name == "turn-off-stove"),
        "{shutdown:?}"
    );
}

#[test]
fn a_step_without_a_plan_is_explained_in_place() {
    let setup = SessionSetup::open(&bundled_session(), "person-set").unwrap();
    let services = KitchenServices::new(setup);
    let planned = services
        .plan(&PlanRequest {
            calls: vec![
                "pour(butter, frying-pan)".into(),
                "boil(butter, melt)".into(),
            ],
            mode: PlanMode::Stepwise,
            from_step: 0,
            start: None,
        })
        .unwrap();
    assert_eq!(planned.steps.len(), 2, "{planned:?}");
    assert!(planned.steps[0].explanation.is_none());
    let why = planned.steps[1].explanation.as_deref().unwrap();
    assert!(why.contains("unreachable") || !why.is_empty(), "{why}");
}

#[test]
fn a_fact_about_an_object_the_kitchen_lacks_names_it() {
    let setup = SessionSetup::open(&bundled_session(), "person-set").unwrap();
    let error = setup
        .checker()
        .check_fact("(at toaster stove)", &[])
        .unwrap_err();
    let ServiceError::Fact(FactError::UnknownObject { object, known }) = &error else {
        panic!("not an unknown object: {error:?}");
    };
    assert_eq!(object, "toaster");
    assert!(known.iter().any(|k| k == "frying-pan"), "{known:?}");
    assert!(error.to_string().contains("no object `toaster`"), "{error}");
}

#[test]
fn scene_checker_flags_unknown_functions_per_call() {
    let setup = SessionSetup::open(&bundled_session(), "person-set").unwrap();
    let checker = setup.checker();
    let results = checker.check(&[
        "pour(butter,frying-pan)".to_string(),
        "sitr-fry(butter, melted, spatula)".to_string(),
    ]);
    assert_eq!(results[0], Ok("pour(butter, frying-pan)".to_string()));
    let problem = results[1].clone().unwrap_err();
    assert!(problem.contains("stir-fry"), "{problem}");
}
