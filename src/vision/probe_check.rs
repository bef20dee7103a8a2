//! Whether a session's probe file can be used: it reads as a probe with a training timeline.

use std::path::Path;

use super::VisionError;
use super::probe::Probe;
use crate::session::ProbeStatus;

/// Reads the probe file at `path` far enough to know that the console can use it.
pub fn probe_status(path: &Path) -> ProbeStatus {
    match std::fs::metadata(path) {
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => return ProbeStatus::NotTrained,
        Err(err) => return ProbeStatus::Unreadable(format!("cannot read: {err}")),
        Ok(meta) if !meta.is_file() => {
            return ProbeStatus::Unreadable("not a file".into());
        }
        Ok(_) => {}
    }
    let probe = match Probe::load(path) {
        Ok(probe) => probe,
        // The error names the path; the entry names it again, relative, so keep the reason.
        Err(VisionError::Format { reason, .. }) => {
            return ProbeStatus::Unreadable(reason);
        }
        Err(err) => return ProbeStatus::Unreadable(err.to_string()),
    };
    if probe.longest_training_timeline().is_none() {
        return ProbeStatus::Unreadable(
            "the probe lists no training timelines, so there is no time to wait for".into(),
        );
    }
    ProbeStatus::Ready {
        ingredient: probe.ingredient.clone(),
        trained_state: probe.state.clone(),
    }
}
