//! Goal-distance estimates for search, all computed on the delete relaxation.
//!
//! Every heuristic here works on one [`relaxed::RelaxedTask`] built once per task: each
//! operator becomes one relaxed operator per effect group (its unconditional adds, and
//! each conditional effect with the effect condition joined to the precondition).
//! `h_max` and `h_add` are Dijkstra-style explorations with per-operator counters,
//! `h_FF` extracts a relaxed plan from the `h_add` supporters and names preferred
//! operators, and LM-cut finds disjunctive action landmarks by repeated `h_max` cuts.
//! The landmark-count heuristic is the one that depends on the path as well as the
//! state: it counts the fact landmarks that a path has not reached yet or must reach
//! again, so searches tell it every transition they make.
//! Evaluations reuse their buffers, so a call allocates nothing after the first one.

mod exploration;
mod landmarks;
mod lmcut;
mod relaxed;

pub use exploration::{AdditiveHeuristic, FfHeuristic, MaxHeuristic};
pub use landmarks::{LandmarkCount, LandmarkGraph};
pub use lmcut::LmCutHeuristic;
pub use relaxed::{CostModel, RelaxedTask};

use super::task::OpId;

/// A heuristic value: an estimate of the cost to reach the goal, or a proof that the
/// goal cannot be reached from the state at all.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Estimate {
    /// Estimated remaining cost.
    Value(u64),
    /// The goal is unreachable even in the delete relaxation, so the state is a dead end.
    DeadEnd,
}

/// A state evaluator used by search. States are given as the packed words of
/// [`super::task::State::words`].
pub trait Heuristic {
    /// Estimates the cost to the goal from `state`.
    fn evaluate(&mut self, state: &[u64]) -> Estimate;

    /// Says that the successors of `state` are about to be evaluated, each through
    /// [`Heuristic::evaluate_successor`], so that a heuristic can share work between
    /// them. Nothing is computed until a successor is evaluated.
    fn begin_expansion(&mut self, _state: &[u64]) {}

    /// Estimates the cost to the goal from `state`, the successor by operator `op` of
    /// the state last given to [`Heuristic::begin_expansion`]. The estimate may depend
    /// on that parent (it stays admissible when `evaluate` is); by default it does not.
    fn evaluate_successor(&mut self, state: &[u64], _op: OpId) -> Estimate {
        self.evaluate(state)
    }

    /// Operators that the last evaluation considers promising in its state (applicable
    /// there); empty for heuristics that name none.
    fn preferred_operators(&self) -> &[OpId] {
        &[]
    }

    /// Says that the search registered its initial state, as state `id`. A heuristic
    /// whose estimate depends on the path (the landmark count) evaluates, on the next
    /// call of [`Heuristic::evaluate`], the state last announced here or by
    /// [`Heuristic::notify_transition`]; others ignore both calls.
    fn notify_initial_state(&mut self, _id: u32, _state: &[u64]) {}

    /// Says that the search reached state `child` from state `parent` by `op`, the
    /// first time or again on another path.
    fn notify_transition(
        &mut self,
        _parent: u32,
        _parent_state: &[u64],
        _op: OpId,
        _child: u32,
        _child_state: &[u64],
    ) {
    }

    /// Bytes the heuristic holds per state of the search (path information), to count
    /// against the search's memory limit.
    fn memory_bytes(&self) -> usize {
        0
    }
}
