//! Running robots with their neural controllers in the loop at the control rate, in a
//! world of either fidelity level ([`Foraging`], which both levels implement: see
//! [`crate::level`]).

use evo::Network;
use sim::{Area, Command, N_INPUTS};

/// Sensor readings of every robot in one step.
pub type Readings = [[f64; N_INPUTS]];

/// Runs `steps` control steps: every robot reads its sensors, its network computes
/// (y₁, y₂), then the world advances. `controllers[i]` drives robot `i`. `observe` is
/// called after every step with the new world and the readings the robots acted on (a
/// no-op closure costs nothing).
pub fn run<W: Foraging>(
    world: &mut W,
    controllers: &mut [Network],
    steps: u64,
    observe: &mut impl FnMut(&W, &Readings),
) {
    let n = world.robot_count();
    let mut commands = vec![Command::default(); n];
    let mut readings = vec![[0.0; N_INPUTS]; n];
    let mut out = [0.0; 2];
    for _ in 0..steps {
        for (i, (c, r)) in commands.iter_mut().zip(readings.iter_mut()).enumerate() {
            world.observe_into(i, r);
            controllers[i].forward(r, &mut out);
            *c = Command {
                linear: out[0],
                angular: out[1],
            };
        }
        world.step(&commands);
        observe(world, &readings);
    }
}

/// What an episode needs from a world, at either level: its robots' readings, a control
/// step, and the objects per area.
pub trait Foraging {
    /// Number of robots.
    fn robot_count(&self) -> usize;
    /// The 21 readings of robot `i` (draws sensor noise).
    fn observe_into(&mut self, i: usize, out: &mut [f64; N_INPUTS]);
    /// One control step; robot `i` obeys `commands[i]`.
    fn step(&mut self, commands: &[Command]);
    /// Objects whose centre is in `area`.
    fn count_in(&self, area: Area) -> usize;
}
