"""The corpus of real holes (``benchmarks/real_corpus.py``) loads as recorded.

* The definition is well formed: unique names, known kinds, groups of 3 to 10 faces,
  at least 40 holes, every kind present.
* For the real models (``../shared/data/real-models`` beside the repository; absent on a
  user's clone, where those tests skip): every hole's model reads, its faces are
  selected and the removal matches the recorded surface types, area centre and area, and
  leaves an open shell whose hole loops are made of the removed faces' edges.
* The parts modelled in ``benchmarks/parts.py`` (build123d) build into valid closed
  solids, and their holes cut into valid open shells whose only free edges are the
  hole's loops.  A changed record is noticed.

No fill is run here (``benchmarks/bench_real.py`` does that).
"""
from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import pytest
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import _measure as ms  # noqa: E402
import real_corpus as rc  # noqa: E402

MODEL_HOLES = [h for h in rc.CORPUS if not h.model.startswith(rc.PART)]
PART_HOLES = [h for h in rc.CORPUS if h.model.startswith(rc.PART)]
needs_models = pytest.mark.skipif(not rc.models_present(),
                                  reason=f"the real models' folder {rc.DEFAULT_FOLDER} is absent (it is not "
                                         "part of the repository)")


def _hole_edges(c):
    return [e for h in c.holes for w in h for e in ms.sub_shapes(w, TopAbs_EDGE) if not ms._degenerated(e)]


def test_definition_is_well_formed():
    names = [h.name for h in rc.CORPUS]
    assert len(names) == len(set(names)), "hole names repeat"
    assert len(rc.CORPUS) >= 40
    kinds = {h.kind for h in rc.CORPUS}
    assert set(rc.KINDS) - {"delivered"} <= kinds, kinds
    for h in rc.CORPUS:
        assert h.kind in rc.KINDS, h.name
        assert h.description, h.name
        if h.kind == "group":
            assert 3 <= len(h.faces) <= 10, h.name
        elif h.kind == "delivered":
            assert not h.faces, h.name
        else:
            assert len(h.faces) == 1, h.name
        assert len(h.types) == len(h.faces), h.name
    parts = {h.model for h in PART_HOLES}
    assert {rc.PART + p for p in ("mouse", "bottle", "bracket", "blade")} <= parts


def _check_cut(c):
    hole = c.hole
    edges = _hole_edges(c)
    assert edges, hole.name
    own = rc._edge_set(c.removed) if c.removed else None
    if own is not None:
        assert all(own.Contains(e) for e in edges), f"{hole.name}: a hole edge is not an edge of a removed face"
    # the cut shell's free edges are the hole's and the intact body's own
    assert len(rc.free_edges(c.shell)) == len(edges) + (c.body_free_edges if hole.kind != "delivered" else 0)
    assert len(ms.sub_shapes(c.shell, TopAbs_FACE)) + len(c.removed) == len(ms.sub_shapes(c.body, TopAbs_FACE))
    if hole.kind == "ring":
        assert len(c.holes) == 1 and len(c.holes[0]) >= 2, f"{hole.name}: a ring hole has two loops or more"
    assert c.size > 0


def _valid_open_shell(c) -> bool:
    """BRepCheck's verdict on the cut shell; a band (a hole of two loops or more) may split
    the shell into pieces, which BRepCheck calls not connected: then each piece, as a shell
    of its own, must be valid."""
    if BRepCheck_Analyzer(c.shell).IsValid():
        return True
    if len(c.holes[0]) < 2:
        return False
    faces = ms.sub_shapes(c.shell, TopAbs_FACE)
    amap = ms.edge_faces(c.shell)
    parent = list(range(len(faces)))

    def root(i):
        while parent[i] != i:
            i = parent[i]
        return i
    for k in range(1, amap.Extent() + 1):
        near = [j for f in amap.FindFromIndex(k) for j in range(len(faces)) if faces[j].IsSame(f)]
        for j in near[1:]:
            parent[root(j)] = root(near[0])
    pieces = {}
    for i in range(len(faces)):
        pieces.setdefault(root(i), []).append(faces[i])
    return len(pieces) > 1 and all(BRepCheck_Analyzer(rc._make_shell(p)).IsValid() for p in pieces.values())


@needs_models
@pytest.mark.parametrize("model", sorted({h.model for h in MODEL_HOLES}))
def test_real_model_holes_cut_as_recorded(model):
    """Every hole of the model: selection, record (types, centre, area) and the cut shell."""
    for hole in (h for h in MODEL_HOLES if h.model == model):
        c = rc.cut(hole)   # raises CorpusError naming the hole when the record does not match
        _check_cut(c)
        if c.volume is not None:
            assert c.volume > 0


@needs_models
def test_models_the_corpus_uses_are_there():
    for model in {h.model for h in MODEL_HOLES}:
        assert (rc.DEFAULT_FOLDER / model).is_file(), model


@pytest.fixture(scope="module")
def build123d():
    return pytest.importorskip("build123d", reason="build123d is not installed (the modelled parts need it)")


@pytest.mark.parametrize("part", ["mouse", "bottle", "bracket", "blade"])
def test_parts_build_into_valid_solids(build123d, part):
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    import parts
    s = parts.build(part)
    assert BRepCheck_Analyzer(s).IsValid()
    assert not rc.free_edges(s)
    g = GProp_GProps()
    ms.static(BRepGProp, "VolumeProperties")(s, g)
    assert g.Mass() > 0


@pytest.mark.parametrize("hole", PART_HOLES, ids=[h.name for h in PART_HOLES])
def test_part_holes_cut_into_valid_open_shells(build123d, hole):
    c = rc.cut(hole)
    _check_cut(c)
    assert c.body_free_edges == 0 and c.volume and c.volume > 0
    assert _valid_open_shell(c), f"{hole.name}: the cut shell is not valid"
    assert len(rc.free_edges(c.shell)) == len(_hole_edges(c))


def test_a_changed_record_is_noticed(build123d):
    hole = rc.by_name("bracket_corner")
    moved = dataclasses.replace(hole, centre=(hole.centre[0] + 1.0, *hole.centre[1:]))
    with pytest.raises(rc.CorpusError, match="bracket_corner.*centre"):
        rc.cut(moved)
    retyped = dataclasses.replace(hole, types=("Torus",))
    with pytest.raises(rc.CorpusError, match="surface types"):
        rc.cut(retyped)
    resized = dataclasses.replace(hole, measure=hole.measure * 1.01)
    with pytest.raises(rc.CorpusError, match="area"):
        rc.cut(resized)


def test_a_selector_far_from_any_face_is_refused(build123d):
    hole = rc.by_name("bracket_corner")
    lost = dataclasses.replace(hole, faces=(("Sphere", (500.0, 0.0, 0.0)),))
    with pytest.raises(rc.CorpusError, match="nearest Sphere face"):
        rc.cut(lost)


def test_a_missing_models_folder_is_named(tmp_path):
    with pytest.raises(rc.CorpusError, match="no such model file"):
        rc.cut(MODEL_HOLES[0], tmp_path)
    assert not rc.models_present(tmp_path / "absent")
