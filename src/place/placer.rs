//! The placer trait, what it is asked (a layout and its parts) and what it answers (an affine per
//! part, or a replacement outline), and the box fitting every placer shares.

use kurbo::{Affine, BezPath, Rect};

use crate::error::Result;
use crate::layout::Layout;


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
    /// The character being built, when known. A harvesting placer takes no form from it: the
    /// rebuild test (`crate::rebuild`) rebuilds characters the font has, which must not be cut
    /// out of themselves. (A completion's targets are missing from the font, so this changes
    /// nothing there.)
    pub target: Option<char>,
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
    /// A second opinion the placer already has: where its fallback placer puts the part's own
    /// outline, for the requests it asked its fallback about (`harvest` asks only for those with
    /// a part it has no form for). The self-check compares with it instead of asking the
    /// reference placer (`compose::compose_with`).
    pub reference: Option<Affine>,
}

impl From<Affine> for Placed {
    fn from(transform: Affine) -> Placed {
        Placed { transform, outline: None, from: None, reference: None }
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

    /// The placer this one falls back to for the parts it has no form of its own for (the
    /// harvest placers'). The composer tries its placement of a glyph whose parts lie on each
    /// other (`compose::compose_with`).
    fn fallback(&self) -> Option<&dyn Placer> {
        None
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
