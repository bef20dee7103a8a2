//! The robot interface and its backends: the simulated kitchen (world, heat physics,
//! camera renderer) that is the default, and a rosbridge client for real robots.
