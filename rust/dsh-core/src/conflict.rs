//! Per-level action selection: who wins a level, and the default rules for conflicts.
//!
//! These are pure functions over a snapshot of the siblings, so the decision logic can be
//! tested and measured apart from threads and locks.

/// Why a level needs fine-grained arbitration.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Situation {
    /// More than one child's activation region matches.
    Overlap,
    /// No child's activation region matches (absence of control).
    Absence,
}

impl Situation {
    pub fn as_str(self) -> &'static str {
        match self {
            Situation::Overlap => "overlap",
            Situation::Absence => "absence",
        }
    }
}

/// One child of a level, as seen at the moment of a decision.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Sibling {
    pub id: usize,
    /// Its activation region matched at its last iteration.
    pub wants: bool,
    pub active: bool,
    /// Marked by the parent as the level's default (wins on absence).
    pub default: bool,
    /// A callback of this child failed; it does not compete until it is woken again.
    pub faulted: bool,
}

/// The outcome of the coarse-grained competition of a level.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Competition {
    /// Exactly one child wants control.
    Winner(usize),
    /// The parent must arbitrate among `candidates` (empty on absence).
    Conflict {
        situation: Situation,
        candidates: Vec<usize>,
    },
}

/// Coarse-grained arbitration by activation regions. Siblings are in wake order.
pub fn compete(siblings: &[Sibling]) -> Competition {
    let mut candidates = siblings
        .iter()
        .filter(|s| s.wants && !s.faulted)
        .map(|s| s.id);
    match (candidates.next(), candidates.next()) {
        (Some(only), None) => Competition::Winner(only),
        (None, _) => Competition::Conflict {
            situation: Situation::Absence,
            candidates: vec![],
        },
        (Some(a), Some(b)) => {
            let mut all = vec![a, b];
            all.extend(candidates);
            Competition::Conflict {
                situation: Situation::Overlap,
                candidates: all,
            }
        }
    }
}

/// The rule used when the parent defines no arbitration (DESIGN section 3): on absence the
/// level's default child wins, otherwise nobody; on overlap the ACTIVE child keeps control,
/// otherwise the first candidate in wake order.
pub fn default_rule(
    siblings: &[Sibling],
    situation: Situation,
    candidates: &[usize],
) -> Option<usize> {
    match situation {
        Situation::Absence => siblings
            .iter()
            .find(|s| s.default && !s.faulted)
            .map(|s| s.id),
        Situation::Overlap => siblings
            .iter()
            .find(|s| s.active && candidates.contains(&s.id))
            .map(|s| s.id)
            .or_else(|| candidates.first().copied()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sib(id: usize, wants: bool) -> Sibling {
        Sibling {
            id,
            wants,
            active: false,
            default: false,
            faulted: false,
        }
    }

    #[test]
    fn single_candidate_wins() {
        let level = [sib(1, false), sib(2, true), sib(3, false)];
        assert_eq!(compete(&level), Competition::Winner(2));
    }

    #[test]
    fn overlap_lists_candidates_in_wake_order() {
        let level = [sib(7, true), sib(2, false), sib(5, true)];
        assert_eq!(
            compete(&level),
            Competition::Conflict {
                situation: Situation::Overlap,
                candidates: vec![7, 5]
            }
        );
    }

    #[test]
    fn faulted_children_do_not_compete() {
        let mut level = [sib(1, true), sib(2, true)];
        level[0].faulted = true;
        assert_eq!(compete(&level), Competition::Winner(2));
        level[1].faulted = true;
        assert!(matches!(
            compete(&level),
            Competition::Conflict {
                situation: Situation::Absence,
                ..
            }
        ));
    }

    #[test]
    fn default_rule_on_absence_picks_the_default_child() {
        let mut level = [sib(1, false), sib(2, false), sib(3, false)];
        assert_eq!(default_rule(&level, Situation::Absence, &[]), None);
        level[2].default = true;
        assert_eq!(default_rule(&level, Situation::Absence, &[]), Some(3));
        level[2].faulted = true;
        assert_eq!(default_rule(&level, Situation::Absence, &[]), None);
    }

    #[test]
    fn default_rule_on_overlap_keeps_the_active_child() {
        let mut level = [sib(1, true), sib(2, true), sib(3, true)];
        assert_eq!(
            default_rule(&level, Situation::Overlap, &[1, 2, 3]),
            Some(1)
        );
        level[1].active = true;
        assert_eq!(
            default_rule(&level, Situation::Overlap, &[1, 2, 3]),
            Some(2)
        );
        // The active child that no longer wants control does not keep it.
        assert_eq!(default_rule(&level, Situation::Overlap, &[1, 3]), Some(1));
    }
}
