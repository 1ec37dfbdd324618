//! akro-hil: the MAVLink HIL plant link, as PX4 talks to its simulators (NOTES §3 "Plant
//! link"; wire details in `docs/hil.md`). Pure library: no I/O, no clock (time is an argument).
//!
//! - [`codec`]: `SensorFrame` ⇄ HIL_SENSOR (+ HIL_GPS), `TruthState` ⇄ HIL_STATE_QUATERNION,
//!   `ActuatorCmd` ⇄ HIL_ACTUATOR_CONTROLS; sensor values bit-exact.
//! - [`framing`]: bytes ⇄ MAVLink 2 frames (CRC, resynchronisation after garbage).
//! - [`board_link::HilBoardLink`]: daemon side (`akrod --board`).
//! - [`plant_server::HilPlantServer`]: plant side (`sim-plant`).

pub mod board_link;
pub mod codec;
pub mod framing;
pub mod plant_server;

pub use board_link::{BoardEvent, BoardLinkConfig, BoardLinkStats, HilBoardLink, HilLinkError, Rejected};
pub use codec::{ActuatorFlags, ActuatorReply, CodecError, GeoOrigin};
pub use framing::{FrameEncoder, ParserStats, Sender, StreamParser};
pub use plant_server::{HilPlantServer, PlantAction, PlantMode, PlantServerConfig, PlantServerStats};
pub use mavlink;
