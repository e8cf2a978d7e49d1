//! What an evaluation takes (options, placers) and gives (per-character results, rows, the report).

use std::collections::{BTreeMap, HashSet};
use std::path::PathBuf;
use std::sync::Arc;

use serde::Serialize;

use crate::check::Check;
use crate::compose;
use crate::ids::Region;
use crate::layout::Layout;
use crate::metrics::{Metrics, Summary};
use crate::place::Placer;
use crate::plan::Composition;

/// What to evaluate (the library form of the arguments).
#[derive(Debug, Clone)]
pub struct EvalOptions {
    pub region: Region,
    pub holdout: f64,
    pub seed: u64,
    pub layouts: Option<Vec<String>>,
    pub max_per_layout: Option<usize>,
    /// Also evaluate held-out characters whose parts are held out too, rebuilding those parts
    /// first as completion does (`--nested`); otherwise they are dropped.
    pub nested: bool,
    /// Evaluate the three-part path instead (`--three-part`): every held-out ⿰ (⿱) character one
    /// of whose parts the font composes the same way is rebuilt from the three leaves as ⿲ (⿳) —
    /// 湖 ⿰氵胡 with 胡 ⿰古月 as ⿲氵古月 — and reported in rows NL04 (NL05). A font has tens of
    /// characters whose own sequence is ⿲ or ⿳, and hundreds drawn in three columns or rows.
    pub three_part: bool,
    /// Evaluate the cut parts instead (`--cut-parts`): every character the font has that is the
    /// outer part of at least three of its enclosures around a part it has is removed, and
    /// rebuilt as completion would build it were the font to lack it — drawn by its cut from
    /// those enclosures (`plan::CutPart`) — in rows by the enclosure it is most often outer in.
    pub cut_parts: bool,
    pub size: usize,
    /// How parts are composed (as in completion).
    pub compose: compose::ComposeOptions,
    /// The plan's rebuild test (`crate::rebuild`), as in completion; on the training split.
    pub rebuild_test: bool,
    /// A variable font: also measure at these locations (user units, `--location wght=400`):
    /// each generated glyph instanced there from its masters (`crate::vary`) against the
    /// designer's glyph drawn there.
    pub locations: Vec<Vec<(String, f32)>>,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions { region: Region::default(), holdout: 0.2, seed: 30, layouts: None, max_per_layout: None, nested: false, three_part: false, cut_parts: false, size: 64, compose: Default::default(), rebuild_test: true, locations: Vec::new() }
    }
}

/// A placer under evaluation, with the layouts it really handles (others are not measured).
pub struct EvalPlacer {
    pub name: String,
    pub placer: Arc<dyn Placer>,
    /// The self-check's reference for this placer (`Pipeline::reference`).
    pub reference: Option<Arc<dyn Placer>>,
    /// Layouts the placer has a method for; `None`: all.
    pub covers: Option<HashSet<Layout>>,
    /// The CAR model files it was built with (a variable font's masters are placed with the same).
    pub models: Vec<PathBuf>,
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
    /// A part is held out too and was rebuilt first (`--nested`).
    pub nested: bool,
    /// Per placer (same order as `EvalReport::placers`): `None` when not built or not covered.
    pub metrics: Vec<Option<Metrics>>,
    /// Per placer: the self-check of the glyph it built (`crate::check`), `None` when unchecked.
    pub checks: Vec<Option<Check>>,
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
    /// Placer name → the tail: characters whose chamfer is over 2 % / 4 % of the em.
    pub tail: BTreeMap<String, Tail>,
}

/// The tail of one placer in one row: how many of its characters are far off (a part missing or
/// foreign lands here, however well the rest is placed), as counts and shares of `n`.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Tail {
    pub n: usize,
    /// Chamfer over 2 % of the em (1.28 px at 64 px).
    pub over_2pct: usize,
    /// Chamfer over 4 % of the em (2.56 px at 64 px).
    pub over_4pct: usize,
    pub share_2pct: f64,
    pub share_4pct: f64,
}

/// A held-out character in a placer's tail (`EvalReport::tail`).
#[derive(Debug, Clone, Serialize)]
pub struct TailChar {
    pub ch: char,
    pub layout: String,
    pub held_out: String,
    pub chamfer: f64,
    pub iou: f64,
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
    /// Held-out characters one of whose parts is held out too: dropped, or with `--nested`
    /// evaluated after their parts are rebuilt.
    pub nested: usize,
    pub nested_evaluated: bool,
    /// Characters evaluated (after the layout filter and --max-per-layout).
    pub evaluated: usize,
    pub rows: Vec<LayoutRow>,
    /// Chamfer thresholds of the tail in px: 2 % and 4 % of the em at `size`.
    pub tail_px: [f64; 2],
    /// Placer name → its characters over 2 % of the em, worst first.
    pub tail: BTreeMap<String, Vec<TailChar>>,
    /// Placer name → the held-out characters it drew illegibly (`ComposedGlyph::illegible`: a
    /// part too small to read, `compose::MIN_PART_SIZE`, or parts lying on each other,
    /// `compose::MAX_OVERLAP`): completion leaves them out; they are measured here all the same.
    pub illegible: BTreeMap<String, Vec<char>>,
    pub chars: Vec<CharResult>,
    /// A variable font's figures at each `--location` ("wght=900"), same fields.
    pub locations: Vec<(String, EvalReport)>,
    pub seconds: f64,
    /// Remarks for the user about how the run was set up (e.g. a placer left out), not part of
    /// the report's figures.
    #[serde(skip)]
    pub notes: Vec<String>,
}

/// A held-out character with its composition.
pub(crate) struct Held {
    pub(crate) comp: Composition,
    pub(crate) sequence: String,
}
