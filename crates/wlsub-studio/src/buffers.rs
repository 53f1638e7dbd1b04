//! Plain buffers shared by the caches and the GPU bridge: revision numbers, change logs for
//! partial uploads, `f32` point buffers, and background analyses.

use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use wlsub_core::analysis::{Analysis, AnalysisOptions};
use wlsub_core::local::ChangedSpan;
use wlsub_core::scheme_analysis::analyze_rules;

static REVISION: AtomicU64 = AtomicU64::new(1);

/// A number never handed out before: the renderer re-uploads a layer when it changes.
pub fn next_revision() -> u64 {
    REVISION.fetch_add(1, Ordering::Relaxed)
}

/// How many changes a [`ChangeLog`] remembers; a renderer further behind uploads everything.
pub const CHANGE_LOG_LEN: usize = 32;

/// The ranges a buffer changed on its way to its current revision, oldest first: entry
/// `(r, ranges)` says that going from revision `r` to the next one changed only `ranges`.
///
/// A renderer that last uploaded revision `r` needs [`ChangeLog::dirty_since`]`(r)`: the hull of
/// every range since (several edits may happen between two frames), or `None` (upload it all)
/// when `r` is not in the log; or [`ChangeLog::dirty_ranges_since`]`(r)`, the ranges themselves,
/// for buffers whose changes lie scattered.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChangeLog(Arc<Vec<(u64, Vec<Range<usize>>)>>);

/// Dirty ranges closer than this many entries are uploaded as one (fewer, larger writes).
pub const MERGE_GAP: usize = 32;

impl ChangeLog {
    /// Records that the buffer at revision `from` changed only in `range`.
    pub fn push(&mut self, from: u64, range: Range<usize>) {
        self.push_ranges(from, std::iter::once(range).collect());
    }

    /// Records that the buffer at revision `from` changed only in `ranges`.
    pub fn push_ranges(&mut self, from: u64, ranges: Vec<Range<usize>>) {
        let log = Arc::make_mut(&mut self.0);
        if log.len() >= CHANGE_LOG_LEN {
            log.remove(0);
        }
        log.push((from, ranges));
    }

    /// Forgets every change (the buffer was replaced as a whole).
    pub fn clear(&mut self) {
        if !self.0.is_empty() {
            self.0 = Arc::default();
        }
    }

    /// The one range holding every change since revision `revision`, or `None` when the log
    /// does not reach back that far.
    pub fn dirty_since(&self, revision: u64) -> Option<Range<usize>> {
        let first = self.0.iter().position(|(r, _)| *r == revision)?;
        let hull = self.0[first..]
            .iter()
            .flat_map(|(_, ranges)| ranges.iter().cloned())
            .filter(|r| !r.is_empty())
            .reduce(|a, b| a.start.min(b.start)..a.end.max(b.end));
        Some(hull.unwrap_or(0..0))
    }

    /// Every change since revision `revision` as ascending, disjoint ranges (those less than
    /// [`MERGE_GAP`] apart joined), or `None` when the log does not reach back that far.
    pub fn dirty_ranges_since(&self, revision: u64) -> Option<Vec<Range<usize>>> {
        let first = self.0.iter().position(|(r, _)| *r == revision)?;
        let mut all: Vec<Range<usize>> = self.0[first..]
            .iter()
            .flat_map(|(_, ranges)| ranges.iter().cloned())
            .filter(|r| !r.is_empty())
            .collect();
        all.sort_unstable_by_key(|r| r.start);
        Some(coalesce(all))
    }
}

/// Ascending ranges (by start) joined where they overlap or lie less than [`MERGE_GAP`] apart.
fn coalesce(sorted: Vec<Range<usize>>) -> Vec<Range<usize>> {
    let mut out: Vec<Range<usize>> = Vec::with_capacity(sorted.len());
    for r in sorted {
        match out.last_mut() {
            Some(last) if r.start <= last.end.saturating_add(MERGE_GAP) => {
                last.end = last.end.max(r.end);
            }
            _ => out.push(r),
        }
    }
    out
}

/// The ascending indices `sorted` as ranges (those less than [`MERGE_GAP`] apart joined).
pub fn index_ranges(sorted: impl IntoIterator<Item = usize>) -> Vec<Range<usize>> {
    coalesce(sorted.into_iter().map(|i| i..i + 1).collect())
}

/// Points in `f32` for the GPU, with the revision that identifies them.
#[derive(Clone, Debug, PartialEq)]
pub struct GpuPoints {
    /// The points.
    pub points: Arc<Vec<[f32; 2]>>,
    /// A unique id of this content.
    pub revision: u64,
    /// What changed between recent revisions, for partial uploads.
    pub changes: ChangeLog,
}

impl GpuPoints {
    /// Converts `points` and gives them a fresh revision.
    pub fn new(points: &[[f64; 2]]) -> Self {
        GpuPoints {
            points: Arc::new(points.iter().map(|p| [p[0] as f32, p[1] as f32]).collect()),
            revision: next_revision(),
            changes: ChangeLog::default(),
        }
    }

    /// Converts the points of `span` again from `points` (the same length as before) and
    /// records the change under a fresh revision.
    pub fn update_span(&mut self, points: &[[f64; 2]], span: &ChangedSpan) {
        if span.is_empty() || points.len() != self.points.len() {
            if points.len() != self.points.len() {
                *self = GpuPoints::new(points);
            }
            return;
        }
        let out = Arc::make_mut(&mut self.points);
        for i in span.indices() {
            if let (Some(o), Some(p)) = (out.get_mut(i), points.get(i)) {
                *o = [p[0] as f32, p[1] as f32];
            }
        }
        self.changes.push(self.revision, span.hull());
        self.revision = next_revision();
    }
}

/// The only index at which `a` and `b` differ, if they have the same length and differ at
/// exactly one index.
pub fn single_difference<T: PartialEq>(a: &[T], b: &[T]) -> Option<usize> {
    if a.len() != b.len() {
        return None;
    }
    let mut found = None;
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        if x != y {
            if found.is_some() {
                return None;
            }
            found = Some(i);
        }
    }
    found
}

/// The analysis of a mask, computed on a background thread: a first answer within 300 ms
/// (its Hölder bounds may be loose), then, where the search was cut short, the one
/// `wlsub analyze` gives (its own time budget), so the panel ends with the command line's
/// numbers.
#[derive(Clone, Debug, Default)]
pub struct AnalysisSlot {
    result: Arc<Mutex<Option<Result<Analysis, String>>>>,
    /// The second pass is still running.
    refining: Arc<std::sync::atomic::AtomicBool>,
}

impl AnalysisSlot {
    /// The analysis so far (None until the first answer).
    pub fn get(&self) -> Option<Result<Analysis, String>> {
        self.result.lock().ok().and_then(|a| a.clone())
    }

    /// Whether an answer is still to come (the first, or the tighter second).
    pub fn pending(&self) -> bool {
        self.refining.load(std::sync::atomic::Ordering::Relaxed)
            || self.result.lock().map(|a| a.is_none()).unwrap_or(false)
    }

    /// Whether the answer shown is the first and a tighter one is being computed.
    pub fn refining(&self) -> bool {
        self.refining.load(std::sync::atomic::Ordering::Relaxed)
    }

    fn set(&self, result: Result<Analysis, String>) {
        if let Ok(mut s) = self.result.lock() {
            *s = Some(result);
        }
    }
}

/// How long the first answer of [`spawn_analysis`] may take.
pub const FIRST_ANALYSIS_BUDGET: Duration = Duration::from_millis(300);

/// Starts the analysis of the mask of `rules` on a background thread (its sum rules and
/// reproduction decided exactly where the rules have exact fractions): see [`AnalysisSlot`].
pub fn spawn_analysis(rules: Arc<wlsub_core::CurveRules>) -> AnalysisSlot {
    use std::sync::atomic::Ordering;
    let slot = AnalysisSlot::default();
    slot.refining.store(true, Ordering::Relaxed);
    let out = slot.clone();
    let work = move || {
        let quick = AnalysisOptions {
            time_budget: FIRST_ANALYSIS_BUDGET,
            ..AnalysisOptions::default()
        };
        let first = analyze_rules(&rules, &quick).map_err(|e| e.to_string());
        let cut_short = first.as_ref().is_ok_and(|a| a.budget_exhausted);
        out.set(first);
        // Not when the panel has moved on (another setting's analysis holds the panel): the
        // slot's only other holder is gone.
        if cut_short && Arc::strong_count(&out.result) > 1 {
            // As `wlsub analyze` runs it.
            let full =
                analyze_rules(&rules, &AnalysisOptions::default()).map_err(|e| e.to_string());
            if full.is_ok() {
                out.set(full);
            }
        }
        out.refining.store(false, Ordering::Relaxed);
    };
    if std::thread::Builder::new()
        .name("wlsub analysis".to_owned())
        .spawn(work)
        .is_err()
    {
        slot.set(Err("could not start the analysis thread".to_owned()));
        slot.refining.store(false, Ordering::Relaxed);
    }
    slot
}

/// An offset like `-0.25` as `-1/4` when it is a simple fraction.
pub fn format_offset(x: f64) -> String {
    for den in [1i64, 2, 3, 4, 5, 6, 8, 10, 12, 16, 24, 32] {
        let num = x * den as f64;
        if (num - num.round()).abs() < 1e-9 {
            let num = num.round() as i64;
            return if den == 1 {
                format!("{num}")
            } else {
                format!("{num}/{den}")
            };
        }
    }
    format!("{x:.4}")
}

/// Shares the Arc-backed scene type for other modules' tests.
pub type SharedPoints = Arc<Vec<[f32; 2]>>;

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// The ranges since a revision are ascending and disjoint, cover every index pushed
        /// since then and no index more than [`MERGE_GAP`] from one; the hull holds them all.
        #[test]
        fn dirty_ranges_cover_the_changes_since_a_revision(
            pushes in proptest::collection::vec(
                proptest::collection::vec((0usize..2000, 0usize..50), 0..6),
                1..8,
            ),
            from in 0usize..8,
        ) {
            let mut log = ChangeLog::default();
            let mut union = vec![false; 2100];
            for (k, ranges) in pushes.iter().enumerate() {
                let ranges: Vec<Range<usize>> = ranges.iter().map(|&(a, n)| a..a + n).collect();
                if k >= from {
                    for r in &ranges {
                        union[r.clone()].fill(true);
                    }
                }
                log.push_ranges(k as u64, ranges);
            }
            let Some(got) = log.dirty_ranges_since(from as u64) else {
                proptest::prop_assert!(from >= pushes.len());
                return Ok(());
            };
            for w in got.windows(2) {
                proptest::prop_assert!(w[0].end + MERGE_GAP < w[1].start, "{:?}", got);
            }
            for (i, &changed) in union.iter().enumerate() {
                let covered = got.iter().any(|r| r.contains(&i));
                if changed {
                    proptest::prop_assert!(covered, "{} not covered by {:?}", i, got);
                } else if covered {
                    let near = (i.saturating_sub(MERGE_GAP)..(i + MERGE_GAP + 1).min(union.len()))
                        .any(|j| union[j]);
                    proptest::prop_assert!(near, "{} covered by {:?} far from any change", i, got);
                }
            }
            for r in &got {
                proptest::prop_assert!(!r.is_empty());
            }
            let hull = log.dirty_since(from as u64).expect("hull");
            proptest::prop_assert!(got.iter().all(|r| hull.start <= r.start && r.end <= hull.end));
        }
    }
}
