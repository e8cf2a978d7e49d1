//! Fuzz target: any bytes through open (all validation) → plan (≤ 50 new glyphs) → naive placer →
//! compose → write; the output of a successful run must pass our own validation again.
//!
//!     cargo +nightly fuzz run pipeline fuzz/corpus/pipeline -- -max_len=16384 -rss_limit_mb=1536 -timeout=20
//!
//! (seed corpus: fonts-fixtures/hostile/*.ttf|otf, copied by scripts/fuzz.sh.)
#![no_main]

use std::path::PathBuf;

use fontcomplete::{
    font::SourceFont,
    pipeline::{self, Completed, Options},
    plan::PlanOptions,
};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(font) = SourceFont::from_bytes(PathBuf::from("fuzz"), data.to_vec(), 0) else { return };
    let opts = Options { plan: PlanOptions { max_new: Some(50), ..PlanOptions::default() }, placer: "naive".into(), ..Options::default() };
    // Errors are fine (bad input); an empty plan writes nothing.
    let Ok(Completed { font: Some((bytes, _)), .. }) = pipeline::complete(&font, &opts) else { return };
    if let Err(e) = SourceFont::from_bytes(PathBuf::from("output"), bytes, 0) {
        panic!("the completed font fails validation: {e}");
    }
});
