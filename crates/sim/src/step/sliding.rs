//! Object sliding of one sub-step: free objects on the slope accelerate downhill (−x),
//! moving objects elsewhere decelerate; after contacts an object keeps no more speed than
//! its actual downhill motion allows. Integrates positions in place (the only stage
//! besides kinematics that does) and marks what slid dirty.

use crate::arena::Area;
use crate::bodies::Object;
use crate::params::ArenaParams;
use crate::world::World;

/// One sub-step of sliding for object `o`: on the slope it accelerates downhill (−x) up to
/// the maximum speed, elsewhere a moving object decelerates; it moves by the mean of its
/// speeds before and after. Returns whether it moved (a held or resting object does not).
#[inline(always)]
fn slide(o: &mut Object, a: &ArenaParams, dt: f64) -> bool {
    if o.held_by.is_some() {
        return false;
    }
    let before = o.slide_speed;
    if a.area_of(o.x) == Area::Slope {
        o.slide_speed = (o.slide_speed + a.slide_accel * dt).min(a.slide_speed_max);
    } else if o.slide_speed > 0.0 {
        o.slide_speed = (o.slide_speed - a.cache_friction * dt).max(0.0);
    } else {
        return false;
    }
    o.x -= 0.5 * (before + o.slide_speed) * dt;
    true
}

/// After contacts, a sliding object that was at `xb` after sliding keeps no more speed
/// than its actual downhill motion in the sub-step allows.
#[inline(always)]
fn settle(o: &mut Object, xb: f64, dt: f64) {
    if o.held_by.is_some() || o.slide_speed <= 0.0 {
        return;
    }
    let pushed_back = o.x - xb;
    if pushed_back > 1e-12 {
        let kept = 1.0 - pushed_back / (o.slide_speed * dt);
        o.slide_speed *= kept.clamp(0.0, 1.0);
    }
}

impl World {
    /// Moves free objects by their sliding speed and marks them dirty; returns whether any
    /// moved. All pairs: every object, and their abscissae are kept for `settle`. Grid:
    /// the objects that may slide, in index order (the same objects move by the same
    /// numbers); one that neither is on the slope nor moves any more (or is held) leaves
    /// the set until something moves it (`World::object_moved`).
    #[inline(always)]
    pub(super) fn slide_objects<const GRID: bool>(&mut self, dt: f64) -> bool {
        let a = &self.cfg.arena;
        let acc = &mut self.accel;
        if !GRID {
            let mut any = false;
            for (o, dirty) in self.objects.iter_mut().zip(&mut self.dirty) {
                if slide(o, a, dt) {
                    *dirty = true;
                    any = true;
                }
            }
            if any {
                acc.clearance.unfolded = true;
                acc.x_before.clear();
                acc.x_before.extend(self.objects.iter().map(|o| o.x));
            }
            return any;
        }
        if !acc.speed_ups.woken_sets {
            acc.may_slide.fill(self.objects.len());
        }
        acc.slid.clear();
        let mut from = 0;
        while let Some(k) = acc.may_slide.take_from(from) {
            from = k + 1;
            let o = &mut self.objects[k];
            if slide(o, a, dt) {
                self.dirty[k] = true;
                acc.slid.push((k as u32, o.x));
                acc.may_slide.insert(k);
            }
        }
        !acc.slid.is_empty()
    }

    /// After contacts, a free object slides no faster than it actually moved downhill in
    /// the sub-step: an obstacle in its way slows or stops it. Grid: only the objects that
    /// slid can be moving.
    #[inline(always)]
    pub(super) fn settle_slide_speeds<const GRID: bool>(&mut self, dt: f64) {
        if GRID {
            for &(k, xb) in &self.accel.slid {
                settle(&mut self.objects[k as usize], xb, dt);
            }
        } else {
            for (o, &xb) in self.objects.iter_mut().zip(&self.accel.x_before) {
                settle(o, xb, dt);
            }
        }
    }
}
