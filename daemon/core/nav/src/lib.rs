//! Navigation layer of the flight core: GPS/INS error-state EKF.
