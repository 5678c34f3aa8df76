//! mocap-synth (being implemented).
