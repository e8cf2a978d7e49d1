//! The `fontcomplete` command line: a thin layer over the library.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;

use clap::{Args, Parser, Subcommand};

/// The subcommands whose arguments live in their own files (eval, train).
mod cli;
use fontcomplete::{
    Error,
    compose,
    font::SourceFont,
    ids::{IdsTable, Region},
    job,
    pipeline::{Observer, Options, PLACERS, PassInfo, Pipeline, Stages},
    plan::{Plan, PlanOptions},
    standards,
    write::{self, WriteOptions},
};

/// Exit codes, documented in README.md.
const EXIT_ERROR: u8 = 1;
const EXIT_USAGE: u8 = 2;
/// Characters given with --chars could not be built (or did not fit).
const EXIT_UNBUILT: u8 = 3;

#[derive(Parser)]
#[command(
    name = "fontcomplete",
    version,
    about = "Complete a Chinese font: compose the ideographs it lacks from its own components",
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    after_help = "Examples:\n  fontcomplete in.ttf -o out.ttf\n  fontcomplete plan in.ttf --json\n  fontcomplete NotoSansCJK-Regular.ttc --index 2 --chars 妖㚢 -o out.otf\n\nExit codes: 0 done (with nothing to build, -o still writes the font, unchanged but for what the tool always sets), 1 error, 2 usage, 3 requested characters could not be built."
)]
struct Cli {
    #[command(subcommand)]
    cmd: Option<Cmd>,
    #[command(flatten)]
    complete: CompleteArgs,
}

#[derive(Subcommand)]
enum Cmd {
    /// Complete a font (the default command).
    Complete(CompleteArgs),
    /// Print what would be built: counts per layout and per Unicode block.
    Plan(PlanArgs),
    /// Train a CAR model on a font's own compositions (see models/README.md).
    Train(cli::train::TrainArgs),
    /// Rebuild held-out characters of a font with each placer and measure them (see docs/results.md).
    Eval(cli::eval::EvalArgs),
}

#[derive(Args, Clone)]
struct InputArgs {
    /// Input font (.ttf, .otf, .ttc). Never modified.
    input: PathBuf,
    /// Face index in a collection (TTC).
    #[arg(long, default_value_t = 0)]
    index: u32,
    /// Decomposition table in BabelStone IDS format (default: the built-in table).
    #[arg(long)]
    ids: Option<PathBuf>,
    /// Regional source whose decompositions are preferred: G T J K H V.
    #[arg(long, default_value = "G")]
    region: String,
    /// Only these characters (and what they need), e.g. --chars 妖㚢 or --chars U+5996,U+3622.
    #[arg(long)]
    chars: Option<String>,
    /// Only these blocks, comma separated: URO,A,B,C,D,E,F,G,H,I,J.
    #[arg(long, value_delimiter = ',')]
    blocks: Option<Vec<String>>,
    /// Only the characters of these character standards (and what they need), comma separated:
    /// gb18030-2022 (all levels; gb18030-2022-1, -2, -3 each level), tgh (通用规范汉字表; tgh-1,
    /// -2, -3), gb2312, gb12345, big5, hkscs, joyo, jis0208, jis0213, ksx1001, or all.
    /// `fontcomplete plan --standard …` reports each one's coverage.
    #[arg(long, value_delimiter = ',', value_name = "ID")]
    standard: Option<Vec<String>>,
    /// At most this many new glyphs.
    #[arg(long)]
    max_new: Option<usize>,
    /// Keep sequences whose part-in-slot the font's own characters are not rebuilt from (by
    /// default such sequences are ranked down, and a character with no other is skipped).
    #[arg(long)]
    no_rebuild_test: bool,
    /// Use every free glyph id even when the glyph names then do not fit (post format 3, no
    /// names). By default a font with glyph names keeps them, and a completion to 65,535 glyphs
    /// stops up to a few hundred characters short (left out, as over the budget; --split-output
    /// takes them).
    #[arg(long)]
    drop_glyph_names: bool,
    /// Log level: error, warn, info, debug.
    #[arg(long, default_value = "info")]
    log: String,
    /// More output (same as --log debug).
    #[arg(short, long)]
    verbose: bool,
}

#[derive(Args, Clone)]
struct CompleteArgs {
    #[command(flatten)]
    input: Option<InputArgs>,
    /// Output font file.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Placement method: auto (default: positional forms harvested from the font's own characters,
    /// the shipped CAR models for the parts without one; chosen by the figures in
    /// docs/results.md), harvest (geometric for the parts without a form), car, geometric, naive.
    #[arg(long, default_value = "auto", value_parser = clap::builder::PossibleValuesParser::new(PLACERS))]
    placer: String,
    /// CAR model file (e.g. fine-tuned on this font with `fontcomplete train --init builtin`); it
    /// replaces the built-in model of its layout class. Repeat for several classes.
    #[arg(long = "model")]
    models: Vec<PathBuf>,
    /// Write every new glyph as a simple (flattened) glyph, never as a composite.
    #[arg(long)]
    flatten: bool,
    /// A variable font's new glyphs: composed at every named instance (`instances`, the
    /// default: each instance a user picks gets glyphs composed there, at the cost of one delta
    /// set per instance a glyph needs) or only at the peaks of the font's own variations
    /// (`peaks`: a font as small as the source's kind, instances in between interpolated).
    #[arg(long, default_value = "instances", value_parser = ["instances", "peaks"])]
    masters: String,
    /// New family name for the output (a completed font is a Modified Version: the OFL's
    /// Reserved Font Names may not stay). Replaces the family in every name record that carries
    /// the family, full, PostScript or unique name (all platforms and languages) and in the CFF
    /// names; the companion font becomes "<NAME> Ext".
    #[arg(long, value_name = "NAME")]
    family_name: Option<String>,
    /// PostScript family part for --family-name (default: its ASCII letters and digits), e.g.
    /// "KaiPlus" gives "KaiPlus-Regular".
    #[arg(long, value_name = "PS", requires = "family_name")]
    postscript_name: Option<String>,
    /// Give a part shrunk by its placement back this fraction of the stroke weight it lost (0 =
    /// pure affine copies of the components, written as composites where possible).
    #[arg(long, default_value_t = fontcomplete::compose::DEFAULT_STROKE_COMPENSATION)]
    stroke_compensation: f64,
    /// Smaller file: every new glyph that is an affine copy of its parts is written as a
    /// composite, harvested forms included (each form once, as an unencoded glyph), and stroke
    /// compensation is off (an emboldened part is no affine copy). The forms take glyph ids: a
    /// full completion holds fewer characters (Smiley Sans 8 % fewer, 6.8 MB instead of 24 MB;
    /// LXGW WenKai 24 % fewer). TrueType fonts (CFF has no composites: there it only turns stroke
    /// compensation off).
    #[arg(long, conflicts_with_all = ["stroke_compensation", "flatten"])]
    compact: bool,
    /// Plan only: print what would be built and write nothing.
    #[arg(long)]
    dry_run: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Write a JSON report: every generated character (layout, parts, placer, transforms, glyph
    /// id), every skipped character and why, counts per block, timings per stage.
    #[arg(long, value_name = "FILE.json")]
    report: Option<PathBuf>,
    /// Also (or, without -o, only) write a companion font with the new glyphs that do not fit:
    /// .notdef plus the new glyphs, flattened, same metrics and vertical data, family "<name> Ext".
    /// For fonts that are full (Noto Sans CJK has 65,535 glyphs) and font fallback stacks.
    #[arg(long, value_name = "EXT.otf")]
    split_output: Option<PathBuf>,
    /// Write proof sheets (PNG pages and index.html) of the new glyphs into DIR; glyphs the
    /// self-check flags come first.
    #[arg(long, value_name = "DIR")]
    proof: Option<PathBuf>,
    /// Leave out new characters whose self-check score (0–1, higher is better; in --report) is
    /// below S: they are reported as skipped, and with --chars the exit status is 3.
    #[arg(long, value_name = "S")]
    min_score: Option<f64>,
    /// Do not self-check the new glyphs (no scores in the report, no flagged glyphs in the proof).
    #[arg(long, conflicts_with = "min_score")]
    no_check: bool,
}

#[derive(Args, Clone)]
struct PlanArgs {
    #[command(flatten)]
    input: InputArgs,
    /// Print the plan summary as JSON.
    #[arg(long)]
    json: bool,
    /// With --standard: write every character of each standard with its status (in font, built,
    /// glyph budget, or why it is blocked) to FILE, one per line, tab separated.
    #[arg(long, value_name = "FILE", requires = "standard")]
    list: Option<PathBuf>,
}

/// The logger of the whole process, set up once in `main`: the library reports progress through
/// the `log` macros (training epochs), the CLI its plan summary and warnings.
struct StderrLog;

impl log::Log for StderrLog {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        m.level() <= log::max_level()
    }
    fn log(&self, r: &log::Record<'_>) {
        if self.enabled(r.metadata()) {
            match r.level() {
                log::Level::Warn => eprintln!("warning: {}", r.args()),
                log::Level::Error => eprintln!("error: {}", r.args()),
                _ => eprintln!("{}", r.args()),
            }
        }
    }
    fn flush(&self) {}
}

/// `--log LEVEL` / `--verbose` (commands without them log at info level).
fn log_level(a: Option<&InputArgs>) -> log::LevelFilter {
    let Some(a) = a else { return log::LevelFilter::Info };
    if a.verbose {
        return log::LevelFilter::Debug;
    }
    match a.log.to_ascii_lowercase().as_str() {
        "error" => log::LevelFilter::Error,
        "warn" | "warning" => log::LevelFilter::Warn,
        "debug" | "trace" => log::LevelFilter::Debug,
        _ => log::LevelFilter::Info,
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_USAGE } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    // Logging and the thread pool are set up once, here, for every command.
    let input = match &cli.cmd {
        Some(Cmd::Complete(a)) => a.input.as_ref(),
        None => cli.complete.input.as_ref(),
        Some(Cmd::Plan(a)) => Some(&a.input),
        Some(Cmd::Eval(_) | Cmd::Train(_)) => None,
    };
    log::set_max_level(log_level(input));
    let _ = log::set_logger(&StderrLog);
    let threads = match &cli.cmd {
        Some(Cmd::Complete(a)) => a.threads,
        None => cli.complete.threads,
        Some(Cmd::Eval(a)) => a.threads,
        Some(Cmd::Train(a)) => (a.threads > 0).then_some(a.threads),
        Some(Cmd::Plan(_)) => None,
    };
    if !matches!(cli.cmd, Some(Cmd::Train(_) | Cmd::Plan(_))) && std::env::var_os("CANDLE_NUM_THREADS").is_none() {
        // Completion and eval run CAR in many small batches, the batches in parallel on rayon's
        // pool; candle's own pool would split each batch's kernels over the same cores again,
        // and its workers spin waiting for each other (full Smiley Sans completion, 2 cores:
        // 1.25× the wall time and 1.22× the CPU time of one candle thread, the same bytes).
        // SAFETY: no other thread exists yet that could read the environment.
        unsafe { std::env::set_var("CANDLE_NUM_THREADS", "1") };
    }
    let mut pool = threads;
    if !matches!(cli.cmd, Some(Cmd::Train(_) | Cmd::Plan(_))) && std::env::var_os("RAYON_NUM_THREADS").is_none() {
        // candle asks how many threads its matrix products may use on every product, and without
        // RAYON_NUM_THREADS the answer is worked out from the process's CPU mask and cgroup files,
        // read again each time (full Smiley Sans completion: half of its system time). Its own
        // answer, once, goes into the variable (the same number: the same products, the same
        // bytes); rayon's global pool, which would read the variable too, is sized as rayon sizes
        // it without one.
        let candle = candle_core::utils::get_num_threads();
        pool = pool.or_else(|| Some(std::thread::available_parallelism().map_or(1, |n| n.get())));
        // SAFETY: no other thread exists yet that could read the environment.
        unsafe { std::env::set_var("RAYON_NUM_THREADS", candle.to_string()) };
    }
    if let Some(t) = pool {
        if matches!(cli.cmd, Some(Cmd::Train(_))) {
            // candle sizes its own CPU thread pools (matrix products, element-wise kernels) from
            // RAYON_NUM_THREADS, not from rayon's global pool: training sets both, so that
            // --threads binds the whole run.
            // SAFETY: no other thread exists yet that could read the environment.
            unsafe { std::env::set_var("RAYON_NUM_THREADS", t.max(1).to_string()) };
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(t.max(1)).build_global() {
            eprintln!("error: --threads: {e}");
            return ExitCode::from(EXIT_USAGE);
        }
    }
    let result = match cli.cmd {
        Some(Cmd::Complete(a)) => run_complete(a),
        Some(Cmd::Plan(a)) => run_plan(a),
        Some(Cmd::Train(a)) => cli::train::run(a),
        Some(Cmd::Eval(a)) => cli::eval::run(a),
        None => run_complete(cli.complete),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            let line = e.to_string().replace('\n', " ");
            eprintln!("error: {line}");
            ExitCode::from(if matches!(e, Error::Usage(_)) { EXIT_USAGE } else { EXIT_ERROR })
        }
    }
}

fn parse_chars(s: &str) -> Result<Vec<char>, Error> {
    let mut out = Vec::new();
    for tok in s.split(|c: char| c == ',' || c.is_whitespace()).filter(|t| !t.is_empty()) {
        if let Some(h) = tok.strip_prefix("U+").or_else(|| tok.strip_prefix("u+")) {
            let c = u32::from_str_radix(h, 16).ok().and_then(char::from_u32).ok_or_else(|| Error::Usage(format!("--chars: bad code point '{tok}'")))?;
            out.push(c);
        } else {
            out.extend(tok.chars());
        }
    }
    if out.is_empty() {
        return Err(Error::Usage("--chars: no characters given".into()));
    }
    Ok(out)
}

/// What every command that reads a font loads first.
struct Loaded {
    font: SourceFont,
    table_owned: Option<IdsTable>,
    plan: PlanOptions,
}

impl Loaded {
    fn table(&self) -> &IdsTable {
        self.table_owned.as_ref().unwrap_or_else(|| IdsTable::builtin())
    }
}

impl TryFrom<&InputArgs> for PlanOptions {
    type Error = Error;
    fn try_from(a: &InputArgs) -> Result<PlanOptions, Error> {
        let region: Region = a.region.parse()?;
        let chars = a.chars.as_deref().map(parse_chars).transpose()?;
        let within = a.standard.as_deref().map(standards::find).transpose()?.map(|s| std::sync::Arc::new(standards::union(&s)));
        Ok(PlanOptions { region, chars, blocks: a.blocks.clone(), within, max_new: a.max_new, distrusted: None, elsewhere: None, cut: None })
    }
}

fn load(a: &InputArgs) -> Result<Loaded, Error> {
    let plan = PlanOptions::try_from(a)?;
    let font = SourceFont::open(&a.input, a.index)?;
    let table_owned = a.ids.as_deref().map(IdsTable::load).transpose()?;
    Ok(Loaded { font, table_owned, plan })
}

/// `companion_after`: a companion font takes what does not fit (said so, not warned about).
fn print_summary(plan: &Plan, font: &SourceFont, companion_after: bool) {
    let s = plan.summary();
    log::info!(
        "{}: {} glyphs, {} characters with outlines; room for {} more glyphs",
        font.path.display(),
        font.num_glyphs,
        s.existing_chars,
        s.budget
    );
    log::info!("plan: {} new characters, using {} unencoded intermediate parts (composed inline, no glyph of their own; max depth {})", s.new_chars, s.intermediates, s.max_depth);
    let layouts: Vec<String> = s.per_layout.iter().map(|(k, v)| format!("{k} {v}")).collect();
    log::info!("  per layout: {}", layouts.join(", "));
    let blocks: Vec<String> = s.per_block.iter().map(|(k, v)| format!("{k} {v}")).collect();
    log::info!("  per block: {}", blocks.join(", "));
    if s.left_out > 0 && companion_after {
        log::info!("{} buildable characters do not fit (the glyph budget or --max-new): the companion font takes them", s.left_out);
    } else if s.left_out > 0 {
        log::warn!("{} buildable characters left out: the glyph budget (or --max-new) is exhausted", s.left_out);
    }
}

fn run_plan(a: PlanArgs) -> Result<u8, Error> {
    let l = load(&a.input)?;
    // The plan completion makes (same pipeline, same rebuild test, the output's glyph budget).
    let write = WriteOptions { drop_glyph_names: a.input.drop_glyph_names, ..WriteOptions::default() };
    let opts = Options { plan: l.plan.clone(), rebuild_test: !a.input.no_rebuild_test, plan_only: true, write: Some(write), ..Options::default() };
    let pipe = Pipeline::new(&l.font, l.table(), l.plan.region);
    let p = pipe.plan(&opts)?;
    // Coverage of each standard asked for, measured on the plan restricted to them.
    let chosen = a.input.standard.as_deref().map(standards::find).transpose()?.unwrap_or_default();
    let coverages: Vec<standards::Coverage> = chosen.iter().map(|s| standards::coverage(s, &pipe.have, &p, l.table())).collect();
    if let Some(path) = &a.list {
        write::write_atomically(&l.font.path, path, standards::list_file(&coverages).as_bytes())?;
    }
    use std::fmt::Write as _;
    let mut out = String::new();
    if a.json {
        let mut json = serde_json::json!({ "font": l.font.path, "summary": p.summary(), "skipped": if l.plan.chars.is_some() { serde_json::to_value(&p.skipped).unwrap_or_default() } else { serde_json::Value::Null } });
        if !coverages.is_empty() {
            json["standards"] = serde_json::to_value(&coverages).unwrap_or_default();
        }
        out.push_str(&serde_json::to_string_pretty(&json).unwrap_or_default());
        out.push('\n');
    } else {
        let s = p.summary();
        let _ = writeln!(out, "font: {} (face {})", l.font.path.display(), l.font.index);
        let _ = writeln!(out, "glyphs: {}   characters with outlines: {}   glyph budget: {}", l.font.num_glyphs, s.existing_chars, s.budget);
        let _ = writeln!(out, "new characters: {}   intermediate parts (no glyph): {}   left out (budget): {}   max depth: {}", s.new_chars, s.intermediates, s.left_out, s.max_depth);
        let _ = writeln!(out, "per layout:");
        for (k, v) in &s.per_layout {
            let _ = writeln!(out, "  {k:<16} {v:>7}");
        }
        let _ = writeln!(out, "per block:");
        for (k, v) in &s.per_block {
            let _ = writeln!(out, "  {k:<16} {v:>7}");
        }
        if !coverages.is_empty() {
            out.push_str(&coverage_table(&coverages));
        }
    }
    print_stdout(&out);
    log::debug!("{} characters skipped", p.skipped.len());
    Ok(requested_status(&l.plan, &p))
}

/// The coverage table of `fontcomplete plan --standard …`: per standard, what the font has, what
/// the plan builds, what the budget leaves out and what stays blocked, by kind.
fn coverage_table(coverages: &[standards::Coverage]) -> String {
    use std::fmt::Write as _;
    let kinds: Vec<&str> = {
        let mut k: Vec<&str> = coverages.iter().flat_map(|c| c.blocked.keys().copied()).collect();
        k.sort_unstable();
        k.dedup();
        k
    };
    let mut out = String::from("standards (blocked: why the characters cannot be built):\n");
    let _ = write!(out, "  {:<15} {:>6} {:>7} {:>6} {:>7} {:>7}", "standard", "total", "in font", "built", "after", "budget");
    for k in &kinds {
        let _ = write!(out, " {:>w$}", k, w = k.len().max(6));
    }
    out.push('\n');
    for c in coverages {
        // Rounded down: "100.0 %" only when nothing is missing.
        let pct = if c.total > 0 { (1000.0 * c.after as f64 / c.total as f64).floor() / 10.0 } else { 100.0 };
        let _ = write!(out, "  {:<15} {:>6} {:>7} {:>6} {:>7} {:>7}", c.id, c.total, c.in_font, c.built, c.after, c.budget);
        for k in &kinds {
            let _ = write!(out, " {:>w$}", c.blocked.get(k).copied().unwrap_or(0), w = k.len().max(6));
        }
        let _ = writeln!(out, "   {pct:.1} % after  ({})", c.title);
    }
    out
}

/// Writes to stdout; a closed pipe (`fontcomplete plan x | head`) is not an error worth a panic.
fn print_stdout(text: &str) {
    use std::io::Write as _;
    let mut stdout = std::io::stdout().lock();
    let _ = stdout.write_all(text.as_bytes()).and_then(|_| stdout.flush());
}

fn requested_status(opts: &PlanOptions, p: &Plan) -> u8 {
    if opts.chars.is_some() && (!p.skipped.is_empty() || !p.left_out.is_empty()) { EXIT_UNBUILT } else { 0 }
}

/// The library options of a completion: the main output's (`job::run` gives the companion's
/// pass the same, with the characters the main output left out). The plan options are the
/// input's (`load`); a bad value here is found before any work, so it leaves no output.
fn complete_options(a: &CompleteArgs) -> Result<Options, Error> {
    let compose = compose::ComposeOptions::new(if a.compact { 0.0 } else { a.stroke_compensation })?;
    let modified = std::env::var("SOURCE_DATE_EPOCH").ok().and_then(|s| s.trim().parse::<u64>().ok());
    let rename = a.family_name.as_deref().map(|f| write::Rename::new(f, a.postscript_name.as_deref())).transpose().map_err(Error::Usage)?;
    Ok(Options {
        plan: PlanOptions::default(),
        placer: a.placer.clone(),
        models: a.models.clone(),
        compose,
        write: Some(WriteOptions {
            flatten: a.flatten,
            modified,
            companion: false,
            rename,
            drop_glyph_names: a.input.as_ref().is_some_and(|i| i.drop_glyph_names),
            share_forms: a.compact,
            peak_masters: a.masters == "peaks",
        }),
        plan_only: a.dry_run,
        check: !a.no_check,
        min_score: a.min_score,
        rebuild_test: !a.input.as_ref().is_some_and(|i| i.no_rebuild_test),
    })
}

fn run_complete(a: CompleteArgs) -> Result<u8, Error> {
    let Some(input) = a.input.clone() else {
        return Err(Error::Usage("no input font given (see --help)".into()));
    };
    if a.output.is_none() && a.split_output.is_none() && !a.dry_run {
        return Err(Error::Usage("no output given: use -o OUT, --split-output EXT (or --dry-run)".into()));
    }
    let mut opts = complete_options(&a)?;
    if let Some(s) = a.min_score.filter(|s| !(0.0..=1.0).contains(s)) {
        return Err(Error::Usage(format!("--min-score {s}: expected a score from 0 to 1")));
    }
    let stages = Stages::start();
    let l = load(&input)?;
    if a.compact && l.font.flavor == fontcomplete::font::Flavor::Cff {
        log::warn!("--compact: CFF has no composites; only stroke compensation is turned off");
    }
    opts.plan = l.plan.clone();
    let outputs = job::Outputs { font: a.output.clone(), companion: a.split_output.clone(), report: a.report.clone(), proof: a.proof.clone() };
    let observer = CliObserver { font: &l.font, pass: Mutex::new(PassInfo::default()), bar: Mutex::new(None) };
    let done = job::run(&l.font, l.table(), &opts, &outputs, &observer, stages)?;
    for index in &done.proofs {
        log::info!("proof: {}", index.display());
    }
    for (k, p) in done.passes.iter().enumerate() {
        let (Some(out), Some(summary)) = (&p.output, &p.written) else { continue };
        log::info!(
            "wrote {}{}: {} → {} glyphs ({} composites), placer {}, in {}",
            if p.companion { "companion font " } else { "" },
            out.display(),
            summary.glyphs_before,
            summary.glyphs_after,
            summary.composites,
            p.placer,
            // The first output's line has the load and the write too (scripts/bench.sh reads it).
            if k == 0 { done.stages.line() } else { p.stages.line() }
        );
    }
    // Exit 3 only for characters asked for that no output holds.
    Ok(if done.unbuilt { EXIT_UNBUILT } else { 0 })
}

/// What the CLI shows while a completion runs: the plan summary and warnings of each pass, a
/// progress bar.
struct CliObserver<'a> {
    font: &'a SourceFont,
    /// The pass running.
    pass: Mutex<PassInfo>,
    /// The pass's progress bar, once composition starts (`Some(None)`: stderr is no terminal).
    bar: Mutex<Option<Option<indicatif::ProgressBar>>>,
}

impl Observer for CliObserver<'_> {
    fn pass(&self, pass: &PassInfo) {
        *self.pass.lock().unwrap_or_else(|e| e.into_inner()) = *pass;
    }
    fn planned(&self, plan: &Plan) {
        let pass = *self.pass.lock().unwrap_or_else(|e| e.into_inner());
        // What does not fit is said, not warned about, where a companion font takes it.
        print_summary(plan, self.font, pass.companion_follows);
        if pass.requested {
            for s in &plan.skipped {
                log::warn!("cannot build {} (U+{:04X}): {}", s.ch, s.ch as u32, s.reason);
            }
            if !pass.companion_follows {
                for c in &plan.left_out {
                    log::warn!("{c} (U+{:04X}) does not fit in the glyph budget", *c as u32);
                }
            }
        }
    }
    fn composing(&self, done: usize, total: usize) {
        let mut bar = self.bar.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(b) = bar.get_or_insert_with(|| progress_bar(total as u64)) {
            b.set_position(done as u64);
        }
    }
    fn pass_done(&self) {
        if let Some(Some(b)) = self.bar.lock().unwrap_or_else(|e| e.into_inner()).take() {
            b.finish_and_clear();
        }
    }
}

fn progress_bar(n: u64) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let b = indicatif::ProgressBar::new(n);
    b.set_style(indicatif::ProgressStyle::with_template("{msg:>10} [{bar:40}] {pos}/{len} ({eta})").ok()?.progress_chars("=> "));
    b.set_message("composing");
    Some(b)
}
