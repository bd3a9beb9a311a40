//! The control step: `World::step` runs one control period — robot kinematics with
//! acceleration limits (`kinematics`) and object sliding (`sliding`) over `substeps`
//! physics sub-steps, contact resolution after each (`contacts`), then grasping
//! (`grasp`). It never fails and never does IO; it draws no noise.
//!
//! The stages move bodies only through the move functions of `world` (or, for
//! kinematics and sliding, report what they moved in one batch), and ask the positional
//! index (`accel::near`) which bodies are near: they never name the grid or the lists.
//! The all-pairs or the grid copy of the whole step is chosen once, in `step_any`.
//!
//! The inline rule (`cpu`): everything `step_any` reaches on the hot path is
//! `#[inline(always)]`, or it runs outside the x86-64-v3 copy.

mod contacts;
pub(crate) mod grasp;
mod kinematics;
mod sliding;

use crate::bodies::Command;
use crate::world::World;

impl World {
    /// Advances one control period. `commands[i]` drives robot `i`; a robot without a
    /// command stops (command 0, 0).
    pub fn step(&mut self, commands: &[Command]) {
        #[cfg(target_arch = "x86_64")]
        if self.accel.v3 {
            // SAFETY: the CPU has the features (`cpu::has_v3`).
            return unsafe { self.step_v3(commands) };
        }
        self.step_any(commands)
    }

    cpu::v3_copy! {
        /// [`World::step`] compiled for x86-64-v3 (same results). Everything `step_any`
        /// reaches on the hot path must be `#[inline(always)]`, or it runs the generic
        /// code (the inline rule, `cpu`).
        ///
        /// # Safety
        /// The CPU must have the features (`cpu::has_v3`).
        unsafe fn step_v3(&mut self, commands: &[Command]) {
            self.step_any(commands)
        }
    }

    #[inline(always)]
    fn step_any(&mut self, commands: &[Command]) {
        // The broad phase is chosen once per step (it changes only when bodies are added
        // or it is set): the all-pairs copy (small worlds) carries no grid code.
        if self.uses_grid() {
            self.step_with::<true>(commands)
        } else {
            self.step_with::<false>(commands)
        }
    }

    #[inline(always)]
    fn step_with<const GRID: bool>(&mut self, commands: &[Command]) {
        let dt = self.cfg.dt;
        if GRID {
            self.accel
                .ensure_grids(&self.cfg, &self.robots, &self.objects);
            self.accel
                .index
                .begin_step(&self.cfg, &self.robots, &self.objects);
        }
        for _ in 0..self.cfg.robot.substeps {
            self.move_robots(commands, dt);
            let sliding = self.slide_objects::<GRID>(dt);
            if GRID {
                self.moved_by_kinematics();
            }
            self.resolve_contacts::<GRID>();
            if sliding {
                self.settle_slide_speeds::<GRID>(dt);
            }
        }
        self.resync_headings();
        if self.update_grasps::<GRID>() {
            self.resolve_contacts::<GRID>();
        }
        if GRID {
            // For the sensors' readings before the next step, and that step.
            self.build_lists();
        }
        self.steps += 1;
    }

    /// Builds the neighbour lists from the current positions.
    fn build_lists(&mut self) {
        self.accel
            .index
            .build_lists(&self.cfg, &self.robots, &self.objects);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_x86_64_v3_copy_gives_the_same_bits_as_the_generic_code() {
        use crate::accel::clearance::tests::{bits, world};
        use crate::Command;
        cpu::require_v3("the_x86_64_v3_copy_gives_the_same_bits_as_the_generic_code");
        // Small worlds (all pairs) and one of 30 robots (the grid and the lists).
        for seed in 0..4 {
            for (robots, steps) in [(1, 1500), (2, 1500), (3, 1000), (30, 150)] {
                let mut v3 = world(seed, robots);
                let mut any = v3.clone();
                any.set_speed_ups(crate::SpeedUps {
                    v3: false,
                    ..crate::SpeedUps::ALL
                });
                assert!(v3.accel.v3 && !any.accel.v3);
                let mut cmds = vec![Command::default(); robots];
                for step in 0..steps {
                    for (i, c) in cmds.iter_mut().enumerate() {
                        let (a, b) = (v3.observe(i), any.observe(i));
                        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "step {step}");
                        *c = Command {
                            linear: 1.0 - a[0].max(a[6]),
                            angular: ((step / 30 + i) % 5) as f64 * 0.4 - 0.8 + a[3] - a[4],
                        };
                    }
                    v3.step(&cmds);
                    any.step(&cmds);
                    assert!(bits(&v3) == bits(&any), "seed {seed}, step {step}");
                }
            }
        }
    }
}
