//! The priority queue of the grid searches: a ring of buckets in front of a sorted bucket.
//!
//! Every entry is a node and its key (cost-to-come, plus the heuristic for A*). The queue pops
//! entries in exactly the order of a binary heap of [`Entry`] values (ascending key in the
//! order of [`f64::total_cmp`], ties to the lower node), so the searches settle nodes in the
//! same order, and give bit-identical costs, parents and node counts, whatever the bucket
//! width; the width only decides how fast it goes.
//!
//! Why not just a binary heap: a full search of a 1000 × 1000 grid pops about 1.5 M entries
//! from a heap of about 2000 (the frontier, plus the stale entries that lazy deletion leaves
//! behind), and each pop walks down 11 levels of dependent loads and compares. Here the keys
//! are cut into buckets of width `w` by a monotone map (a lower bucket always holds lower
//! keys). The current bucket `cur` is a vector sorted once when it becomes current
//! (`sorted`, popped from its end), the next `ring.len() - 1` buckets are unordered vectors
//! in a ring, and anything further lies in `overflow`. A push is a vector push; a pop takes
//! the last sorted entry. Stale entries (those the caller's `keep` rejects, e.g. a node whose
//! cost has dropped since) are dropped when their bucket is sorted instead of being popped.
//! Entries pushed into the current bucket or below it (an edge cheaper than `w`) go to a
//! binary heap, `near`, merged with `sorted` at each pop: with zero-cost edges or a single
//! bucket the queue is just that heap.
//!
//! The width adapts to the keys: the queue starts as a plain heap (one bucket) and, after
//! [`FIRST_RETUNE`] pops and then at doubling intervals up to [`RETUNE_EVERY`], sets `w` from
//! the spread of the queued keys so that a bucket holds about [`PER_BUCKET`] of them, and
//! sizes the ring to span twice that spread. It never needs the metric's scale, and keys
//! that do not fit the scheme (negative, infinite or NaN keys from a custom A* bound) still
//! come out in order.
//!
//! Dijkstra's look-ahead (big grids, a metric with a least edge cost) needs no order within
//! a batch of final entries, and takes its keys first from [`Dial`], a plain ring of buckets
//! of nodes, leaving this queue the keys too far for the ring.

use std::collections::BinaryHeap;

/// A queue entry: a node and its key, packed into one integer so that comparisons are a
/// single `u128` compare.
///
/// The key's bits are mapped to a `u64` that orders exactly as [`f64::total_cmp`] (flip the
/// sign bit of non-negative values, all bits of negative ones), the node fills the low 32 bits
/// (ties go to the lower node), and the whole is inverted because `BinaryHeap` is a max-heap:
/// the greatest entry is the one to pop first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) struct Entry(u128);

impl Entry {
    #[inline(always)]
    pub(crate) fn new(key: f64, node: u32) -> Self {
        let b = key.to_bits();
        // Non-negative: set the sign bit; negative: flip every bit (branch-free).
        let ordered = b ^ (((b as i64 >> 63) as u64) | (1 << 63));
        Entry(!(((ordered as u128) << 32) | node as u128))
    }

    #[inline(always)]
    pub(crate) fn node(self) -> u32 {
        !self.0 as u32
    }

    /// The key, bit for bit as given to [`Entry::new`].
    #[inline(always)]
    pub(crate) fn key(self) -> f64 {
        let ordered = (!self.0 >> 32) as u64;
        f64::from_bits(if ordered >> 63 != 0 {
            ordered & !(1 << 63)
        } else {
            !ordered
        })
    }
}

/// Pops before the first width adjustment.
const FIRST_RETUNE: u32 = 1 << 10;
/// Most pops between two width adjustments.
const RETUNE_EVERY: u32 = 1 << 16;
/// Aimed-at entries per bucket. Bigger buckets cost more to sort; smaller ones mean more
/// bucket loads, each with some fixed cost: 8 to 12 measured best on 1000² grids.
const PER_BUCKET: f64 = 12.0;
/// Bounds of the ring's length (a power of two).
const MIN_RING: usize = 64;
const MAX_RING: usize = 1 << 14;
/// The queue stays a plain heap while it holds fewer entries than this: buckets would not pay.
const MIN_TO_BUCKET: usize = 128;

/// 2^52: for `0 <= x < 2^52`, the bits of `x + 2^52` are those of 2^52 plus `x` rounded to an
/// integer.
const TWO_52: f64 = 4_503_599_627_370_496.0;

/// The priority queue; see the module documentation.
#[derive(Debug)]
pub(crate) struct Queue {
    /// The live entries of bucket `cur` when it became current, in ascending order (the
    /// first to pop last).
    sorted: Vec<Entry>,
    /// Entries pushed since into buckets `<= cur`, as a heap.
    near: BinaryHeap<Entry>,
    /// `ring[b & mask]` holds the entries of bucket `b`, for `cur < b <= cur + mask`.
    ring: Vec<Vec<Entry>>,
    mask: u64,
    /// Entries in the ring.
    in_ring: usize,
    /// The entries of buckets `> cur + mask` (when they were pushed), unordered.
    overflow: Vec<Entry>,
    /// The least bucket in `overflow` (`u64::MAX` when empty).
    overflow_min: u64,
    /// The current bucket.
    cur: u64,
    /// `1 / w`; 0 puts every entry with a non-negative key in one bucket (a plain heap).
    inv_width: f64,
    /// Pops left until the next width adjustment.
    until_retune: u32,
    /// The current interval between two width adjustments.
    retune_every: u32,
    /// The largest interval ([`RETUNE_EVERY`]; tests lower it).
    max_retune_every: u32,
}

impl Queue {
    /// An empty queue (a plain heap until the first width adjustment).
    pub(crate) fn new() -> Self {
        Queue {
            sorted: Vec::new(),
            near: BinaryHeap::new(),
            ring: (0..MIN_RING).map(|_| Vec::new()).collect(),
            mask: MIN_RING as u64 - 1,
            in_ring: 0,
            overflow: Vec::new(),
            overflow_min: u64::MAX,
            cur: 0,
            inv_width: 0.0,
            until_retune: FIRST_RETUNE,
            retune_every: FIRST_RETUNE,
            max_retune_every: RETUNE_EVERY,
        }
    }

    /// The bucket of `key`: non-decreasing in the order of [`f64::total_cmp`], so a lower
    /// bucket always holds lower keys (which is all the ordering needs).
    #[inline(always)]
    fn bucket(&self, key: f64) -> u64 {
        let x = key * self.inv_width;
        if x >= 0.0 {
            // `x` rounded to an integer, offset by the bits of 2^52: two instructions instead
            // of a saturating float-to-int conversion, and still non-decreasing for
            // `x >= 2^52` and infinity (the bits of non-negative floats are ordered).
            (x + TWO_52).to_bits()
        } else if key.is_nan() {
            // NaN keys order last (positive) or first (negative).
            if key.is_sign_positive() { u64::MAX } else { 0 }
        } else if x.is_nan() {
            // ±inf × 0 (plain-heap mode): in the one bucket of the finite keys.
            TWO_52.to_bits()
        } else {
            // Negative keys: below every non-negative one.
            0
        }
    }

    /// Adds `node` with key `key`.
    #[inline(always)]
    pub(crate) fn push(&mut self, key: f64, node: u32) {
        self.insert(key, Entry::new(key, node));
    }

    /// Adds the entry `e` of key `key` (`== e.key()`).
    #[inline(always)]
    fn insert(&mut self, key: f64, e: Entry) {
        let b = self.bucket(key);
        if b <= self.cur {
            self.near.push(e);
        } else if b - self.cur <= self.mask {
            self.ring[(b & self.mask) as usize].push(e);
            self.in_ring += 1;
        } else {
            self.overflow.push(e);
            self.overflow_min = self.overflow_min.min(b);
        }
    }

    /// Removes and returns the first entry (least key, then least node).
    ///
    /// `keep(e)` is asked about entries as their bucket becomes current; an entry it rejects
    /// is dropped, so it must only reject entries the caller would skip anyway. Not every
    /// entry passes through it: the caller must still check what it pops.
    #[inline(always)]
    pub(crate) fn pop(&mut self, keep: impl FnMut(Entry) -> bool) -> Option<Entry> {
        self.pop_touching(keep, |_| ())
    }

    /// [`Queue::pop`], calling `touch(e)` on each entry of a bucket as it becomes current,
    /// before `keep` is asked about any of them (e.g. to prefetch what `keep` reads).
    #[inline(always)]
    pub(crate) fn pop_touching(
        &mut self,
        mut keep: impl FnMut(Entry) -> bool,
        touch: impl Fn(Entry),
    ) -> Option<Entry> {
        loop {
            let e = match (self.sorted.last(), self.near.peek()) {
                (Some(a), Some(b)) if b > a => self.near.pop(),
                (Some(_), _) => self.sorted.pop(),
                (None, Some(_)) => self.near.pop(),
                (None, None) => {
                    if self.advance(&mut keep, &touch) {
                        continue;
                    }
                    return None;
                }
            };
            self.until_retune -= 1;
            if self.until_retune == 0 {
                self.retune();
            }
            return e;
        }
    }

    /// Makes the next non-empty bucket current (`sorted` and `near` are empty); false when
    /// the queue is empty.
    #[inline(never)]
    fn advance(&mut self, keep: &mut impl FnMut(Entry) -> bool, touch: &impl Fn(Entry)) -> bool {
        loop {
            if self.in_ring == 0 {
                if self.overflow.is_empty() {
                    return false;
                }
                // Jump over the empty buckets.
                self.cur = self.overflow_min - 1;
            }
            self.cur += 1;
            if self.cur >= self.overflow_min {
                // The least overflowing bucket is due: spread the overflow over the ring again
                // (an entry is moved at most once per ring length of buckets). Entries of
                // bucket `cur` land in `near`.
                let mut overflow = std::mem::take(&mut self.overflow);
                self.overflow_min = u64::MAX;
                for &e in &overflow {
                    self.insert(e.key(), e);
                }
                overflow.clear();
                if self.overflow.is_empty() {
                    // Keep the allocation.
                    self.overflow = overflow;
                }
            }
            let slot = &mut self.ring[(self.cur & self.mask) as usize];
            if !slot.is_empty() {
                self.in_ring -= slot.len();
                for &e in slot.iter() {
                    touch(e);
                }
                self.sorted
                    .extend(slot.iter().copied().filter(|&e| keep(e)));
                // A handful of entries: an insertion sort, in practice.
                self.sorted.sort_unstable();
                slot.clear();
            }
            if !self.sorted.is_empty() || !self.near.is_empty() {
                return true;
            }
        }
    }

    /// Sets the bucket width from the queued keys and puts every entry in its new bucket.
    #[cold]
    #[inline(never)]
    fn retune(&mut self) {
        self.retune_every = (2 * self.retune_every).min(self.max_retune_every);
        self.until_retune = self.retune_every;
        let mut all = std::mem::take(&mut self.near).into_vec();
        all.append(&mut self.sorted);
        for slot in &mut self.ring {
            all.append(slot);
        }
        all.append(&mut self.overflow);
        self.in_ring = 0;
        self.overflow_min = u64::MAX;
        // The spread of the keys: from the least to the median (robust to a few far ones).
        let mut keys: Vec<f64> = all
            .iter()
            .map(|e| e.key())
            .filter(|k| k.is_finite())
            .collect();
        self.inv_width = 0.0;
        let mut ring_len = MIN_RING;
        if keys.len() >= MIN_TO_BUCKET {
            let mid = keys.len() / 2;
            let (_, &mut median, _) = keys.select_nth_unstable_by(mid, f64::total_cmp);
            let least = keys[..mid].iter().copied().fold(median, f64::min);
            // `mid` keys lie in [least, median]: `PER_BUCKET` of them per width.
            let width = (median - least) * PER_BUCKET / mid as f64;
            if width > 0.0 && width.is_finite() && (1.0 / width).is_finite() {
                self.inv_width = 1.0 / width;
                // Span about twice the keys' full spread (twice `median - least` buckets).
                let spread = 4.0 * mid as f64 / PER_BUCKET;
                ring_len = (spread as usize)
                    .clamp(MIN_RING, MAX_RING)
                    .next_power_of_two();
            }
        }
        if self.ring.len() != ring_len {
            self.ring.resize_with(ring_len, Vec::new);
        }
        self.mask = ring_len as u64 - 1;
        // The least bucket becomes the heap's.
        self.cur = all.iter().map(|e| self.bucket(e.key())).min().unwrap_or(0);
        for e in all {
            self.insert(e.key(), e);
        }
    }
}

/// Dijkstra's ring of buckets (Dial's queue) for searches whose edges all cost at least a
/// known `floor > 0`: buckets of width `floor / (1 + 2^-20)` holding bare nodes, no keys, no
/// order within a bucket.
///
/// Key `x >= 0` lies in bucket `rint(fl(x · s))` with `s = (1 + 2^-20) / floor`, `rint` the
/// rounding to the nearest integer, ties to even (what adding 2^52 does to `0 <= q < 2^52`:
/// two instructions, where a saturating float-to-int conversion takes six). For `x` whose
/// `q1 = fl(x · s)` is below [`Dial::LIMIT`] (2^30) and any edge of cost `c >= floor`,
/// `q2 = fl(fl(x + c) · s) > q1 + 1`, strictly: `(x + c) · s >= x · s + 1 + 2^-20` exactly, and
/// the relative rounding of the sum and the two products moves that by at most about
/// `3 · 2^-53 · 2^30 = 3 · 2^-23`, below the widening `2^-20 = 8 · 2^-23`. And `q2 > q1 + 1`
/// gives `rint(q2) >= rint(q1) + 1`: write `q1 = n + f` (`0 <= f < 1`); if `q2 > n + 1.5`,
/// `rint(q2) >= n + 2 >= rint(q1) + 1`; otherwise `f < 0.5`, so `rint(q1) = n` and `rint(q2) >=
/// n + 1` since `q2 > n + 1` (a tie of `q1 + 1` at a half, where rounding to even could lose
/// the step, needs `q2 = q1 + 1` exactly, which the strict margin rules out). So expanding a node of bucket `b` only pushes into buckets `> b`, and when bucket `b` becomes
/// current every entry whose node's cost still lies in it is final, whatever their order (the
/// search expands them as one batch; see `search::run_batches`). Keys at or above the limit
/// (or not finite) are "far": the caller keeps them in its exact [`Queue`], all of them after
/// every key here.
///
/// Each node waits in at most one place where its cost says it is: the ring slot of its
/// bucket when that lies in the ring's window of [`DIAL_RING`] buckets from `base`, else
/// `overflow`. A push that would land where the node's previous cost already waits is
/// skipped (the entry there now reads the new cost); any other entry of the node is stale,
/// told by its cost no longer being in the entry's bucket (ring) or being below the window
/// (overflow), and dropped when met.
#[derive(Debug)]
pub(crate) struct Dial {
    /// `(1 + 2^-20) / floor`; meaningless while inactive.
    scale: f64,
    active: bool,
    /// `ring[i]` holds the nodes of bucket `base + i`.
    ring: Vec<Vec<u32>>,
    /// The window's first bucket, as [`Dial::bucket`] numbers them.
    base: u64,
    /// The first slot that may hold entries (every slot before it is empty).
    cur: usize,
    /// Nodes of buckets at or past `base + DIAL_RING` (when pushed), unordered.
    overflow: Vec<u32>,
    /// Emptied slot vectors, kept for their allocations (only a few slots are busy at a time).
    spare: Vec<Vec<u32>>,
}

#[cfg(test)]
thread_local! {
    /// How often a [`Dial`] moved its window over its overflow (on this thread).
    pub(crate) static RESPREADS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Buckets in [`Dial`]'s window.
pub(crate) const DIAL_RING: usize = 1024;

/// The place of a far key (or of an unreached node's infinite cost).
const FAR: u64 = u64::MAX;

impl Dial {
    /// Bucket numbers from this on are far (see the type's documentation).
    pub(crate) const LIMIT: f64 = (1u64 << 30) as f64;

    /// The width's widening over the floor, `1 + 2^-20`.
    const WIDEN: f64 = 1.0 + 1.0 / (1u64 << 20) as f64;

    /// An inactive ring (every key is far).
    pub(crate) fn inactive() -> Self {
        Dial {
            scale: 0.0,
            active: false,
            ring: Vec::new(),
            base: 0,
            cur: 0,
            overflow: Vec::new(),
            spare: Vec::new(),
        }
    }

    /// Activates the ring for edges of cost `>= floor`, `first_key` being the key of the first
    /// entry to come (its bucket starts the window). False (and inactive) when `floor` or the
    /// key does not fit: a floor that is not positive and finite, or a first key that is
    /// negative or far.
    ///
    /// `widen` is the bucket width's factor below the floor: [`Dial::WIDEN`] except in the
    /// test that shows a broken margin is caught.
    pub(crate) fn activate(&mut self, floor: f64, first_key: f64, widen: f64) -> bool {
        self.active = false;
        let scale = widen / floor;
        if !(floor > 0.0 && scale.is_finite() && scale > 0.0) {
            return false;
        }
        let q = first_key * scale;
        if !(0.0..Self::LIMIT).contains(&q) {
            return false;
        }
        self.scale = scale;
        self.base = self.bucket(first_key);
        self.cur = 0;
        if self.ring.len() != DIAL_RING {
            self.ring.resize_with(DIAL_RING, Vec::new);
        }
        self.active = true;
        true
    }

    #[inline(always)]
    pub(crate) fn is_active(&self) -> bool {
        self.active
    }

    /// The default widening.
    pub(crate) fn widen() -> f64 {
        Self::WIDEN
    }

    /// The absolute bucket of `key`, or [`FAR`]: `rint(key · scale)` offset by the bits of
    /// 2^52 (the bits of `q + 2^52` are those of 2^52 plus `rint(q)` for `0 <= q < 2^52`; only
    /// differences of bucket numbers and their order matter).
    #[inline(always)]
    fn bucket(&self, key: f64) -> u64 {
        let q = key * self.scale;
        // Also false for NaN and infinity.
        if q < Self::LIMIT {
            (q + TWO_52).to_bits()
        } else {
            FAR
        }
    }

    /// The place of `key` relative to the window: `< DIAL_RING` a ring slot, `FAR`, or
    /// anything between: the overflow.
    #[inline(always)]
    fn place(&self, key: f64) -> u64 {
        // `Dial::bucket` inlined, so that the compiler sees which keys are far from the test
        // of `q` alone.
        let q = key * self.scale;
        if q < Self::LIMIT {
            // A queued node's cost is never below the window (it is at least the current
            // bucket's); wrapping only matters to a broken margin, which the tests show.
            (q + TWO_52).to_bits().wrapping_sub(self.base).min(FAR - 1)
        } else {
            FAR
        }
    }

    /// Queues node `m`, whose cost drops from `old` (infinite: not reached before) to `key`.
    /// False when `key` is far: the caller must queue it itself.
    #[inline(always)]
    pub(crate) fn push(&mut self, key: f64, old: f64, m: u32) -> bool {
        let new = self.place(key);
        if new == FAR {
            return false;
        }
        let old = self.place(old);
        if new < DIAL_RING as u64 {
            if old != new {
                let slot = new as usize;
                if self.ring[slot].capacity() == 0 {
                    self.refill(slot);
                }
                self.ring[slot].push(m);
            }
        } else if old == FAR || old < DIAL_RING as u64 {
            self.overflow.push(m);
        }
        true
    }

    /// Gives an empty slot a spare allocation.
    #[cold]
    #[inline(never)]
    fn refill(&mut self, slot: usize) {
        if let Some(v) = self.spare.pop() {
            self.ring[slot] = v;
        }
    }

    /// Appends to `out` the live nodes of the next bucket that has any (their costs all lie
    /// in that bucket and are final), and returns its bucket number; `None` (and inactive)
    /// when the ring and the overflow are empty.
    pub(crate) fn next_bucket(&mut self, costs: &[f64], out: &mut Vec<u32>) -> Option<u64> {
        debug_assert!(self.active);
        loop {
            while self.cur < DIAL_RING {
                if self.ring[self.cur].is_empty() {
                    self.cur += 1;
                    continue;
                }
                let b = self.base + self.cur as u64;
                let mut list = std::mem::take(&mut self.ring[self.cur]);
                out.extend(
                    list.iter()
                        .copied()
                        .filter(|&n| self.bucket(costs[n as usize]) == b),
                );
                list.clear();
                self.spare.push(list);
                if !out.is_empty() {
                    // `cur` stays: with a sound margin nothing more comes into this bucket.
                    return Some(b);
                }
            }
            if !self.respread(costs) {
                self.active = false;
                return None;
            }
        }
    }

    /// Moves the window to the least bucket of the overflow's live entries and spreads them
    /// over it; false when none is live.
    #[cold]
    #[inline(never)]
    fn respread(&mut self, costs: &[f64]) -> bool {
        let end = self.base + DIAL_RING as u64;
        let mut overflow = std::mem::take(&mut self.overflow);
        // Stale: the node's cost moved into the window that is done.
        overflow.retain(|&n| self.bucket(costs[n as usize]) >= end);
        let Some(least) = overflow
            .iter()
            .map(|&n| self.bucket(costs[n as usize]))
            .min()
        else {
            self.overflow = overflow;
            return false;
        };
        self.base = least;
        self.cur = 0;
        #[cfg(test)]
        RESPREADS.with(|r| r.set(r.get() + 1));
        for &n in &overflow {
            let rel = self.bucket(costs[n as usize]) - least;
            if rel < DIAL_RING as u64 {
                let slot = rel as usize;
                if self.ring[slot].capacity() == 0 {
                    self.refill(slot);
                }
                self.ring[slot].push(n);
            } else {
                self.overflow.push(n);
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_pop_smallest_key_first_and_nan_last() {
        let mut heap = BinaryHeap::new();
        for (key, node) in [
            (3.0, 1),
            (f64::NAN, 9),
            (1.0, 2),
            (1.0, 0),
            (2.5, 7),
            (0.0, 4),
        ] {
            heap.push(Entry::new(key, node));
        }
        let order: Vec<u32> = std::iter::from_fn(|| heap.pop().map(|e| e.node())).collect();
        assert_eq!(order, vec![4, 0, 2, 7, 1, 9]);
    }

    const KEYS: [f64; 16] = [
        f64::NEG_INFINITY,
        -3.5,
        -1e-300,
        -0.0,
        0.0,
        1e-310,
        1e-300,
        0.1,
        0.30000000000000004,
        0.3,
        7.0,
        1e300,
        f64::INFINITY,
        f64::NAN,
        -f64::NAN,
        4.6e15,
    ];

    #[test]
    fn entries_order_as_total_cmp_then_node_and_keep_their_key() {
        for &a in &KEYS {
            for &b in &KEYS {
                for (na, nb) in [(0u32, 0u32), (1, 2), (u32::MAX - 1, 3)] {
                    let want = a.total_cmp(&b).then(na.cmp(&nb)).reverse();
                    assert_eq!(
                        Entry::new(a, na).cmp(&Entry::new(b, nb)),
                        want,
                        "{a} {na} vs {b} {nb}"
                    );
                }
            }
            assert_eq!(Entry::new(a, 5).key().to_bits(), a.to_bits());
        }
        assert_eq!(Entry::new(2.5, 123_456).node(), 123_456);
    }

    #[test]
    fn buckets_never_decrease_with_the_key() {
        let mut sorted = KEYS.to_vec();
        sorted.sort_by(f64::total_cmp);
        for inv_width in [0.0, 1.0, 3.7, 1e-300, 1e300] {
            let mut q = Queue::new();
            q.inv_width = inv_width;
            for w in sorted.windows(2) {
                assert!(
                    q.bucket(w[0]) <= q.bucket(w[1]),
                    "{inv_width}: {} {}",
                    w[0],
                    w[1]
                );
            }
        }
    }

    /// A small deterministic generator (no dependency for one test).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> u64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            self.0 >> 33
        }
        fn unit(&mut self) -> f64 {
            self.next() as f64 / (1u64 << 31) as f64
        }
    }

    /// Runs a Dijkstra-like (or arbitrary) workload through the queue and a binary heap side
    /// by side: both must pop the same entries in the same order, with stale entries dropped.
    fn same_as_a_heap(seed: u64, monotone: bool, weird: bool, retune_every: u32) {
        let mut rng = Lcg(seed);
        let nodes = 30_000u32;
        let mut current = vec![f64::INFINITY; nodes as usize];
        let mut q = Queue::new();
        q.max_retune_every = retune_every;
        let mut heap = BinaryHeap::new();
        let push =
            |q: &mut Queue, heap: &mut BinaryHeap<Entry>, cur: &mut [f64], k: f64, n: u32| {
                cur[n as usize] = k;
                q.push(k, n);
                heap.push(Entry::new(k, n));
            };
        for n in 0..50 {
            let key = if n == 0 { 0.0 } else { rng.unit() };
            push(&mut q, &mut heap, &mut current, key, n);
        }
        let mut popped = 0;
        let mut last = f64::NEG_INFINITY;
        loop {
            // The heap's next live entry (the queue may drop stale ones, the heap keeps them).
            let want = loop {
                match heap.pop() {
                    Some(e) if e.key().to_bits() != current[e.node() as usize].to_bits() => {}
                    other => break other,
                }
            };
            let got = loop {
                match q.pop(|e| e.key().to_bits() == current[e.node() as usize].to_bits()) {
                    Some(e) if e.key().to_bits() != current[e.node() as usize].to_bits() => {}
                    other => break other,
                }
            };
            assert_eq!(got, want, "seed {seed}, pop {popped}");
            let Some(e) = got else { break };
            popped += 1;
            let k = e.key();
            if monotone {
                assert!(k >= last);
                last = k;
            }
            // Mark it done (no further pushes below its key for this node).
            current[e.node() as usize] = f64::NAN;
            if popped > 25_000 {
                continue;
            }
            for _ in 0..(rng.next() % 4) {
                let n = (rng.next() % nodes as u64) as u32;
                if current[n as usize].is_nan() {
                    continue;
                }
                let step = match rng.next() % 10 {
                    0 => 0.0,
                    1 => 1e-9,
                    2 if !monotone => -rng.unit(),
                    3 => 50.0 * rng.unit(),
                    _ => rng.unit(),
                };
                let mut key = if k.is_finite() { k + step } else { step };
                if weird {
                    key = match rng.next() % 12 {
                        0 => f64::INFINITY,
                        1 => -1.0 - rng.unit(),
                        2 => f64::NAN,
                        3 => -f64::NAN,
                        4 => f64::NEG_INFINITY,
                        5 => 1e200 * rng.unit(),
                        _ => key,
                    };
                }
                // Lazy deletion: only improvements are pushed (as in the searches).
                let old = current[n as usize];
                if key.total_cmp(&old).is_lt() || old == f64::INFINITY && !key.is_nan() {
                    push(&mut q, &mut heap, &mut current, key, n);
                }
            }
        }
        assert!(popped > 10_000, "seed {seed}: only {popped} pops");
    }

    #[test]
    fn pops_in_the_same_order_as_a_binary_heap() {
        for seed in 0..4 {
            for retune_every in [RETUNE_EVERY, 997, 61] {
                same_as_a_heap(seed, true, false, retune_every);
                same_as_a_heap(seed, false, false, retune_every);
                same_as_a_heap(seed, false, true, retune_every);
            }
        }
    }
}
