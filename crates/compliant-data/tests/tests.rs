//! Integration tests of `compliant-data`: CSV validation (one test per invalid case), round trip,
//! glyph demonstrations.

mod csv;
mod glyphs;
mod import;
mod strokefiles;
