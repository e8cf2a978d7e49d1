//! Ideographic description characters (IDCs) and the paper's layout classes NL00–NL05.

use serde::{Deserialize, Serialize};

/// An ideographic description character, U+2FF0–U+2FFF and U+31EF.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Idc {
    LeftRight,        // ⿰ U+2FF0
    TopBottom,        // ⿱ U+2FF1
    LeftMiddleRight,  // ⿲ U+2FF2
    TopMiddleBottom,  // ⿳ U+2FF3
    FullSurround,     // ⿴ U+2FF4
    SurroundAbove,    // ⿵ U+2FF5 (open at the bottom)
    SurroundBelow,    // ⿶ U+2FF6 (open at the top)
    SurroundLeft,     // ⿷ U+2FF7 (open on the right)
    SurroundUpperLeft,  // ⿸ U+2FF8
    SurroundUpperRight, // ⿹ U+2FF9
    SurroundLowerLeft,  // ⿺ U+2FFA
    Overlaid,         // ⿻ U+2FFB
    SurroundRight,    // ⿼ U+2FFC (Unicode 15.1, open on the left)
    SurroundLowerRight, // ⿽ U+2FFD (Unicode 15.1)
    HorizontalReflection, // ⿾ U+2FFE (unary)
    Rotation,         // ⿿ U+2FFF (unary)
    Subtraction,      // ㇯ U+31EF
}

impl Idc {
    pub fn from_char(c: char) -> Option<Idc> {
        use Idc::*;
        Some(match c {
            '\u{2FF0}' => LeftRight,
            '\u{2FF1}' => TopBottom,
            '\u{2FF2}' => LeftMiddleRight,
            '\u{2FF3}' => TopMiddleBottom,
            '\u{2FF4}' => FullSurround,
            '\u{2FF5}' => SurroundAbove,
            '\u{2FF6}' => SurroundBelow,
            '\u{2FF7}' => SurroundLeft,
            '\u{2FF8}' => SurroundUpperLeft,
            '\u{2FF9}' => SurroundUpperRight,
            '\u{2FFA}' => SurroundLowerLeft,
            '\u{2FFB}' => Overlaid,
            '\u{2FFC}' => SurroundRight,
            '\u{2FFD}' => SurroundLowerRight,
            '\u{2FFE}' => HorizontalReflection,
            '\u{2FFF}' => Rotation,
            '\u{31EF}' => Subtraction,
            _ => return None,
        })
    }

    pub fn to_char(self) -> char {
        use Idc::*;
        match self {
            LeftRight => '\u{2FF0}',
            TopBottom => '\u{2FF1}',
            LeftMiddleRight => '\u{2FF2}',
            TopMiddleBottom => '\u{2FF3}',
            FullSurround => '\u{2FF4}',
            SurroundAbove => '\u{2FF5}',
            SurroundBelow => '\u{2FF6}',
            SurroundLeft => '\u{2FF7}',
            SurroundUpperLeft => '\u{2FF8}',
            SurroundUpperRight => '\u{2FF9}',
            SurroundLowerLeft => '\u{2FFA}',
            Overlaid => '\u{2FFB}',
            SurroundRight => '\u{2FFC}',
            SurroundLowerRight => '\u{2FFD}',
            HorizontalReflection => '\u{2FFE}',
            Rotation => '\u{2FFF}',
            Subtraction => '\u{31EF}',
        }
    }

    /// Number of operands the IDC takes.
    pub fn arity(self) -> usize {
        match self {
            Idc::LeftMiddleRight | Idc::TopMiddleBottom => 3,
            Idc::HorizontalReflection | Idc::Rotation => 1,
            _ => 2,
        }
    }

    /// The paper's layout class, or `None` for forms that cannot be built by placing parts side by
    /// side (overlay, reflection, rotation, subtraction).
    pub fn layout(self) -> Option<Layout> {
        use Idc::*;
        Some(match self {
            LeftRight => Layout::LeftRight,
            TopBottom => Layout::TopBottom,
            LeftMiddleRight => Layout::LeftMiddleRight,
            TopMiddleBottom => Layout::TopMiddleBottom,
            FullSurround => Layout::Enclosed(Enclosure::Full),
            SurroundAbove => Layout::Enclosed(Enclosure::Above),
            SurroundBelow => Layout::Enclosed(Enclosure::Below),
            SurroundLeft => Layout::Enclosed(Enclosure::Left),
            SurroundUpperLeft => Layout::Enclosed(Enclosure::UpperLeft),
            SurroundUpperRight => Layout::Enclosed(Enclosure::UpperRight),
            SurroundLowerLeft => Layout::Enclosed(Enclosure::LowerLeft),
            SurroundRight => Layout::Enclosed(Enclosure::Right),
            SurroundLowerRight => Layout::Enclosed(Enclosure::LowerRight),
            Overlaid | HorizontalReflection | Rotation | Subtraction => return None,
        })
    }
}

/// NL03 sub-variants: which sides the outer component surrounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Enclosure {
    Full,       // ⿴ 国
    Above,      // ⿵ 同
    Below,      // ⿶ 凶
    Left,       // ⿷ 区
    UpperLeft,  // ⿸ 庆
    UpperRight, // ⿹ 句
    LowerLeft,  // ⿺ 这
    Right,      // ⿼
    LowerRight, // ⿽
}

impl Enclosure {
    pub const ALL: [Enclosure; 9] = [
        Enclosure::Full,
        Enclosure::Above,
        Enclosure::Below,
        Enclosure::Left,
        Enclosure::UpperLeft,
        Enclosure::UpperRight,
        Enclosure::LowerLeft,
        Enclosure::Right,
        Enclosure::LowerRight,
    ];
    pub fn index(self) -> usize {
        Enclosure::ALL.iter().position(|&e| e == self).unwrap_or(0)
    }

    /// The variant of the mirrored character: mirroring left↔right (`horizontal`) swaps the left
    /// and right sides the outer part covers (⿸ ↔ ⿹, ⿷ ↔ ⿼), top↔bottom swaps top and bottom
    /// (⿵ ↔ ⿶, ⿸ ↔ ⿺). The nine variants have distinct side sets, so this is exact.
    pub fn mirrored(self, horizontal: bool) -> Enclosure {
        let (l, r, t, b) = self.sides();
        let want = if horizontal { (r, l, t, b) } else { (l, r, b, t) };
        Enclosure::ALL.into_iter().find(|e| e.sides() == want).unwrap_or(self)
    }

    /// The sides the outer part covers: (left, right, top, bottom).
    pub fn sides(self) -> (bool, bool, bool, bool) {
        match self {
            Enclosure::Full => (true, true, true, true),
            Enclosure::Above => (true, true, true, false),
            Enclosure::Below => (true, true, false, true),
            Enclosure::Left => (true, false, true, true),
            Enclosure::Right => (false, true, true, true),
            Enclosure::UpperLeft => (true, false, true, false),
            Enclosure::UpperRight => (false, true, true, false),
            Enclosure::LowerLeft => (true, false, false, true),
            Enclosure::LowerRight => (false, true, false, true),
        }
    }
}

/// The paper's six layout classes. Parts are always listed in IDS order (left→right, top→bottom,
/// outer→inner).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Layout {
    /// NL00: one part filling the character (an IDS that is a single other character).
    Single,
    /// NL01 ⿰
    LeftRight,
    /// NL02 ⿱
    TopBottom,
    /// NL03 enclosed (⿴⿵⿶⿷⿸⿹⿺⿼⿽): part 0 outer, part 1 inner.
    Enclosed(Enclosure),
    /// NL04 ⿲
    LeftMiddleRight,
    /// NL05 ⿳
    TopMiddleBottom,
}

impl Layout {
    /// "NL01", "NL03-UpperLeft", ...
    pub fn code(self) -> String {
        match self {
            Layout::Single => "NL00".into(),
            Layout::LeftRight => "NL01".into(),
            Layout::TopBottom => "NL02".into(),
            Layout::Enclosed(e) => format!("NL03-{e:?}"),
            Layout::LeftMiddleRight => "NL04".into(),
            Layout::TopMiddleBottom => "NL05".into(),
        }
    }
    /// The layout class without the NL03 variant.
    pub fn class(self) -> &'static str {
        match self {
            Layout::Single => "NL00",
            Layout::LeftRight => "NL01",
            Layout::TopBottom => "NL02",
            Layout::Enclosed(_) => "NL03",
            Layout::LeftMiddleRight => "NL04",
            Layout::TopMiddleBottom => "NL05",
        }
    }
    pub fn arity(self) -> usize {
        match self {
            Layout::Single => 1,
            Layout::LeftMiddleRight | Layout::TopMiddleBottom => 3,
            _ => 2,
        }
    }
    /// Every layout, NL03 variants expanded, in a stable order (used for tables and statistics).
    pub fn all() -> Vec<Layout> {
        let mut v = vec![Layout::Single, Layout::LeftRight, Layout::TopBottom];
        v.extend(Enclosure::ALL.iter().map(|&e| Layout::Enclosed(e)));
        v.push(Layout::LeftMiddleRight);
        v.push(Layout::TopMiddleBottom);
        v
    }
    pub fn from_code(s: &str) -> Option<Layout> {
        Layout::all().into_iter().find(|l| l.code().eq_ignore_ascii_case(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn mirrored_enclosures() {
        use Enclosure::*;
        for (e, h, v) in [(Full, Full, Full), (Above, Above, Below), (Left, Right, Left), (UpperLeft, UpperRight, LowerLeft), (LowerLeft, LowerRight, UpperLeft)] {
            assert_eq!((e.mirrored(true), e.mirrored(false)), (h, v), "{e:?}");
        }
        for e in Enclosure::ALL {
            assert_eq!(e.mirrored(true).mirrored(true), e);
            assert_eq!(e.mirrored(false).mirrored(false), e);
        }
    }
    #[test]
    fn every_idc_round_trips_and_has_arity() {
        for cp in (0x2FF0..=0x2FFF).chain([0x31EF]) {
            let c = char::from_u32(cp).unwrap();
            let idc = Idc::from_char(c).unwrap();
            assert_eq!(idc.to_char(), c);
            assert!(matches!(idc.arity(), 1..=3));
        }
        assert_eq!(Idc::from_char('a'), None);
        assert_eq!(Idc::LeftRight.layout(), Some(Layout::LeftRight));
        assert_eq!(Idc::Overlaid.layout(), None);
        for l in Layout::all() {
            assert_eq!(Layout::from_code(&l.code()), Some(l));
        }
    }
}
