//! The labelling screen: playing a recording and marking its changes.

use super::*;

impl App {
    pub(super) fn tick(&mut self, out: &mut Vec<Effect>) {
        let Some(view) = &mut self.state.labelling else {
            return;
        };
        if !view.playing {
            return;
        }
        let step = view.frame_step() * view.speed.max(0.0);
        let next = (view.cursor + step).min(view.duration);
        if next >= view.duration {
            view.playing = false;
        }
        if next != view.cursor {
            view.cursor = next;
            out.push(Effect::LoadFrame { at: next });
        }
    }

    pub(super) fn labelling(&mut self, command: Command, out: &mut Vec<Effect>) {
        let Some(view) = &mut self.state.labelling else {
            self.warn("no recording is open: open-labelling first");
            return;
        };
        let before = view.cursor;
        match command {
            Command::PlayPause => view.playing = !view.playing,
            Command::FrameNext => view.cursor += view.frame_step(),
            Command::FramePrev => view.cursor -= view.frame_step(),
            Command::Jump(seconds) => view.cursor += seconds,
            Command::Faster => view.speed = (view.speed * 2.0).min(16.0),
            Command::Slower => view.speed = (view.speed / 2.0).max(0.125),
            Command::Seek(Some(t)) => view.cursor = t,
            Command::Seek(None) => {
                self.state.overlay = Overlay::Prompt {
                    purpose: PromptPurpose::Seek,
                    input: LineInput::default(),
                };
                return;
            }
            Command::NextLabelState if !view.states.is_empty() => {
                view.current_state = (view.current_state + 1) % view.states.len();
            }
            Command::ToggleLabel => {
                let Some(state) = view.state().map(str::to_string) else {
                    self.warn("this recording has no state to label");
                    return;
                };
                let cursor = view.cursor;
                let tolerance = view.frame_step() / 2.0 + 1e-9;
                let existing = view.labels.iter().find(|l| l.state == state).map(|l| l.at);
                match existing {
                    Some(at) if (at - cursor).abs() <= tolerance => {
                        self.remember_label(&state, format!("removal of the {state} label"));
                        if let Some(view) = &mut self.state.labelling {
                            view.labels.retain(|l| l.state != state);
                        }
                        out.push(Effect::WriteLabel {
                            state,
                            at,
                            present: false,
                        });
                    }
                    // One change per state and recording: moving the mark elsewhere
                    // replaces a label someone made, so it is asked first.
                    Some(from) => {
                        self.state.overlay = Overlay::Confirm(Question::MoveLabel {
                            state,
                            from,
                            to: cursor,
                        });
                    }
                    None => self.place_label(&state, cursor, out),
                }
                return;
            }
            _ => {}
        }
        view.cursor = view.cursor.clamp(0.0, view.duration.max(0.0));
        if view.cursor != before {
            out.push(Effect::LoadFrame { at: view.cursor });
        }
    }
}

impl App {
    /// Labels the change of `state` at `at` seconds of the open recording, replacing
    /// the label it had.
    pub(super) fn place_label(&mut self, state: &str, at: f64, out: &mut Vec<Effect>) {
        if self.state.labelling.is_none() {
            return self.warn("no recording is open");
        }
        self.remember_label(state, format!("the {state} label at {at:.2} s"));
        if let Some(view) = &mut self.state.labelling {
            view.set_label(state, Some(at));
        }
        out.push(Effect::WriteLabel {
            state: state.to_string(),
            at,
            present: true,
        });
    }
}

/// The labelling view a fresh recording opens with.
pub fn new_labelling_view(
    recording: &str,
    duration: f64,
    fps: f64,
    states: Vec<String>,
) -> LabellingView {
    LabellingView {
        recording: recording.to_string(),
        duration,
        fps,
        speed: 1.0,
        states,
        ..LabellingView::default()
    }
}
