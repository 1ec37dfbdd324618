#![allow(deprecated)] // MISSION_ITEM and friends are deprecated in common.xml but still spoken by GCSs.
//! akrod library: MAVLink services (I/O-free state machines, time injected), links and the
//! tokio shell used by the `akrod` binary.
pub mod autopilot;
pub mod board;
pub mod cli;
pub mod decode;
pub mod endpoint;
pub mod frame_timing;
pub mod hil_log;
pub mod instances;
pub mod link;
pub mod mission_file;
pub mod persist;
pub mod run;
pub mod services;
pub mod signing;
pub mod sim;
pub mod tlog;
pub mod vehicle;
pub mod wire;
