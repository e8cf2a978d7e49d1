//! Shared helpers for the integration tests (included with `mod common;`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fonts-fixtures").join(name)
}

pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fontcomplete"))
}

pub fn run(args: &[&str]) -> Output {
    bin().args(args).env_remove("SOURCE_DATE_EPOCH").output().expect("run fontcomplete")
}

/// Completes `chars` in the fixture `font` with the default placer (`--chars … --report`), checks
/// that it succeeded and that the output passes ots-sanitize, and returns the report's generated
/// glyph of each character, in the order of `chars` (a character not built is a failure).
pub fn complete_chars(font: &str, chars: &str) -> Vec<serde_json::Value> {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture(font);
    let (report, out) = (dir.path().join("r.json"), dir.path().join("out.ttf"));
    let o = run(&[input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--chars", chars, "--report", report.to_str().unwrap(), "--log", "error"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    ots_ok(&out).unwrap();
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let generated = r["generated"].as_array().unwrap();
    chars.chars().map(|c| generated.iter().find(|g| g["char"] == c.to_string()).unwrap_or_else(|| panic!("{c} not built")).clone()).collect()
}

/// Asserts that no part of a `complete_chars` glyph lies on another: at most
/// `check::RETRY_OVERLAP` of a part's ink under another part (the report's self-check figure).
pub fn assert_parts_apart(what: &str, g: &serde_json::Value) {
    let overlap = g["check"]["figures"]["overlap"].as_f64().unwrap();
    assert!(overlap <= fontcomplete::check::RETRY_OVERLAP, "{what}: {:.0} % of a part's ink under the other", 100.0 * overlap);
}

/// Runs ots-sanitize; the validators are part of the test environment (.ci/run installs them), so
/// a missing tool is a failure, not a skip.
pub fn ots_ok(path: &Path) -> Result<(), String> {
    let out = Command::new("ots-sanitize").arg(path).output().map_err(|e| format!("ots-sanitize not runnable ({e}); install opentype-sanitizer"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!("ots-sanitize failed on {}: {}{}", path.display(), String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr)))
    }
}

/// Runs a python3 (fontTools) script with `args` and returns its standard output; a failing
/// script fails the test with its standard error.
pub fn python<S: AsRef<std::ffi::OsStr>>(script: &str, args: &[S]) -> Vec<u8> {
    let out = Command::new("python3").arg("-c").arg(script).args(args).output().expect("python3 with fontTools (pip install fonttools)");
    assert!(out.status.success(), "python3 script failed: {}", String::from_utf8_lossy(&out.stderr));
    out.stdout
}

/// Loads the font in fontTools and touches every table; returns the number of cmap entries.
pub fn fonttools_load(path: &Path) -> Result<usize, String> {
    let script = "import sys\nfrom fontTools.ttLib import TTFont\nf=TTFont(sys.argv[1])\nfor t in f.keys():\n    f[t]\ngs=f.getGlyphSet()\nfrom fontTools.pens.recordingPen import RecordingPen\nfor n in f.getGlyphOrder()[-50:]:\n    gs[n].draw(RecordingPen())\nprint(len(f.getBestCmap()))\n";
    let out = Command::new("python3").arg("-c").arg(script).arg(path).output().map_err(|e| format!("python3 not runnable: {e}"))?;
    if !out.status.success() {
        return Err(format!("fontTools failed on {}: {}", path.display(), String::from_utf8_lossy(&out.stderr)));
    }
    String::from_utf8_lossy(&out.stdout).trim().parse().map_err(|e| format!("{e}"))
}

/// Maximum distance between corresponding points of two paths with the same structure.
pub fn path_distance(a: &kurbo::BezPath, b: &kurbo::BezPath) -> Option<f64> {
    let pts = |p: &kurbo::BezPath| -> Vec<(u8, kurbo::Point)> {
        let mut v = Vec::new();
        for el in p.elements() {
            use kurbo::PathEl::*;
            match *el {
                MoveTo(p) => v.push((0, p)),
                LineTo(p) => v.push((1, p)),
                QuadTo(a, b) => v.extend([(2, a), (2, b)]),
                CurveTo(a, b, c) => v.extend([(3, a), (3, b), (3, c)]),
                ClosePath => {}
            }
        }
        v
    };
    let (pa, pb) = (pts(a), pts(b));
    if pa.len() != pb.len() || pa.iter().zip(&pb).any(|(x, y)| x.0 != y.0) {
        return None;
    }
    Some(pa.iter().zip(&pb).map(|(x, y)| x.1.distance(y.1)).fold(0.0, f64::max))
}

/// Symmetric Hausdorff distance between the point sets (on- and off-curve) of two paths.
pub fn point_hausdorff(a: &kurbo::BezPath, b: &kurbo::BezPath) -> f64 {
    let pts = |p: &kurbo::BezPath| -> Vec<kurbo::Point> {
        let mut v = Vec::new();
        for el in p.elements() {
            use kurbo::PathEl::*;
            match *el {
                MoveTo(p) | LineTo(p) => v.push(p),
                QuadTo(a, b) => v.extend([a, b]),
                CurveTo(a, b, c) => v.extend([a, b, c]),
                ClosePath => {}
            }
        }
        v
    };
    let (pa, pb) = (pts(a), pts(b));
    if pa.is_empty() || pb.is_empty() {
        return if pa.len() == pb.len() { 0.0 } else { f64::INFINITY };
    }
    let one_way = |x: &[kurbo::Point], y: &[kurbo::Point]| x.iter().map(|p| y.iter().map(|q| p.distance(*q)).fold(f64::INFINITY, f64::min)).fold(0.0, f64::max);
    one_way(&pa, &pb).max(one_way(&pb, &pa))
}
