//! Searches and heuristics checked against exhaustive Dijkstra on hand-built and random
//! tasks. Plans are replayed with the task's own `Operator::apply`.

use std::collections::{BinaryHeap, HashMap};

use proptest::prelude::*;

use super::*;
use crate::pddl::heuristic::{AdditiveHeuristic, Estimate, Heuristic};
use crate::pddl::task::{ConditionalEffect, Fact, FactId, FactKind, Operator, State};

fn fact(name: &str) -> Fact {
    Fact {
        predicate: name.to_string(),
        args: vec![],
        kind: FactKind::Atom,
    }
}

fn op(name: &str, pre: &[FactId], add: &[FactId], del: &[FactId], cost: u32) -> Operator {
    let mut precondition = pre.to_vec();
    precondition.sort_unstable();
    precondition.dedup();
    Operator {
        name: name.to_string(),
        args: vec![],
        precondition,
        add: add.to_vec(),
        delete: del.to_vec(),
        conditional: vec![],
        cost,
        auxiliary: false,
    }
}

fn task(num_facts: usize, operators: Vec<Operator>, init: &[FactId], goal: &[FactId]) -> Task {
    let mut goal = goal.to_vec();
    goal.sort_unstable();
    goal.dedup();
    Task {
        facts: (0..num_facts).map(|i| fact(&format!("f{i}"))).collect(),
        operators,
        initial: State::from_facts(num_facts, init.iter().copied()),
        goal,
        has_cost_metric: true,
    }
}

/// Gripper with `balls` balls, two rooms and two grippers; optimal cost is known.
fn gripper(balls: usize) -> Task {
    // Facts: robot in a / b, free left / right, then per ball: at a, at b, in left, in right.
    let (robot_a, robot_b, free) = (0, 1, [2, 3]);
    let ball = |b: usize, what: usize| (4 + 4 * b + what) as FactId;
    let num_facts = 4 + 4 * balls;
    let mut ops = vec![
        op("move-a-b", &[robot_a], &[robot_b], &[robot_a], 1),
        op("move-b-a", &[robot_b], &[robot_a], &[robot_b], 1),
    ];
    for b in 0..balls {
        for (room, robot) in [(0, robot_a), (1, robot_b)] {
            for (g, &free_g) in free.iter().enumerate() {
                let at = ball(b, room);
                let carry = ball(b, 2 + g);
                ops.push(op("pick", &[at, robot, free_g], &[carry], &[at, free_g], 1));
                ops.push(op("drop", &[carry, robot], &[at, free_g], &[carry], 1));
            }
        }
    }
    let mut init = vec![robot_a, free[0], free[1]];
    init.extend((0..balls).map(|b| ball(b, 0)));
    let goal: Vec<FactId> = (0..balls).map(|b| ball(b, 1)).collect();
    task(num_facts, ops, &init, &goal)
}

/// Optimal cost by exhaustive Dijkstra, or None when the goal is unreachable.
fn optimal_cost(task: &Task, from: &State) -> Option<u64> {
    let mut best: HashMap<State, u64> = HashMap::new();
    let mut queue = BinaryHeap::new();
    best.insert(from.clone(), 0);
    queue.push(std::cmp::Reverse((0u64, from.clone())));
    while let Some(std::cmp::Reverse((g, state))) = queue.pop() {
        if best.get(&state).is_some_and(|&b| b < g) {
            continue;
        }
        if task.is_goal(&state) {
            return Some(g);
        }
        for o in &task.operators {
            if o.is_applicable(&state) {
                let next = o.apply(&state);
                let ng = g + u64::from(o.cost);
                if best.get(&next).is_none_or(|&b| ng < b) {
                    best.insert(next.clone(), ng);
                    queue.push(std::cmp::Reverse((ng, next)));
                }
            }
        }
    }
    None
}

fn reachable_states(task: &Task) -> Vec<State> {
    let mut seen = vec![task.initial.clone()];
    let mut i = 0;
    while i < seen.len() {
        let state = seen[i].clone();
        for o in &task.operators {
            if o.is_applicable(&state) {
                let next = o.apply(&state);
                if !seen.contains(&next) {
                    seen.push(next);
                }
            }
        }
        i += 1;
    }
    seen
}

/// Replays `ops` from the initial state; panics with the failing step, returns cost.
fn replay(task: &Task, ops: &[OpId]) -> u64 {
    let mut state = task.initial.clone();
    for (step, &o) in ops.iter().enumerate() {
        let operator = &task.operators[o as usize];
        assert!(
            operator.is_applicable(&state),
            "step {step} ({}) is not applicable",
            operator.name
        );
        state = operator.apply(&state);
    }
    assert!(task.is_goal(&state), "plan does not reach the goal");
    task.plan_cost(ops)
}

fn run(task: &Task, algorithm: Algorithm) -> Outcome {
    solve(task, &SearchConfig::new(algorithm)).outcome
}

#[test]
fn stubborn_sets_try_one_order_of_independent_actions() {
    // Six goals, each reached by its own action that nothing else touches: 2^6 states
    // without pruning, where h_max (1 everywhere short of the goal) cannot tell the
    // orders apart; one order, seven states (the goal counts when taken), with it.
    let n = 6;
    let operators = (0..n)
        .map(|i| Operator::unit(&format!("set{i}"), &[], &[i], &[]))
        .collect();
    let t = task(n as usize, operators, &[], &(0..n).collect::<Vec<_>>());
    let mut expanded = Vec::new();
    for pruning in [Pruning::None, Pruning::StubbornSets] {
        let mut config = SearchConfig::new(Algorithm::AstarHmax);
        config.pruning = pruning;
        let result = solve(&t, &config);
        assert!(
            matches!(result.outcome, Outcome::Plan { cost: 6, .. }),
            "{:?}",
            result.outcome
        );
        expanded.push(result.stats.expanded);
    }
    assert!(expanded[0] >= 32, "without pruning: {}", expanded[0]);
    assert_eq!(expanded[1], 7, "with stubborn sets");
}

#[test]
fn every_search_solves_gripper_and_optimal_ones_find_the_known_optimum() {
    for (balls, optimum) in [(1, 3), (2, 5), (3, 9), (4, 11)] {
        let t = gripper(balls);
        for algorithm in Algorithm::ALL {
            match run(&t, algorithm) {
                Outcome::Plan { ops, cost } => {
                    assert_eq!(replay(&t, &ops), cost);
                    if algorithm.is_optimal() {
                        assert_eq!(cost, optimum, "{algorithm} on gripper-{balls}");
                    } else {
                        assert!(cost >= optimum);
                    }
                }
                other => panic!("{algorithm} on gripper-{balls}: {other:?}"),
            }
        }
    }
}

#[test]
fn lmcut_is_exact_on_gripper_with_one_ball_and_tighter_than_hmax() {
    let t = gripper(3);
    let mut lmcut = LmCutHeuristic::new(&t);
    let mut hmax = MaxHeuristic::new(&t, CostModel::Actual);
    assert_eq!(
        LmCutHeuristic::new(&gripper(1)).evaluate(gripper(1).initial.words()),
        Estimate::Value(3)
    );
    let (Estimate::Value(l), Estimate::Value(m)) = (
        lmcut.evaluate(t.initial.words()),
        hmax.evaluate(t.initial.words()),
    ) else {
        panic!("gripper is solvable");
    };
    assert_eq!(m, 2, "h_max sees one pick and one move before a drop");
    assert!(l > m && l <= 9, "LM-cut {l} between h_max and the optimum");
}

#[test]
fn a_cost_bound_prunes_plans_that_are_not_cheaper() {
    // gripper-2 costs 5 at best: below 5 nothing, below 6 an optimal plan.
    let t = gripper(2);
    for algorithm in Algorithm::ALL {
        let mut config = SearchConfig::new(algorithm);
        config.cost_bound = Some(5);
        assert_eq!(
            solve(&t, &config).outcome,
            Outcome::Unsolvable,
            "{algorithm}"
        );
        config.cost_bound = Some(0);
        assert_eq!(
            solve(&t, &config).outcome,
            Outcome::Unsolvable,
            "{algorithm}"
        );
    }
    for algorithm in [Algorithm::AstarLmcut, Algorithm::AstarHmax] {
        let mut config = SearchConfig::new(algorithm);
        config.cost_bound = Some(6);
        match solve(&t, &config).outcome {
            Outcome::Plan { ops, cost } => {
                assert_eq!(cost, 5, "{algorithm}");
                assert_eq!(replay(&t, &ops), 5);
            }
            other => panic!("{algorithm}: {other:?}"),
        }
    }
    // The bound also prunes the greedy searches: whatever they find is below it.
    for algorithm in [Algorithm::GbfsFf, Algorithm::LazyFf] {
        let mut config = SearchConfig::new(algorithm);
        config.cost_bound = Some(8);
        if let Outcome::Plan { cost, .. } = solve(&t, &config).outcome {
            assert!(cost < 8, "{algorithm}: {cost}");
        }
    }
}

#[test]
fn optimal_search_prefers_the_cheaper_longer_path() {
    // 0 -> 3 directly for 10, or 0 -> 1 -> 2 -> 3 for 3 in total.
    let t = task(
        4,
        vec![
            op("direct", &[0], &[3], &[0], 10),
            op("a", &[0], &[1], &[0], 1),
            op("b", &[1], &[2], &[1], 1),
            op("c", &[2], &[3], &[2], 1),
        ],
        &[0],
        &[3],
    );
    for algorithm in [Algorithm::AstarLmcut, Algorithm::AstarHmax] {
        let Outcome::Plan { ops, cost } = run(&t, algorithm) else {
            panic!("solvable")
        };
        assert_eq!((ops, cost), (vec![1, 2, 3], 3), "{algorithm}");
    }
}

#[test]
fn unsolvable_tasks_are_proven_so_by_every_search() {
    // Relaxed-reachable but not reachable: 1 and 2 exclude each other, both needed.
    let t = task(
        3,
        vec![
            op("to1", &[0], &[1], &[0, 2], 1),
            op("to2", &[0], &[2], &[0, 1], 1),
        ],
        &[0],
        &[1, 2],
    );
    for algorithm in Algorithm::ALL {
        assert_eq!(run(&t, algorithm), Outcome::Unsolvable, "{algorithm}");
    }
    // Not even relaxed-reachable: a dead end at the root.
    let t = task(2, vec![op("noop", &[0], &[0], &[], 1)], &[0], &[1]);
    for algorithm in Algorithm::ALL {
        let result = solve(&t, &SearchConfig::new(algorithm));
        assert_eq!(result.outcome, Outcome::Unsolvable, "{algorithm}");
        assert_eq!(result.stats.expanded, 0);
    }
}

#[test]
fn conditional_effects_that_one_application_fires_together_are_paid_once() {
    // One operator whose two conditional effects each give a goal fact: the optimum is
    // its cost (5). Charging each effect group separately would give 10.
    let mut both = op("both", &[0], &[], &[], 5);
    both.conditional = vec![
        ConditionalEffect {
            condition: vec![1],
            add: vec![3],
            delete: vec![],
        },
        ConditionalEffect {
            condition: vec![2],
            add: vec![4],
            delete: vec![],
        },
    ];
    let t = task(
        5,
        vec![
            both,
            op("x", &[0], &[3], &[], 4),
            op("y", &[0], &[4], &[], 4),
        ],
        &[0, 1, 2],
        &[3, 4],
    );
    let mut lmcut = LmCutHeuristic::new(&t);
    assert_eq!(lmcut.evaluate(t.initial.words()), Estimate::Value(5));
    let Outcome::Plan { ops, cost } = run(&t, Algorithm::AstarLmcut) else {
        panic!("solvable")
    };
    assert_eq!((ops, cost), (vec![0], 5));
}

#[test]
fn limits_stop_the_search_and_say_which() {
    let t = gripper(12);
    let mut config = SearchConfig::new(Algorithm::AstarHmax);
    config.time_limit = Some(Duration::ZERO);
    assert_eq!(
        solve(&t, &config).outcome,
        Outcome::LimitReached(Limit::Time)
    );
    let mut config = SearchConfig::new(Algorithm::AstarHmax);
    config.memory_limit = Some(1);
    assert_eq!(
        solve(&t, &config).outcome,
        Outcome::LimitReached(Limit::Memory)
    );
    let mut config = SearchConfig::new(Algorithm::LazyFf);
    config.cancel = Some(Arc::new(AtomicBool::new(true)));
    assert_eq!(
        solve(&t, &config).outcome,
        Outcome::LimitReached(Limit::Cancelled)
    );
}

#[test]
fn algorithms_are_found_by_name() {
    for algorithm in Algorithm::ALL {
        assert_eq!(algorithm.name().parse::<Algorithm>(), Ok(algorithm));
    }
    let err = "astar-blind".parse::<Algorithm>().unwrap_err();
    assert!(err.to_string().contains("unknown search `astar-blind`"));
}

#[test]
fn statistics_count_the_work_done() {
    let result = solve(&gripper(4), &SearchConfig::new(Algorithm::AstarLmcut));
    let s = &result.stats;
    assert!(s.expanded > 0 && s.generated >= s.expanded && s.evaluated > 0);
    assert!(s.states <= s.generated + 1 && s.peak_memory_bytes > 0);
    let line = s.to_string();
    assert!(
        line.starts_with(&format!(
            "expanded {}, generated {}",
            s.expanded, s.generated
        )),
        "{line}"
    );
}

#[derive(Debug, Clone)]
struct RandomOp {
    pre: Vec<FactId>,
    add: Vec<FactId>,
    del: Vec<FactId>,
    conditional: Vec<(Vec<FactId>, Vec<FactId>, Vec<FactId>)>,
    cost: u32,
}

fn facts_strategy(n: FactId, max: usize) -> impl Strategy<Value = Vec<FactId>> {
    prop::collection::vec(0..n, 0..=max).prop_map(|mut v| {
        v.sort_unstable();
        v.dedup();
        v
    })
}

fn random_task() -> impl Strategy<Value = Task> {
    (3u32..7).prop_flat_map(|n| {
        let op = (
            facts_strategy(n, 2),
            facts_strategy(n, 2),
            facts_strategy(n, 2),
            prop::collection::vec(
                (
                    facts_strategy(n, 2),
                    facts_strategy(n, 2),
                    facts_strategy(n, 1),
                ),
                0..=2,
            ),
            0u32..4,
        )
            .prop_map(|(pre, add, del, conditional, cost)| RandomOp {
                pre,
                add,
                del,
                conditional,
                cost,
            });
        (
            prop::collection::vec(op, 1..9),
            facts_strategy(n, 3),
            facts_strategy(n, 3),
        )
            .prop_map(move |(ops, init, goal)| {
                let operators = ops
                    .into_iter()
                    .enumerate()
                    .map(|(i, r)| Operator {
                        name: format!("op{i}"),
                        args: vec![],
                        precondition: r.pre,
                        add: r.add,
                        delete: r.del,
                        conditional: r
                            .conditional
                            .into_iter()
                            .map(|(condition, add, delete)| ConditionalEffect {
                                condition,
                                add,
                                delete,
                            })
                            .collect(),
                        cost: r.cost,
                        auxiliary: false,
                    })
                    .collect();
                task(n as usize, operators, &init, &goal)
            })
    })
}

fn value(estimate: Estimate) -> Option<u64> {
    match estimate {
        Estimate::Value(v) => Some(v),
        Estimate::DeadEnd => None,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn admissible_heuristics_never_overestimate_and_dead_ends_are_real(t in random_task()) {
        let mut lmcut = LmCutHeuristic::new(&t);
        let mut hmax = MaxHeuristic::new(&t, CostModel::Actual);
        let mut hadd = AdditiveHeuristic::new(&t, CostModel::Actual);
        let mut hff = FfHeuristic::new(&t, CostModel::Actual);
        for state in reachable_states(&t) {
            let exact = optimal_cost(&t, &state);
            let words = state.words();
            let (l, m) = (value(lmcut.evaluate(words)), value(hmax.evaluate(words)));
            let (a, f) = (value(hadd.evaluate(words)), value(hff.evaluate(words)));
            prop_assert_eq!(l.is_none(), m.is_none());
            prop_assert_eq!(a.is_none(), m.is_none());
            prop_assert_eq!(f.is_none(), m.is_none());
            if let Some(exact) = exact {
                prop_assert!(l.is_some_and(|l| l <= exact), "LM-cut {:?} > h* {}", l, exact);
                prop_assert!(m.is_some_and(|m| m <= exact), "h_max {:?} > h* {}", m, exact);
                prop_assert!(l >= m, "LM-cut {:?} below h_max {:?}", l, m);
            }
            for &p in hff.preferred_operators() {
                prop_assert!(t.operators[p as usize].is_applicable(&state));
            }
        }
    }

    #[test]
    fn lmcut_from_the_parents_landmarks_never_overestimates(t in random_task()) {
        let mut lmcut = LmCutHeuristic::new(&t);
        let mut hmax = MaxHeuristic::new(&t, CostModel::Actual);
        for state in reachable_states(&t) {
            lmcut.begin_expansion(state.words());
            for (op, o) in t.operators.iter().enumerate() {
                if !o.is_applicable(&state) {
                    continue;
                }
                let child = o.apply(&state);
                let reused = value(lmcut.evaluate_successor(child.words(), op as OpId));
                prop_assert_eq!(reused.is_none(), value(hmax.evaluate(child.words())).is_none());
                if let Some(exact) = optimal_cost(&t, &child) {
                    prop_assert!(
                        reused.is_some_and(|h| h <= exact),
                        "LM-cut from the parent {:?} > h* {}", reused, exact
                    );
                }
            }
        }
    }

    #[test]
    fn stubborn_sets_keep_an_optimal_plan(mut t in random_task()) {
        // Without conditional effects, where the pruning applies.
        for o in &mut t.operators {
            o.conditional.clear();
        }
        let exact = optimal_cost(&t, &t.initial);
        for algorithm in [Algorithm::AstarLmcut, Algorithm::AstarHmax] {
            let mut config = SearchConfig::new(algorithm);
            config.pruning = Pruning::StubbornSets;
            match solve(&t, &config).outcome {
                Outcome::Plan { ops, cost } => {
                    prop_assert_eq!(replay(&t, &ops), cost);
                    prop_assert_eq!(Some(cost), exact, "{}", algorithm);
                }
                Outcome::Unsolvable => prop_assert!(exact.is_none(), "{} missed a plan", algorithm),
                Outcome::LimitReached(limit) => prop_assert!(false, "{}: {}", algorithm, limit),
            }
        }
    }

    #[test]
    fn searches_agree_with_exhaustive_search(t in random_task()) {
        let exact = optimal_cost(&t, &t.initial);
        for algorithm in Algorithm::ALL {
            match run(&t, algorithm) {
                Outcome::Plan { ops, cost } => {
                    prop_assert_eq!(replay(&t, &ops), cost);
                    prop_assert!(exact.is_some());
                    if algorithm.is_optimal() {
                        prop_assert_eq!(Some(cost), exact, "{}", algorithm);
                    }
                }
                Outcome::Unsolvable => prop_assert!(exact.is_none(), "{} missed a plan", algorithm),
                Outcome::LimitReached(limit) => prop_assert!(false, "{}: {}", algorithm, limit),
            }
        }
    }
}

/// Visit-all on a `width` x `height` grid, robot in the corner: facts `at(c)` are
/// `0..n`, `visited(c)` are `n..2n`; the goal is every cell visited.
fn visit_all(width: usize, height: usize) -> Task {
    let n = width * height;
    let visited = |c: usize| (n + c) as FactId;
    let mut ops = Vec::new();
    for c in 0..n {
        let (x, y) = (c % width, c / width);
        let mut next = vec![];
        if x + 1 < width {
            next.push(c + 1);
        }
        if x > 0 {
            next.push(c - 1);
        }
        if y + 1 < height {
            next.push(c + width);
        }
        if y > 0 {
            next.push(c - width);
        }
        for d in next {
            let name = format!("move-{c}-{d}");
            ops.push(op(
                &name,
                &[c as FactId],
                &[d as FactId, visited(d)],
                &[c as FactId],
                1,
            ));
        }
    }
    let goal: Vec<FactId> = (0..n).map(visited).collect();
    task(2 * n, ops, &[0, visited(0)], &goal)
}

#[test]
fn lmcut_counts_every_unvisited_cell_in_visit_all() {
    // Every unvisited cell needs its own move into it, and LM-cut finds one cut per
    // cell only when ties in the goal zone go to facts no earlier cut paid for; a
    // careless choice drops to about two thirds of this on such grids.
    for (width, height) in [(4, 4), (7, 7), (5, 9)] {
        let t = visit_all(width, height);
        let unvisited = (width * height - 1) as u64;
        assert_eq!(
            LmCutHeuristic::new(&t).evaluate(t.initial.words()),
            Estimate::Value(unvisited),
            "{width}x{height}"
        );
    }
}

#[test]
fn ff_prefers_every_applicable_achiever_of_a_first_step_fact() {
    // Facts: 0 at-depot, 1 crate-loaded, 2 crate-delivered, 3 noise. Two trucks can
    // load the crate; the relaxed plan keeps one of them as the supporter, yet both
    // are helpful. Delivering is not applicable yet, and the noise operator adds
    // nothing the plan needs.
    let t = task(
        4,
        vec![
            op("load-truck-1", &[0], &[1], &[], 1),
            op("load-truck-2", &[0], &[1], &[], 1),
            op("deliver", &[1], &[2], &[1], 1),
            op("noise", &[0], &[3], &[], 1),
        ],
        &[0],
        &[2],
    );
    let mut hff = FfHeuristic::new(&t, CostModel::Unit);
    assert_eq!(hff.evaluate(t.initial.words()), Estimate::Value(2));
    let mut preferred = hff.preferred_operators().to_vec();
    preferred.sort_unstable();
    assert_eq!(preferred, vec![0, 1]);
    // Buffers are reset between evaluations: in the loaded state only delivering is.
    let loaded = State::from_facts(4, [0, 1]);
    assert_eq!(hff.evaluate(loaded.words()), Estimate::Value(1));
    assert_eq!(hff.preferred_operators(), &[2]);
}

/// The plans the landmark anytime search reports, in order, and its outcome.
fn anytime_plans(t: &Task, axioms: &Axioms) -> (Vec<(Vec<OpId>, u64)>, Outcome) {
    let mut plans = Vec::new();
    let config = SearchConfig::new(Algorithm::AnytimeLama);
    let (outcome, _) = anytime::anytime_landmarks(t, axioms, &config, &mut |ops, cost| {
        plans.push((ops.to_vec(), cost))
    });
    (plans, outcome)
}

#[test]
fn anytime_lama_finds_cheaper_plans_until_the_cheapest() {
    // Going direct costs 10; the detour through 1 and 2 costs 3 but is longer, so
    // greedy search with unit costs takes the direct way first.
    let t = task(
        4,
        vec![
            op("direct", &[0], &[3], &[0], 10),
            op("a", &[0], &[1], &[0], 1),
            op("b", &[1], &[2], &[1], 1),
            op("c", &[2], &[3], &[2], 1),
        ],
        &[0],
        &[3],
    );
    let (plans, outcome) = anytime_plans(&t, &Axioms::default());
    let costs: Vec<u64> = plans.iter().map(|(_, c)| *c).collect();
    assert_eq!(costs, vec![10, 3]);
    for (ops, cost) in &plans {
        assert_eq!(replay(&t, ops), *cost);
    }
    assert_eq!(
        outcome,
        Outcome::Plan {
            ops: vec![1, 2, 3],
            cost: 3
        }
    );
}

#[test]
fn anytime_lama_follows_derived_facts() {
    // Facts: 0 plugged, 1 on, 2 lit (derived: lit <- on), 3 broken. The goal is lit;
    // `kick` turns the lamp on at once (and breaks it), plugging in and switching on
    // take two steps.
    let t = task(
        4,
        vec![
            op("plug", &[], &[0], &[], 1),
            op("switch-on", &[0], &[1], &[], 1),
            op("kick", &[], &[1, 3], &[], 1),
            op("repair", &[3], &[], &[3, 1], 5),
        ],
        &[],
        &[2],
    );
    let axioms = Axioms::new(
        4,
        &[(2, 0, None)],
        vec![crate::pddl::task::Axiom {
            body: vec![1],
            head: 2,
        }],
    );
    let (plans, outcome) = anytime_plans(&t, &axioms);
    let Outcome::Plan { ops, cost } = outcome else {
        panic!("solvable: {outcome:?}");
    };
    assert_eq!(cost, 1, "kicking is the cheapest way to light it");
    let mut state = t.initial.clone();
    for &o in &ops {
        assert!(t.operators[o as usize].is_applicable(&state));
        state = t.operators[o as usize].apply(&state);
        axioms.evaluate(&mut state);
    }
    assert!(t.is_goal(&state));
    assert!(plans.windows(2).all(|w| w[1].1 < w[0].1));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn anytime_lama_plans_replay_get_cheaper_and_end_optimal(t in random_task()) {
        let exact = optimal_cost(&t, &t.initial);
        let (plans, outcome) = anytime_plans(&t, &Axioms::default());
        for (ops, cost) in &plans {
            prop_assert_eq!(replay(&t, ops), *cost);
        }
        prop_assert!(plans.windows(2).all(|w| w[1].1 < w[0].1), "costs {:?}", plans.iter().map(|p| p.1).collect::<Vec<_>>());
        match outcome {
            // Without a time limit the restarts run until one proves the last plan optimal.
            Outcome::Plan { cost, .. } => prop_assert_eq!(Some(cost), exact),
            Outcome::Unsolvable => prop_assert!(exact.is_none(), "missed a plan"),
            Outcome::LimitReached(limit) => prop_assert!(false, "{}", limit),
        }
    }
}
