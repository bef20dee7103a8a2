//! What every search algorithm shares: registered states, their search nodes, the
//! successor generator, reusable buffers, limits and statistics.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use super::registry::{StateId, StateRegistry};
use super::successors::{SuccessorGenerator, apply, holds};
use super::{Limit, Outcome, SearchConfig, SearchStats};
use crate::pddl::heuristic::{Estimate, Heuristic};
use crate::pddl::task::{AxiomBuffers, Axioms, OpId, Task};

/// `h` of a node proven to be a dead end.
pub(crate) const H_DEAD: u32 = u32::MAX;
/// `h` of a node not evaluated yet.
pub(crate) const H_UNKNOWN: u32 = u32::MAX - 1;
/// Largest stored heuristic value; larger estimates are clamped (still admissible).
const H_LARGEST: u64 = (u32::MAX - 2) as u64;
/// Parent of the initial state.
pub(crate) const NO_PARENT: StateId = StateId::MAX;

/// Limits are checked once per this many expansions and evaluations.
const CHECK_EVERY: u32 = 128;

/// The search node of one registered state.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node {
    /// Cost of the cheapest known path from the initial state.
    pub g: u64,
    pub parent: StateId,
    /// Operator that leads from the parent here.
    pub op: OpId,
    /// Heuristic value, [`H_DEAD`] or [`H_UNKNOWN`].
    pub h: u32,
    pub closed: bool,
}

/// States, nodes and buffers of one search run.
pub struct Space<'t> {
    pub task: &'t Task,
    /// Evaluated on every state built, so that registered states carry their derived
    /// facts.
    axioms: &'t Axioms,
    axiom_buffers: AxiomBuffers,
    pub registry: StateRegistry,
    pub nodes: Vec<Node>,
    generator: SuccessorGenerator,
    pub stats: SearchStats,
    /// Copy of the state being expanded (the registry may move while it grows).
    pub parent: Vec<u64>,
    /// The successor being built.
    pub child: Vec<u64>,
    /// Operators applicable in `parent`.
    pub applicable: Vec<OpId>,
    start: Instant,
    time_limit: Option<Duration>,
    memory_limit: Option<u64>,
    cancel: Option<Arc<AtomicBool>>,
    countdown: u32,
    /// Bytes held outside the space (open lists), reported by the algorithm.
    pub extra_bytes: usize,
    /// Paths must cost less than this ([`SearchConfig::cost_bound`]; `u64::MAX` if unset).
    pub bound: u64,
}

impl<'t> Space<'t> {
    /// An empty space for `task` under `config`'s limits.
    pub fn new(task: &'t Task, axioms: &'t Axioms, config: &SearchConfig) -> Self {
        let words = task.initial.words().len();
        Space {
            task,
            axioms,
            axiom_buffers: AxiomBuffers::default(),
            registry: StateRegistry::new(words),
            nodes: Vec::new(),
            generator: SuccessorGenerator::new(task),
            stats: SearchStats::default(),
            parent: vec![0; words],
            child: vec![0; words],
            applicable: Vec::new(),
            start: Instant::now(),
            time_limit: config.time_limit,
            memory_limit: config.memory_limit,
            cancel: config.cancel.clone(),
            countdown: 0,
            extra_bytes: 0,
            bound: config.cost_bound.unwrap_or(u64::MAX),
        }
    }

    /// Registers the initial state, with g = 0.
    pub(crate) fn register_initial(&mut self) -> StateId {
        let mut initial = self.task.initial.words().to_vec();
        self.axioms
            .evaluate_words(&mut initial, &mut self.axiom_buffers);
        let (id, _) = self.registry.insert(&initial);
        self.nodes.push(Node {
            g: 0,
            parent: NO_PARENT,
            op: OpId::MAX,
            h: H_UNKNOWN,
            closed: false,
        });
        id
    }

    /// Registers `self.child` reached from `parent` by `op`; returns its id and whether
    /// it is new (then its node is created with the given g).
    pub(crate) fn register_child(&mut self, parent: StateId, op: OpId, g: u64) -> (StateId, bool) {
        let (id, new) = self.registry.insert(&self.child);
        if new {
            self.nodes.push(Node {
                g,
                parent,
                op,
                h: H_UNKNOWN,
                closed: false,
            });
        }
        (id, new)
    }

    /// Evaluates `words` and stores the value in node `id`; `None` for a dead end.
    pub fn evaluate(
        &mut self,
        heuristic: &mut dyn Heuristic,
        id: StateId,
        child: bool,
    ) -> Option<u32> {
        self.count_evaluation();
        let words = if child { &self.child } else { &self.parent };
        let estimate = heuristic.evaluate(words);
        self.record(id, estimate)
    }

    /// Evaluates state `id`, built in `self.child` from `self.parent` by `op`, after
    /// [`Space::begin_expansion`]: the heuristic may reuse what it found for the parent.
    pub(crate) fn evaluate_successor(
        &mut self,
        heuristic: &mut dyn Heuristic,
        id: StateId,
        op: OpId,
    ) -> Option<u32> {
        self.count_evaluation();
        let estimate = heuristic.evaluate_successor(&self.child, op);
        self.record(id, estimate)
    }

    /// Evaluates state `id` (in `self.child` when `child`, else in `self.parent`) with
    /// every heuristic, writing their values into `values`; `false` as soon as one
    /// proves a dead end. The node keeps the first heuristic's value.
    pub(crate) fn evaluate_all(
        &mut self,
        heuristics: &mut [&mut dyn Heuristic],
        id: StateId,
        child: bool,
        values: &mut [u32],
    ) -> bool {
        self.count_evaluation();
        let words = if child { &self.child } else { &self.parent };
        for (heuristic, value) in heuristics.iter_mut().zip(values.iter_mut()) {
            match heuristic.evaluate(words) {
                Estimate::Value(v) => *value = v.min(H_LARGEST) as u32,
                Estimate::DeadEnd => {
                    self.stats.dead_ends += 1;
                    self.nodes[id as usize].h = H_DEAD;
                    return false;
                }
            }
        }
        self.nodes[id as usize].h = values.first().copied().unwrap_or(0);
        true
    }

    /// Tells every heuristic that the search registered its initial state `id`, loaded
    /// in `self.parent`.
    pub(crate) fn notify_initial(&self, heuristics: &mut [&mut dyn Heuristic], id: StateId) {
        for heuristic in heuristics.iter_mut() {
            heuristic.notify_initial_state(id, &self.parent);
        }
    }

    /// Tells every heuristic that `child`, built in `self.child`, was reached from
    /// `parent`, loaded in `self.parent`, by `op`.
    pub(crate) fn notify_transition(
        &self,
        heuristics: &mut [&mut dyn Heuristic],
        parent: StateId,
        op: OpId,
        child: StateId,
    ) {
        for heuristic in heuristics.iter_mut() {
            heuristic.notify_transition(parent, &self.parent, op, child, &self.child);
        }
    }

    fn count_evaluation(&mut self) {
        self.stats.evaluated += 1;
        // Evaluations count towards the next limit check too: one expansion can
        // evaluate many successors, each costly on large tasks.
        self.countdown = self.countdown.saturating_sub(1);
    }

    /// Tells the heuristic that the successors of `self.parent` come next.
    pub(crate) fn begin_expansion(&self, heuristic: &mut dyn Heuristic) {
        heuristic.begin_expansion(&self.parent);
    }

    /// Stores the estimate of state `id`; `None` for a dead end.
    fn record(&mut self, id: StateId, estimate: Estimate) -> Option<u32> {
        let h = match estimate {
            Estimate::Value(v) => v.min(H_LARGEST) as u32,
            Estimate::DeadEnd => {
                self.stats.dead_ends += 1;
                H_DEAD
            }
        };
        self.nodes[id as usize].h = h;
        (h != H_DEAD).then_some(h)
    }

    /// Copies state `id` into `self.parent` and lists its applicable operators.
    pub(crate) fn load_and_expand(&mut self, id: StateId) {
        self.parent.copy_from_slice(self.registry.get(id));
        self.applicable.clear();
        self.generator
            .applicable(self.task, &self.parent, &mut self.applicable);
        self.stats.expanded += 1;
    }

    /// Copies state `id` into `self.parent` without expanding it.
    pub fn load(&mut self, id: StateId) {
        self.parent.copy_from_slice(self.registry.get(id));
    }

    /// Builds in `self.child` the successor of `self.parent` by `op`.
    pub(crate) fn build_child(&mut self, op: OpId) {
        apply(
            &self.task.operators[op as usize],
            &self.parent,
            &mut self.child,
        );
        self.axioms
            .evaluate_words(&mut self.child, &mut self.axiom_buffers);
        self.stats.generated += 1;
    }

    /// True when the goal holds in `self.parent` (`child` false) or `self.child`.
    pub fn is_goal(&self, child: bool) -> bool {
        let words = if child { &self.child } else { &self.parent };
        self.task.goal.iter().all(|&f| holds(words, f))
    }

    /// Cost of operator `op`.
    pub fn cost(&self, op: OpId) -> u64 {
        u64::from(self.task.operators[op as usize].cost)
    }

    /// Estimated bytes held by the search.
    pub(crate) fn memory_bytes(&self) -> usize {
        self.registry.memory_bytes()
            + self.nodes.capacity() * std::mem::size_of::<Node>()
            + self.extra_bytes
    }

    /// Checks the limits every so often (cheap to call at every expansion).
    pub(crate) fn limit_reached(&mut self) -> Option<Limit> {
        if self.countdown > 0 {
            self.countdown -= 1;
            return None;
        }
        self.countdown = CHECK_EVERY;
        let bytes = self.memory_bytes() as u64;
        self.stats.peak_memory_bytes = self.stats.peak_memory_bytes.max(bytes);
        if let Some(limit) = self.time_limit
            && self.start.elapsed() >= limit
        {
            return Some(Limit::Time);
        }
        if let Some(limit) = self.memory_limit
            && bytes >= limit
        {
            return Some(Limit::Memory);
        }
        if let Some(cancel) = &self.cancel
            && cancel.load(Ordering::Relaxed)
        {
            return Some(Limit::Cancelled);
        }
        None
    }

    /// The operators on the path from the initial state to `id`.
    pub(crate) fn plan_to(&self, id: StateId) -> Vec<OpId> {
        let mut ops = Vec::new();
        let mut current = id;
        loop {
            let node = self.nodes[current as usize];
            if node.parent == NO_PARENT {
                break;
            }
            ops.push(node.op);
            current = node.parent;
        }
        ops.reverse();
        ops
    }

    /// The plan outcome for reaching state `id`.
    pub(crate) fn plan_outcome(&self, id: StateId) -> Outcome {
        let ops = self.plan_to(id);
        let cost = self.task.plan_cost(&ops);
        Outcome::Plan { ops, cost }
    }

    /// Closes the statistics at the end of a run.
    pub fn finish(&mut self) -> SearchStats {
        self.stats.search_time = self.start.elapsed();
        self.stats.states = self.registry.len() as u64;
        let bytes = self.memory_bytes() as u64;
        self.stats.peak_memory_bytes = self.stats.peak_memory_bytes.max(bytes);
        self.stats.clone()
    }
}
