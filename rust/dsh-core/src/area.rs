//! Declarative activation regions: areas of the stimulus space, as the paper draws them
//! (section 3.2), evaluated in Rust with no host callback, and shown as readable text.
//!
//! A comparison with a stimulus that was never published, or that is not a number, is false
//! (as a comparison with NaN is), so a region over missing perception never activates a
//! child; `!` of it is true.

use std::any::Any;
use std::fmt;
use std::sync::Arc;

use crate::context::Context;
use crate::schema::{CallbackResult, Region};

/// An area of the stimulus space: comparisons of numeric stimuli combined with and, or, not.
#[derive(Clone, Debug, PartialEq)]
pub enum Area {
    /// `schema.key < limit`
    Below(Stimulus, f64),
    /// `schema.key >= limit` (so `Below` and `Above` of one limit split the line)
    Above(Stimulus, f64),
    /// `low <= schema.key < high`
    Between(Stimulus, f64, f64),
    /// `schema.key` is a true boolean (or a non-zero number)
    Holds(Stimulus),
    And(Arc<Area>, Arc<Area>),
    Or(Arc<Area>, Arc<Area>),
    Not(Arc<Area>),
}

/// One stimulus: the perceptual schema that publishes it, and its key.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Stimulus {
    pub schema: String,
    pub key: String,
}

impl Stimulus {
    pub fn new(schema: impl Into<String>, key: impl Into<String>) -> Stimulus {
        Stimulus {
            schema: schema.into(),
            key: key.into(),
        }
    }

    /// Its numeric value now; `None` if never published or not a number.
    fn value(&self, cx: &Context) -> CallbackResult<Option<f64>> {
        let got = cx.stimulus(&self.schema, &self.key)?;
        Ok(got.and_then(|(v, _)| match v {
            crate::Value::Bool(b) => Some(if b { 1.0 } else { 0.0 }),
            v => v.as_f64(),
        }))
    }
}

impl fmt::Display for Stimulus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.schema, self.key)
    }
}

impl Area {
    pub fn and(self, other: Area) -> Area {
        Area::And(Arc::new(self), Arc::new(other))
    }

    pub fn or(self, other: Area) -> Area {
        Area::Or(Arc::new(self), Arc::new(other))
    }

    #[allow(clippy::should_implement_trait)] // `!area` reads worse than `area.not()` here
    pub fn not(self) -> Area {
        Area::Not(Arc::new(self))
    }

    /// Whether the situation now lies in this area.
    pub fn contains(&self, cx: &Context) -> CallbackResult<bool> {
        let within = |s: &Stimulus, test: &dyn Fn(f64) -> bool| Ok(s.value(cx)?.is_some_and(test));
        match self {
            Area::Below(s, limit) => within(s, &|v| v < *limit),
            Area::Above(s, limit) => within(s, &|v| v >= *limit),
            Area::Between(s, low, high) => within(s, &|v| *low <= v && v < *high),
            Area::Holds(s) => within(s, &|v| v != 0.0),
            Area::And(a, b) => Ok(a.contains(cx)? && b.contains(cx)?),
            Area::Or(a, b) => Ok(a.contains(cx)? || b.contains(cx)?),
            Area::Not(a) => Ok(!a.contains(cx)?),
        }
    }

    /// Writes the area, parenthesizing combinations inside combinations.
    fn write(&self, f: &mut fmt::Formatter<'_>, nested: bool) -> fmt::Result {
        let (open, close) = if nested { ("(", ")") } else { ("", "") };
        match self {
            Area::Below(s, x) => write!(f, "{s} < {x:?}"),
            Area::Above(s, x) => write!(f, "{s} >= {x:?}"),
            Area::Between(s, lo, hi) => write!(f, "{lo:?} <= {s} < {hi:?}"),
            Area::Holds(s) => write!(f, "{s}"),
            Area::And(a, b) | Area::Or(a, b) => {
                let op = if matches!(self, Area::And(..)) {
                    "&"
                } else {
                    "|"
                };
                f.write_str(open)?;
                a.write(f, true)?;
                write!(f, " {op} ")?;
                b.write(f, true)?;
                f.write_str(close)
            }
            Area::Not(a) => {
                f.write_str("~")?;
                a.write(f, !matches!(**a, Area::Holds(_)))
            }
        }
    }
}

impl fmt::Display for Area {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.write(f, false)
    }
}

impl Region for Area {
    fn matches(&self, cx: &Context) -> CallbackResult<bool> {
        self.contains(cx)
    }

    fn describe(&self) -> Option<String> {
        Some(self.to_string())
    }
}

/// Whether two regions are the same declarative area (so a re-modulation that gives the same
/// area again changes nothing). Two callables are never the same (each call may differ),
/// unless they are one region given again.
pub(crate) fn same(a: &dyn Region, b: &dyn Region) -> bool {
    if std::ptr::addr_eq(a, b) {
        return true; // the parent gave again the region its child has
    }
    match (
        (a as &dyn Any).downcast_ref::<Area>(),
        (b as &dyn Any).downcast_ref::<Area>(),
    ) {
        (Some(a), Some(b)) => a == b,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obstacle() -> Stimulus {
        Stimulus::new("obstacle", "distance")
    }

    #[test]
    fn areas_read_as_the_paper_draws_them() {
        let near = Area::Below(obstacle(), 1.0);
        assert_eq!(near.to_string(), "obstacle.distance < 1.0");
        let band = Area::Between(obstacle(), 0.2, 1.0);
        assert_eq!(band.to_string(), "0.2 <= obstacle.distance < 1.0");
        let both = near
            .clone()
            .and(Area::Holds(Stimulus::new("bumpers", "contact")).not());
        assert_eq!(
            both.to_string(),
            "obstacle.distance < 1.0 & ~bumpers.contact"
        );
        assert_eq!(
            Area::Above(obstacle(), 0.5).or(band).not().to_string(),
            "~(obstacle.distance >= 0.5 | 0.2 <= obstacle.distance < 1.0)"
        );
    }

    #[test]
    fn equal_areas_are_the_same_region_and_callables_only_when_given_again() {
        let a = Area::Below(obstacle(), 1.0);
        assert!(same(&a, &Area::Below(obstacle(), 1.0)));
        assert!(!same(&a, &Area::Below(obstacle(), 1.5)));
        assert!(!same(&a, &Area::Above(obstacle(), 1.0)));
        // Regions live in Arcs: two of one closure are two regions, one given again is one.
        // (It captures a value: two closures of no size could share an address.)
        let limit = 1.0;
        let f = move |_: &Context| -> CallbackResult<bool> { Ok(limit > 0.0) };
        let (one, two): (Arc<dyn Region>, Arc<dyn Region>) = (Arc::new(f), Arc::new(f));
        assert!(!same(&*one, &*two));
        assert!(same(&*one, &*one.clone()));
    }
}
