//! Derived predicates on the lifted level: the strata of a domain's `:derived` rules.
//!
//! A derived atom holds exactly when some rule derives it from the state's basic atoms
//! (closed world: what no rule derives is false). With negation in rule bodies that
//! meaning is only well defined when the rules can be stratified: a rule may use a
//! derived predicate of its own stratum positively, but a negated one only from a
//! lower stratum, so that each stratum's fixpoint is computed on final lower ones. The
//! grounder and the validator both evaluate rules in the order given here.

use std::collections::HashMap;

use super::syntax::{Condition, Domain, Span};

/// The strata of a domain's rules, lowest first.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub(crate) struct Strata {
    /// Stratum of every derived predicate (by lower-case name).
    pub of_predicate: HashMap<String, u32>,
    /// Indices into `domain.derived` of the rules of each stratum, in source order.
    pub rules: Vec<Vec<usize>>,
}

/// The rules cannot be stratified: a derived predicate depends on its own negation.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{location}: error: the derived predicates cannot be stratified: `{head}` is derived from the negation of `{negated}`, which itself depends on `{head}`"
)]
pub struct NotStratifiable {
    /// `file:line:column` of the negated occurrence.
    pub location: String,
    pub head: String,
    pub negated: String,
}

/// One occurrence of a derived predicate in a rule body: name, polarity and place.
struct Use<'a> {
    predicate: &'a str,
    positive: bool,
    span: Span,
}

fn derived_uses<'a>(domain: &Domain, c: &'a Condition, positive: bool, out: &mut Vec<Use<'a>>) {
    match c {
        Condition::Atom(a) => {
            if domain.is_derived(&a.predicate.text) {
                out.push(Use {
                    predicate: &a.predicate.text,
                    positive,
                    span: a.predicate.span,
                });
            }
        }
        Condition::Equal(..) => {}
        Condition::Not(inner, _) => derived_uses(domain, inner, !positive, out),
        Condition::And(parts, _) | Condition::Or(parts, _) => {
            for p in parts {
                derived_uses(domain, p, positive, out);
            }
        }
        Condition::Imply(a, b, _) => {
            derived_uses(domain, a, !positive, out);
            derived_uses(domain, b, positive, out);
        }
        Condition::Exists(_, body, _) | Condition::Forall(_, body, _) => {
            derived_uses(domain, body, positive, out);
        }
    }
}

/// Stratifies the rules of `domain` (which the checker has accepted), or says which
/// negated occurrence makes that impossible.
pub(crate) fn stratify(domain: &Domain) -> Result<Strata, NotStratifiable> {
    let uses: Vec<Vec<Use>> = domain
        .derived
        .iter()
        .map(|rule| {
            let mut out = Vec::new();
            derived_uses(domain, &rule.condition, true, &mut out);
            out
        })
        .collect();
    let mut stratum: HashMap<String, u32> = domain
        .derived
        .iter()
        .map(|r| (r.head.name.text.clone(), 0))
        .collect();
    let bound = stratum.len() as u32;
    // Raise heads until every positive use is at most, and every negative use strictly
    // below, the head's stratum. Without a negative cycle no stratum exceeds the number
    // of derived predicates; passing that bound proves a cycle.
    let mut changed = true;
    while changed {
        changed = false;
        for (rule, rule_uses) in domain.derived.iter().zip(&uses) {
            let head = &rule.head.name.text;
            for u in rule_uses {
                let needed = stratum[u.predicate] + u32::from(!u.positive);
                if stratum[head] < needed {
                    if needed > bound {
                        return Err(negative_cycle(domain, &uses));
                    }
                    stratum.insert(head.clone(), needed);
                    changed = true;
                }
            }
        }
    }
    let mut levels: Vec<u32> = stratum.values().copied().collect();
    levels.sort_unstable();
    levels.dedup();
    let dense = |s: u32| levels.binary_search(&s).unwrap_or(0) as u32;
    let of_predicate: HashMap<String, u32> =
        stratum.into_iter().map(|(p, s)| (p, dense(s))).collect();
    let mut rules = vec![Vec::new(); levels.len()];
    for (i, rule) in domain.derived.iter().enumerate() {
        rules[of_predicate[&rule.head.name.text] as usize].push(i);
    }
    Ok(Strata {
        of_predicate,
        rules,
    })
}

/// The first negated use (in source order) of a predicate that depends on the head of
/// its own rule.
fn negative_cycle(domain: &Domain, uses: &[Vec<Use>]) -> NotStratifiable {
    let depends_on = |from: &str, to: &str| {
        let mut seen = vec![from];
        let mut stack = vec![from];
        while let Some(p) = stack.pop() {
            for (rule, rule_uses) in domain.derived.iter().zip(uses) {
                if rule.head.name.text != p {
                    continue;
                }
                for u in rule_uses {
                    if u.predicate == to {
                        return true;
                    }
                    if !seen.contains(&u.predicate) {
                        seen.push(u.predicate);
                        stack.push(u.predicate);
                    }
                }
            }
        }
        false
    };
    let location = |span: Span| {
        let (line, column) = domain.source.line_column(span.start);
        format!("{}:{line}:{column}", domain.source.name())
    };
    for (rule, rule_uses) in domain.derived.iter().zip(uses) {
        let head = &rule.head.name.text;
        for u in rule_uses.iter().filter(|u| !u.positive) {
            if u.predicate == head || depends_on(u.predicate, head) {
                return NotStratifiable {
                    location: location(u.span),
                    head: head.clone(),
                    negated: u.predicate.to_string(),
                };
            }
        }
    }
    // Unreachable for a real cycle; the rule list start is the best place otherwise.
    let first = &domain.derived[0];
    NotStratifiable {
        location: location(first.span),
        head: first.head.name.text.clone(),
        negated: first.head.name.text.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::syntax::parse_domain;

    fn domain(rules: &str) -> Domain {
        let text = format!(
            "(define (domain d) (:requirements :derived-predicates)
  (:predicates (edge ?x ?y) (path ?x ?y) (cut ?x ?y) (lonely ?x) (odd ?x) (even ?x))
{rules}
  (:action noop :parameters () :precondition () :effect (and)))"
        );
        parse_domain(&text, "d.pddl").expect("test domain parses")
    }

    #[test]
    fn recursion_shares_a_stratum_and_negation_goes_above() {
        let d = domain(
            "  (:derived (lonely ?x) (not (exists (?y) (path ?x ?y))))
  (:derived (path ?x ?y) (or (edge ?x ?y) (exists (?z) (and (edge ?x ?z) (path ?z ?y)))))
  (:derived (cut ?x ?y) (and (edge ?x ?y) (not (lonely ?y))))",
        );
        let strata = stratify(&d).expect("stratifiable");
        assert_eq!(strata.of_predicate["path"], 0);
        assert_eq!(strata.of_predicate["lonely"], 1);
        assert_eq!(strata.of_predicate["cut"], 2);
        assert_eq!(strata.rules, vec![vec![1], vec![0], vec![2]]);
    }

    #[test]
    fn a_predicate_through_its_own_negation_is_refused_at_the_negation() {
        let d = domain(
            "  (:derived (even ?x) (not (odd ?x)))
  (:derived (odd ?x) (imply (edge ?x ?x) (even ?x)))",
        );
        let err = stratify(&d).expect_err("odd and even negate each other");
        assert_eq!(err.location, "d.pddl:3:29");
        assert_eq!((err.head.as_str(), err.negated.as_str()), ("even", "odd"));
        assert!(
            err.to_string()
                .starts_with("d.pddl:3:29: error: the derived predicates cannot be stratified")
        );
    }
}
