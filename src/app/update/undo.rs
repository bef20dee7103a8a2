//! Undo and redo of the operator's edits: the sequence, the world shown and the labels of
//! the open recording.

use std::collections::BTreeSet;

use super::*;

/// The most edits kept to undo.
const MAX_UNDO: usize = 100;

/// What one edit changed, kept as the value before it: undoing puts it back and keeps
/// the value it replaces for redo.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Edit {
    Sequence {
        what: String,
        steps: Vec<SequenceStep>,
        selected: usize,
    },
    World {
        what: String,
        facts: BTreeSet<String>,
        before: BTreeSet<String>,
        edited: bool,
    },
    /// The label of `state` on `recording`: `at` is its time, none when it had none.
    Label {
        what: String,
        recording: String,
        state: String,
        at: Option<f64>,
    },
}

impl Edit {
    fn what(&self) -> &str {
        match self {
            Edit::Sequence { what, .. } | Edit::World { what, .. } | Edit::Label { what, .. } => {
                what
            }
        }
    }
}

/// The edits that can be undone, newest last, and those undone that can be redone.
#[derive(Debug, Clone, Default)]
pub(super) struct History {
    undo: Vec<Edit>,
    redo: Vec<Edit>,
}

impl History {
    fn push(&mut self, edit: Edit) {
        if self.undo.len() == MAX_UNDO {
            self.undo.remove(0);
        }
        self.undo.push(edit);
        self.redo.clear();
    }

    /// Forgets the edits of the world: once the robot or a plan changed it, putting an
    /// old edit back would show a kitchen that is not there.
    pub(super) fn forget_world(&mut self) {
        self.undo.retain(|e| !matches!(e, Edit::World { .. }));
        self.redo.retain(|e| !matches!(e, Edit::World { .. }));
    }

    /// Forgets the label edits of recordings other than `open`.
    pub(super) fn forget_labels_except(&mut self, open: &str) {
        let other = |e: &Edit| matches!(e, Edit::Label { recording, .. } if recording != open);
        self.undo.retain(|e| !other(e));
        self.redo.retain(|e| !other(e));
    }
}

impl App {
    /// Remembers the sequence as it is, before an edit described by `what`.
    pub(super) fn remember_sequence(&mut self, what: impl Into<String>) {
        self.history.push(Edit::Sequence {
            what: what.into(),
            steps: self.state.sequence.clone(),
            selected: self.state.selected_step,
        });
    }

    /// Remembers the world shown as it is, before an edit described by `what`.
    pub(super) fn remember_world(&mut self, what: impl Into<String>) {
        let world = &self.state.world;
        self.history.push(Edit::World {
            what: what.into(),
            facts: world.facts.clone(),
            before: world.before.clone(),
            edited: world.edited,
        });
    }

    /// Remembers the label of `state` on the open recording, before an edit.
    pub(super) fn remember_label(&mut self, state: &str, what: impl Into<String>) {
        let Some(view) = &self.state.labelling else {
            return;
        };
        let at = view.labels.iter().find(|l| l.state == state).map(|l| l.at);
        let recording = view.recording.clone();
        self.history.push(Edit::Label {
            what: what.into(),
            recording,
            state: state.to_string(),
            at,
        });
    }

    pub(super) fn undo(&mut self, out: &mut Vec<Effect>) {
        let Some(edit) = self.history.undo.pop() else {
            return self.warn("nothing to undo");
        };
        let what = edit.what().to_string();
        match self.swap_in(edit, out) {
            Ok(inverse) => {
                self.history.redo.push(inverse);
                self.say(format!("undone: {what}"));
            }
            Err((edit, why)) => {
                self.history.undo.push(edit);
                self.warn(format!("cannot undo {what}: {why}"));
            }
        }
    }

    pub(super) fn redo(&mut self, out: &mut Vec<Effect>) {
        let Some(edit) = self.history.redo.pop() else {
            return self.warn("nothing to redo");
        };
        let what = edit.what().to_string();
        match self.swap_in(edit, out) {
            Ok(inverse) => {
                self.history.undo.push(inverse);
                self.say(format!("redone: {what}"));
            }
            Err((edit, why)) => {
                self.history.redo.push(edit);
                self.warn(format!("cannot redo {what}: {why}"));
            }
        }
    }

    /// Puts the edit's value in place and returns the value it replaced, as an edit of
    /// the same kind; or gives the edit back with why it cannot be applied now.
    fn swap_in(&mut self, edit: Edit, out: &mut Vec<Effect>) -> Result<Edit, (Edit, String)> {
        match edit {
            Edit::Sequence {
                what,
                steps,
                selected,
            } => {
                let current = std::mem::replace(&mut self.state.sequence, steps);
                let current_selected = std::mem::replace(&mut self.state.selected_step, selected);
                self.sequence_edited();
                Ok(Edit::Sequence {
                    what,
                    steps: current,
                    selected: current_selected,
                })
            }
            Edit::World {
                what,
                facts,
                before,
                edited,
            } => {
                if self.state.robot.moving {
                    let edit = Edit::World {
                        what,
                        facts,
                        before,
                        edited,
                    };
                    return Err((edit, "an action is running".into()));
                }
                let world = &mut self.state.world;
                let inverse = Edit::World {
                    what,
                    facts: std::mem::replace(&mut world.facts, facts),
                    before: std::mem::replace(&mut world.before, before),
                    edited: std::mem::replace(&mut world.edited, edited),
                };
                self.sequence_edited();
                Ok(inverse)
            }
            Edit::Label {
                what,
                recording,
                state,
                at,
            } => {
                let open = self
                    .state
                    .labelling
                    .as_mut()
                    .filter(|v| v.recording == recording);
                let Some(view) = open else {
                    let why = format!("the label is on {recording}, which is not open");
                    let edit = Edit::Label {
                        what,
                        recording,
                        state,
                        at,
                    };
                    return Err((edit, why));
                };
                let current = view.set_label(&state, at);
                out.push(Effect::WriteLabel {
                    state: state.clone(),
                    at: at.or(current).unwrap_or_default(),
                    present: at.is_some(),
                });
                Ok(Edit::Label {
                    what,
                    recording,
                    state,
                    at: current,
                })
            }
        }
    }
}
