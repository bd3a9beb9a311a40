//! Running robots with their neural controllers in the loop at the control rate.

use evo::Network;
use sim::{Command, World};

/// Runs `steps` control steps: every robot reads its sensors, its network computes
/// (y₁, y₂), then the world advances. `controllers[i]` drives robot `i`. `observe` is
/// called with the world after every step (a no-op closure costs nothing).
pub fn run(
    world: &mut World,
    controllers: &mut [Network],
    steps: u64,
    observe: &mut impl FnMut(&World),
) {
    let n = world.robots().len();
    let mut commands = vec![Command::default(); n];
    let mut out = [0.0; 2];
    for _ in 0..steps {
        for (i, c) in commands.iter_mut().enumerate() {
            let inputs = world.observe(i);
            controllers[i].forward(&inputs, &mut out);
            *c = Command {
                linear: out[0],
                angular: out[1],
            };
        }
        world.step(&commands);
        observe(world);
    }
}
