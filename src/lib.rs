//! fontcomplete: complete a Chinese font with ideographs composed from its own components.
//!
//! Data flows one way, and the modules follow it:
//!
//! ```text
//! font (read the source) ─┐
//! ids (decomposition table) ─→ plan (what is missing and buildable, in dependency order, within
//!                               the glyph budget) ─→ place (a Placer: CAR, geometric, naive)
//!                               ─→ compose (transform outlines) ─→ write (font tables)
//! ```
//!
//! `raster` turns outlines into images for the CAR model (`car`) and for `eval`.

pub mod error;
pub mod font;
pub mod ids;
pub mod layout;
pub mod place;
pub mod plan;
pub mod raster;
pub mod car;
pub mod compose;
pub mod write;
pub mod pipeline;
pub mod report;
pub mod proof;
pub mod metrics;
pub mod eval;

pub use error::{Error, Result};
