//! The readers of a ROS 2 robot: what each attends to (the feeds are their union) and, for a
//! reader that follows the robot (`Schema.follows = ("robot",)`), the trigger that makes its
//! next turn due when a message of one of its topics arrives.
use std::collections::BTreeMap;

use dsh_core::Trigger;

use super::Attention;

#[derive(Default)]
pub(super) struct Readers {
    attention: BTreeMap<String, Attention>,
    triggers: BTreeMap<String, Trigger>,
}

impl Readers {
    pub fn attend(&mut self, who: &str, attention: Attention) {
        self.attention.insert(who.to_owned(), attention);
    }

    pub fn trigger_on(&mut self, who: &str, trigger: Trigger) {
        self.triggers.insert(who.to_owned(), trigger);
    }

    /// `who` reads nothing any more, and is woken by nothing; false if it read nothing.
    pub fn ignore(&mut self, who: &str) -> bool {
        self.triggers.remove(who);
        self.attention.remove(who).is_some()
    }

    /// The union of what they attend to: what to subscribe.
    pub fn wanted(&self) -> Attention {
        (self.attention.values()).fold(Attention::default(), |a, b| Attention {
            scan: a.scan || b.scan,
            odometry: a.odometry || b.odometry,
            camera: a.camera || b.camera,
            sonar: a.sonar || b.sonar,
        })
    }

    /// Each trigger with what its reader attends to, for the feeds to fire.
    pub fn wakes(&self) -> Vec<(Attention, Trigger)> {
        (self.triggers.iter())
            .filter_map(|(who, t)| Some((*self.attention.get(who)?, t.clone())))
            .collect()
    }
}

/// The triggers among `wakes` of readers attending to what `topic` picks: fired by a feed
/// when its message is in, outside the lock of the latest messages.
pub(super) fn to_fire(
    wakes: &[(Attention, Trigger)],
    topic: fn(&Attention) -> bool,
) -> Vec<Trigger> {
    (wakes.iter())
        .filter(|(a, _)| topic(a))
        .map(|(_, t)| t.clone())
        .collect()
}

/// Fires `triggers`: a reader asleep by now, or a runtime gone, is simply not woken.
pub(super) fn fire(triggers: &[Trigger]) {
    for t in triggers {
        let _woken = t.fire();
    }
}
