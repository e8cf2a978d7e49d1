//! `fontcomplete eval`: how well the placers rebuild characters the font already has.
//!
//! **Protocol** (`protocol.rs`). The font's compositions (characters it has together with a
//! single-level decomposition whose parts it also has, [`crate::plan::compositions_in`]) are
//! grouped by layout class (NL01, NL02, NL03, NL04, NL05) and each class is split with
//! [`crate::car::data::split`] at the given seed and fraction (default seed 30, 20 %): exactly the
//! split `fontcomplete train` makes for that class (its `layout_data`), so on the training font the
//! held-out characters were never trained on. A held-out character is kept only when none of its
//! parts is itself held out (its components stay in the font). Optionally a deterministic sample is
//! taken per layout (the first `--max-per-layout` of the shuffled split order).
//!
//! The kept characters are removed from the font's character set and rebuilt through the same
//! path as completion: [`crate::plan::plan_with`] over the reduced `have` map with
//! `PlanOptions { chars: Some(held_out), .. }`, then [`crate::compose::compose`] with each placer.
//! The planner may pick another decomposition than the held-out one (another candidate sequence,
//! or a recursive build): such characters are evaluated all the same and counted (`diff`).
//! The geometric placer is fitted on the training split only. The glyph budget does not apply
//! (eval writes no font).
//!
//! **Metrics** ([`crate::metrics`]), per character, on the generated and the real glyph rasterised
//! in the em box at `size × size` pixels ([`crate::raster::rasterize_em`], anti-aliased, values in
//! [0, 1], 1 = ink): MAE, RMSE (per layout `sqrt(mean over characters of the mean squared pixel
//! error)`), ink IoU and chamfer distance in pixels at the stated size.
//!
//! Layout figures are means over the layout's characters (`tables.rs`); every placer is measured on
//! the same characters in the same run (a placer without a model for a layout, e.g. CAR without an
//! NL03 model, is reported as not measured for it). `proofs.rs` draws the proof sheets.

use std::collections::{BTreeMap, HashSet};
use std::path::PathBuf;

use serde::Serialize;

use crate::compose;
use crate::ids::Region;
use crate::layout::Layout;
use crate::place::Placer;

mod proofs;
mod protocol;
mod tables;

// removed when main.rs uses cli::eval and cli::train: the command-line modules, compiled into the
// library so that `fontcomplete::eval::main` and `fontcomplete::car::train::TrainArgs` keep working.
#[doc(hidden)]
pub mod cli_shim;
// removed when main.rs uses cli::eval
#[doc(hidden)]
pub use cli_shim::eval::EvalArgs;

pub use crate::metrics::{Metrics, Summary};
pub use protocol::{EvalRequest, evaluate, evaluate_font, holdout_split};

/// What to evaluate (the library form of the arguments).
#[derive(Debug, Clone)]
pub struct EvalOptions {
    pub region: Region,
    pub holdout: f64,
    pub seed: u64,
    pub layouts: Option<Vec<String>>,
    pub max_per_layout: Option<usize>,
    pub size: usize,
    /// How parts are composed (as in completion).
    pub compose: compose::ComposeOptions,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions { region: Region::default(), holdout: 0.2, seed: 30, layouts: None, max_per_layout: None, size: 64, compose: Default::default() }
    }
}

/// A placer under evaluation, with the layouts it really handles (others are not measured).
pub struct EvalPlacer {
    pub name: String,
    pub placer: Box<dyn Placer>,
    /// Layouts the placer has a method for; `None`: all.
    pub covers: Option<HashSet<Layout>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct CharResult {
    pub ch: char,
    /// Layout code of the held-out composition ("NL01", "NL03-Full", ...).
    pub layout: String,
    /// The held-out composition, e.g. `⿰女子`.
    pub held_out: String,
    /// The sequence the plan built, when it built the character.
    pub planned: Option<String>,
    /// The plan used another decomposition than the held-out one.
    pub different: bool,
    /// Per placer (same order as `EvalReport::placers`): `None` when not built or not covered.
    pub metrics: Vec<Option<Metrics>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct LayoutRow {
    /// "NL01", "NL03-Full", ..., "NL03" (all variants) or "all".
    pub layout: String,
    /// Held-out characters evaluated in this row.
    pub count: usize,
    /// Of which built with another decomposition than the held-out one.
    pub different: usize,
    /// Of which the plan could not build (no figures).
    pub unbuilt: usize,
    /// Placer name → figures.
    pub placers: BTreeMap<String, Summary>,
}

#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    pub font: PathBuf,
    pub index: u32,
    /// Raster size in pixels (em box → size × size) of every figure.
    pub size: usize,
    pub holdout: f64,
    pub seed: u64,
    pub placers: Vec<String>,
    /// Where the CAR models come from ("NL01=models/car-nl01.safetensors", ...), when CAR runs.
    pub car_models: Vec<String>,
    /// Stroke compensation the glyphs were composed with.
    pub stroke_compensation: f64,
    /// Compositions of the font (all layouts) / in the training split / held out by the split.
    pub compositions: usize,
    pub train: usize,
    pub held_out: usize,
    /// Held-out characters dropped because one of their parts is held out too.
    pub nested: usize,
    /// Characters evaluated (after the layout filter and --max-per-layout).
    pub evaluated: usize,
    pub rows: Vec<LayoutRow>,
    pub chars: Vec<CharResult>,
    pub seconds: f64,
    /// Remarks for the user about how the run was set up (e.g. a placer left out), not part of
    /// the report's figures.
    #[serde(skip)]
    pub notes: Vec<String>,
}

// removed when main.rs uses cli::eval
#[doc(hidden)]
pub fn main(a: &EvalArgs) -> crate::Result<u8> {
    cli_shim::eval::run(a.clone())
}
