//! `fontcomplete eval`: the arguments, their conversion into an [`EvalRequest`], the printed report.

use std::path::PathBuf;

use fontcomplete::Error;
use fontcomplete::compose::ComposeOptions;
use fontcomplete::eval::{EvalOptions, EvalRequest, evaluate_font};

/// Arguments of `fontcomplete eval`.
#[derive(Debug, Clone, clap::Args)]
pub struct EvalArgs {
    /// Font to evaluate on (never modified).
    pub font: PathBuf,
    /// Face index in a collection (NotoSansCJK-Regular.ttc: 2 = SC).
    #[arg(long, default_value_t = 0)]
    pub index: u32,
    /// Placers to compare, comma separated: auto, car, geometric, naive, harvest. Default: auto
    /// (what `fontcomplete` uses), car, geometric, naive; car only when a CAR model is available
    /// (built in, or --model).
    #[arg(long, value_delimiter = ',')]
    pub placer: Option<Vec<String>>,
    /// CAR model file(s), comma separated (one per layout class; replace the built-in ones).
    #[arg(long, value_delimiter = ',')]
    pub model: Vec<PathBuf>,
    /// Fraction of each layout class's compositions held out (the training split's validation
    /// fraction).
    #[arg(long, default_value_t = 0.2)]
    pub holdout: f64,
    /// Seed of the split (the training seed).
    #[arg(long, default_value_t = 30)]
    pub seed: u64,
    /// Only these layouts, comma separated: classes (NL01 … NL05) or NL03 variants (NL03-Full …).
    #[arg(long, value_delimiter = ',')]
    pub layouts: Option<Vec<String>>,
    /// At most this many characters per layout row (the first ones of the seeded split order).
    #[arg(long)]
    pub max_per_layout: Option<usize>,
    /// Also evaluate held-out characters one of whose parts is held out too: the part is rebuilt
    /// first, by the same plan and recursion as completion (rows `nested` / `nested NLxx`).
    #[arg(long)]
    pub nested: bool,
    /// Evaluate the three-part layouts (rows NL04, NL05) on the held-out ⿰ / ⿱ characters one of
    /// whose parts the font composes the same way, rebuilt from the three leaves (湖 ⿰氵胡, 胡 ⿰古月:
    /// ⿲氵古月) instead of the held-out characters as planned.
    #[arg(long, conflicts_with = "nested")]
    pub three_part: bool,
    /// Evaluate the cut parts instead: each character the font has that is the outer part of at
    /// least three of its enclosures around a part it has (广 of 床 店 府) is removed and rebuilt
    /// as completion builds a part the font lacks, drawn by its cut from those enclosures (rows
    /// by the enclosure it is most often outer in).
    #[arg(long, conflicts_with_all = ["nested", "three_part"])]
    pub cut_parts: bool,
    /// Raster size in pixels (the em box → size × size) for every metric.
    #[arg(long, default_value_t = 64)]
    pub size: usize,
    /// Print the report as JSON (per-character figures included).
    #[arg(long)]
    pub json: bool,
    /// Print the table as Markdown (as in docs/results.md).
    #[arg(long, conflicts_with = "json")]
    pub markdown: bool,
    /// Write proof sheets (PNG) and an index.html page into this directory.
    #[arg(long)]
    pub proof: Option<PathBuf>,
    /// Characters per best / worst / sample strip in the proofs.
    #[arg(long, default_value_t = 8)]
    pub proof_columns: usize,
    /// Decomposition table in BabelStone IDS format (default: the built-in one, as in training).
    #[arg(long)]
    pub ids: Option<PathBuf>,
    /// Regional source whose decompositions are preferred: G T J K H V.
    #[arg(long, default_value = "G")]
    pub region: String,
    /// Stroke compensation of shrunk parts (0 = pure affine copies), as in completion.
    #[arg(long, default_value_t = fontcomplete::compose::DEFAULT_STROKE_COMPENSATION)]
    pub stroke_compensation: f64,
    /// Plan without the rebuild test (keep sequences the font's own characters are not rebuilt
    /// from), as `fontcomplete --no-rebuild-test` does.
    #[arg(long)]
    pub no_rebuild_test: bool,
    /// A variable font: also measure at these locations, comma separated, in user units
    /// (`wght=100,400,900`: a bare value takes the axis before it; `wght=400+wdth=80` sets two
    /// axes). Each held-out glyph is instanced there from its masters and compared with the
    /// designer's glyph there; proofs go to a subdirectory per location.
    #[arg(long)]
    pub location: Option<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

impl TryFrom<EvalArgs> for EvalRequest {
    type Error = Error;

    /// The library request (the output flags --json, --markdown and --threads stay with [`run`]).
    fn try_from(a: EvalArgs) -> Result<EvalRequest, Error> {
        let options = EvalOptions {
            region: a.region.parse()?,
            holdout: a.holdout,
            seed: a.seed,
            layouts: a.layouts,
            max_per_layout: a.max_per_layout,
            nested: a.nested,
            three_part: a.three_part,
            cut_parts: a.cut_parts,
            size: a.size,
            compose: ComposeOptions::new(a.stroke_compensation)?,
            rebuild_test: !a.no_rebuild_test,
            locations: a.location.as_deref().map(parse_locations).transpose()?.unwrap_or_default(),
        };
        Ok(EvalRequest { font: a.font, index: a.index, ids: a.ids, placers: a.placer, models: a.model, proof: a.proof.map(|d| (d, a.proof_columns)), options })
    }
}

/// `--location wght=100,400,900` (or `wght=400+wdth=80,…`): one location per comma-separated
/// item, a bare value on the axis named before it.
fn parse_locations(s: &str) -> Result<Vec<Vec<(String, f32)>>, Error> {
    let bad = |m: String| Error::Usage(format!("--location {s}: {m}"));
    let mut last: Option<String> = None;
    let mut out = Vec::new();
    for item in s.split(',').map(str::trim).filter(|i| !i.is_empty()) {
        let mut loc = Vec::new();
        for part in item.split('+') {
            let (tag, v) = match part.split_once('=') {
                Some((t, v)) => (t.trim().to_string(), v),
                None => (last.clone().ok_or_else(|| bad(format!("'{part}' has no axis (write wght={part})")))?, part),
            };
            if tag.is_empty() || tag.len() > 4 || !tag.is_ascii() {
                return Err(bad(format!("'{tag}' is not an axis tag")));
            }
            let v: f32 = v.trim().parse().map_err(|_| bad(format!("'{v}' is not a number")))?;
            last = Some(tag.clone());
            loc.push((tag, v));
        }
        out.push(loc);
    }
    if out.is_empty() {
        return Err(bad("no location".into()));
    }
    Ok(out)
}

/// `fontcomplete eval`: prints the table (or JSON, or Markdown), writes proofs; returns the exit
/// code.
pub fn run(a: EvalArgs) -> Result<u8, Error> {
    let (json, markdown, proof) = (a.json, a.markdown, a.proof.clone());
    let report = evaluate_font(&EvalRequest::try_from(a)?)?;
    for note in &report.notes {
        eprintln!("note: {note}");
    }
    if json {
        println!("{}", report.json()?);
    } else if markdown {
        print!("{}", report.markdown());
        for (name, r) in &report.locations {
            println!("\nAt {name}:\n");
            print!("{}", r.markdown());
        }
    } else {
        print!("{}", report.table());
        for (name, r) in &report.locations {
            println!("\nat {name}:");
            print!("{}", r.table());
        }
        if let Some(d) = &proof {
            println!("proofs: {}", d.join("index.html").display());
        }
    }
    Ok(0)
}
