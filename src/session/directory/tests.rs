use super::*;

const GOOD: &str = r#"
scene = "all-in-kitchen"
encoder = "builtin"

[conversion]
backend = "offline"

[[view]]
name = "pan"
vessel = "frying-pan"
topic = "/kitchen/pan/image/compressed"
width = 320
height = 240
content = { rect = [98, 58, 222, 182] }
entire = { rect = [60, 20, 260, 220], mask = [[60, 120], [160, 20], [260, 120], [160, 220]] }

[probes]
melt = "probes/melt.json"
"#;

#[test]
fn a_full_config_parses_with_its_gazing_areas() {
    let config = SessionConfig::parse(GOOD, Path::new("session.toml")).unwrap();
    assert_eq!(config.recipe, PathBuf::from("recipe.md"));
    let view = &config.views[0];
    assert_eq!(view.content.as_ref().unwrap().rect, [98, 58, 222, 182]);
    assert_eq!(
        view.entire.as_ref().unwrap().mask.as_ref().unwrap().len(),
        4
    );
    let back = SessionConfig::parse(&config.to_toml(), Path::new("session.toml")).unwrap();
    assert_eq!(back, config);
}

#[test]
fn errors_name_the_file_and_field() {
    let bad = GOOD.replace("[98, 58, 222, 182]", "[98, 58, 400, 182]");
    let err = SessionConfig::parse(&bad, Path::new("s/session.toml")).unwrap_err();
    assert_eq!(
        err.to_string(),
        "s/session.toml: view[0].content.rect: [98, 58, 400, 182] does not fit the 320x240 frame"
    );
    let bad = GOOD.replace("backend = \"offline\"", "backend = \"telepathy\"");
    let err = SessionConfig::parse(&bad, Path::new("session.toml")).unwrap_err();
    assert!(
        err.to_string().contains("conversion.backend: `telepathy`"),
        "{err}"
    );
    let bad = GOOD.replace("encoder = \"builtin\"", "encoder = \"clip\"");
    let err = SessionConfig::parse(&bad, Path::new("session.toml")).unwrap_err();
    assert!(err.to_string().contains("encoder: `clip`"), "{err}");
    let bad = GOOD.replace("vessel = \"frying-pan\"", "vesel = \"frying-pan\"");
    let err = SessionConfig::parse(&bad, Path::new("session.toml")).unwrap_err();
    assert!(err.to_string().contains("vesel"), "{err}");
    assert!(err.to_string().contains("line"), "{err}");
    let err =
        SessionConfig::parse("encoder = \"builtin\"\n", Path::new("session.toml")).unwrap_err();
    assert!(err.to_string().contains("scene"), "{err}");
}

#[test]
fn a_robot_section_names_its_backend_and_server() {
    let with = |section: &str| format!("{GOOD}\n[robot]\n{section}\n");
    let config = SessionConfig::parse(
        &with("backend = \"rosbridge\"\nurl = \"ws://robot:9090\"\ncommand = { kind = \"service\", name = \"/cook\" }"),
        Path::new("session.toml"),
    )
    .unwrap();
    let robot = config.robot.clone().unwrap();
    assert_eq!(robot.url.as_deref(), Some("ws://robot:9090"));
    assert_eq!(
        robot.command,
        Some(CommandChannel::Service {
            name: "/cook".into()
        })
    );
    let back = SessionConfig::parse(&config.to_toml(), Path::new("session.toml")).unwrap();
    assert_eq!(back, config);

    let err = SessionConfig::parse(&with("backend = \"rosbridge\""), Path::new("session.toml"))
        .unwrap_err();
    assert!(
        err.to_string()
            .contains("robot.url: a rosbridge robot needs"),
        "{err}"
    );
    let err =
        SessionConfig::parse(&with("backend = \"telnet\""), Path::new("session.toml")).unwrap_err();
    assert!(
        err.to_string()
            .contains("robot.backend: `telnet` is not one of sim, rosbridge"),
        "{err}"
    );
    let err = SessionConfig::parse(
        &with("backend = \"rosbridge\"\nurl = \"http://robot\""),
        Path::new("session.toml"),
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("robot.url: `http://robot`"),
        "{err}"
    );
}

#[test]
fn scene_references_resolve() {
    let dir = Path::new("sessions/omelette");
    let mut session = Session {
        dir: dir.to_path_buf(),
        config: SessionConfig::new("all-in-kitchen"),
    };
    session.config.name = Some("omelette".into());
    assert_eq!(
        session.scene(),
        SceneRef::Bundled {
            recipe: "omelette".into(),
            scene: "all-in-kitchen".into()
        }
    );
    session.config.scene = "sunny-side-up.person-set".into();
    assert_eq!(
        session.scene(),
        SceneRef::Bundled {
            recipe: "sunny-side-up".into(),
            scene: "person-set".into()
        }
    );
    session.config.scene = "kitchen.pddl".into();
    assert_eq!(session.scene(), SceneRef::File(dir.join("kitchen.pddl")));
}
