//! Plans in the IPC format: one `(action arg ...)` per line, lower case, then a
//! `; cost = N (unit cost)` or `; cost = N (general cost)` line.

use std::fmt;

use super::syntax::reader::{self, SExpr};
use super::syntax::{Diagnostics, SourceFile};
use super::task::{OpId, Operator, Task};

/// One step of a plan: an action name and its object arguments, lower case.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlanStep {
    pub action: String,
    pub args: Vec<String>,
    /// 1-based line of the step in the plan file (0 for steps not read from a file).
    pub line: usize,
}

impl PlanStep {
    /// A step from an action name and arguments (lower-cased).
    pub fn new(action: &str, args: &[&str]) -> Self {
        PlanStep {
            action: action.to_lowercase(),
            args: args.iter().map(|a| a.to_lowercase()).collect(),
            line: 0,
        }
    }

    /// The step that applies a ground operator.
    pub fn from_operator(op: &Operator) -> Self {
        PlanStep {
            action: op.name.clone(),
            args: op.args.clone(),
            line: 0,
        }
    }
}

impl fmt::Display for PlanStep {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.action)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        write!(f, ")")
    }
}

/// The printable steps of a plan over a task; auxiliary operators are left out.
pub fn steps_of(task: &Task, plan: &[OpId]) -> Vec<PlanStep> {
    plan.iter()
        .filter_map(|&op| task.operators.get(op as usize))
        .filter(|op| !op.auxiliary)
        .map(PlanStep::from_operator)
        .collect()
}

/// The plan text in IPC format, ending with the cost line.
pub fn format_plan(steps: &[PlanStep], cost: u64, general_cost: bool) -> String {
    let mut text = String::new();
    for step in steps {
        text.push_str(&step.to_string());
        text.push('\n');
    }
    let kind = if general_cost {
        "general cost"
    } else {
        "unit cost"
    };
    text.push_str(&format!("; cost = {cost} ({kind})\n"));
    text
}

fn is_step_number(text: &str) -> bool {
    text.strip_suffix(':')
        .is_some_and(|n| !n.is_empty() && n.chars().all(|c| c.is_ascii_digit() || c == '.'))
}

/// Reads a plan file: `(action arg ...)` per step, `;` comments; a leading `N:` step
/// number and a trailing `[duration]` are accepted and ignored.
pub fn parse_plan(text: &str, file: &str) -> Result<Vec<PlanStep>, Diagnostics> {
    let src = SourceFile::new(text, file);
    let tree = reader::read(&src)?;
    let mut steps = Vec::new();
    for item in &tree {
        match item {
            SExpr::Symbol(s) if is_step_number(&s.text) => {}
            SExpr::Symbol(s) if s.text.starts_with('[') && s.text.ends_with(']') => {}
            SExpr::Symbol(s) => {
                return Err(src
                    .error(
                        s.span,
                        format!("expected `(` opening a plan step, found `{}`", s.text),
                    )
                    .into());
            }
            SExpr::List(list) => {
                let mut words = Vec::new();
                for part in &list.items {
                    match part {
                        SExpr::Symbol(s) if !s.lower.starts_with('?') => {
                            words.push(s.lower.clone())
                        }
                        other => {
                            let what = if words.is_empty() {
                                "an action name"
                            } else {
                                "an object name"
                            };
                            return Err(src
                                .error(
                                    other.head_span(),
                                    format!("expected {what}, found {}", other.describe()),
                                )
                                .into());
                        }
                    }
                }
                let Some((action, args)) = words.split_first() else {
                    return Err(src
                        .error(list.close, "expected an action name, found `)`")
                        .into());
                };
                let (line, _) = src.line_column(list.open.start);
                steps.push(PlanStep {
                    action: action.clone(),
                    args: args.to_vec(),
                    line,
                });
            }
        }
    }
    Ok(steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_steps_with_comments_numbers_and_case() {
        let text = "; a plan\n(Pick B1 rooma left)\n0: (move rooma roomb) [1]\n\n(drop b1 roomb left)\n; cost = 3 (unit cost)\n";
        let steps = parse_plan(text, "plan").unwrap();
        assert_eq!(steps.len(), 3);
        assert_eq!(
            steps[0],
            PlanStep {
                action: "pick".into(),
                args: vec!["b1".into(), "rooma".into(), "left".into()],
                line: 2
            }
        );
        assert_eq!(steps[1].line, 3);
        assert_eq!(steps[2].to_string(), "(drop b1 roomb left)");
    }

    #[test]
    fn bad_steps_are_located() {
        let err = parse_plan("(move a b)\n(move (a) b)\n", "plan.txt").unwrap_err();
        assert_eq!(
            err.first_headline(),
            "plan.txt:2:7: error: expected an object name, found `(`"
        );
        let err = parse_plan("move a b\n", "plan.txt").unwrap_err();
        assert_eq!(
            err.first_headline(),
            "plan.txt:1:1: error: expected `(` opening a plan step, found `move`"
        );
        let err = parse_plan("()", "plan.txt").unwrap_err();
        assert_eq!(
            err.first_headline(),
            "plan.txt:1:2: error: expected an action name, found `)`"
        );
    }

    #[test]
    fn formats_ipc_plans_that_read_back() {
        let steps = vec![
            PlanStep::new("Move", &["A", "b"]),
            PlanStep::new("stop", &[]),
        ];
        let text = format_plan(&steps, 2, false);
        assert_eq!(text, "(move a b)\n(stop)\n; cost = 2 (unit cost)\n");
        assert_eq!(format_plan(&[], 0, true), "; cost = 0 (general cost)\n");
        let back: Vec<String> = parse_plan(&text, "p")
            .unwrap()
            .iter()
            .map(ToString::to_string)
            .collect();
        assert_eq!(back, ["(move a b)", "(stop)"]);
    }
}
