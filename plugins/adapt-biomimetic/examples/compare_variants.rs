//! Compares the three parametric update variants and the trajectory-level law on a 1-DOF
//! point mass in a known environment (eq 7), over two reproductions (the second starts from
//! the profiles learned in the first), and writes `docs/figures/adaptation_variants.svg`.
//!
//! Run: `cargo run -p compliant-adapt-biomimetic --example compare_variants [out.svg]`

use compliant_adapt::{LawContext, PerDof};
use compliant_adapt_biomimetic::{BiomimeticConfig, Form, Update};
use compliant_control::{ControlLoop, ControllerConfig, LoopParts};
use compliant_core::ControlSpace;
use compliant_robot::RobotBackend;
use compliant_testkit::mock::{ConstantProfile, MockBasis, MockRobot, MockTrajectory};
use nalgebra::DVector;
use plotters::prelude::*;

const SECONDS: f64 = 4.0;
const DT: f64 = 1e-3;

/// A plot panel: label, the series it shows, y range.
type Panel = (&'static str, fn(&Trial) -> &Vec<f64>, (f64, f64));

struct Trial {
    t: Vec<f64>,
    err: Vec<f64>,
    k: Vec<f64>,
    f: Vec<f64>,
    rmse: f64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out =
        std::env::args().nth(1).unwrap_or_else(|| "docs/figures/adaptation_variants.svg".into());
    let laws = [
        ("trajectory (eqs 11-13)", Form::Trajectory, Update::Projection),
        ("projection", Form::Parametric, Update::Projection),
        ("paper_practical", Form::Parametric, Update::PaperPractical),
        ("paper_exact", Form::Parametric, Update::PaperExact),
    ];
    let mut results = Vec::new();
    for (name, form, update) in laws {
        let cfg = BiomimeticConfig {
            form,
            update,
            q_s: PerDof::Scalar(400.0),
            q_d: PerDof::Scalar(20.0),
            q_f: PerDof::Scalar(40.0),
            q_r: PerDof::Scalar(0.0),
            beta_forget: PerDof::Scalar(0.001),
            k_s_init: PerDof::Scalar(10.0),
            k_d_init: PerDof::Scalar(0.0),
            ..BiomimeticConfig::drawing()
        };
        let ctx = LawContext {
            dofs: vec!["x".into()],
            space: ControlSpace::Joint,
            dt: DT,
            basis: MockBasis::shared(15, 4.0),
            start: DVector::from_element(1, 0.1),
            alpha_track: 30.0,
        };
        let mut robot = MockRobot::point_mass(1, 1.0, DT);
        robot.env.f[0] = 5.0;
        robot.env.k[0] = 50.0;
        let traj = MockTrajectory::constant(vec![0.1], SECONDS).with_wave(
            vec![0.1],
            std::f64::consts::PI / 2.0,
            0.0,
        );
        let ticks = (SECONDS / DT) as usize;
        let parts = LoopParts {
            encoder: Box::new(traj),
            force: Some(Box::new(ConstantProfile(vec![0.0]))),
            law: Box::new(cfg.build_law(&ctx)?),
            controller: ControllerConfig { space: ControlSpace::Joint, ..Default::default() },
        };
        let mut lp = ControlLoop::new(parts, robot.spec(), ticks)?;
        let mut trials = Vec::new();
        let mut learned = None;
        for _ in 0..2 {
            robot.reset();
            robot.set_state(
                &DVector::from_element(1, 0.1),
                &DVector::from_element(1, 0.05 * std::f64::consts::PI),
            );
            lp.begin_demonstrated()?;
            if let Some(p) = &learned {
                lp.law_mut().load(p).map_err(|e| format!("{e}"))?;
            }
            lp.run(&mut robot, ticks).map_err(|e| format!("{e}"))?;
            learned = lp.law().learned();
            let rec = lp.record();
            let mut tr = Trial { t: vec![], err: vec![], k: vec![], f: vec![], rmse: 0.0 };
            for r in rec.rows() {
                tr.t.push(r.t);
                tr.err.push(1e3 * (r.x[0] - r.x_r[0]));
                tr.k.push(r.k_s[0]);
                tr.f.push(r.f[0]);
                tr.rmse += (r.x[0] - r.x_r[0]).powi(2);
            }
            tr.rmse = (tr.rmse / rec.len() as f64).sqrt();
            trials.push(tr);
        }
        println!(
            "{name:24} RMSE trial 1 {:.3} mm, trial 2 {:.3} mm",
            1e3 * trials[0].rmse,
            1e3 * trials[1].rmse
        );
        results.push((name, trials));
    }

    // plotters' ab_glyph text needs a registered font: the runner's bundled DejaVu Sans.
    static FONT: &[u8] = include_bytes!("../../../crates/compliant-runner/assets/DejaVuSans.ttf");
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    let root = SVGBackend::new(&out, (1100, 800)).into_drawing_area();
    draw(&root, &results)?;
    root.present()?;
    let png = out.replace(".svg", ".png");
    let root = BitMapBackend::new(&png, (1100, 800)).into_drawing_area();
    draw(&root, &results)?;
    root.present()?;
    println!("wrote {out} and {png}");
    Ok(())
}

type Results = Vec<(&'static str, Vec<Trial>)>;

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    results: &Results,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let areas = root.split_evenly((3, 2));
    let colors = [BLACK, BLUE, RED, GREEN];
    let panels: [Panel; 3] = [
        ("tracking error x - x_r [mm]", |t| &t.err, (-30.0, 30.0)),
        ("stiffness K_S [N/m]", |t| &t.k, (0.0, 60.0)),
        ("feedforward F [N]", |t| &t.f, (-5.0, 20.0)),
    ];
    for (row, (label, get, yr)) in panels.iter().enumerate() {
        for trial in 0..2 {
            let area = &areas[row * 2 + trial];
            let mut chart = ChartBuilder::on(area)
                .caption(format!("{label}, reproduction {}", trial + 1), ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(25)
                .y_label_area_size(45)
                .build_cartesian_2d(0.0..SECONDS, yr.0..yr.1)?;
            chart.configure_mesh().x_desc("t [s]").draw()?;
            for (i, (name, trials)) in results.iter().enumerate() {
                let tr = &trials[trial];
                let c = colors[i];
                chart
                    .draw_series(LineSeries::new(
                        tr.t.iter()
                            .zip(get(tr))
                            .step_by(10)
                            .map(|(a, b)| (*a, b.clamp(yr.0, yr.1))),
                        c.stroke_width(1),
                    ))?
                    .label(*name)
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 15, y)], c));
            }
            if row == 0 && trial == 0 {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .draw()?;
            }
        }
    }
    Ok(())
}
