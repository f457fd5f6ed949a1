//! `tnt-track`: the TrackletNet Tracker's stages, from public detections to trajectories.
//!
//! detections → [`tracklet`] (frame-to-frame links behind a [`motion::MotionModel`]) → [`graph`]
//! (neighbours and conflicts) → [`cost`] (one cost per edge, computed up front) → [`cluster`]
//! (least-cost one-to-one links, or the five-move greedy search) → [`reunite`] (people who stood still
//! while hidden) → [`trajectory`] (interpolation, MOTChallenge records).
#![warn(missing_docs)]

pub mod appearance;
pub mod appsim;
pub mod camera;
pub mod cluster;
pub mod config;
pub mod cost;
pub mod detections;
pub mod edges;
pub mod egomotion;
pub mod error;
pub mod graph;
pub mod linear;
pub mod links;
pub mod motion;
pub mod pipeline;
pub mod reunite;
pub use tnt_mot::rng;
pub mod synthetic;
pub mod tracklet;
pub mod training;
pub mod trajectory;
pub mod window;

pub use config::TrackerConfig;
pub use error::TrackError;
pub use pipeline::{
    read_embeddings, track, used_detections, CameraSource, RunStats, Sequence, TrackOutput,
};
