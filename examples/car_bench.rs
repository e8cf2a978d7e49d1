//! Benchmark of CAR inference: composed glyphs per second with a cold and a warm feature cache,
//! and peak memory. Places every planned two- and three-part character of a font (what
//! `fontcomplete FONT -o OUT --placer car` places), in one `place` call per run, `REPS` times:
//! the first run starts with an empty cache, later runs reuse the part features it computed.
//!
//!     cargo run --release --example car_bench -- FONT [INDEX] [REPS] [THREADS]
//!
//! Prints one line per run and the medians of the warm runs; peak RSS from /proc/self/status.
use std::time::Instant;

use fontcomplete::ids::IdsTable;
use fontcomplete::place::{Part, PlaceRequest, Placer};
use kurbo::{BezPath, Shape};

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok()))
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).ok_or("usage: car_bench FONT [INDEX] [REPS] [THREADS]")?;
    let index: u32 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(0);
    let reps: usize = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(4);
    if let Some(t) = args.get(4) {
        rayon::ThreadPoolBuilder::new().num_threads(t.parse()?).build_global()?;
    }
    let font = fontcomplete::font::SourceFont::open(path, index)?;
    let em = font.em_box();
    let table = IdsTable::builtin();
    let comps = fontcomplete::plan::font_compositions(&font, table, Default::default());
    let plan = fontcomplete::plan::plan(&font, table, &Default::default())?;
    // Every planned character whose parts are all glyphs of the font (intermediates need their
    // own placement first; the composer does that in waves).
    let mut outlines: Vec<Vec<BezPath>> = Vec::new();
    let mut layouts = Vec::new();
    let mut chars: Vec<Vec<Option<char>>> = Vec::new();
    for item in plan.items.iter() {
        let glyph = |p: &fontcomplete::plan::PlanPart| match p.source {
            fontcomplete::plan::Source::Existing(g) => font.outline(g).ok(),
            fontcomplete::plan::Source::Planned(_) | fontcomplete::plan::Source::Cut(_) => None,
        };
        let Some(parts) = item.parts.iter().map(glyph).collect::<Option<Vec<_>>>() else { continue };
        if parts.len() >= 2 {
            outlines.push(parts);
            layouts.push(item.layout);
            chars.push(item.parts.iter().map(|p| p.ch).collect());
        }
    }
    let requests: Vec<PlaceRequest> = outlines
        .iter()
        .zip(&layouts)
        .zip(&chars)
        .map(|((ps, l), cs)| PlaceRequest { layout: *l, parts: ps.iter().zip(cs).map(|(p, c)| Part { outline: p, bbox: p.bounding_box(), ch: *c }).collect(), target: None })
        .collect();
    let car = fontcomplete::pipeline::car_placer(&[], fontcomplete::place::GeometricPlacer::from_compositions(&font, &comps, em))?;
    println!("{path}: {} requests (planned characters with glyph parts)", requests.len());
    let mut warm = Vec::new();
    for rep in 0..reps {
        let t = Instant::now();
        let out = car.place(em, &requests)?;
        let s = t.elapsed().as_secs_f64();
        assert_eq!(out.len(), requests.len());
        println!("run {} ({}): {:.2} s, {:.0} glyphs/s, peak RSS {:.0} MB", rep + 1, if rep == 0 { "cold cache" } else { "warm cache" }, s, requests.len() as f64 / s, peak_rss_mb());
        if rep > 0 {
            warm.push(s);
        }
    }
    warm.sort_by(f64::total_cmp);
    if let Some(m) = warm.get(warm.len() / 2) {
        println!("warm median {:.2} s, {:.0} glyphs/s", m, requests.len() as f64 / m);
    }
    Ok(())
}
