//! One completion and its files: the main output (what fits in the font), the companion font
//! (what does not fit, or everything), the one report describing both and the proof pages.
//!
//! This is what `fontcomplete in.otf -o out.otf [--split-output ext.otf] [--report r.json]
//! [--proof DIR]` does, as a library call: the CLI parses its arguments into [`Options`] and
//! [`Outputs`] and calls [`run`]. Both passes share one [`Pipeline`] (compositions, fitted
//! placers and the CAR feature cache are built once). Every file goes to a temporary file as soon
//! as it is made and all are renamed into place at the end ([`write::Staged`]): a failure of
//! either pass, or of the report, leaves no output.

use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Arc;

use crate::check;
use crate::error::{Error, Result};
use crate::font::SourceFont;
use crate::ids::IdsTable;
use crate::pipeline::{self, Observer, Options, PassInfo, Pipeline, Stages};
use crate::plan::Plan;
use crate::proof::{self, ProofPages};
use crate::report;
use crate::write::{self, WriteSummary};

/// Where a run's files go. With `font` and `companion` both, the companion takes what the main
/// output leaves out (the glyph budget, `--max-new`); with `companion` alone, everything.
#[derive(Debug, Clone, Default)]
pub struct Outputs {
    /// The completed font (`-o`).
    pub font: Option<PathBuf>,
    /// The companion font (`--split-output`): .notdef and new glyphs only.
    pub companion: Option<PathBuf>,
    /// The JSON report of every pass (`--report`).
    pub report: Option<PathBuf>,
    /// The proof sheets' directory (`--proof`); a companion after a main output has its pages in
    /// `DIR/companion`.
    pub proof: Option<PathBuf>,
}

/// What one pass did. The composed outlines are not kept: two passes' outlines at once would
/// raise a large completion's peak memory by half.
pub struct PassOutcome {
    /// The file this pass writes (none for a dry run without `-o`).
    pub output: Option<PathBuf>,
    pub companion: bool,
    pub plan: Plan,
    /// The placer that placed the parts.
    pub placer: String,
    /// The pass's stages, its font's staging and proof pages included.
    pub stages: Stages,
    /// What the writer did (none when nothing was written).
    pub written: Option<WriteSummary>,
}

/// What a run did; every file it names is in place.
pub struct Outcome {
    /// The main output's pass first (if any), then the companion's.
    pub passes: Vec<PassOutcome>,
    /// The caller's stages (loading), the first pass's and the final `commit`.
    pub stages: Stages,
    /// The proof sheets' index pages written.
    pub proofs: Vec<PathBuf>,
    /// Characters asked for (`Options::plan.chars`) that no output holds: skipped by a pass or
    /// left out of the last (`fontcomplete` exits 3).
    pub unbuilt: bool,
}

/// One pass, its font and proof pages staged: what the report and the outcome need of it.
struct Pass {
    outcome: PassOutcome,
    /// The report's entries (empty without a report).
    generated: Vec<report::Generated>,
    proof: Option<(PathBuf, ProofPages)>,
}

/// Completes `font` into `outputs`. `opts` are the main output's options (its `write` options
/// without `companion`); the companion's pass takes the same with the characters the main one
/// left out. `stages` are the caller's, begun before it loaded the font: the lap `load` ends when
/// the pipeline is made, and they head the report's timings and [`Outcome::stages`].
pub fn run(font: &SourceFont, table: &IdsTable, opts: &Options, outputs: &Outputs, observer: &dyn Observer, mut stages: Stages) -> Result<Outcome> {
    // Refused before any work (a variable font's companion would be found only after the main
    // output is built).
    if outputs.companion.is_some() && !opts.plan_only && font.design_space().is_some() {
        return Err(pipeline::variable_companion(font));
    }
    let pipe = Pipeline::new(font, table, opts.plan.region);
    stages.lap("load");
    let mut staged = write::Staged::new(&font.path);
    let mut passes = Vec::new();
    if outputs.font.is_some() || opts.plan_only {
        let info = PassInfo { companion: false, companion_follows: outputs.companion.is_some(), requested: opts.plan.chars.is_some() };
        passes.push(run_pass(&pipe, opts, info, outputs, &mut staged, outputs.font.clone(), observer)?);
    }
    if let Some(ext) = &outputs.companion {
        let chars = match passes.first().map(|p| &p.outcome.plan.left_out) {
            Some(v) if v.is_empty() => {
                log::info!("{}: everything fits in the main output; no companion font written", ext.display());
                None
            }
            Some(v) => Some(Some(v.clone())),
            None => Some(opts.plan.chars.clone()),
        };
        if let Some(chars) = chars {
            let main_has = passes.first().map(|p| p.outcome.plan.items.iter().filter_map(|i| i.target).collect());
            let c = companion_options(opts, chars, outputs.font.is_some(), main_has);
            let info = PassInfo { companion: true, companion_follows: false, requested: c.plan.chars.is_some() };
            passes.push(run_pass(&pipe, &c, info, outputs, &mut staged, Some(ext.clone()), observer)?);
        }
    }
    // Only characters the caller asked for that no output holds (what the main output leaves
    // out, a companion after it takes).
    let unbuilt = opts.plan.chars.is_some() && passes.last().is_some_and(|last| passes.iter().any(|p| !p.outcome.plan.skipped.is_empty()) || !last.outcome.plan.left_out.is_empty());
    commit(font, opts, outputs, passes, staged, stages, unbuilt)
}

/// The companion pass's options: `chars` (what the main output left out, or the caller's), no
/// `max_new` after a main output (it limits the main output; the companion takes the rest), and
/// what the main pass built (`main_has`) composed inline where the companion needs it as a part.
fn companion_options(main: &Options, chars: Option<Vec<char>>, after_main: bool, main_has: Option<HashSet<char>>) -> Options {
    let mut o = main.clone();
    o.plan.chars = chars;
    o.plan.elsewhere = main_has.map(Arc::new);
    if after_main {
        o.plan.max_new = None;
    }
    if let Some(w) = &mut o.write {
        w.companion = true;
    }
    o
}

/// One completion pass: the pipeline, then the font staged, the proof pages and the report
/// entries made.
fn run_pass(pipe: &Pipeline<'_>, opts: &Options, info: PassInfo, outputs: &Outputs, staged: &mut write::Staged, output: Option<PathBuf>, observer: &dyn Observer) -> Result<Pass> {
    let font = pipe.font;
    observer.pass(&info);
    let done = pipe.complete(opts, observer);
    observer.pass_done();
    let done = done?;
    if done.plan.items.is_empty() {
        let written = if info.companion || output.is_none() { "no output written" } else { "the output is the font with no new glyph" };
        if done.plan.budget == 0 {
            log::info!("{}: the font already has 65,535 glyphs: nothing can be added; {written} (--split-output writes a companion font)", font.path.display());
        } else {
            log::info!("nothing to build; {written}");
        }
    }
    let mut stages = done.stages;
    let (mut written, mut proof) = (None, None);
    if let (Some(out), Some((bytes, summary))) = (&output, done.font) {
        for w in &summary.warnings {
            log::warn!("{w}");
        }
        let checked: Vec<f64> = done.glyphs.iter().filter(|g| g.gid.is_some()).filter_map(|g| g.check.map(|k| k.score)).collect();
        if !checked.is_empty() {
            let flagged = checked.iter().filter(|&&s| s < check::FLAG_BELOW).count();
            let which = if info.companion { "new glyphs of the companion font" } else { "new glyphs" };
            log::info!("self-check: {flagged} of {} {which} flagged for review (score below {}; --report lists them, --proof shows them first)", checked.len(), check::FLAG_BELOW);
        }
        staged.add(out, &bytes)?;
        stages.lap("write");
        if let Some(dir) = &outputs.proof {
            // The companion's pages beside the main output's, when there is one.
            let dir = if info.companion && outputs.font.is_some() { dir.join("companion") } else { dir.clone() };
            let drawn = SourceFont::from_bytes(out.clone(), bytes, 0)?;
            // Held (a few small pages) and staged last, so that no directory is made before
            // every output is built.
            let pages = proof::render_proof(&dir, &drawn, &done.plan, &done.glyphs, pipe.compositions(), &done.placer)?;
            stages.lap("proof");
            proof = Some((dir, pages));
        }
        written = Some(summary);
    }
    let generated = match &outputs.report {
        Some(_) => report::generated(written_to(output.as_ref(), written.as_ref()).as_deref(), &done.plan, &done.glyphs),
        None => Vec::new(),
    };
    let outcome = PassOutcome { output, companion: info.companion, plan: done.plan, placer: done.placer, stages, written };
    Ok(Pass { outcome, generated, proof })
}

/// A pass's file as the report names it: only once it is written.
fn written_to(output: Option<&PathBuf>, written: Option<&WriteSummary>) -> Option<String> {
    output.filter(|_| written.is_some()).map(|o| o.display().to_string())
}

/// Stages the proof pages and the one report describing every pass, then renames every staged
/// file into place.
fn commit(font: &SourceFont, opts: &Options, outputs: &Outputs, mut passes: Vec<Pass>, mut staged: write::Staged, mut stages: Stages, unbuilt: bool) -> Result<Outcome> {
    // `stages` (load, then the first pass's stages) is the first output's; the report's timings
    // sum both passes.
    if let Some(p) = passes.first() {
        stages.extend(&p.outcome.stages);
    }
    if let Some(path) = &outputs.report {
        let mut timings = stages.map();
        for p in passes.iter().skip(1) {
            for (k, v) in p.outcome.stages.map() {
                *timings.entry(k).or_default() += v;
            }
        }
        let names: Vec<Option<String>> = passes.iter().map(|p| written_to(p.outcome.output.as_ref(), p.outcome.written.as_ref())).collect();
        let generated: Vec<Vec<report::Generated>> = passes.iter_mut().map(|p| std::mem::take(&mut p.generated)).collect();
        let report_passes = passes
            .iter()
            .zip(generated)
            .zip(&names)
            .map(|((p, g), name)| report::Pass { output: name.as_deref(), plan: &p.outcome.plan, generated: g, write: p.outcome.written.as_ref() })
            .collect();
        let placer = passes.first().map_or(opts.placer.as_str(), |p| p.outcome.placer.as_str());
        let r = report::build(&font.path.display().to_string(), font.index, placer, report_passes, timings);
        staged.add(path, &serde_json::to_vec_pretty(&r).map_err(|e| Error::write(path, e))?)?;
    }
    let mut proofs = Vec::new();
    for p in &mut passes {
        if let Some((dir, pages)) = p.proof.take() {
            std::fs::create_dir_all(&dir).map_err(|source| Error::Io { path: dir.clone(), source })?;
            for (name, page) in pages {
                staged.add(&dir.join(name), &page)?;
            }
            proofs.push(dir.join("index.html"));
        }
    }
    staged.commit()?;
    // The report and the proof pages written, every file renamed into place.
    stages.lap("commit");
    Ok(Outcome { passes: passes.into_iter().map(|p| p.outcome).collect(), stages, proofs, unbuilt })
}
