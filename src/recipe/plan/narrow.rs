//! Search on a step's task narrowed to the operators and facts that can matter for its goal.

use std::collections::HashMap;
use std::time::Duration;

use crate::pddl::search::{Algorithm, Outcome, Pruning, SearchConfig, solve};
use crate::pddl::task::{FactId, OpId, State, Task};

use super::{Grounded, PlanConfig};

/// Searches `task` from `initial` to `goal` on the task narrowed to the operators that
/// can matter there ([`Task::narrowed`]); the plan comes back in `task`'s operator ids.
pub(super) fn search_narrowed(
    task: &Task,
    initial: &State,
    goal: &[FactId],
    algorithm: Algorithm,
    config: &PlanConfig,
) -> Result<Vec<OpId>, Outcome> {
    search_narrowed_within(
        task,
        initial,
        goal,
        algorithm,
        config.time_limit,
        None,
        false,
    )
}

/// [`search_narrowed`] with a cost bound: only plans cheaper than `bound` are sought.
/// With `renumber`, the narrowed task's facts are renumbered by [`renumber_facts`]
/// (which the whole-recipe searches gain from; step searches do not, so they keep the
/// grounder's numbering and with it their plans).
pub(super) fn search_narrowed_within(
    task: &Task,
    initial: &State,
    goal: &[FactId],
    algorithm: Algorithm,
    time_limit: Option<Duration>,
    bound: Option<u64>,
    renumber: bool,
) -> Result<Vec<OpId>, Outcome> {
    let (mut narrow, mut original) = narrowed_for_search(task, initial, goal);
    project_to_relevant(&mut narrow, &mut original);
    if renumber {
        renumber_facts(&mut narrow);
    }
    let mut search = kitchen_search(algorithm);
    search.time_limit = time_limit;
    search.cost_bound = bound;

    let r = solve(&narrow, &search);
    match r.outcome {
        Outcome::Plan { ops, .. } => Ok(ops.iter().map(|&o| original[o as usize]).collect()),
        other => Err(other),
    }
}

/// Drops the facts that no operator reads or changes and that the goal does not name,
/// and numbers the rest so that the facts with the fewest achievers get the highest ids
/// (among equals, the earlier-grounded fact the higher id). Search does not care how
/// facts are numbered, but LM-cut does: of a relaxed operator's preconditions tied at
/// the largest `h_max`, it chooses the one its exploration reaches last, the order in
/// which facts of equal cost are reached follows their numbers, and its estimate
/// depends on that choice. Numbering this way tends to make the cuts run through the
/// facts only a few actions give (what a hand holds, where a vessel is) rather than the
/// ones many actions give (a free arm, the robot's spot). On the whole-recipe tasks of
/// the bundled recipes under all-in-kitchen it saves a fifth of the instructions for
/// the poached egg, 7% for the broccoli, and costs 18% for the scrambled egg, with
/// plans of the same length. Plans are unaffected otherwise: every
/// operator keeps its place, and states map one to one. Tasks with conditional effects
/// are left as they are (their effect conditions would need renumbering too, and the
/// kitchen has none).
pub(super) fn renumber_facts(task: &mut Task) {
    use crate::pddl::task::FactKind;
    if task.operators.iter().any(|o| !o.conditional.is_empty()) {
        return;
    }
    let n = task.num_facts();
    let mut used = vec![false; n];
    let mut achievers = vec![0usize; n];
    for &g in &task.goal {
        used[g as usize] = true;
    }
    for o in &task.operators {
        for &f in o.precondition.iter().chain(&o.delete) {
            used[f as usize] = true;
        }
        for &f in &o.add {
            used[f as usize] = true;
            achievers[f as usize] += 1;
        }
    }
    // Old ids from the new id 0 upwards: most achievers first, ties latest-grounded first.
    let mut order: Vec<usize> = (0..n).rev().filter(|&f| used[f]).collect();
    order.sort_by_key(|&f| std::cmp::Reverse(achievers[f]));
    let mut new_id = vec![FactId::MAX; n];
    for (new, &old) in order.iter().enumerate() {
        new_id[old] = new as FactId;
    }
    let renumber = |facts: &mut Vec<FactId>| {
        for f in facts.iter_mut() {
            *f = new_id[*f as usize];
        }
        facts.sort_unstable();
    };
    for o in &mut task.operators {
        renumber(&mut o.precondition);
        renumber(&mut o.add);
        renumber(&mut o.delete);
    }
    renumber(&mut task.goal);
    task.initial = State::from_facts(
        order.len(),
        task.initial
            .iter()
            .map(|f| new_id[f as usize])
            .filter(|&f| f != FactId::MAX),
    );
    task.facts = order
        .iter()
        .map(|&old| {
            let mut fact = task.facts[old].clone();
            if let FactKind::Complement(of) = fact.kind {
                // A complement whose atom was dropped stands for nothing in this task.
                fact.kind = match new_id[of as usize] {
                    FactId::MAX => FactKind::Auxiliary,
                    id => FactKind::Complement(id),
                };
            }
            fact
        })
        .collect();
}

/// What operators must share for one to make another redundant: preconditions,
/// deletes, cost and whether they are auxiliary.
pub(super) type GroupKey<'a> = (&'a [FactId], &'a [FactId], u32, bool);

/// [`Task::narrowed`] for a search only: the operators that can matter from `initial`
/// to `goal`, with the original id of each, but without the names of operators and
/// facts, which search never reads (the plan is read back through the original ids).
/// Copying the names made up a good part of a short search's time.
pub(super) fn narrowed_for_search(
    task: &Task,
    initial: &State,
    goal: &[FactId],
) -> (Task, Vec<OpId>) {
    use crate::pddl::task::{Fact, Operator};
    let reachable = task.reachable_operators(initial);
    let kept = task.relevant_operators(goal, &reachable);
    let original: Vec<OpId> = (0..task.operators.len() as OpId)
        .filter(|&o| kept[o as usize])
        .collect();
    let operators = original
        .iter()
        .map(|&o| {
            let op = &task.operators[o as usize];
            Operator {
                name: String::new(),
                args: Vec::new(),
                precondition: op.precondition.clone(),
                add: op.add.clone(),
                delete: op.delete.clone(),
                conditional: op.conditional.clone(),
                cost: op.cost,
                auxiliary: op.auxiliary,
            }
        })
        .collect();
    let facts = task
        .facts
        .iter()
        .map(|f| Fact {
            predicate: String::new(),
            args: Vec::new(),
            kind: f.kind.clone(),
        })
        .collect();
    let narrow = Task {
        facts,
        operators,
        initial: initial.clone(),
        goal: goal.to_vec(),
        has_cost_metric: task.has_cost_metric,
    };
    (narrow, original)
}

/// Restricts `task` to the facts its search can observe, without losing any plan or any
/// optimal cost: a fact that is neither a precondition nor a goal never decides
/// anything, so effects on it are dropped (states that differ only there become one).
/// An operator then left without an add effect can only hurt and is dropped, and of
/// operators with the same preconditions, deletes, cost and kind, one whose adds are a
/// subset of another's is dropped (the other reaches a superset state, in which every
/// later precondition and the goal still hold; of equal ones the first stays).
/// `original` maps the kept operators back to ids of the task `task` was narrowed from.
/// Tasks with conditional effects are left as they are.
pub(super) fn project_to_relevant(task: &mut Task, original: &mut Vec<OpId>) {
    if task.operators.iter().any(|o| !o.conditional.is_empty()) {
        return;
    }
    let mut relevant = vec![false; task.num_facts()];
    for &g in &task.goal {
        relevant[g as usize] = true;
    }
    for o in &task.operators {
        for &f in &o.precondition {
            relevant[f as usize] = true;
        }
    }
    for o in &mut task.operators {
        o.add.retain(|&f| relevant[f as usize]);
        o.delete.retain(|&f| relevant[f as usize]);
        o.add.sort_unstable();
        o.add.dedup();
        o.delete.sort_unstable();
        o.delete.dedup();
    }
    // Operators grouped by what they need, delete and cost; within a group the kept
    // ones have adds of which none contains another's.
    let mut groups: HashMap<GroupKey, Vec<usize>> = HashMap::new();
    let mut keep = vec![false; task.operators.len()];
    let is_subset =
        |small: &[FactId], large: &[FactId]| small.iter().all(|f| large.binary_search(f).is_ok());
    for (i, o) in task.operators.iter().enumerate() {
        if o.add.is_empty() {
            continue;
        }
        let kept = groups
            .entry((&o.precondition, &o.delete, o.cost, o.auxiliary))
            .or_default();
        if kept
            .iter()
            .any(|&k| is_subset(&o.add, &task.operators[k].add))
        {
            continue;
        }
        kept.retain(|&k| {
            let dominated = is_subset(&task.operators[k].add, &o.add);
            if dominated {
                keep[k] = false;
            }
            !dominated
        });
        kept.push(i);
        keep[i] = true;
    }
    drop(groups);
    let mut index = 0;
    task.operators.retain(|_| {
        index += 1;
        keep[index - 1]
    });
    let mut index = 0;
    original.retain(|_| {
        index += 1;
        keep[index - 1]
    });
}

/// Breaks the symmetry of the two arms: an action that needs arm2 free and does not
/// involve arm1 is only used while arm1 is busy. With both arms free the state is the
/// same with the arms swapped, so using arm1 loses no plan and no optimal length.
pub(super) fn prefer_first_arm(task: &mut Task) {
    use crate::pddl::task::FactKind;
    let atom = |name: &str| {
        task.facts.iter().position(|f| {
            f.kind == FactKind::Atom && f.predicate == "arm-free" && f.args == [name.to_string()]
        })
    };
    let (Some(free1), Some(free2)) = (atom("arm1"), atom("arm2")) else {
        return;
    };
    let Some(busy1) = task
        .facts
        .iter()
        .position(|f| f.kind == FactKind::Complement(free1 as u32))
    else {
        return;
    };
    for o in &mut task.operators {
        let uses_arm1 = o.args.iter().any(|a| a == "arm1");
        if !uses_arm1 && o.precondition.contains(&(free2 as u32)) {
            o.precondition.push(busy1 as u32);
            o.precondition.sort_unstable();
            o.precondition.dedup();
        }
    }
}

/// Keeps only the operators that can contribute to the goal (see
/// [`Task::relevant_operators`]; no plan is lost).
pub(super) fn keep_relevant(task: &mut Task) {
    let kept = task.relevant_operators(&task.goal, &vec![true; task.operators.len()]);
    let mut index = 0;
    task.operators.retain(|_| {
        let keep = kept[index];
        index += 1;
        keep
    });
}

/// The search settings of kitchen tasks. They have one robot, whose every move
/// interferes with every action at the spots it leaves and reaches, so stubborn sets
/// prune nothing there and only cost time (8% more instructions on the bundled
/// recipes); they are left off.
pub(super) fn kitchen_search(algorithm: Algorithm) -> SearchConfig {
    let mut config = SearchConfig::new(algorithm);
    config.pruning = Pruning::None;
    config
}

pub(super) fn search(
    grounded: &Grounded,
    algorithm: Algorithm,
    time_limit: Option<Duration>,
) -> Result<Vec<OpId>, Outcome> {
    let mut task = grounded.task.task.clone();
    task.initial = grounded.initial.clone();
    let mut config = kitchen_search(algorithm);
    config.time_limit = time_limit;
    match solve(&task, &config).outcome {
        Outcome::Plan { ops, .. } => Ok(ops),
        other => Err(other),
    }
}
