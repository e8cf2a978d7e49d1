//! Placement: given a layout and the outlines of its parts, one affine per part that puts the part
//! where it belongs in the new character.
//!
//! Every placer works in font units: the affine maps the part's outline, as drawn in its own glyph,
//! to its position in the composed glyph (y up). The em box is the square the font's ideographs are
//! designed in (`SourceFont::em_box`).
//!
//! * [`placer`]: the [`Placer`] trait and its request/answer types.
//! * [`geometric`]: the naive and the geometric placer (slot boxes measured on the font).
//! * [`harvest`]: positional forms harvested from the font's own characters.
//! * [`select`]: a placer per layout ([`PerLayout`]).
//!
//! The CAR placer lives in `car::placer`; which placer `--placer NAME` means is decided by the
//! pipeline (`pipeline::PLACERS`).

pub mod geometric;
pub mod harvest;
pub mod placer;
pub mod select;

pub use geometric::{GeometricPlacer, NaivePlacer};
pub use harvest::HarvestPlacer;
pub use placer::{Part, PlaceRequest, Placed, Placer, box_to_box, fit_box};
pub use select::PerLayout;
