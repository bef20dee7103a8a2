//! The session journal shared by the console's events and the executor's transitions.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use crate::app::executor::{JournalSink, JournalWriteError};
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
    pub fn append(&self, event: Event) -> Result<(), JournalWriteError> {
        let mut journal = self
            .journal
            .lock()
            .map_err(|_| JournalWriteError::Poisoned)?;
        let journal = match journal.as_mut() {
            Some(journal) => journal,
            None => {
                let (opened, _replay) =
                    Journal::open(&self.path).map_err(|source| JournalWriteError::Open {
                        path: self.path.clone(),
                        source,
                    })?;
                journal.insert(opened)
            }
        };
        journal
            .append(event)
            .map(|_| ())
            .map_err(|source| JournalWriteError::Append {
                path: self.path.clone(),
                source,
            })
    }
}

/// The executor's view of the shared journal.
pub(super) struct JournalHandle(pub(super) Arc<SharedJournal>);

impl JournalSink for JournalHandle {
    fn record(&mut self, event: Event) -> Result<(), JournalWriteError> {
        self.0.append(event)
    }
}
