//! Parts that would lie on each other, on a real fixture: a lower-left "enclosure" whose outer
//! part is a left part with a long last stroke (克 瓦 尾: no ⿺ form of them in the font, fewer
//! than `rebuild::MIN_REBUILDS` of its characters with them there) is placed side by side, so
//! its inner part shows; CAR alone put it inside the outer part's strokes (Smiley Sans: 30–60 %
//! of a part's ink under the other, the glyph reading as its outer part alone).

mod common;

use common::*;

#[test]
fn lower_left_left_parts_are_placed_side_by_side() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("SmileySans-compositions.ttf");
    let (report, out) = (dir.path().join("r.json"), dir.path().join("out.ttf"));
    let chars = "兞瓱屘瓩兡";
    let o = run(&[input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--chars", chars, "--report", report.to_str().unwrap(), "--log", "error"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    ots_ok(&out).unwrap();
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let generated = r["generated"].as_array().unwrap();
    for c in chars.chars() {
        let g = generated.iter().find(|g| g["char"] == c.to_string()).unwrap_or_else(|| panic!("{c} not built"));
        assert!(g["sequence"].as_str().unwrap().starts_with('⿺'), "{g}");
        let overlap = g["check"]["figures"]["overlap"].as_f64().unwrap();
        assert!(overlap <= fontcomplete::check::RETRY_OVERLAP, "{c}: {:.0} % of a part's ink under the other", 100.0 * overlap);
    }
}
