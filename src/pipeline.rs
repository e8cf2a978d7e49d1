//! The completion pipeline, in one place: plan → place → compose → build the font's tables.
//!
//! Every caller goes through here — completion and companion fonts (`crate::job`, which the CLI
//! calls), `eval` (held-out characters), the fuzz target and the tests — so what is measured is
//! what is shipped.
//!
//! [`complete`] is the one-call form. A [`Pipeline`] holds what several passes over the same font
//! share: the characters it has, its compositions (the data every fitted placer learns from;
//! finding them draws every glyph), the geometric placer fitted on them (every other placer's
//! fallback or prior) and each placer once built, so that `-o` with `--split-output`, or `eval`
//! with several placers, fits and loads nothing twice.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use skrifa::GlyphId;

use crate::car::CarPlacer;
use crate::compose::{self, ComposeOptions, ComposedGlyph};
use crate::error::{Error, Result};
use crate::font::SourceFont;
use crate::ids::{IdsTable, Region};
use crate::layout::Layout;
use crate::place::harvest::Prescribed;
use crate::place::{GeometricPlacer, HarvestPlacer, NaivePlacer, PerLayout, Placer};
use crate::plan::{self, Composition, Distrusted, Plan, PlanOptions};
use crate::rebuild;
use crate::write::{self, WriteOptions, WriteSummary};

/// The placers `fontcomplete --placer` offers; `auto` is the default.
pub const PLACERS: &[&str] = &["auto", "harvest", "car", "geometric", "naive"];

/// What to complete and how.
#[derive(Debug, Clone)]
pub struct Options {
    /// Which characters (region, --chars, --blocks, --max-new).
    pub plan: PlanOptions,
    /// One of [`PLACERS`].
    pub placer: String,
    /// CAR model files replacing the built-in model of their layout class (`--model`).
    pub models: Vec<PathBuf>,
    pub compose: ComposeOptions,
    /// How to write the font; `None`: compose only, build no tables (and no glyph budget applies:
    /// `eval` rebuilds characters the font has).
    pub write: Option<WriteOptions>,
    /// Stop after the plan (`--dry-run`).
    pub plan_only: bool,
    /// Self-check every new glyph (`crate::check`; the report's scores).
    pub check: bool,
    /// Leave out new characters whose self-check score is below this (`--min-score`).
    pub min_score: Option<f64>,
    /// Rank down (or skip) sequences whose part-in-slot the font's own characters are not rebuilt
    /// from (`crate::rebuild`; `--no-rebuild-test` turns it off).
    pub rebuild_test: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options { plan: PlanOptions::default(), placer: "auto".into(), models: Vec::new(), compose: ComposeOptions::default(), write: Some(WriteOptions::default()), plan_only: false, check: true, min_score: None, rebuild_test: true }
    }
}

/// Wall time of each stage, for the log and the report.
#[derive(Debug, Default, Clone)]
pub struct Stages {
    laps: Vec<(&'static str, Duration)>,
    last: Option<Instant>,
}

impl Stages {
    pub fn start() -> Stages {
        Stages { laps: Vec::new(), last: Some(Instant::now()) }
    }
    /// Ends the stage `name` (it began at the previous lap or at `start`).
    pub fn lap(&mut self, name: &'static str) {
        let now = Instant::now();
        if let Some(t) = self.last.replace(now) {
            self.laps.push((name, now - t));
        }
    }
    /// Appends the stages of `other` (run after this one's last lap); the next lap starts now.
    pub fn extend(&mut self, other: &Stages) {
        self.laps.extend(other.laps.iter().cloned());
        self.last = Some(Instant::now());
    }
    /// Milliseconds per stage (the report's `timings_ms`; a stage run twice counts both).
    pub fn map(&self) -> BTreeMap<String, u64> {
        let mut m = BTreeMap::new();
        for (k, d) in &self.laps {
            *m.entry(k.to_string()).or_default() += d.as_millis() as u64;
        }
        m
    }
    /// "3.1s (plan 0.20s, placer 0.50s, …)".
    pub fn line(&self) -> String {
        let total: f64 = self.laps.iter().map(|(_, d)| d.as_secs_f64()).sum();
        let parts: Vec<String> = self.laps.iter().map(|(k, d)| format!("{k} {:.2}s", d.as_secs_f64())).collect();
        format!("{total:.1}s ({})", parts.join(", "))
    }
}

/// Which pass of [`crate::job::run`] is about to run ([`Observer::pass`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct PassInfo {
    /// The companion font's pass.
    pub companion: bool,
    /// A companion font takes what this pass leaves out (so that is not worth a warning).
    pub companion_follows: bool,
    /// The pass builds given characters (`--chars`, or what the main output left out).
    pub requested: bool,
}

/// What a caller may want to see while the pipeline runs (the CLI logs the plan and draws a
/// progress bar). Every method has a silent default.
pub trait Observer: Sync {
    /// A pass of [`crate::job::run`] begins (the main output's or the companion's).
    fn pass(&self, _pass: &PassInfo) {}
    /// The plan is made; composition starts next (unless it is empty or `plan_only`).
    fn planned(&self, _plan: &Plan) {}
    /// Items composed so far, of `total`.
    fn composing(&self, _done: usize, _total: usize) {}
    /// The pass of [`crate::job::run`] begun last is over (or failed).
    fn pass_done(&self) {}
}

/// The silent observer.
pub struct Quiet;
impl Observer for Quiet {}

/// The result of a completion.
pub struct Completed {
    pub plan: Plan,
    /// One per plan item, in plan order (empty when nothing was composed).
    pub glyphs: Vec<ComposedGlyph>,
    /// Name of the placer that placed the parts (the requested name when none was built).
    pub placer: String,
    /// The completed font and what the writer did; `None` when nothing was written (empty plan,
    /// `plan_only`, or `Options::write` is `None`).
    pub font: Option<(Vec<u8>, WriteSummary)>,
    /// Stages run: plan, placer, place+compose, build.
    pub stages: Stages,
    /// A variable font's masters: how they were drawn (`crate::vary`).
    pub masters: Option<crate::vary::MasterCounts>,
}

/// Completes `font` with the built-in decomposition table: the one-call form of [`Pipeline`].
pub fn complete(font: &SourceFont, opts: &Options) -> Result<Completed> {
    Pipeline::new(font, IdsTable::builtin(), opts.plan.region).complete(opts, &Quiet)
}

/// What passes over one font share (module docs).
pub struct Pipeline<'a> {
    pub font: &'a SourceFont,
    pub table: &'a IdsTable,
    /// The characters the font has, with an outline (`plan::inked_chars`).
    pub have: BTreeMap<char, GlyphId>,
    region: Region,
    /// The compositions placers are fitted on: the font's own, or eval's training split.
    comps: OnceLock<Vec<Composition>>,
    geometric: OnceLock<GeometricPlacer>,
    /// The harvest (geometric fallback), harvested once: `auto` and the rebuild test share its forms.
    harvest: OnceLock<HarvestPlacer>,
    /// [`Pipeline::compositions`] and their three-part readings (`plan::three_part_compositions`).
    fitted: OnceLock<Vec<Composition>>,
    distrusted: Mutex<HashMap<&'static str, Arc<Distrusted>>>,
    placers: Mutex<HashMap<PlacerKey, Arc<dyn Placer>>>,
    /// Forms the harvest placers take as chosen (a variable font's master pass: the default's).
    prescribed: Option<Arc<Prescribed>>,
}

/// A built placer's name and CAR model files.
type PlacerKey = (String, Vec<PathBuf>);

impl<'a> Pipeline<'a> {
    /// A pipeline over everything the font has.
    pub fn new(font: &'a SourceFont, table: &'a IdsTable, region: Region) -> Pipeline<'a> {
        Pipeline::with_chars(font, table, region, plan::inked_chars(font))
    }

    /// A pipeline over the characters the font has given by `have` (computed by the caller).
    pub fn with_chars(font: &'a SourceFont, table: &'a IdsTable, region: Region, have: BTreeMap<char, GlyphId>) -> Pipeline<'a> {
        Pipeline { font, table, have, region, comps: OnceLock::new(), geometric: OnceLock::new(), harvest: OnceLock::new(), fitted: OnceLock::new(), distrusted: Mutex::new(HashMap::new()), placers: Mutex::new(HashMap::new()), prescribed: None }
    }

    /// A pipeline that plans as if the font had only `have`, with placers fitted on `comps`:
    /// `eval` hides held-out characters and fits on the training split.
    pub fn held_out(font: &'a SourceFont, table: &'a IdsTable, region: Region, have: BTreeMap<char, GlyphId>, comps: Vec<Composition>) -> Pipeline<'a> {
        let p = Pipeline::with_chars(font, table, region, have);
        let _ = p.comps.set(comps);
        p
    }

    /// The compositions placers are fitted on (computed on first use).
    pub fn compositions(&self) -> &[Composition] {
        self.comps.get_or_init(|| plan::compositions_in(&self.have, self.table, self.region))
    }

    /// What the geometric and harvest placers are fitted on: the compositions, and those read as
    /// three-part compositions of their leaves (湖 ⿰氵胡 also as ⿲氵古月), so that the three-part
    /// slots are learned from every character drawn in three columns or rows, not only from the
    /// few whose own sequence is ⿲ or ⿳.
    fn fitted_compositions(&self) -> &[Composition] {
        self.fitted.get_or_init(|| {
            let mut v = self.compositions().to_vec();
            v.extend(plan::three_part_compositions(self.compositions(), true));
            v
        })
    }

    /// The geometric placer fitted on [`Pipeline::fitted_compositions`] (fitted once).
    pub fn geometric(&self) -> &GeometricPlacer {
        self.geometric.get_or_init(|| GeometricPlacer::from_compositions(self.font, self.fitted_compositions(), self.font.em_box()))
    }

    /// The slots the font's own characters are not rebuilt from when completing with `placer`
    /// (`crate::rebuild`). The font's compositions are rebuilt by the harvest placer (geometric
    /// fallback; each character's own glyph is never a source) for `auto` and `harvest`, whose
    /// glyphs are mostly harvested forms, and by the geometric placer for the others (CAR's prior).
    /// CAR itself is not run: over every composition it would cost more than the completion.
    /// Measured once per rebuild placer, with the first caller's composition options.
    pub fn distrusted(&self, placer: &str, compose: &ComposeOptions) -> Result<Arc<Distrusted>> {
        let by = if matches!(placer, "auto" | "harvest") { "harvest" } else { "geometric" };
        if let Some(d) = self.distrusted.lock().map_err(|_| Error::Internal("rebuild cache poisoned".into()))?.get(by) {
            return Ok(d.clone());
        }
        let rebuilder: &dyn Placer = if by == "harvest" { self.harvest() } else { self.geometric() };
        let d = Arc::new(rebuild::distrusted(self.font, self.compositions(), rebuilder, compose)?);
        self.distrusted.lock().map_err(|_| Error::Internal("rebuild cache poisoned".into()))?.insert(by, d.clone());
        Ok(d)
    }

    /// The harvest placer with the geometric fallback, its forms harvested from
    /// [`Pipeline::fitted_compositions`] once.
    fn harvest(&self) -> &HarvestPlacer {
        self.harvest.get_or_init(|| {
            let lacking = plan::lacking_compositions(&self.have, self.table, self.region);
            let h = HarvestPlacer::from_compositions_lacking(self.font, self.fitted_compositions(), &lacking, self.font.em_box(), Box::new(self.geometric().clone()));
            match &self.prescribed {
                Some(p) => h.with_prescribed(p.clone()),
                None => h,
            }
        })
    }

    /// The plan for `opts`. The glyph budget is the output's: a companion font holds .notdef, a
    /// space and a no-break space, and the new glyphs; without a written font there is none.
    pub fn plan(&self, opts: &Options) -> Result<Plan> {
        let num_glyphs = opts.write.as_ref().map_or(0, |w| write::glyphs_kept(self.font, w));
        let mut plan_opts = opts.plan.clone();
        if opts.rebuild_test && plan_opts.distrusted.is_none() {
            plan_opts.distrusted = Some(self.distrusted(&opts.placer, &opts.compose)?);
        }
        // The parts the font lacks but draws around its own characters are drawn by their cut
        // with the placers that draw harvested forms (the cut is one). Not for a variable font:
        // a cut of the default has no masters.
        if plan_opts.cut.is_none() && matches!(opts.placer.as_str(), "auto" | "harvest") && self.font.design_space().is_none() {
            plan_opts.cut = Some(self.harvest().cut_parts());
        }
        // Glyph names: a font that has them keeps them (post format 2 names at most 65,277
        // glyphs besides the standard names), unless the user prefers every glyph id.
        let room = opts.write.as_ref().and_then(|w| write::names_room(self.font, w));
        if let Some(room) = room {
            plan_opts.max_new = Some(plan_opts.max_new.map_or(room, |m| m.min(room)));
        }
        let plan = plan::plan_with(&self.have, num_glyphs, self.table, &plan_opts)?;
        if let Some(room) = room.filter(|&r| r < plan.budget && opts.plan.max_new.is_none_or(|m| r < m) && !plan.left_out.is_empty()) {
            log::info!(
                "glyph names: post format 2 can name {room} more glyphs ({} glyph ids are free): the characters past that are left out to keep the names (--drop-glyph-names uses every glyph id and writes no names)",
                plan.budget
            );
        }
        Ok(plan)
    }

    /// The placer `name` with CAR model files `models`, built on first use and shared after.
    pub fn placer(&self, name: &str, models: &[PathBuf]) -> Result<Arc<dyn Placer>> {
        let key = (name.to_string(), models.to_vec());
        if let Some(p) = self.placers.lock().map_err(|_| Error::Internal("placer cache poisoned".into()))?.get(&key) {
            return Ok(p.clone());
        }
        let p: Arc<dyn Placer> = Arc::from(self.build_placer(name, models)?);
        self.placers.lock().map_err(|_| Error::Internal("placer cache poisoned".into()))?.insert(key, p.clone());
        Ok(p)
    }

    /// The placer `name`; every one but `naive` is fitted on [`Pipeline::compositions`] (found
    /// only when needed: it draws every glyph).
    fn build_placer(&self, name: &str, models: &[PathBuf]) -> Result<Box<dyn Placer>> {
        Ok(match name {
            "naive" => Box::new(NaivePlacer),
            "geometric" => Box::new(self.geometric().clone()),
            "harvest" => Box::new(self.harvest().with_fallback(Box::new(self.geometric().clone()))),
            // The default: positional forms harvested from the font's own characters beat every
            // affine placer on NL01, NL02 and NL03 on all fonts measured (docs/results.md), so
            // `auto` is harvest; the parts it has no form for go to CAR, which beats the geometric
            // placer.
            "auto" => {
                // The CAR placer `--placer car` means, shared from the cache: a pass or an eval
                // that also uses `car` (or checks `geometric` against it) builds and feeds one
                // CAR, not two.
                let fallback = Box::new(Shared(self.placer("car", models)?));
                let h = self.harvest().with_fallback(fallback);
                Box::new(PerLayout::new("auto (harvest, car fallback)".to_string(), vec![Box::new(h)], |_| 0))
            }
            "car" => car_or_geometric(car_placer(models, self.geometric().clone())?, self.geometric().clone()),
            other => return Err(unknown_placer(other)),
        })
    }

    /// The self-check's reference for placer `name` (`crate::check`): a second opinion built from
    /// other evidence — the fallback of the harvest placers (CAR for `auto`, geometric for
    /// `harvest`: they hand its placements over themselves), the geometric placer for CAR, CAR for
    /// geometric; none for `naive`.
    pub fn reference(&self, name: &str, models: &[PathBuf]) -> Result<Option<Arc<dyn Placer>>> {
        Ok(match name {
            "geometric" => Some(self.placer("car", models)?),
            "auto" | "car" | "harvest" => Some(self.placer("geometric", models)?),
            _ => None,
        })
    }

    /// Places and composes every item of `plan` with `placer`; with a `reference`, every glyph is
    /// self-checked against it.
    pub fn compose(&self, plan: &Plan, placer: &dyn Placer, reference: Option<&dyn Placer>, opts: &ComposeOptions, observer: &dyn Observer) -> Result<Vec<ComposedGlyph>> {
        compose::compose_with(self.font, plan, placer, reference, self.font.em_box(), opts, &|done, total| observer.composing(done, total))
    }

    /// A variable font's masters of `glyphs` (`plan` composed with `placer`): `plan` composed
    /// again at each master with the default's forms (`compose_at`), and the glyphs' masters
    /// taken from there or drawn with the default's placement (`vary::add_masters`). `None` for
    /// a static font (or one whose glyphs do not vary). `font_frame`: `glyphs` have the font's
    /// slant put back (a completion), else they are upright (eval). `peaks_only`: masters at the
    /// font's own peaks only (`WriteOptions::peak_masters`).
    #[allow(clippy::too_many_arguments)]
    pub fn add_masters(&self, plan: &Plan, glyphs: &mut [ComposedGlyph], name: &str, models: &[PathBuf], compose: &ComposeOptions, font_frame: bool, peaks_only: bool) -> Result<Option<crate::vary::MasterCounts>> {
        let Some(space) = self.font.design_space().filter(|s| !s.regions.is_empty()).map(|s| s.for_masters(peaks_only)) else { return Ok(None) };
        let space = &space;
        // The default's choice of forms, for every request as composition asked it.
        let prescribed: Arc<Prescribed> = Arc::new(
            glyphs
                .iter()
                .map(|g| {
                    let it = &plan.items[g.item];
                    ((it.layout, it.parts.iter().map(|p| p.ch).collect(), it.target), g.harvested_from.clone())
                })
                .collect(),
        );
        let slant = if font_frame { self.font.slant() } else { 0.0 };
        let mut run_at = |coords: &[read_fonts::types::F2Dot14]| -> Result<Vec<ComposedGlyph>> {
            let view = self.font.at_location(coords);
            let mut p = Pipeline::held_out(&view, self.table, self.region, self.have.clone(), self.compositions().to_vec());
            p.prescribed = Some(prescribed.clone());
            let placer = p.placer(name, models)?;
            // No self-check at the master: the default's check already chose each glyph's
            // placement (its retries are in the prescribed forms: a glyph the check moved to the
            // fallback's placement has no form there), and a retry at the master would choose
            // again, with other points.
            let mut run = p.compose(plan, placer.as_ref(), None, compose, &Quiet)?;
            compose::to_font_frame(&mut run, slant);
            Ok(run)
        };
        Ok(Some(crate::vary::add_masters(self.font, space, plan, glyphs, &mut run_at, compose, slant)?))
    }

    /// Plan, build (or reuse) the placer, compose, build the font's tables.
    pub fn complete(&self, opts: &Options, observer: &dyn Observer) -> Result<Completed> {
        let mut stages = Stages::start();
        let plan = self.plan(opts)?;
        stages.lap("plan");
        observer.planned(&plan);
        let mut done = Completed { plan, glyphs: Vec::new(), placer: opts.placer.clone(), font: None, stages, masters: None };
        if opts.plan_only {
            return Ok(done);
        }
        if done.plan.items.is_empty() {
            // Nothing to build: the main output is still written (the source's glyphs, with what
            // the writer always sets, e.g. a new family name), so that the next step of a release
            // pipeline finds its file. A companion font of .notdef alone is not.
            if let Some(w) = opts.write.as_ref().filter(|w| !w.companion) {
                done.font = Some(write::build_font(self.font, &done.plan, &done.glyphs, w)?);
                done.stages.lap("build");
            }
            return Ok(done);
        }
        if self.font.design_space().is_some() && opts.write.as_ref().is_some_and(|w| w.companion) {
            return Err(variable_companion(self.font));
        }
        let placer = self.placer(&opts.placer, &opts.models)?;
        done.stages.lap("placer");
        done.placer = placer.name().to_string();
        let reference = if opts.check { self.reference(&opts.placer, &opts.models)? } else { None };
        // Refused before composing: nothing to gate on without a check.
        if opts.min_score.is_some() && reference.is_none() {
            return Err(Error::Usage(format!("--min-score: the '{}' placer has no self-check", opts.placer)));
        }
        done.glyphs = self.compose(&done.plan, placer.as_ref(), reference.as_deref(), &opts.compose, observer)?;
        // Composed upright; the font's slant back for everything after (writer, report, proofs).
        compose::to_font_frame(&mut done.glyphs, self.font.slant());
        done.stages.lap("place+compose");
        // A part drawn as a speck, or parts lying on each other, read as another character or
        // as none: worse than no glyph.
        let illegible = compose::leave_out_illegible(&mut done.plan, &mut done.glyphs, self.font.num_glyphs);
        if illegible > 0 {
            let skipped = &done.plan.skipped[done.plan.skipped.len() - illegible..];
            let some: String = skipped.iter().take(12).map(|s| s.ch).collect();
            let more = if illegible > 12 { " …" } else { "" };
            log::warn!("{illegible} new characters left out, a part too small to read or parts on each other: {some}{more} (--report lists them as skipped)");
        }
        if let Some(min) = opts.min_score {
            compose::leave_out_below(&mut done.plan, &mut done.glyphs, self.font.num_glyphs, min);
        }
        // A variable font: the same plan composed at each master (`crate::vary`).
        let peaks_only = opts.write.as_ref().is_some_and(|w| w.peak_masters);
        if let Some(counts) = self.add_masters(&done.plan, &mut done.glyphs, &opts.placer, &opts.models, &opts.compose, true, peaks_only)? {
            log::info!("masters: {} glyph masters placed at their master, {} with the default's placement (other forms or points there)", counts.placed_at_master, counts.default_placement);
            done.masters = Some(counts);
            done.stages.lap("masters");
        }
        if let Some(w) = &opts.write {
            // Shared forms (`--compact`) take glyph ids, known only once composed: the last
            // characters of the plan make room for them. Leaving characters out also drops the
            // forms only they shared, so each round leaves out half of what is over (at least
            // one), not to overshoot.
            let cap = write::names_room(self.font, w).map_or(done.plan.budget, |r| r.min(done.plan.budget));
            let mut left = 0;
            loop {
                let encoded = done.glyphs.iter().filter(|g| g.gid.is_some()).count();
                let forms = write::forms_needed(self.font, &done.glyphs, w);
                let over = (encoded + forms).saturating_sub(cap);
                if over == 0 {
                    if left > 0 {
                        log::warn!("shared forms: {left} more characters left out to give {forms} forms a glyph each");
                    }
                    break;
                }
                let n = over.div_ceil(2);
                compose::leave_out_last(&mut done.plan, &mut done.glyphs, self.font.num_glyphs, n);
                left += n;
            }
            done.font = Some(write::build_font(self.font, &done.plan, &done.glyphs, w)?);
            write::to_companion_ids(self.font, w, &mut done.glyphs);
            done.stages.lap("build");
        }
        Ok(done)
    }
}

/// A companion font of a variable font is not written yet: refused by [`crate::job::run`] before
/// any work, and here for a caller of the pipeline alone.
pub(crate) fn variable_companion(font: &SourceFont) -> Error {
    Error::unsupported(&font.path, "--split-output is not supported for variable fonts yet (write the completed variable font with -o)")
}

fn unknown_placer(name: &str) -> Error {
    Error::Usage(format!("unknown placer '{name}' (expected one of {})", PLACERS.join(", ")))
}

/// The CAR placer: the given model files replace the built-in model of their layout class; `prior`
/// (the geometric placer fitted on the font being completed) is the prior of prior-framed models.
pub fn car_placer(models: &[PathBuf], prior: GeometricPlacer) -> Result<CarPlacer> {
    let car = if models.is_empty() { CarPlacer::builtin()? } else { CarPlacer::from_files(models)? };
    Ok(car.with_prior(prior))
}

/// The layouts CAR has a model for with these model files (eval measures `car` on those only),
/// and where the models come from; `None` when no model covers any multi-part layout.
pub fn car_coverage(models: &[PathBuf]) -> Result<Option<(HashSet<Layout>, Vec<String>)>> {
    let car = if models.is_empty() { CarPlacer::builtin()? } else { CarPlacer::from_files(models)? };
    let covers: HashSet<Layout> = Layout::all().into_iter().filter(|&l| car.has_layout(l)).collect();
    let any = covers.iter().any(|&l| l != Layout::Single);
    Ok(any.then(|| (covers, car.sources().to_vec())))
}

/// A placer shared with the pipeline's cache, used inside another placer.
struct Shared(Arc<dyn Placer>);

impl Placer for Shared {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn place(&self, em: kurbo::Rect, requests: &[crate::place::PlaceRequest<'_>]) -> Result<Vec<Vec<kurbo::Affine>>> {
        self.0.place(em, requests)
    }
    fn place_forms(&self, em: kurbo::Rect, requests: &[crate::place::PlaceRequest<'_>]) -> Result<Vec<Vec<crate::place::Placed>>> {
        self.0.place_forms(em, requests)
    }
    fn fallback(&self) -> Option<&dyn Placer> {
        self.0.fallback()
    }
}

/// CAR where a model exists for the layout class, geometric elsewhere.
pub(crate) fn car_or_geometric(car: CarPlacer, geometric: GeometricPlacer) -> Box<dyn Placer> {
    let covered: Vec<Layout> = Layout::all().into_iter().filter(|l| car.has_layout(*l)).collect();
    Box::new(PerLayout::new("car (geometric where no model)", vec![Box::new(car), Box::new(geometric)], move |l| if covered.contains(&l) { 0 } else { 1 }))
}
