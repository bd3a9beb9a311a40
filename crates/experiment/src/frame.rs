//! Top-down RGB frames of a world (for videos of environments): the four areas in the
//! replay page's colours, the lights, the objects, and the robots with their role colour
//! and heading. Pixels only: never does IO.

use plotters::prelude::*;
use sim::{Role, World};

/// Area fill colours, nest to source (as in the replay page).
const AREA_COLOURS: [RGBColor; 4] = [
    RGBColor(0xdc, 0xe8, 0xfb),
    RGBColor(0xfb, 0xf0, 0xd0),
    RGBColor(0xef, 0xe2, 0xd6),
    RGBColor(0xdc, 0xf2, 0xdc),
];

fn role_colour(role: Role) -> RGBColor {
    match role {
        Role::Generalist => RGBColor(0x00, 0x72, 0xb2),
        Role::Dropper => RGBColor(0xd5, 0x5e, 0x00),
        Role::Collector => RGBColor(0x00, 0x9e, 0x73),
    }
}

/// Height in pixels of a frame `width` pixels wide (the arena's aspect ratio, at least 1).
pub fn frame_height(world: &World, width: u32) -> u32 {
    let a = &world.config().arena();
    ((f64::from(width) * a.width / a.length).round() as u32).max(1)
}

/// The world seen from above as `height × width × 3` bytes (RGB, row-major, +x to the
/// right, +y up), `width` pixels wide (at least 1) and [`frame_height`] high.
pub fn rgb(world: &World, width: u32) -> Vec<u8> {
    let width = width.max(1);
    let height = frame_height(world, width);
    let mut buf = vec![0u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        // Drawing into a buffer of the right size cannot fail; a failure leaves a partial
        // frame rather than an error in the middle of an episode.
        let _ = draw(&root, world, width, height);
        let _ = root.present();
    }
    buf
}

fn draw(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    world: &World,
    width: u32,
    height: u32,
) -> Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>> {
    let a = &world.config().arena();
    let scale = f64::from(width) / a.length;
    let px = |x: f64, y: f64| -> (i32, i32) {
        (
            (x * scale).round() as i32,
            (f64::from(height) - y * scale).round() as i32,
        )
    };
    let r_px = |r: f64| ((r * scale).round() as i32).max(1);
    let borders = [0.0, a.nest_end, a.cache_end, a.slope_end, a.length];
    for (k, colour) in AREA_COLOURS.iter().enumerate() {
        let (x0, _) = px(borders[k], 0.0);
        let (x1, _) = px(borders[k + 1], 0.0);
        root.draw(&Rectangle::new(
            [(x0, 0), (x1, height as i32)],
            colour.filled(),
        ))?;
    }
    let light = RGBColor(0xff, 0xd4, 0x00);
    for l in &a.lights {
        root.draw(&Circle::new(px(l[0], l[1]), r_px(0.06), light.filled()))?;
    }
    let carried = RGBColor(0x8b, 0x45, 0x13);
    let free = RGBColor(0xc4, 0x8a, 0x4a);
    for o in world.objects() {
        let c = if o.held_by.is_some() { carried } else { free };
        root.draw(&Circle::new(
            px(o.x, o.y),
            r_px(a.object_radius),
            c.filled(),
        ))?;
    }
    let radius = world.config().robot().radius;
    for r in world.robots() {
        let centre = px(r.x, r.y);
        root.draw(&Circle::new(
            centre,
            r_px(radius),
            role_colour(r.role).filled(),
        ))?;
        let (c, s) = r.heading_vector();
        let tip = px(r.x + c * radius, r.y + s * radius);
        root.draw(&PathElement::new(vec![centre, tip], WHITE.stroke_width(2)))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::WorldConfig;

    fn pixel(buf: &[u8], width: u32, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * width + x) * 3) as usize;
        [buf[i], buf[i + 1], buf[i + 2]]
    }

    #[test]
    fn a_frame_shows_the_areas_and_a_robot_in_its_role_colour() {
        let cfg = WorldConfig::spec_default();
        let mut w = World::new(cfg.clone(), 0);
        let pose = sim::Pose {
            x: 3.0,
            y: cfg.arena().width / 2.0,
            theta: std::f64::consts::FRAC_PI_2,
        };
        w.add_robot(pose, Role::Dropper).unwrap();
        let width = 300;
        let h = frame_height(&w, width);
        let buf = rgb(&w, width);
        assert_eq!(buf.len(), (width * h * 3) as usize);
        let scale = f64::from(width) / cfg.arena().length;
        let col = |x: f64| (x * scale) as u32;
        // Bottom row (y ≈ 0), inside each area, away from bodies.
        let nest = pixel(&buf, width, col(cfg.arena().nest_end / 2.0), h - 1);
        let source = pixel(&buf, width, col(cfg.arena().length - 0.1), h - 1);
        assert_eq!(nest, [0xdc, 0xe8, 0xfb]);
        assert_eq!(source, [0xdc, 0xf2, 0xdc]);
        // The robot body, below its centre (the heading line points up).
        let below = pixel(&buf, width, col(3.0), h / 2 + 3);
        // The dropper's colour: Okabe–Ito vermillion.
        let RGBColor(r, g, b) = role_colour(Role::Dropper);
        assert_eq!(below, [r, g, b]);
        assert_eq!(below, [0xd5, 0x5e, 0x00]);
    }
}
