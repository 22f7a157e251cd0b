"""Property test: random holes on spheres, tori and lofted (B-spline) bodies.

Hypothesis draws a body, a polygon (1 to 12 sides, 1 side = a circle, 2 sides = a
lens of two arcs; convex, or concave with radii drawn per vertex) of random size,
rotation and offset, and a direction; the hole is cut as samples.cut does (the
body's shell split by a prism along the direction, the faces inside removed).
Then ``fill_holes(shell, strict=True)`` must either

* return one valid closed solid (test_fill.check_closed_valid_solid) whose gap and
  normal angle along every hole edge, measured independently
  (test_fill.boundary_figures), are within the package's default tolerances, or
* raise ``FillError``,

and never raise anything else, crash, hang (each example has a time limit) or
change the input (test_fill.fingerprint).

The CI run is small and reproducible (``derandomize``); set
``CQB_HYPOTHESIS_EXAMPLES=300`` for a longer run (``CQB_HYPOTHESIS_SEED`` to draw a
different, random sequence instead, ``CQB_HYPOTHESIS_SIZE_SCALE=1.6`` for larger
holes).  Needs CadQuery to build the bodies.
"""
from __future__ import annotations

import math
import os
import signal
import time
from collections import Counter

import pytest

cq = pytest.importorskip("cadquery", reason="the random bodies are built with CadQuery (not installed here)")
hypothesis = pytest.importorskip("hypothesis", reason="hypothesis is not installed")
from hypothesis import HealthCheck, assume, given, note, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import cq_biharmonic as cqb  # noqa: E402
from cq_biharmonic.app import samples  # noqa: E402

from test_fill import assert_g1, boundary_figures, check_closed_valid_solid, fingerprint, free_edges  # noqa: E402

EXAMPLES = int(os.environ.get("CQB_HYPOTHESIS_EXAMPLES", "25"))
SEED = os.environ.get("CQB_HYPOTHESIS_SEED")
#: Stretch the largest hole sizes (within each body's limits) for a harsher run.
SIZE_SCALE = float(os.environ.get("CQB_HYPOTHESIS_SIZE_SCALE", "1"))
EXAMPLE_TIME_LIMIT_S = 180      # a hang, not a slow fill: fills here take 0.2 to 10 s
#: The fill replaces the removed region by a fair patch; for the sizes drawn here the
#: volume stays within a few percent of the intact body's (a flipped or wild patch does not).
VOLUME_RTOL = 0.08

#: Outcomes of the examples run in this session (reported by the long run).
OUTCOMES: Counter = Counter()


# --------------------------------------------------------------------------- bodies

def sphere():
    return cq.Solid.makeSphere(10, angleDegrees1=-90)


def torus():
    return cq.Solid.makeTorus(10, 4)


def lofted():
    """A closed lofted body: circles and an ellipse at four heights (B-spline side face)."""
    wp = (cq.Workplane("XY").circle(5).workplane(offset=5).ellipse(7, 5.5)
          .workplane(offset=5).circle(6).workplane(offset=5).circle(4))
    return wp.loft(ruled=False, combine=True).val()


BODIES = {"sphere": sphere, "torus": torus, "loft": lofted}
_CACHE: dict = {}


def body(name):
    if name not in _CACHE:
        _CACHE[name] = BODIES[name]()
    return _CACHE[name]


# --------------------------------------------------------------------------- holes

@st.composite
def holes(draw):
    name = draw(st.sampled_from(sorted(BODIES)))
    n = draw(st.integers(1, 12))
    concave = draw(st.booleans()) if n >= 4 else False
    phase = draw(st.floats(0, 2 * math.pi))
    if name == "sphere":
        size = draw(st.floats(0.8, min(9.0, 5.0 * SIZE_SCALE)))
        theta = draw(st.floats(0, math.pi))          # polar angle: poles and the seam are fair game
        phi = draw(st.floats(0, 2 * math.pi))
        d = (math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta))
        origin, length = (0.0, 0.0, 0.0), 30.0
    elif name == "torus":
        size = draw(st.floats(0.6, min(3.7, 2.6 * SIZE_SCALE)))
        phi = draw(st.floats(0, 2 * math.pi))        # around the axis
        psi = draw(st.floats(0, 2 * math.pi))        # around the tube: outer, top, inner (saddle) side
        radial = (math.cos(phi), math.sin(phi), 0.0)
        d = (math.cos(psi) * radial[0], math.cos(psi) * radial[1], math.sin(psi))
        origin, length = (10 * radial[0], 10 * radial[1], 0.0), 7.0
    else:
        size = draw(st.floats(0.6, min(3.8, 2.5 * SIZE_SCALE)))
        phi = draw(st.floats(0, 2 * math.pi))
        z = draw(st.floats(4.0, 11.0))
        d = (math.cos(phi), math.sin(phi), 0.0)
        origin, length = (0.0, 0.0, z), 30.0
    radii = [size] * max(n, 1)
    if concave:
        depth = draw(st.floats(0.25, 0.6))
        radii = [size * (1 - depth * draw(st.floats(0.3, 1.0))) if k % 2 else size for k in range(n)]
    jitter = [draw(st.floats(-0.25, 0.25)) * 2 * math.pi / n for _ in range(n)] if n >= 3 else [0.0] * n
    offset = (draw(st.floats(-0.5, 0.5)), draw(st.floats(-0.5, 0.5)))
    return dict(body=name, n=n, concave=concave, size=size, phase=phase, dir=d, origin=origin,
                length=length, radii=radii, jitter=jitter, offset=offset)


def tool(h):
    d = cq.Vector(*h["dir"])
    ref = cq.Vector(0, 0, 1) if abs(d.z) < 0.9 else cq.Vector(1, 0, 0)
    xdir = ref.cross(d).normalized()
    wp = cq.Workplane(cq.Plane(origin=cq.Vector(*h["origin"]), xDir=xdir, normal=d))
    ox, oy = h["offset"]
    n, s = h["n"], h["size"]
    if n == 1:
        sk = wp.center(ox, oy).circle(s)
    elif n == 2:
        a, b = s, s * 0.55
        c, sn = math.cos(h["phase"]), math.sin(h["phase"])

        def r(x, y):
            return (ox + c * x - sn * y, oy + sn * x + c * y)
        sk = wp.moveTo(*r(-a, 0)).threePointArc(r(0, b), r(a, 0)).threePointArc(r(0, -b), r(-a, 0)).close()
    else:
        pts = []
        for k in range(n):
            ang = h["phase"] + 2 * math.pi * k / n + h["jitter"][k]
            pts.append((ox + h["radii"][k] * math.cos(ang), oy + h["radii"][k] * math.sin(ang)))
        sk = wp.polyline(pts).close()
    return sk.extrude(h["length"]).val()


def make_case(h):
    """(open shell, intact volume), or None when the cut does not make a hole (the tool
    misses the body, or OCCT's Boolean fails: not the package's business)."""
    solid = body(h["body"])
    try:
        s = samples.cut("random", solid, tool(h))
    except Exception:
        return None
    if not free_edges(s.shell.wrapped) or not s.removed:
        return None
    return s.shell, s.volume


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout(f"an example took longer than {EXAMPLE_TIME_LIMIT_S} s (a hang?)")


_settings = dict(max_examples=EXAMPLES, deadline=None, database=None, print_blob=True,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                        HealthCheck.data_too_large])
if SEED is None:
    _settings["derandomize"] = True


@settings(**_settings)
@given(h=holes())
def test_random_hole_fills_or_fails_cleanly(h):
    note(repr(h))
    case = make_case(h)
    assume(case is not None)
    shell, volume = case
    before = fingerprint(shell.wrapped)
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(EXAMPLE_TIME_LIMIT_S)
    t0 = time.perf_counter()
    try:
        res = cqb.fill_holes(shell, strict=True)
    except cqb.FillError as e:
        OUTCOMES["FillError: " + str(e).split(":")[0][:70]] += 1
        assert str(e), "a FillError without a message"
        res = None
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    note(f"fill took {time.perf_counter() - t0:.1f} s")
    assert fingerprint(shell.wrapped) == before, "the input shell changed"
    if res is None:
        return
    check_closed_valid_solid(res, volume, VOLUME_RTOL)
    assert_g1(boundary_figures(shell, res), h["body"])
    OUTCOMES["filled"] += 1


if SEED is not None:
    test_random_hole_fills_or_fails_cleanly = hypothesis.seed(int(SEED))(test_random_hole_fills_or_fails_cleanly)


def test_zz_outcomes():
    """What the property test's examples did (printed, visible with -s): the random holes
    are all fillable (smooth bodies, simple loops), so most must fill; a regression that
    makes them fail with FillError (which the property itself accepts) shows here.  (All
    25 filled when this was written.)"""
    print("\nproperty test outcomes:", dict(OUTCOMES))
    total = sum(OUTCOMES.values())
    if total:
        assert OUTCOMES["filled"] >= 0.8 * total, dict(OUTCOMES)
