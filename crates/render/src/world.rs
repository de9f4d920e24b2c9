//! Isometric pictures of a world snapshot: modules as shaded cubes (tinted by
//! their positive gradient level), extended arms as stubs, latches as dots,
//! objects as cubes coloured by value (green above 0.5, red below) with a ring
//! drawn over everything (so objects inside a membrane or in a wall stay
//! visible), and the floor of the bounds as a grid.

use crate::{font, RenderError};
use plotters::prelude::*;
use std::path::Path;
use telecube_world::trace::Snapshot;

/// Largest picture side in pixels (GIF frames cannot exceed 65535).
const MAX_PIXELS: u32 = 4096;

/// Pixel geometry of the isometric projection for one world size.
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// Half-width of a cube's top face, in pixels.
    a: f64,
    origin: (f64, f64),
    pub width: u32,
    pub height: u32,
}

impl View {
    /// A view that fits `size` into at most `max_width` pixels across.
    pub fn fit(size: [i32; 3], max_width: u32) -> View {
        let [sx, sy, sz] = size.map(|s| s.max(1) as f64);
        let max_width = max_width.clamp(200, MAX_PIXELS) as f64;
        // Cube size: fit the width, at most 40 px, and keep the height within bounds.
        let a = ((max_width - 40.0) / (sx + sy))
            .min(40.0)
            .min((MAX_PIXELS as f64 - 70.0) / ((sx + sy) * 0.5 + sz * 1.15))
            .max(0.05);
        let width = (((sx + sy) * a + 40.0) as u32).min(MAX_PIXELS);
        let height = (((sx + sy) * a * 0.5 + sz * a * 1.15 + 70.0) as u32).min(MAX_PIXELS);
        View { a, origin: (20.0 + sy * a, 50.0 + sz * a * 1.15), width, height }
    }

    /// Screen point of the lattice point (x, y, z) (cell corners are integers).
    fn at(&self, x: f64, y: f64, z: f64) -> (i32, i32) {
        let px = self.origin.0 + (x - y) * self.a;
        let py = self.origin.1 + (x + y) * self.a * 0.5 - z * self.a * 1.15;
        (px as i32, py as i32)
    }
}

fn shade(c: RGBColor, f: f64) -> RGBColor {
    let s = |v: u8| (v as f64 * f).clamp(0.0, 255.0) as u8;
    RGBColor(s(c.0), s(c.1), s(c.2))
}

fn mix(a: RGBColor, b: RGBColor, t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let m = |x: u8, y: u8| (x as f64 * (1.0 - t) + y as f64 * t) as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

type Area<'a, DB> = DrawingArea<DB, plotters::coord::Shift>;

fn draw_cube<DB: DrawingBackend>(
    area: &Area<'_, DB>,
    v: &View,
    c: [i32; 3],
    color: RGBColor,
    inset: f64,
) -> Result<(), RenderError> {
    let (x0, y0, z0) = (c[0] as f64 + inset, c[1] as f64 + inset, c[2] as f64 + inset);
    let (x1, y1, z1) = (c[0] as f64 + 1.0 - inset, c[1] as f64 + 1.0 - inset, c[2] as f64 + 1.0 - inset);
    let faces = [
        // top (+Z)
        (vec![v.at(x0, y0, z1), v.at(x1, y0, z1), v.at(x1, y1, z1), v.at(x0, y1, z1)], 1.15),
        // +X face
        (vec![v.at(x1, y0, z0), v.at(x1, y1, z0), v.at(x1, y1, z1), v.at(x1, y0, z1)], 0.85),
        // +Y face
        (vec![v.at(x0, y1, z0), v.at(x1, y1, z0), v.at(x1, y1, z1), v.at(x0, y1, z1)], 0.65),
    ];
    for (pts, f) in faces {
        area.draw(&Polygon::new(pts.clone(), shade(color, f).filled())).map_err(RenderError::draw)?;
        let mut outline = pts;
        outline.push(outline[0]);
        area.draw(&PathElement::new(outline, shade(color, 0.45))).map_err(RenderError::draw)?;
    }
    Ok(())
}

/// Draws one snapshot into `area`, with `title` above it.
pub fn draw<DB: DrawingBackend>(
    area: &Area<'_, DB>,
    snap: &Snapshot,
    title: &str,
) -> Result<(), RenderError> {
    let (w, _) = area.dim_in_pixel();
    let v = View::fit(snap.size, w);
    area.fill(&WHITE).map_err(RenderError::draw)?;
    let [sx, sy, _] = snap.size;
    // Floor grid.
    for x in 0..=sx {
        let line = vec![v.at(x as f64, 0.0, 0.0), v.at(x as f64, sy as f64, 0.0)];
        area.draw(&PathElement::new(line, RGBColor(215, 215, 215))).map_err(RenderError::draw)?;
    }
    for y in 0..=sy {
        let line = vec![v.at(0.0, y as f64, 0.0), v.at(sx as f64, y as f64, 0.0)];
        area.draw(&PathElement::new(line, RGBColor(215, 215, 215))).map_err(RenderError::draw)?;
    }
    // Bodies in painter's order: far (small x + y + z) first.
    enum Body<'a> {
        Wall,
        Module(&'a telecube_world::trace::ModuleSnapshot),
        Object(f64),
    }
    let mut bodies: Vec<([i32; 3], Body)> = Vec::new();
    bodies.extend(snap.walls.iter().map(|c| (*c, Body::Wall)));
    bodies.extend(snap.modules.iter().map(|m| (m.cell, Body::Module(m))));
    bodies.extend(snap.objects.iter().filter(|o| !o.embedded).map(|o| (o.cell, Body::Object(o.value))));
    bodies.sort_by_key(|(c, _)| (c[0] as i64 + c[1] as i64 + c[2] as i64, c[2]));
    let module_color = RGBColor(70, 120, 190);
    for (c, body) in &bodies {
        match body {
            Body::Wall => draw_cube(area, &v, *c, RGBColor(160, 160, 160), 0.0)?,
            Body::Object(value) => {
                let color = if *value > 0.5 { RGBColor(60, 170, 80) } else { RGBColor(210, 60, 50) };
                draw_cube(area, &v, *c, color, 0.12)?;
            }
            Body::Module(m) => {
                let color = mix(module_color, RGBColor(250, 190, 40), m.gradient[0]);
                draw_cube(area, &v, *c, color, 0.04)?;
                let centre = [c[0] as f64 + 0.5, c[1] as f64 + 0.5, c[2] as f64 + 0.5];
                for d in 0..6 {
                    let o = telecube_program::Dir::from_index(d).expect("six faces").offset();
                    let face = |k: f64| {
                        v.at(
                            centre[0] + o[0] as f64 * k,
                            centre[1] + o[1] as f64 * k,
                            centre[2] + o[2] as f64 * k,
                        )
                    };
                    if m.arms & (1 << d) != 0 {
                        let style = ShapeStyle::from(&BLACK).stroke_width(2);
                        area.draw(&PathElement::new(vec![face(0.5), face(0.85)], style))
                            .map_err(RenderError::draw)?;
                    }
                    if m.latches & (1 << d) != 0 {
                        area.draw(&Circle::new(face(0.5), 2, BLACK.filled())).map_err(RenderError::draw)?;
                    }
                }
            }
        }
    }
    // Every object also gets a ring drawn over everything, so one inside the
    // membrane or in a wall stays visible.
    for o in &snap.objects {
        let color = if o.value > 0.5 { RGBColor(40, 150, 60) } else { RGBColor(210, 60, 50) };
        let p = v.at(o.cell[0] as f64 + 0.5, o.cell[1] as f64 + 0.5, o.cell[2] as f64 + 0.5);
        let r = (v.a * 0.6) as i32;
        area.draw(&Circle::new(p, r, ShapeStyle::from(&color).stroke_width(3))).map_err(RenderError::draw)?;
        area.draw(&Circle::new(p, r / 3, color.filled())).map_err(RenderError::draw)?;
    }
    area.draw(&Text::new(title.to_string(), (12, 10), font(18))).map_err(RenderError::draw)?;
    Ok(())
}

/// A caption: tick, cost when known, module count.
pub fn caption(snap: &Snapshot, label: &str) -> String {
    let cost = snap.cost.map(|c| format!("  cost {c:.2}")).unwrap_or_default();
    format!("{label}tick {}{cost}  ({} modules)", snap.tick, snap.modules.len())
}

/// Writes one snapshot as a PNG.
pub fn png(path: &Path, snap: &Snapshot, label: &str, width: u32) -> Result<(), RenderError> {
    let v = View::fit(snap.size, width);
    let root = BitMapBackend::new(path, (v.width, v.height)).into_drawing_area();
    draw(&root, snap, &caption(snap, label))?;
    root.present().map_err(RenderError::draw)
}

/// Writes snapshots as an animated GIF, `delay_ms` per frame.
pub fn gif(
    path: &Path,
    snaps: &[Snapshot],
    label: &str,
    width: u32,
    delay_ms: u32,
) -> Result<(), RenderError> {
    let Some(first) = snaps.first() else { return Err(RenderError::Empty) };
    let v = View::fit(first.size, width);
    let root = BitMapBackend::gif(path, (v.width, v.height), delay_ms)
        .map_err(RenderError::draw)?
        .into_drawing_area();
    for snap in snaps {
        draw(&root, snap, &caption(snap, label))?;
        root.present().map_err(RenderError::draw)?;
    }
    Ok(())
}
