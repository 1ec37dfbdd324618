//! Lockstep harness: plant and flight core stepped together in one process (no I/O in the loop).
