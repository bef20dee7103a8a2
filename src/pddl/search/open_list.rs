//! Open lists of the greedy searches: buckets by heuristic value, ties taken first in,
//! first out or last in, first out, and two of them alternating (all successors /
//! successors by preferred operators), with boosting.

use std::collections::{BTreeMap, VecDeque};

/// Which of the entries with the same key comes out first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Ties {
    /// The oldest: the search widens evenly across a plateau.
    Fifo,
    /// The newest: the search follows its latest line across a plateau, depth first.
    Lifo,
}

/// Entries grouped by key; the smallest key comes out first, ties as [`Ties`] says.
#[derive(Debug)]
pub(crate) struct BucketQueue<T> {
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

/// Bucket queues taking turns: for each of one or more keys (one per heuristic), one
/// queue with every successor and one with only the successors reached by preferred
/// operators. The preferred queues get [`BOOST`] extra turns whenever the search
/// makes progress.
#[derive(Debug)]
pub(crate) struct Alternation<T> {
    /// Queue `2k` holds every entry by key `k`, queue `2k + 1` the preferred ones.
    queues: Vec<BucketQueue<T>>,
    /// Turns taken by each queue, minus boosts; the queue with fewest goes next.
    turns: Vec<i64>,
}

impl<T: Copy> Alternation<T> {
    /// Two empty queues (all, preferred) for one key that break ties as `ties` says.
    pub fn new(ties: Ties) -> Self {
        Self::with_keys(ties, 1)
    }

    /// Two empty queues for each of `keys` keys (at least one).
    pub(crate) fn with_keys(ties: Ties, keys: usize) -> Self {
        let queues = (0..2 * keys.max(1))
            .map(|_| BucketQueue::new(ties))
            .collect();
        Alternation {
            queues,
            turns: vec![0; 2 * keys.max(1)],
        }
    }

    /// Adds an entry by its one key to the all-successors queue, and to the preferred
    /// one too when `preferred`.
    pub fn push(&mut self, key: u32, item: T, preferred: bool) {
        self.push_keys(&[key], item, preferred);
    }

    /// Adds an entry to every key's all-successors queue, and to the preferred ones
    /// too when `preferred`; `keys[k]` is its key in the queues of key `k`.
    pub(crate) fn push_keys(&mut self, keys: &[u32], item: T, preferred: bool) {
        for (k, &key) in keys.iter().enumerate().take(self.queues.len() / 2) {
            self.queues[2 * k].push(key, item);
            if preferred {
                self.queues[2 * k + 1].push(key, item);
            }
        }
    }

    /// Takes the next entry from the non-empty queue with the fewest turns (the
    /// first such on a tie, so all-successors before preferred).
    pub fn pop(&mut self) -> Option<T> {
        let next = (0..self.queues.len())
            .filter(|&q| !self.queues[q].is_empty())
            .min_by_key(|&q| self.turns[q])?;
        self.turns[next] += 1;
        self.queues[next].pop()
    }

    /// Rewards progress by favouring the preferred queues.
    pub(crate) fn boost_preferred(&mut self) {
        for turns in self.turns.iter_mut().skip(1).step_by(2) {
            *turns -= BOOST;
        }
    }

    /// Number of entries in all queues.
    pub fn len(&self) -> usize {
        self.queues.iter().map(BucketQueue::len).sum()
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

    #[test]
    fn alternation_over_two_keys_orders_each_queue_by_its_own_key() {
        let mut q = Alternation::with_keys(Ties::Fifo, 2);
        // 'a' is best by the first key, 'b' by the second; only 'b' is preferred.
        q.push_keys(&[1, 9], 'a', false);
        q.push_keys(&[5, 2], 'b', true);
        assert_eq!(q.len(), 6);
        // Turns go to the queues in order: first key all, its preferred, second key
        // all, its preferred.
        assert_eq!(q.pop(), Some('a'));
        assert_eq!(q.pop(), Some('b'));
        assert_eq!(q.pop(), Some('b'));
        q.boost_preferred();
        assert_eq!(
            q.pop(),
            Some('b'),
            "the boosted preferred queue of the second key"
        );
        assert_eq!(q.pop(), Some('b'), "first key's all queue");
        assert_eq!(q.pop(), Some('a'), "second key's all queue");
        assert_eq!(q.pop(), None);
    }
}
