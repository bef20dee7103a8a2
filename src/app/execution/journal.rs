//! The session journal shared by the console's events and the executor's transitions.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use crate::app::executor::JournalSink;
use crate::session::journal::{Event, Journal};

/// The session journal, shared by the console's events and the executor's
/// transitions; opened on first use, every event fsynced before `record` returns.
pub struct SharedJournal {
    path: PathBuf,
    journal: Mutex<Option<Journal>>,
}

impl SharedJournal {
    /// The journal at `path` (opened, and created when missing, on first write).
    pub fn new(path: PathBuf) -> Self {
        SharedJournal {
            path,
            journal: Mutex::new(None),
        }
    }

    /// Where the journal is.
    pub fn path(&self) -> &std::path::Path {
        &self.path
    }

    /// Appends `event` and returns once it is on disk.
    pub fn append(&self, event: Event) -> Result<(), String> {
        let mut journal = self
            .journal
            .lock()
            .map_err(|_| "the journal is unusable after an earlier failure".to_string())?;
        if journal.is_none() {
            let (opened, _replay) = Journal::open(&self.path)
                .map_err(|e| format!("cannot open {}: {e}", self.path.display()))?;
            *journal = Some(opened);
        }
        match journal.as_mut() {
            Some(journal) => journal
                .append(event)
                .map(|_| ())
                .map_err(|e| format!("cannot append to {}: {e}", self.path.display())),
            None => Err(format!("cannot open {}", self.path.display())),
        }
    }
}

/// The executor's view of the shared journal.
pub(super) struct JournalHandle(pub(super) Arc<SharedJournal>);

impl JournalSink for JournalHandle {
    fn record(&mut self, event: Event) -> Result<(), String> {
        self.0.append(event)
    }
}
