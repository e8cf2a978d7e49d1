//! The self-check on real fixtures: every new glyph gets a score, a glyph whose parts lie on each
//! other is flagged, and `--min-score` leaves low glyphs out without breaking the characters built
//! on them.

mod common;

use common::*;
use fontcomplete::check;
use fontcomplete::font::SourceFont;
use fontcomplete::ids::{IdsTable, Region};
use fontcomplete::pipeline::{Options, Pipeline, Quiet};
use fontcomplete::place::{PlaceRequest, Placed, Placer, box_to_box};
use fontcomplete::plan::{PlanOptions, Source};
use fontcomplete::write;
use kurbo::{Affine, BezPath, Rect, Shape};

/// A broken placer: every part fills the whole em box, so the parts lie on each other. Like the
/// harvest placer, it hands over its fallback's placement (`Placed::reference`) when it has one.
struct Piled<'a>(Option<&'a dyn Placer>);

impl Placer for Piled<'_> {
    fn name(&self) -> &str {
        "piled"
    }
    fn place(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> fontcomplete::error::Result<Vec<Vec<Affine>>> {
        Ok(requests.iter().map(|r| r.parts.iter().map(|p| box_to_box(p.bbox, em)).collect()).collect())
    }
    fn place_forms(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> fontcomplete::error::Result<Vec<Vec<Placed>>> {
        let fb = self.0.map(|f| f.place(em, requests)).transpose()?;
        Ok(self
            .place(em, requests)?
            .into_iter()
            .enumerate()
            .map(|(k, ts)| ts.into_iter().enumerate().map(|(m, t)| Placed { reference: fb.as_ref().map(|fb| fb[k][m]), ..Placed::from(t) }).collect())
            .collect())
    }
    fn fallback(&self) -> Option<&dyn Placer> {
        self.0
    }
}

/// The parts of plan item `i` as drawn in their own glyphs (or as composed, for new parts).
fn own_parts(font: &SourceFont, done: &fontcomplete::pipeline::Completed, i: usize) -> Vec<BezPath> {
    done.plan.items[i]
        .parts
        .iter()
        .map(|p| match p.source {
            Source::Existing(gid) => font.outline(gid).unwrap(),
            Source::Planned(j) => done.glyphs[j].outline.to_path(),
            Source::Cut(k) => done.plan.cut_part(k).unwrap().outline.as_ref().clone(),
        })
        .collect()
}

const CHARS: &str = "仂付们件位住何主京亭";

fn options(chars: &str) -> Options {
    Options { plan: PlanOptions { chars: Some(chars.chars().collect()), ..PlanOptions::default() }, ..Options::default() }
}

#[test]
fn every_new_glyph_is_scored_and_piled_parts_are_flagged() {
    let font = SourceFont::open(fixture("LXGWWenKai-subset.ttf"), 0).unwrap();
    let em = font.em_box();
    let pipe = Pipeline::new(&font, IdsTable::builtin(), Region::default());
    let opts = options(CHARS);
    let done = pipe.complete(&opts, &Quiet).unwrap();
    let built: Vec<_> = done.glyphs.iter().filter(|g| g.gid.is_some()).collect();
    assert!(built.len() >= 5, "only {} of {CHARS} built", built.len());
    for g in &built {
        let ch = done.plan.items[g.item].target.unwrap();
        let k = g.check.expect("checked");
        assert!((0.0..=1.0).contains(&k.score), "{ch}: score {}", k.score);
        // The same parts piled on each other (each filling the em box), against the glyph as
        // built: the check flags them and scores them below the glyph.
        let item = &done.plan.items[g.item];
        let piled: Vec<BezPath> = own_parts(&font, &done, g.item)
            .into_iter()
            .map(|mut o| {
                o.apply_affine(box_to_box(o.bounding_box(), em));
                o
            })
            .collect();
        // The glyph as built is the other drawing (all of it on the first part).
        let mut reference: Vec<BezPath> = vec![BezPath::new(); piled.len()];
        reference[0] = g.outline.to_path();
        let parts: Vec<check::CheckPart<'_>> = piled.iter().zip(&reference).map(|(p, r)| check::CheckPart { placed: p, reference: r, moved: Affine::IDENTITY, harvested: false }).collect();
        let b = check::check(em, item.layout, &parts, k.rebuilt, check::FontFigures::default(), false);
        assert!(b.overlap > 0.1, "{ch}: piled parts overlap only {:.2}", b.overlap);
        assert!(b.flagged(), "{ch}: piled parts not flagged (score {:.3})", b.score);
        assert!(b.score < k.score, "{ch}: piled {:.3} not below the glyph's {:.3}", b.score, k.score);
        assert!(!b.reasons().is_empty());
    }
    // A placer that piles the parts but has a fallback: the check sees the overlap and the glyph
    // is composed again with the fallback's placement, which is kept.
    let geometric = pipe.geometric();
    let recomposed = pipe.compose(&done.plan, &Piled(Some(geometric)), Some(geometric), &opts.compose, &Quiet).unwrap();
    let by_geometric = pipe.compose(&done.plan, geometric, None, &opts.compose, &Quiet).unwrap();
    for (g, want) in recomposed.iter().zip(&by_geometric).filter(|(g, _)| g.gid.is_some()) {
        let ch = done.plan.items[g.item].target.unwrap();
        let k = g.check.expect("checked");
        assert!(k.overlap < 0.1, "{ch}: piled parts kept (overlap {:.2})", k.overlap);
        assert_eq!(g.transforms, want.transforms, "{ch}: not the fallback's placement");
        assert_eq!(g.outline, want.outline, "{ch}");
    }
    // Without a fallback of its own the placement stays (`--placer geometric` stays geometric),
    // and is flagged.
    let reference = pipe.reference("auto", &[]).unwrap().expect("the default has a reference");
    let kept = pipe.compose(&done.plan, &Piled(None), Some(reference.as_ref()), &opts.compose, &Quiet).unwrap();
    // (Parts that are new glyphs are piled glyphs themselves here: only existing parts compared.)
    let existing_parts = |i: usize| done.plan.items[i].parts.iter().all(|p| matches!(p.source, Source::Existing(_)));
    for g in kept.iter().filter(|g| g.gid.is_some() && existing_parts(g.item)) {
        let piled: Vec<Affine> = own_parts(&font, &done, g.item).iter().map(|o| box_to_box(o.bounding_box(), em)).collect();
        assert_eq!(g.transforms, piled);
        assert!(g.check.unwrap().flagged(), "piled glyph not flagged: {:?}", g.check);
    }
    // Without a reference nothing is checked (and nothing retried).
    let unchecked = pipe.compose(&done.plan, &Piled(None), None, &opts.compose, &Quiet).unwrap();
    assert!(unchecked.iter().all(|g| g.check.is_none()));
}

#[test]
fn leaving_out_a_glyph_keeps_the_characters_built_on_it() {
    let font = SourceFont::open(fixture("LXGWWenKai-subset.ttf"), 0).unwrap();
    let pipe = Pipeline::new(&font, IdsTable::builtin(), Region::default());
    // A new character that is a part of another new character.
    let all = pipe.plan(&Options::default()).unwrap();
    let (i, j) = all
        .items
        .iter()
        .enumerate()
        .find_map(|(i, it)| {
            it.target?;
            it.parts.iter().find_map(|p| match p.source {
                Source::Planned(j) if all.items[j].target.is_some() => Some((i, j)),
                _ => None,
            })
        })
        .expect("the fixture has a nested composition");
    let (outer, inner) = (all.items[i].target.unwrap(), all.items[j].target.unwrap());
    let chars: String = [outer, inner].iter().collect();
    let mut done = pipe.complete(&Options { write: None, ..options(&chars) }, &Quiet).unwrap();
    let pos = |c: char| done.glyphs.iter().position(|g| done.plan.items[g.item].target == Some(c)).unwrap();
    let (oi, ii) = (pos(outer), pos(inner));
    let before = done.glyphs[oi].outline.clone();
    // Score the inner character low, the outer one high, and gate between them.
    done.glyphs[ii].check.as_mut().unwrap().score = 0.1;
    done.glyphs[oi].check.as_mut().unwrap().score = 0.9;
    let left = fontcomplete::compose::leave_out_below(&mut done.plan, &mut done.glyphs, font.num_glyphs, 0.5);
    assert_eq!(left, 1);
    assert!(done.plan.skipped.iter().any(|s| s.ch == inner && s.reason.contains("self-check")));
    assert_eq!(done.plan.items[done.glyphs[ii].item].target, None);
    assert!(done.glyphs[ii].gid.is_none());
    // The outer glyph no longer refers to the left-out glyph: its components are existing glyphs
    // or kept new ones, and it still draws the same outline.
    let outer_gid = done.glyphs[oi].gid.unwrap();
    assert_eq!(outer_gid.to_u32(), font.num_glyphs as u32);
    assert!(done.glyphs[oi].components.iter().all(|(g, _)| g.to_u32() < font.num_glyphs as u32));
    assert_eq!(done.glyphs[oi].outline, before);
    let (bytes, summary) = write::build_font(&font, &done.plan, &done.glyphs, &Default::default()).unwrap();
    assert_eq!(summary.glyphs_after, font.num_glyphs as usize + 1);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("gated.ttf");
    std::fs::write(&out, &bytes).unwrap();
    ots_ok(&out).unwrap();
    let f = SourceFont::open(&out, 0).unwrap();
    assert!(f.cmap().contains_key(&(outer as u32)) && !f.cmap().contains_key(&(inner as u32)));
    let drawn = f.outline(outer_gid).unwrap();
    assert!(point_hausdorff(&drawn, &before.to_path()) < 1.0, "the written glyph of {outer} differs from its composition");
}

#[test]
fn min_score_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("LXGWWenKai-subset.ttf");
    let (out, report) = (dir.path().join("o.ttf"), dir.path().join("r.json"));
    let args = |min: &str| vec![input.to_str().unwrap().to_string(), "--chars".into(), CHARS.into(), "-o".into(), out.to_str().unwrap().into(), "--report".into(), report.to_str().unwrap().into(), "--min-score".into(), min.into()];
    let run_with = |min: &str| bin().args(args(min)).output().unwrap();
    // Every glyph has a score in the report; a gate at 0 leaves nothing out.
    let o = run_with("0");
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let generated = r["generated"].as_array().unwrap();
    assert!(generated.len() >= CHARS.chars().count());
    assert!(generated.iter().all(|g| g["check"]["score"].as_f64().is_some_and(|s| (0.0..=1.0).contains(&s))));
    // A gate at 1 leaves everything out: reported as skipped, exit 3 (asked-for characters unbuilt).
    let o = run_with("1");
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert!(r["generated"].as_array().unwrap().is_empty());
    assert!(r["skipped"].as_array().unwrap().iter().any(|s| s["reason"].as_str().unwrap().contains("--min-score")));
    // A bad value: one line, exit 2, no output.
    std::fs::remove_file(&out).unwrap();
    let o = run_with("1.5");
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&o.stderr).trim().lines().count(), 1);
    assert!(!out.exists());
}
