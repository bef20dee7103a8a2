//! The one action language: every key binding, palette entry, help line and headless
//! script line is a [`Command`]. A command's text form is `name [argument]`, with a
//! kebab-case name; the same text is what serde reads and writes.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// A pane of the main screen that can take the focus.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, Default,
)]
#[serde(rename_all = "kebab-case")]
pub enum Pane {
    Recipe,
    Conversion,
    #[default]
    Plan,
    World,
    Recognition,
    Log,
}

impl Pane {
    /// The panes in focus order (the log only when shown).
    pub(crate) const ORDER: [Pane; 6] = [
        Pane::Recipe,
        Pane::Conversion,
        Pane::Plan,
        Pane::World,
        Pane::Recognition,
        Pane::Log,
    ];

    /// The pane's kebab-case name, as commands and scripts write it.
    pub fn name(self) -> &'static str {
        match self {
            Pane::Recipe => "recipe",
            Pane::Conversion => "conversion",
            Pane::Plan => "plan",
            Pane::World => "world",
            Pane::Recognition => "recognition",
            Pane::Log => "log",
        }
    }

    /// The title drawn on the pane's border.
    pub fn title(self) -> &'static str {
        match self {
            Pane::Recipe => "Recipe",
            Pane::Conversion => "Conversion",
            Pane::Plan => "Plan",
            Pane::World => "World state",
            Pane::Recognition => "Recognition",
            Pane::Log => "Log",
        }
    }
}

impl FromStr for Pane {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        Pane::ORDER
            .into_iter()
            .find(|pane| pane.name() == text)
            .ok_or_else(|| {
                format!("unknown pane `{text}` (recipe, conversion, plan, world, recognition, log)")
            })
    }
}

/// How the recipe is planned: one step at a time (the paper's method) or as one task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PlanMode {
    #[default]
    Stepwise,
    Whole,
}

impl PlanMode {
    /// The mode's name as the CLI and scripts write it.
    pub fn name(self) -> &'static str {
        match self {
            PlanMode::Stepwise => "stepwise",
            PlanMode::Whole => "whole",
        }
    }

    /// The other mode.
    pub(crate) fn toggled(self) -> PlanMode {
        match self {
            PlanMode::Stepwise => PlanMode::Whole,
            PlanMode::Whole => PlanMode::Stepwise,
        }
    }
}

impl FromStr for PlanMode {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        match text {
            "stepwise" | "step-by-step" => Ok(PlanMode::Stepwise),
            "whole" | "whole-recipe" => Ok(PlanMode::Whole),
            _ => Err(format!("unknown planning mode `{text}` (stepwise, whole)")),
        }
    }
}

/// What a command's argument is, for the palette's hints and for parsing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArgKind {
    /// No argument.
    None,
    /// An argument that may be left out (the console then asks for it).
    Optional(&'static str),
    /// An argument that must be given.
    Required(&'static str),
}

/// The name, argument and one-line description of a command.
#[derive(Debug, Clone, Copy)]
pub struct CommandSpec {
    pub name: &'static str,
    pub arg: ArgKind,
    pub doc: &'static str,
}

macro_rules! commands {
    ($(
        $(#[doc = $doc:literal])+
        $variant:ident $(( $ty:ty ))? = $name:literal $argkind:expr
    ),* $(,)?) => {
        /// A named operator command.
        #[derive(Debug, Clone, PartialEq)]
        pub enum Command {
            $( $(#[doc = $doc])+ $variant $(($ty))?, )*
        }

        /// Every command, in the order the palette and the help list them.
        pub(crate) const COMMANDS: &[CommandSpec] = &[
            $( CommandSpec { name: $name, arg: $argkind, doc: concat!($($doc),+).trim_ascii() }, )*
        ];

        impl Command {
            /// The command's kebab-case name.
            pub fn name(&self) -> &'static str {
                #[allow(unused_variables)]
                match self {
                    $( commands!(@pat $variant $(($ty))?) => $name, )*
                }
            }
        }
    };
    (@pat $variant:ident ($ty:ty)) => { Command::$variant(_) };
    (@pat $variant:ident) => { Command::$variant };
}

use ArgKind::{None as NoArg, Optional, Required};

commands! {
    /// Do nothing; in a keymap it unbinds a key.
    NoOp = "no-op" NoArg,
    /// Stop the robot now: cancel the running action and all motion.
    Stop = "stop" NoArg,
    /// Show or hide the list of active keys.
    Help = "help" NoArg,
    /// Open the command line to run any command by name.
    Palette = "palette" NoArg,
    /// Close the overlay, prompt or zoom that is open.
    Close = "close" NoArg,
    /// Quit; asks first when something is unsaved or the robot is moving.
    Quit = "quit" NoArg,
    /// Quit without asking (stops the robot first).
    ForceQuit = "force-quit" NoArg,
    /// Answer yes to the question on screen.
    Yes = "yes" NoArg,
    /// Answer no to the question on screen.
    No = "no" NoArg,
    /// Save the session (sequence, world state, labels).
    Save = "save" NoArg,
    /// Move the focus to the next pane.
    FocusNext = "focus-next" NoArg,
    /// Move the focus to the previous pane.
    FocusPrev = "focus-prev" NoArg,
    /// Focus the named pane.
    Focus(Pane) = "focus" Required("pane"),
    /// Show the focused pane on the whole screen, or go back.
    Zoom = "zoom" NoArg,
    /// Show or hide the log pane.
    ToggleLog = "toggle-log" NoArg,
    /// Select the next line of the focused pane.
    Down = "down" NoArg,
    /// Select the previous line of the focused pane.
    Up = "up" NoArg,
    /// Move the selection one page down.
    PageDown = "page-down" NoArg,
    /// Move the selection one page up.
    PageUp = "page-up" NoArg,
    /// Select the first line.
    First = "first" NoArg,
    /// Select the last line.
    Last = "last" NoArg,
    /// Select step N (from 1) of the sequence and the plan.
    SelectStep(usize) = "select-step" Required("step number"),
    /// Convert the recipe into cooking functions.
    Convert = "convert" NoArg,
    /// Plan the whole sequence from the initial state.
    Plan = "plan" NoArg,
    /// Re-plan from the selected step, with the state the steps before it leave.
    Replan = "replan" NoArg,
    /// Re-plan the rest of the recipe from the world state as it is now.
    ReplanFromState = "replan-from-state" NoArg,
    /// Switch between step-by-step and whole-recipe planning.
    SwitchMode(Option<PlanMode>) = "switch-mode" Optional("stepwise|whole"),
    /// Replace the selected step's function call.
    EditStep(Option<String>) = "edit-step" Optional("function call"),
    /// Insert a function call after the selected step.
    InsertStep(Option<String>) = "insert-step" Optional("function call"),
    /// Insert a function call before the selected step.
    InsertStepBefore(Option<String>) = "insert-step-before" Optional("function call"),
    /// Delete the selected step.
    DeleteStep = "delete-step" NoArg,
    /// Move the selected step one place up.
    MoveStepUp = "move-step-up" NoArg,
    /// Move the selected step one place down.
    MoveStepDown = "move-step-down" NoArg,
    /// Toggle a fact of the world state (the selected one when none is given).
    ToggleFact(Option<String>) = "toggle-fact" Optional("(fact args)"),
    /// Move an object to a spot in the world state.
    MoveObject(Option<String>) = "move-object" Optional("object spot"),
    /// Undo the last edit of the sequence, the world or a label.
    Undo = "undo" NoArg,
    /// Redo the last edit undone.
    Redo = "redo" NoArg,
    /// Show the selected line (a step, a log entry, a message) in full.
    Details = "details" NoArg,
    /// Approve the next action.
    Approve = "approve" NoArg,
    /// Approve every remaining action of the current step.
    ApproveStep = "approve-step" NoArg,
    /// Run without asking until the next step that waits on the food.
    Auto = "auto" NoArg,
    /// Confirm that the food reached the awaited state.
    ConfirmChange = "confirm-change" NoArg,
    /// Plan the actions that make the kitchen safe (burners off, tap closed, hands free).
    SafeShutdown = "safe-shutdown" NoArg,
    /// Declare, after checking the kitchen, that the world shown is the kitchen's.
    AcceptWorld = "accept-world" NoArg,
    /// Mark a state change now: adds a label to the current recording.
    MarkChange = "mark-change" NoArg,
    /// Retrain a probe from all its labelled recordings: of the state named, else of the
    /// state being labelled or the one the watched or selected step waits on.
    Retrain(Option<String>) = "retrain" Optional("state"),
    /// Open the labelling screen (on the named or the latest recording).
    OpenLabelling(Option<String>) = "open-labelling" Optional("recording"),
    /// Go back to the main screen.
    MainScreen = "main-screen" NoArg,
    /// Play or pause the recording.
    PlayPause = "play-pause" NoArg,
    /// Step one frame forward.
    FrameNext = "frame-next" NoArg,
    /// Step one frame back.
    FramePrev = "frame-prev" NoArg,
    /// Jump by a number of seconds (negative goes back).
    Jump(f64) = "jump" Required("seconds"),
    /// Play faster.
    Faster = "faster" NoArg,
    /// Play slower.
    Slower = "slower" NoArg,
    /// Seek to a time in seconds (asks when none is given).
    Seek(Option<f64>) = "seek" Optional("seconds"),
    /// Mark the change of the current state at the cursor, or unmark it there.
    ToggleLabel = "toggle-label" NoArg,
    /// Label the next of the recording's states.
    NextLabelState = "next-label-state" NoArg,
}

/// Why a command text could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CommandError {
    #[error("unknown command `{name}`{}", suggestion(.name))]
    Unknown { name: String },
    #[error("`{name}` needs an argument: {what}")]
    MissingArgument { name: String, what: &'static str },
    #[error("`{name}` takes no argument (got `{arg}`)")]
    UnexpectedArgument { name: String, arg: String },
    #[error("`{name}`: {message}")]
    BadArgument { name: String, message: String },
}

fn suggestion(name: &str) -> String {
    closest_command(name)
        .map(|close| format!(" (did you mean `{close}`?)"))
        .unwrap_or_default()
}

/// The known command name closest to `name`, when one is close enough to suggest.
pub(crate) fn closest_command(name: &str) -> Option<&'static str> {
    COMMANDS
        .iter()
        .map(|spec| {
            (
                crate::recipe::function::edit_distance(name, spec.name),
                spec.name,
            )
        })
        .filter(|&(distance, candidate)| distance <= 2.max(candidate.len() / 4))
        .min_by_key(|&(distance, _)| distance)
        .map(|(_, candidate)| candidate)
}

/// The spec of the command with this name.
pub fn spec(name: &str) -> Option<&'static CommandSpec> {
    COMMANDS.iter().find(|spec| spec.name == name)
}

/// Command names that start with `prefix`, then those that merely contain it.
pub fn complete(prefix: &str) -> Vec<&'static CommandSpec> {
    let starts = COMMANDS.iter().filter(|s| s.name.starts_with(prefix));
    let contains = COMMANDS
        .iter()
        .filter(|s| !s.name.starts_with(prefix) && s.name.contains(prefix));
    starts.chain(contains).collect()
}

impl Command {
    /// The command's argument in its text form, if it has one.
    pub fn argument(&self) -> Option<String> {
        match self {
            Command::Focus(pane) => Some(pane.name().to_string()),
            Command::SelectStep(n) => Some(n.to_string()),
            Command::SwitchMode(mode) => mode.map(|m| m.name().to_string()),
            Command::EditStep(text)
            | Command::InsertStep(text)
            | Command::InsertStepBefore(text)
            | Command::ToggleFact(text)
            | Command::MoveObject(text)
            | Command::OpenLabelling(text)
            | Command::Retrain(text) => text.clone(),
            Command::Jump(seconds) => Some(seconds.to_string()),
            Command::Seek(seconds) => seconds.map(|s| s.to_string()),
            _ => None,
        }
    }

    /// The one-line description of this command.
    pub fn doc(&self) -> &'static str {
        spec(self.name()).map_or("", |spec| spec.doc)
    }
}

impl fmt::Display for Command {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.argument() {
            Some(arg) => write!(f, "{} {arg}", self.name()),
            None => f.write_str(self.name()),
        }
    }
}

fn parse_number<T: FromStr>(name: &str, text: &str) -> Result<T, CommandError> {
    text.parse().map_err(|_| CommandError::BadArgument {
        name: name.to_string(),
        message: format!("`{text}` is not a number"),
    })
}

fn parse_seconds(name: &str, text: &str) -> Result<f64, CommandError> {
    let trimmed = text.strip_suffix('s').unwrap_or(text);
    let trimmed = trimmed.strip_prefix('+').unwrap_or(trimmed);
    let seconds: f64 = parse_number(name, trimmed)?;
    if seconds.is_finite() {
        Ok(seconds)
    } else {
        Err(CommandError::BadArgument {
            name: name.to_string(),
            message: format!("`{text}` is not a finite time"),
        })
    }
}

impl FromStr for Command {
    type Err = CommandError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let text = text.trim();
        let (name, arg) = match text.split_once(char::is_whitespace) {
            Some((name, arg)) => (name, Some(arg.trim()).filter(|a| !a.is_empty())),
            None => (text, None),
        };
        let spec = spec(name).ok_or_else(|| CommandError::Unknown {
            name: name.to_string(),
        })?;
        let bad = |message: String| CommandError::BadArgument {
            name: name.to_string(),
            message,
        };
        let arg = match (spec.arg, arg) {
            (ArgKind::None, Some(arg)) => {
                return Err(CommandError::UnexpectedArgument {
                    name: name.to_string(),
                    arg: arg.to_string(),
                });
            }
            (ArgKind::Required(what), None) => {
                return Err(CommandError::MissingArgument {
                    name: name.to_string(),
                    what,
                });
            }
            (_, arg) => arg,
        };
        let owned = || arg.map(str::to_string);
        Ok(match name {
            "no-op" => Command::NoOp,
            "stop" => Command::Stop,
            "help" => Command::Help,
            "palette" => Command::Palette,
            "close" => Command::Close,
            "quit" => Command::Quit,
            "force-quit" => Command::ForceQuit,
            "yes" => Command::Yes,
            "no" => Command::No,
            "save" => Command::Save,
            "focus-next" => Command::FocusNext,
            "focus-prev" => Command::FocusPrev,
            "focus" => Command::Focus(arg.unwrap_or_default().parse().map_err(bad)?),
            "zoom" => Command::Zoom,
            "toggle-log" => Command::ToggleLog,
            "down" => Command::Down,
            "up" => Command::Up,
            "page-down" => Command::PageDown,
            "page-up" => Command::PageUp,
            "first" => Command::First,
            "last" => Command::Last,
            "select-step" => {
                let n: usize = parse_number(name, arg.unwrap_or_default())?;
                if n == 0 {
                    return Err(bad("steps are numbered from 1".to_string()));
                }
                Command::SelectStep(n)
            }
            "convert" => Command::Convert,
            "plan" => Command::Plan,
            "replan" => Command::Replan,
            "replan-from-state" => Command::ReplanFromState,
            "switch-mode" => Command::SwitchMode(match arg {
                Some(mode) => Some(mode.parse().map_err(bad)?),
                None => None,
            }),
            "edit-step" => Command::EditStep(owned()),
            "insert-step" => Command::InsertStep(owned()),
            "insert-step-before" => Command::InsertStepBefore(owned()),
            "undo" => Command::Undo,
            "redo" => Command::Redo,
            "details" => Command::Details,
            "delete-step" => Command::DeleteStep,
            "move-step-up" => Command::MoveStepUp,
            "move-step-down" => Command::MoveStepDown,
            "toggle-fact" => Command::ToggleFact(owned()),
            "move-object" => Command::MoveObject(owned()),
            "approve" => Command::Approve,
            "approve-step" => Command::ApproveStep,
            "auto" => Command::Auto,
            "confirm-change" => Command::ConfirmChange,
            "safe-shutdown" => Command::SafeShutdown,
            "accept-world" => Command::AcceptWorld,
            "mark-change" => Command::MarkChange,
            "retrain" => Command::Retrain(owned()),
            "open-labelling" => Command::OpenLabelling(owned()),
            "main-screen" => Command::MainScreen,
            "play-pause" => Command::PlayPause,
            "frame-next" => Command::FrameNext,
            "frame-prev" => Command::FramePrev,
            "jump" => Command::Jump(parse_seconds(name, arg.unwrap_or_default())?),
            "faster" => Command::Faster,
            "slower" => Command::Slower,
            "seek" => Command::Seek(match arg {
                Some(text) => Some(parse_seconds(name, text)?),
                None => None,
            }),
            "toggle-label" => Command::ToggleLabel,
            "next-label-state" => Command::NextLabelState,
            other => {
                return Err(CommandError::Unknown {
                    name: other.to_string(),
                });
            }
        })
    }
}

impl Serialize for Command {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Command {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example(spec: &CommandSpec) -> String {
        match (spec.name, spec.arg) {
            ("focus", _) => "focus plan".to_string(),
            ("switch-mode", _) => "switch-mode whole".to_string(),
            ("jump" | "seek" | "select-step", _) => format!("{} 3", spec.name),
            (_, ArgKind::Required(_) | ArgKind::Optional(_)) => {
                format!("{} (in butter frying-pan)", spec.name)
            }
            (_, ArgKind::None) => spec.name.to_string(),
        }
    }

    #[test]
    fn every_listed_command_parses_and_prints_back_the_same_text() {
        for spec in COMMANDS {
            let text = example(spec);
            let command: Command = text.parse().unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!(command.name(), spec.name);
            assert_eq!(
                command.to_string().parse::<Command>().as_ref(),
                Ok(&command)
            );
            assert!(!command.doc().is_empty(), "{} has no doc", spec.name);
        }
    }

    #[test]
    fn names_are_unique_and_kebab_case() {
        let mut names: Vec<&str> = COMMANDS.iter().map(|s| s.name).collect();
        assert!(
            names
                .iter()
                .all(|n| n.chars().all(|c| c.is_ascii_lowercase() || c == '-'))
        );
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), COMMANDS.len());
    }

    #[test]
    fn bad_texts_say_what_is_wrong() {
        let err = "aprove".parse::<Command>().unwrap_err();
        assert_eq!(
            err.to_string(),
            "unknown command `aprove` (did you mean `approve`?)"
        );
        assert!(matches!(
            "jump".parse::<Command>(),
            Err(CommandError::MissingArgument { .. })
        ));
        assert!(matches!(
            "stop now".parse::<Command>(),
            Err(CommandError::UnexpectedArgument { .. })
        ));
        assert!(matches!(
            "seek soon".parse::<Command>(),
            Err(CommandError::BadArgument { .. })
        ));
        assert!("select-step 0".parse::<Command>().is_err());
    }

    #[test]
    fn serde_uses_the_text_form() {
        let json = serde_json::to_string(&Command::Jump(-5.0)).unwrap();
        assert_eq!(json, "\"jump -5\"");
        let back: Command = serde_json::from_str("\"insert-step pour(egg, frying-pan)\"").unwrap();
        assert_eq!(
            back,
            Command::InsertStep(Some("pour(egg, frying-pan)".to_string()))
        );
        assert_eq!("jump +5s".parse::<Command>(), Ok(Command::Jump(5.0)));
    }

    #[test]
    fn completion_puts_prefix_matches_first() {
        let names: Vec<&str> = complete("app").iter().map(|s| s.name).collect();
        assert_eq!(names, ["approve", "approve-step"]);
        let names: Vec<&str> = complete("step").iter().map(|s| s.name).collect();
        assert!(names.contains(&"edit-step") && names.contains(&"approve-step"));
    }
}
