//! The error file set under `tests/pddl/errors/`: every syntax and type error is
//! reported with its exact location and message.

use std::path::PathBuf;

use souschef::pddl;

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/pddl")
        .join(name)
}

fn read(name: &str) -> String {
    std::fs::read_to_string(path(name)).unwrap()
}

/// Headlines of the diagnostics for a domain file (parse, then check).
fn domain_errors(name: &str) -> Vec<String> {
    match pddl::parse_domain(&read(name), name) {
        Err(d) => d.headlines(),
        Ok(domain) => pddl::check(&domain, None)
            .err()
            .map(|d| d.headlines())
            .unwrap_or_default(),
    }
}

#[test]
fn syntax_errors_name_what_was_expected_and_found() {
    let cases = [
        (
            "errors/unclosed.pddl",
            "errors/unclosed.pddl:7:1: error: expected `)` to close the `(` at 3:3, found end of file",
        ),
        (
            "errors/stray-paren.pddl",
            "errors/stray-paren.pddl:3:1: error: expected `(` or end of file, found `)`",
        ),
        (
            "errors/parameter.pddl",
            "errors/parameter.pddl:6:31: error: expected a `?variable`, found `to`",
        ),
        (
            "errors/effect.pddl",
            "errors/effect.pddl:6:30: error: expected `(` opening the atom to delete, found `p`",
        ),
        (
            "errors/comparison.pddl",
            "errors/comparison.pddl:7:33: error: expected a predicate name, found `>=` (numeric conditions are not supported)",
        ),
    ];
    for (file, expected) in cases {
        assert_eq!(domain_errors(file), vec![expected.to_string()], "{file}");
    }
}

#[test]
fn unsupported_requirements_are_named_at_their_place() {
    let supported = pddl::syntax::SUPPORTED_REQUIREMENTS.join(" ");
    assert_eq!(
        domain_errors("errors/requirement.pddl"),
        vec![format!(
            "errors/requirement.pddl:2:26: error: requirement `:durative-actions` is not supported (supported: {supported})"
        )]
    );
    assert_eq!(
        domain_errors("errors/numeric.pddl"),
        vec![format!(
            "errors/numeric.pddl:2:26: error: requirement `:numeric-fluents` is not supported (supported: {supported})"
        )]
    );
}

#[test]
fn domain_type_errors_are_all_reported() {
    assert_eq!(
        domain_errors("errors/types-domain.pddl"),
        [
            "errors/types-domain.pddl:5:72: error: unknown type `lamp`",
            "errors/types-domain.pddl:8:39: error: type mismatch: argument 1 of `at` must be of type `ball`, found `?r` of type `room`",
            "errors/types-domain.pddl:8:42: error: type mismatch: argument 2 of `at` must be of type `room`, found `?b` of type `ball`",
            "errors/types-domain.pddl:8:47: error: wrong number of arguments for `holding`: expected 1, found 2",
            "errors/types-domain.pddl:9:46: error: unknown constant `cellar`",
            "errors/types-domain.pddl:9:56: error: unknown predicate `holds`",
            "errors/types-domain.pddl:9:75: error: unknown variable `?x`",
        ]
    );
}

#[test]
fn problem_errors_point_into_the_problem_file() {
    let domain = pddl::parse_domain(&read("gripper/domain.pddl"), "gripper/domain.pddl").unwrap();
    let problem = pddl::parse_problem(
        &read("errors/types-problem.pddl"),
        "errors/types-problem.pddl",
    )
    .unwrap();
    let diags = pddl::check(&domain, Some(&problem)).unwrap_err();
    assert_eq!(
        diags.headlines(),
        [
            "errors/types-problem.pddl:2:12: error: expected domain `gripper-typed`, found `gripper`",
            "errors/types-problem.pddl:3:52: error: unknown type `hand`",
            "errors/types-problem.pddl:4:28: error: wrong number of arguments for `at`: expected 2, found 3",
            "errors/types-problem.pddl:4:56: error: type mismatch: argument 1 of `free` must be of type `gripper`, found `ball1` of type `ball`",
            "errors/types-problem.pddl:4:67: error: unknown object `ball2`",
            "errors/types-problem.pddl:5:33: error: wrong number of arguments for `carry`: expected 2, found 1",
        ]
    );
    // the full rendering shows the line and a caret under the offending name
    let rendered = diags.0[4].to_string();
    assert_eq!(
        rendered,
        "errors/types-problem.pddl:4:67: error: unknown object `ball2`\n\
         4 |   (:init (at-robby rooma) (at ball1 rooma ball1) (free ball1) (at ball2 rooma))\n  \
         |                                                                   ^^^^^"
    );
    // load_files stops at the same diagnostics
    let err = pddl::load_files(
        &path("gripper/domain.pddl"),
        &path("errors/types-problem.pddl"),
    )
    .unwrap_err();
    assert!(err.to_string().contains("unknown object `ball2`"), "{err}");
    let err = pddl::load_files(&path("gripper/none.pddl"), &path("gripper/p1.pddl")).unwrap_err();
    assert!(matches!(err, pddl::PddlError::Read { .. }), "{err}");
}
