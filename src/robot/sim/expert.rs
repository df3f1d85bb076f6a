//! The scripted, noisy experts: one [`Policy`] per task that reads only the observation
//! (never the world or the ground-truth phase) and follows a hand-written mode machine with
//! per-episode random gains and heights and Gaussian action noise.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::task::{Task, DRAWER_OPEN};
use super::world::{Vec3, BLOCK_Z, HOLE_TOLERANCE, VMAX};
use crate::robot::env::{Observation, Policy, PolicyError};

/// The standard deviation of the expert's velocity noise (in action units, ±1 = [`VMAX`]).
pub const ACTION_NOISE: f64 = 0.03;

/// The expert's modes (each task uses a subset).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    HandleAbove,
    HandleDown,
    Grab,
    Pull,
    LetGo,
    Above,
    Down,
    Close,
    Lift,
    Carry,
    Lower,
    Release,
    Reopen,
    ButtonAbove,
    ButtonDown,
    ButtonUp,
    Push,
    Retreat,
    PegAbove,
    PegDown,
    PegLift,
    PegInsert,
}

/// The scripted expert of a task.
#[derive(Clone, Debug)]
pub struct Expert {
    task: Task,
    rng: ChaCha8Rng,
    mode: Mode,
    gain: f64,
    carry_z: f64,
    approach_z: f64,
    open_to: f64,
    /// Drawer-sequence: the drawer has been opened (the second handle visit closes it).
    opened: bool,
    /// Peg-insert: the filtered hole estimate and the search pattern index.
    hole: Option<[f64; 2]>,
    search: usize,
}

const S3: f64 = 0.866_025_403_784_438_6;

/// The peg search pattern, as multiples of the hole tolerance: the estimate, a ring of 6, a
/// ring of 12 (then it starts over).
const PATTERN: [[f64; 2]; 19] = [
    [0.0, 0.0],
    [1.0, 0.0],
    [0.5, S3],
    [-0.5, S3],
    [-1.0, 0.0],
    [-0.5, -S3],
    [0.5, -S3],
    [2.0, 0.0],
    [1.5, S3],
    [1.0, 2.0 * S3],
    [0.0, 2.0 * S3],
    [-1.0, 2.0 * S3],
    [-1.5, S3],
    [-2.0, 0.0],
    [-1.5, -S3],
    [-1.0, -2.0 * S3],
    [0.0, -2.0 * S3],
    [1.0, -2.0 * S3],
    [1.5, -S3],
];

fn at(o: &[f64], i: usize) -> Vec3 {
    [o[0] + o[i], o[1] + o[i + 1], o[2] + o[i + 2]]
}

fn add(p: Vec3, dz: f64) -> Vec3 {
    [p[0], p[1], p[2] + dz]
}

fn xy_err(a: Vec3, b: Vec3) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

impl Expert {
    /// The expert of `task` (call [`Policy::reset`] before each episode).
    pub fn new(task: Task) -> Self {
        let mut e = Self {
            task,
            rng: ChaCha8Rng::seed_from_u64(0),
            mode: Mode::Above,
            gain: 0.6,
            carry_z: 0.12,
            approach_z: 0.06,
            open_to: 0.17,
            opened: false,
            hole: None,
            search: 0,
        };
        e.reset(0);
        e
    }

    fn first_mode(task: Task) -> Mode {
        match task {
            Task::PickPlace | Task::GraspRetry => Mode::Above,
            Task::DrawerSequence => Mode::HandleAbove,
            Task::PegInsert => Mode::PegAbove,
        }
    }

    /// The mode after `m` given the observation, or `None` to stay.
    fn next_mode(&mut self, o: &[f64]) -> Option<Mode> {
        let g = [o[0], o[1], o[2]];
        let holding = o[4] > 0.5;
        let dz = |t: f64| (g[2] - t).abs();
        let (block, place) = match self.task {
            Task::PickPlace => {
                let bin = if o[14] > 0.5 { at(o, 8) } else { at(o, 11) };
                (at(o, 5), add(bin, 0.0))
            }
            Task::GraspRetry => (at(o, 5), at(o, 8)),
            Task::DrawerSequence => {
                let h = at(o, 5);
                (at(o, 8), [h[0], h[1] + o[14] / 2.0, 0.0])
            }
            Task::PegInsert => (g, g),
        };
        let lost = !holding && matches!(self.mode, Mode::Lift | Mode::Carry | Mode::Lower);
        if lost {
            return Some(Mode::Reopen);
        }
        match self.mode {
            Mode::HandleAbove => {
                let h = at(o, 5);
                (xy_err(g, h) < 0.006 && dz(h[2] + self.approach_z) < 0.015).then_some(Mode::HandleDown)
            }
            Mode::HandleDown => {
                let h = at(o, 5);
                (xy_err(g, h) < 0.008 && dz(h[2]) < 0.008).then_some(Mode::Grab)
            }
            Mode::Grab => Some(if self.opened { Mode::Push } else { Mode::Pull }),
            Mode::Pull => (o[14] >= self.open_to).then_some(Mode::LetGo),
            Mode::Push => (o[14] <= 0.003).then_some(Mode::LetGo),
            Mode::LetGo => {
                self.opened = true;
                Some(Mode::Retreat)
            }
            Mode::Above => (xy_err(g, block) < 0.006 && dz(block[2] + self.approach_z) < 0.015).then_some(Mode::Down),
            Mode::Down => (xy_err(g, block) < 0.006 && dz(block[2]) < 0.006).then_some(Mode::Close),
            Mode::Close => Some(Mode::Lift),
            Mode::Lift => (g[2] > self.carry_z - 0.01).then_some(Mode::Carry),
            Mode::Carry => (xy_err(g, place) < 0.01).then_some(Mode::Lower),
            Mode::Lower => (dz(0.06) < 0.01).then_some(Mode::Release),
            Mode::Release => Some(Mode::Retreat),
            Mode::Reopen => Some(Mode::Above),
            Mode::Retreat => match self.task {
                Task::DrawerSequence if g[2] > 0.09 => {
                    let pressed = o[15] > 0.5;
                    let placed_or_pressed = pressed || (o[14] >= DRAWER_OPEN && block_in_drawer(o));
                    Some(if !placed_or_pressed {
                        Mode::Above
                    } else if !pressed {
                        Mode::ButtonAbove
                    } else {
                        Mode::HandleAbove
                    })
                }
                _ => None,
            },
            Mode::ButtonAbove => {
                let b = at(o, 11);
                (xy_err(g, b) < 0.006 && dz(self.approach_z) < 0.015).then_some(Mode::ButtonDown)
            }
            Mode::ButtonDown => (o[15] > 0.5).then_some(Mode::ButtonUp),
            Mode::ButtonUp => (g[2] > 0.09).then_some(Mode::HandleAbove),
            Mode::PegAbove => {
                let t = self.peg_target();
                (xy_err(g, t) < 0.003 && dz(0.045) < 0.006).then_some(Mode::PegDown)
            }
            Mode::PegDown => {
                if o[8] > 0.5 {
                    self.search = (self.search + 1) % PATTERN.len();
                    Some(Mode::PegLift)
                } else {
                    (g[2] < -0.002).then_some(Mode::PegInsert)
                }
            }
            Mode::PegLift => (g[2] >= 0.04).then_some(Mode::PegAbove),
            Mode::PegInsert => None,
        }
    }

    fn peg_target(&self) -> Vec3 {
        let h = self.hole.unwrap_or([0.5, 0.5]);
        let off = PATTERN[self.search];
        [h[0] + off[0] * HOLE_TOLERANCE, h[1] + off[1] * HOLE_TOLERANCE, 0.045]
    }

    /// The velocity (in action units) that moves from `g` towards `t`.
    fn toward(&self, g: Vec3, t: Vec3) -> [f64; 3] {
        let v = |i: usize| ((t[i] - g[i]) * self.gain / VMAX).clamp(-1.0, 1.0);
        [v(0), v(1), v(2)]
    }

    fn command(&self, o: &[f64]) -> ([f64; 3], f64) {
        let g = [o[0], o[1], o[2]];
        let open = -1.0;
        let close = 1.0;
        let (block, place) = match self.task {
            Task::PickPlace => (at(o, 5), if o[14] > 0.5 { at(o, 8) } else { at(o, 11) }),
            Task::GraspRetry => (at(o, 5), at(o, 8)),
            Task::DrawerSequence => {
                let h = at(o, 5);
                (at(o, 8), [h[0], h[1] + o[14] / 2.0, 0.0])
            }
            Task::PegInsert => (g, g),
        };
        match self.mode {
            Mode::HandleAbove => (self.toward(g, add(at(o, 5), self.approach_z)), open),
            Mode::HandleDown => (self.toward(g, at(o, 5)), open),
            Mode::Pull => ([0.0, -0.6, 0.0], close),
            Mode::Push => ([0.0, 0.6, 0.0], close),
            Mode::LetGo | Mode::Release => ([0.0, 0.0, 0.0], open),
            Mode::Above => (self.toward(g, add(block, self.approach_z)), open),
            Mode::Down => (self.toward(g, block), open),
            Mode::Close | Mode::Grab => ([0.0, 0.0, 0.0], close),
            Mode::Lift => (self.toward(g, [g[0], g[1], self.carry_z]), close),
            Mode::Carry => (self.toward(g, [place[0], place[1], self.carry_z]), close),
            Mode::Lower => (self.toward(g, [place[0], place[1], 0.06]), close),
            Mode::Reopen => ([0.0, 0.0, 0.5], open),
            Mode::Retreat => (self.toward(g, [g[0], g[1], 0.2]), open),
            Mode::ButtonAbove => (self.toward(g, add(at(o, 11), self.approach_z)), open),
            Mode::ButtonDown => (self.toward(g, add(at(o, 11), 0.0)), open),
            Mode::ButtonUp => (self.toward(g, [g[0], g[1], 0.12]), open),
            Mode::PegAbove => (self.toward(g, self.peg_target()), close),
            Mode::PegDown => {
                let v = self.toward(g, self.peg_target());
                ([v[0], v[1], -0.5], close)
            }
            Mode::PegLift => {
                let v = self.toward(g, self.peg_target());
                ([v[0], v[1], 0.5], close)
            }
            Mode::PegInsert => ([0.0, 0.0, -1.0], close),
        }
    }
}

/// Whether the observation shows the block inside the drawer's open part (drawer-sequence).
fn block_in_drawer(o: &[f64]) -> bool {
    let h = at(o, 5);
    let b = at(o, 8);
    (b[0] - h[0]).abs() < 0.05 && b[1] > h[1] && b[1] < h[1] + o[14] && b[2] < BLOCK_Z + 0.01
}

impl Policy for Expert {
    fn name(&self) -> &str {
        "expert"
    }

    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.mode = Self::first_mode(self.task);
        self.gain = self.rng.random_range(0.5..0.8);
        self.carry_z = self.rng.random_range(0.11..0.16);
        self.approach_z = self.rng.random_range(0.05..0.08);
        self.open_to = self.rng.random_range(0.16..0.19);
        self.opened = false;
        self.hole = None;
        self.search = 0;
    }

    fn act(&mut self, observation: &Observation) -> Result<Vec<f64>, PolicyError> {
        let o = &observation.features;
        if o.len() != self.task.observation_dim() {
            return Err(PolicyError::new(format!(
                "the {} expert takes {} features, the observation has {}",
                self.task.name(),
                self.task.observation_dim(),
                o.len()
            )));
        }
        if self.task == Task::PegInsert {
            let est = [o[0] + o[5], o[1] + o[6]];
            self.hole = Some(match self.hole {
                None => est,
                Some(h) => [0.8 * h[0] + 0.2 * est[0], 0.8 * h[1] + 0.2 * est[1]],
            });
        }
        // A few mode changes may happen on one observation (e.g. Close -> Lift).
        for _ in 0..3 {
            match self.next_mode(o) {
                Some(m) => self.mode = m,
                None => break,
            }
            if matches!(self.mode, Mode::Close | Mode::Grab | Mode::Release | Mode::LetGo | Mode::Reopen) {
                break;
            }
        }
        let (v, grip) = self.command(o);
        let mut a = Vec::with_capacity(4);
        for x in v {
            let n: f64 = self.rng.sample(StandardNormal);
            a.push((x + ACTION_NOISE * n).clamp(-1.0, 1.0));
        }
        a.push(grip);
        Ok(a)
    }
}
