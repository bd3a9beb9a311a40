//! Woken sets and the pass journal (grid): which contact checks of a running resolution may
//! find something, so a pass visits only those, and what a pass moved, so a phase ends once
//! a pass changed nothing. Speed-up state only: a pass over the woken checks does exactly
//! what a pass over every check does. Never reads a position except to journal it.

use crate::bodies::{Object, Robot};

/// A set of body indices taken out in increasing order (a bit set): the bodies whose
/// contact check may find something, so a pass can skip the others.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct Active {
    words: Vec<u64>,
}

impl Active {
    /// All of 0..n.
    pub(crate) fn fill(&mut self, n: usize) {
        self.words.clear();
        self.words.resize(n.div_ceil(64), u64::MAX);
        if !n.is_multiple_of(64) {
            *self.words.last_mut().expect("n > 0") = (1u64 << (n % 64)) - 1;
        }
    }

    #[inline]
    pub(crate) fn insert(&mut self, i: usize) {
        self.words[i / 64] |= 1 << (i % 64);
    }

    /// Removes and returns the lowest member ≥ `from`.
    #[inline]
    pub(crate) fn take_from(&mut self, from: usize) -> Option<usize> {
        let mut w = from / 64;
        let mut bits = *self.words.get(w)? & (u64::MAX << (from % 64));
        loop {
            if bits != 0 {
                let i = w * 64 + bits.trailing_zeros() as usize;
                self.words[w] &= !(1 << (i % 64));
                return Some(i);
            }
            w += 1;
            bits = *self.words.get(w)?;
        }
    }
}

/// What one contact pass moved (grid): each moved body's position before the pass, the
/// woken sets before it, and whether it marked a clean object dirty. A pass that ends with
/// all of these as they were changed nothing, so the next pass starts from the same state
/// as this one did and does the same: a jam caught in such a loop is not stepped through
/// the rest of its passes.
#[derive(Clone, Debug, Default)]
pub(crate) struct Journal {
    pub(crate) wake: Wake,
    /// Bodies noted in this pass: index and the bits of x and y before it.
    pub(crate) robots: Vec<(u32, u64, u64)>,
    pub(crate) objects: Vec<(u32, u64, u64)>,
    pub(crate) robot_seen: Vec<bool>,
    pub(crate) object_seen: Vec<bool>,
    /// The pass marked an object dirty that was not.
    pub(crate) dirtied: bool,
    /// Tests: phases ended early this way.
    #[cfg(test)]
    pub(crate) ended: u64,
}

/// Per kind of contact check, the bodies whose next check may find something: every body
/// at the start of a contact resolution; afterwards a body that moved and the bodies
/// within reach of where it moved to. A body not in the set would find nothing (it and
/// everything near it are where they were when its last check found nothing), so a pass
/// that visits only the members, in index order, does exactly what a full pass does.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct Wake {
    /// Robots to keep inside the walls.
    pub(crate) walls: Active,
    /// Robots whose robot–robot check (partners of higher index) may find an overlap.
    pub(crate) robots: Active,
    /// Robots whose robot–object check may find an overlap.
    pub(crate) robot_objects: Active,
    /// Objects whose object–object check (partners of higher index) may find an overlap.
    pub(crate) pairs: Active,
    /// Objects to keep inside the walls.
    pub(crate) object_walls: Active,
    /// Some object moved since the contact resolution started.
    pub(crate) any_dirty: bool,
}

impl Wake {
    /// Makes `self` equal to `other`, reusing its memory.
    pub(crate) fn copy_from(&mut self, other: &Wake) {
        self.walls.words.clone_from(&other.walls.words);
        self.robots.words.clone_from(&other.robots.words);
        self.robot_objects
            .words
            .clone_from(&other.robot_objects.words);
        self.pairs.words.clone_from(&other.pairs.words);
        self.object_walls
            .words
            .clone_from(&other.object_walls.words);
        self.any_dirty = other.any_dirty;
    }

    /// Everything is a candidate.
    pub(crate) fn all(&mut self, robots: usize, objects: usize, any_dirty: bool) {
        self.walls.fill(robots);
        self.robots.fill(robots);
        self.robot_objects.fill(robots);
        self.pairs.fill(objects);
        self.object_walls.fill(objects);
        self.any_dirty = any_dirty;
    }
}

impl Journal {
    /// Starts the journal of a pass: the woken sets now, no body noted.
    #[inline]
    pub(crate) fn begin_pass(&mut self, wake: &Wake, robots: usize, objects: usize) {
        self.wake.copy_from(wake);
        for &(i, _, _) in &self.robots {
            self.robot_seen[i as usize] = false;
        }
        for &(k, _, _) in &self.objects {
            self.object_seen[k as usize] = false;
        }
        self.robots.clear();
        self.objects.clear();
        self.robot_seen.resize(robots, false);
        self.object_seen.resize(objects, false);
        self.dirtied = false;
    }

    /// Robot `i` (and its held object) is about to move: note where it is, the first time
    /// in this pass.
    #[inline(always)]
    pub(crate) fn note_robot(&mut self, i: usize, robots: &[Robot], objects: &[Object]) {
        if !self.robot_seen[i] {
            self.robot_seen[i] = true;
            let r = &robots[i];
            self.robots.push((i as u32, r.x.to_bits(), r.y.to_bits()));
            if let Some(k) = r.held {
                if !self.object_seen[k] {
                    self.object_seen[k] = true;
                    let o = &objects[k];
                    self.objects.push((k as u32, o.x.to_bits(), o.y.to_bits()));
                }
            }
        }
    }

    /// Free object `k` is about to move (and be marked dirty): note where it is, the first
    /// time in this pass, and whether it was clean.
    #[inline(always)]
    pub(crate) fn note_object(&mut self, k: usize, o: &Object, dirty: bool) {
        self.dirtied |= !dirty;
        if !self.object_seen[k] {
            self.object_seen[k] = true;
            self.objects.push((k as u32, o.x.to_bits(), o.y.to_bits()));
        }
    }

    /// Whether the pass just run left every body, dirty flag and woken set as it found them.
    #[inline]
    pub(crate) fn pass_changed_nothing(
        &mut self,
        wake: &Wake,
        robots: &[Robot],
        objects: &[Object],
    ) -> bool {
        let same = !self.dirtied
            && self.robots.iter().all(|&(i, x, y)| {
                let r = &robots[i as usize];
                r.x.to_bits() == x && r.y.to_bits() == y
            })
            && self.objects.iter().all(|&(k, x, y)| {
                let o = &objects[k as usize];
                o.x.to_bits() == x && o.y.to_bits() == y
            })
            && self.wake == *wake;
        #[cfg(test)]
        {
            self.ended += u64::from(same);
        }
        same
    }
}

#[cfg(test)]
mod tests {
    use super::Active;

    #[test]
    fn active_set_gives_members_in_order() {
        let mut a = Active::default();
        a.fill(130);
        let mut got = Vec::new();
        let mut from = 0;
        while let Some(i) = a.take_from(from) {
            got.push(i);
            if i == 70 {
                a.insert(3); // below the cursor: left for the next sweep
                a.insert(129);
            }
            from = i + 1;
        }
        assert_eq!(got, (0..130).collect::<Vec<_>>());
        assert_eq!(a.take_from(0), Some(3));
        assert_eq!(a.take_from(0), None);
    }
}
