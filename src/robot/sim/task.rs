//! The four tasks: their layouts, observations, phases, success tests and ground-truth
//! phase automata.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::world::{dist2, in_square, Block, BlockState, Colour, Drawer, Vec3, World, BIN_HALF, BLOCK_Z};
use crate::automata::{Dfa, DfaBuilder};

/// A built-in task.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Task {
    /// Pick a red or blue block and put it in the bin of its colour (two branches that rejoin).
    PickPlace,
    /// Pick a block and put it on a goal; the grasp slips with probability
    /// [`SLIP_PROBABILITY`] during the lift, and the expert re-approaches (a loop).
    GraspRetry,
    /// Five stages in the manner of CALVIN: open the drawer, pick the block, place it in the
    /// drawer, press the button, close the drawer.
    DrawerSequence,
    /// Insert a held peg into a hole whose observed position is off by a calibration error:
    /// descend, and on contact lift, shift to the next point of a search pattern and retry.
    PegInsert,
}

/// The probability that a grasp slips during the lift in [`Task::GraspRetry`].
pub const SLIP_PROBABILITY: f64 = 0.3;
/// The largest calibration error of the observed hole position in [`Task::PegInsert`].
pub const HOLE_BIAS: f64 = 0.012;
/// The gripper counts as being at a block (phase `grasp`) within this xy distance.
pub const NEAR: f64 = 0.02;
/// Grasp-retry: a grasp lifted this high no longer slips (every slip height is below it).
pub const SECURE_Z: f64 = 0.09;
/// The height above the table the gripper must reach after placing for the episode to succeed.
pub const RETREAT_Z: f64 = 0.12;
/// The drawer counts as opened when pulled out at least this far.
pub const DRAWER_OPEN: f64 = 0.15;
/// The drawer counts as closed when out at most this far.
pub const DRAWER_CLOSED: f64 = 0.01;
/// The peg is inserted (success) when its tip is this deep.
pub const INSERT_DEPTH: f64 = 0.03;
/// The height below which the peg task's phase is `descend`.
pub const DESCEND_Z: f64 = 0.03;

impl Task {
    /// Every task, in a fixed order.
    pub const ALL: [Task; 4] = [Task::PickPlace, Task::GraspRetry, Task::DrawerSequence, Task::PegInsert];

    /// The task's name (as the CLI spells it).
    pub fn name(self) -> &'static str {
        match self {
            Task::PickPlace => "pick-place",
            Task::GraspRetry => "grasp-retry",
            Task::DrawerSequence => "drawer-sequence",
            Task::PegInsert => "peg-insert",
        }
    }

    /// The task called `name`, if any.
    pub fn from_name(name: &str) -> Option<Task> {
        Task::ALL.into_iter().find(|t| t.name() == name)
    }

    /// One sentence on what the task is.
    pub fn description(self) -> &'static str {
        match self {
            Task::PickPlace => "pick the block and put it in the bin of its colour (red or blue: a branch)",
            Task::GraspRetry => {
                "pick the block and put it on the goal; the grasp slips with probability 0.3 (retry loop)"
            }
            Task::DrawerSequence => {
                "open the drawer, pick the block, place it in the drawer, press the button, close the drawer"
            }
            Task::PegInsert => "insert the held peg into a hole seen with a calibration error (search and retry)",
        }
    }

    /// The names of the ground-truth phases.
    pub fn phases(self) -> &'static [&'static str] {
        match self {
            Task::PickPlace => &["reach", "grasp", "carry-red", "carry-blue", "retreat"],
            Task::GraspRetry => &["reach", "grasp", "lift", "carry", "retreat"],
            Task::DrawerSequence => &["open-drawer", "pick", "place", "press-button", "close-drawer"],
            Task::PegInsert => &["approach", "descend", "search", "insert"],
        }
    }

    /// The phase transitions the task allows (besides staying in a phase), as index pairs.
    fn phase_edges(self) -> &'static [(usize, usize)] {
        match self {
            // reach <-> grasp; grasp -> carry-red | carry-blue -> retreat
            Task::PickPlace => &[(0, 1), (1, 0), (1, 2), (1, 3), (2, 4), (3, 4)],
            // reach <-> grasp -> lift -> carry -> retreat; a slip in the lift: back to reach or grasp
            Task::GraspRetry => &[(0, 1), (1, 0), (1, 2), (2, 0), (2, 1), (2, 3), (3, 4)],
            Task::DrawerSequence => &[(0, 1), (1, 2), (2, 3), (3, 4)],
            // approach -> descend -> insert; descend -> search -> descend (retry)
            Task::PegInsert => &[(0, 1), (1, 2), (2, 1), (1, 3)],
        }
    }

    /// The phase the final steps of a successful episode are in.
    pub fn final_phase(self) -> usize {
        self.phases().len() - 1
    }

    /// The length of the observation vector.
    pub fn observation_dim(self) -> usize {
        COMMON
            + match self {
                Task::PickPlace => 3 + 2 + 3 + 3,
                Task::GraspRetry => 3 + 3,
                Task::DrawerSequence => 3 + 1 + 3 + 3 + 1,
                Task::PegInsert => 3 + 1,
            }
    }

    /// The length of an action: `[vx, vy, vz, grip]`.
    pub fn action_dim(self) -> usize {
        4
    }

    /// The step limit of an episode.
    pub fn max_steps(self) -> usize {
        match self {
            Task::PickPlace => 200,
            Task::GraspRetry => 400,
            Task::DrawerSequence => 500,
            Task::PegInsert => 400,
        }
    }

    /// The names of the observation's coordinates, in order.
    pub fn feature_names(self) -> Vec<String> {
        let mut v: Vec<String> = ["gripper.x", "gripper.y", "gripper.z", "gripper.closed", "gripper.holding"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut rel = |obj: &str| v.extend(["x", "y", "z"].iter().map(|a| format!("{obj}.d{a}")));
        match self {
            Task::PickPlace => {
                rel("block");
                rel("bin_red");
                rel("bin_blue");
                v.extend(["block.red".to_string(), "block.blue".to_string()]);
            }
            Task::GraspRetry => {
                rel("block");
                rel("goal");
            }
            Task::DrawerSequence => {
                rel("handle");
                rel("block");
                rel("button");
                v.extend(["drawer.opening".to_string(), "button.pressed".to_string()]);
            }
            Task::PegInsert => {
                rel("hole");
                v.push("peg.contact".to_string());
            }
        }
        v
    }

    /// The ground-truth phase automaton: a DFA over the phase names whose words are the phase
    /// sequences of successful episodes, one letter per step (the phase the step is taken in).
    /// State `start` is before the first step; each other state is named by its phase, and
    /// reading a phase moves to that phase's state. The final phase's state accepts.
    pub fn automaton(self) -> Dfa<String> {
        let names = self.phases();
        let mut b = DfaBuilder::<String>::new();
        b.add_state("start");
        for n in names {
            b.add_state(n);
        }
        b.set_accepting(names[self.final_phase()], true);
        b.add_transition("start", names[0].to_string(), names[0]).expect("deterministic");
        for n in names {
            b.add_transition(n, n.to_string(), n).expect("deterministic");
        }
        for &(f, t) in self.phase_edges() {
            b.add_transition(names[f], names[t].to_string(), names[t]).expect("deterministic");
        }
        b.build("start").expect("the start state exists")
    }
}

/// Features every task starts with: gripper x, y, z, closed, holding.
pub const COMMON: usize = 5;

/// What a task remembers beyond the world: drawn at reset, or latched by events.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TaskState {
    /// The bins (pick-place: red, blue) or the goal (grasp-retry).
    pub bins: Vec<Vec3>,
    /// Grasp-retry: the height at which the current grasp slips (`None`: it holds).
    pub slip_at: Option<f64>,
    /// Grasp-retry: the current grasp has been lifted past every slip height.
    pub secure: bool,
    /// Drawer-sequence: the drawer has been opened (and let go).
    pub opened: bool,
    /// Peg-insert: the calibration error of the observed hole position.
    pub bias: [f64; 2],
    /// Peg-insert: the last attempt ended in contact, and the peg has not gone down again.
    pub searching: bool,
    /// Peg-insert: while searching, the peg has been lifted above [`DESCEND_Z`].
    pub lifted: bool,
    /// Retries so far.
    pub retries: usize,
    /// The episode failed for good (a block in the wrong bin).
    pub failed: bool,
}

fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..hi)
}

/// A fresh world and task state for `task`, every position drawn from `rng`.
pub fn layout(task: Task, rng: &mut ChaCha8Rng) -> (World, TaskState) {
    let mut st = TaskState::default();
    let start = [uniform(rng, 0.3, 0.7), uniform(rng, 0.3, 0.7), uniform(rng, 0.12, 0.2)];
    let mut w = World::new(start);
    // A block at least 0.1 from the gripper's start (so every episode begins with `reach`).
    let block_at = |rng: &mut ChaCha8Rng, colour| loop {
        let pos = [uniform(rng, 0.15, 0.85), uniform(rng, 0.15, 0.4), BLOCK_Z];
        if dist2(pos, start) >= 0.1 {
            break Block { pos, colour, state: BlockState::Table };
        }
    };
    match task {
        Task::PickPlace => {
            let colour = if rng.random_bool(0.5) { Colour::Red } else { Colour::Blue };
            w.block = Some(block_at(rng, colour));
            // Two bins at the back, in either order, at least 0.25 apart.
            let (a, b) = loop {
                let (a, b) = (uniform(rng, 0.12, 0.88), uniform(rng, 0.12, 0.88));
                if (a - b).abs() >= 0.25 {
                    break (a, b);
                }
            };
            st.bins = vec![[a, uniform(rng, 0.6, 0.85), 0.0], [b, uniform(rng, 0.6, 0.85), 0.0]];
        }
        Task::GraspRetry => {
            w.block = Some(block_at(rng, Colour::Red));
            st.bins = vec![[uniform(rng, 0.15, 0.85), uniform(rng, 0.6, 0.85), 0.0]];
        }
        Task::DrawerSequence => {
            w.drawer = Some(Drawer {
                x: uniform(rng, 0.2, 0.8),
                y_closed: uniform(rng, 0.75, 0.85),
                opening: 0.0,
                grabbed: false,
            });
            let block = block_at(rng, Colour::Blue);
            let button = loop {
                let p = [uniform(rng, 0.15, 0.85), uniform(rng, 0.15, 0.45), 0.0];
                if dist2(p, block.pos) >= 0.15 {
                    break p;
                }
            };
            w.block = Some(block);
            w.button = Some((button, false));
        }
        Task::PegInsert => {
            w.hole = Some([uniform(rng, 0.2, 0.8), uniform(rng, 0.2, 0.8), 0.0]);
            w.gripper.closed = true;
            st.bias = loop {
                let b = [uniform(rng, -HOLE_BIAS, HOLE_BIAS), uniform(rng, -HOLE_BIAS, HOLE_BIAS)];
                if b[0] * b[0] + b[1] * b[1] <= HOLE_BIAS * HOLE_BIAS {
                    break b;
                }
            };
        }
    }
    (w, st)
}

/// The block's bin in pick-place: index 0 (red) or 1 (blue).
fn bin_of(colour: Colour) -> usize {
    match colour {
        Colour::Red => 0,
        Colour::Blue => 1,
    }
}

/// Updates the task's memory after a world step (slips, latches, failures); `grasped` says
/// whether the gripper closed on the block in this step.
pub fn after_step(task: Task, w: &mut World, st: &mut TaskState, grasped: bool, rng: &mut ChaCha8Rng) {
    match task {
        Task::PickPlace => {
            let b = w.block.as_ref().expect("pick-place has a block");
            if b.state == BlockState::Table {
                let wrong = st.bins[1 - bin_of(b.colour)];
                if in_square(b.pos, wrong, BIN_HALF) {
                    st.failed = true;
                }
            }
        }
        Task::GraspRetry => {
            if grasped {
                st.secure = false;
                st.slip_at = rng.random_bool(SLIP_PROBABILITY).then(|| uniform(rng, 0.05, 0.09));
            }
            let held = w.block.as_ref().is_some_and(|b| b.state == BlockState::Held);
            if held && !st.secure {
                let z = w.gripper.pos[2];
                if st.slip_at.is_some_and(|h| z >= h) {
                    w.slip(rng);
                    st.slip_at = None;
                    st.retries += 1;
                } else if z >= SECURE_Z {
                    st.secure = true;
                }
            }
        }
        Task::DrawerSequence => {
            let d = w.drawer.as_ref().expect("drawer-sequence has a drawer");
            if d.opening >= DRAWER_OPEN && !d.grabbed {
                st.opened = true;
            }
        }
        Task::PegInsert => {
            let z = w.gripper.pos[2];
            if w.contact && !st.searching {
                st.searching = true;
                st.lifted = false;
                st.retries += 1;
            } else if st.searching && z >= DESCEND_Z {
                st.lifted = true;
            } else if st.searching && st.lifted && z < DESCEND_Z {
                st.searching = false;
            }
        }
    }
}

/// The ground-truth phase of the world.
pub fn phase(task: Task, w: &World, st: &TaskState) -> usize {
    let g = w.gripper.pos;
    let near_block = |b: &Block| dist2(b.pos, g) < NEAR;
    match task {
        Task::PickPlace => {
            let b = w.block.as_ref().expect("block");
            let bin = st.bins[bin_of(b.colour)];
            if b.state == BlockState::Table && in_square(b.pos, bin, BIN_HALF) {
                4
            } else if b.state == BlockState::Held {
                2 + bin_of(b.colour)
            } else if near_block(b) {
                1
            } else {
                0
            }
        }
        Task::GraspRetry => {
            let b = w.block.as_ref().expect("block");
            if b.state == BlockState::Table && in_square(b.pos, st.bins[0], BIN_HALF) {
                4
            } else if b.state == BlockState::Held {
                if st.secure {
                    3
                } else {
                    2
                }
            } else if near_block(b) {
                1
            } else {
                0
            }
        }
        Task::DrawerSequence => {
            let b = w.block.as_ref().expect("block");
            let pressed = w.button.is_some_and(|(_, p)| p);
            if !st.opened {
                0
            } else if b.state == BlockState::Held {
                2
            } else if !matches!(b.state, BlockState::InDrawer(_)) {
                1
            } else if !pressed {
                3
            } else {
                4
            }
        }
        Task::PegInsert => {
            if g[2] < 0.0 {
                3
            } else if st.searching {
                2
            } else if g[2] < DESCEND_Z {
                1
            } else {
                0
            }
        }
    }
}

/// Whether the task is achieved; `Some(false)` when it has failed for good.
pub fn outcome(task: Task, w: &World, st: &TaskState) -> Option<bool> {
    if st.failed {
        return Some(false);
    }
    let g = w.gripper.pos;
    let done = match task {
        Task::PickPlace | Task::GraspRetry => phase(task, w, st) == 4 && !w.gripper.closed && g[2] >= RETREAT_Z,
        Task::DrawerSequence => {
            let d = w.drawer.as_ref().expect("drawer");
            phase(task, w, st) == 4 && d.opening <= DRAWER_CLOSED && !d.grabbed
        }
        Task::PegInsert => g[2] <= -INSERT_DEPTH,
    };
    done.then_some(true)
}

/// Writes the observation's noise-free values into `out` (cleared first); the caller adds
/// sensor noise to the continuous coordinates listed by [`noisy`].
pub fn observe(task: Task, w: &World, st: &TaskState, out: &mut Vec<f64>) {
    out.clear();
    let g = w.gripper.pos;
    out.extend_from_slice(&g);
    out.push(if w.gripper.closed { 1.0 } else { 0.0 });
    out.push(if w.holding() { 1.0 } else { 0.0 });
    let rel = |out: &mut Vec<f64>, p: Vec3| out.extend_from_slice(&[p[0] - g[0], p[1] - g[1], p[2] - g[2]]);
    match task {
        Task::PickPlace => {
            let b = w.block.as_ref().expect("block");
            rel(out, b.pos);
            rel(out, st.bins[0]);
            rel(out, st.bins[1]);
            out.extend_from_slice(&b.colour.one_hot());
        }
        Task::GraspRetry => {
            rel(out, w.block.as_ref().expect("block").pos);
            rel(out, st.bins[0]);
        }
        Task::DrawerSequence => {
            let d = w.drawer.as_ref().expect("drawer");
            rel(out, d.handle());
            rel(out, w.block.as_ref().expect("block").pos);
            let (bp, pressed) = w.button.expect("button");
            rel(out, bp);
            out.push(d.opening);
            out.push(if pressed { 1.0 } else { 0.0 });
        }
        Task::PegInsert => {
            let h = w.hole.expect("hole");
            rel(out, [h[0] + st.bias[0], h[1] + st.bias[1], h[2]]);
            out.push(if w.contact { 1.0 } else { 0.0 });
        }
    }
}

/// The coordinate ranges of the observation that are continuous measurements and get sensor
/// noise: the gripper position, the relative positions (and the drawer opening).
pub fn noisy(task: Task) -> &'static [std::ops::Range<usize>] {
    match task {
        Task::PickPlace => &[0..3, 5..14],
        Task::GraspRetry => &[0..3, 5..11],
        Task::DrawerSequence => &[0..3, 5..15],
        Task::PegInsert => &[0..3, 5..8],
    }
}
