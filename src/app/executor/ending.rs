//! How an approved action ends: the robot, a timer, a trained probe's detector or the operator.

use std::time::Duration;

use crate::robot::{Completion, GroundAction};

/// How an action ends.
#[derive(Debug, Clone, PartialEq)]
pub enum Ending {
    /// The robot reports done.
    Robot,
    /// After this long.
    Timer(Duration),
    /// When the detector of `probe` sees the change; after `timeout` the operator is asked.
    Detector { probe: String, timeout: Duration },
    /// When the operator confirms the state; `why` says why no recogniser decides it.
    Operator { why: String },
}

/// What the executor knows about trained recognisers.
pub trait Recognisers {
    /// The probe that recognises `state` of `ingredient`, with the timeout to wait for
    /// it (by convention 3x the longest training timeline).
    fn probe_for(&self, ingredient: &str, state: &str) -> Option<(String, Duration)>;
}

/// No recognisers at all: every visual state is confirmed by the operator.
pub struct NoRecognisers;

impl Recognisers for NoRecognisers {
    fn probe_for(&self, _ingredient: &str, _state: &str) -> Option<(String, Duration)> {
        None
    }
}

/// A state name that is a duration (`thirty-seconds`, `3-minutes`, `half-a-minute`,
/// `1-hour`), as the time it stands for.
pub fn parse_duration_state(state: &str) -> Option<Duration> {
    let words: Vec<&str> = state
        .split(['-', '_', ' '])
        .filter(|w| !w.is_empty())
        .collect();
    let (unit, count) = words.split_last()?;
    let unit_s = match *unit {
        "second" | "seconds" | "sec" | "secs" | "s" => 1.0,
        "minute" | "minutes" | "min" | "mins" => 60.0,
        "hour" | "hours" => 3600.0,
        _ => return None,
    };
    let amount = match count {
        [] => 1.0,
        ["half", "a"] | ["half", "an"] | ["half"] => 0.5,
        ["a"] | ["an"] => 1.0,
        words => number_words(words)?,
    };
    (amount > 0.0).then(|| Duration::from_secs_f64(amount * unit_s))
}

fn number_words(words: &[&str]) -> Option<f64> {
    if let [single] = words
        && let Ok(n) = single.parse::<f64>()
    {
        return n.is_finite().then_some(n);
    }
    let mut total = 0.0;
    for word in words {
        let value = match *word {
            "one" => 1.0,
            "two" => 2.0,
            "three" => 3.0,
            "four" => 4.0,
            "five" => 5.0,
            "six" => 6.0,
            "seven" => 7.0,
            "eight" => 8.0,
            "nine" => 9.0,
            "ten" => 10.0,
            "eleven" => 11.0,
            "twelve" => 12.0,
            "fifteen" => 15.0,
            "twenty" => 20.0,
            "thirty" => 30.0,
            "forty" => 40.0,
            "fifty" => 50.0,
            "sixty" => 60.0,
            "ninety" => 90.0,
            "and" => 0.0,
            _ => return None,
        };
        total += value;
    }
    Some(total)
}

/// How `action` ends, given the recognisers at hand.
pub fn ending_for(action: &GroundAction, recognisers: &dyn Recognisers) -> Ending {
    if action.completion() == Completion::ByRobot {
        return Ending::Robot;
    }
    let Some(state) = action.target_state() else {
        return Ending::Operator {
            why: format!("{action} names no target state"),
        };
    };
    if let Some(duration) = parse_duration_state(state) {
        return Ending::Timer(duration);
    }
    let ingredient = action.ingredient().unwrap_or("");
    match recognisers.probe_for(ingredient, state) {
        Some((probe, timeout)) => Ending::Detector { probe, timeout },
        None => Ending::Operator {
            why: format!(
                "no recogniser exists for `{state}` of {ingredient}: confirm when it is reached"
            ),
        },
    }
}
