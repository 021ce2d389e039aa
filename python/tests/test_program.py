"""The binding against the program `tubedem` (registered with ctest only
when the program is built): a bending curve computed from Python equals
`tubedem bend`'s, and fit/diagnose return the program's JSON report."""
import numpy as np
import pytest

import tubedem
from tubedem import errors

from conftest import program_or_skip


def test_bend_curve_equals_the_program(tmp_path):
    program_or_skip()
    out = tmp_path / "cu200.csv"
    tubedem.run_program("bend", "--table2", 0, "--travel", 10, "--quiet", "-o", out)
    cli = tubedem.Measurement.read(out, require_end=True)
    assert len(cli) == 1
    test = cli.tests[0]

    # what `tubedem bend --table2 0 --travel 10` does (src/cli/cmd_bend.c):
    # Table 2's set 0, travel 10 mm, a sample every min(travel / 200, 0.05 mm),
    # the accelerated mode, the model of the set's parameters, rate 1 mm/s
    set0 = tubedem.to_dict(tubedem.bend_def(table2=0).bending)
    del set0["struct_size"]
    model = tubedem.Model(**set0)
    r = tubedem.bend(table2=0, max_travel=10e-3, unload_travel=-1, sample_travel=5e-5,
                     accelerated=True, model=model, test_rate=1e-3)
    assert len(r.samples) == test["n"] > 150
    # the file holds 10 significant digits: 5e-10 of each value
    np.testing.assert_allclose(r.displacement, test["displacement"], rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(r.force, test["force"], rtol=1e-9, atol=1e-9 * r.force.max())
    # and the curve is the physical one: docs/validation.md gives the
    # accelerated Cu200-12.9 run a peak of 187.0 N at 6.44 mm, then the
    # collapse of the buckled joints (the force falls below half the peak)
    assert r.result["peak_force"] == pytest.approx(187.0, rel=0.01)
    assert r.result["peak_travel"] == pytest.approx(6.44e-3, abs=0.1e-3)
    assert r.force[-1] < 0.5 * r.result["peak_force"]


def test_fit_returns_the_report(tmp_path):
    program_or_skip()
    data = tmp_path / "none.csv"
    # a small synthetic file: one test per span, loading only
    tubedem.run_program("generate", "--cause", "none", "--seed", 3, "--per-span", 1,
                        "--no-unload", "--travel", 5, "--step", 0.1, "-o", data)
    rep = tubedem.fit(data, starts=0, evals=40, seed=1)
    # the report is the program's JSON, and the model file it wrote agrees
    kb = rep["parameters"]["kb_N_m"]["value"]
    assert rep["model_file"].bending["kb"] == pytest.approx(kb, rel=1e-9)
    # the generator's truth is kb = 2.45e5 N/m (src/cli/cmd_generate.c); the
    # initial slopes of two tests under 0.5 N of noise fix it to well
    # inside 2 % (its standard error is about 0.1 %)
    assert kb == pytest.approx(2.45e5, rel=0.02)
    # residuals at the noise level (0.5 N): nothing systematic left
    assert 0.3 < rep["rmse"] < 0.7
    assert [t["name"] for t in rep["tests"]] == ["s200_1", "s300_1"]
    assert all(t["r2"] > 0.99 for t in rep["tests"])


def test_program_failure_raises_with_its_message(tmp_path):
    program_or_skip()
    with pytest.raises(errors.ProgramError) as e:
        tubedem.fit(tmp_path / "missing.csv")
    assert e.value.status == 1
    assert "missing.csv" in str(e.value)
    with pytest.raises(errors.ProgramError) as e:
        tubedem.run_program("bend", "--table2", 12, "-o", tmp_path / "x.csv")
    assert e.value.status == 2 and "--table2 12: expected 0..9" in str(e.value)
