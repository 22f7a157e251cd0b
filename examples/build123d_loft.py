"""Cut a hole into a lofted build123d body and fill it again.

The body is lofted through a circle, an ellipse and a smaller circle (its
side is a B-spline surface).  A cylinder cuts a round hole into its side;
the biharmonic patch fills it tangent to the loft, and the result is
exported as STEP.

    python build123d_loft.py [OUT_DIR]           # writes loft_filled.step
"""
import sys
from pathlib import Path

from build123d import Circle, Cylinder, Ellipse, Pos, Shell, export_step, loft

import cq_biharmonic as cqb


def lofted_body():
    return loft([Pos(0, 0, 0) * Circle(10), Pos(0, 0, 15) * Ellipse(12, 9), Pos(0, 0, 30) * Circle(7)])


def main(out_dir="."):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    body = lofted_body()
    # a round hole in the side (+y, away from the loft's seam at +x)
    tool = Pos(0, 10, 14) * Cylinder(3.5, 12, rotation=(90, 0, 0))
    open_shell = Shell(body.faces()).cut(tool)   # the body's skin minus what is inside the tool

    res = cqb.fill_holes(open_shell)
    print(res.report)
    print(f"volume {res.shape.volume:.3f}, intact body {body.volume:.3f}")

    step = out / "loft_filled.step"
    export_step(res.shape, str(step))
    print(f"wrote {step}")
    return res


if __name__ == "__main__":
    main(*sys.argv[1:2])
