//! Search for plans in a grounded [`Task`]: A* (optimal), eager and lazy greedy
//! best-first search (satisficing), each paired with a heuristic and chosen by name.
//!
//! [`solve`] is the one entry point: it takes a task and a [`SearchConfig`] (algorithm,
//! time and memory limits, an optional cancel flag) and returns the outcome with
//! statistics. States are stored once, packed, in a hash-consed registry; search nodes
//! are compact records indexed by state id; successors come from a precondition index
//! rather than a scan of all operators.

mod anytime;
mod astar;
mod elimination;
mod gbfs;
mod lazy;
mod open_list;
mod pruning;
mod registry;
mod space;
mod successors;

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use super::heuristic::{CostModel, FfHeuristic, LmCutHeuristic, MaxHeuristic};
use super::task::{Axioms, OpId, Task};
pub(crate) use elimination::{
    eliminate_redundant_actions, eliminate_redundant_actions_with_axioms,
};
use space::Space;

/// A search algorithm together with its heuristic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Algorithm {
    /// A* with LM-cut: optimal, handles conditional effects.
    AstarLmcut,
    /// A* with `h_max`: optimal, weaker than LM-cut.
    AstarHmax,
    /// Eager greedy best-first search with `h_FF` and preferred operators.
    GbfsFf,
    /// Lazy greedy best-first search with `h_FF`, preferred operators first.
    LazyFf,
    /// Lazy greedy search for a first plan, then weighted A* with `h_FF` restarted
    /// with falling weights under the best cost so far, until the time limit.
    AnytimeFf,
    /// As [`Algorithm::AnytimeFf`], guided by `h_FF` and the landmark count together,
    /// with preferred operators from both and lazy weighted A* restarts, as in LAMA.
    AnytimeLama,
}

impl Algorithm {
    /// Every algorithm, in the order the command line lists them.
    pub const ALL: [Algorithm; 6] = [
        Algorithm::AstarLmcut,
        Algorithm::AstarHmax,
        Algorithm::GbfsFf,
        Algorithm::LazyFf,
        Algorithm::AnytimeFf,
        Algorithm::AnytimeLama,
    ];

    /// The name used on the command line, e.g. `astar-lmcut`.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::AstarLmcut => "astar-lmcut",
            Algorithm::AstarHmax => "astar-hmax",
            Algorithm::GbfsFf => "gbfs-ff",
            Algorithm::LazyFf => "lazy-ff",
            Algorithm::AnytimeFf => "anytime-ff",
            Algorithm::AnytimeLama => "anytime-lama",
        }
    }

    /// True when the plans found are guaranteed to be of minimal cost.
    pub(crate) fn is_optimal(self) -> bool {
        matches!(self, Algorithm::AstarLmcut | Algorithm::AstarHmax)
    }
}

impl fmt::Display for Algorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Errors of the search module.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SearchError {
    /// A search name that is not in [`Algorithm::ALL`].
    #[error(
        "unknown search `{0}` (known: astar-lmcut, astar-hmax, gbfs-ff, lazy-ff, anytime-ff, anytime-lama)"
    )]
    UnknownAlgorithm(String),
}

impl FromStr for Algorithm {
    type Err = SearchError;

    fn from_str(name: &str) -> Result<Self, Self::Err> {
        Algorithm::ALL
            .into_iter()
            .find(|a| a.name().eq_ignore_ascii_case(name.trim()))
            .ok_or_else(|| SearchError::UnknownAlgorithm(name.to_string()))
    }
}

/// What to run and within which limits.
#[derive(Debug, Clone)]
pub struct SearchConfig {
    pub algorithm: Algorithm,
    /// Wall-clock budget of the search; none when unset.
    pub time_limit: Option<Duration>,
    /// Budget in bytes for the search's own data (states, nodes, open lists).
    pub memory_limit: Option<u64>,
    /// Set from another thread to stop the search early.
    pub cancel: Option<Arc<AtomicBool>>,
    /// Only plans that cost less than this are sought: paths that reach it (in g, or
    /// in g + h for A*, whose h is admissible) are pruned, and
    /// [`Outcome::Unsolvable`] then means that no cheaper plan exists.
    pub cost_bound: Option<u64>,
    /// Partial-order reduction for the optimal searches.
    pub pruning: Pruning,
}

/// Whether A* expands every applicable operator or a strong stubborn set of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pruning {
    /// Every applicable operator.
    None,
    /// Strong stubborn sets: orders of independent operators are tried once, and at
    /// least one optimal plan is kept (see the `pruning` module).
    #[default]
    StubbornSets,
}

impl SearchConfig {
    /// A configuration for `algorithm` without limits.
    pub fn new(algorithm: Algorithm) -> Self {
        SearchConfig {
            algorithm,
            time_limit: None,
            memory_limit: None,
            cancel: None,
            cost_bound: None,
            pruning: Pruning::default(),
        }
    }
}

/// Which limit stopped a search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    Time,
    Memory,
    /// The cancel flag was set.
    Cancelled,
}

impl fmt::Display for Limit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Limit::Time => "time limit reached",
            Limit::Memory => "memory limit reached",
            Limit::Cancelled => "search cancelled",
        })
    }
}

/// How a search ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// A plan (auxiliary operators included) and its cost.
    Plan { ops: Vec<OpId>, cost: u64 },
    /// The whole reachable space was searched (or the initial state is a relaxed dead
    /// end): no plan exists (none below the cost bound, when one is set).
    Unsolvable,
    /// A limit stopped the search before it was decided.
    LimitReached(Limit),
}

/// Counters of one search run.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SearchStats {
    pub expanded: u64,
    pub generated: u64,
    pub evaluated: u64,
    /// Closed states put back on the open list on a cheaper path (A* only).
    pub reopened: u64,
    /// Evaluated states the heuristic proved to be dead ends.
    pub dead_ends: u64,
    /// Distinct states registered.
    pub states: u64,
    pub search_time: Duration,
    /// Peak of the estimated bytes held by the search.
    pub peak_memory_bytes: u64,
}

impl fmt::Display for SearchStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "expanded {}, generated {}, evaluated {}, reopened {}, states {}, search time {:.3} s, search memory {:.1} MB",
            self.expanded,
            self.generated,
            self.evaluated,
            self.reopened,
            self.states,
            self.search_time.as_secs_f64(),
            self.peak_memory_bytes as f64 / 1e6
        )
    }
}

/// The outcome of [`solve`] with its statistics.
#[derive(Debug, Clone)]
pub struct SearchResult {
    pub outcome: Outcome,
    pub stats: SearchStats,
}

/// Searches `task` with the configured algorithm and limits. Plain and blocking: run it
/// on a worker thread when the caller must stay responsive, and stop it through
/// [`SearchConfig::cancel`].
pub fn solve(task: &Task, config: &SearchConfig) -> SearchResult {
    solve_with_axioms(task, &Axioms::default(), config)
}

/// [`solve`] for a task with derived facts: every state search builds gets its derived
/// facts from `axioms`, and the heuristics relax the axioms as zero-cost operators.
pub fn solve_with_axioms(task: &Task, axioms: &Axioms, config: &SearchConfig) -> SearchResult {
    solve_reporting_plans(task, axioms, config, &mut |_, _| {})
}

/// [`solve_with_axioms`] that also hands `on_plan` every plan an anytime search finds
/// that is cheaper than the ones before, with its cost, as soon as it is found; the
/// other searches find one plan and hand over none. A caller can thus keep the best
/// plan so far while the search goes on, e.g. when no time limit ends it early.
pub fn solve_reporting_plans(
    task: &Task,
    axioms: &Axioms,
    config: &SearchConfig,
    on_plan: &mut dyn FnMut(&[OpId], u64),
) -> SearchResult {
    let started = Instant::now();
    let mut space = Space::new(task, axioms, config);
    let mut outcome = match config.algorithm {
        Algorithm::AstarLmcut => {
            let mut h = LmCutHeuristic::with_axioms(task, axioms);
            let mut pruning = stubborn_sets(task, axioms, config);
            astar::astar(&mut space, &mut h, pruning.as_mut())
        }
        Algorithm::AstarHmax => {
            let mut h = MaxHeuristic::with_axioms(task, axioms, CostModel::Actual);
            let mut pruning = stubborn_sets(task, axioms, config);
            astar::astar(&mut space, &mut h, pruning.as_mut())
        }
        Algorithm::GbfsFf => {
            let mut h = FfHeuristic::with_axioms(task, axioms, CostModel::Unit);
            gbfs::eager_greedy(&mut space, &mut h)
        }
        Algorithm::LazyFf => {
            let mut h = FfHeuristic::with_axioms(task, axioms, CostModel::Unit);
            lazy::lazy_greedy(&mut space, &mut h)
        }
        Algorithm::AnytimeFf => {
            let (outcome, stats) = anytime::anytime(task, axioms, config, on_plan);
            return SearchResult { outcome, stats };
        }
        Algorithm::AnytimeLama => {
            let (outcome, stats) = anytime::anytime_landmarks(task, axioms, config, on_plan);
            return SearchResult { outcome, stats };
        }
    };
    // Greedy plans often carry detours; what is left of the time limit goes to removing
    // them. Optimal plans have none to remove.
    if !config.algorithm.is_optimal()
        && let Outcome::Plan { ops, cost } = &mut outcome
    {
        let deadline = config.time_limit.map(|limit| started + limit);
        let stop = || {
            deadline.is_some_and(|d| Instant::now() >= d)
                || config
                    .cancel
                    .as_ref()
                    .is_some_and(|c| c.load(Ordering::Relaxed))
        };
        let plan = std::mem::take(ops);
        *ops = eliminate_redundant_actions_with_axioms(task, axioms, &task.initial, plan, stop);
        *cost = task.plan_cost(ops);
    }
    SearchResult {
        outcome,
        stats: space.finish(),
    }
}

/// Stubborn sets when configured and sound: their interference analysis reads only
/// operator effects and preconditions, so an operator that changes a derived fact
/// through the axioms would look independent of those that need it.
fn stubborn_sets(
    task: &Task,
    axioms: &Axioms,
    config: &SearchConfig,
) -> Option<pruning::StubbornSets> {
    (config.pruning == Pruning::StubbornSets && axioms.is_empty())
        .then(|| pruning::StubbornSets::new(task))
}

#[cfg(test)]
mod tests;
