"""cq_biharmonic.files.read_shape accepts what OCCT reads and says what it skipped."""
import warnings
from pathlib import Path

import pytest
from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
from OCP.TopAbs import TopAbs_FACE

from cq_biharmonic import ReadWarning
from cq_biharmonic.files import read_shape, write_shape
from cq_biharmonic.occt.compat import shapes

REAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "real-models"


@pytest.fixture
def box():
    return BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Shape()


@pytest.mark.parametrize("isolated", [False, True])
def test_a_brep_file_with_a_line_after_the_root_shape(box, tmp_path, isolated):
    """OCCT's own tools end some BREP files with an extra line ("0") after the root shape."""
    path = write_shape(box, tmp_path / "box.brep")
    path.write_bytes(path.read_bytes().rstrip() + b"\n0\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(shapes(read_shape(path, isolated=isolated), TopAbs_FACE)) == 6


@pytest.mark.parametrize("isolated", [False, True])
def test_a_step_file_with_an_entity_that_fails_to_load(box, tmp_path, isolated):
    """An entity OCCT cannot load (here one with a parameter missing, referenced by nothing)
    is skipped: the box is read, and a ReadWarning names the file and the entity's fault."""
    path = write_shape(box, tmp_path / "box.step")
    text = path.read_text()
    text = text.replace("ENDSEC;\nEND-ISO", "#99999 = AXIS2_PLACEMENT_3D('',#1);\nENDSEC;\nEND-ISO", 1)
    path.write_text(text)
    with pytest.warns(ReadWarning, match=r"box\.step: 1 entity of the STEP file failed to load and was skipped"):
        shape = read_shape(path, isolated=isolated)
    assert len(shapes(shape, TopAbs_FACE)) == 6


def test_a_step_file_whose_every_shape_fails_is_still_refused(tmp_path):
    from cq_biharmonic import FillError
    path = tmp_path / "bad.step"
    path.write_text("ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((''),'2;1');\nFILE_NAME('','',(''),(''),'','','');\n"
                    "FILE_SCHEMA(('AUTOMOTIVE_DESIGN'));\nENDSEC;\nDATA;\n#1 = CARTESIAN_POINT('',(0.,0.));\n"
                    "#2 = MANIFOLD_SOLID_BREP('',#3);\nENDSEC;\nEND-ISO-10303-21;\n")
    with pytest.raises(FillError):
        read_shape(path, isolated=False)


@pytest.mark.skipif(not REAL.is_dir(), reason="the real models of ../shared/data are not here (a user's clone)")
@pytest.mark.parametrize("name, skipped", [("ec_exhaust-A.stp", 12), ("ec_turbine-A.stp", 7),
                                           ("Ball.brep", 0), ("hammer.brep", 0)])
def test_real_files_that_occt_reads(name, skipped):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        shape = read_shape(REAL / name)
    notes = [str(w.message) for w in caught if issubclass(w.category, ReadWarning)]
    assert len(shapes(shape, TopAbs_FACE)) > 10
    assert len(notes) == (1 if skipped else 0)
    if skipped:
        assert f"{skipped} entities" in notes[0]
