//! Oblique designs are composed upright: the same font sheared by 8° (as `scripts/make_oblique.py`
//! makes a development font) is completed into the same glyphs, sheared — a part moved up keeps to
//! the slant, a part squeezed keeps its strokes' angle. Composed as drawn, a ⿱ part placed by its
//! box would sit off the slant and lean twice as much once squeezed to half the height.

mod common;

use common::*;
use fontcomplete::{
    compose,
    font::SourceFont,
    pipeline::{self, Options},
    write::WriteOptions,
};
use kurbo::Affine;

fn complete(path: &std::path::Path) -> (SourceFont, SourceFont, Vec<char>) {
    let src = SourceFont::open(path, 0).unwrap();
    // Stroke compensation off: it measures stroke widths, which the rounding of the sheared
    // outlines moves by a unit here and there; placement is what this test is about.
    let opts = Options {
        placer: "geometric".into(),
        compose: compose::ComposeOptions { stroke_compensation: 0.0 },
        write: Some(WriteOptions { flatten: true, ..Default::default() }),
        ..Options::default()
    };
    let done = pipeline::complete(&src, &opts).unwrap();
    let chars = done.plan.items.iter().filter_map(|i| i.target).collect();
    let (bytes, _) = done.font.unwrap();
    let out = SourceFont::from_bytes(path.with_extension("out.ttf"), bytes, 0).unwrap();
    (src, out, chars)
}

#[test]
fn an_oblique_font_is_completed_as_its_upright_design_sheared() {
    let dir = tempfile::tempdir().unwrap();
    let make = |angle: &str, name: &str| {
        let out = dir.path().join(name);
        let o = std::process::Command::new("python3")
            .args(["scripts/make_oblique.py", fixture("LXGWWenKai-subset.ttf").to_str().unwrap(), "--angle", angle, "-o", out.to_str().unwrap()])
            .output()
            .expect("python3 with fontTools");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    // The same subset and glyph drawing for both (angle 0 only rebuilds the glyphs).
    let (upright, oblique) = (make("0", "upright.ttf"), make("8", "oblique.ttf"));
    let (up_src, up_out, up_chars) = complete(&upright);
    let (ob_src, ob_out, ob_chars) = complete(&oblique);
    assert_eq!(up_src.slant(), 0.0);
    assert!((ob_src.slant() - 8f64.to_radians().tan()).abs() < 1e-6, "{}", ob_src.slant());
    let shear = Affine::new([1.0, 0.0, ob_src.slant(), 1.0, 0.0, 0.0]);
    // The upright view of the oblique font is the upright font (to the shear's rounding).
    let (ucmap, ocmap) = (up_out.cmap(), ob_out.cmap());
    let probe = ucmap[&('好' as u32)];
    let d = path_distance(&up_src.outline(probe).unwrap(), &ob_src.outline(ocmap[&('好' as u32)]).unwrap()).unwrap();
    assert!(d <= 1.0, "upright view of 好 is {d} units off the upright font");
    // Every new glyph of the oblique font is the upright font's, sheared.
    assert!(up_chars.len() > 1000);
    let mut far = Vec::new();
    let mut checked = 0;
    for c in up_chars.iter().filter(|c| ob_chars.contains(c)) {
        let cp = *c as u32;
        let expected = compose::transform_path(&up_out.outline_as_drawn(ucmap[&cp]).unwrap(), shear);
        let got = ob_out.outline_as_drawn(ocmap[&cp]).unwrap();
        let d = path_distance(&got, &expected).unwrap_or_else(|| point_hausdorff(&got, &expected));
        checked += 1;
        // Integer rounding of the sheared source, of the composed points, and of their shear.
        if d > 3.0 {
            far.push((*c, d));
        }
    }
    assert!(checked * 10 >= up_chars.len() * 9, "only {checked} of {} characters built in both", up_chars.len());
    // A placement decision may flip on a rounding difference (a fitted box one unit wider); as
    // drawn, nearly every glyph with a part moved or scaled unevenly would be off.
    far.sort_by(|a, b| b.1.total_cmp(&a.1));
    assert!(far.len() * 100 <= checked, "{} of {checked} new glyphs are not the upright ones sheared, worst {:?}", far.len(), &far[..far.len().min(8)]);
}
