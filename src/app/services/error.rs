//! What a service of the application could not do, as the update receives it: one
//! error type whose variants keep the lower layers' errors.

use std::sync::Arc;

use crate::app::execution::{KitchenError, MarkError};
use crate::app::executor::JournalWriteError;
use crate::app::labelling::DeskError;
use crate::app::retrain::RetrainError;
use crate::app::saved::SavedError;
use crate::llm::LlmError;
use crate::recipe::explain::Explanation;
use crate::recipe::plan::{FactError, PlanError};
use crate::recipe::sequence::SequenceError;
use crate::session::LoadError;

/// What a service could not do, for the operator: each variant says which job failed on
/// what (the session, the fact, the file) and keeps the lower layer's error as its
/// source; the update and the log render it as text where they show it.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    /// The session directory cannot be opened as its `session.toml` describes it.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// The converter could not be set up, or its backend failed.
    #[error(transparent)]
    Convert(#[from] LlmError),
    /// The conversion found no cooking function; `problems` are what was wrong with the
    /// replies.
    #[error("no cooking function found: {}", .problems.join("; "))]
    NoFunctions { problems: Vec<String> },
    /// Planning needs the session's kitchen scene.
    #[error("the session `{session}` has no scene: add scene.pddl to its directory")]
    NoScene { session: String },
    /// The sequence to plan does not read; each error has its line and column.
    #[error("{}", sequence_errors(.errors))]
    Sequence { errors: Vec<SequenceError> },
    /// A fact of the state to plan from is not of the form `(pred arg ...)`.
    #[error("`{fact}` is not a ground fact")]
    NotAFact { fact: String },
    /// A fact the operator typed cannot hold in the session's kitchen.
    #[error(transparent)]
    Fact(#[from] FactError),
    /// The bundled kitchen domain does not load (shared: it is parsed once per process).
    #[error(transparent)]
    Domain(Arc<PlanError>),
    /// The planner failed for a reason other than a step without a plan.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The simulated kitchen's task cannot be built from the scene and the start.
    #[error(transparent)]
    Kitchen(#[from] KitchenError),
    /// No plan makes the kitchen safe from the given state.
    #[error("{explanation}")]
    NoSafeShutdown { explanation: Explanation },
    /// The planner answered with no step at all.
    #[error("the planner returned no step")]
    NoStep,
    /// An earlier request panicked while it held the robot link.
    #[error("the robot link is poisoned")]
    RobotLinkPoisoned,
    /// An action came before any plan gave the simulated kitchen a task.
    #[error("the simulated kitchen starts with the first plan: plan first")]
    KitchenNotStarted,
    /// The simulated kitchen's driver is gone.
    #[error("the simulated kitchen is not running")]
    KitchenNotRunning,
    /// A state change could not be marked in the recording being made.
    #[error(transparent)]
    Mark(#[from] MarkError),
    /// A probe could not be retrained.
    #[error(transparent)]
    Retrain(#[from] RetrainError),
    /// The sequence or the console's settings could not be saved.
    #[error("cannot save: {0}")]
    Save(#[source] SavedError),
    /// The labelling desk could not open a recording, load a frame or write a label.
    #[error(transparent)]
    Labelling(#[from] DeskError),
    /// An event could not be appended to the session journal.
    #[error(transparent)]
    Journal(#[from] JournalWriteError),
}

fn sequence_errors(errors: &[SequenceError]) -> String {
    let lines: Vec<String> = errors.iter().map(ToString::to_string).collect();
    lines.join("; ")
}

/// A service's error as a [`Report`](crate::app::effect::Report) carries it back to the update. Reports are `Clone`
/// and `PartialEq` (messages are queued and compared in tests), while the errors of the
/// lower layers are neither (`io::Error` above all); sharing the one error keeps its
/// variant and its sources, which copying it into text would lose. Two failures are
/// equal when they are the same error.
#[derive(Debug, Clone)]
pub struct Failure(Arc<ServiceError>);

impl Failure {
    /// The error, to match on.
    pub fn error(&self) -> &ServiceError {
        &self.0
    }
}

impl From<ServiceError> for Failure {
    fn from(error: ServiceError) -> Self {
        Failure(Arc::new(error))
    }
}

impl PartialEq for Failure {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for Failure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}
