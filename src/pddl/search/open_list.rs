//! Open lists of the greedy searches: buckets by heuristic value, ties taken first in,
//! first out or last in, first out, and two of them alternating (all successors /
//! successors by preferred operators), with boosting.

use std::collections::{BTreeMap, VecDeque};

/// Which of the entries with the same key comes out first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ties {
    /// The oldest: the search widens evenly across a plateau.
    Fifo,
    /// The newest: the search follows its latest line across a plateau, depth first.
    Lifo,
}

/// Entries grouped by key; the smallest key comes out first, ties as [`Ties`] says.
#[derive(Debug)]
pub struct BucketQueue<T> {
    buckets: BTreeMap<u32, VecDeque<T>>,
    len: usize,
    ties: Ties,
}

impl<T> BucketQueue<T> {
    pub fn new(ties: Ties) -> Self {
        BucketQueue {
            buckets: BTreeMap::new(),
            len: 0,
            ties,
        }
    }

    pub fn push(&mut self, key: u32, item: T) {
        self.buckets.entry(key).or_default().push_back(item);
        self.len += 1;
    }

    pub fn pop(&mut self) -> Option<T> {
        let mut entry = self.buckets.first_entry()?;
        let item = match self.ties {
            Ties::Fifo => entry.get_mut().pop_front(),
            Ties::Lifo => entry.get_mut().pop_back(),
        };
        if entry.get().is_empty() {
            entry.remove();
        }
        self.len -= 1;
        item
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// How much a preferred-successor queue is favoured after progress, as in Fast
/// Downward's alternation open list.
const BOOST: i64 = 1000;

/// Two bucket queues, one with every successor and one with only the successors
/// reached by preferred operators, taking turns; the preferred queue gets
/// [`BOOST`] extra turns whenever the search makes progress.
#[derive(Debug)]
pub struct Alternation<T> {
    all: BucketQueue<T>,
    preferred: BucketQueue<T>,
    /// Turns taken, minus boosts; the queue with fewer goes next.
    turns: [i64; 2],
}

impl<T: Copy> Alternation<T> {
    /// Two empty queues that break ties as `ties` says.
    pub fn new(ties: Ties) -> Self {
        Alternation {
            all: BucketQueue::new(ties),
            preferred: BucketQueue::new(ties),
            turns: [0, 0],
        }
    }

    /// Adds an entry to the all-successors queue, and to the preferred one too when
    /// `preferred`.
    pub fn push(&mut self, key: u32, item: T, preferred: bool) {
        self.all.push(key, item);
        if preferred {
            self.preferred.push(key, item);
        }
    }

    /// Takes the next entry from the queue whose turn it is.
    pub fn pop(&mut self) -> Option<T> {
        let use_preferred =
            !self.preferred.is_empty() && (self.all.is_empty() || self.turns[1] < self.turns[0]);
        if use_preferred {
            self.turns[1] += 1;
            self.preferred.pop()
        } else {
            self.turns[0] += 1;
            self.all.pop()
        }
    }

    /// Rewards progress by favouring the preferred queue.
    pub fn boost_preferred(&mut self) {
        self.turns[1] -= BOOST;
    }

    /// Number of entries in both queues.
    pub fn len(&self) -> usize {
        self.all.len() + self.preferred.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bucket_queue_is_ordered_by_key_then_by_its_tie_rule() {
        for (ties, expected) in [
            (Ties::Fifo, vec!['b', 'd', 'a', 'c']),
            (Ties::Lifo, vec!['d', 'b', 'c', 'a']),
        ] {
            let mut q = BucketQueue::new(ties);
            for (key, item) in [(3, 'a'), (1, 'b'), (3, 'c'), (1, 'd')] {
                q.push(key, item);
            }
            let order: Vec<char> = std::iter::from_fn(|| q.pop()).collect();
            assert_eq!(order, expected, "{ties:?}");
            assert!(q.is_empty());
        }
    }

    #[test]
    fn alternation_takes_turns_and_boost_favours_preferred() {
        let mut q = Alternation::new(Ties::Fifo);
        for i in 0..4 {
            q.push(i, i, i % 2 == 1);
        }
        // all: 0 1 2 3; preferred: 1 3. Turns alternate, all first on a tie.
        assert_eq!(q.pop(), Some(0));
        assert_eq!(q.pop(), Some(1));
        assert_eq!(q.pop(), Some(1));
        q.boost_preferred();
        assert_eq!(q.pop(), Some(3), "boosted preferred queue goes next");
        assert_eq!(q.pop(), Some(2), "preferred empty: all");
        assert_eq!(q.len(), 1);
    }
}
