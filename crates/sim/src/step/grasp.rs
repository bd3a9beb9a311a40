//! Grasping at the end of a control step: a robot entering its drop area releases its
//! object; a robot in its pick area without one takes the nearest pickable object in
//! front of it within the grasp distance (the lowest index on a tie).

use crate::accel::near::Reach;
use crate::accel::QUERY_MARGIN;
use crate::bodies::Object;
use crate::world::World;

impl World {
    /// Release then pick, at the end of a control step. Returns whether an object was
    /// picked (it snaps to the front of its robot, so contacts must be resolved again).
    #[inline(always)]
    pub(super) fn update_grasps<const GRID: bool>(&mut self) -> bool {
        if GRID {
            self.accel
                .ensure_grids(&self.cfg, &self.robots, &self.objects);
        }
        let pick2 = self.cfg.pick_distance * self.cfg.pick_distance;
        let cone = self.cfg.grasp_cos;
        let half = self.cfg.pick_distance + QUERY_MARGIN;
        let mut picked = false;
        for i in 0..self.robots.len() {
            let role = self.robots[i].role;
            if let Some(k) = self.robots[i].held {
                if self.cfg.arena.area_of(self.robots[i].x) == role.drop_area() {
                    self.let_go::<GRID>(i, k);
                }
                continue;
            }
            let a = &self.cfg.arena;
            let r = &self.robots[i];
            // The robot's own centre must be in its pick area too: no pick across an area
            // border (a collector in the nest cannot take an object from the cache).
            if a.area_of(r.x) != role.pick_area() {
                continue;
            }
            let (c, s) = r.heading;
            let objects = &self.objects;
            // The nearest pickable object, the lowest index on a tie: the order the
            // candidates come in does not matter.
            let mut best: Option<(f64, usize)> = None;
            let consider = |k: usize, o: &Object| {
                if o.held_by.is_some() || a.area_of(o.x) != role.pick_area() {
                    return;
                }
                let Some(d2) = pick_d2(o.x - r.x, o.y - r.y, c, s, cone, pick2) else {
                    return;
                };
                if best.is_none_or(|(b, bk)| d2 < b || (d2 == b && k < bk)) {
                    best = Some((d2, k));
                }
            };
            self.accel.index.objects_near_robot::<GRID>(
                &self.robots,
                objects,
                i,
                half,
                Reach::Pick,
                consider,
            );
            if let Some((_, k)) = best {
                self.hold::<GRID>(i, k);
                picked = true;
            }
        }
        picked
    }
}

/// The pick rule's geometry (both fidelity levels): the squared distance of an object at
/// (`dx`, `dy`) from a robot heading (`c`, `s`) if it is within the pick distance
/// (`pick2` = its square) and inside the grasp cone (cos of its half-angle `cone`;
/// exactly 0 is the front half-plane), else `None`.
#[inline(always)]
pub fn pick_d2(dx: f64, dy: f64, c: f64, s: f64, cone: f64, pick2: f64) -> Option<f64> {
    let d2 = dx * dx + dy * dy;
    let dot = dx * c + dy * s;
    let outside = if cone == 0.0 {
        dot < 0.0
    } else {
        dot < cone * d2.sqrt()
    };
    if d2 > pick2 || outside {
        None
    } else {
        Some(d2)
    }
}
