//! akro-hil: the MAVLink HIL plant link, as PX4 talks to its simulators (NOTES §3 "Plant
//! link"; wire details in `docs/hil.md`). Pure library: no I/O, no clock (time is an argument).
//!
//! - [`codec`]: `SensorFrame` ⇄ HIL_SENSOR (+ HIL_GPS), `TruthState` ⇄ HIL_STATE_QUATERNION,
//!   `ActuatorCmd` ⇄ HIL_ACTUATOR_CONTROLS; sensor values bit-exact.
//! - [`framing`]: bytes ⇄ MAVLink frames (CRC, resynchronisation after garbage): the one framer,
//!   also of akrod's ground-station links (`akrod::wire`).
//! - [`board_link::HilBoardLink`]: daemon side (`akrod --board`).
//! - [`plant_server::HilPlantServer`]: plant side (`sim-plant`).
//! - [`truth_csv`]: the truth log both plant owners write (bit-exact run comparisons).

pub mod board_link;
pub mod codec;
pub mod framing;
pub mod plant_server;
pub mod truth_csv;

pub use board_link::{BoardEvent, BoardLinkConfig, BoardLinkStats, HilBoardLink, HilLinkError, Rejected};
pub use codec::{ActuatorFlags, ActuatorReply, CodecError};
pub use framing::{encode_v1, encode_v2, FrameEncoder, ParserStats, RawFrame, Sender, StreamParser};
pub use plant_server::{HilPlantServer, PlantAction, PlantMode, PlantServerConfig, PlantServerStats};
pub use mavlink;
