//! Placers chosen per layout: one batch is split by layout, each part sent to the placer chosen
//! for it, and the results put back in order. `auto` (the default) and `car` are built from it.

use kurbo::{Affine, Rect};

use super::placer::{PlaceRequest, Placed, Placer};
use crate::error::Result;
use crate::layout::Layout;

pub struct PerLayout {
    name: String,
    placers: Vec<Box<dyn Placer>>,
    pick: Box<dyn Fn(Layout) -> usize + Send + Sync>,
}

impl PerLayout {
    /// `pick(layout)` is an index into `placers`.
    pub fn new(name: impl Into<String>, placers: Vec<Box<dyn Placer>>, pick: impl Fn(Layout) -> usize + Send + Sync + 'static) -> PerLayout {
        PerLayout { name: name.into(), placers, pick: Box::new(pick) }
    }

    /// The placer used for a layout (for reports).
    pub fn placer_for(&self, layout: Layout) -> &str {
        self.placers.get((self.pick)(layout)).map(|p| p.name()).unwrap_or("?")
    }
}

impl Placer for PerLayout {
    fn name(&self) -> &str {
        &self.name
    }
    fn place(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> Result<Vec<Vec<Affine>>> {
        Ok(self.place_forms(em, requests)?.into_iter().map(|v| v.into_iter().map(|p| p.transform).collect()).collect())
    }
    fn place_forms(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> Result<Vec<Vec<Placed>>> {
        let mut out: Vec<Option<Vec<Placed>>> = vec![None; requests.len()];
        for (k, placer) in self.placers.iter().enumerate() {
            let idx: Vec<usize> = (0..requests.len()).filter(|&i| (self.pick)(requests[i].layout).min(self.placers.len() - 1) == k).collect();
            if idx.is_empty() {
                continue;
            }
            let sub: Vec<PlaceRequest<'_>> = idx.iter().map(|&i| requests[i].clone()).collect();
            let placed = placer.place_forms(em, &sub)?;
            for (i, p) in idx.into_iter().zip(placed) {
                out[i] = Some(p);
            }
        }
        Ok(out.into_iter().map(|p| p.unwrap_or_default()).collect())
    }
    /// The fallback of a single placer (`auto` is one harvest placer under its own name); a
    /// mixture per layout has no one placer to fall back to.
    fn fallback(&self) -> Option<&dyn Placer> {
        match self.placers.as_slice() {
            [one] => one.fallback(),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::place::geometric::NaivePlacer;
    use crate::place::placer::Part;
    use kurbo::{BezPath, Shape};

    struct Fixed(Affine);
    impl Placer for Fixed {
        fn name(&self) -> &str {
            "fixed"
        }
        fn place(&self, _: Rect, r: &[PlaceRequest<'_>]) -> Result<Vec<Vec<Affine>>> {
            Ok(r.iter().map(|q| vec![self.0; q.parts.len()]).collect())
        }
    }

    #[test]
    fn requests_go_to_the_placer_of_their_layout_and_come_back_in_order() {
        let mut p = BezPath::new();
        p.move_to((100.0, 100.0));
        p.line_to((900.0, 100.0));
        p.line_to((500.0, 800.0));
        p.close_path();
        let part = Part { outline: &p, bbox: p.bounding_box(), ch: None };
        let reqs: Vec<PlaceRequest<'_>> = [Layout::LeftRight, Layout::TopBottom, Layout::LeftRight]
            .iter()
            .map(|&layout| PlaceRequest { layout, parts: vec![part, part], target: None })
            .collect();
        let marker = Affine::translate((7.0, 7.0));
        let sel = PerLayout::new("t", vec![Box::new(NaivePlacer), Box::new(Fixed(marker))], |l| (l == Layout::TopBottom) as usize);
        let em = Rect::new(0.0, 0.0, 1000.0, 1000.0);
        let got = sel.place(em, &reqs).unwrap();
        let naive = NaivePlacer.place(em, &reqs).unwrap();
        assert_eq!(got[0], naive[0]);
        assert_eq!(got[1], vec![marker, marker]);
        assert_eq!(got[2], naive[2]);
        assert_eq!(sel.placer_for(Layout::TopBottom), "fixed");
    }
}
