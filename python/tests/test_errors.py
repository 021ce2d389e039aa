"""Bad arguments raise with the library's own message (which argument,
its value, what was expected) and change nothing."""
import numpy as np
import pytest

import tubedem
from tubedem import errors


def test_bad_argument_raises_with_its_message():
    # the C library's sentence, verbatim (src/core's argument checks)
    with pytest.raises(errors.InvalidArgumentError) as e:
        tubedem.JointLaw("linear", kb=-3)
    assert str(e.value) == "kb = -3 N/m: expected a finite value >= 0"
    assert e.value.status == tubedem.lib.TUBEDEM_E_INVALID
    assert e.value.status_name == "invalid argument"
    assert isinstance(e.value, ValueError)  # catchable as the built-in


def test_world_refusal_changes_nothing():
    w = tubedem.World()
    law = tubedem.JointLaw("combined")
    w.add_tube(law)
    with pytest.raises(ValueError, match=r"^wall = -1 m: expected a finite value > 0$"):
        w.add_tube(law, wall=-1)
    assert len(w.tubes()) == 1
    with pytest.raises(ValueError, match="dt"):
        w.dt = -1.0
    assert w.dt == 1e-6


def test_bend_def_names_the_field():
    with pytest.raises(errors.InvalidArgumentError, match="span"):
        tubedem.bend(span=-0.2)
    with pytest.raises(TypeError, match="tubedem_bend_def has no field 'spam'"):
        tubedem.bend_def(spam=1)


def test_files_name_file_and_line(tmp_path):
    with pytest.raises(errors.FileError, match="no/such/file.csv"):
        tubedem.Measurement.read(tmp_path / "no/such/file.csv")
    text = ("# tubedem-measurement 1\n# outer_diameter_mm = 16\n# wall_mm = 1.49\n"
            "# youngs_modulus_Pa = 3e9\n# mass_per_m_kg = 0.1\n# support_radius_mm = 10\n"
            "# plunger_radius_mm = 10\n"
            "test,span_mm,rate_mm_s,displacement_mm,force_N\n"
            "a,200,1,0,0\na,200,1,0.1,zwei\n")
    with pytest.raises(errors.ParseError, match=r"^mine.csv:10: "):
        tubedem.Measurement.parse(text, "mine.csv")
    with pytest.raises(errors.ParseError, match=r"m.model"):
        tubedem.Model.parse("# tubedem-model 1\nkb_N_m = lots\n", "m.model")


def test_arrays_of_the_wrong_kind():
    w = tubedem.World()
    t = w.add_tube("linear", n_segments=3)
    with pytest.raises(ValueError, match="3 tubedem.dtype"):
        t.segments(out=np.zeros(4, tubedem.dtype("tubedem_body_state")))
    with pytest.raises(TypeError, match="tubedem_body_state"):
        t.set_segments(np.zeros((3, 13)))
    bad = t.segments()
    bad["pos"][1] = np.nan
    with pytest.raises(ValueError):
        t.set_segments(bad)
    assert np.isfinite(t.segments()["pos"]).all()
