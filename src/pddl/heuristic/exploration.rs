//! `h_max`, `h_add` and `h_FF`: one relaxed exploration with two ways of combining
//! precondition costs, plus relaxed-plan extraction for `h_FF`.

use super::relaxed::{MonotoneQueue, NO_OPERATOR, RelaxedTask, for_each_fact};
use super::{CostModel, Estimate, Heuristic};
use crate::pddl::task::{Axioms, FactId, OpId, Task};

const UNREACHED: u64 = u64::MAX;
const NO_SUPPORTER: u32 = u32::MAX;

/// How an operator's precondition costs add up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Combine {
    Max,
    Sum,
}

/// Per-evaluation record of one relaxed operator. Both fields are touched together
/// each time one of its preconditions is reached, so they share a cache line.
#[derive(Debug, Clone, Copy)]
struct OpState {
    /// Combined cost of the preconditions reached so far (sum or max).
    cost: u64,
    /// Preconditions not reached yet.
    unsatisfied: u32,
}

/// Buffers of one exploration, kept between calls.
#[derive(Debug, Clone)]
struct Exploration {
    relaxed: RelaxedTask,
    /// The state of every relaxed operator before an exploration, copied in at once.
    fresh: Vec<OpState>,
    ops: Vec<OpState>,
    fact_cost: Vec<u64>,
    supporter: Vec<u32>,
    queue: MonotoneQueue,
}

impl Exploration {
    fn new(task: &Task, axioms: &Axioms, costs: CostModel) -> Self {
        let relaxed = RelaxedTask::with_axioms(task, axioms, costs);
        let fresh: Vec<OpState> = relaxed
            .pre_counts()
            .into_iter()
            .map(|unsatisfied| OpState {
                cost: 0,
                unsatisfied,
            })
            .collect();
        Exploration {
            ops: fresh.clone(),
            fresh,
            fact_cost: vec![UNREACHED; relaxed.num_facts],
            supporter: vec![NO_SUPPORTER; relaxed.num_facts],
            queue: MonotoneQueue::default(),
            relaxed,
        }
    }

    /// True when relaxed operator `u` is applicable in `state`, the state last
    /// explored: its preconditions were all reached at cost 0 (cheap to test first;
    /// zero-cost operators can reach facts at cost 0 too) and all hold in `state`.
    fn applicable(&self, u: u32, state: &[u64]) -> bool {
        let op = self.ops[u as usize];
        let rt = &self.relaxed;
        op.unsatisfied == 0
            && op.cost == 0
            && rt
                .pre(u)
                .iter()
                .all(|&p| p == rt.true_fact || fact_in(state, p))
    }

    /// Runs the exploration from `state` until the goal fact is reached; returns its
    /// cost or [`UNREACHED`].
    fn run(&mut self, state: &[u64], combine: Combine) -> u64 {
        let rt = &self.relaxed;
        self.ops.copy_from_slice(&self.fresh);
        self.fact_cost.fill(UNREACHED);
        self.queue.clear();
        let (ops, fact_cost, supporter, queue) = (
            &mut self.ops,
            &mut self.fact_cost,
            &mut self.supporter,
            &mut self.queue,
        );
        for_each_fact(state, rt.num_task_facts, |f| {
            fact_cost[f as usize] = 0;
            supporter[f as usize] = NO_SUPPORTER;
            queue.push(0, f);
        });
        fact_cost[rt.true_fact as usize] = 0;
        supporter[rt.true_fact as usize] = NO_SUPPORTER;
        queue.push(0, rt.true_fact);
        while let Some((cost, fact)) = queue.pop() {
            if cost > fact_cost[fact as usize] {
                continue;
            }
            if fact == rt.goal_fact {
                return cost;
            }
            for &u in rt.pre_of(fact) {
                let ui = u as usize;
                let op = &mut ops[ui];
                op.cost = match combine {
                    Combine::Sum => op.cost.saturating_add(cost),
                    Combine::Max => op.cost.max(cost),
                };
                op.unsatisfied -= 1;
                if op.unsatisfied == 0 {
                    let reached = op.cost.saturating_add(rt.cost[ui]);
                    for &e in rt.eff(u) {
                        if reached < fact_cost[e as usize] {
                            fact_cost[e as usize] = reached;
                            supporter[e as usize] = u;
                            queue.push(reached, e);
                        }
                    }
                }
            }
        }
        UNREACHED
    }
}

fn fact_in(state: &[u64], fact: FactId) -> bool {
    let f = fact as usize;
    state.get(f / 64).is_some_and(|w| w & (1 << (f % 64)) != 0)
}

fn estimate(cost: u64) -> Estimate {
    if cost == UNREACHED {
        Estimate::DeadEnd
    } else {
        Estimate::Value(cost)
    }
}

/// `h_max` (Bonet and Geffner): the cost of the most expensive precondition chain;
/// admissible, weakly informed.
#[derive(Debug, Clone)]
pub struct MaxHeuristic {
    exploration: Exploration,
}

impl MaxHeuristic {
    /// Builds `h_max` for `task` with the given costs.
    pub fn new(task: &Task, costs: CostModel) -> Self {
        Self::with_axioms(task, &Axioms::default(), costs)
    }

    /// Builds it for `task` with its `axioms` as zero-cost relaxed operators.
    pub fn with_axioms(task: &Task, axioms: &Axioms, costs: CostModel) -> Self {
        MaxHeuristic {
            exploration: Exploration::new(task, axioms, costs),
        }
    }
}

impl Heuristic for MaxHeuristic {
    fn evaluate(&mut self, state: &[u64]) -> Estimate {
        estimate(self.exploration.run(state, Combine::Max))
    }
}

/// `h_add` (Bonet and Geffner): preconditions are assumed independent and their costs
/// summed; inadmissible, well informed for greedy search.
#[derive(Debug, Clone)]
pub struct AdditiveHeuristic {
    exploration: Exploration,
}

impl AdditiveHeuristic {
    /// Builds `h_add` for `task` with the given costs.
    pub fn new(task: &Task, costs: CostModel) -> Self {
        Self::with_axioms(task, &Axioms::default(), costs)
    }

    /// Builds it for `task` with its `axioms` as zero-cost relaxed operators.
    pub fn with_axioms(task: &Task, axioms: &Axioms, costs: CostModel) -> Self {
        AdditiveHeuristic {
            exploration: Exploration::new(task, axioms, costs),
        }
    }
}

impl Heuristic for AdditiveHeuristic {
    fn evaluate(&mut self, state: &[u64]) -> Estimate {
        estimate(self.exploration.run(state, Combine::Sum))
    }
}

/// `h_FF` (Hoffmann and Nebel): the cost of a relaxed plan read off the `h_add`
/// supporters, each original operator counted once. Its preferred operators are FF's
/// helpful actions: the operators applicable in the evaluated state that add a fact
/// the relaxed plan achieves in its first step. That is wider than the relaxed plan's
/// own applicable operators (Fast Downward's choice): among equally cheap supporters
/// the plan keeps one arbitrarily, and on tasks with many interchangeable means
/// (trucks, hoists) the ones it drops are often the way off a plateau.
#[derive(Debug, Clone)]
pub struct FfHeuristic {
    exploration: Exploration,
    op_cost: Vec<u64>,
    fact_marked: Vec<bool>,
    op_marked: Vec<bool>,
    marked_ops: Vec<OpId>,
    /// Operators already listed in `preferred` by the current evaluation.
    helpful_marked: Vec<bool>,
    stack: Vec<FactId>,
    touched: Vec<FactId>,
    preferred: Vec<OpId>,
}

impl FfHeuristic {
    /// Builds `h_FF` for `task` with the given costs.
    pub fn new(task: &Task, costs: CostModel) -> Self {
        Self::with_axioms(task, &Axioms::default(), costs)
    }

    /// Builds `h_FF` for `task` with its `axioms` as zero-cost relaxed operators; they
    /// are never counted in the relaxed plan's cost nor preferred.
    pub fn with_axioms(task: &Task, axioms: &Axioms, costs: CostModel) -> Self {
        let exploration = Exploration::new(task, axioms, costs);
        let op_cost = task
            .operators
            .iter()
            .map(|op| match costs {
                CostModel::Actual => u64::from(op.cost),
                CostModel::Unit => 1,
            })
            .collect();
        FfHeuristic {
            fact_marked: vec![false; exploration.relaxed.num_facts],
            op_marked: vec![false; task.operators.len()],
            helpful_marked: vec![false; task.operators.len()],
            exploration,
            op_cost,
            marked_ops: Vec::new(),
            stack: Vec::new(),
            touched: Vec::new(),
            preferred: Vec::new(),
        }
    }
}

impl Heuristic for FfHeuristic {
    fn evaluate(&mut self, state: &[u64]) -> Estimate {
        self.preferred.clear();
        let goal_cost = self.exploration.run(state, Combine::Sum);
        if goal_cost == UNREACHED {
            return Estimate::DeadEnd;
        }
        let ex = &self.exploration;
        let rt = &ex.relaxed;
        self.stack.clear();
        self.stack.push(rt.goal_fact);
        self.fact_marked[rt.goal_fact as usize] = true;
        self.touched.push(rt.goal_fact);
        let mut total = 0u64;
        while let Some(fact) = self.stack.pop() {
            let u = ex.supporter[fact as usize];
            if u == NO_SUPPORTER {
                continue;
            }
            let origin = rt.origin[u as usize];
            if origin != NO_OPERATOR && !self.op_marked[origin as usize] {
                self.op_marked[origin as usize] = true;
                self.marked_ops.push(origin);
                total = total.saturating_add(self.op_cost[origin as usize]);
            }
            for &p in rt.pre(u) {
                if !self.fact_marked[p as usize] {
                    self.fact_marked[p as usize] = true;
                    self.touched.push(p);
                    self.stack.push(p);
                }
            }
        }
        // Helpful actions: every applicable operator that adds a fact the relaxed plan
        // achieves in its first step, not only the supporter the plan happened to pick.
        for &f in &self.touched {
            let u = ex.supporter[f as usize];
            if u == NO_SUPPORTER || !ex.applicable(u, state) {
                continue;
            }
            for &a in rt.achievers(f) {
                let origin = rt.origin[a as usize];
                if origin != NO_OPERATOR
                    && !self.helpful_marked[origin as usize]
                    && ex.applicable(a, state)
                {
                    self.helpful_marked[origin as usize] = true;
                    self.preferred.push(origin);
                }
            }
        }
        for &o in &self.preferred {
            self.helpful_marked[o as usize] = false;
        }
        for &f in &self.touched {
            self.fact_marked[f as usize] = false;
        }
        self.touched.clear();
        for &o in &self.marked_ops {
            self.op_marked[o as usize] = false;
        }
        self.marked_ops.clear();
        Estimate::Value(total)
    }

    fn preferred_operators(&self) -> &[OpId] {
        &self.preferred
    }
}
