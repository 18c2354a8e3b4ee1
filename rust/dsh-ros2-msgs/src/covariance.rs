//! `float64[36]`, the 6x6 row-major covariance of poses and twists. serde derives arrays of
//! at most 32 elements, so this one is (de)serialized by hand, as the fixed-length tuple CDR
//! expects (no length prefix).
use std::fmt;

use serde::de::{self, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

const N: usize = 36;

/// A 6x6 covariance (x, y, z, rotation about x, y, z), row-major. All zeros means unknown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Covariance(pub [f64; N]);

impl Default for Covariance {
    fn default() -> Self {
        Self([0.0; N])
    }
}

impl Covariance {
    /// A diagonal covariance.
    pub fn diagonal(d: [f64; 6]) -> Self {
        let mut c = [0.0; N];
        for (i, v) in d.into_iter().enumerate() {
            c[i * 7] = v;
        }
        Self(c)
    }
}

impl Serialize for Covariance {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(N)?;
        for v in &self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Elements;
        impl<'de> Visitor<'de> for Elements {
            type Value = Covariance;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "{N} float64 values")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Covariance, A::Error> {
                let mut c = [0.0; N];
                for (i, slot) in c.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance(c))
            }
        }
        d.deserialize_tuple(N, Elements)
    }
}
