//! Environment lighting: lat-long radiance maps (`map.rs`).

mod map;

pub use map::{direction_of, uv_of, LatLong};
