"""Curvature (G2) continuity with build123d: refill a ball's cap G1 and G2 and compare.

The cap above z = 6 is cut off a ball of radius 10; the hole's one circular edge
borders the ball's face.  A G1 fill meets the ball's tangent plane along the edge;
a G2 fill also meets its curvature (1/10 in every direction), which the report
measures on the final face (``curv.jump``).  Writes the G2 result as STEP and, with
matplotlib, zebra pictures of both (reflection lines: kinked across a G1 edge,
smooth across a G2 one).

    python curvature_g2.py [OUT_DIR]     # writes cap_g2.step (and cap_g1/g2_zebra.png)
"""
import sys
from pathlib import Path

import build123d as bd

import cq_biharmonic as cqb


def main(out_dir="."):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ball = bd.Solid.make_sphere(10)
    low = ball.split(bd.Plane.XY.offset(6), keep=bd.Keep.BOTTOM)
    shell = bd.Shell(low.faces().filter_by(bd.GeomType.SPHERE))     # the ball less its cap: one hole

    results = {}
    for level in ("G1", "G2"):
        res = cqb.fill_holes(shell, continuity=level)
        results[level] = res
        print(f"--- continuity={level}")
        print(res.report)
    g2 = results["G2"].report.edges[0].curvature
    print(f"G2: curvature jump {g2:.2e} across the edge (relative to the ball's 1/10 + 1/size)")

    step = out / "cap_g2.step"
    bd.export_step(results["G2"].shape, str(step))
    print(f"wrote {step}")
    for level, res in results.items():
        try:
            res.plot(out / f"cap_{level.lower()}_zebra.png", kind="zebra", title=f"ball cap, {level}")
            print(f"wrote {out / f'cap_{level.lower()}_zebra.png'}")
        except cqb.FillError as e:          # matplotlib missing
            print(f"no picture: {e}")
    return results


if __name__ == "__main__":
    main(*sys.argv[1:2])
