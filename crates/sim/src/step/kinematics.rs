//! Robot kinematics of one sub-step: acceleration-limited speeds, the pose integrated at
//! the midpoint heading, the held object carried in front. Integrates positions in place
//! (the only stage besides sliding that does); the step reports the moves to the
//! speed-ups in one batch (`World::moved_by_kinematics`).

use crate::arena::{wrap_angle, Area};
use crate::bodies::Command;
use crate::bodies::Robot;
use crate::params::WorldConfig;
use crate::world::World;

/// (sin a, cos a): Taylor polynomials for the small per-sub-step turns (|a| ≤ 0.25 rad,
/// truncation error below 1e-16), libm otherwise.
#[inline(always)]
pub(crate) fn small_sin_cos(a: f64) -> (f64, f64) {
    if a.abs() > 0.25 {
        return a.sin_cos();
    }
    let a2 = a * a;
    let s = a
        * (1.0
            - a2 / 6.0
                * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0 * (1.0 - a2 / 72.0 * (1.0 - a2 / 110.0)))));
    let c = 1.0
        - a2 / 2.0
            * (1.0
                - a2 / 12.0
                    * (1.0
                        - a2 / 30.0 * (1.0 - a2 / 56.0 * (1.0 - a2 / 90.0 * (1.0 - a2 / 132.0)))));
    (s, c)
}

/// The robot's move (mx, my) of this sub-step with wall friction (`robot.wall_friction`):
/// if the move presses its shape (body, and held object at the new heading `end`) into a
/// wall, the share `wall_friction` of its motion along that wall is lost.
#[inline(always)]
fn wall_friction(cfg: &WorldConfig, r: &Robot, end: (f64, f64), mx: f64, my: f64) -> (f64, f64) {
    let (arena, radius, hold) = (&cfg.arena, cfg.robot.radius, cfg.hold_distance);
    let ro = arena.object_radius;
    let (x, y) = (r.x + mx, r.y + my);
    let (lx, ly) = (arena.length, arena.width);
    let mut against_x = x - radius < 0.0 || x + radius > lx;
    let mut against_y = y - radius < 0.0 || y + radius > ly;
    if r.held.is_some() {
        let (ox, oy) = (x + hold * end.0, y + hold * end.1);
        against_x |= ox - ro < 0.0 || ox + ro > lx;
        against_y |= oy - ro < 0.0 || oy + ro > ly;
    }
    let keep = 1.0 - cfg.robot.wall_friction;
    (
        if against_y { mx * keep } else { mx },
        if against_x { my * keep } else { my },
    )
}

#[inline(always)]
fn clean(u: f64) -> f64 {
    if u.is_finite() {
        u.clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

impl World {
    #[inline(always)]
    pub(super) fn move_robots(&mut self, commands: &[Command], dt: f64) {
        let rp = &self.cfg.robot;
        let dv = rp.linear_accel_max * dt;
        let dw = rp.angular_accel_max * dt;
        let hold = self.cfg.hold_distance;
        let memo_on = self.accel.speed_ups.turn_memo;
        let slope_drag = self.cfg.slope_drag;
        let friction = rp.wall_friction;
        let cfg = &self.cfg;
        // NaN never equals an angle: a new robot starts without a remembered turn.
        let half_turns = &mut self.accel.half_turns;
        half_turns.resize(self.robots.len(), (f64::NAN, 0.0, 0.0));
        for ((i, r), memo) in self.robots.iter_mut().enumerate().zip(half_turns) {
            let c = commands.get(i).copied().unwrap_or_default();
            let mut v_target = rp.v_max * clean(c.linear).max(0.0);
            if slope_drag > 0.0 && r.heading.0 > 0.0 && cfg.arena.area_of(r.x) == Area::Slope {
                // Uphill (+x) the motors' limit leaves less speed (`robot.slope_effect`).
                v_target *= (1.0 - slope_drag * r.heading.0).max(0.0);
            }
            let w_target = rp.omega_max * clean(c.angular);
            r.v += (v_target - r.v).clamp(-dv, dv);
            r.omega += (w_target - r.omega).clamp(-dw, dw);
            if r.omega == 0.0 {
                let (co, s) = r.heading;
                let (mut mx, mut my) = (r.v * co * dt, r.v * s * dt);
                if friction > 0.0 {
                    (mx, my) = wall_friction(cfg, r, (co, s), mx, my);
                }
                r.x += mx;
                r.y += my;
            } else {
                // Rotate the heading vector by half the turn to the midpoint, move, rotate
                // by the other half. The exact (cos θ, sin θ) is restored at the end of the
                // control step (`resync_headings`).
                let half = 0.5 * r.omega * dt;
                if half.to_bits() != memo.0.to_bits() || !memo_on {
                    let (hs, hc) = small_sin_cos(half);
                    *memo = (half, hs, hc);
                }
                let (hs, hc) = (memo.1, memo.2);
                let (c0, s0) = r.heading;
                let (cm, sm) = (c0 * hc - s0 * hs, s0 * hc + c0 * hs);
                let (mut mx, mut my) = (r.v * cm * dt, r.v * sm * dt);
                let end = (cm * hc - sm * hs, sm * hc + cm * hs);
                if friction > 0.0 {
                    (mx, my) = wall_friction(cfg, r, end, mx, my);
                }
                r.x += mx;
                r.y += my;
                r.heading = end;
                r.theta = wrap_angle(r.theta + r.omega * dt);
            }
            if let Some(k) = r.held {
                let (co, s) = r.heading;
                let o = &mut self.objects[k];
                o.x = r.x + hold * co;
                o.y = r.y + hold * s;
            }
        }
    }

    /// Sets every turning robot's heading vector to the exact (cos θ, sin θ).
    #[inline(always)]
    pub(super) fn resync_headings(&mut self) {
        for r in &mut self.robots {
            if r.omega != 0.0 {
                let (s, c) = r.theta.sin_cos();
                r.heading = (c, s);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn small_sin_cos_matches_libm() {
        for i in -2500..=2500 {
            let a = i as f64 * 1e-4;
            let (s, c) = super::small_sin_cos(a);
            assert!(
                (s - a.sin()).abs() < 2e-16 && (c - a.cos()).abs() < 2e-16,
                "{a}"
            );
        }
        assert_eq!(super::small_sin_cos(1.0), 1.0f64.sin_cos());
    }
}
