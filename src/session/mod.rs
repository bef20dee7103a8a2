//! What an operator keeps: the session directory, MCAP recordings of ROS 2 images, the
//! state-change labels and the crash-safe journal of everything that happened.
