"""`screwdoe export`: C, ST and runtime JSON from a model file; bad input exits 2."""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

from screwdoe.studies.cli import main

CSV = """u,v,y
-1,-1,3.1
1,-1,5.2
-1,1,2.0
1,1,6.1
0,0,4.4
0,0,4.6
0,0,4.5
-1.4142,0,2.9
1.4142,0,6.0
0,-1.4142,4.2
0,1.4142,4.1
"""


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    d = tmp_path_factory.mktemp("export")
    (d / "runs.csv").write_text(CSV)
    argv = ["fit", str(d / "runs.csv"), "--response", "y", "--factor", "u", "--factor", "v",
            "--no-plots", "--out", str(d)]  # fmt: skip
    assert main(argv) == 0
    return d / "y.json"


def _python_prediction(model, u, v):
    from screwdoe.surrogate import ResponseSurface

    return ResponseSurface.load(model).predict({"u": u, "v": v}).mean[0]


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_export_c_compiles_and_matches(model, tmp_path, capsys):
    out = tmp_path / "y_model.c"
    assert main(["export", str(model), "--format", "c", "--out", str(out), "--name", "ymod"]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    (tmp_path / "main.c").write_text(
        "#include <stdio.h>\ndouble ymod(double, double, int *);\n"
        # ymod runs before o is read: C leaves the order of printf's arguments unspecified
        "int main(void) { int o = -1; double y = ymod(0.3, -0.7, &o);\n"
        'printf("%.17g %d\\n", y, o); return 0; }\n'
    )
    exe = tmp_path / "a.out"
    subprocess.run(["cc", "-std=c99", "-o", str(exe), str(out), str(tmp_path / "main.c")],
                   check=True)  # fmt: skip
    value, flag = subprocess.run([str(exe)], capture_output=True, text=True,
                                 check=True).stdout.split()  # fmt: skip
    assert float(value) == pytest.approx(_python_prediction(model, 0.3, -0.7), rel=1e-12)
    assert flag == "0"


def test_export_st_and_json_defaults(model, capsys):
    assert main(["export", str(model), "--format", "st"]) == 0
    st = model.with_name("y.st")
    assert capsys.readouterr().out.strip() == f"wrote {st}"
    text = st.read_text()
    assert text.startswith("FUNCTION_BLOCK FB_y") and "u : LREAL;" in text
    assert main(["export", str(model), "--format", "json"]) == 0
    rt_path = model.with_name("y.runtime.json")
    doc = json.loads(rt_path.read_text())
    assert "data" not in doc and doc["model_type"] == "response_surface"
    from screwdoe.surrogate import runtime

    assert runtime.load(rt_path).predict({"u": 0.2, "v": 0.1}) == pytest.approx(
        _python_prediction(model, 0.2, 0.1), rel=1e-13
    )


def test_export_bad_inputs_exit_2(model, tmp_path, capsys):
    bogus = tmp_path / "bogus.json"
    bogus.write_text(json.dumps({"format": "something-else"}))
    assert main(["export", str(bogus), "--format", "c"]) == 2
    assert "must have format 'screwdoe-surrogate'" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "missing.json"), "--format", "c"]) == 2
    assert "file not found" in capsys.readouterr().err
    assert main(["export", str(model), "--format", "pdf"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "invalid choice" in err
    edited = json.loads(model.read_text())
    edited["constant"] += 1.0
    tampered = tmp_path / "tampered.json"
    tampered.write_text(json.dumps(edited))
    assert main(["export", str(tampered), "--format", "c"]) == 2
    assert "coefficients must match a refit" in capsys.readouterr().err


@pytest.mark.parametrize(
    "u, v, outside",
    [
        (0.5, 0.5, False),
        (1.0, 1.0, False),  # a factorial run, on the hull
        # the octagon's edge from (1.4142, 0) to (1, 1) is u + 0.41421 v = 1.41421
        (1.15, 0.5, False),  # 1.357 < 1.414
        (1.25, 0.5, True),  # 1.457 > 1.414: inside the fitted box, outside the design
        (1.3, 1.3, True),  # the box's corner, never sampled by the rotatable CCD
        (2.0, 0.0, True),  # outside the fitted range too
    ],
)
def test_runtime_json_checks_the_region_the_design_supports(model, u, v, outside, capsys):
    """The runs are a rotatable CCD: its convex hull is the octagon of the factorial and axial
    points, smaller than the fitted box [-1.4142, 1.4142]^2."""
    out = model.with_name("y.region.runtime.json")
    assert main(["export", str(model), "--format", "json", "--out", str(out)]) == 0
    from screwdoe.surrogate import runtime

    assert runtime.load(out).outside_design({"u": u, "v": v}) is outside


def test_outside_design_needs_an_exported_region(model):
    from screwdoe.surrogate import runtime

    with pytest.raises(ValueError, match="outside_design needs a model file with a design_region"):
        runtime.load(model).outside_design({"u": 0.0, "v": 0.0})
