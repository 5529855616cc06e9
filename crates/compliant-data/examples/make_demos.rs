//! Regenerates the demonstration CSV files shipped in `examples/demos/`: the writing glyph `b`
//! and a 20 cm line, in board coordinates `u, v, n` with the pen force along `n`, at 500 Hz.
//!
//! `cargo run -p compliant-data --example make_demos -- examples/demos`

use compliant_data::{GLYPHS, GlyphOptions, TimingOptions, glyph_demo, line_demo, write_demo};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args().nth(1).unwrap_or_else(|| "examples/demos".into());
    let opt = GlyphOptions {
        timing: TimingOptions { rate_hz: 500.0, ..Default::default() },
        ..Default::default()
    };
    let which = std::env::args().nth(2);
    for name in GLYPHS {
        if which.as_deref().is_some_and(|w| w != name) || (which.is_none() && name != "b") {
            continue;
        }
        let mut d = glyph_demo(name, &opt)?;
        // Round to 0.1 um and 1 mN to keep the files small; far below the fit's accuracy.
        d.position.iter_mut().for_each(|v| *v = (*v * 1e7).round() / 1e7);
        if let Some(f) = d.force.as_mut() {
            f.iter_mut().for_each(|v| *v = (*v * 1e3).round() / 1e3);
        }
        d.t.iter_mut().for_each(|v| *v = (*v * 1e6).round() / 1e6);
        let path = format!("{dir}/write_{name}.csv");
        write_demo(&path, &d)?;
        println!("{path}: {} samples, {:.2} s", d.len(), d.duration());
    }
    let mut d = line_demo(0.2, &opt)?;
    d.position.iter_mut().for_each(|v| *v = (*v * 1e7).round() / 1e7);
    d.t.iter_mut().for_each(|v| *v = (*v * 1e6).round() / 1e6);
    let path = format!("{dir}/draw_line.csv");
    write_demo(&path, &d)?;
    println!("{path}: {} samples, {:.2} s", d.len(), d.duration());
    Ok(())
}
