//! Closed-loop scenario tests live in `tests/tests/`; this library holds shared scenario helpers.
