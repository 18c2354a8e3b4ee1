//! A failure is reported once, then counted (issue 24). The first time a schema's callback
//! fails with a message it is reported whole, with its traceback; the same failure again (same
//! schema, callback and message) is only counted, and reported as one line, `... (repeated N
//! times in T s)`, at most every [`REPORT_EVERY`] of the runtime's clock, and once more when
//! a run ends with repeats not yet reported. So a parent whose arbitration keeps naming a
//! child that is not awake, or a region that keeps raising, costs one report, not one per
//! cycle.
use std::collections::HashMap;
use std::time::Duration;

use crate::error::CallbackError;
use crate::time::Time;

/// Repeats of one failure are reported at most this often.
pub const REPORT_EVERY: Duration = Duration::from_secs(10);

/// Distinct failures remembered; past this the oldest are forgotten (reported whole again if
/// they come back), so a failure whose message changes every time costs bounded memory.
const REMEMBERED: usize = 1024;

type Key = (usize, &'static str, String);

#[derive(Debug, Clone, Copy)]
struct Seen {
    /// When it was last reported (whole or as a count).
    reported: Time,
    /// Occurrences since then, not reported yet.
    unreported: u64,
}

/// What to do with one failure.
#[derive(Debug, PartialEq)]
pub(crate) enum Verdict {
    /// Report it as it is.
    Report(CallbackError),
    /// Report this summary of its repeats instead.
    Summary(CallbackError),
    /// Count it only.
    Counted,
}

#[derive(Debug, Default)]
pub(crate) struct Repeats {
    seen: HashMap<Key, Seen>,
}

fn summary(message: &str, count: u64, over: Duration) -> CallbackError {
    let times = if count == 1 { "time" } else { "times" };
    CallbackError::new(format!(
        "{message} (repeated {count} {times} in {:.0} s)",
        over.as_secs_f64().max(1.0)
    ))
}

impl Repeats {
    /// Decides about a failure of `schema`'s `callback` at `now`.
    pub(crate) fn judge(
        &mut self,
        schema: usize,
        callback: &'static str,
        error: CallbackError,
        now: Time,
    ) -> Verdict {
        let key = (schema, callback, error.message.clone());
        match self.seen.get_mut(&key) {
            None => {
                if self.seen.len() >= REMEMBERED {
                    self.forget_oldest();
                }
                self.seen.insert(
                    key,
                    Seen {
                        reported: now,
                        unreported: 0,
                    },
                );
                Verdict::Report(error)
            }
            Some(seen) => {
                seen.unreported += 1;
                let over = now.since(seen.reported);
                if over < REPORT_EVERY {
                    return Verdict::Counted;
                }
                let s = summary(&error.message, seen.unreported, over);
                *seen = Seen {
                    reported: now,
                    unreported: 0,
                };
                Verdict::Summary(s)
            }
        }
    }

    /// The repeats not reported yet, as summaries (the end of a run): (schema, callback, error).
    pub(crate) fn flush(&mut self, now: Time) -> Vec<(usize, &'static str, CallbackError)> {
        let mut out = Vec::new();
        for ((schema, callback, message), seen) in &mut self.seen {
            if seen.unreported > 0 {
                let over = now.since(seen.reported);
                out.push((*schema, *callback, summary(message, seen.unreported, over)));
                *seen = Seen {
                    reported: now,
                    unreported: 0,
                };
            }
        }
        out.sort_by_key(|(s, c, _)| (*s, *c));
        out
    }

    fn forget_oldest(&mut self) {
        if let Some(oldest) = (self.seen.iter())
            .min_by_key(|(_, s)| s.reported)
            .map(|(k, _)| k.clone())
        {
            self.seen.remove(&oldest);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(secs: f64) -> Time {
        Time::from_secs_f64(secs)
    }

    #[test]
    fn once_whole_then_counted_then_summed_up_every_ten_seconds() {
        let mut r = Repeats::default();
        let e = || CallbackError::new("boom");
        assert_eq!(r.judge(1, "iteration", e(), at(0.0)), Verdict::Report(e()));
        for i in 1..100 {
            assert_eq!(
                r.judge(1, "iteration", e(), at(f64::from(i) * 0.1)),
                Verdict::Counted
            );
        }
        let Verdict::Summary(s) = r.judge(1, "iteration", e(), at(10.0)) else {
            panic!("no summary after 10 s");
        };
        assert_eq!(s.message, "boom (repeated 100 times in 10 s)");
        assert!(s.traceback.is_empty(), "the traceback was given once");
        assert_eq!(r.judge(1, "iteration", e(), at(11.0)), Verdict::Counted);
        let flushed = r.flush(at(13.0));
        assert_eq!(flushed.len(), 1);
        assert_eq!(flushed[0].2.message, "boom (repeated 1 time in 3 s)");
        assert!(r.flush(at(14.0)).is_empty(), "nothing twice");
    }

    #[test]
    fn another_schema_callback_or_message_is_another_failure() {
        let mut r = Repeats::default();
        let e = |m: &str| CallbackError::new(m);
        assert!(matches!(
            r.judge(1, "iteration", e("a"), at(0.0)),
            Verdict::Report(_)
        ));
        assert!(matches!(
            r.judge(2, "iteration", e("a"), at(0.0)),
            Verdict::Report(_)
        ));
        assert!(matches!(
            r.judge(1, "region", e("a"), at(0.0)),
            Verdict::Report(_)
        ));
        assert!(matches!(
            r.judge(1, "iteration", e("b"), at(0.0)),
            Verdict::Report(_)
        ));
        assert_eq!(r.judge(2, "iteration", e("a"), at(1.0)), Verdict::Counted);
    }

    #[test]
    fn memory_is_bounded_when_every_message_differs() {
        let mut r = Repeats::default();
        for i in 0..5000 {
            let e = CallbackError::new(format!("error {i}"));
            assert!(matches!(
                r.judge(1, "iteration", e, at(f64::from(i))),
                Verdict::Report(_)
            ));
        }
        assert!(r.seen.len() <= REMEMBERED);
    }
}
