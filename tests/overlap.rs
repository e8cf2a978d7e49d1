//! Parts that would lie on each other, on a real fixture: a lower-left "enclosure" whose outer
//! part is a left part with a long last stroke (克 瓦 尾: no ⿺ form of them in the font, fewer
//! than `rebuild::MIN_REBUILDS` of its characters with them there) is placed side by side, so
//! its inner part shows; CAR alone put it inside the outer part's strokes (Smiley Sans: 30–60 %
//! of a part's ink under the other, the glyph reading as its outer part alone).

mod common;

use common::*;

#[test]
fn lower_left_left_parts_are_placed_side_by_side() {
    let chars = "兞瓱屘瓩兡";
    for (c, g) in chars.chars().zip(complete_chars("SmileySans-compositions.ttf", chars)) {
        assert!(g["sequence"].as_str().unwrap().starts_with('⿺'), "{g}");
        assert_parts_apart(&c.to_string(), &g);
    }
}
