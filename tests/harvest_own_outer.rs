//! An enclosure's outer part drawn without its own inner part, on a real fixture: Smiley Sans
//! draws 麂 麇 麈 麋 ⿸鹿X with X where 鹿's 比 would be, and 虞 ⿸虍吴 without 虍's inner strokes.
//! The harvest takes that outer group as the form 鹿 (虍) has there (`harvest::References`), so
//! a new ⿸鹿X is drawn the same way; before, 鹿 was placed whole and X lay on its 比, 35–72 % of
//! a part's ink under the other, the glyph a blob with a foreign part.

mod common;

use common::*;

#[test]
fn outer_parts_are_drawn_without_the_inner_part_the_new_one_replaces() {
    let chars = "䴟麀麃麐麖虖虜膚";
    for (c, g) in chars.chars().zip(complete_chars("SmileySans-enclosures.ttf", chars)) {
        let seq = g["sequence"].as_str().unwrap();
        assert!(seq.starts_with("⿸鹿") || seq.starts_with("⿸虍"), "{g}");
        // The outer part is a form of the font's own ⿸鹿X / ⿸虍X characters …
        let from = g["parts"][0]["harvested_from"].as_str().unwrap_or_else(|| panic!("{c}: outer part not harvested: {g}"));
        assert!("麂麇麈麋麝鏖虎虏虑虔虚虞".contains(from), "{c}: outer part from {from}");
        // … and the new part does not lie on the strokes it replaces.
        let overlap = g["check"]["figures"]["overlap"].as_f64().unwrap();
        assert!(overlap <= fontcomplete::check::RETRY_OVERLAP, "{c}: {:.0} % of a part's ink under the other", 100.0 * overlap);
    }
}
