//! Sets of indices as bits, for gathering what a local update reaches.

/// A set of indices as bits, empty between uses: gathers the distinct values of a list in
/// ascending order without sorting the list (which may hold each value many times over), at
/// the cost of a bit per possible value, kept for the next use.
#[derive(Clone, Debug, Default)]
pub struct IndexMarks {
    words: Vec<u64>,
    touched: Vec<u32>,
}

impl IndexMarks {
    /// The distinct values of `values` below `n`, ascending (values from `n` on are left out).
    pub fn distinct_ascending(
        &mut self,
        n: usize,
        values: impl IntoIterator<Item = u32>,
    ) -> Vec<u32> {
        let len = n.div_ceil(64);
        if self.words.len() < len {
            self.words.resize(len, 0);
        }
        self.touched.clear();
        for v in values {
            if v as usize >= n {
                continue;
            }
            let (w, bit) = ((v / 64) as usize, v % 64);
            if let Some(word) = self.words.get_mut(w) {
                if *word == 0 {
                    self.touched.push(w as u32);
                }
                *word |= 1 << bit;
            }
        }
        self.touched.sort_unstable();
        let mut out = Vec::with_capacity(self.touched.len() * 4);
        for &w in &self.touched {
            let mut bits = std::mem::take(&mut self.words[w as usize]);
            while bits != 0 {
                out.push(w * 64 + bits.trailing_zeros());
                bits &= bits - 1;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// The sorted, deduplicated list of the values below `n`, use after use.
        #[test]
        fn distinct_ascending_is_sort_and_dedup(
            lists in proptest::collection::vec(
                (0usize..700, proptest::collection::vec(0u32..800, 0..300)),
                1..5,
            ),
        ) {
            let mut marks = IndexMarks::default();
            for (n, values) in lists {
                let mut want: Vec<u32> = values.iter().copied().filter(|&v| (v as usize) < n).collect();
                want.sort_unstable();
                want.dedup();
                proptest::prop_assert_eq!(marks.distinct_ascending(n, values), want);
            }
        }
    }
}
