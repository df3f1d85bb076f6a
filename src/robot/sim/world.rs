//! The physics of the simulated table: a point gripper, blocks, bins, a drawer, a button and a
//! hole, with contact and grasp decided by distance thresholds.
//!
//! Coordinates are metres on a 1 m × 1 m table (x, y in [0, 1], z up, the table top at z = 0).
//! One step moves the gripper by at most [`VMAX`] per axis.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The largest gripper displacement per step and axis (an action coordinate of ±1).
pub const VMAX: f64 = 0.04;
/// A block's half height: a block resting on the table has its centre at this z.
pub const BLOCK_Z: f64 = 0.02;
/// The gripper closes on a block whose centre is at most this far away (3-D distance).
pub const GRASP_RADIUS: f64 = 0.02;
/// Half the side of a (square) bin or goal region.
pub const BIN_HALF: f64 = 0.06;
/// The highest point the gripper can reach.
pub const Z_MAX: f64 = 0.3;
/// How far the drawer can be pulled out.
pub const DRAWER_MAX: f64 = 0.2;
/// Half the width (x) of the drawer.
pub const DRAWER_HALF_WIDTH: f64 = 0.06;
/// The height of the drawer handle.
pub const HANDLE_Z: f64 = 0.04;
/// The gripper presses the button when its xy is this close and it is low enough.
pub const BUTTON_RADIUS: f64 = 0.025;
/// A peg whose tip is within this xy distance of the hole's centre goes in.
pub const HOLE_TOLERANCE: f64 = 0.008;
/// How deep the hole is.
pub const HOLE_DEPTH: f64 = 0.04;

/// The two block colours.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Colour {
    /// Red (its bin is the red bin).
    Red,
    /// Blue.
    Blue,
}

impl Colour {
    /// One-hot code `[red, blue]`.
    pub fn one_hot(self) -> [f64; 2] {
        match self {
            Colour::Red => [1.0, 0.0],
            Colour::Blue => [0.0, 1.0],
        }
    }
}

/// A point in space.
pub type Vec3 = [f64; 3];

/// Euclidean distance in 3-D.
pub fn dist3(a: Vec3, b: Vec3) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Euclidean distance in the table plane.
pub fn dist2(a: Vec3, b: Vec3) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Whether `p` lies in the square region of half side `half` centred at `c` (xy only).
pub fn in_square(p: Vec3, c: Vec3, half: f64) -> bool {
    (p[0] - c[0]).abs() <= half && (p[1] - c[1]).abs() <= half
}

/// What holds a block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BlockState {
    /// Resting on the table (or on a bin or goal, which are flat).
    Table,
    /// In the gripper.
    Held,
    /// Inside the drawer, at this y offset behind the handle.
    InDrawer(f64),
}

/// A rigid block.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    /// Centre.
    pub pos: Vec3,
    /// Colour.
    pub colour: Colour,
    /// What holds it.
    pub state: BlockState,
}

/// A drawer that opens towards −y: its handle sits at `(x, y_closed − opening, HANDLE_Z)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Drawer {
    /// Handle x.
    pub x: f64,
    /// Handle y when closed.
    pub y_closed: f64,
    /// How far it is pulled out, in [0, DRAWER_MAX].
    pub opening: f64,
    /// Whether the gripper holds the handle.
    pub grabbed: bool,
}

impl Drawer {
    /// The handle's position.
    pub fn handle(&self) -> Vec3 {
        [self.x, self.y_closed - self.opening, HANDLE_Z]
    }

    /// Whether `p` (xy) is over the open part of the drawer, with a margin for the block.
    pub fn over_open_part(&self, p: Vec3) -> bool {
        (p[0] - self.x).abs() <= DRAWER_HALF_WIDTH - 0.01
            && p[1] >= self.y_closed - self.opening + 0.02
            && p[1] <= self.y_closed - 0.02
    }
}

/// The gripper.
#[derive(Clone, Debug, PartialEq)]
pub struct Gripper {
    /// Position (for the peg task, the peg's tip).
    pub pos: Vec3,
    /// Whether the fingers are closed.
    pub closed: bool,
}

/// Events of one step that tasks react to.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Events {
    /// The gripper closed on the block this step.
    pub grasped: bool,
    /// The gripper opened and let the block go this step.
    pub released: bool,
}

/// The state of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// The gripper.
    pub gripper: Gripper,
    /// The block (every task but the peg task has one).
    pub block: Option<Block>,
    /// The drawer, when the task has one.
    pub drawer: Option<Drawer>,
    /// The button's position and whether it has been pressed.
    pub button: Option<(Vec3, bool)>,
    /// The hole's centre (top), when the task has one; the gripper then carries a peg.
    pub hole: Option<Vec3>,
    /// Whether the peg is pressing on the surface beside the hole.
    pub contact: bool,
}

impl World {
    /// A world with only a gripper, at `pos`, open.
    pub fn new(pos: Vec3) -> Self {
        Self {
            gripper: Gripper { pos, closed: false },
            block: None,
            drawer: None,
            button: None,
            hole: None,
            contact: false,
        }
    }

    /// Whether the gripper holds the block (or the drawer handle, or the peg).
    pub fn holding(&self) -> bool {
        self.hole.is_some()
            || self.block.as_ref().is_some_and(|b| b.state == BlockState::Held)
            || self.drawer.as_ref().is_some_and(|d| d.grabbed)
    }

    /// Advances one step under the (already checked, finite) action `[vx, vy, vz, grip]`, each
    /// clipped to [−1, 1]; `grip > 0` closes the fingers.
    pub fn step(&mut self, action: &[f64]) -> Events {
        let mut ev = Events::default();
        let clip = |v: f64| v.clamp(-1.0, 1.0) * VMAX;
        let old = self.gripper.pos;
        let mut p = [old[0] + clip(action[0]), old[1] + clip(action[1]), old[2] + clip(action[2])];
        p[0] = p[0].clamp(0.0, 1.0);
        p[1] = p[1].clamp(0.0, 1.0);
        let held_block = self.block.as_ref().is_some_and(|b| b.state == BlockState::Held);
        let floor = if held_block { BLOCK_Z } else { 0.0 };
        p[2] = p[2].clamp(floor, Z_MAX);
        if let Some(h) = self.hole {
            // The peg: it enters the hole only when aligned, then cannot move sideways, and
            // friction in the hole halves its speed.
            let inside = old[2] < 0.0;
            let sink = |z: f64| (old[2] + clip(action[2]).max(-0.5 * VMAX)).max(z);
            if inside {
                p[0] = old[0];
                p[1] = old[1];
                p[2] = sink(h[2] - HOLE_DEPTH).min(Z_MAX);
            } else if dist2(p, h) <= HOLE_TOLERANCE {
                p[2] = sink(h[2] - HOLE_DEPTH).min(Z_MAX);
            }
            self.contact = p[2] <= 0.002 && dist2(p, h) > HOLE_TOLERANCE && !inside;
            if self.contact {
                p[2] = 0.002;
            }
        }
        // The drawer handle constrains the gripper to the drawer's axis while it is held.
        if let Some(d) = self.drawer.as_mut() {
            if d.grabbed {
                d.opening = (d.y_closed - p[1]).clamp(0.0, DRAWER_MAX);
                let h = d.handle();
                p = [h[0], h[1], h[2]];
            }
        }
        self.gripper.pos = p;
        let close = action[3] > 0.0;
        if close && !self.gripper.closed {
            self.gripper.closed = true;
            if let Some(b) = self.block.as_mut() {
                if b.state != BlockState::Held && dist3(b.pos, p) <= GRASP_RADIUS {
                    b.state = BlockState::Held;
                    ev.grasped = true;
                }
            }
            if let Some(d) = self.drawer.as_mut() {
                if !ev.grasped && dist3(d.handle(), p) <= GRASP_RADIUS {
                    d.grabbed = true;
                }
            }
        } else if !close && self.gripper.closed {
            self.gripper.closed = false;
            if let Some(d) = self.drawer.as_mut() {
                d.grabbed = false;
            }
            if let Some(b) = self.block.as_mut() {
                if b.state == BlockState::Held {
                    ev.released = true;
                    b.state = BlockState::Table;
                    b.pos[2] = BLOCK_Z;
                    if let Some(d) = self.drawer.as_ref() {
                        if d.over_open_part(b.pos) {
                            b.state = BlockState::InDrawer(b.pos[1] - d.handle()[1]);
                        }
                    }
                }
            }
        }
        if let Some(b) = self.block.as_mut() {
            match b.state {
                BlockState::Held => b.pos = self.gripper.pos,
                BlockState::InDrawer(off) => {
                    let d = self.drawer.as_ref().expect("a block in a drawer needs the drawer");
                    b.pos[1] = d.handle()[1] + off;
                }
                BlockState::Table => {}
            }
        }
        if let Some((bp, pressed)) = self.button.as_mut() {
            if dist2(*bp, self.gripper.pos) <= BUTTON_RADIUS && self.gripper.pos[2] <= 0.03 {
                *pressed = true;
            }
        }
        ev
    }

    /// Drops a held block where it is (a slip): it falls to the table, displaced a little.
    pub fn slip(&mut self, rng: &mut ChaCha8Rng) {
        if let Some(b) = self.block.as_mut() {
            if b.state == BlockState::Held {
                b.state = BlockState::Table;
                b.pos[0] = (b.pos[0] + rng.random_range(-0.02..0.02)).clamp(0.05, 0.95);
                b.pos[1] = (b.pos[1] + rng.random_range(-0.02..0.02)).clamp(0.05, 0.95);
                b.pos[2] = BLOCK_Z;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world_with_block() -> World {
        let mut w = World::new([0.5, 0.5, 0.1]);
        w.block = Some(Block { pos: [0.5, 0.5, BLOCK_Z], colour: Colour::Red, state: BlockState::Table });
        w
    }

    #[test]
    fn velocity_is_clipped_and_the_table_stops_the_gripper() {
        let mut w = World::new([0.5, 0.5, 0.1]);
        w.step(&[5.0, -5.0, -1.0, -1.0]);
        assert_eq!(w.gripper.pos, [0.5 + VMAX, 0.5 - VMAX, 0.1 - VMAX]);
        for _ in 0..10 {
            w.step(&[0.0, 0.0, -1.0, -1.0]);
        }
        assert_eq!(w.gripper.pos[2], 0.0);
    }

    #[test]
    fn a_block_is_grasped_only_within_the_radius_and_follows_the_gripper() {
        let mut w = world_with_block();
        w.gripper.pos = [0.5, 0.5, BLOCK_Z + GRASP_RADIUS + 0.001];
        let ev = w.step(&[0.0, 0.0, 0.0, 1.0]);
        assert!(!ev.grasped && w.gripper.closed && !w.holding());
        w.step(&[0.0, 0.0, 0.0, -1.0]);
        w.gripper.pos = [0.5, 0.5, BLOCK_Z + 0.01];
        assert!(w.step(&[0.0, 0.0, 0.0, 1.0]).grasped);
        w.step(&[1.0, 0.0, 1.0, 1.0]);
        assert_eq!(w.block.as_ref().unwrap().pos, w.gripper.pos);
        let ev = w.step(&[0.0, 0.0, 0.0, -1.0]);
        assert!(ev.released);
        assert_eq!(w.block.as_ref().unwrap().pos[2], BLOCK_Z);
    }

    #[test]
    fn the_drawer_follows_its_handle_and_keeps_a_block_placed_in_it() {
        let mut w = World::new([0.5, 0.7, HANDLE_Z]);
        w.drawer = Some(Drawer { x: 0.5, y_closed: 0.7, opening: 0.0, grabbed: false });
        w.step(&[0.0, 0.0, 0.0, 1.0]);
        assert!(w.drawer.as_ref().unwrap().grabbed);
        for _ in 0..4 {
            w.step(&[0.0, -1.0, 0.0, 1.0]);
        }
        assert!((w.drawer.as_ref().unwrap().opening - 4.0 * VMAX).abs() < 1e-12);
        w.step(&[0.0, 0.0, 0.0, -1.0]);
        w.block = Some(Block { pos: [0.5, 0.62, 0.05], colour: Colour::Blue, state: BlockState::Held });
        w.gripper.pos = [0.5, 0.62, 0.05];
        w.gripper.closed = true;
        w.step(&[0.0, 0.0, 0.0, -1.0]);
        let b = w.block.as_ref().unwrap();
        assert!(matches!(b.state, BlockState::InDrawer(_)), "{b:?}");
    }

    #[test]
    fn the_peg_enters_only_when_aligned() {
        let mut w = World::new([0.5 + 2.0 * HOLE_TOLERANCE, 0.5, 0.01]);
        w.hole = Some([0.5, 0.5, 0.0]);
        w.step(&[0.0, 0.0, -1.0, 1.0]);
        assert!(w.contact);
        assert_eq!(w.gripper.pos[2], 0.002);
        w.gripper.pos = [0.5 + 0.5 * HOLE_TOLERANCE, 0.5, 0.01];
        w.step(&[0.0, 0.0, -1.0, 1.0]);
        assert!(!w.contact && w.gripper.pos[2] < 0.0);
        w.step(&[1.0, 0.0, -1.0, 1.0]);
        assert_eq!(w.gripper.pos[0], 0.5 + 0.5 * HOLE_TOLERANCE, "no sideways motion inside the hole");
    }
}
