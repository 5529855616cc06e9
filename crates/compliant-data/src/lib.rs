//! Demonstration CSV files and stroke data (hanzi medians, Hershey glyphs).
//!
//! # Design
//! Demonstrations enter `compliant` in two ways, both producing a
//! [`compliant_core::Demonstration`]:
//! - [`csv`]: the documented CSV format `t,x,y,z,fx,fy,fz` (any subset of DOFs), loaded with full
//!   validation (every failure a typed [`compliant_core::DataError`] naming file, line and column)
//!   and written back losslessly;
//! - [`strokes`]: the writing glyphs of the paper's Sec. V-C (and a straight line for Sec. V-B)
//!   built from public stroke data embedded in the crate (`data/`, with licence and credit files),
//!   timed by [`path`] with a human-like speed profile and pen-up transitions;
//! - [`glyphfile`]: your own glyphs, read from a stroke file (Make Me a Hanzi medians, Hershey
//!   glyph lines) or laid out as a short text in an embedded Hershey font, then timed like the
//!   embedded ones ([`strokes::strokes_demo`], [`strokes::board_demo`]).
//!
//! [`atomic`] is the project's one atomic file writer (temporary file, fsync, rename, fsync of
//! the directory), used by every tool that writes a file.

#![warn(missing_docs)]

pub mod atomic;
pub mod csv;
pub mod glyphfile;
pub mod path;
pub mod strokes;

pub use atomic::{write_atomic, write_atomic_path, write_atomic_with};
pub use csv::{
    CsvOptions, MIN_ROWS, OptionError, TimeUnit, format_demo, load_demo, load_demo_with,
    parse_demo, parse_demo_with, write_demo,
};
pub use glyphfile::{FONTS, Strokes, load_strokes, parse_strokes, text_strokes};
pub use path::TimingOptions;
pub use strokes::{
    GLYPHS, GlyphOptions, board_demo, glyph_demo, glyph_strokes, line_demo, place_strokes,
    strokes_demo,
};
