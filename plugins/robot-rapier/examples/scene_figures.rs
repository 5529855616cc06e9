//! Draws a side view (x-z plane) of each scene's geometry into `docs/figures/`: the arm's
//! skeleton (joint origins from the dynamics model), every collider's bounding box, the ball.
//! Run with `cargo run -p compliant-robot-rapier --example scene_figures` from the workspace
//! root.

use compliant_robot::{BackendContext, RobotBackend};
use compliant_robot_rapier::{
    ArmConfig, BoardMount, CatchBallConfig, RapierBackend, RapierPandaConfig, RapierSawyerConfig,
    SceneConfig, WhiteboardConfig,
};
use plotters::prelude::*;
use rapier3d_f64::prelude::*;

fn draw(b: &RapierBackend, title: &str, stem: &str, view: (f64, f64, f64, f64)) {
    // Equal scales on both axes.
    let (w, h) = (600u32, (600.0 * (view.3 - view.2) / (view.1 - view.0)) as u32);
    let svg = format!("{stem}.svg");
    draw_on(b, title, SVGBackend::new(&svg, (w, h)).into_drawing_area(), view);
    let png = format!("{stem}.png");
    draw_on(b, title, BitMapBackend::new(&png, (w, h)).into_drawing_area(), view);
    println!("wrote {svg} and {png}");
}

fn draw_on<DB: DrawingBackend>(
    b: &RapierBackend,
    title: &str,
    root: DrawingArea<DB, plotters::coord::Shift>,
    view: (f64, f64, f64, f64),
) where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).unwrap();
    let (x0, x1, z0, z1) = view;
    // No text (plotters needs a font file for text; this figure has none): a 0.1 m grid, the
    // heavier lines at 0.5 m. The title goes into docs/scenes.md.
    let _ = title;
    let mut chart = ChartBuilder::on(&root).margin(10).build_cartesian_2d(x0..x1, z0..z1).unwrap();
    let grid = |step: f64, color: RGBColor| {
        let mut lines = Vec::new();
        let mut x = (x0 / step).ceil() * step;
        while x <= x1 {
            lines.push(PathElement::new(vec![(x, z0), (x, z1)], color));
            x += step;
        }
        let mut z = (z0 / step).ceil() * step;
        while z <= z1 {
            lines.push(PathElement::new(vec![(x0, z), (x1, z)], color));
            z += step;
        }
        lines
    };
    chart.draw_series(grid(0.1, RGBColor(235, 235, 235))).unwrap();
    chart.draw_series(grid(0.5, RGBColor(190, 190, 190))).unwrap();
    let w = b.world();
    for (_, c) in w.colliders.iter() {
        let aabb = c.compute_aabb();
        let (lo, hi) = (aabb.mins, aabb.maxs);
        if hi.x - lo.x > 2.0 {
            // The floor.
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, lo.z), (x1, hi.z)],
                    RGBColor(200, 200, 200).filled(),
                )))
                .unwrap();
            continue;
        }
        let color = match c.collision_groups().memberships {
            g if g == Group::GROUP_2 => RED,
            g if g == Group::GROUP_3 => BLUE,
            _ => RGBColor(120, 120, 120),
        };
        if let Some(ball) = c.shape().as_ball() {
            let p = c.position().translation;
            let r = ball.radius;
            let pts: Vec<(f64, f64)> = (0..=48)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 48.0;
                    (p.x + r * a.cos(), p.z + r * a.sin())
                })
                .collect();
            chart
                .draw_series(std::iter::once(PathElement::new(pts, color.stroke_width(2))))
                .unwrap();
        } else {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(lo.x, lo.z), (hi.x, hi.z)],
                    color.stroke_width(1),
                )))
                .unwrap();
        }
    }
    let data = b.dynamics().data();
    let pts: Vec<(f64, f64)> =
        data.body_placements.iter().map(|x| (x.translation.x, x.translation.z)).collect();
    chart.draw_series(LineSeries::new(pts.clone(), BLACK.stroke_width(3))).unwrap();
    chart.draw_series(pts.iter().map(|p| Circle::new(*p, 3, BLACK.filled()))).unwrap();
    let tool = b.state().tool_position;
    chart.draw_series(std::iter::once(Circle::new((tool.x, tool.z), 4, GREEN.filled()))).unwrap();
    root.present().unwrap();
}

/// One gravity-compensated step, so that rapier has moved every collider to its body.
fn settle(mut b: RapierBackend) -> RapierBackend {
    let g = b.model().gravity().clone();
    b.step(&g).unwrap();
    b
}

fn main() {
    std::fs::create_dir_all("docs/figures").unwrap();
    let ctx = BackendContext::default();
    let catch = RapierPandaConfig(ArmConfig {
        scene: SceneConfig::CatchBall(CatchBallConfig::default()),
        ..ArmConfig::default()
    })
    .build_backend(&ctx)
    .map(settle)
    .unwrap();
    draw(
        &catch,
        "catch_ball: Panda, cup, ball at 1.6 m (side view)",
        "docs/figures/scene_catch_ball",
        (-1.2, 0.4, -0.05, 1.75),
    );
    let line = RapierSawyerConfig(ArmConfig {
        scene: SceneConfig::Whiteboard(Box::default()),
        ..ArmConfig::default()
    })
    .build_backend(&ctx)
    .map(settle)
    .unwrap();
    draw(
        &line,
        "whiteboard (draw_line): Sawyer, pen, board in x-y plane",
        "docs/figures/scene_whiteboard_line",
        (-0.3, 1.1, -0.05, 1.0),
    );
    let write = RapierSawyerConfig(ArmConfig {
        scene: SceneConfig::Whiteboard(Box::new(WhiteboardConfig {
            center: [0.75, 0.0, 0.35],
            normal: [-1.0, 0.0, 0.0],
            size: [0.5, 0.5],
            mount: BoardMount::Compliant {
                normal_stiffness: 2000.0,
                normal_damping: 50.0,
                torsion_stiffness: 50.0,
                torsion_damping: 1.0,
                torsion_axis: [0.0, 1.0, 0.0],
                board_mass: 2.0,
            },
            ..WhiteboardConfig::default()
        })),
        ..ArmConfig::default()
    })
    .build_backend(&ctx)
    .map(settle)
    .unwrap();
    draw(
        &write,
        "whiteboard (write): vertical compliant board",
        "docs/figures/scene_whiteboard_write",
        (-0.3, 1.1, -0.05, 1.0),
    );
}
