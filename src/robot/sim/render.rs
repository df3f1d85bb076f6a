//! A 32 × 32 top-down RGB picture of the table, for trying visuomotor encoders.
//!
//! One pixel is 1/32 m. Drawn in this order: the grey table, bins (red, blue) or the goal
//! (green), the drawer (brown, its open part lighter), the button (yellow, orange once pressed),
//! the hole (black), the block (its colour), and the gripper on top (white when open, dark grey
//! when closed).

use super::task::TaskState;
use super::world::{BlockState, Colour, Vec3, World, BIN_HALF, BUTTON_RADIUS, DRAWER_HALF_WIDTH};
use crate::robot::env::Image;

/// The picture's side in pixels.
pub const SIDE: usize = 32;

struct Canvas(Vec<u8>);

impl Canvas {
    fn rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, rgb: [u8; 3]) {
        let px = |v: f64| ((v * SIDE as f64).floor().max(0.0) as usize).min(SIDE - 1);
        for row in px(y0)..=px(y1) {
            for col in px(x0)..=px(x1) {
                let i = (row * SIDE + col) * 3;
                self.0[i..i + 3].copy_from_slice(&rgb);
            }
        }
    }

    fn square(&mut self, c: Vec3, half: f64, rgb: [u8; 3]) {
        self.rect(c[0] - half, c[1] - half, c[0] + half, c[1] + half, rgb);
    }
}

/// Renders the world (row 0 is y = 0).
pub fn render(w: &World, st: &TaskState) -> Image {
    let mut c = Canvas(vec![0; SIDE * SIDE * 3]);
    c.rect(0.0, 0.0, 1.0, 1.0, [190, 190, 190]);
    let bin_colours: &[[u8; 3]] =
        if st.bins.len() == 2 { &[[230, 150, 150], [150, 150, 230]] } else { &[[150, 220, 150]] };
    for (b, rgb) in st.bins.iter().zip(bin_colours) {
        c.square(*b, BIN_HALF, *rgb);
    }
    if let Some(d) = &w.drawer {
        c.rect(d.x - DRAWER_HALF_WIDTH, d.y_closed, d.x + DRAWER_HALF_WIDTH, d.y_closed + 0.12, [120, 80, 40]);
        if d.opening > 0.0 {
            c.rect(
                d.x - DRAWER_HALF_WIDTH,
                d.y_closed - d.opening,
                d.x + DRAWER_HALF_WIDTH,
                d.y_closed,
                [170, 120, 70],
            );
        }
        c.square(d.handle(), 0.01, [60, 40, 20]);
    }
    if let Some((p, pressed)) = w.button {
        c.square(p, BUTTON_RADIUS * 0.7, if pressed { [240, 140, 0] } else { [240, 220, 0] });
    }
    if let Some(h) = w.hole {
        c.square(h, 0.012, [0, 0, 0]);
    }
    if let Some(b) = &w.block {
        let visible = match b.state {
            BlockState::InDrawer(_) => w.drawer.as_ref().is_none_or(|d| b.pos[1] < d.y_closed),
            _ => true,
        };
        if visible {
            let rgb = match b.colour {
                Colour::Red => [210, 30, 30],
                Colour::Blue => [30, 30, 210],
            };
            c.square(b.pos, 0.02, rgb);
        }
    }
    let g = w.gripper.pos;
    c.square(g, 0.012, if w.gripper.closed { [60, 60, 60] } else { [255, 255, 255] });
    Image { width: SIDE, height: SIDE, rgb: c.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::env::Env;
    use crate::robot::sim::{SimEnv, Task};

    #[test]
    fn the_picture_shows_the_block_and_gripper_where_they_are() {
        let mut env = SimEnv::new(Task::PickPlace).with_render(true);
        let obs = env.reset(7);
        let img = obs.image.expect("rendered");
        assert_eq!((img.width, img.height, img.rgb.len()), (32, 32, 32 * 32 * 3));
        let w = env.world();
        let pixel = |p: Vec3| {
            let (col, row) = ((p[0] * 32.0) as usize, (p[1] * 32.0) as usize);
            let i = (row * 32 + col) * 3;
            [img.rgb[i], img.rgb[i + 1], img.rgb[i + 2]]
        };
        let b = w.block.as_ref().unwrap();
        let want = if b.colour == Colour::Red { [210, 30, 30] } else { [30, 30, 210] };
        assert_eq!(pixel(b.pos), want);
        assert_eq!(pixel(w.gripper.pos), [255, 255, 255]);
    }
}
