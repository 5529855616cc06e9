//! Demonstration CSV files and stroke data (hanzi medians, Hershey glyphs).
