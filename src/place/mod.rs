//! Placement: given a layout and the outlines of its parts, one affine per part that puts the part
//! where it belongs in the new character.
//!
//! Every placer works in font units: the affine maps the part's outline, as drawn in its own glyph,
//! to its position in the composed glyph (y up). The em box is the square the font's ideographs are
//! designed in (`SourceFont::em_box`).

use kurbo::{Affine, BezPath, Rect};

use crate::error::Result;
use crate::layout::Layout;

pub mod geometric;
pub mod select;
pub use geometric::{GeometricPlacer, NaivePlacer};
pub use select::PerLayout;
pub mod harvest;
pub use harvest::HarvestPlacer;

/// One part of a character to be placed.
#[derive(Clone, Copy)]
pub struct Part<'a> {
    /// The part's outline in font units, as drawn in its glyph.
    pub outline: &'a BezPath,
    /// Ink bounding box of `outline` (cached by the caller).
    pub bbox: Rect,
    /// The encoded character the part is, `None` for an unencoded intermediate. Lets placers use
    /// what the font says about this particular component.
    pub ch: Option<char>,
}

/// One character to place.
#[derive(Clone)]
pub struct PlaceRequest<'a> {
    pub layout: Layout,
    /// Parts in IDS order (left→right, top→bottom, outer→inner); `layout.arity()` of them.
    pub parts: Vec<Part<'a>>,
}

/// Where one part goes. Most placers only move the part (`transform`); a placer may instead supply
/// a different outline for the part (a positional form harvested from another character), which
/// is then used, transformed, in place of the part's own outline.
#[derive(Debug, Clone)]
pub struct Placed {
    pub transform: Affine,
    /// Replacement outline, in the coordinates `transform` applies to. `None`: the part's own.
    pub outline: Option<std::sync::Arc<BezPath>>,
    /// The character the replacement outline was taken from (for the report).
    pub from: Option<char>,
}

impl From<Affine> for Placed {
    fn from(transform: Affine) -> Placed {
        Placed { transform, outline: None, from: None }
    }
}

/// A strategy for placing parts. Placers are given whole batches so that model-based placers can
/// batch inference; a placer must return exactly one affine per part, in order, for every request.
pub trait Placer: Send + Sync {
    /// Short name used in reports and `--placer` (`car`, `geometric`, `naive`).
    fn name(&self) -> &str;
    /// Places every request of the batch. `em` is the font's ideographic em box.
    fn place(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> Result<Vec<Vec<Affine>>>;

    /// Like `place`, for placers that may replace a part's outline. The composer calls this one;
    /// the default moves every part by `place`'s affines.
    fn place_forms(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> Result<Vec<Vec<Placed>>> {
        Ok(self.place(em, requests)?.into_iter().map(|ts| ts.into_iter().map(Placed::from).collect()).collect())
    }
}

/// The affine that maps rectangle `from` onto rectangle `to` (axis-aligned scale + translation).
/// A degenerate source side (a horizontal or vertical stroke) keeps its own size on that axis.
pub fn box_to_box(from: Rect, to: Rect) -> Affine {
    fit_box(from, to, f64::INFINITY)
}

/// Like `box_to_box`, but no axis is enlarged more than `max_scale`: the part is centred in `to`
/// instead. Components are drawn at full size, so a slot almost never needs them bigger; stretching
/// a flat part (一 in ⿱匆一) to a slot's height would turn a stroke into a block.
pub fn fit_box(from: Rect, to: Rect, max_scale: f64) -> Affine {
    let sx = if from.width() > 1e-6 { (to.width() / from.width()).min(max_scale) } else { 1.0 };
    let sy = if from.height() > 1e-6 { (to.height() / from.height()).min(max_scale) } else { 1.0 };
    let tx = to.center().x - sx * from.center().x;
    let ty = to.center().y - sy * from.center().y;
    Affine::new([sx, 0.0, 0.0, sy, tx, ty])
}


/// The placers `fontcomplete --placer` offers.
pub const PLACERS: &[&str] = &["auto", "harvest", "car", "geometric", "naive"];

/// The CAR placer: the given model files replace the built-in model of their layout class; `prior`
/// (the geometric placer fitted on the font being completed) is the prior of prior-framed models.
pub fn car_placer(models: &[std::path::PathBuf], prior: GeometricPlacer) -> Result<crate::car::CarPlacer> {
    let car = if models.is_empty() { crate::car::CarPlacer::builtin()? } else { crate::car::CarPlacer::from_files(models)? };
    Ok(car.with_prior(prior))
}

/// CAR where a model exists for the layout class, geometric elsewhere.
pub fn car_or_geometric(car: crate::car::CarPlacer, geometric: GeometricPlacer) -> Box<dyn Placer> {
    let covered: Vec<Layout> = Layout::all().into_iter().filter(|l| car.has_layout(*l)).collect();
    Box::new(PerLayout::new("car (geometric where no model)", vec![Box::new(car), Box::new(geometric)], move |l| if covered.contains(&l) { 0 } else { 1 }))
}

/// Builds a placer by name for `font`, fitted on `comps` (its compositions, computed once by the
/// caller: finding them draws every glyph of the font, which no placer should repeat).
pub fn build_placer(name: &str, font: &crate::font::SourceFont, comps: &[crate::plan::Composition]) -> Result<Box<dyn Placer>> {
    build_placer_with(name, font, comps, &[])
}

/// Like [`build_placer`], with CAR model files replacing built-in ones (`--model`).
pub fn build_placer_with(name: &str, font: &crate::font::SourceFont, comps: &[crate::plan::Composition], models: &[std::path::PathBuf]) -> Result<Box<dyn Placer>> {
    if name == "naive" {
        return Ok(Box::new(NaivePlacer));
    }
    if !PLACERS.contains(&name) {
        return Err(unknown_placer(name));
    }
    build_placer_fitted(name, font, comps, &GeometricPlacer::from_compositions(font, comps, font.em_box()), models)
}

fn unknown_placer(name: &str) -> crate::Error {
    crate::Error::Usage(format!("unknown placer '{name}' (expected one of {})", PLACERS.join(", ")))
}

/// Like [`build_placer_with`], with the geometric placer already fitted on `comps` (it is every
/// other placer's fallback or prior; fitting it draws every composition, so callers that build
/// several placers fit it once).
pub fn build_placer_fitted(
    name: &str,
    font: &crate::font::SourceFont,
    comps: &[crate::plan::Composition],
    geometric: &GeometricPlacer,
    models: &[std::path::PathBuf],
) -> Result<Box<dyn Placer>> {
    let em = font.em_box();
    Ok(match name {
        "naive" => Box::new(NaivePlacer),
        "geometric" => Box::new(geometric.clone()),
        "harvest" => Box::new(harvest::HarvestPlacer::from_compositions(font, comps, em, Box::new(geometric.clone()))),
        // The default: positional forms harvested from the font's own characters beat every affine
        // placer on NL01, NL02 and NL03 on all fonts measured (docs/results.md), so `auto` is
        // harvest; the parts it has no form for go to CAR, which beats the geometric placer.
        "auto" => {
            let fallback = car_or_geometric(car_placer(models, geometric.clone())?, geometric.clone());
            let h = harvest::HarvestPlacer::from_compositions(font, comps, em, fallback);
            Box::new(PerLayout::new("auto (harvest, car fallback)".to_string(), vec![Box::new(h)], |_| 0))
        }
        "car" => car_or_geometric(car_placer(models, geometric.clone())?, geometric.clone()),
        other => return Err(unknown_placer(other)),
    })
}
