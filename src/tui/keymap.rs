//! Key bindings: keys to named commands per screen, read from TOML layers.
//!
//! A keymap file has a `[global]` section that applies on every screen and one section
//! per screen (`[main]`, `[labelling]`) whose bindings win over the global ones. Each
//! entry is `"key" = "command [argument]"`; `"no-op"` unbinds a key of a lower layer.
//! The bundled `default` layer comes first, then optionally the bundled `vim` layer,
//! then the user's file; a top-level `base = "vim"` in the user's file picks the vim
//! layer. Unknown keys, unknown commands, two spellings of one key in a section, and a
//! screen binding that hides the stop key are load errors with the file and line.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use toml::de::{DeTable, DeValue};

use super::keys::Key;
use crate::app::command::{COMMANDS, Command};
use crate::app::state::Screen;

/// The bundled default layer.
pub(crate) const DEFAULT_KEYMAP: &str = include_str!("../../keymaps/default.toml");
/// The bundled vim layer (goes over the default one).
pub(crate) const VIM_KEYMAP: &str = include_str!("../../keymaps/vim.toml");

/// A section of a keymap file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum Section {
    Global,
    Screen(ScreenKey),
}

/// A screen, ordered so sections can key a map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum ScreenKey {
    Main,
    Labelling,
}

impl From<Screen> for ScreenKey {
    fn from(screen: Screen) -> Self {
        match screen {
            Screen::Main => ScreenKey::Main,
            Screen::Labelling => ScreenKey::Labelling,
        }
    }
}

impl Section {
    fn parse(name: &str) -> Option<Section> {
        match name {
            "global" => Some(Section::Global),
            "main" => Some(Section::Screen(ScreenKey::Main)),
            "labelling" => Some(Section::Screen(ScreenKey::Labelling)),
            _ => None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Section::Global => "global",
            Section::Screen(ScreenKey::Main) => "main",
            Section::Screen(ScreenKey::Labelling) => "labelling",
        }
    }
}

/// Where a binding was written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Origin {
    pub file: String,
    pub line: usize,
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.file, self.line)
    }
}

/// One binding in force.
#[derive(Debug, Clone, PartialEq)]
pub struct Binding {
    pub key: Key,
    pub command: Command,
    pub origin: Origin,
}

/// One problem in a keymap file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}:{line}:{column}: {message}")]
pub struct KeymapProblem {
    pub file: String,
    pub line: usize,
    pub column: usize,
    pub message: String,
}

/// Why a keymap could not be loaded: every problem found, in file order.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeymapError {
    #[error("{}", render(.0))]
    Invalid(Vec<KeymapProblem>),
    #[error("cannot read the keymap {path}: {message}")]
    Read { path: PathBuf, message: String },
}

fn render(problems: &[KeymapProblem]) -> String {
    problems
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("\n")
}

/// A keymap layer's text and the name its errors use.
#[derive(Debug, Clone)]
pub struct Layer {
    pub file: String,
    pub text: String,
}

impl Layer {
    /// A layer from text with a file name for messages.
    pub fn new(file: impl Into<String>, text: impl Into<String>) -> Self {
        Layer {
            file: file.into(),
            text: text.into(),
        }
    }
}

/// The keymap in force: bindings per section, after all layers.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Keymap {
    sections: BTreeMap<Section, BTreeMap<Key, Binding>>,
    /// The layer files it was made of, lowest first.
    pub files: Vec<String>,
}

struct LineIndex(Vec<usize>);

impl LineIndex {
    fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex(starts)
    }

    /// 1-based line and column of a byte offset.
    fn locate(&self, offset: usize) -> (usize, usize) {
        let line = self.0.partition_point(|&start| start <= offset);
        let start = self.0[line.saturating_sub(1)];
        (line, offset - start + 1)
    }
}

/// The bundled layers for a base name: `default`, or `vim` (over default).
pub fn bundled_layers(base: &str) -> Result<Vec<Layer>, String> {
    let default = Layer::new("keymaps/default.toml", DEFAULT_KEYMAP);
    match base {
        "default" => Ok(vec![default]),
        "vim" => Ok(vec![default, Layer::new("keymaps/vim.toml", VIM_KEYMAP)]),
        other => Err(format!("unknown keymap `{other}` (default, vim)")),
    }
}

/// The user's keymap file: `keymap.toml` beside the configuration file that
/// `$SOUSCHEF_CONFIG` names, else `$XDG_CONFIG_HOME/souschef/keymap.toml` (or the
/// platform's config directory).
pub fn user_keymap_path() -> Option<PathBuf> {
    if let Some(file) = std::env::var_os("SOUSCHEF_CONFIG").filter(|d| !d.is_empty()) {
        let file = PathBuf::from(file);
        let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
        return Some(dir.join("keymap.toml"));
    }
    dirs::config_dir().map(|dir| dir.join("souschef").join("keymap.toml"))
}

impl Keymap {
    /// Loads the keymap in force: the bundled `base` (overridden by a `base` key in the
    /// user's file), then the user's file when it exists.
    pub fn load(base: &str, user_file: Option<&Path>) -> Result<Keymap, KeymapError> {
        let user = match user_file {
            Some(path) if path.exists() => {
                let text = std::fs::read_to_string(path).map_err(|e| KeymapError::Read {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                })?;
                Some(Layer::new(path.display().to_string(), text))
            }
            _ => None,
        };
        let base = user
            .as_ref()
            .and_then(|layer| user_base(&layer.text))
            .unwrap_or_else(|| base.to_string());
        let mut layers = bundled_layers(&base).map_err(|message| {
            KeymapError::Invalid(vec![KeymapProblem {
                file: user
                    .as_ref()
                    .map_or_else(|| "keymap".to_string(), |l| l.file.clone()),
                line: 1,
                column: 1,
                message,
            }])
        })?;
        layers.extend(user);
        Keymap::from_layers(&layers)
    }

    /// The bundled default keymap.
    pub fn default_keymap() -> Keymap {
        // The bundled file is checked by the tests, so this cannot fail at run time.
        Keymap::from_layers(&[Layer::new("keymaps/default.toml", DEFAULT_KEYMAP)])
            .unwrap_or_default()
    }

    /// Builds a keymap from layers, lowest first; each overrides the ones below key by key.
    pub fn from_layers(layers: &[Layer]) -> Result<Keymap, KeymapError> {
        let mut keymap = Keymap::default();
        let mut problems = Vec::new();
        for layer in layers {
            keymap.files.push(layer.file.clone());
            keymap.apply(layer, &mut problems);
        }
        keymap.check_stop(layers, &mut problems);
        if problems.is_empty() {
            Ok(keymap)
        } else {
            Err(KeymapError::Invalid(problems))
        }
    }

    fn apply(&mut self, layer: &Layer, problems: &mut Vec<KeymapProblem>) {
        let first = problems.len();
        self.apply_entries(layer, problems);
        problems[first..].sort_by_key(|p| (p.line, p.column));
    }

    fn apply_entries(&mut self, layer: &Layer, problems: &mut Vec<KeymapProblem>) {
        let lines = LineIndex::new(&layer.text);
        let problem = |offset: usize, message: String| {
            let (line, column) = lines.locate(offset);
            KeymapProblem {
                file: layer.file.clone(),
                line,
                column,
                message,
            }
        };
        let document = match DeTable::parse(&layer.text) {
            Ok(document) => document,
            Err(err) => {
                let offset = err.span().map_or(0, |s| s.start);
                problems.push(problem(offset, err.message().to_string()));
                return;
            }
        };
        for (name, value) in document.get_ref() {
            let offset = name.span().start;
            if name.get_ref() == "base" {
                if !matches!(value.get_ref(), DeValue::String(_)) {
                    problems.push(problem(offset, "`base` must be a string".to_string()));
                }
                continue;
            }
            let Some(section) = Section::parse(name.get_ref()) else {
                problems.push(problem(
                    offset,
                    format!(
                        "unknown section `{}` (global, main, labelling)",
                        name.get_ref()
                    ),
                ));
                continue;
            };
            let DeValue::Table(table) = value.get_ref() else {
                problems.push(problem(
                    offset,
                    format!("`{}` must be a table", section.name()),
                ));
                continue;
            };
            let mut seen: BTreeMap<Key, (String, usize)> = BTreeMap::new();
            for (key_text, command_value) in table {
                let key_offset = key_text.span().start;
                let key = match Key::parse(key_text.get_ref()) {
                    Ok(key) => key,
                    Err(message) => {
                        problems.push(problem(key_offset, message));
                        continue;
                    }
                };
                let (line, _) = lines.locate(key_offset);
                if let Some((other, other_line)) = seen.get(&key) {
                    problems.push(problem(
                        key_offset,
                        format!(
                            "`{}` is the same key as `{other}` on line {other_line} of [{}]",
                            key_text.get_ref(),
                            section.name()
                        ),
                    ));
                    continue;
                }
                seen.insert(key, (key_text.get_ref().to_string(), line));
                let DeValue::String(command_text) = command_value.get_ref() else {
                    problems.push(problem(
                        command_value.span().start,
                        format!("the command of `{}` must be a string", key_text.get_ref()),
                    ));
                    continue;
                };
                let command = match command_text.parse::<Command>() {
                    Ok(command) => command,
                    Err(err) => {
                        problems.push(problem(command_value.span().start, err.to_string()));
                        continue;
                    }
                };
                let bindings = self.sections.entry(section).or_default();
                if command == Command::NoOp {
                    bindings.remove(&key);
                } else {
                    bindings.insert(
                        key,
                        Binding {
                            key,
                            command,
                            origin: Origin {
                                file: layer.file.clone(),
                                line,
                            },
                        },
                    );
                }
            }
        }
    }

    /// Stop must keep a key on every screen, and no screen may hide it.
    fn check_stop(&self, layers: &[Layer], problems: &mut Vec<KeymapProblem>) {
        let stop_keys: Vec<Key> = self
            .global()
            .filter(|b| b.command == Command::Stop)
            .map(|b| b.key)
            .collect();
        if stop_keys.is_empty() {
            let file = layers.last().map_or_else(String::new, |l| l.file.clone());
            problems.push(KeymapProblem {
                file,
                line: 1,
                column: 1,
                message: "no key of [global] runs `stop`: the robot could not be stopped"
                    .to_string(),
            });
        }
        for (section, bindings) in &self.sections {
            if *section == Section::Global {
                continue;
            }
            for key in &stop_keys {
                if let Some(binding) = bindings.get(key).filter(|b| b.command != Command::Stop) {
                    problems.push(KeymapProblem {
                        file: binding.origin.file.clone(),
                        line: binding.origin.line,
                        column: 1,
                        message: format!(
                            "`{key}` runs `stop` in [global]; [{}] must not bind it to `{}`",
                            section.name(),
                            binding.command
                        ),
                    });
                }
            }
        }
    }

    fn global(&self) -> impl Iterator<Item = &Binding> {
        self.sections
            .get(&Section::Global)
            .into_iter()
            .flat_map(|m| m.values())
    }

    /// The command bound to `key` on `screen` (the screen's section wins over global).
    pub fn command(&self, screen: Screen, key: &Key) -> Option<&Command> {
        let screen = Section::Screen(screen.into());
        self.sections
            .get(&screen)
            .and_then(|m| m.get(key))
            .or_else(|| self.sections.get(&Section::Global)?.get(key))
            .map(|b| &b.command)
    }

    /// Every binding in force on `screen`, screen bindings hiding global ones.
    pub fn bindings(&self, screen: Screen) -> Vec<&Binding> {
        let mut merged: BTreeMap<Key, &Binding> = self.global().map(|b| (b.key, b)).collect();
        if let Some(own) = self.sections.get(&Section::Screen(screen.into())) {
            merged.extend(own.iter().map(|(k, b)| (*k, b)));
        }
        merged.into_values().collect()
    }

    /// The keys of each bound command on `screen`, in the palette's command order.
    pub fn help(&self, screen: Screen) -> Vec<HelpLine> {
        let bindings = self.bindings(screen);
        COMMANDS
            .iter()
            .filter_map(|spec| {
                let mut entries: Vec<(String, String)> = bindings
                    .iter()
                    .filter(|b| b.command.name() == spec.name)
                    .map(|b| (b.command.to_string(), b.key.to_string()))
                    .collect();
                if entries.is_empty() {
                    return None;
                }
                entries.sort();
                // Group the keys of each distinct command text (`jump 5` vs `jump -5`).
                let mut lines: Vec<HelpLine> = Vec::new();
                for (command, key) in entries {
                    match lines.iter_mut().find(|l| l.command == command) {
                        Some(line) => line.keys.push(key),
                        None => lines.push(HelpLine {
                            command,
                            keys: vec![key],
                            doc: spec.doc,
                        }),
                    }
                }
                Some(lines)
            })
            .flatten()
            .collect()
    }

    /// The first key bound to exactly this command on `screen`, for hints.
    pub(crate) fn key_for(&self, screen: Screen, command: &Command) -> Option<Key> {
        let bindings = self.bindings(screen);
        bindings
            .iter()
            .filter(|b| &b.command == command)
            .map(|b| b.key)
            .min_by_key(|k| (k.ctrl || k.alt || k.shift, k.to_string().len()))
    }

    /// The global keys that stop the robot and that work even while typing.
    pub(crate) fn stop_keys_while_typing(&self) -> Vec<Key> {
        self.global()
            .filter(|b| b.command == Command::Stop && !b.key.is_printable())
            .map(|b| b.key)
            .collect()
    }
}

/// The `base` a user file asks for, if any.
fn user_base(text: &str) -> Option<String> {
    let document = DeTable::parse(text).ok()?;
    document
        .get_ref()
        .iter()
        .find_map(|(k, v)| match v.get_ref() {
            DeValue::String(s) if k.get_ref() == "base" => Some(s.to_string()),
            _ => None,
        })
}

/// One line of the help overlay.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HelpLine {
    pub command: String,
    pub keys: Vec<String>,
    pub doc: &'static str,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problems(layers: &[Layer]) -> Vec<String> {
        match Keymap::from_layers(layers) {
            Ok(_) => vec![],
            Err(KeymapError::Invalid(p)) => p.iter().map(ToString::to_string).collect(),
            Err(e) => vec![e.to_string()],
        }
    }

    #[test]
    fn bundled_keymaps_load_and_bind_stop_on_every_screen() {
        for base in ["default", "vim"] {
            let keymap = Keymap::from_layers(&bundled_layers(base).unwrap()).unwrap();
            let space = Key::parse("space").unwrap();
            for screen in [Screen::Main, Screen::Labelling] {
                assert_eq!(keymap.command(screen, &space), Some(&Command::Stop));
            }
            assert!(!keymap.stop_keys_while_typing().is_empty());
        }
    }

    #[test]
    fn vim_layer_overrides_default_keys() {
        let vim = Keymap::from_layers(&bundled_layers("vim").unwrap()).unwrap();
        let j = Key::parse("j").unwrap();
        assert_eq!(vim.command(Screen::Main, &j), Some(&Command::Down));
        let down = Key::parse("down").unwrap();
        assert_eq!(vim.command(Screen::Main, &down), Some(&Command::Down));
    }

    #[test]
    fn errors_carry_file_and_line() {
        let user = Layer::new(
            "user.toml",
            "[main]\n\"a\" = \"approve\"\n\"x\" = \"aprove\"\n\"hyper-q\" = \"quit\"\n[mian]\n",
        );
        let found = problems(&[bundled_layers("default").unwrap().remove(0), user]);
        assert_eq!(
            found,
            [
                "user.toml:3:7: unknown command `aprove` (did you mean `approve`?)",
                "user.toml:4:1: unknown key `hyper-q`",
                "user.toml:5:2: unknown section `mian` (global, main, labelling)",
            ]
        );
    }

    #[test]
    fn two_spellings_of_one_key_conflict() {
        let layer = Layer::new(
            "k.toml",
            "[global]\n\"space\" = \"stop\"\n[main]\n\"G\" = \"last\"\n\"shift-g\" = \"first\"\n",
        );
        let found = problems(&[layer]);
        assert_eq!(found.len(), 1, "{found:?}");
        assert!(found[0].starts_with("k.toml:"), "{found:?}");
        assert!(found[0].contains("same key as `G` on line 4"), "{found:?}");
    }

    #[test]
    fn hiding_or_unbinding_stop_is_an_error() {
        let hide = Layer::new("u.toml", "[labelling]\n\"space\" = \"play-pause\"\n");
        let found = problems(&[bundled_layers("default").unwrap().remove(0), hide]);
        assert_eq!(found.len(), 1);
        assert!(found[0].starts_with("u.toml:2:1:"), "{found:?}");
        let unbind = Layer::new(
            "u.toml",
            "[global]\n\"space\" = \"no-op\"\n\"ctrl-space\" = \"no-op\"\n",
        );
        let found = problems(&[bundled_layers("default").unwrap().remove(0), unbind]);
        assert!(
            found.iter().any(|p| p.contains("could not be stopped")),
            "{found:?}"
        );
    }

    #[test]
    fn no_op_unbinds_and_user_keys_override() {
        let user = Layer::new("u.toml", "[main]\n\"a\" = \"no-op\"\n\"x\" = \"approve\"\n");
        let keymap =
            Keymap::from_layers(&[bundled_layers("default").unwrap().remove(0), user]).unwrap();
        assert_eq!(
            keymap.command(Screen::Main, &Key::parse("a").unwrap()),
            None
        );
        assert_eq!(
            keymap.command(Screen::Main, &Key::parse("x").unwrap()),
            Some(&Command::Approve)
        );
        let help = keymap.help(Screen::Main);
        let approve = help.iter().find(|l| l.command == "approve").unwrap();
        assert_eq!(approve.keys, ["x"]);
    }

    #[test]
    fn user_file_can_pick_the_vim_base() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("keymap.toml");
        std::fs::write(&path, "base = \"vim\"\n").unwrap();
        let keymap = Keymap::load("default", Some(&path)).unwrap();
        assert_eq!(
            keymap.command(Screen::Main, &Key::parse("j").unwrap()),
            Some(&Command::Down)
        );
        assert_eq!(keymap.files.len(), 3);
    }
}
