//! The shipped CAR models (models/README.md), embedded in the binary.

/// The shipped models (trained on Noto Sans CJK SC Regular; see models/README.md), by layout class.
pub(crate) static BUILTIN: &[(&str, &str, &[u8])] =
    &[
        ("NL01", "car-nl01.safetensors", include_bytes!("../../models/car-nl01.safetensors")),
        ("NL02", "car-nl02.safetensors", include_bytes!("../../models/car-nl02.safetensors")),
        ("NL03", "car-nl03.safetensors", include_bytes!("../../models/car-nl03.safetensors")),
    ];

/// The embedded model file of a layout class: (file name, bytes).
pub fn builtin_file(layout: &str) -> Option<(&'static str, &'static [u8])> {
    BUILTIN.iter().find(|(l, _, _)| *l == layout).map(|(_, n, b)| (*n, *b))
}
