//! Neighbour search: a uniform cell grid feeding a Verlet half list with a skin.
//!
//! At a rebuild the particles are binned into square cells at least one cut-off wide
//! (largest diameter plus skin), and every pair closer than `r_i + r_j + skin` is listed once
//! (`i < j` by slot), in CSR form by the first particle. The list stays valid until some particle
//! has moved more than half the skin since the build. Cost is linear in N. Each listed pair also
//! carries its tangential spring (m) and, with rolling resistance, its rolling spring (N m), so
//! contact history lives here; it is handed from the old list to the new one by the particles'
//! ids, so it survives rebuilds and compaction.
//!
//! Near and far pairs: the pair kernel cuts the list into fixed parts ([`PAIR_PARTS`]), and
//! within each part the list is stored with the pairs whose gap at the build was under
//! [`FAR_GAP_OF_SKIN`] skins first and the others ("far") after them, each group in CSR order.
//! With the threshold at zero the near pairs are those touching at the build, so their blocks of
//! eight are full, and the far ones mostly stay apart until the next build: the kernel only
//! tests their blocks and computes the few that have come to touch in collected blocks of eight
//! ([`NeighbourList::part_near`] tells it where each part's far pairs begin). A part adds the
//! same forces as the plain CSR list, in another order where a far pair touches (rounding
//! only): a pair that does not touch adds nothing. The CSR order stays the list's identity:
//! saved states and the contact history use it.

use crate::engine::particles::Particles;
use crate::math::{
    ang_zero, tangent_reversed, tangent_zero, AngVector, Real, Tangent, Vector, TANGENT_ZERO,
};
use crate::pairs::kernel::PAIR_PARTS;
use crate::parallel::{SharedMut, Team};

/// A listed pair whose gap at the build, |x_i - x_j| - r_i - r_j, is at least this many skins
/// is stored after the near pairs of its part of the list (see the module text). Zero: the near
/// pairs are the ones touching at the build. Zero gave the fastest pair loop of the values
/// tried (a quarter, an eighth and a sixteenth of the skin; docs/performance.md).
pub const FAR_GAP_OF_SKIN: Real = 0.0;

const NONE: u32 = u32::MAX;

/// One thread's share of a build: per first particle the start of its pairs, and the seconds.
#[derive(Clone, Debug, Default)]
struct PairBuf {
    start: Vec<u32>,
    second: Vec<u32>,
}

/// Verlet half list of near pairs, with the contact history of each pair.
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    /// Verlet skin (m).
    pub skin: Real,
    /// `start[i]..start[i + 1]` indexes the pairs whose first particle is slot i in the list's
    /// CSR order (`NeighbourList::stored` maps it to the stored order).
    pub start: Vec<u32>,
    /// First particle (slot) of each pair, in the stored order (per part of the list, its near
    /// pairs, then its far pairs).
    pub first: Vec<u32>,
    /// Second particle (slot) of each pair, always greater than the first.
    pub second: Vec<u32>,
    /// Tangential spring of each pair (m), the accumulated delta_s of eq. 10.
    pub spring: Vec<Tangent>,
    /// Rolling spring of each pair (N m), the rolling torque on its first particle
    /// ([`crate::contact::rolling`]), while the list keeps them ([`NeighbourList::set_rolling`]);
    /// else empty.
    pub roll: Vec<AngVector>,
    /// Force on the first particle from the last evaluation (N), when the world keeps them
    /// (`World::record_pair_forces`, the force network); empty after a build until then.
    pub force: Vec<Vector>,
    /// Number of builds so far.
    pub builds: u64,
    /// Whether the pairs keep rolling springs.
    rolling: bool,
    // --- grid scratch, kept between builds so a rebuild does not allocate once warm ---
    bufs: Vec<PairBuf>,
    /// Where each thread's buffer starts in the joined list.
    join_base: Vec<usize>,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_of: Vec<u32>,
    scratch: Vec<u32>,
    /// Per span of the team: its particles' bounding box (m), largest radius (m), and whether
    /// they stay in their slots in cell order.
    span_box: Vec<(Vector, Vector, Real, bool)>,
    /// Per span and cell, its particles in the cell, then its first place there.
    counts: Vec<u32>,
    // --- the list in CSR order (by first, then second): its identity ---
    csr_first: Vec<u32>,
    csr_second: Vec<u32>,
    csr_spring: Vec<Tangent>,
    csr_roll: Vec<AngVector>,
    /// Per pair in CSR order, whether it is far (see [`NeighbourList::store_near_first`]).
    csr_far: Vec<bool>,
    /// Per pair in CSR order, its index in the stored order.
    stored: Vec<u32>,
    /// Per part of the stored list, how many near pairs it starts with (zero before the first
    /// build).
    part_near: [usize; PAIR_PARTS],
    // --- the previous list (its buffers, swapped out, not copied) and its slots by id ---
    old_start: Vec<u32>,
    old_second: Vec<u32>,
    old_spring: Vec<Tangent>,
    /// The saved list's rolling springs, in its CSR order (empty when it kept none).
    old_roll: Vec<AngVector>,
    old_slot_of_id: Vec<u32>,
    history_saved: bool,
    slot_of_id: Vec<u32>,
    /// Buffers lent to [`Particles::permute`] by the spatial sort.
    spare: Particles,
}

impl NeighbourList {
    /// An empty list with the given skin (m).
    pub fn new(skin: Real) -> Self {
        NeighbourList {
            skin,
            ..Default::default()
        }
    }

    /// Per part of the list ([`PAIR_PARTS`], cut as the pair loop cuts it), where its far pairs
    /// begin: a hint for the pair kernel, which gives the same results for any value.
    pub fn part_near(&self) -> [usize; PAIR_PARTS] {
        self.part_near
    }

    /// Number of listed pairs.
    pub fn len(&self) -> usize {
        self.first.len()
    }

    /// True when no pair is listed.
    pub fn is_empty(&self) -> bool {
        self.first.is_empty()
    }

    /// Whether the pairs keep rolling springs ([`NeighbourList::roll`]).
    pub fn rolling(&self) -> bool {
        self.rolling
    }

    /// Keeps a rolling spring per pair (the law has rolling resistance), or none. Turned on,
    /// the pairs start from zero torque; turned off, the springs are dropped. Builds carry them
    /// over as they carry the tangential springs.
    pub fn set_rolling(&mut self, on: bool) {
        let m = if on { self.first.len() } else { 0 };
        if self.rolling != on || self.roll.len() != m {
            self.roll.clear();
            self.roll.resize(m, ang_zero());
        }
        self.rolling = on;
    }

    /// Remembers the current list's springs by particle id, before the particles are compacted
    /// or reordered. Call before [`NeighbourList::build`]. The list's buffers are set aside as
    /// they are (a swap, no copy), with the map from ids to the slots they index.
    pub fn save_history(&mut self, p: &Particles) {
        if self.history_saved {
            return;
        }
        let n = p.len();
        if self.start.len() == n + 1 && self.stored.len() == self.first.len() {
            // The old list in CSR order, its springs taken from the stored order.
            std::mem::swap(&mut self.old_start, &mut self.start);
            std::mem::swap(&mut self.old_second, &mut self.csr_second);
            let mut old = std::mem::take(&mut self.old_spring);
            old.clear();
            old.extend(self.csr_springs());
            self.old_spring = old;
            let mut old = std::mem::take(&mut self.old_roll);
            old.clear();
            if self.roll.len() == self.first.len() {
                old.extend(self.stored.iter().map(|&k| self.roll[k as usize]));
            }
            self.old_roll = old;
        } else {
            self.old_start.clear();
            self.old_start.resize(n + 1, 0);
            self.old_second.clear();
            self.old_spring.clear();
            self.old_roll.clear();
        }
        std::mem::swap(&mut self.old_slot_of_id, &mut self.slot_of_id);
        // old_slot_of_id now maps id -> slot of the list just saved.
        self.old_slot_of_id.clear();
        self.old_slot_of_id.resize(p.next_id as usize, NONE);
        for (slot, &id) in p.id.iter().enumerate() {
            self.old_slot_of_id[id as usize] = slot as u32;
        }
        self.history_saved = true;
    }

    /// The slot in the saved list of the particle with id `id` ([`NONE`] when it had none).
    fn old_slot(&self, id: u32) -> u32 {
        self.old_slot_of_id
            .get(id as usize)
            .copied()
            .filter(|&s| s != NONE && (s as usize) + 1 < self.old_start.len())
            .unwrap_or(NONE)
    }

    /// The index in the saved list of the pair of particles whose slots there are `a` and `b`
    /// ([`NeighbourList::old_slot`]), and whether it was stored the other way round (`b`
    /// first); `None` when they were not listed.
    #[inline(always)]
    fn old_pair(&self, a: u32, b: u32) -> Option<(usize, bool)> {
        if a == NONE || b == NONE {
            return None;
        }
        // The old list holds the pair once, under its lower slot.
        let (lo, hi) = (a.min(b), a.max(b));
        let r = self.old_start[lo as usize] as usize..self.old_start[lo as usize + 1] as usize;
        r.into_iter()
            .find(|&k| self.old_second[k] == hi)
            .map(|k| (k, a != lo))
    }

    /// The saved spring of the pair of particles whose slots in the saved list are `a` and
    /// `b` ([`NeighbourList::old_pair`]), seen from `a` (zero when they were not listed).
    fn old_spring_of(&self, a: u32, b: u32) -> Tangent {
        match self.old_pair(a, b) {
            Some((k, false)) => self.old_spring[k],
            Some((k, true)) => tangent_reversed(self.old_spring[k]),
            None => tangent_zero(),
        }
    }

    /// The saved rolling spring of that pair, as the torque on `a` (N m): the torque on the
    /// other particle is its negative (zero when they were not listed or kept none).
    fn old_roll_of(&self, a: u32, b: u32) -> AngVector {
        match self.old_pair(a, b) {
            Some((k, false)) if !self.old_roll.is_empty() => self.old_roll[k],
            Some((k, true)) if !self.old_roll.is_empty() => -self.old_roll[k],
            _ => ang_zero(),
        }
    }

    /// Rebuilds the list for the particles' current positions, carrying the springs saved by
    /// [`NeighbourList::save_history`] over to the pairs that still exist.
    pub fn build(&mut self, p: &mut Particles) {
        self.build_on(p, &Team::new(1));
    }

    /// [`NeighbourList::build`], with the pair search and the history shared out on `team`.
    ///
    /// Spatial sort: every build first reorders the particles into cell order (rows of cells,
    /// and by the old order within a cell; [`Particles::permute`]), so that neighbours sit in
    /// nearby slots, the step's loops read nearby memory however much the particles have mixed
    /// or been added, and the pair search reads contiguous runs of slots. The springs follow
    /// through the history, which is keyed by particle id. The order depends only on the
    /// positions and the previous order, so runs stay bitwise the same on any thread count and
    /// when resumed.
    pub fn build_on(&mut self, p: &mut Particles, team: &Team) {
        let n = p.len();
        self.builds += 1;
        self.start.clear();
        self.first.clear();
        self.second.clear();
        self.spring.clear();
        self.roll.clear();
        if n == 0 {
            self.index_ids(p);
            self.start.push(0);
            self.csr_first.clear();
            self.csr_second.clear();
            self.csr_spring.clear();
            self.csr_roll.clear();
            self.csr_far.clear();
            self.stored.clear();
            self.finish_build(p);
            return;
        }
        // Grid over the particles' bounding box (per span of the team, then joined: min and
        // max in any order give the same).
        let threads = team.size();
        self.span_box
            .resize(threads, (p.pos[0], p.pos[0], 0.0, true));
        let boxes = SharedMut::new(&mut self.span_box);
        team.for_each_span(n, |t, r| {
            let (mut lo, mut hi) = (p.pos[0], p.pos[0]);
            for x in &p.pos[r.clone()] {
                lo = lo.inf(x);
                hi = hi.sup(x);
            }
            let rmax = p.radius[r].iter().cloned().fold(0.0, Real::max);
            // SAFETY: entry t belongs to span t alone.
            unsafe { boxes.range(t..t + 1)[0] = (lo, hi, rmax, true) };
        });
        let (mut lo, mut hi, mut rmax) = (p.pos[0], p.pos[0], 0.0);
        for &(l, h, r, _) in &self.span_box {
            (lo, hi, rmax) = (lo.inf(&l), hi.sup(&h), Real::max(rmax, r));
        }
        let mut cell = 2.0 * rmax + self.skin;
        let ext = hi - lo;
        let dim = ext.len();
        let mut dims = [1usize; 3];
        loop {
            for d in 0..dim {
                dims[d] = (ext[d] / cell).floor() as usize + 1;
            }
            // A few far-flung particles must not blow up the cell count: cap it near 4 N.
            if dims[..dim].iter().product::<usize>() <= 4 * n + 64 {
                break;
            }
            cell *= 2.0;
        }
        let ncell: usize = dims[..dim].iter().product();
        let cell_index = |x: &Vector| -> usize {
            let mut idx = 0;
            let mut stride = 1;
            for d in 0..x.len() {
                let c = (((x[d] - lo[d]) / cell) as usize).min(dims[d] - 1);
                idx += c * stride;
                stride *= dims[d];
            }
            idx
        };
        // Counting sort of particles into cells, stable (by slot within a cell), on the team:
        // each span counts its particles per cell, the counts become each span's first place
        // in each cell (the lower spans' first), and each span places its particles.
        self.cell_of.clear();
        self.cell_of.resize(n, 0);
        self.counts.clear();
        self.counts.resize(threads * ncell, 0);
        let (out, counts) = (
            SharedMut::new(&mut self.cell_of),
            SharedMut::new(&mut self.counts),
        );
        team.for_each_span(n, |t, r| {
            // SAFETY: spans are disjoint; row t of the counts belongs to span t alone.
            let (out, count) = unsafe {
                (
                    out.range(r.clone()),
                    counts.range(t * ncell..(t + 1) * ncell),
                )
            };
            for (c, x) in out.iter_mut().zip(&p.pos[r]) {
                *c = cell_index(x) as u32;
                count[*c as usize] += 1;
            }
        });
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        let mut at = 0u32;
        for c in 0..ncell {
            self.cell_start[c] = at;
            for t in 0..threads {
                let k = &mut self.counts[t * ncell + c];
                (*k, at) = (at, at + *k);
            }
        }
        self.cell_start[ncell] = at;
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        let (items, places, cell_of) = (
            SharedMut::new(&mut self.cell_items),
            SharedMut::new(&mut self.counts),
            &self.cell_of,
        );
        let boxes = SharedMut::new(&mut self.span_box);
        team.for_each_span(n, |t, r| {
            // SAFETY: row t of the places belongs to span t alone, and the places of different
            // spans (and particles) are different slots; entry t of the boxes belongs to span t.
            let place = unsafe { places.range(t * ncell..(t + 1) * ncell) };
            let mut sorted = true;
            for i in r {
                let k = &mut place[cell_of[i] as usize];
                unsafe { items.range(*k as usize..*k as usize + 1)[0] = i as u32 };
                sorted &= *k as usize == i;
                *k += 1;
            }
            unsafe { boxes.range(t..t + 1)[0].3 = sorted };
        });
        // Cell order: slot k takes the particle listed k-th by the counting sort (skipped when
        // the particles are in cell order already, as they mostly are after the first build).
        if self.span_box.iter().any(|b| !b.3) {
            // (Only `cell_start` is read below: in cell order it bounds each cell's slots.)
            p.permute_on(&self.cell_items, &mut self.spare, team);
        }
        self.index_ids(p);
        // Pairs. Cells are numbered x fastest; a row is the run of cells that share their other
        // coordinates. In cell order the cells cx - 1 ..= cx + 1 of a row hold one contiguous
        // run of slots, and a pair's second particle (the higher slot) lies in the first
        // particle's own row after it, or in a neighbouring row of higher number: the rows at
        // offsets -1..=1 in the other coordinates whose row number is higher (1 such row in
        // 2-D, 4 in 3-D). So the search reads a few contiguous runs and tests no pair twice.
        let mut strides = [0usize; 3];
        let mut stride = 1;
        for d in 0..dim {
            strides[d] = stride;
            stride *= dims[d];
        }
        let mut fwd = [[0isize; 3]; 4];
        let mut nfwd = 0;
        for o in 0..3usize.pow(dim as u32 - 1) {
            let mut off = [0isize; 3];
            let mut oo = o;
            for x in off.iter_mut().take(dim).skip(1) {
                *x = (oo % 3) as isize - 1;
                oo /= 3;
            }
            let linear: isize = (1..dim).map(|d| off[d] * strides[d] as isize).sum();
            if linear > 0 {
                fwd[nfwd] = off;
                nfwd += 1;
            }
        }
        // Thread t of the team lists the first particles t n / T .. (t + 1) n / T into its own
        // buffer, and the buffers are joined in thread order: the same list on any number of
        // threads.
        self.bufs.resize_with(threads, PairBuf::default);
        let bufs = SharedMut::new(&mut self.bufs);
        let cell_start = &self.cell_start;
        let skin = self.skin;
        let far_gap = FAR_GAP_OF_SKIN * skin;
        assert!(
            n < 1 << 31,
            "more particles than the pair list's slot numbers hold"
        );
        let (pos, radius) = (&p.pos[..n], &p.radius[..n]);
        team.for_each_index(threads, |t| {
            // SAFETY: buffer t belongs to index t alone.
            let buf = unsafe { &mut bufs.range(t..t + 1)[0] };
            buf.start.clear();
            buf.second.clear();
            // Local vectors (not behind the shared pointer), so that their lengths stay in
            // registers.
            let (mut start, mut second) = (
                std::mem::take(&mut buf.start),
                std::mem::take(&mut buf.second),
            );
            let (i0, i1) = (t * n / threads, (t + 1) * n / threads);
            // In cell order slot i lies in the cell c with cell_start[c] <= i < cell_start[c +
            // 1] (the cell its position gives): the cells are walked along with the slots, and
            // a cell's runs made once for all its particles.
            let mut c = cell_start[..ncell + 1]
                .partition_point(|&s| s as usize <= i0)
                .saturating_sub(1);
            let mut coord = [0usize; 3];
            for d in 0..dim {
                coord[d] = c / strides[d] % dims[d];
            }
            let mut runs = [(0usize, 0usize); 5];
            let (mut nr, mut runs_of) = (0, usize::MAX);
            for i in i0..i1 {
                while cell_start[c + 1] as usize <= i {
                    c += 1;
                    // The next cell's coordinates (x fastest).
                    for d in 0..dim {
                        coord[d] += 1;
                        if coord[d] < dims[d] {
                            break;
                        }
                        coord[d] = 0;
                    }
                }
                if runs_of != c {
                    runs_of = c;
                    let (x0, x1) = (coord[0].saturating_sub(1), (coord[0] + 1).min(dims[0] - 1));
                    let row: usize = (1..dim).map(|d| coord[d] * strides[d]).sum();
                    runs[0].1 = cell_start[row + x1 + 1] as usize;
                    nr = 1;
                    for off in &fwd[..nfwd] {
                        let mut r = 0usize;
                        let mut ok = true;
                        for d in 1..dim {
                            let c = coord[d] as isize + off[d];
                            ok &= c >= 0 && c < dims[d] as isize;
                            r += (c.max(0) as usize) * strides[d];
                        }
                        if ok {
                            runs[nr] =
                                (cell_start[r + x0] as usize, cell_start[r + x1 + 1] as usize);
                            nr += 1;
                        }
                    }
                }
                runs[0].0 = i + 1;
                start.push(second.len() as u32);
                let (xi, ri) = (pos[i], radius[i]);
                let total: usize = runs[..nr].iter().map(|&(a, b)| b.saturating_sub(a)).sum();
                // Branch-free: every candidate is written, and kept by advancing the length only
                // when it is within the cut-off (an unpredictable test).
                // The top bit of an entry says whether the pair is far ([`is_far`], the same
                // test), for [`NeighbourList::store_near_first`].
                second.reserve(total);
                let mut len = second.len();
                let out = second.as_mut_ptr();
                for &(a, b) in &runs[..nr] {
                    for j in a..b.max(a) {
                        let (cut, reach) = (ri + radius[j] + skin, ri + radius[j] + far_gap);
                        let d2 = (pos[j] - xi).norm_squared();
                        let keep = d2 < cut * cut;
                        let far = (d2 >= reach * reach) as u32;
                        // SAFETY: capacity for every candidate was reserved above.
                        unsafe { out.add(len).write(j as u32 | far << 31) };
                        len += keep as usize;
                    }
                }
                // SAFETY: the first `len` entries are initialised.
                unsafe { second.set_len(len) };
            }
            (buf.start, buf.second) = (start, second);
        });
        // Join the buffers in thread order, each thread placing its own at its offset.
        self.join_base.clear();
        self.join_base.push(0);
        for t in 0..threads {
            let end = self.join_base[t] + self.bufs[t].second.len();
            self.join_base.push(end);
        }
        let base = &self.join_base;
        let m = base[threads];
        self.start.resize(n + 1, 0);
        self.first.resize(m, 0);
        self.second.resize(m, 0);
        self.csr_far.clear();
        self.csr_far.resize(m, false);
        self.start[n] = m as u32;
        let (start, first, second, far) = (
            SharedMut::new(&mut self.start),
            SharedMut::new(&mut self.first),
            SharedMut::new(&mut self.second),
            SharedMut::new(&mut self.csr_far),
        );
        let bufs = &self.bufs;
        team.for_each_index(threads, |t| {
            let (lo, hi, buf) = (t * n / threads, (t + 1) * n / threads, &bufs[t]);
            let (b0, b1) = (base[t], base[t + 1]);
            // SAFETY: thread t writes the first-particle slots lo..hi and the pairs b0..b1 alone.
            let (start, first, second, far) = unsafe {
                (
                    start.range(lo..hi),
                    first.range(b0..b1),
                    second.range(b0..b1),
                    far.range(b0..b1),
                )
            };
            for ((s, f), &e) in second.iter_mut().zip(far.iter_mut()).zip(&buf.second) {
                (*s, *f) = (e & !(1 << 31), e >> 31 != 0);
            }
            for (k, &s0) in buf.start.iter().enumerate() {
                start[k] = (b0 as u32) + s0;
                let end = buf
                    .start
                    .get(k + 1)
                    .copied()
                    .unwrap_or(buf.second.len() as u32);
                first[s0 as usize..end as usize].fill((lo + k) as u32);
            }
        });
        // Contact history by id (the pair may have been stored either way round), in parallel:
        // first each particle's slot in the saved list (through its id), then each pair's.
        let mut old_of = std::mem::take(&mut self.scratch);
        old_of.clear();
        old_of.resize(n, NONE);
        let out = SharedMut::new(&mut old_of);
        let this = &*self;
        team.for_each_chunk(n, |_, r| {
            // SAFETY: chunk ranges are disjoint.
            let out = unsafe { out.range(r.clone()) };
            for (o, &id) in out.iter_mut().zip(&p.id[r]) {
                *o = this.old_slot(id);
            }
        });
        let m = self.first.len();
        self.spring.resize(m, TANGENT_ZERO);
        let mut spring = std::mem::take(&mut self.spring);
        let out = SharedMut::new(&mut spring);
        let (this, old) = (&*self, &old_of);
        team.for_each_chunk(m, |_, r| {
            // SAFETY: chunk ranges are disjoint.
            let out = unsafe { out.range(r.clone()) };
            for (o, k) in out.iter_mut().zip(r) {
                let (a, b) = (old[this.first[k] as usize], old[this.second[k] as usize]);
                *o = this.old_spring_of(a, b);
            }
        });
        self.spring = spring;
        if self.rolling {
            // The rolling springs by the same lookup (a pass of its own, so that a build
            // without them is the same loop as before they existed).
            let mut roll = std::mem::take(&mut self.roll);
            roll.resize(m, ang_zero());
            let out = SharedMut::new(&mut roll);
            let (this, old) = (&*self, &old_of);
            team.for_each_chunk(m, |_, r| {
                // SAFETY: chunk ranges are disjoint.
                let out = unsafe { out.range(r.clone()) };
                for (o, k) in out.iter_mut().zip(r) {
                    let (a, b) = (old[this.first[k] as usize], old[this.second[k] as usize]);
                    *o = this.old_roll_of(a, b);
                }
            });
            self.roll = roll;
        }
        self.scratch = old_of;
        std::mem::swap(&mut self.first, &mut self.csr_first);
        std::mem::swap(&mut self.second, &mut self.csr_second);
        std::mem::swap(&mut self.spring, &mut self.csr_spring);
        std::mem::swap(&mut self.roll, &mut self.csr_roll);
        self.store_near_first(team);
        self.finish_build(p);
    }

    /// Stores the list held in `csr_*` (CSR order) as the kernel reads it: each part of
    /// [`PAIR_PARTS`] (cut as the pair loop cuts it) holds its near pairs, then its far pairs
    /// (`csr_far`: a gap at the build of at least [`FAR_GAP_OF_SKIN`] skins), each group in CSR
    /// order.
    fn store_near_first(&mut self, team: &Team) {
        let m = self.csr_first.len();
        self.first.resize(m, 0);
        self.second.resize(m, 0);
        self.spring.resize(m, TANGENT_ZERO);
        self.stored.resize(m, 0);
        let rolling = self.rolling;
        self.roll.clear();
        if rolling {
            self.roll.resize(m, ang_zero());
        }
        let roll = SharedMut::new(&mut self.roll);
        let cr = &self.csr_roll;
        let (first, second, spring, stored) = (
            SharedMut::new(&mut self.first),
            SharedMut::new(&mut self.second),
            SharedMut::new(&mut self.spring),
            SharedMut::new(&mut self.stored),
        );
        let (cf, cs, csp) = (&self.csr_first, &self.csr_second, &self.csr_spring);
        let flags = &self.csr_far;
        let part_near = SharedMut::new(&mut self.part_near);
        team.for_each_index(PAIR_PARTS, |q| {
            let r = q * m / PAIR_PARTS..(q + 1) * m / PAIR_PARTS;
            // SAFETY: parts cover disjoint ranges of pairs, and each writes only its own.
            let (first, second, spring, stored) = unsafe {
                (
                    first.range(r.clone()),
                    second.range(r.clone()),
                    spring.range(r.clone()),
                    stored.range(r.clone()),
                )
            };
            // Where each pair goes (its flag decides; no branch on it, which is unpredictable),
            // then every pair is written there.
            let near = flags[r.clone()].iter().filter(|&&f| !f).count();
            // SAFETY: entry q belongs to part q alone.
            unsafe { part_near.range(q..q + 1)[0] = near };
            let (mut to_near, mut to_far) = (0, near);
            for (&far, s) in flags[r.clone()].iter().zip(stored.iter_mut()) {
                let w = if far { to_far } else { to_near };
                (to_near, to_far) = (to_near + !far as usize, to_far + far as usize);
                *s = (r.start + w) as u32;
            }
            for (c, &s) in r.clone().zip(stored.iter()) {
                let w = s as usize - r.start;
                (first[w], second[w], spring[w]) = (cf[c], cs[c], csp[c]);
            }
            if rolling {
                // SAFETY: as above.
                let roll = unsafe { roll.range(r.clone()) };
                for (c, &s) in r.clone().zip(stored.iter()) {
                    roll[s as usize - r.start] = cr[c];
                }
            }
        });
    }

    /// The springs in CSR order (m), from the stored order.
    fn csr_springs(&self) -> impl Iterator<Item = Tangent> + '_ {
        self.stored.iter().map(|&k| self.spring[k as usize])
    }

    /// Index in the stored order of the listed pair of slots `lo < hi`, if it is listed.
    pub fn pair_index(&self, lo: usize, hi: usize) -> Option<usize> {
        let r = *self.start.get(lo)? as usize..*self.start.get(lo + 1)? as usize;
        r.into_iter()
            .find(|&c| self.csr_second[c] as usize == hi)
            .map(|c| self.stored[c] as usize)
    }

    /// Maps each live particle's id to its slot.
    fn index_ids(&mut self, p: &Particles) {
        self.slot_of_id.clear();
        self.slot_of_id.resize(p.next_id as usize, NONE);
        for (slot, &id) in p.id.iter().enumerate() {
            self.slot_of_id[id as usize] = slot as u32;
        }
    }

    fn finish_build(&mut self, p: &mut Particles) {
        self.history_saved = false;
        self.force.clear();
        p.pos_at_build.copy_from_slice(&p.pos);
    }

    /// Slot of the particle with this id, if it is live.
    pub fn slot_of(&self, id: u32) -> Option<usize> {
        match self.slot_of_id.get(id as usize) {
            Some(&s) if s != NONE => Some(s as usize),
            _ => None,
        }
    }
}

/// The parts of a neighbour list a saved state needs to continue bitwise.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct NeighbourState {
    /// Verlet skin (m).
    pub skin: Real,
    /// CSR starts.
    pub start: Vec<u32>,
    /// First particles, in CSR order (the stored order is derived from it on import).
    pub first: Vec<u32>,
    /// Second particles, in CSR order.
    pub second: Vec<u32>,
    /// Tangential springs (m), in CSR order.
    pub spring: Vec<Tangent>,
    /// Rolling springs (N m), in CSR order, where the list keeps them (left out of the file
    /// where it does not).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub roll: Vec<AngVector>,
    /// Builds so far.
    pub builds: u64,
}

impl NeighbourList {
    /// What a saved state keeps of this list.
    pub fn export(&self) -> NeighbourState {
        NeighbourState {
            skin: self.skin,
            start: self.start.clone(),
            first: self.csr_first.clone(),
            second: self.csr_second.clone(),
            spring: self.csr_springs().collect(),
            roll: if self.rolling {
                self.stored.iter().map(|&k| self.roll[k as usize]).collect()
            } else {
                Vec::new()
            },
            builds: self.builds,
        }
    }

    /// Restores a list exported by [`NeighbourList::export`] for the same particles.
    pub fn import(&mut self, s: NeighbourState, p: &mut Particles) {
        let pos_at_build = p.pos_at_build.clone();
        self.skin = s.skin;
        self.start = s.start;
        self.csr_first = s.first;
        self.csr_second = s.second;
        self.csr_spring = s.spring;
        // A list without rolling springs in the file keeps none until told to
        // ([`NeighbourList::set_rolling`]).
        self.rolling = !s.roll.is_empty();
        self.csr_roll = s.roll;
        // Stored as the build stored it: the far flags from the positions at that build.
        let far_gap = FAR_GAP_OF_SKIN * self.skin;
        let (cf, cs) = (&self.csr_first, &self.csr_second);
        self.csr_far.clear();
        self.csr_far.extend(
            cf.iter()
                .zip(cs)
                .map(|(&i, &j)| is_far(&pos_at_build, &p.radius, i as usize, j as usize, far_gap)),
        );
        self.store_near_first(&Team::new(1));
        self.builds = s.builds;
        self.slot_of_id.clear();
        self.slot_of_id.resize(p.next_id as usize, NONE);
        for (slot, &id) in p.id.iter().enumerate() {
            self.slot_of_id[id as usize] = slot as u32;
        }
        self.finish_build(p);
        p.pos_at_build = pos_at_build;
    }
}

/// Whether the pair of slots `i`, `j` has a gap |x_i - x_j| - r_i - r_j of at least `far_gap`
/// (m) at `pos` (compared squared: no square root per pair at a build).
#[inline]
pub(crate) fn is_far(pos: &[Vector], radius: &[Real], i: usize, j: usize, far_gap: Real) -> bool {
    let reach = radius[i] + radius[j] + far_gap;
    (pos[i] - pos[j]).norm_squared() >= reach * reach
}

/// All pairs closer than `r_i + r_j + skin`, by brute force (for tests), as sorted slot pairs.
pub fn brute_force_pairs(p: &Particles, skin: Real) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let cut = p.radius[i] + p.radius[j] + skin;
            if (p.pos[j] - p.pos[i]).norm_squared() < cut * cut {
                out.push((i as u32, j as u32));
            }
        }
    }
    out
}
