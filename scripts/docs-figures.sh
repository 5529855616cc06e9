#!/usr/bin/env bash
# Regenerate the experiment figures in docs/figures from the shipped experiments (release build).
# Each experiment's figure style is its [outputs] figure_style (docs/experiments.md, "Figures").
# The other files there (adaptation_variants, bench_*, scene_*, divergent_pareto*) come from
# their own scripts. Usage: scripts/docs-figures.sh [RUNS_DIR]   (default: runs/)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs}
cargo build --release --bin compliant
bin=target/release/compliant

# Exit 4 (a trial failed or safe-stopped) still writes every output; anything else stops.
run() {
  "$bin" run "examples/experiments/$1.toml" --out "$runs/$1" --force --no-db || [ $? -eq 4 ]
}
copy() { cp "$runs/$1/figures/$2.png" "docs/figures/$3.png"; }

run catch_ball
for f in position impedance force; do copy catch_ball $f catch_ball_$f; done
run draw_line
for f in position impedance force; do copy draw_line $f draw_line_$f; done
run write
for f in glyph force profiles; do copy write $f write_$f; done
run divergent_field
copy divergent_field impedance divergent_field_impedance
run divergent_field_sawyer
copy divergent_field_sawyer impedance divergent_field_sawyer_impedance
run draw_line_designed
copy draw_line_designed impedance draw_line_designed_impedance
run divergent_field_repetitions
copy divergent_field_repetitions learning-adaptive divergent_field_repetitions_learning
run velocity_field
copy velocity_field learning-field velocity_field_learning
