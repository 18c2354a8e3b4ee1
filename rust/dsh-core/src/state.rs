//! Schema kinds and the states of the paper (section 3).

/// Perceptual schemas produce stimuli; motor schemas compete for control in their level.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    Perceptual,
    Motor,
}

/// The state of a schema. Perceptual schemas only use `Slept` and `Active`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum State {
    /// In the pool: its thread is parked and it costs no CPU.
    Slept,
    /// Awake, evaluating its activation region, which does not match the situation.
    Checking,
    /// Awake, its activation region matches, but it has not won its level.
    Ready,
    /// The winner of its level (motor) or updating its stimuli (perceptual).
    Active,
}

impl State {
    pub fn as_str(self) -> &'static str {
        match self {
            State::Slept => "SLEPT",
            State::Checking => "CHECKING",
            State::Ready => "READY",
            State::Active => "ACTIVE",
        }
    }
}

impl Kind {
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Perceptual => "perceptual",
            Kind::Motor => "motor",
        }
    }
}

impl std::fmt::Display for State {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
