"""STEP in, STEP out: fill every hole of a STEP file (no CadQuery or build123d needed).

    python step_in_out.py [IN.step] [OUT_DIR]    # default: data/sphere_two_holes.step

Writes <name>_filled.step and <name>_filled.png.  The same as the command
line's ``cq-biharmonic fill IN.step -o OUT.step --png OUT.png``.
"""
import sys
from pathlib import Path

import cq_biharmonic as cqb
from cq_biharmonic.files import read_shape, write_shape

HERE = Path(__file__).resolve().parent


def main(src=HERE / "data" / "sphere_two_holes.step", out_dir="."):
    src, out = Path(src), Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    shape = read_shape(src)                      # a TopoDS_Shape; FillError if unreadable
    res = cqb.fill_holes(shape)                  # every open loop is a hole; TopoDS in, TopoDS out
    print(f"{src.name}: {len(res.faces)} hole(s) filled")
    print(res.report)

    step = out / f"{src.stem}_filled.step"
    write_shape(res.shape, step, input_path=src)  # atomic; never over the input
    print(f"wrote {step}")
    try:
        res.plot(out / f"{src.stem}_filled.png")
        print(f"wrote {out / (src.stem + '_filled.png')}")
    except cqb.FillError as e:                   # matplotlib missing
        print(f"no picture: {e}")
    return res


if __name__ == "__main__":
    main(*sys.argv[1:3])
