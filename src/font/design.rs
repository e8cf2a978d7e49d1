//! A variable font's design space: its `fvar` axes, the regions its `gvar` tuples use, the
//! masters at which `crate::vary` draws new glyphs and the regions their deltas are stored on,
//! and the delta solution the writer stores. Read with the font (`SourceFont::design_space`).
//!
//! **Masters.** At least every peak of the font's own regions (a new glyph's parts vary over
//! those). A font with one axis also gets a master at each of its named instances (Thin, Light,
//! Regular, … of `fvar`), the new glyphs' regions then being tents between neighbouring masters
//! (piecewise linear along the axis, as a designer's masters interpolate): a user who picks an
//! instance from the menu gets new glyphs composed at that instance — the forms the default
//! chose, fitted and stroke-compensated there — rather than an interpolation between two other
//! weights, where the harvest's fit moves with the weight in steps. With more axes the named
//! instances are not a grid, and tents between them are not defined by neighbours: only the
//! font's own regions are used.

use read_fonts::{FontRef, TableProvider, types::F2Dot14};
use skrifa::{GlyphId, MetadataProvider, Tag};

use crate::error::{Error, Result};

/// At most this many distinct regions (masters): each master is a full composition pass.
pub const MAX_MASTERS: usize = 32;

/// One axis of `fvar`, in user units.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Axis {
    pub tag: String,
    pub min: f32,
    pub default: f32,
    pub max: f32,
}

/// A region of the design space: per axis (start, peak, end), normalised coordinates.
pub type Region = Vec<(f32, f32, f32)>;

/// The design space of a variable font and the regions its glyph variations use.
#[derive(Debug, Clone)]
pub struct DesignSpace {
    pub axes: Vec<Axis>,
    /// The font's `gvar` regions, one per distinct peak (the first with that peak, in glyph order).
    pub font_regions: Vec<Region>,
    /// The regions of the new glyphs' deltas, one per master (module docs): the font's own, or
    /// on one axis tents between neighbouring masters.
    pub regions: Vec<Region>,
    /// On one axis, the masters' positions (sorted, normalised): `regions` are [`tents`] through
    /// them, and a glyph may store a subset of them (`write::gvar`).
    pub positions: Option<Vec<f32>>,
}

/// One-axis tents through the sorted non-zero positions `at`: each from its inner neighbour (or
/// 0) through itself to its outer neighbour (the outermost ones end at themselves).
pub(crate) fn tents(at: &[f32]) -> Vec<Region> {
    let mut out = Vec::with_capacity(at.len());
    for (k, &p) in at.iter().enumerate() {
        let (lo, hi) = if p > 0.0 {
            let inner = if k > 0 && at[k - 1] > 0.0 { at[k - 1] } else { 0.0 };
            (inner, at.get(k + 1).copied().unwrap_or(p))
        } else {
            let inner = if at.get(k + 1).is_some_and(|&q| q < 0.0) { at[k + 1] } else { 0.0 };
            (if k > 0 { at[k - 1] } else { p }, inner)
        };
        out.push(vec![(lo, p, hi)]);
    }
    out
}

impl DesignSpace {
    /// The design space of a font with `fvar` (its masters: module docs); `Ok(None)` for a static font. Errors (malformed
    /// `fvar` or `gvar`, too many regions) are messages for the font's error.
    pub fn read(font: &FontRef<'_>, num_glyphs: u16) -> std::result::Result<Option<DesignSpace>, String> {
        let Ok(fvar) = font.fvar() else { return Ok(None) };
        let axes: Vec<Axis> = fvar
            .axes()
            .map_err(|e| format!("bad 'fvar' table: {e}"))?
            .iter()
            .map(|a| Axis { tag: a.axis_tag().to_string(), min: a.min_value().to_f32(), default: a.default_value().to_f32(), max: a.max_value().to_f32() })
            .collect();
        if axes.is_empty() {
            return Err("'fvar' has no axes".into());
        }
        let mut regions: Vec<Region> = Vec::new();
        if let Ok(gvar) = font.gvar() {
            if gvar.axis_count() as usize != axes.len() {
                return Err(format!("'gvar' has {} axes, 'fvar' {}", gvar.axis_count(), axes.len()));
            }
            if gvar.glyph_count() != num_glyphs {
                return Err(format!("'gvar' covers {} glyphs, maxp.numGlyphs is {num_glyphs}", gvar.glyph_count()));
            }
            for g in 0..num_glyphs as u32 {
                let data = gvar.glyph_variation_data(GlyphId::new(g)).map_err(|e| format!("'gvar' data of glyph {g}: {e}"))?;
                let Some(data) = data else { continue };
                for t in data.tuples() {
                    let peak = t.peak();
                    let (start, end) = (t.intermediate_start(), t.intermediate_end());
                    let region: Region = (0..axes.len())
                        .map(|a| {
                            let p = peak.get(a).map_or(0.0, |v| v.to_f32());
                            match (&start, &end) {
                                (Some(s), Some(e)) => (s.get(a).map_or(0.0, |v| v.to_f32()), p, e.get(a).map_or(0.0, |v| v.to_f32())),
                                _ => (p.min(0.0), p, p.max(0.0)),
                            }
                        })
                        .collect();
                    if region.iter().all(|r| r.1 == 0.0) {
                        continue; // applies nowhere
                    }
                    // One region per distinct peak: the masters are the peaks (a completed font's
                    // new glyphs have tents of their own between the same peaks).
                    if !regions.iter().any(|r: &Region| r.iter().zip(&region).all(|(a, b)| a.1 == b.1)) {
                        regions.push(region);
                        if regions.len() > MAX_MASTERS {
                            return Err(format!("'gvar' varies glyphs at more than {MAX_MASTERS} distinct peaks"));
                        }
                    }
                }
            }
        }
        let font_regions = regions.clone();
        let mut positions = None;
        if axes.len() == 1 && !regions.is_empty() {
            // Masters on the axis: the font's peaks and its named instances (normalised, F2Dot14).
            let mut at: Vec<f32> = regions.iter().map(|r| r[0].1).collect();
            for inst in font.named_instances().iter() {
                if let Some(c) = inst.location().coords().first() {
                    at.push(c.to_f32());
                }
            }
            at.retain(|p| *p != 0.0 && (-1.0..=1.0).contains(p));
            at.sort_by(f32::total_cmp);
            at.dedup();
            if at.len() > MAX_MASTERS {
                at.retain(|p| regions.iter().any(|r| r[0].1 == *p));
            }
            regions = tents(&at);
            positions = Some(at);
        }
        Ok(Some(DesignSpace { axes, font_regions, regions, positions }))
    }

    /// This design space, or with `peaks_only` the one whose masters are the peaks of the font's
    /// own regions only (`--masters peaks`).
    pub fn for_masters(&self, peaks_only: bool) -> DesignSpace {
        match (peaks_only, &self.positions) {
            (true, Some(_)) => {
                let mut at: Vec<f32> = self.font_regions.iter().map(|r| r[0].1).collect();
                at.sort_by(f32::total_cmp);
                DesignSpace { axes: self.axes.clone(), font_regions: self.font_regions.clone(), regions: tents(&at), positions: Some(at) }
            }
            _ => self.clone(),
        }
    }

    /// The masters: each region's peak, as normalised coordinates (one per axis).
    pub fn masters(&self) -> Vec<Vec<F2Dot14>> {
        self.regions.iter().map(|r| r.iter().map(|&(_, p, _)| F2Dot14::from_f32(p)).collect()).collect()
    }

    /// The scalar of `region` at normalised `coords` (the gvar tent rule).
    pub fn scalar(region: &Region, coords: &[f32]) -> f32 {
        let mut s = 1.0;
        for (a, &(start, peak, end)) in region.iter().enumerate() {
            let v = coords.get(a).copied().unwrap_or(0.0);
            if peak == 0.0 || v == peak {
                continue;
            }
            if start > peak || peak > end || (start < 0.0 && end > 0.0) {
                continue; // invalid tents are ignored on that axis, as the spec says
            }
            if v < start || v > end {
                return 0.0;
            }
            s *= if v < peak { (v - start) / (peak - start) } else { (end - v) / (end - peak) };
        }
        s
    }

    /// Per region, the deltas that make `default` + Σ scalarᵣ · deltaᵣ equal `masters[m]` at
    /// every master `m` (the regions' peaks): the system S·Δ = M − D with S[m][r] = scalarᵣ(peakₘ),
    /// solved once for all points (Gaussian elimination; regions are few). With regions that do
    /// not overlap at each other's peaks (a single axis with one peak per side), Δ = M − D.
    pub fn solve(&self, default: &[(f64, f64)], masters: &[Vec<(f64, f64)>]) -> Result<Vec<Vec<(f64, f64)>>> {
        let n = self.regions.len();
        if masters.len() != n || masters.iter().any(|m| m.len() != default.len()) {
            return Err(Error::Internal("masters do not match the regions or the default's points".into()));
        }
        let peaks: Vec<Vec<f32>> = self.regions.iter().map(|r| r.iter().map(|t| t.1).collect()).collect();
        let mut s: Vec<Vec<f64>> = (0..n).map(|m| (0..n).map(|r| DesignSpace::scalar(&self.regions[r], &peaks[m]) as f64).collect()).collect();
        // Right-hand sides: per master, the differences of every point.
        let mut rhs: Vec<Vec<(f64, f64)>> = masters.iter().map(|m| m.iter().zip(default).map(|(a, b)| (a.0 - b.0, a.1 - b.1)).collect()).collect();
        for col in 0..n {
            let pivot = (col..n).max_by(|&a, &b| s[a][col].abs().total_cmp(&s[b][col].abs())).unwrap_or(col);
            if s[pivot][col].abs() < 1e-9 {
                return Err(Error::Internal("the font's regions do not determine deltas at their peaks".into()));
            }
            s.swap(col, pivot);
            rhs.swap(col, pivot);
            for row in 0..n {
                if row == col || s[row][col] == 0.0 {
                    continue;
                }
                let f = s[row][col] / s[col][col];
                let pivot_row = s[col].clone();
                for (a, b) in s[row].iter_mut().zip(&pivot_row) {
                    *a -= f * b;
                }
                let (src, dst) = if row < col {
                    let (a, b) = rhs.split_at_mut(col);
                    (&b[0], &mut a[row])
                } else {
                    let (a, b) = rhs.split_at_mut(row);
                    (&a[col], &mut b[0])
                };
                for (d, s) in dst.iter_mut().zip(src.iter()) {
                    d.0 -= f * s.0;
                    d.1 -= f * s.1;
                }
            }
        }
        Ok(rhs.into_iter().enumerate().map(|(k, r)| r.into_iter().map(|(x, y)| (x / s[k][k], y / s[k][k])).collect()).collect())
    }

    /// Normalised coordinates of a location in user units (`wght=900`), through `avar`; axes not
    /// named stay at their default. Errors name an unknown axis or a value outside the axis.
    pub fn normalise(&self, font: &FontRef<'_>, user: &[(String, f32)]) -> Result<Vec<f32>> {
        for (tag, v) in user {
            let Some(a) = self.axes.iter().find(|a| &a.tag == tag) else {
                return Err(Error::Usage(format!("--location: the font has no '{tag}' axis (it has {})", self.axes.iter().map(|a| a.tag.as_str()).collect::<Vec<_>>().join(", "))));
            };
            if !(a.min..=a.max).contains(v) {
                return Err(Error::Usage(format!("--location: {tag}={v} outside the axis ({}..{})", a.min, a.max)));
            }
        }
        let settings: Vec<(Tag, f32)> = user.iter().map(|(t, v)| (Tag::new_checked(t.as_bytes()).unwrap_or(Tag::new(b"    ")), *v)).collect();
        let loc = font.axes().location(settings.iter().copied());
        Ok(loc.coords().iter().map(|c| c.to_f32()).collect())
    }
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tents_run_between_neighbouring_masters() {
        let t = tents(&[-1.0, -0.5, 0.39, 1.0]);
        assert_eq!(t, vec![vec![(-1.0, -1.0, -0.5)], vec![(-1.0, -0.5, 0.0)], vec![(0.0, 0.39, 1.0)], vec![(0.39, 1.0, 1.0)]]);
        // Between two masters the values interpolate linearly: at 0.695, half of each.
        let s = DesignSpace { axes: vec![], font_regions: vec![], regions: t, positions: None };
        let at = [0.695];
        assert!((DesignSpace::scalar(&s.regions[2], &at) - 0.5).abs() < 1e-6 && (DesignSpace::scalar(&s.regions[3], &at) - 0.5).abs() < 1e-6);
        assert_eq!(DesignSpace::scalar(&s.regions[1], &at), 0.0);
    }
}
