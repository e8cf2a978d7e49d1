//! Proof sheets of an evaluation (`--proof DIR`): per layout, strips of held-out characters (a
//! sample, the best and the worst per placer) with their parts, each placer's glyph, the truth and
//! the differences, and an `index.html` with the table.

use std::collections::HashMap;
use std::path::Path;

use kurbo::{BezPath, Rect};

use super::report::{CharResult, EvalReport, Held};
use crate::metrics::Metrics;
use crate::error::{Error, Result};
use crate::font::SourceFont;
use crate::proof::sheet::{TileSheet, html_escape};
use crate::raster;

pub(crate) struct ProofData<'a> {
    pub(crate) font: &'a SourceFont,
    pub(crate) em: Rect,
    pub(crate) held: &'a [Held],
    pub(crate) truth: &'a [Vec<f32>],
    pub(crate) generated: &'a [HashMap<char, BezPath>],
    pub(crate) report: &'a EvalReport,
}

/// Proof pixels are the metric pixels, enlarged by this factor (nearest neighbour).
const PROOF_SCALE: usize = 2;
const GUTTER: usize = 2;

fn grey(v: f32) -> [u8; 3] {
    let g = 255 - (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    [g, g, g]
}

/// Difference colour: generated only red, truth only blue, both black, neither white.
fn diff_colour(g: f32, t: f32) -> [u8; 3] {
    let (g, t) = (g.clamp(0.0, 1.0), t.clamp(0.0, 1.0));
    let c = |v: f32| (v * 255.0).round() as u8;
    [c(1.0 - t), c(1.0 - g.max(t)), c(1.0 - g)]
}

pub(crate) fn write_proofs(dir: &Path, d: &ProofData<'_>, columns: usize) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Io { path: dir.to_path_buf(), source: e })?;
    let r = d.report;
    let size = r.size;
    let idx: HashMap<char, usize> = d.held.iter().enumerate().map(|(i, h)| (h.comp.ch, i)).collect();
    let mut html = String::new();
    html.push_str("<!doctype html><meta charset=utf-8><title>fontcomplete eval</title>\n<style>body{font-family:sans-serif;margin:1em}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}img{image-rendering:pixelated}.strip{display:flex;gap:8px;align-items:flex-start;margin:6px 0 18px}.labels div{text-align:right;font-size:12px;display:flex;align-items:center;justify-content:flex-end}.chars td{text-align:center;font-size:12px;border:none;padding:0}</style>\n");
    html.push_str(&format!(
        "<h1>fontcomplete eval: {} (face {})</h1>\n<p>Held-out split: seed {}, {:.0}% per layout class (the training split); {} compositions, {} held out, {} evaluated. Images: em box at {}×{} px (shown ×{}). MAE/RMSE on [0,1] grey, IoU of ink ≥ 0.5, chamfer = symmetric mean ink-boundary distance in px. Difference: <span style=color:red>generated only</span>, <span style=color:blue>truth only</span>, both black.</p>\n",
        html_escape(&r.font.display().to_string()),
        r.index,
        r.seed,
        r.holdout * 100.0,
        r.compositions,
        r.held_out,
        r.evaluated,
        size,
        size,
        PROOF_SCALE
    ));
    if !r.car_models.is_empty() {
        html.push_str(&format!("<p>CAR models: {}</p>\n", html_escape(&r.car_models.join(", "))));
    }
    html.push_str("<table><tr><th>layout</th><th>n</th><th>diff</th><th>placer</th><th>MAE</th><th>RMSE</th><th>IoU</th><th>chamfer</th></tr>\n");
    for row in &r.rows {
        for (k, name) in r.placers.iter().enumerate() {
            let m = &row.placers[name];
            let head = if k == 0 {
                format!("<td rowspan={n}><a href=#{l}>{l}</a></td><td rowspan={n}>{}</td><td rowspan={n}>{}</td>", row.count, row.different, n = r.placers.len(), l = row.layout)
            } else {
                String::new()
            };
            if m.n == 0 {
                html.push_str(&format!("<tr>{head}<td>{name}</td><td colspan=4>not measured</td></tr>\n"));
            } else {
                html.push_str(&format!("<tr>{head}<td>{name}</td><td>{:.4}</td><td>{:.4}</td><td>{:.3}</td><td>{:.2}</td></tr>\n", m.mae, m.rmse, m.iou, m.chamfer));
            }
        }
    }
    html.push_str("</table>\n");

    // The tail first: the worst 48 of each placer over all layouts (largest chamfer), in strips of
    // 16; then per layout a sample, the best (IoU) and the worst (chamfer) of each placer.
    let tail_first = r.rows.iter().filter(|row| row.layout == "all");
    for row in tail_first.chain(r.rows.iter().filter(|row| row.layout != "all" && row.layout != "NL03")) {
        let all = row.layout == "all";
        let rs: Vec<&CharResult> = r.chars.iter().filter(|c| (all || c.layout == row.layout) && c.planned.is_some()).collect();
        if rs.is_empty() {
            continue;
        }
        let mut groups: Vec<(String, Vec<char>)> = Vec::new();
        if all {
            html.push_str("<h2 id=tail>worst 48 per placer, all layouts (chamfer)</h2>\n");
        } else {
            html.push_str(&format!("<h2 id={0}>{0}</h2>\n", row.layout));
            groups.push(("sample (split order)".into(), rs.iter().take(columns).map(|c| c.ch).collect()));
        }
        for (k, name) in r.placers.iter().enumerate() {
            let mut scored: Vec<(&CharResult, Metrics)> = rs.iter().filter_map(|c| c.metrics[k].map(|m| (*c, m))).collect();
            if scored.is_empty() {
                continue;
            }
            if !all {
                scored.sort_by(|a, b| b.1.iou.total_cmp(&a.1.iou).then(a.1.mae.total_cmp(&b.1.mae)));
                groups.push((format!("best for {name} (IoU)"), scored.iter().take(columns).map(|x| x.0.ch).collect()));
            }
            // Worst first by chamfer, ties by code point: the order of the report's tail lists.
            scored.sort_by(|a, b| b.1.chamfer.total_cmp(&a.1.chamfer).then(a.0.ch.cmp(&b.0.ch)));
            if all {
                for (s, strip) in scored.chunks(16).take(3).enumerate() {
                    groups.push((format!("worst for {name} (chamfer) {}–{}", 16 * s + 1, 16 * s + strip.len()), strip.iter().map(|x| x.0.ch).collect()));
                }
            } else {
                groups.push((format!("worst for {name} (chamfer)"), scored.iter().take(columns).map(|x| x.0.ch).collect()));
            }
        }
        let arity = if all { 3 } else { d.held.get(idx[&rs[0].ch]).map(|h| h.comp.parts.len()).unwrap_or(2) };
        let np = r.placers.len();
        let nrows = arity + np + 1 + np;
        let mut labels: Vec<String> = (0..arity).map(|i| format!("part {}", i + 1)).collect();
        labels.extend(r.placers.iter().cloned());
        labels.push("truth".into());
        labels.extend(r.placers.iter().map(|n| format!("diff {n}")));
        for (gi, (title, chars)) in groups.iter().enumerate() {
            let mut sheet = TileSheet::new(chars.len(), nrows, size, PROOF_SCALE, GUTTER);
            for (col, ch) in chars.iter().enumerate() {
                let i = idx[ch];
                let h = &d.held[i];
                for (p, (_, gid)) in h.comp.parts.iter().enumerate().take(arity) {
                    let img = d.font.outline(*gid).map(|o| raster::rasterize_em(&o, d.em, size)).unwrap_or_else(|_| vec![0.0; size * size]);
                    sheet.put(col, p, size, |k| grey(img[k]));
                }
                let t = &d.truth[i];
                for (k, g) in d.generated.iter().enumerate() {
                    let img = g.get(ch).map(|o| raster::rasterize_em(o, d.em, size)).unwrap_or_else(|| vec![0.0; size * size]);
                    sheet.put(col, arity + k, size, |q| grey(img[q]));
                    sheet.put(col, arity + np + 1 + k, size, |q| diff_colour(img[q], t[q]));
                }
                sheet.put(col, arity + np, size, |q| grey(t[q]));
            }
            let file = format!("{}-{}.png", row.layout, gi);
            sheet.save(&dir.join(&file))?;
            let step = (sheet.tile() + GUTTER) as f64;
            html.push_str(&format!("<h3>{}</h3>\n<div class=strip><div class=labels style=\"padding-top:{GUTTER}px\">", html_escape(title)));
            for l in &labels {
                html.push_str(&format!("<div style=\"height:{}px;margin-bottom:{GUTTER}px\">{}</div>", sheet.tile(), html_escape(l)));
            }
            html.push_str(&format!("</div><div><img src=\"{file}\" width={} height={}><table class=chars><tr>", sheet.width(), sheet.height()));
            for ch in chars {
                let c = r.chars.iter().find(|c| c.ch == *ch).unwrap();
                let figs: Vec<String> = c.metrics.iter().map(|m| m.map(|m| format!("{:.2}/{:.1}px", m.iou, m.chamfer)).unwrap_or_else(|| "–".into())).collect();
                let mut mark = if c.different { format!("<br>plan {}", html_escape(c.planned.as_deref().unwrap_or(""))) } else { String::new() };
                // Measured here, but completion leaves it out (a speck, parts on each other).
                let left: Vec<&str> = r.placers.iter().filter(|n| r.illegible.get(*n).is_some_and(|v| v.contains(ch))).map(String::as_str).collect();
                if !left.is_empty() {
                    mark.push_str(&format!("<br><b>left out</b> by completion ({})", html_escape(&left.join(", "))));
                }
                html.push_str(&format!(
                    "<td style=\"width:{step}px;max-width:{step}px\" title=\"U+{:04X} {}\">{} {}<br>{}{}</td>",
                    *ch as u32,
                    html_escape(&c.held_out),
                    ch,
                    html_escape(&c.held_out),
                    figs.join("<br>"),
                    mark
                ));
            }
            html.push_str("</tr></table></div></div>\n");
        }
        html.push_str(&format!("<p style=font-size:12px>IoU/chamfer under each column: {}</p>\n", r.placers.join(" ; ")));
    }
    let p = dir.join("index.html");
    std::fs::write(&p, html).map_err(|e| Error::Io { path: p.clone(), source: e })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diff_colours() {
        assert_eq!(diff_colour(1.0, 0.0), [255, 0, 0]);
        assert_eq!(diff_colour(0.0, 1.0), [0, 0, 255]);
        assert_eq!(diff_colour(1.0, 1.0), [0, 0, 0]);
        assert_eq!(diff_colour(0.0, 0.0), [255, 255, 255]);
    }
}
