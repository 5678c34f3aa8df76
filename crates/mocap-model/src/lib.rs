//! mocap-model (being implemented).
