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
//!
//! Files: `report.rs` (what an evaluation takes and gives), `protocol.rs`, `tables.rs`,
//! `proofs.rs`.

mod proofs;
mod protocol;
mod report;
mod tables;

pub use crate::metrics::{Metrics, Summary};
pub use protocol::{EvalRequest, evaluate, evaluate_font, holdout_split};
pub use report::{CharResult, EvalOptions, EvalPlacer, EvalReport, LayoutRow, Tail, TailChar};
