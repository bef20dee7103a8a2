//! Hash-consed storage of the states a search has seen.

/// Dense id of a registered state, in registration order.
pub(crate) type StateId = u32;

const EMPTY: u32 = u32::MAX;

/// Stores every distinct state once, packed in one arena of words, and finds the id of
/// a state through an open-addressing hash table of ids.
#[derive(Debug, Clone)]
pub(crate) struct StateRegistry {
    words_per_state: usize,
    arena: Vec<u64>,
    len: usize,
    table: Vec<u32>,
}

impl StateRegistry {
    /// An empty registry for states of `words_per_state` words.
    pub fn new(words_per_state: usize) -> Self {
        StateRegistry {
            words_per_state,
            arena: Vec::new(),
            len: 0,
            table: vec![EMPTY; 1024],
        }
    }

    /// Number of registered states.
    pub fn len(&self) -> usize {
        self.len
    }

    /// The words of state `id`.
    pub fn get(&self, id: StateId) -> &[u64] {
        let start = id as usize * self.words_per_state;
        &self.arena[start..start + self.words_per_state]
    }

    /// Bytes held by the arena and the table.
    pub(crate) fn memory_bytes(&self) -> usize {
        self.arena.capacity() * 8 + self.table.capacity() * 4
    }

    /// The id of `words`, registering them if new; the flag says whether they were.
    pub fn insert(&mut self, words: &[u64]) -> (StateId, bool) {
        debug_assert_eq!(words.len(), self.words_per_state);
        let mask = self.table.len() - 1;
        let mut slot = hash_words(words) as usize & mask;
        loop {
            let id = self.table[slot];
            if id == EMPTY {
                break;
            }
            if self.get(id) == words {
                return (id, false);
            }
            slot = (slot + 1) & mask;
        }
        let id = self.len as StateId;
        self.arena.extend_from_slice(words);
        self.len += 1;
        self.table[slot] = id;
        if self.len * 4 > self.table.len() * 3 {
            self.grow();
        }
        (id, true)
    }

    fn grow(&mut self) {
        let size = self.table.len() * 2;
        let mask = size - 1;
        let mut table = vec![EMPTY; size];
        for id in 0..self.len as StateId {
            let mut slot = hash_words(self.get(id)) as usize & mask;
            while table[slot] != EMPTY {
                slot = (slot + 1) & mask;
            }
            table[slot] = id;
        }
        self.table = table;
    }
}

/// A fast, well-mixed hash of packed state words.
fn hash_words(words: &[u64]) -> u64 {
    let mut h = 0x9e37_79b9_7f4a_7c15u64 ^ words.len() as u64;
    for &w in words {
        h = (h.rotate_left(5) ^ w).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    // Final avalanche (MurmurHash3's fmix64) so that low bits depend on all words.
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^= h >> 33;
    h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    h ^ (h >> 33)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registers_each_state_once_across_growth() {
        let mut registry = StateRegistry::new(2);
        for i in 0..5000u64 {
            let (id, new) = registry.insert(&[i, i * 7]);
            assert!(new);
            assert_eq!(id as u64, i);
        }
        for i in (0..5000u64).rev() {
            assert_eq!(registry.insert(&[i, i * 7]), (i as StateId, false));
            assert_eq!(registry.get(i as StateId), &[i, i * 7]);
        }
        assert_eq!(registry.len(), 5000);
    }

    #[test]
    fn zero_word_states_are_one_state() {
        let mut registry = StateRegistry::new(0);
        assert_eq!(registry.insert(&[]), (0, true));
        assert_eq!(registry.insert(&[]), (0, false));
    }
}
