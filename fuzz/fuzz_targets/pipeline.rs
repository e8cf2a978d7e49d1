//! Fuzz target: any bytes through open (all validation) → plan (≤ 50 new glyphs) → naive placer →
//! compose → write; the output of a successful run must pass our own validation again.
//!
//!     cargo +nightly fuzz run pipeline fuzz/corpus/pipeline -- -max_len=16384 -rss_limit_mb=1536 -timeout=20
//!
//! (seed corpus: fonts-fixtures/hostile/*.ttf|otf, copied by scripts/fuzz.sh.)
#![no_main]

use std::path::PathBuf;

use fontcomplete::{
    compose,
    font::SourceFont,
    ids::IdsTable,
    place::{NaivePlacer, Placer},
    plan::{self, PlanOptions},
    write::{self, WriteOptions},
};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(font) = SourceFont::from_bytes(PathBuf::from("fuzz"), data.to_vec(), 0) else { return };
    let table = IdsTable::builtin();
    let opts = PlanOptions { max_new: Some(50), ..PlanOptions::default() };
    let have = plan::inked_chars(&font);
    let Ok(p) = plan::plan_with(&have, font.num_glyphs as usize, table, &opts) else { return };
    if p.items.is_empty() {
        return;
    }
    let Ok(glyphs) = compose::compose(&font, &p, &NaivePlacer as &dyn Placer, font.em_box(), &|_, _| {}) else { return };
    let Ok((bytes, _)) = write::build_font(&font, &p, &glyphs, &WriteOptions::default()) else { return };
    if let Err(e) = SourceFont::from_bytes(PathBuf::from("output"), bytes, 0) {
        panic!("the completed font fails validation: {e}");
    }
});
