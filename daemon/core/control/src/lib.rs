//! Control layer of the flight core: synthesised discrete controllers and the LPV plant models they were designed for.
