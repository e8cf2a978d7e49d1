//! CAR — Component Affine transformation Regressor (Ji et al., IJCAI 2024), in candle.
//!
//! * [`sampler`]: differentiable affine grid + bilinear sampler (PyTorch conventions).
//! * [`model`]: CNN extractor, fusion (stack / AdaIN / cross attention), MLP regressor; model files.
//! * [`loss`]: pixel, overlap, centroid and inertia losses.
//! * [`data`], [`train`]: training on a font's own compositions (`fontcomplete train`).
//! * [`builtin`]: the shipped model files, embedded.
//! * [`frames`]: image (theta) ↔ font-unit coordinate conversions.
//! * [`placer`] ([`CarPlacer`]): the `car` placer. NL01/NL02/NL03 run their own model; NL04/NL05 invoke the
//!   NL01/NL02 model twice (first two parts → intermediate, then intermediate + third part).
//!
//! The model is trained in image space; predictions are converted exactly to font units and
//! applied to the control points ([`theta_to_font_affine`]).

pub mod builtin;
pub mod data;
pub mod frames;
pub mod loss;
pub mod model;
pub mod placer;
pub mod sampler;
pub mod train;

pub use builtin::builtin_file;
pub use frames::{centred_to_normalised, em_to_normalised, theta_affine, theta_to_font_affine, theta_to_font_residual};
pub use placer::CarPlacer;
