"""Fill the corner of a filleted box with CadQuery and export STEP.

A 10 mm box with 2.5 mm fillets on every edge has a vertex blend at each
corner.  Remove one, fill the three-sided hole between the three cylindrical
fillets with a biharmonic patch, and export the closed solid.

    python cadquery_box_corner.py [OUT_DIR]      # writes box_corner_filled.step (and .png)
"""
import sys
from pathlib import Path

import cadquery as cq

import cq_biharmonic as cqb  # also adds Workplane.fillHoles


def main(out_dir="."):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    box = cq.Workplane().box(10, 10, 10).edges().fillet(2.5).val()
    corner = cq.Vector(5, 5, 5)
    blend = [f for f in box.Faces() if (f.Center() - corner).Length < 2.5]
    shell = cq.Shell.makeShell([f for f in box.Faces() if f not in blend])

    res = cqb.fill_holes(shell)          # every open loop is a hole; G1 by default
    print(res.report)
    print(f"volume {res.shape.Volume():.4f}, intact box {box.Volume():.4f}")

    # the same as a Workplane method: cq.Workplane().add(shell).fillHoles()
    step = out / "box_corner_filled.step"
    cq.exporters.export(cq.Workplane().add(res.shape), str(step))
    print(f"wrote {step}")
    try:
        res.plot(out / "box_corner_filled.png")   # needs matplotlib
        print(f"wrote {out / 'box_corner_filled.png'}")
    except cqb.FillError as e:
        print(f"no picture: {e}")
    return res


if __name__ == "__main__":
    main(*sys.argv[1:2])
