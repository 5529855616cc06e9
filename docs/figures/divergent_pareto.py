"""Error against mean stiffness in the divergent field (issue 12), from a run's summary.json:
the fixed-stiffness sweep as a curve, the adaptive law as a point. Standard library only.

    compliant run examples/experiments/divergent_field.toml --out runs/divergent_field
    python3 docs/figures/divergent_pareto.py runs/divergent_field/summary.json docs/figures/divergent_pareto.svg
"""
import json, math, sys

s = json.load(open(sys.argv[1]))
W, H, L, R, T, B = 640, 420, 80, 20, 30, 60
kx = (math.log10(80), math.log10(4000))
ey = (math.log10(0.05), math.log10(100))  # mm; above: diverged
def px(k): return L + (math.log10(k) - kx[0]) / (kx[1] - kx[0]) * (W - L - R)
def py(e): return T + (1 - (math.log10(min(e, 100)) - ey[0]) / (ey[1] - ey[0])) * (H - T - B)
out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
       f'<rect width="{W}" height="{H}" fill="white"/>',
       f'<rect x="{L}" y="{T}" width="{W-L-R}" height="{H-T-B}" fill="none" stroke="black"/>']
for k in (100, 200, 500, 1000, 2000):
    out.append(f'<line x1="{px(k):.1f}" y1="{H-B}" x2="{px(k):.1f}" y2="{H-B+5}" stroke="black"/><text x="{px(k):.1f}" y="{H-B+18}" text-anchor="middle">{k}</text>')
for e in (0.1, 1, 10, 100):
    lab = "diverged" if e == 100 else f"{e:g}"
    out.append(f'<line x1="{L-5}" y1="{py(e):.1f}" x2="{L}" y2="{py(e):.1f}" stroke="black"/><text x="{L-8}" y="{py(e)+4:.1f}" text-anchor="end">{lab}</text>')
out.append(f'<text x="{(W+L)/2}" y="{H-20}" text-anchor="middle">mean K_S along y [N/m] (log)</text>')
out.append(f'<text x="18" y="{(H+T-B)/2}" text-anchor="middle" transform="rotate(-90 18 {(H+T-B)/2})">RMSE of y [mm] (log)</text>')
fixed = sorted((t["means"]["k_s"][1], t["tool_rmse"][1] * 1000) for t in s["trials"] if t["condition"].startswith("K="))
out.append('<polyline fill="none" stroke="#1f77b4" stroke-width="2" points="' + " ".join(f"{px(k):.1f},{py(e):.1f}" for k, e in fixed) + '"/>')
for k, e in fixed:
    out.append(f'<circle cx="{px(k):.1f}" cy="{py(e):.1f}" r="3" fill="#1f77b4"/>')
a = next(t for t in s["trials"] if t["condition"] == "adaptive")
ka, ea = a["means"]["k_s"][1], a["tool_rmse"][1] * 1000
out.append(f'<circle cx="{px(ka):.1f}" cy="{py(ea):.1f}" r="6" fill="#d62728"/>')
out.append(f'<text x="{px(ka)+10:.1f}" y="{py(ea)-8:.1f}" fill="#d62728">adaptive law ({ka:.0f} N/m, {ea:.2f} mm)</text>')
out.append(f'<text x="{px(1000):.1f}" y="{py(0.3):.1f}" fill="#1f77b4">fixed stiffness sweep</text>')
out.append(f'<text x="{L+5}" y="{T-10}">divergent field k_div = 1000 N/m along y; servo Gamma alpha = 600 N/m</text>')
out.append("</svg>")
open(sys.argv[2], "w").write("\n".join(out) + "\n")
