"""A corpus of holes cut into real CAD parts (issue 13, item 6), as data and code.

Every hole of :data:`CORPUS` is a :class:`HoleDef`: the model it is cut from (a file
of the real-models folder, or ``part:NAME`` for a part modelled in
``benchmarks/parts.py``), which body of it (a solid, a shell, or all its faces
sewn), the faces to remove (indices in ``TopExp_Explorer`` order of that body's
faces; for the modelled parts, ``(surface type, point)`` selectors: the face of
that type whose area centre is nearest the point, so that a kernel that orders
faces differently still finds the same face), the kind of hole, a description,
and a checksum-like record of what was removed (the faces' surface types, the
area centre and the total area of the removed faces).  :func:`cut` loads the
model, removes the faces and checks the record, so a changed file (or a changed
part) is noticed with a :class:`CorpusError` naming the hole instead of silently
cutting another hole.

Kinds: ``blend`` (a fillet face), ``vertex_blend`` (the corner patch where three or
more blends meet), ``bspline`` (a B-spline face), ``ring`` (a face with an inner
loop, or a rotational fillet: one hole bounded by two loops), ``group`` (3 to 10
adjacent faces), and ``delivered`` (the holes a model arrives with: nothing
removed; only ec_turbine-A.stp, an open shell).

The models stay in their folder (default ``../shared/data/real-models`` relative
to the repository root); nothing of them is copied into the repository.

    python benchmarks/real_corpus.py                      # cut every hole, check the records
    python benchmarks/real_corpus.py --list r0901_ec.stp "solid 0"   # faces, neighbours, angles
    python benchmarks/real_corpus.py --record NAME        # print the record of a hole as cut now
"""
from __future__ import annotations

import argparse
import functools
import math
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _measure as ms  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
#: The real models' folder, as the benchmark and the tests look for it.
DEFAULT_FOLDER = REPO.parent / "shared" / "data" / "real-models"
KINDS = ("blend", "vertex_blend", "bspline", "ring", "group", "delivered")
PART = "part:"


class CorpusError(Exception):
    """A hole of the corpus cannot be cut as recorded (missing model, changed file, bad selection)."""


@dataclass(frozen=True)
class HoleDef:
    """One hole of the corpus.

    Attributes:
        name: unique short name.
        model: file name in the models' folder, or ``part:NAME`` (benchmarks/parts.py).
        body: ``"solid K"`` / ``"shell K"`` (the K-th solid or shell in TopExp order),
            or ``"sewn T"`` (all the model's faces sewn at tolerance T; a solid if they close).
        faces: the faces to remove: indices in TopExp order of the body's faces, or
            ``(type, (x, y, z))`` selectors (the face of that surface type whose area
            centre is nearest the point).  Empty for ``delivered``.
        kind: one of :data:`KINDS`.
        description: what the hole is.
        types: the removed faces' surface types (GeomAbs names without the prefix), in
            the order of ``faces``.
        centre: area centre of the removed faces (for ``delivered``: length centre of
            the free loops).
        measure: total area of the removed faces (for ``delivered``: total loop length).
    """
    name: str
    model: str
    body: str
    faces: tuple
    kind: str
    description: str
    types: tuple
    centre: tuple
    measure: float


@dataclass
class Cut:
    """A hole cut into its model: what the fillers get and what they are judged against.

    Attributes:
        hole: the definition.
        body: the intact body (TopoDS solid, or shell for an open model).
        shell: the body without the removed faces (TopoDS_Shell).
        holes: for ``fill_holes``: per hole its wires (edges of ``shell``), outer loop first.
        removed: the removed faces (TopoDS_Face), the 'truth'.
        volume: the intact solid's volume (None for an open body).
        body_free_edges: free edges of the intact body (0 for a closed solid).
        body_valid: BRepCheck's verdict on the intact body.
        size: diagonal of the hole edges' bounding box.
        read_note: how the model was read (empty when read_shape read it cleanly).
    """
    hole: HoleDef
    body: Any
    shell: Any
    holes: list
    removed: list
    volume: float | None
    body_free_edges: int
    body_valid: bool
    size: float
    read_note: str


# --- the corpus ---------------------------------------------------------------------------

def H(name, model, body, faces, kind, description, types, centre, measure) -> HoleDef:
    return HoleDef(name, model, body, tuple(faces), kind, description, tuple(types), tuple(centre),
                   float(measure))


CORPUS: list[HoleDef] = [
    # --- holes cut into the real models (DEFAULT_FOLDER) ---
    H("ball_fillet_piece", "Ball.brep", "solid 1", (2,), "bspline",
      "a B-spline piece of the fillet between the ball and its boss, tangent on all four sides",
      ('BSplineSurface',), (3.687645, 6.657006, 20.00491), 11.72528),
    H("ball_fillet_ring", "Ball.brep", "solid 1", (1, 2, 3), "group",
      "the whole fillet between the ball and its boss (three B-spline faces): a ring between two loops",
      ('BSplineSurface',) * 3, (5.062771, 5.062772, 20.15984), 16.35547),
    H("ball_torus_blend", "Ball.brep", "solid 0", (1,), "blend",
      "a torus fillet between a cylinder and a plane, ending on two planes at right angles",
      ('Torus',), (-2.084022, -2.084022, 0.1839047), 36.33856),
    H("pump_nut_face_ring", "Pump_Nut.brep", "solid 0", (0,), "ring",
      "the nut's flat end face: inner loop on the bore's fillet, outer loop on the hexagon's flats and chamfers",
      ('Plane',), (81.30097, 263.0231, -9.133252e-08), 1319.315),
    H("pump_nut_bore_fillet", "Pump_Nut.brep", "solid 0", (1,), "ring",
      "the bore's rotational fillet (a torus): one hole of two circles",
      ('Torus',), (81.30097, 263.3809, 5.049464e-16), 151.6305),
    H("motor_vertex_blend", "as1_motor.step", "solid 6", (6,), "vertex_blend",
      "a B-spline corner patch where three cylindrical fillets meet (model units of 1e5)",
      ('BSplineSurface',), (-46498.64, -39498.64, -63898.52), 1563413),
    H("motor_fillet", "as1_motor.step", "solid 6", (3,), "blend",
      "a cylindrical fillet ending in two vertex blends (model units of 1e5)",
      ('Cylinder',), (-2000, -39636.62, -64036.62), 1.382301e+08),
    H("bm2_exhaust_bspline", "bm2_ec_exhaust-A.stp", "solid 3", (4,), "bspline",
      "a B-spline face of the exhaust pipe, between two B-spline neighbours and the two flange planes",
      ('BSplineSurface',), (-1078.5, 381.5442, -92.87273), 56517.9),
    H("exhaust_bspline", "ec_exhaust-A.stp", "solid 0", (9,), "bspline",
      "a B-spline face of the exhaust pipe, meeting the end caps at 19 degrees",
      ('BSplineSurface',), (-1078.5, 285.762, -132.4998), 14168.99),
    H("exhaust_group", "ec_exhaust-A.stp", "solid 0", (5, 7, 9), "group",
      "three adjacent B-spline faces of the exhaust pipe",
      ('BSplineSurface',) * 3, (-1078.5, 290.0964, -121.0292), 26296.98),
    H("valve_bar_corner", "bug33398.step", "solid 1", (13,), "vertex_blend",
      "the B-spline corner patch of a rounded bar end, among two cylindrical fillets and a torus",
      ('BSplineSurface',), (97.0661, 52.17851, 10.16412), 12.99942),
    H("valve_bar_end", "bug33398.step", "solid 1", (12, 13, 14, 15), "group",
      "half of a rounded bar end: a cylinder, a torus and two B-spline corner patches",
      ('Cylinder', 'BSplineSurface', 'Torus', 'BSplineSurface'), (98.38902, 52.12645, -2.900319e-05), 129.7595),
    H("valve_bar_torus", "bug33398.step", "solid 1", (14,), "blend",
      "a torus blend across a bar end, between two B-spline corner patches",
      ('Torus',), (98.53286, 51.67357, 4.706342e-15), 84.60758),
    H("valve_seat_ring", "bug33398.step", "solid 0", (10,), "ring",
      "a flat annular face bounded by fillets on both loops (27 edges)",
      ('Plane',), (-38, 1.593346e-15, -5.22915e-14), 389.4868),
    H("valve_torus_corner", "bug33398.step", "solid 0", (45,), "vertex_blend",
      "a five-sided torus corner patch among fillets",
      ('Torus',), (-38.18046, 3.314433e-15, -17.65336), 2.787513),
    H("valve_body_corner", "bug33398.step", "solid 2", (130,), "vertex_blend",
      "a five-sided torus corner patch of the valve body",
      ('Torus',), (0.3376418, -17.85904, -3.955809e-07), 5.78731),
    H("valve_body_bsplines", "bug33398.step", "solid 2", (124, 125, 126), "group",
      "three adjacent B-spline blend faces of the valve body",
      ('BSplineSurface',) * 3, (-2.596653, 19.79842, -1.55282), 21.76217),
    H("valve_body_fillet", "bug33398.step", "solid 2", (6,), "blend",
      "a small cylindrical fillet tangent on all four sides",
      ('Cylinder',), (-14.36338, 27.75, -10.07552), 3.926991),
    H("r0901_sphere_corner", "r0901_ec.stp", "solid 0", (55,), "vertex_blend",
      "a spherical corner patch where three cylindrical fillets meet",
      ('Sphere',), (-14.12192, 34.41703, -37.36343), 1.2161),
    H("r0901_bspline", "r0901_ec.stp", "solid 0", (9,), "bspline",
      "a B-spline blend face tangent to a cone and three cylinders",
      ('BSplineSurface',), (50.92954, 23.52472, -31.32896), 22.93725),
    H("r0901_pad_ring", "r0901_ec.stp", "solid 0", (61,), "ring",
      "a planar pad with two holes: outer loop on eight fillets, two inner loops at right angles (three loops)",
      ('Plane',), (-36.57603, 57.0265, -64.42108), 419.4089),
    H("r0901_corner_group", "r0901_ec.stp", "solid 0", (55, 135, 153, 402), "group",
      "a spherical corner patch with its three fillets",
      ('Sphere', 'Cylinder', 'Cylinder', 'Cylinder'), (-11.25225, 34.41404, -49.37638), 79.11353),
    H("r0901_fillet", "r0901_ec.stp", "solid 0", (13,), "blend",
      "a cylindrical fillet tangent on all four sides",
      ('Cylinder',), (54.0777, 31.87702, -32.27734), 20.80882),
    H("trj10_sphere_corner", "trj10_b2-oc-214.stp", "solid 0", (25,), "vertex_blend",
      "a spherical corner patch where three cylindrical fillets meet",
      ('Sphere',), (-25.39659, -29.97225, 36.25), 8.726646),
    H("trj10_bspline_corner", "trj10_b2-oc-214.stp", "solid 0", (22,), "vertex_blend",
      "a five-sided B-spline corner patch",
      ('BSplineSurface',), (-28.20579, 20.32768, 35.10365), 18.82727),
    H("trj10_bspline", "trj10_b2-oc-214.stp", "solid 0", (86,), "bspline",
      "a B-spline blend face tangent on all four sides",
      ('BSplineSurface',), (-24.01659, 23.50871, 30.92348), 21.52635),
    H("trj10_ring", "trj10_b2-oc-214.stp", "solid 0", (56,), "ring",
      "a planar face with an inner loop on a bore (at right angles), outer loop mostly on fillets",
      ('Plane',), (59.02054, -1.935458e-15, 45.62468), 305.6759),
    H("trj10_torus_blend", "trj10_b2-oc-214.stp", "solid 0", (10,), "blend",
      "a torus fillet tangent on all four sides",
      ('Torus',), (15.56845, 46.67538, 31.04131), 42.5752),
    H("trj10_group", "trj10_b2-oc-214.stp", "solid 0", (22, 79, 86, 103), "group",
      "a B-spline corner patch with a torus and two B-spline blends next to it",
      ('BSplineSurface', 'Torus', 'BSplineSurface', 'BSplineSurface'), (-25.76856, 22.96622, 33.30196), 63.30979),
    H("trj6_sphere_corner", "trj6_b1-ec-214.stp", "solid 0", (97,), "vertex_blend",
      "a spherical corner patch where three cylindrical fillets meet (the model has four invalid faces elsewhere)",
      ('Sphere',), (59.28115, 46.64782, 4.952396), 1.857819),
    H("trj6_bspline", "trj6_b1-ec-214.stp", "solid 0", (36,), "bspline",
      "a long B-spline blend face tangent on all four sides (the model has four invalid faces elsewhere)",
      ('BSplineSurface',), (-20.14612, -56.48718, -22.09282), 136.7403),
    H("plate_torus_blend", "bug27453_165-174_piattello.stp", "solid 0", (304,), "blend",
      "a torus fillet tangent on all four sides",
      ('Torus',), (23.79954, 13.20046, 74.83941), 3.47695),
    H("plate_bspline", "bug27453_165-174_piattello.stp", "solid 0", (26,), "bspline",
      "a B-spline face between two fillets, meeting two planes at sharp edges",
      ('BSplineSurface',), (31.54395, -18.69164, 105.4341), 63.80118),
    H("hammer_bspline", "hammer.brep", "sewn 0.001", (8,), "bspline",
      "a B-spline face of the sewn hammer, tangent on all sides (model units of 1e4)",
      ('BSplineSurface',), (-10049.88, 19264.23, 23709.42), 6473301),
    H("hammer_group", "hammer.brep", "sewn 0.001", (7, 8, 9), "group",
      "three adjacent B-spline faces of the sewn hammer (model units of 1e4)",
      ('BSplineSurface',) * 3, (-10049.87, 19264.23, 23695.94), 9279583),
    H("t4mec_panel", "t4mec.stp", "sewn 0.05", (10,), "bspline",
      "a B-spline face inside an open panel of B-spline faces (sewn at 0.05), tangent on all sides",
      ('BSplineSurface',), (1038.565, 277.0789, -594.7624), 67171.67),
    H("turbine_bspline", "ec_turbine-A.stp", "shell 0", (12,), "bspline",
      "a B-spline face of the open turbine shell, tangent on all four sides",
      ('BSplineSurface',), (7.907731, 14.2423, 51.18883), 39.17222),
    H("turbine_corner", "ec_turbine-A.stp", "shell 0", (48,), "vertex_blend",
      "a small four-sided B-spline corner patch of the turbine shell",
      ('BSplineSurface',), (22.37488, 24.11572, 13.81991), 4.332878),
    H("turbine_delivered", "ec_turbine-A.stp", "shell 0", (), "delivered",
      "the two holes the turbine shell arrives with (13 edges; one circle), filled together",
      (), (-3.748381e-13, 37.90512, 15.80867), 411.186),
    # --- holes cut into the parts of benchmarks/parts.py (built here, in either environment) ---
    H("mouse_back_blend", "part:mouse", "solid 0", (('BSplineSurface', (-47.84, 0.05, 27.58)),), "blend",
      "the variable top-rim blend at the back of the mouse (radius 8.3 to 9), between two blend pieces",
      ('BSplineSurface',), (-47.84311, 0.04519636, 27.58448), 739.395),
    H("mouse_side_blend", "part:mouse", "solid 0", (('BSplineSurface', (-3.36, 27.68, 29.32)),), "blend",
      "the variable top-rim blend along the mouse's side (radius 4.7 to 8.3)",
      ('BSplineSurface',), (-3.362497, 27.68029, 29.31888), 668.2825),
    H("mouse_top", "part:mouse", "solid 0", (('BSplineSurface', (1.1, -0.29, 32.33)),), "bspline",
      "the mouse's B-spline top, bounded by the variable rim blend",
      ('BSplineSurface',), (1.104877, -0.2897881, 32.32899), 4358.618),
    H("mouse_rim_ring", "part:mouse", "solid 0", (
          ('BSplineSurface', (-3.36, 27.68, 29.32)),
          ('BSplineSurface', (-47.84, 0.05, 27.58)),
          ('BSplineSurface', (47.05, 0.64, 24.5)),
          ('BSplineSurface', (-3.72, -27.87, 29.51)),
      ), "group",
      "the whole variable rim blend (four faces): a band between two loops",
      ('BSplineSurface',) * 4, (-7.64567, 0.9177518, 27.96011), 2450.662),
    H("mouse_back_group", "part:mouse", "solid 0", (
          ('BSplineSurface', (-47.84, 0.05, 27.58)),
          ('SurfaceOfExtrusion', (-49.03, -0.15, 12.48)),
          ('BSplineSurface', (-48.76, -0.09, 0.74)),
      ), "group",
      "the mouse's back: the back wall with its top and bottom blends",
      ('BSplineSurface', 'SurfaceOfExtrusion', 'BSplineSurface'), (-48.65004, -0.08682921, 15.98238), 2455.072),
    H("bottle_shoulder_fillet", "part:bottle", "solid 0", (('BSplineSurface', (0, 21.85, 109.99)),), "blend",
      "a piece of the shoulder fillet (radius 10) between the flat side and the ruled shoulder",
      ('BSplineSurface',), (4.827349e-13, 21.84466, 109.9855), 116.5009),
    H("bottle_neck_fillet", "part:bottle", "solid 0", (('BSplineSurface', (0, 12.64, 140.02)),), "blend",
      "a piece of the neck fillet (radius 5) between the shoulder and the neck",
      ('BSplineSurface',), (4.391e-14, 12.63595, 140.0188), 35.40697),
    H("bottle_shoulder", "part:bottle", "solid 0", (('BSplineSurface', (0, 17.71, 123.96)),), "bspline",
      "a ruled B-spline face of the shoulder, between the two fillets",
      ('BSplineSurface',), (-1.122149e-15, 17.70534, 123.956), 867.9974),
    H("bottle_neck_ring", "part:bottle", "solid 0", (
          ('BSplineSurface', (-11.95, 7.5, 140.07)),
          ('BSplineSurface', (0, 12.64, 140.02)),
          ('BSplineSurface', (11.95, 7.5, 140.07)),
          ('BSplineSurface', (-14.03, 0, 140.06)),
          ('BSplineSurface', (14.03, 0, 140.06)),
          ('BSplineSurface', (-11.95, -7.5, 140.07)),
          ('BSplineSurface', (11.95, -7.5, 140.07)),
          ('BSplineSurface', (0, -12.64, 140.02)),
      ), "group",
      "the whole neck fillet (eight faces): a band between two loops",
      ('BSplineSurface',) * 8, (-1.012908e-07, -4.597248e-07, 140.0481), 204.5152),
    H("bottle_shoulder_group", "part:bottle", "solid 0", (
          ('BSplineSurface', (0, 17.71, 123.96)),
          ('BSplineSurface', (0, 21.85, 109.99)),
          ('BSplineSurface', (0, 12.64, 140.02)),
      ), "group",
      "a shoulder face with the shoulder and neck fillet pieces along it",
      ('BSplineSurface',) * 3, (5.571083e-14, 18.00218, 122.9178), 1019.905),
    H("bottle_bottom_corner", "part:bottle", "solid 0", (('Torus', (-26.81, 16.81, 1.59)),), "blend",
      "the bottom fillet round a rounded corner (a torus)",
      ('Torus',), (-26.80557, 16.80557, 1.58547), 104.0896),
    H("bracket_corner", "part:bracket", "solid 0", (('Sphere', (-36.5, -28.5, 68.5)),), "vertex_blend",
      "a spherical vertex blend where three fillets of the upright meet",
      ('Sphere',), (-36.5, -28.5, 68.5), 14.13717),
    H("bracket_corner_group", "part:bracket", "solid 0", (
          ('Sphere', (-36.5, -28.5, 68.5)),
          ('Cylinder', (-40, -28.91, 68.91)),
          ('Cylinder', (-36.09, 0, 68.91)),
          ('Cylinder', (-36.09, -28.91, 41.5)),
      ), "group",
      "the vertex blend with its three fillets",
      ('Sphere', 'Cylinder', 'Cylinder', 'Cylinder'), (-36.24076, -14.9602, 56.41761), 527.7876),
    H("bracket_bend", "part:bracket", "solid 0", (('Cylinder', (-32.82, 0, 12.18)),), "blend",
      "the bend fillet (radius 6) between base and upright, ending in edge fillets",
      ('Cylinder',), (-32.81972, -6.596706e-16, 12.18028), 508.938),
    H("bracket_edge_fillet", "part:bracket", "solid 0", (('Cylinder', (43.91, 0, 8.91)),), "blend",
      "the fillet along the base's free end, ending in the rolled corner fillets",
      ('Cylinder',), (43.90986, 3.53395e-16, 8.909859), 169.646),
    H("bracket_bolt_fillet", "part:bracket", "solid 0", (('Torus', (25, 0, 9.31)),), "ring",
      "the bolt hole's edge fillet (a torus): one hole of two circles",
      ('Torus',), (25, 2.842584e-17, 9.313105), 172.2593),
    H("bracket_base_ring", "part:bracket", "solid 0", (('Plane', (4.5, 0, 10)),), "ring",
      "the base's top face: outer loop on the edge fillets, inner loop on the bolt hole's fillet",
      ('Plane',), (4.498255, -1.467948e-16, 10), 3485.075),
    H("blade_suction", "part:blade", "solid 0", (('BSplineSurface', (4.71, 1.48, 35.51)),), "bspline",
      "the twisted blade's suction side: round leading edge, root fillet, sharp trailing edge and tip",
      ('BSplineSurface',), (4.712117, 1.4756, 35.51163), 2303.339),
    H("blade_root_fillet", "part:blade", "solid 0", (('BSplineSurface', (4.88, 1.46, 1.48)),), "blend",
      "the root fillet along the suction side",
      ('BSplineSurface',), (4.878237, 1.460383, 1.476524), 275.7988),
    H("blade_root_ring", "part:blade", "solid 0", (
          ('BSplineSurface', (4.88, 1.46, 1.48)),
          ('BSplineSurface', (22.89, 14.45, 0.76)),
          ('BSplineSurface', (1.16, 6.27, 1.31)),
      ), "group",
      "the whole root fillet (three faces): a band between two loops",
      ('BSplineSurface',) * 3, (3.996395, 4.286929, 1.365845), 561.4676),
    H("blade_platform_ring", "part:blade", "solid 0", (('Plane', (-0.56, -0.66, 0)),), "ring",
      "the platform's top: outer loop at right angles, inner loop on the root fillet",
      ('Plane',), (-0.5575376, -0.6605381, -7.888609e-31), 3001.227),
    H("blade_side_group", "part:blade", "solid 0", (
          ('BSplineSurface', (4.71, 1.48, 35.51)),
          ('BSplineSurface', (4.88, 1.46, 1.48)),
          ('BSplineSurface', (22.89, 14.45, 0.76)),
      ), "group",
      "the suction side with its root fillet and the trailing-edge fillet piece",
      ('BSplineSurface',) * 3, (4.911521, 1.603823, 31.56084), 2605.199),
]


# --- reading and preparing the models --------------------------------------------------------

def folder_or_default(folder=None) -> Path:
    return Path(folder) if folder is not None else DEFAULT_FOLDER


@functools.lru_cache(maxsize=4)
def read_model(path: str) -> tuple[Any, str]:
    """(shape, note): the model read by ``cq_biharmonic.files.read_shape``; where that refuses
    the file, read by OCCT's own reader (STEPControl_Reader / BRepTools.Read) with the
    refusal in the note.  Warnings of the reader go into the note too."""
    from cq_biharmonic.errors import FillError
    from cq_biharmonic.files import read_shape
    p = Path(path)
    if not p.exists():
        raise CorpusError(f"{p}: no such model file")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            shape = read_shape(p)
            note = "; ".join(f"read_shape warned: {w.message}" for w in caught)
            return shape, note
        except FillError as e:
            refusal = f"read_shape refused it ({str(e).replace(str(p) + ': ', '')}); read by OCCT's own reader"
    return _read_plain(p), refusal


def _read_plain(p: Path):
    from OCP.BRep import BRep_Builder
    from OCP.BRepTools import BRepTools
    from OCP.STEPControl import STEPControl_Reader
    from OCP.TopoDS import TopoDS_Shape
    if p.suffix.lower() in (".brep", ".brp"):
        shape = TopoDS_Shape()
        if not ms.static(BRepTools, "Read")(shape, str(p), BRep_Builder()):
            raise CorpusError(f"{p}: OCCT cannot read this BREP file")
        return shape
    r = STEPControl_Reader()
    r.ReadFile(str(p))
    r.TransferRoots()
    shape = r.OneShape()
    if shape.IsNull():
        raise CorpusError(f"{p}: OCCT transfers nothing from this STEP file")
    return shape


def free_edges(shape) -> list:
    """The free edges of a shell or solid (edges on one face only; seams and
    degenerated edges are not free)."""
    from OCP.BRep import BRep_Tool
    from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
    from OCP.TopAbs import TopAbs_EDGE
    fb = ShapeAnalysis_FreeBounds(ms.topods(shape))
    out = []
    for w in (fb.GetClosedWires(), fb.GetOpenWires()):
        if not w.IsNull():
            out += [e for e in ms.sub_shapes(w, TopAbs_EDGE) if not ms.static(BRep_Tool, "Degenerated")(e)]
    return out


def _sewn(shape, tol: float):
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing
    from OCP.ShapeFix import ShapeFix_Solid
    from OCP.TopAbs import TopAbs_FACE, TopAbs_SHELL
    sew = BRepBuilderAPI_Sewing(tol)
    for f in ms.sub_shapes(shape, TopAbs_FACE):
        sew.Add(f)
    sew.Perform()
    shells = ms.sub_shapes(sew.SewedShape(), TopAbs_SHELL)
    if len(shells) != 1:
        raise CorpusError(f"sewing at {tol:g} gives {len(shells)} shells, not one")
    if free_edges(shells[0]):
        return shells[0]
    fix = ShapeFix_Solid(BRepBuilderAPI_MakeSolid(shells[0]).Solid())
    fix.Perform()
    return ms.sub_shapes(fix.Solid(), ms_kind("SOLID"))[0]


def ms_kind(name):
    import OCP.TopAbs as T
    return getattr(T, "TopAbs_" + name)


@functools.lru_cache(maxsize=8)
def body_of(model: str, body: str, folder: str) -> tuple[Any, str]:
    """(body, read note) of a model: a solid, a shell, or the sewn faces (see HoleDef.body)."""
    if model.startswith(PART):
        import parts
        return parts.build(model[len(PART):]), ""
    shape, note = read_model(str(Path(folder) / model))
    what, _, arg = body.partition(" ")
    if what == "sewn":
        return _sewn(shape, float(arg)), note
    if what not in ("solid", "shell"):
        raise CorpusError(f"{model}: body {body!r} is not 'solid K', 'shell K' or 'sewn T'")
    found = ms.sub_shapes(shape, ms_kind(what.upper()))
    k = int(arg)
    if k >= len(found):
        raise CorpusError(f"{model} has {len(found)} {what}s, no {what} {k}")
    return found[k], note


# --- faces, their records, and cutting --------------------------------------------------------

def surface_type(face) -> str:
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    return BRepAdaptor_Surface(face).GetType().name.replace("GeomAbs_", "")


def area_centre(faces) -> tuple[float, tuple[float, float, float]]:
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    g = GProp_GProps()
    for f in faces:
        one = GProp_GProps()
        ms.static(BRepGProp, "SurfaceProperties")(f, one)
        g.Add(one)
    c = g.CentreOfMass()
    return g.Mass(), (c.X(), c.Y(), c.Z())


def length_centre(wires) -> tuple[float, tuple[float, float, float]]:
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    g = GProp_GProps()
    for w in wires:
        one = GProp_GProps()
        ms.static(BRepGProp, "LinearProperties")(w, one)
        g.Add(one)
    c = g.CentreOfMass()
    return g.Mass(), (c.X(), c.Y(), c.Z())


def diagonal(shape) -> float:
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib
    box = Bnd_Box()
    for s in (shape if isinstance(shape, (list, tuple)) else [shape]):
        ms.static(BRepBndLib, "Add")(ms.topods(s), box)
    if box.IsVoid():
        return 0.0
    return box.CornerMin().Distance(box.CornerMax())   # (Bnd_Box.Get() is not bound in OCP 8)


def _select(faces: list, sel, diag: float) -> int:
    """The index of the face a selector names: an index, or (type, point)."""
    if isinstance(sel, int):
        if not 0 <= sel < len(faces):
            raise CorpusError(f"face {sel} does not exist (the body has {len(faces)} faces)")
        return sel
    kind, point = sel
    best = sorted((math.dist(area_centre([f])[1], point), i) for i, f in enumerate(faces)
                  if surface_type(f) == kind)
    if not best:
        raise CorpusError(f"no face of type {kind}")
    d, i = best[0]
    if d > 0.05 * diag:
        raise CorpusError(f"the nearest {kind} face to {point} is {d:.3g} away (5% of the body's size "
                          f"is {0.05 * diag:.3g})")
    if len(best) > 1 and best[1][0] < d + 1e-3 * diag:
        raise CorpusError(f"two {kind} faces are about as near to {point} ({d:.3g}, {best[1][0]:.3g})")
    return i


def record(hole: HoleDef, body, removed, loops) -> tuple[tuple, tuple, float]:
    """(types, centre, measure) of what a hole removes, as in HoleDef."""
    if hole.kind == "delivered":
        length, centre = length_centre(loops)
        return (), centre, length
    area, centre = area_centre(removed)
    return tuple(surface_type(f) for f in removed), centre, area


def check_record(hole: HoleDef, got: tuple, diag: float) -> None:
    """Raise CorpusError when what was cut differs from the hole's record."""
    types, centre, measure = got
    problems = []
    if tuple(types) != tuple(hole.types):
        problems.append(f"surface types {list(types)} instead of {list(hole.types)}")
    d = math.dist(centre, hole.centre)
    if d > 1e-4 * diag:
        problems.append(f"centre ({', '.join(f'{x:.6g}' for x in centre)}) is {d:.3g} from the recorded "
                        f"({', '.join(f'{x:.6g}' for x in hole.centre)})")
    if abs(measure - hole.measure) > 1e-3 * abs(hole.measure):
        what = "loop length" if hole.kind == "delivered" else "area"
        problems.append(f"{what} {measure:.7g} instead of {hole.measure:.7g}")
    if problems:
        raise CorpusError(f"hole {hole.name} ({hole.model}, {hole.body}): the model has changed or the "
                          "selection is wrong: " + "; ".join(problems))


def _make_shell(faces):
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Shell
    b, shell = BRep_Builder(), TopoDS_Shell()
    b.MakeShell(shell)
    for f in faces:
        b.Add(shell, f)
    return shell


def _loops(shell) -> list:
    from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
    from OCP.TopAbs import TopAbs_WIRE
    fb = ShapeAnalysis_FreeBounds(shell)
    if not fb.GetOpenWires().IsNull() and ms.sub_shapes(fb.GetOpenWires(), ms_kind("EDGE")):
        raise CorpusError("the free edges of the cut shell do not close into loops")
    w = fb.GetClosedWires()
    return [] if w.IsNull() else ms.sub_shapes(w, TopAbs_WIRE)


def _edge_set(shapes_):
    from OCP.TopExp import TopExp

    from cq_biharmonic.occt.compat import indexed_shape_map
    m = indexed_shape_map()
    for s in shapes_:
        ms.static(TopExp, "MapShapes")(s, ms_kind("EDGE"), m)
    return m


def _prepare(hole: HoleDef, folder=None):
    """Load the body, remove the faces and find the hole's loops (no record check).

    Returns:
        (body, note, removed, shell, holes, hole_loops, diagonal, indices)."""
    from OCP.BRepTools import BRepTools
    from OCP.TopAbs import TopAbs_FACE
    folder = str(folder_or_default(folder))
    try:
        body, note = body_of(hole.model, hole.body, folder)
        faces = ms.sub_shapes(body, TopAbs_FACE)
        diag = diagonal(body)
        idx = [_select(faces, s, diag) for s in hole.faces]
    except CorpusError as e:
        raise CorpusError(f"hole {hole.name} ({hole.model}, {hole.body}): {e}") from None
    if len(set(idx)) != len(idx):
        raise CorpusError(f"hole {hole.name}: a face is selected twice ({idx})")
    removed = [faces[i] for i in idx]
    shell = _make_shell([f for i, f in enumerate(faces) if i not in set(idx)])
    loops = _loops(shell)
    if hole.kind == "delivered":
        hole_loops = sorted(loops, key=lambda w: -length_centre([w])[0])
        holes = [[w] for w in hole_loops]
    else:
        # the loops of the removed region: all their edges are edges of removed faces
        own = _edge_set(removed)
        hole_loops = [w for w in loops if all(own.Contains(e) for e in ms.sub_shapes(w, ms_kind("EDGE")))]
        if not hole_loops:
            raise CorpusError(f"hole {hole.name}: removing faces {idx} leaves no hole")
        if len(removed) == 1 and len(ms.sub_shapes(removed[0], ms_kind("WIRE"))) > 1:
            # a face with inner loops: its outer wire bounds the outer loop
            outer = _edge_set([ms.static(BRepTools, "OuterWire")(removed[0])])
            hole_loops.sort(key=lambda w: not any(outer.Contains(e) for e in ms.sub_shapes(w, ms_kind("EDGE"))))
        else:
            hole_loops.sort(key=lambda w: -length_centre([w])[0])
        holes = [hole_loops]
    return body, note, removed, shell, holes, hole_loops, diag, idx


def cut(hole: HoleDef, folder=None) -> Cut:
    """Cut ``hole`` into its model and check the record.

    Raises:
        CorpusError: the model is missing or unreadable, the selection fails, the cut
            leaves no hole or loops that do not close, or the record does not match.
    """
    from OCP.BRepCheck import BRepCheck_Analyzer
    body, note, removed, shell, holes, hole_loops, diag, _ = _prepare(hole, folder)
    check_record(hole, record(hole, body, removed, hole_loops), diag)
    body_free = free_edges(body)
    volume = None
    if ms.sub_shapes(body, ms_kind("SOLID")) and not body_free:
        from OCP.BRepGProp import BRepGProp
        from OCP.GProp import GProp_GProps
        g = GProp_GProps()
        ms.static(BRepGProp, "VolumeProperties")(body, g)
        volume = abs(g.Mass())
    return Cut(hole, body, shell, holes, removed, volume, len(body_free),
               bool(BRepCheck_Analyzer(body).IsValid()), diagonal(hole_loops), note)


def by_name(name: str) -> HoleDef:
    for h in CORPUS:
        if h.name == name:
            return h
    raise CorpusError(f"no hole named {name!r} in the corpus")


def models_present(folder=None) -> bool:
    """Whether the real models' folder is there (it is not on a user's clone)."""
    return folder_or_default(folder).is_dir()


# --- authoring help ------------------------------------------------------------------------

def list_faces(model: str, body: str, folder=None) -> None:
    """Print every face of a body: index, type, area, centre, loops, and per edge the
    neighbour and the angle between the normals there (0: tangent)."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_WIRE
    from OCP.TopoDS import TopoDS

    from cq_biharmonic.occt.compat import ancestors, indexed_shape_map
    b, note = body_of(model, body, str(folder_or_default(folder)))
    if note:
        print("note:", note)
    faces = ms.sub_shapes(b, TopAbs_FACE)
    fmap = indexed_shape_map()
    for f in faces:
        fmap.Add(f)
    amap = ancestors(b, TopAbs_EDGE, TopAbs_FACE)
    print(f"{len(faces)} faces, diagonal {diagonal(b):.6g}, {len(free_edges(b))} free edges")
    for i, f in enumerate(faces):
        area, c = area_centre([f])
        nb = []
        for e in ms.sub_shapes(f, TopAbs_EDGE):
            if ms.static(BRep_Tool, "Degenerated")(e):
                continue
            others = [ms.static(TopoDS, "Face")(x) for x in amap.FindFromKey(e) if not x.IsSame(f)]
            if not others:
                nb.append("free" if amap.FindFromKey(e).Size() == 1 else "seam")
                continue
            c3 = BRepAdaptor_Curve(e)
            t = 0.5 * (c3.FirstParameter() + c3.LastParameter())
            a = input_angle(f, others[0], e, [t])
            nb.append(f"{fmap.FindIndex(others[0]) - 1}:{a[0]:.0f}")
        print(f"{i:4d} {surface_type(f):15s} area {area:<10.4g} centre ({c[0]:.5g}, {c[1]:.5g}, {c[2]:.5g}) "
              f"loops {len(ms.sub_shapes(f, TopAbs_WIRE))} | " + " ".join(nb))


def normal_on(face, edge, t):
    """The oriented unit normal of ``face`` at the point of ``edge`` at parameter t (through the
    edge's pcurve on the face); None where undefined."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d
    uv = BRepAdaptor_Curve2d(edge, face).Value(t)
    return ms._normal(face, uv.X(), uv.Y())


def input_angle(f1, f2, edge, ts) -> list[float]:
    """The angles (degrees) between two faces' oriented normals along a shared edge."""
    out = []
    for t in ts:
        a, b = normal_on(f1, edge, t), normal_on(f2, edge, t)
        out.append(float("nan") if a is None or b is None else math.degrees(a.Angle(b)))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", nargs="?", help=f"the real models' folder (default {DEFAULT_FOLDER})")
    ap.add_argument("--list", nargs=2, metavar=("MODEL", "BODY"), help="print a body's faces and neighbours")
    ap.add_argument("--record", metavar="NAME", help="print a hole's record as cut now")
    args = ap.parse_args(argv)
    if args.list:
        list_faces(*args.list, folder=args.folder)
        return 0
    if args.record:
        h = by_name(args.record)
        body, _, removed, _, holes, hole_loops, _, idx = _prepare(h, args.folder)
        types, centre, measure = record(h, body, removed, hole_loops)
        print(f"faces {idx}, {sum(len(x) for x in holes)} loop(s): types={types!r}, "
              f"centre=({', '.join(f'{x:.7g}' for x in centre)}), measure={measure:.7g}")
        return 0
    bad = 0
    for h in CORPUS:
        if h.model.startswith(PART) or models_present(args.folder):
            try:
                c = cut(h, args.folder)
                print(f"{h.name:32s} {h.kind:12s} {len(c.removed):2d} faces, {sum(len(x) for x in c.holes)} "
                      f"loop(s), size {c.size:.4g}  {c.read_note[:60]}")
            except CorpusError as e:
                bad += 1
                print(f"{h.name:32s} FAILS: {e}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
