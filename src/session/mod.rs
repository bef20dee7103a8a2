//! What an operator keeps: the session directory, MCAP recordings of ROS 2 images, the
//! state-change labels and the crash-safe journal of everything that happened.
//!
//! `recording` reads and writes camera timelines as ROS 2 bags (`ros2` holds the CDR
//! layouts, `image` the decoded frames); `labels` keeps the state-change annotations that
//! train the recognisers; `fs` holds the durable writes every file here goes through.

pub mod fs;
pub mod image;
pub mod journal;
pub mod labels;
pub mod recording;
pub mod ros2;
