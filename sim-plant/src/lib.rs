//! Simulated AkroHeli plant (pure library: no I/O, no clocks; time is an argument).
