//! Why a step cannot be planned: which goal literals cannot be reached from the state
//! it starts in, and which precondition no action can achieve, found from the
//! grounder's relaxed reachability (the atoms some sequence of actions could make true
//! when deletes are ignored) and the domain's action schemas.

use std::collections::BTreeSet;
use std::fmt;

use crate::pddl::ground::{GroundAtom, GroundedTask};
use crate::pddl::{Domain, Problem, explain_unreachable};

use super::compile::{Schema, read_domain};
use super::goals::{Literal, StepGoal};
use super::scene::Atom;
use super::sexpr::Sexpr;

/// One goal literal that cannot be reached, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unreachable {
    /// The literal.
    pub literal: Literal,
    /// Why no plan can make it hold.
    pub reason: String,
}

/// The explanation of a step without a plan.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Explanation {
    /// The goal literals that cannot be reached even ignoring deletes.
    pub unreachable: Vec<Unreachable>,
    /// What holds when every literal is reachable alone but the goal is not.
    pub note: Option<String>,
}

impl Explanation {
    /// An explanation that is only a note.
    pub(crate) fn conflict(note: &str) -> Explanation {
        Explanation {
            unreachable: Vec::new(),
            note: Some(note.to_string()),
        }
    }
}

impl fmt::Display for Explanation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self
            .unreachable
            .iter()
            .map(|u| format!("{} is unreachable: {}", u.literal, u.reason))
            .chain(self.note.iter().cloned())
            .collect();
        f.write_str(&parts.join("; "))
    }
}

/// A pattern atom: predicate and arguments, `?x` for unbound variables.
type Pattern = (String, Vec<String>);

struct Reach<'a> {
    task: &'a GroundedTask,
    state: &'a BTreeSet<Atom>,
    schemas: Vec<Schema>,
}

impl Reach<'_> {
    /// True when some reachable atom matches the pattern.
    fn pattern_reachable(&self, pattern: &Pattern) -> bool {
        let (predicate, args) = pattern;
        let fits = |a: &[String]| {
            a.len() == args.len()
                && a.iter()
                    .zip(args)
                    .all(|(x, p)| p.starts_with('?') || x == p)
        };
        self.task
            .reachable_atoms()
            .iter()
            .any(|g| &g.predicate == predicate && fits(&g.args))
            || self
                .state
                .iter()
                .any(|a| &a.predicate == predicate && fits(&a.args))
    }

    /// The actions that could add a pattern, each with its first precondition that no
    /// reachable atom matches (or `None` when each precondition alone is reachable).
    fn blockers(&self, pattern: &Pattern) -> Vec<(String, Option<Pattern>)> {
        let mut out = Vec::new();
        for schema in &self.schemas {
            for effect in &schema.effect {
                let Some((true, predicate, args)) = parts(effect) else {
                    continue;
                };
                if predicate != pattern.0 || args.len() != pattern.1.len() {
                    continue;
                }
                let Some(binding) = unify(&args, &pattern.1) else {
                    continue;
                };
                let blocker = schema.precondition.iter().find_map(|pre| {
                    let (positive, p, a) = parts(pre)?;
                    if !positive || p == "=" {
                        return None;
                    }
                    let bound: Vec<String> = a
                        .iter()
                        .map(|x| {
                            binding
                                .iter()
                                .find(|(v, _)| v == x)
                                .map_or_else(|| x.to_string(), |(_, o)| o.clone())
                        })
                        .collect();
                    let candidate = (p.to_string(), bound);
                    (!self.pattern_reachable(&candidate)).then_some(candidate)
                });
                out.push((schema.name.clone(), blocker));
            }
        }
        out
    }

    fn why_not(&self, pattern: &Pattern, depth: usize) -> String {
        let adders = self.blockers(pattern);
        if adders.is_empty() {
            return "no action makes it true".to_string();
        }
        let reasons: Vec<String> = adders
            .iter()
            .map(|(action, blocker)| match blocker {
                Some(b) if depth > 0 && b.0 != pattern.0 => {
                    format!(
                        "{action} needs {}, and {}",
                        show(b),
                        self.why_not(b, depth - 1)
                    )
                }
                Some(b) => format!("{action} needs {}, which no action can make true", show(b)),
                None => format!("{action} cannot have all of its preconditions at once"),
            })
            .collect();
        reasons.join("; ")
    }
}

fn show(pattern: &Pattern) -> String {
    let mut s = format!("({}", pattern.0);
    for a in &pattern.1 {
        s.push(' ');
        s.push_str(a);
    }
    s.push(')');
    s
}

fn parts(form: &Sexpr) -> Option<(bool, &str, Vec<&str>)> {
    let items = form.list()?;
    if items.first()?.atom()? == "not" {
        let (_, p, a) = parts(items.get(1)?)?;
        return Some((false, p, a));
    }
    let predicate = items.first()?.atom()?;
    Some((
        true,
        predicate,
        items[1..].iter().filter_map(Sexpr::atom).collect(),
    ))
}

/// Binds the schema's variables to the pattern's objects; `None` on a constant clash.
fn unify(schema_args: &[&str], pattern: &[String]) -> Option<Vec<(String, String)>> {
    let mut binding: Vec<(String, String)> = Vec::new();
    for (s, p) in schema_args.iter().zip(pattern) {
        if s.starts_with('?') {
            if p.starts_with('?') {
                continue;
            }
            match binding.iter().find(|(v, _)| v == s) {
                Some((_, o)) if o != p => return None,
                Some(_) => {}
                None => binding.push((s.to_string(), p.clone())),
            }
        } else if !p.starts_with('?') && s != p {
            return None;
        }
    }
    Some(binding)
}

/// Reads a pattern such as `(holding ?a broccoli)`.
fn read_pattern(text: &str) -> Option<Pattern> {
    let inner = text.trim().strip_prefix('(')?.strip_suffix(')')?;
    let mut words = inner.split_whitespace().map(str::to_string);
    let predicate = words.next()?;
    Some((predicate, words.collect()))
}

/// Explains why `step` has no plan from `state`: the front end's relaxed reachability
/// names the unreachable goal atoms and the blocked preconditions of the actions that
/// could add them; one more level says why those preconditions cannot be reached.
pub(crate) fn explain_step(
    domain: &Domain,
    problem: &Problem,
    domain_text: &str,
    task: &GroundedTask,
    step: &StepGoal,
    state: &BTreeSet<Atom>,
) -> Explanation {
    let schemas = read_domain(domain_text, "domain")
        .map(|d| d.actions)
        .unwrap_or_default();
    let reach = Reach {
        task,
        state,
        schemas,
    };
    let found = explain_unreachable(domain, problem).unwrap_or_default();
    let mut unreachable = Vec::new();
    for literal in step.literals() {
        let holds = state.contains(&literal.atom) == literal.positive;
        if holds {
            continue;
        }
        let atom = &literal.atom;
        if literal.positive {
            let Some(entry) = found
                .iter()
                .find(|u| u.goal.predicate == atom.predicate && u.goal.args == atom.args)
            else {
                continue;
            };
            let reasons: Vec<String> = if entry.achievers.is_empty() {
                vec!["no action makes it true".to_string()]
            } else {
                entry
                    .achievers
                    .iter()
                    .map(|a| {
                        if a.blocked.is_empty() {
                            return format!(
                                "{} never has all of its preconditions at once",
                                a.action
                            );
                        }
                        let deeper: Vec<String> = a
                            .blocked
                            .iter()
                            .map(|b| match read_pattern(b) {
                                Some(p) if p.0 != atom.predicate => {
                                    format!("{b} ({})", reach.why_not(&p, 0))
                                }
                                _ => b.clone(),
                            })
                            .collect();
                        format!("{} needs {}", a.action, deeper.join(" and "))
                    })
                    .collect()
            };
            unreachable.push(Unreachable {
                literal: literal.clone(),
                reason: reasons.join("; "),
            });
        } else {
            let ground = GroundAtom {
                predicate: atom.predicate.clone(),
                args: atom.args.clone(),
            };
            let deletable = task.fact_of(&ground).is_some_and(|f| {
                task.task.operators.iter().any(|o| {
                    o.delete.contains(&f) || o.conditional.iter().any(|c| c.delete.contains(&f))
                })
            });
            if !deletable {
                unreachable.push(Unreachable {
                    literal: literal.clone(),
                    reason: "it holds now and no action from this state makes it false".into(),
                });
            }
        }
    }
    let note = unreachable.is_empty().then(|| {
        "each goal literal can be reached on its own, but no plan reaches them all together"
            .to_string()
    });
    Explanation { unreachable, note }
}
