//! Trajectory layer of the flight core (thesis ch. 6, 7.2): segments, mission compiler, node storage, reconstruction.
