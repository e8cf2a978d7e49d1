//! fontcomplete: complete a Chinese font with ideographs composed from its own components.
//!
//! Data flows one way, and the modules follow it:
//!
//! ```text
//! font (read the source) ─┐
//! ids (decomposition table) ─→ plan (what is missing and buildable, in dependency order, within
//!                               the glyph budget) ─→ place (a Placer: harvest, CAR, geometric,
//!                               naive) ─→ compose (transform outlines) ─→ vary (a variable
//!                               font's masters) ─→ write (font tables)
//! ```
//!
//! [`pipeline`] runs that chain: [`pipeline::complete`] (or a [`pipeline::Pipeline`] for several
//! passes over one font) is the one function `eval`, the fuzz target and the tests call; it also
//! decides which placer a name means ([`pipeline::PLACERS`]). [`job::run`] is a whole completion
//! with its files — the main output, a companion font for what does not fit, the report and the
//! proof pages, written together or not at all — and is what the CLI calls. Below them:
//!
//! * [`font`] reads the source face (skrifa / read-fonts; `font::cff` parses CFF for the reader
//!   and the writer alike), [`ids`] the decomposition table, [`layout`] the IDCs and layouts.
//! * [`rebuild`] rebuilds the font's own characters before planning (with [`place`] and
//!   [`compose`]) and hands [`plan`] the parts-in-slots the font does not come back from
//!   (`plan::Distrusted`, a plan option: the plan itself never places anything).
//! * [`plan`], [`place`] (the `Placer` trait and the harvest, geometric and naive placers),
//!   [`car`] (the CAR model: training, and `car::placer::CarPlacer`), [`compose`], [`vary`] (a
//!   glyf + gvar font's new glyphs at each master; `font::design` holds the design space),
//!   [`write`] (one file per table; `write::cff` and `write::truetype` for the outlines,
//!   `write::gvar` for gvar and HVAR).
//! * [`standards`] holds the vendored character-standard lists (GB 18030-2022, 通用规范汉字表,
//!   Big5, …): a plan restricted to one (`PlanOptions::within`) and its coverage, per standard.
//! * [`raster`] turns outlines into images for the model and for [`metrics`]; [`eval`] rebuilds
//!   held-out characters through the pipeline and measures them; [`report`] and [`proof`] describe
//!   a completion.
//!
//! As a library, what `fontcomplete in.otf -o out.otf --split-output ext.otf --report r.json`
//! does:
//!
//! ```no_run
//! use fontcomplete::{font::SourceFont, ids::IdsTable, job, pipeline};
//!
//! let font = SourceFont::open("in.otf", 0)?;
//! let outputs = job::Outputs {
//!     font: Some("out.otf".into()),
//!     companion: Some("ext.otf".into()), // what does not fit in out.otf
//!     report: Some("r.json".into()),
//!     proof: None,
//! };
//! let done = job::run(&font, IdsTable::builtin(), &pipeline::Options::default(), &outputs, &pipeline::Quiet, pipeline::Stages::start())?;
//! for pass in &done.passes {
//!     println!("{:?}: {} new characters", pass.output, pass.plan.summary().new_chars);
//! }
//! # Ok::<(), fontcomplete::Error>(())
//! ```
//!
//! The command line (clap types, logging, the thread pool) is in the binary (`src/main.rs`,
//! `src/cli/`); the library prints nothing to stdout and reports progress through `log`.
//! `python3 scripts/module_cycles.py` checks that no module imports another that imports it back.

pub mod error;
pub mod font;
pub mod ids;
pub mod layout;
pub mod plan;
pub mod standards;
pub mod rebuild;
pub mod raster;
pub mod place;
pub mod car;
pub mod check;
pub mod compose;
pub mod vary;
pub mod write;
pub mod pipeline;
pub mod job;
pub mod metrics;
pub mod report;
pub mod proof;
pub mod eval;

pub use error::{Error, Result};
