//! mocap-features (being implemented).
