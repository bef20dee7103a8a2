//! The kitchen's symbolic world: the set of true atoms, advanced by the PDDL effects of
//! each completed action. The executor keeps the world the console believes with it,
//! and the simulator the world it simulates, so the two agree by construction.

use std::collections::{BTreeSet, HashMap};
use std::sync::Arc;

use crate::pddl::task::{FactId, FactKind, Task};
use crate::robot::GroundAction;

/// The true ground atoms, printed as `(predicate arg ...)`.
pub(crate) type AtomSet = BTreeSet<String>;

/// Why an action cannot change the world.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WorldError {
    /// The kitchen has no such action (name or arguments unknown to its task).
    #[error("{action} is not an action of this kitchen")]
    UnknownAction { action: GroundAction },
    /// A precondition is false in the world as it is.
    #[error("{action} cannot be carried out: {fact} does not hold")]
    Unmet { action: GroundAction, fact: String },
}

/// How actions change the world: checks an action's preconditions and applies its
/// effects to a set of atoms.
pub trait ActionModel: Send {
    /// Applies `action` to `atoms`, or says why the robot could not carry it out.
    fn apply(&self, action: &GroundAction, atoms: &mut AtomSet) -> Result<(), WorldError>;
}

/// The action model of a grounded planning task: an action is the task operator with
/// the same name and arguments.
#[derive(Clone)]
pub struct TaskModel {
    task: Arc<Task>,
    names: Vec<String>,
    operators: HashMap<(String, Vec<String>), usize>,
}

impl TaskModel {
    /// The model of `task`'s operators.
    pub fn new(task: Arc<Task>) -> Self {
        let names = task
            .facts
            .iter()
            .map(|fact| {
                let mut plain = fact.clone();
                plain.kind = FactKind::Atom;
                plain.to_string()
            })
            .collect();
        let operators = task
            .operators
            .iter()
            .enumerate()
            .filter(|(_, op)| !op.auxiliary)
            .map(|(i, op)| ((op.name.clone(), op.args.clone()), i))
            .collect();
        TaskModel {
            task,
            names,
            operators,
        }
    }

    /// The atoms of the task's initial state.
    pub fn initial_atoms(&self) -> AtomSet {
        self.task
            .atoms_of(&self.task.initial)
            .map(|fact| fact.to_string())
            .collect()
    }

    fn holds(&self, fact: FactId, atoms: &AtomSet) -> bool {
        match &self.task.facts[fact as usize].kind {
            FactKind::Atom => atoms.contains(&self.names[fact as usize]),
            FactKind::Complement(of) => !atoms.contains(&self.names[*of as usize]),
            FactKind::Auxiliary => true,
        }
    }

    fn change(&self, facts: &[FactId], atoms: &mut AtomSet, add: bool) {
        for &f in facts {
            if self.task.facts[f as usize].kind != FactKind::Atom {
                continue;
            }
            let name = &self.names[f as usize];
            if add {
                atoms.insert(name.clone());
            } else {
                atoms.remove(name);
            }
        }
    }
}

impl ActionModel for TaskModel {
    fn apply(&self, action: &GroundAction, atoms: &mut AtomSet) -> Result<(), WorldError> {
        let key = (action.name.clone(), action.args.clone());
        let Some(&index) = self.operators.get(&key) else {
            return Err(WorldError::UnknownAction {
                action: action.clone(),
            });
        };
        let op = &self.task.operators[index];
        if let Some(&missing) = op.precondition.iter().find(|&&f| !self.holds(f, atoms)) {
            return Err(WorldError::Unmet {
                action: action.clone(),
                fact: self.task.facts[missing as usize].to_string(),
            });
        }
        let fired: Vec<_> = op
            .conditional
            .iter()
            .filter(|e| e.condition.iter().all(|&f| self.holds(f, atoms)))
            .collect();
        self.change(&op.delete, atoms, false);
        for effect in &fired {
            self.change(&effect.delete, atoms, false);
        }
        self.change(&op.add, atoms, true);
        for effect in &fired {
            self.change(&effect.add, atoms, true);
        }
        Ok(())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::pddl::task::{Fact, Operator, State};

    /// An operator for [`task_from`]: name, args, preconditions, adds, deletes.
    pub(crate) type OpSpec<'a> = (
        &'a str,
        &'a [&'a str],
        &'a [&'a str],
        &'a [&'a str],
        &'a [&'a str],
    );

    /// A tiny grounded task built from atom strings, for tests: each operator is
    /// (name, args, preconditions, adds, deletes); a precondition `!x` needs x false.
    pub(crate) fn task_from(atoms: &[&str], initial: &[&str], ops: &[OpSpec]) -> Task {
        let mut facts: Vec<Fact> = atoms
            .iter()
            .map(|a| {
                let atom = crate::pddl::ground::GroundAtom::parse(a).unwrap();
                Fact {
                    predicate: atom.predicate,
                    args: atom.args,
                    kind: FactKind::Atom,
                }
            })
            .collect();
        let n = facts.len();
        for i in 0..n {
            let mut c = facts[i].clone();
            c.kind = FactKind::Complement(i as FactId);
            facts.push(c);
        }
        let id = |a: &str| atoms.iter().position(|x| *x == a).unwrap() as FactId;
        let pre = |a: &&str| match a.strip_prefix('!') {
            Some(rest) => id(rest) + n as FactId,
            None => id(a),
        };
        let operators = ops
            .iter()
            .map(|(name, args, p, add, del)| Operator {
                name: name.to_string(),
                args: args.iter().map(|s| s.to_string()).collect(),
                precondition: p.iter().map(pre).collect(),
                add: add.iter().map(|a| id(a)).collect(),
                delete: del.iter().map(|a| id(a)).collect(),
                conditional: vec![],
                cost: 1,
                auxiliary: false,
            })
            .collect();
        let initial = State::from_facts(facts.len(), initial.iter().map(|a| id(a)));
        Task {
            facts,
            operators,
            initial,
            goal: vec![],
            has_cost_metric: false,
        }
    }

    #[test]
    fn applies_effects_and_refuses_unmet_preconditions() {
        let task = task_from(
            &["(tap-open)", "(robot-at sink)"],
            &["(robot-at sink)"],
            &[
                (
                    "open-tap",
                    &["arm1"],
                    &["(robot-at sink)", "!(tap-open)"],
                    &["(tap-open)"],
                    &[],
                ),
                (
                    "close-tap",
                    &["arm1"],
                    &["(tap-open)"],
                    &[],
                    &["(tap-open)"],
                ),
            ],
        );
        let model = TaskModel::new(Arc::new(task));
        let mut atoms = model.initial_atoms();
        let open = GroundAction::new("open-tap", &["arm1"]);
        model.apply(&open, &mut atoms).unwrap();
        assert!(atoms.contains("(tap-open)"));
        let err = model.apply(&open, &mut atoms).unwrap_err();
        assert!(
            matches!(&err, WorldError::Unmet { fact, .. } if fact == "(not (tap-open))"),
            "{err}"
        );
        assert!(err.to_string().contains("does not hold"), "{err}");
        let fly = GroundAction::new("fly", &["arm1"]);
        let unknown = model.apply(&fly, &mut atoms).unwrap_err();
        assert_eq!(unknown, WorldError::UnknownAction { action: fly });
        assert!(unknown.to_string().contains("not an action"), "{unknown}");
        model
            .apply(&GroundAction::new("close-tap", &["arm1"]), &mut atoms)
            .unwrap();
        assert!(!atoms.contains("(tap-open)"));
    }
}
