//! The report as rows (per layout, per placer), as the terminal table and as Markdown.

use std::collections::HashSet;

use std::collections::BTreeMap;

use super::report::{CharResult, EvalReport, LayoutRow, Tail, TailChar};
use crate::layout::{Enclosure, Layout};
use crate::metrics::MetricsAcc;

/// Row order: layouts in `Layout::all()` order, an NL03 total after the NL03 variants, then (with
/// `--nested`) "direct" and "nested" (characters whose parts were rebuilt first), then "all".
fn row_keys(results: &[CharResult]) -> Vec<String> {
    let present: HashSet<&str> = results.iter().map(|r| r.layout.as_str()).collect();
    let mut keys = Vec::new();
    let mut any03 = 0;
    for l in Layout::all() {
        let code = l.code();
        if present.contains(code.as_str()) {
            if matches!(l, Layout::Enclosed(_)) {
                any03 += 1;
            }
            keys.push(code);
        }
        if l == Layout::Enclosed(Enclosure::LowerRight) && any03 > 1 {
            keys.push("NL03".into());
        }
    }
    if results.iter().any(|r| r.nested) {
        keys.push("direct".into());
        keys.push("nested".into());
    }
    keys.push("all".into());
    keys
}

fn in_row(key: &str, r: &CharResult) -> bool {
    let layout = r.layout.as_str();
    key == "all" || key == layout || (key == "NL03" && layout.starts_with("NL03")) || (key == "nested" && r.nested) || (key == "direct" && !r.nested)
}

/// The tail thresholds in px at raster size `size`: 2 % and 4 % of the em.
pub(crate) fn tail_px(size: usize) -> [f64; 2] {
    [0.02 * size as f64, 0.04 * size as f64]
}

/// Per placer, its characters over the 2 % threshold, worst (largest chamfer) first.
pub(crate) fn tail_chars(results: &[CharResult], names: &[String], px: [f64; 2]) -> BTreeMap<String, Vec<TailChar>> {
    names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let mut v: Vec<TailChar> = results
                .iter()
                .filter_map(|r| {
                    let m = r.metrics.get(k).copied().flatten()?;
                    (m.chamfer > px[0]).then(|| TailChar { ch: r.ch, layout: r.layout.clone(), held_out: r.held_out.clone(), chamfer: m.chamfer, iou: m.iou })
                })
                .collect();
            v.sort_by(|a, b| b.chamfer.total_cmp(&a.chamfer).then(a.ch.cmp(&b.ch)));
            (name.clone(), v)
        })
        .collect()
}

/// The rows of a report: per row key and placer, the means over the row's characters (in the
/// order of `results`) and the tail (`px`: the thresholds of [`tail_px`]).
pub(crate) fn summarise(results: &[CharResult], names: &[String], px: [f64; 2]) -> Vec<LayoutRow> {
    let keys = row_keys(results);
    let mut accs: Vec<MetricsAcc> = names.iter().map(|_| MetricsAcc::default()).collect();
    for r in results {
        let in_keys: Vec<&String> = keys.iter().filter(|k| in_row(k, r)).collect();
        for (acc, m) in accs.iter_mut().zip(&r.metrics) {
            if let Some(m) = m {
                for k in &in_keys {
                    acc.add(k, m);
                }
            }
        }
    }
    keys.into_iter()
        .map(|key| {
            let rs: Vec<&CharResult> = results.iter().filter(|r| in_row(&key, r)).collect();
            let placers = names.iter().zip(&accs).map(|(n, acc)| (n.clone(), acc.summary(&key))).collect();
            let tail = names
                .iter()
                .enumerate()
                .map(|(k, n)| {
                    let ch: Vec<f64> = rs.iter().filter_map(|r| r.metrics.get(k).copied().flatten()).map(|m| m.chamfer).collect();
                    let over = |t: f64| ch.iter().filter(|&&c| c > t).count();
                    let (o2, o4) = (over(px[0]), over(px[1]));
                    let share = |o: usize| if ch.is_empty() { 0.0 } else { o as f64 / ch.len() as f64 };
                    (n.clone(), Tail { n: ch.len(), over_2pct: o2, over_4pct: o4, share_2pct: share(o2), share_4pct: share(o4) })
                })
                .collect();
            LayoutRow {
                tail,
                layout: key,
                count: rs.len(),
                different: rs.iter().filter(|r| r.different).count(),
                unbuilt: rs.iter().filter(|r| r.planned.is_none()).count(),
                placers,
            }
        })
        .collect()
}

impl EvalReport {
    /// The terminal table.
    pub fn table(&self) -> String {
        let mut s = String::new();
        use std::fmt::Write;
        let _ = writeln!(s, "font: {} (face {})", self.font.display(), self.index);
        let _ = writeln!(
            s,
            "compositions: {}   split seed {} / {:.0} % held out: {} train, {} held out, {} {} (a part is held out too), {} evaluated",
            self.compositions,
            self.seed,
            self.holdout * 100.0,
            self.train,
            self.held_out,
            self.nested,
            if self.nested_evaluated { "rebuilt with their parts" } else { "dropped" },
            self.evaluated
        );
        if !self.car_models.is_empty() {
            let _ = writeln!(s, "car models: {}", self.car_models.join(", "));
        }
        let _ = writeln!(
            s,
            "images: em box at {0}×{0} px; MAE/RMSE on [0,1] grey; IoU of ink ≥ 0.5; chamfer = symmetric mean ink-boundary distance in px at {0} px",
            self.size
        );
        let _ = writeln!(s, "tail: share of characters with chamfer over 2 % / 4 % of the em ({:.2} / {:.2} px)", self.tail_px[0], self.tail_px[1]);
        for (name, chars) in self.illegible.iter().filter(|(_, c)| !c.is_empty()) {
            let _ = writeln!(s, "{name}: {} drawn with a part too small to read or parts on each other (completion leaves them out; measured here): {}", chars.len(), chars.iter().collect::<String>());
        }
        let _ = writeln!(s, "{:<16} {:>5} {:>5} {:>5}  {:<10} {:>7} {:>7} {:>7} {:>8} {:>6} {:>6}", "layout", "n", "diff", "unblt", "placer", "MAE", "RMSE", "IoU", "chamfer", ">2%", ">4%");
        for r in &self.rows {
            for (k, name) in self.placers.iter().enumerate() {
                let head = if k == 0 {
                    format!("{:<16} {:>5} {:>5} {:>5}", r.layout, r.count, r.different, r.unbuilt)
                } else {
                    format!("{:<16} {:>5} {:>5} {:>5}", "", "", "", "")
                };
                let m = &r.placers[name];
                if m.n == 0 {
                    let _ = writeln!(s, "{head}  {name:<10} {:>7}", "—");
                } else {
                    let note = if m.n < r.count - r.unbuilt { format!("  (n={})", m.n) } else { String::new() };
                    let t = &r.tail[name];
                    let _ = writeln!(s, "{head}  {name:<10} {:>7.4} {:>7.4} {:>7.4} {:>8.3} {:>5.1}% {:>5.1}%{note}", m.mae, m.rmse, m.iou, m.chamfer, 100.0 * t.share_2pct, 100.0 * t.share_4pct);
                }
            }
        }
        let _ = writeln!(s, "({:.1} s)", self.seconds);
        s
    }

    /// The table as Markdown (for docs/results.md).
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        use std::fmt::Write;
        let _ = writeln!(s, "| layout | n | diff | placer | MAE | RMSE | IoU | chamfer (px) | > 2 % em | > 4 % em |");
        let _ = writeln!(s, "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|");
        for r in &self.rows {
            for (k, name) in self.placers.iter().enumerate() {
                let m = &r.placers[name];
                let head = if k == 0 { format!("| {} | {} | {} ", r.layout, r.count, r.different) } else { "| | | ".to_string() };
                if m.n == 0 {
                    let _ = writeln!(s, "{head}| {name} | — | — | — | — | — | — |");
                } else {
                    let t = &r.tail[name];
                    let _ = writeln!(s, "{head}| {name} | {:.4} | {:.4} | {:.3} | {:.2} | {:.1} % | {:.1} % |", m.mae, m.rmse, m.iou, m.chamfer, 100.0 * t.share_2pct, 100.0 * t.share_4pct);
                }
            }
        }
        s
    }
}

impl EvalReport {
    /// The report as pretty-printed JSON (per-character figures included).
    pub fn json(&self) -> crate::error::Result<String> {
        serde_json::to_string_pretty(self).map_err(|e| crate::error::Error::Internal(format!("eval report as JSON: {e}")))
    }
}
