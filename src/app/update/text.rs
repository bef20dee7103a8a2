//! Typing into the palette and the prompts.

use super::*;

impl App {
    pub(super) fn text(&mut self, edit: TextEdit, out: &mut Vec<Effect>) {
        let overlay = std::mem::take(&mut self.state.overlay);
        match overlay {
            Overlay::Palette(mut input) => match edit {
                TextEdit::Cancel => {}
                TextEdit::Submit => {
                    let text = input.text.trim().to_string();
                    if !text.is_empty() {
                        match text.parse::<Command>() {
                            Ok(command) => {
                                self.record(out, "command", json!(command.to_string()));
                                self.command(command, out);
                            }
                            Err(err) => self.warn(err.to_string()),
                        }
                    }
                }
                TextEdit::Complete => {
                    let word = input.text.trim_start();
                    if !word.contains(' ') {
                        let matches = crate::app::command::complete(word);
                        if let Some(first) = matches.first() {
                            let common = common_prefix(matches.iter().map(|s| s.name));
                            let completed = if matches.len() == 1 {
                                format!("{} ", first.name)
                            } else if common.len() > word.len() {
                                common
                            } else {
                                first.name.to_string()
                            };
                            input = LineInput::with_text(&completed);
                        }
                    }
                    self.state.overlay = Overlay::Palette(input);
                }
                edit => {
                    input.edit(&edit);
                    self.state.overlay = Overlay::Palette(input);
                }
            },
            Overlay::Prompt { purpose, mut input } => match edit {
                TextEdit::Cancel => {}
                TextEdit::Submit => {
                    let text = input.text.trim().to_string();
                    let command = match purpose {
                        PromptPurpose::EditStep => Command::EditStep(Some(text)),
                        PromptPurpose::InsertStep => Command::InsertStep(Some(text)),
                        PromptPurpose::InsertStepBefore => Command::InsertStepBefore(Some(text)),
                        PromptPurpose::ToggleFact => Command::ToggleFact(Some(text)),
                        PromptPurpose::MoveObject => Command::MoveObject(Some(text)),
                        PromptPurpose::Seek => match text.parse::<f64>() {
                            Ok(t) => Command::Seek(Some(t)),
                            Err(_) => return self.warn(format!("`{text}` is not a time")),
                        },
                    };
                    self.record(out, "command", json!(command.to_string()));
                    self.command(command, out);
                }
                edit => {
                    input.edit(&edit);
                    self.state.overlay = Overlay::Prompt { purpose, input };
                }
            },
            other => self.state.overlay = other,
        }
    }
}

fn common_prefix<'a>(mut names: impl Iterator<Item = &'a str>) -> String {
    let Some(first) = names.next() else {
        return String::new();
    };
    let mut prefix = first.to_string();
    for name in names {
        while !name.starts_with(&prefix) {
            prefix.pop();
        }
    }
    prefix
}
