//! Boxes of scaled offsets, and the JSON of enclosure bounds that may be infinite.

use serde::{Deserialize, Serialize};
use waverider_interval::Interval;

/// A box of scaled offsets, `lo[i] ≤ s_i ≤ hi[i]` within `[−1, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScaledBox {
    /// Lower corners.
    pub lo: [f64; 5],
    /// Upper corners.
    pub hi: [f64; 5],
}

impl ScaledBox {
    /// The whole box `[−1, 1]⁵` (directions with zero half-width pinned at 0).
    pub fn whole(half: &[f64; 5]) -> ScaledBox {
        let lo = std::array::from_fn(|i| if half[i] > 0.0 { -1.0 } else { 0.0 });
        let hi = std::array::from_fn(|i| if half[i] > 0.0 { 1.0 } else { 0.0 });
        ScaledBox { lo, hi }
    }

    /// The two halves along direction `i`.
    pub fn split(&self, i: usize) -> [ScaledBox; 2] {
        let m = 0.5 * (self.lo[i] + self.hi[i]);
        let (mut a, mut b) = (*self, *self);
        a.hi[i] = m;
        b.lo[i] = m;
        [a, b]
    }

    /// The direction of largest width.
    pub fn widest(&self) -> usize {
        (0..5)
            .max_by(|&a, &b| (self.hi[a] - self.lo[a]).total_cmp(&(self.hi[b] - self.lo[b])))
            .unwrap_or(0)
    }

    /// Volume relative to the whole box (`2^free` for the whole).
    pub fn volume(&self, half: &[f64; 5]) -> f64 {
        (0..5)
            .filter(|&i| half[i] > 0.0)
            .map(|i| (self.hi[i] - self.lo[i]) / 2.0)
            .product()
    }

    /// The centre.
    pub fn center(&self) -> [f64; 5] {
        std::array::from_fn(|i| 0.5 * (self.lo[i] + self.hi[i]))
    }

    pub(super) fn intervals(&self) -> [Interval; 5] {
        std::array::from_fn(|i| {
            Interval::try_new(self.lo[i], self.hi[i]).unwrap_or(Interval::ENTIRE)
        })
    }
}

/// JSON for enclosure bounds that may be infinite or NaN (an enclosure that overflowed, a box
/// with no valid enclosure): finite numbers as numbers, the others as the strings `"inf"`,
/// `"-inf"`, `"nan"` (JSON has no such numbers; serde_json would write `null` and could not
/// read it back).
pub(super) mod extended_f64 {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    #[serde(untagged)]
    enum Ext {
        Num(f64),
        Text(String),
    }

    fn to_ext(x: f64) -> Ext {
        match x {
            x if x.is_finite() => Ext::Num(x),
            x if x.is_nan() => Ext::Text("nan".into()),
            x if x > 0.0 => Ext::Text("inf".into()),
            _ => Ext::Text("-inf".into()),
        }
    }

    fn from_ext<E: Error>(e: Ext) -> Result<f64, E> {
        match e {
            Ext::Num(x) => Ok(x),
            Ext::Text(t) => match t.as_str() {
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                "nan" => Ok(f64::NAN),
                other => Err(E::custom(format!("not a number: {other:?}"))),
            },
        }
    }

    fn array<E: Error, const N: usize>(v: Vec<Ext>) -> Result<[f64; N], E> {
        if v.len() != N {
            return Err(E::custom(format!(
                "{} numbers where {N} were expected",
                v.len()
            )));
        }
        let mut out = [0.0; N];
        for (o, e) in out.iter_mut().zip(v) {
            *o = from_ext(e)?;
        }
        Ok(out)
    }

    /// `[f64; N]`.
    pub mod arr {
        use super::*;
        pub fn serialize<S: Serializer, const N: usize>(
            v: &[f64; N],
            s: S,
        ) -> Result<S::Ok, S::Error> {
            v.map(to_ext).serialize(s)
        }
        pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(
            d: D,
        ) -> Result<[f64; N], D::Error> {
            array(Vec::<Ext>::deserialize(d)?)
        }
    }

    /// `[[f64; 2]; 2]`.
    pub mod arr2x2 {
        use super::*;
        pub fn serialize<S: Serializer>(v: &[[f64; 2]; 2], s: S) -> Result<S::Ok, S::Error> {
            v.map(|r| r.map(to_ext)).serialize(s)
        }
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[[f64; 2]; 2], D::Error> {
            let rows = Vec::<Vec<Ext>>::deserialize(d)?;
            if rows.len() != 2 {
                return Err(D::Error::custom("2 rows expected"));
            }
            let mut it = rows.into_iter();
            let (a, b) = (it.next().unwrap_or_default(), it.next().unwrap_or_default());
            Ok([array(a)?, array(b)?])
        }
    }

    /// `f64`.
    pub mod scalar {
        use super::*;
        pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
            to_ext(*v).serialize(s)
        }
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
            from_ext(Ext::deserialize(d)?)
        }
    }
}
