//! The report as rows (per layout, per placer), as the terminal table and as Markdown.

use std::collections::HashSet;

use super::report::{CharResult, EvalReport, LayoutRow};
use crate::layout::{Enclosure, Layout};
use crate::metrics::MetricsAcc;

/// Row order: layouts in `Layout::all()` order, an NL03 total after the NL03 variants, then "all".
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
    keys.push("all".into());
    keys
}

fn in_row(key: &str, layout: &str) -> bool {
    key == "all" || key == layout || (key == "NL03" && layout.starts_with("NL03"))
}

/// The rows of a report: per row key and placer, the means over the row's characters (in the
/// order of `results`).
pub(crate) fn summarise(results: &[CharResult], names: &[String]) -> Vec<LayoutRow> {
    let keys = row_keys(results);
    let mut accs: Vec<MetricsAcc> = names.iter().map(|_| MetricsAcc::default()).collect();
    for r in results {
        let in_keys: Vec<&String> = keys.iter().filter(|k| in_row(k, &r.layout)).collect();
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
            let rs: Vec<&CharResult> = results.iter().filter(|r| in_row(&key, &r.layout)).collect();
            let placers = names.iter().zip(&accs).map(|(n, acc)| (n.clone(), acc.summary(&key))).collect();
            LayoutRow {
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
            "compositions: {}   split seed {} / {:.0} % held out: {} train, {} held out, {} dropped (a part is held out too), {} evaluated",
            self.compositions,
            self.seed,
            self.holdout * 100.0,
            self.train,
            self.held_out,
            self.nested,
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
        let _ = writeln!(s, "{:<16} {:>5} {:>5} {:>5}  {:<10} {:>7} {:>7} {:>7} {:>8}", "layout", "n", "diff", "unblt", "placer", "MAE", "RMSE", "IoU", "chamfer");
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
                    let _ = writeln!(s, "{head}  {name:<10} {:>7.4} {:>7.4} {:>7.4} {:>8.3}{note}", m.mae, m.rmse, m.iou, m.chamfer);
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
        let _ = writeln!(s, "| layout | n | diff | placer | MAE | RMSE | IoU | chamfer (px) |");
        let _ = writeln!(s, "|---|---:|---:|---|---:|---:|---:|---:|");
        for r in &self.rows {
            for (k, name) in self.placers.iter().enumerate() {
                let m = &r.placers[name];
                let head = if k == 0 { format!("| {} | {} | {} ", r.layout, r.count, r.different) } else { "| | | ".to_string() };
                if m.n == 0 {
                    let _ = writeln!(s, "{head}| {name} | — | — | — | — |");
                } else {
                    let _ = writeln!(s, "{head}| {name} | {:.4} | {:.4} | {:.3} | {:.2} |", m.mae, m.rmse, m.iou, m.chamfer);
                }
            }
        }
        s
    }
}

impl EvalReport {
    /// The report as pretty-printed JSON (per-character figures included).
    pub fn json(&self) -> crate::error::Result<String> {
        serde_json::to_string_pretty(self).map_err(|e| crate::error::Error::Usage(e.to_string()))
    }
}
