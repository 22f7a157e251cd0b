"""Fill a multiply connected hole: an annulus cut out of a sphere (build123d).

An annulus (one hole bounded by two loops, outer first) is filled by one face
with a hole in it, tangent to the sphere along both loops.  OCCT's plate
filler cannot do this: it fills a single loop.

    python sphere_annulus.py [OUT_DIR]           # writes sphere_annulus_filled.step
"""
import math
import sys
from pathlib import Path

from build123d import Cylinder, GeomType, Pos, Shell, Sphere, export_step

import cq_biharmonic as cqb


def main(out_dir="."):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    ring = Pos(0, 0, 15) * (Cylinder(6, 30) - Cylinder(2.5, 30))
    skin = Shell(Sphere(10).faces()).cut(ring)          # the sphere minus the annulus (and its island)

    # the two loops of the hole: the circles of radius 6 and 2.5 the ring cut out
    circles = skin.edges().filter_by(GeomType.CIRCLE)
    outer = [e for e in circles if abs(e.radius - 6) < 1e-6]
    inner = [e for e in circles if abs(e.radius - 2.5) < 1e-6]

    res = cqb.fill_holes(skin, [[outer, inner]])   # one hole, two loops, outer first
    print(res.report)
    print(f"volume {res.shape.volume:.3f}, intact sphere {4 / 3 * math.pi * 10 ** 3:.3f}")

    step = out / "sphere_annulus_filled.step"
    export_step(res.shape, str(step))
    print(f"wrote {step}")
    return res


if __name__ == "__main__":
    main(*sys.argv[1:2])
