//! The robot that runs approved actions: the simulated kitchen or a rosbridge robot.

use crate::robot::rosbridge::{RosbridgeConfig, RosbridgeView, is_websocket_url};
use crate::session::directory::{RobotConfig, ViewConfig};

/// Why a session's robot cannot be reached as it names it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BackendError {
    /// A rosbridge robot's address is not a WebSocket one.
    #[error("robot url `{url}` is not a ws:// or wss:// address")]
    NotWebSocket { url: String },
}

/// The robot that runs approved actions.
#[derive(Debug, Clone, Default)]
pub enum RobotBackend {
    /// The simulated kitchen, rebuilt from each new plan's task and state.
    #[default]
    Simulated,
    /// A real robot behind a rosbridge server; one connection for the whole session.
    Rosbridge(RosbridgeConfig),
}

impl RobotBackend {
    /// The robot a session names: its `[robot]` section, with `url` (when given)
    /// choosing a rosbridge robot there instead. The session's camera views become
    /// the rosbridge client's image subscriptions.
    pub fn for_session(
        robot: Option<&RobotConfig>,
        views: &[ViewConfig],
        url: Option<&str>,
    ) -> Result<Self, BackendError> {
        let section = robot.cloned().unwrap_or_default();
        let url = match url {
            Some(url) => Some(url.to_string()),
            None if section.backend == "rosbridge" => section.url.clone(),
            None => None,
        };
        let Some(url) = url else {
            return Ok(RobotBackend::Simulated);
        };
        if !is_websocket_url(&url) {
            return Err(BackendError::NotWebSocket { url });
        }
        let views = views
            .iter()
            .map(|view| RosbridgeView {
                name: view.name.clone(),
                vessel: view.vessel.clone(),
                topic: view.topic.clone(),
            })
            .collect();
        let command = section.command.unwrap_or_default();
        Ok(RobotBackend::Rosbridge(RosbridgeConfig::new(
            &url, command, views,
        )))
    }

    /// The name the status bar shows.
    pub fn name(&self) -> &'static str {
        match self {
            RobotBackend::Simulated => "sim",
            RobotBackend::Rosbridge(_) => "rosbridge",
        }
    }
}
