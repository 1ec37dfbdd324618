//! Which plant-link frames go to the tlog (`--board`, parameter LOG_HIL): the sensor side
//! (HIL_SENSOR, HIL_GPS, HIL_STATE_QUATERNION received) and our answer (HIL_ACTUATOR_CONTROLS
//! sent), so that a flight can be replayed and the lockstep checked from the log alone. The
//! link's heartbeats are left out: a reader of the tlog must not mistake the plant for the
//! vehicle.

use crate::link::serial::frame_msgid;

pub const HIL_ACTUATOR_CONTROLS: u32 = 93;
pub const HIL_SENSOR: u32 = 107;
pub const HIL_GPS: u32 = 113;
pub const HIL_STATE_QUATERNION: u32 = 115;

/// A frame received from the plant with this message id is logged.
pub fn logged_from_plant(msgid: u32) -> bool {
    matches!(msgid, HIL_SENSOR | HIL_GPS | HIL_STATE_QUATERNION)
}

/// A frame we send to the plant (one whole frame, as `BoardOutput::to_plant` holds) is logged.
pub fn logged_to_plant(frame: &[u8]) -> bool {
    frame_msgid(frame) == Some(HIL_ACTUATOR_CONTROLS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{encode_v1, encode_v2};
    use mavlink::dialects::common::{MavMessage, HEARTBEAT_DATA, HIL_ACTUATOR_CONTROLS_DATA, HIL_SENSOR_DATA};
    use mavlink::Message;

    #[test]
    fn actuator_replies_are_logged_heartbeats_are_not() {
        let act = MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA::default());
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        assert_eq!(act.message_id(), HIL_ACTUATOR_CONTROLS);
        assert!(logged_to_plant(&encode_v2(1, 1, 0, &act)));
        assert!(logged_to_plant(&encode_v1(1, 1, 0, &act)));
        assert!(!logged_to_plant(&encode_v2(1, 1, 0, &hb)));
        assert!(!logged_to_plant(&[0xFD, 1, 2]), "too short for a header");
        assert!(!logged_to_plant(&encode_v2(1, 1, 0, &MavMessage::HIL_SENSOR(HIL_SENSOR_DATA::default()))));
        assert_eq!(frame_msgid(&encode_v2(1, 1, 0, &MavMessage::HIL_SENSOR(HIL_SENSOR_DATA::default()))), Some(HIL_SENSOR));
    }

    #[test]
    fn the_sensor_side_is_logged() {
        for (id, logged) in [(HIL_SENSOR, true), (HIL_GPS, true), (HIL_STATE_QUATERNION, true), (0, false), (HIL_ACTUATOR_CONTROLS, false)] {
            assert_eq!(logged_from_plant(id), logged, "{id}");
        }
    }
}
