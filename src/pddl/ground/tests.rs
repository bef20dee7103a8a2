use super::*;
use crate::pddl::syntax::{parse_domain, parse_problem};

fn grounded(domain: &str, problem: &str) -> GroundedTask {
    let d = parse_domain(domain, "d.pddl").unwrap();
    let p = parse_problem(problem, "p.pddl").unwrap();
    ground(&d, &p).unwrap()
}

fn fact(g: &GroundedTask, text: &str) -> FactId {
    let atom = GroundAtom::parse(text).unwrap();
    g.fact_of(&atom).unwrap_or_else(|| panic!("no fact {text}"))
}

fn op<'a>(g: &'a GroundedTask, line: &str) -> &'a Operator {
    g.task
        .operators
        .iter()
        .find(|o| o.ipc_line() == line)
        .unwrap_or_else(|| panic!("no operator {line}"))
}

/// Applies operators by their plan lines, checking applicability; returns the state.
fn run(g: &GroundedTask, lines: &[&str]) -> State {
    let mut state = g.task.initial.clone();
    for line in lines {
        let o = op(g, line);
        assert!(o.is_applicable(&state), "{line} not applicable");
        state = o.apply(&state);
    }
    state
}

const GRIPPER: &str = "(define (domain gripper) (:requirements :typing)
  (:types room ball gripper)
  (:predicates (at-robby ?r - room) (at ?b - ball ?r - room) (free ?g - gripper)
               (carry ?b - ball ?g - gripper) (door ?a ?b - room))
  (:action move :parameters (?from ?to - room)
    :precondition (and (at-robby ?from) (door ?from ?to))
    :effect (and (at-robby ?to) (not (at-robby ?from))))
  (:action pick :parameters (?b - ball ?r - room ?g - gripper)
    :precondition (and (at ?b ?r) (at-robby ?r) (free ?g))
    :effect (and (carry ?b ?g) (not (at ?b ?r)) (not (free ?g))))
  (:action drop :parameters (?b - ball ?r - room ?g - gripper)
    :precondition (and (carry ?b ?g) (at-robby ?r))
    :effect (and (at ?b ?r) (free ?g) (not (carry ?b ?g)))))";

const GRIPPER_PROBLEM: &str = "(define (problem two) (:domain gripper)
  (:objects a b c - room b1 - ball left - gripper)
  (:init (at-robby a) (at b1 a) (free left) (door a b) (door b a) (door b c))
  (:goal (at b1 c)))";

#[test]
fn grounds_only_reachable_actions_and_compiles_statics_away() {
    let g = grounded(GRIPPER, GRIPPER_PROBLEM);
    let t = &g.task;
    // door is static: no fact for it, and `move a c` is never built.
    assert!(t.facts.iter().all(|f| f.predicate != "door"));
    assert!(g.is_static_true(&GroundAtom::new("door", &["a", "b"])));
    let lines: Vec<String> = t.operators.iter().map(Operator::ipc_line).collect();
    assert!(lines.contains(&"(move b c)".to_string()));
    assert!(!lines.iter().any(|l| l == "(move a c)" || l == "(move c b)"));
    // The robot reaches a, b, c; the ball can be picked and dropped in each.
    assert_eq!(lines.iter().filter(|l| l.starts_with("(move")).count(), 3);
    assert_eq!(lines.iter().filter(|l| l.starts_with("(pick")).count(), 3);
    assert_eq!(lines.iter().filter(|l| l.starts_with("(drop")).count(), 3);
    assert!(t.operators.iter().all(|o| o.cost == 1) && !t.has_cost_metric);
    let end = run(
        &g,
        &[
            "(pick b1 a left)",
            "(move a b)",
            "(move b c)",
            "(drop b1 c left)",
        ],
    );
    assert!(t.is_goal(&end));
    assert_eq!(t.goal, vec![fact(&g, "(at b1 c)")]);
}

#[test]
fn grounding_is_deterministic() {
    let a = grounded(GRIPPER, GRIPPER_PROBLEM).task;
    let b = grounded(GRIPPER, GRIPPER_PROBLEM).task;
    assert_eq!(a.facts, b.facts);
    assert_eq!(a.operators, b.operators);
}

#[test]
fn negative_conditions_use_complements_kept_in_step() {
    let d = "(define (domain lights) (:requirements :negative-preconditions :equality)
      (:predicates (on ?x) (linked ?x ?y))
      (:action switch-on :parameters (?x) :precondition (not (on ?x)) :effect (on ?x))
      (:action switch-off :parameters (?x) :precondition (on ?x) :effect (not (on ?x)))
      (:action toggle-other :parameters (?x ?y)
        :precondition (and (linked ?x ?y) (not (= ?x ?y)) (on ?x) (not (on ?y)))
        :effect (and (on ?y) (not (on ?x)))))";
    let p = "(define (problem p) (:domain lights) (:objects l1 l2)
      (:init (on l1) (linked l1 l2) (linked l1 l1)) (:goal (and (on l2) (not (on l1)))))";
    let g = grounded(d, p);
    let t = &g.task;
    let on1 = fact(&g, "(on l1)");
    let off1 = g.complements[&on1];
    assert_eq!(t.facts[off1 as usize].kind, FactKind::Complement(on1));
    assert_eq!(t.facts[off1 as usize].to_string(), "(not (on l1))");
    assert!(t.initial.contains(on1) && !t.initial.contains(off1));
    let on2 = fact(&g, "(on l2)");
    let off2 = g.complements[&on2];
    assert!(t.initial.contains(off2));
    // equality: (toggle-other l1 l1) is not built
    assert!(
        t.operators
            .iter()
            .all(|o| o.ipc_line() != "(toggle-other l1 l1)")
    );
    let toggle = op(&g, "(toggle-other l1 l2)");
    assert_eq!(toggle.precondition, {
        let mut v = vec![on1, off2];
        v.sort();
        v
    });
    let end = run(&g, &["(toggle-other l1 l2)"]);
    assert!(end.contains(on2) && !end.contains(off2));
    assert!(end.contains(off1) && !end.contains(on1));
    assert!(t.is_goal(&end));
    let back = run(
        &g,
        &["(toggle-other l1 l2)", "(switch-on l1)", "(switch-off l2)"],
    );
    assert!(back.contains(on1) && !back.contains(off1) && back.contains(off2));
}

#[test]
fn conditional_effects_forall_and_complex_goals() {
    let d = "(define (domain lift) (:requirements :adl)
      (:types person floor)
      (:predicates (lift-at ?f - floor) (origin ?p - person ?f - floor) (dest ?p - person ?f - floor)
                   (boarded ?p - person) (served ?p - person))
      (:action go :parameters (?a ?b - floor) :precondition (and (lift-at ?a) (not (= ?a ?b)))
        :effect (and (lift-at ?b) (not (lift-at ?a))))
      (:action stop :parameters (?f - floor) :precondition (lift-at ?f)
        :effect (and (forall (?p - person) (when (and (origin ?p ?f) (not (served ?p))) (boarded ?p)))
                     (forall (?p - person) (when (and (boarded ?p) (dest ?p ?f)) (and (served ?p) (not (boarded ?p))))))))";
    let p = "(define (problem p) (:domain lift) (:objects f0 f1 f2 - floor p0 p1 - person)
      (:init (lift-at f0) (origin p0 f1) (dest p0 f2) (origin p1 f2) (dest p1 f0))
      (:goal (or (forall (?p - person) (served ?p)) (and (served p0) (boarded p1)))))";
    let g = grounded(d, p);
    let t = &g.task;
    let stop1 = op(&g, "(stop f1)");
    assert!(stop1.add.is_empty() && stop1.delete.is_empty());
    assert_eq!(stop1.conditional.len(), 1, "{stop1:?}");
    // stop f0: only p1 can get off there
    let stop0 = op(&g, "(stop f0)");
    assert_eq!(stop0.conditional.len(), 1);
    // The disjunctive goal: an auxiliary fact reached by two auxiliary operators.
    assert_eq!(t.goal.len(), 1);
    let aux = t.goal[0];
    assert_eq!(t.facts[aux as usize].kind, FactKind::Auxiliary);
    let reach: Vec<&Operator> = t.operators.iter().filter(|o| o.auxiliary).collect();
    assert_eq!(reach.len(), 2);
    assert!(reach.iter().all(|o| o.cost == 0 && o.add == vec![aux]));
    let end = run(&g, &["(go f0 f1)", "(stop f1)", "(go f1 f2)", "(stop f2)"]);
    let served0 = fact(&g, "(served p0)");
    let boarded1 = fact(&g, "(boarded p1)");
    assert!(end.contains(served0) && end.contains(boarded1));
    let goal_op = reach
        .iter()
        .find(|o| o.is_applicable(&end))
        .expect("a goal operator applies");
    assert!(t.is_goal(&goal_op.apply(&end)));
}

#[test]
fn action_costs_come_from_numbers_and_static_fluents() {
    let d = "(define (domain roads) (:requirements :typing :action-costs)
      (:types place)
      (:predicates (at ?p - place) (road ?a ?b - place))
      (:functions (total-cost) - number (len ?a ?b - place) - number)
      (:action drive :parameters (?a ?b - place) :precondition (and (at ?a) (road ?a ?b))
        :effect (and (at ?b) (not (at ?a)) (increase (total-cost) (len ?a ?b))))
      (:action wait :parameters (?a - place) :precondition (at ?a)
        :effect (and (increase (total-cost) 1))))";
    let p = "(define (problem p) (:domain roads) (:objects x y z - place)
      (:init (at x) (road x y) (road y z) (= (len x y) 5) (= (len y z) 0) (= (total-cost) 0))
      (:goal (at z)) (:metric minimize (total-cost)))";
    let g = grounded(d, p);
    assert!(g.task.has_cost_metric);
    assert_eq!(op(&g, "(drive x y)").cost, 5);
    assert_eq!(op(&g, "(drive y z)").cost, 0);
    // wait changes nothing, so it is not an operator at all
    assert!(g.task.operators.iter().all(|o| o.name != "wait"));
    // without the metric every operator costs 1
    let unit = grounded(d, &p.replace("(:metric minimize (total-cost))", ""));
    assert!(!unit.task.has_cost_metric);
    assert!(unit.task.operators.iter().all(|o| o.cost == 1));
    // a missing fluent value is an error naming the term and its place
    let dom = parse_domain(d, "d.pddl").unwrap();
    let prob = parse_problem(&p.replace("(= (len y z) 0)", ""), "p.pddl").unwrap();
    let err = ground(&dom, &prob).unwrap_err().to_string();
    assert_eq!(
        err,
        "d.pddl:6:67: error: the action cost (len y z) has no value in the problem's `:init`"
    );
}

#[test]
fn existential_preconditions_bind_extra_variables() {
    let d = "(define (domain keys) (:requirements :existential-preconditions)
      (:predicates (key ?k) (fits ?k ?d) (open ?d) (door ?d) (have ?k))
      (:action take :parameters (?k) :precondition (key ?k) :effect (have ?k))
      (:action unlock :parameters (?d)
        :precondition (and (door ?d) (exists (?k) (and (have ?k) (fits ?k ?d))))
        :effect (open ?d)))";
    let p = "(define (problem p) (:domain keys) (:objects k1 k2 d1 d2)
      (:init (key k1) (key k2) (door d1) (door d2) (fits k1 d1) (fits k2 d1))
      (:goal (open d1)))";
    let g = grounded(d, p);
    let lines: Vec<String> = g.task.operators.iter().map(Operator::ipc_line).collect();
    // two ways to unlock d1 (one per key), none for d2
    assert_eq!(lines.iter().filter(|l| *l == "(unlock d1)").count(), 2);
    assert!(!lines.contains(&"(unlock d2)".to_string()));
    assert!(g.fact_of(&GroundAtom::new("open", &["d2"])).is_none());
}

#[test]
fn states_are_built_from_atoms() {
    let g = grounded(GRIPPER, GRIPPER_PROBLEM);
    let atoms = [
        GroundAtom::new("at-robby", &["b"]),
        GroundAtom::new("carry", &["b1", "left"]),
        GroundAtom::new("door", &["a", "b"]),
    ];
    let state = g.state_from_atoms(&atoms).unwrap();
    assert_eq!(state.len(), 2);
    assert_eq!(g.atoms_of_state(&state), atoms[..2].to_vec());
    let err = g
        .state_from_atoms(&[GroundAtom::new("door", &["c", "a"])])
        .unwrap_err();
    assert!(matches!(err, StateError::UnknownAtom(_)), "{err}");
    assert_eq!(
        GroundAtom::parse(" (At B1 c) "),
        Some(GroundAtom::new("at", &["b1", "c"]))
    );
    assert_eq!(GroundAtom::parse("(at ?x)"), None);
}

#[test]
fn unreachable_goals_are_explained() {
    let d = parse_domain(GRIPPER, "d.pddl").unwrap();
    // no door into c: the ball cannot get there
    let p = parse_problem(&GRIPPER_PROBLEM.replace("(door b c)", ""), "p.pddl").unwrap();
    let why = explain_unreachable(&d, &p).unwrap();
    assert_eq!(why.len(), 1);
    assert_eq!(why[0].goal, GroundAtom::new("at", &["b1", "c"]));
    assert_eq!(
        why[0].achievers,
        vec![Achiever {
            action: "(drop b1 c ?g)".into(),
            blocked: vec!["(at-robby c)".into()]
        }]
    );
    assert_eq!(
        why[0].to_string(),
        "(at b1 c) is unreachable; (drop b1 c ?g) needs (at-robby c)"
    );
    // the grounded task still has the goal fact, which nothing adds
    let g = ground(&d, &p).unwrap();
    let goal = g.task.goal[0];
    assert!(g.task.operators.iter().all(|o| !o.add.contains(&goal)));
    let solvable = parse_problem(GRIPPER_PROBLEM, "p.pddl").unwrap();
    assert!(explain_unreachable(&d, &solvable).unwrap().is_empty());
}

/// A line of cells where a token steps to a neighbour in the direction it faces.
const LINE: &str = "(define (domain line) (:requirements :adl)
  (:types cell dir)
  (:constants fwd back - dir)
  (:predicates (at ?c - cell) (next ?a ?b - cell) (facing ?d - dir))
  (:action step :parameters (?a ?b - cell ?d - dir)
    :precondition (and (at ?a) (facing ?d)
                       (or (and (= ?d fwd) (next ?a ?b)) (and (= ?d back) (next ?b ?a))))
    :effect (and (at ?b) (not (at ?a))))
  (:action turn :parameters (?d ?e - dir)
    :precondition (and (facing ?d) (not (= ?d ?e)))
    :effect (and (facing ?e) (not (facing ?d)))))";

#[test]
fn top_level_disjunctions_join_with_the_rest_of_the_precondition() {
    let problem = "(define (problem p) (:domain line) (:objects c1 c2 c3 c4 - cell)
      (:init (at c1) (facing fwd) (next c1 c2) (next c2 c3) (next c3 c4)) (:goal (at c4)))";
    let g = grounded(LINE, problem);
    let mut steps: Vec<String> = g
        .task
        .operators
        .iter()
        .filter(|o| o.name == "step")
        .map(Operator::ipc_line)
        .collect();
    steps.sort();
    // Only neighbours in the faced direction: no step between unrelated cells.
    assert_eq!(
        steps,
        [
            "(step c1 c2 fwd)",
            "(step c2 c1 back)",
            "(step c2 c3 fwd)",
            "(step c3 c2 back)",
            "(step c3 c4 fwd)",
            "(step c4 c3 back)"
        ]
    );
    let end = run(
        &g,
        &["(step c1 c2 fwd)", "(step c2 c3 fwd)", "(step c3 c4 fwd)"],
    );
    assert!(g.task.is_goal(&end));
}

#[test]
fn grounding_stops_at_the_budget_with_its_size_so_far() {
    let d = parse_domain(GRIPPER, "d.pddl").unwrap();
    let p = parse_problem(GRIPPER_PROBLEM, "p.pddl").unwrap();
    let capped = crate::pddl::Budget::unlimited().with_max_instances(2);
    assert!(matches!(
        ground_within(&d, &p, &capped),
        Err(GroundError::TooLarge { limit: 2 })
    ));
    let expired = crate::pddl::Budget::new(Some(std::time::Duration::ZERO), None);
    let err = ground_within(&d, &p, &expired).unwrap_err();
    let text = err.to_string();
    assert!(
        matches!(
            err,
            GroundError::LimitReached {
                phase: "grounding",
                ..
            }
        ),
        "{text}"
    );
    assert!(
        text.starts_with("time limit reached during grounding after "),
        "{text}"
    );
    assert!(text.contains(" atoms and "), "{text}");
}

/// Reachability as a recursive derived predicate, with a negated derived predicate one
/// stratum up: `link` adds edges, `visit` needs a path, the goal needs `(cut d)` false.
const PATHS: &str = "(define (domain paths) (:requirements :adl :derived-predicates)
  (:predicates (edge ?x ?y) (path ?x ?y) (spare ?x ?y) (visited ?x) (cut ?x) (home ?x))
  (:derived (path ?x ?y) (or (edge ?x ?y) (exists (?z) (and (edge ?x ?z) (path ?z ?y)))))
  (:derived (cut ?x) (not (exists (?h) (and (home ?h) (path ?h ?x)))))
  (:action link :parameters (?x ?y) :precondition (spare ?x ?y)
    :effect (and (edge ?x ?y) (not (spare ?x ?y))))
  (:action visit :parameters (?x) :precondition (and (not (cut ?x)) (not (visited ?x)))
    :effect (visited ?x)))";
const PATHS_PROBLEM: &str = "(define (problem p) (:domain paths) (:objects a b c d)
  (:init (home a) (edge a b) (spare b c) (spare c d) (spare d a))
  (:goal (and (visited d) (not (cut c)))))";

fn paths_task() -> GroundedTask {
    grounded(PATHS, PATHS_PROBLEM)
}

#[test]
fn derived_facts_of_the_initial_state_follow_the_rules() {
    let g = paths_task();
    let s = &g.task.initial;
    assert!(s.contains(fact(&g, "(path a b)")));
    assert!(!s.contains(fact(&g, "(path a c)")), "no edge b-c yet");
    let cut_c = fact(&g, "(cut c)");
    let cut_b = fact(&g, "(cut b)");
    assert!(s.contains(cut_c) && !s.contains(cut_b));
    assert_eq!(g.axioms.num_strata(), 2, "path, then cut above it");
    // Actions never change derived facts; only the axioms set them.
    for o in &g.task.operators {
        assert!(
            o.add
                .iter()
                .chain(&o.delete)
                .all(|&f| !g.axioms.is_derived(f))
        );
    }
}

#[test]
fn adding_edges_derives_paths_through_the_recursion_and_lifts_the_negation() {
    let g = paths_task();
    let mut state = run(&g, &["(link b c)", "(link c d)"]);
    g.axioms.evaluate(&mut state);
    assert!(state.contains(fact(&g, "(path a d)")), "a-b-c-d");
    assert!(
        !state.contains(fact(&g, "(path d a)")),
        "d-a is still spare"
    );
    assert!(!state.contains(fact(&g, "(cut d)")));
    assert!(op(&g, "(visit d)").is_applicable(&state));
    // Built from atoms, a state gets its derived facts too, listed or not.
    let atoms = [
        "(home a)",
        "(edge a b)",
        "(spare b c)",
        "(spare c d)",
        "(spare d a)",
    ]
    .map(|a| GroundAtom::parse(a).unwrap());
    assert_eq!(g.state_from_atoms(&atoms).unwrap(), g.task.initial);
}

#[test]
fn search_with_derived_predicates_finds_a_plan_the_validator_accepts() {
    use crate::pddl::search::{Algorithm, Outcome, SearchConfig, solve_with_axioms};
    let d = parse_domain(PATHS, "d.pddl").unwrap();
    let p = parse_problem(PATHS_PROBLEM, "p.pddl").unwrap();
    let g = ground(&d, &p).unwrap();
    for algorithm in Algorithm::ALL {
        let mut config = SearchConfig::new(algorithm);
        config.time_limit = Some(std::time::Duration::from_secs(5));
        let result = solve_with_axioms(&g.task, &g.axioms, &config);
        let Outcome::Plan { ops, cost } = result.outcome else {
            panic!("{algorithm}: no plan: {:?}", result.outcome);
        };
        // link b c, link c d, visit d: three steps, and none is shorter.
        assert_eq!(cost, 3, "{algorithm}");
        let steps = crate::pddl::plan::steps_of(&g.task, &ops);
        let valid =
            crate::pddl::validate(&d, &p, &steps).unwrap_or_else(|e| panic!("{algorithm}: {e}"));
        assert_eq!(valid.cost, 3);
    }
}

#[test]
fn rules_that_negate_their_own_head_are_refused_with_the_place() {
    let domain = "(define (domain d) (:requirements :adl :derived-predicates)
  (:predicates (p ?x) (q ?x) (r ?x))
  (:derived (p ?x) (and (r ?x) (not (q ?x))))
  (:derived (q ?x) (p ?x))
  (:action a :parameters (?x) :precondition (p ?x) :effect (r ?x)))";
    let problem = "(define (problem p) (:domain d) (:objects o) (:init) (:goal (r o)))";
    let d = parse_domain(domain, "d.pddl").unwrap();
    let p = parse_problem(problem, "p.pddl").unwrap();
    let err = ground(&d, &p).unwrap_err();
    assert!(matches!(err, GroundError::NotStratifiable(_)), "{err}");
    assert_eq!(
        err.to_string(),
        "d.pddl:3:38: error: the derived predicates cannot be stratified: `p` is derived from the negation of `q`, which itself depends on `p`"
    );
}
