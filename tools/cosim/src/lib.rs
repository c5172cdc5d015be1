//! Co-simulation master.
