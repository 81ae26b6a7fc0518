"""C and Structured Text export: compile and run the C, evaluate the ST, match Python."""

from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest
from rs_published_data import CHEM_FACTORS, SEED004_FACTORS, chem_react, seed004_eq7_frame

from screwdoe.surrogate import ResponseSurface
from screwdoe.surrogate._codegen import (
    c_identifier,
    c_source,
    hull_facets,
    st_identifier,
    st_source,
)
from screwdoe.surrogate._extrapolation import design_region


@pytest.fixture(scope="module")
def seed004_rs():
    frame = seed004_eq7_frame(noise=0.05, seed=3)
    return ResponseSurface("quadratic", response_unit="t/h").fit(
        frame, "mass_flow_tph", SEED004_FACTORS
    )


def _points(rs, n, seed=0, margin=0.0):
    rng = np.random.default_rng(seed)
    lo, hi = rs.data_min_, rs.data_max_
    span = hi - lo
    return lo - margin * span + (1 + 2 * margin) * span * rng.uniform(size=(n, len(lo)))


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_c_matches_python_to_1e12(tmp_path, seed004_rs):
    rs = seed004_rs
    rs.to_c(tmp_path / "model.c")
    k = len(rs.factor_names_)
    args = ", ".join(f"x[{i}]" for i in range(k))
    main = (
        "#include <stdio.h>\n"
        f"double mass_flow_tph_predict({', '.join('double' for _ in range(k))}, int *);\n"
        "int main(void) {\n"
        f"  double x[{k}]; int oor;\n"
        "  while (1) {\n"
        f'    for (int i = 0; i < {k}; ++i) if (scanf("%lf", &x[i]) != 1) return 0;\n'
        f"    double y = mass_flow_tph_predict({args}, &oor);\n"
        '    printf("%.17g %d\\n", y, oor);\n  }\n}\n'
    )
    (tmp_path / "main.c").write_text(main)
    exe = tmp_path / "model"
    subprocess.run(["cc", "-std=c99", "-O2", "-Wall", "-Werror", "-o", str(exe),
                    str(tmp_path / "model.c"), str(tmp_path / "main.c")], check=True)  # fmt: skip
    pts = _points(rs, 500, margin=0.1)
    stdin = "\n".join(" ".join(f"{v:.17g}" for v in row) for row in pts)
    out = subprocess.run([str(exe)], input=stdin, capture_output=True, text=True, check=True)
    rows = [line.split() for line in out.stdout.strip().splitlines()]
    got = np.array([float(r[0]) for r in rows])
    flags = np.array([int(r[1]) for r in rows])
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expected = rs.predict(pts).mean
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    outside = np.any((pts < rs.data_min_) | (pts > rs.data_max_), axis=1)
    in_hull = design_region(rs).contains(_coded(rs, pts))
    # 1 outside the fitted box, 2 inside it but outside the design runs' hull, 0 in the hull
    np.testing.assert_array_equal(flags == 1, outside)
    np.testing.assert_array_equal(flags == 2, ~outside & ~in_hull)
    np.testing.assert_array_equal(flags == 0, in_hull)
    assert outside.any() and (flags == 2).any() and (flags == 0).any()


def _inside_points(rs, n, seed=0):
    """Random convex combinations of the runs (natural units): inside the hull by construction."""
    rng = np.random.default_rng(seed)
    runs = np.asarray(rs.coded_, dtype=float)
    weights = rng.dirichlet(np.ones(len(runs)), size=n)
    centre = np.array([c.centre for c in rs.factors_])
    half = np.array([c.half_range for c in rs.factors_])
    return centre + half * (weights @ runs)


def _coded(rs, pts):
    """Points in the model's coded units, (x - centre) / half_range per factor."""
    centre = np.array([c.centre for c in rs.factors_])
    half = np.array([c.half_range for c in rs.factors_])
    return (np.asarray(pts, dtype=float) - centre) / half


def test_hull_facets_are_the_design_regions_boundary(seed004_rs):
    """Every run satisfies every facet (within the tolerance), and each facet passes through
    at least k runs (a supporting hyperplane of the hull, not any plane)."""
    facets = hull_facets(seed004_rs)
    runs = np.asarray(seed004_rs.coded_, dtype=float)
    k = runs.shape[1]
    assert facets.shape[1] == k + 1 and len(facets) >= k + 1
    np.testing.assert_allclose(np.linalg.norm(facets[:, :-1], axis=1), 1.0, rtol=1e-12)
    values = runs @ facets[:, :-1].T + facets[:, -1]
    assert values.max() <= 1e-9
    on_facet = (np.abs(values) <= 1e-9).sum(axis=0)
    assert on_facet.min() >= k


def test_comments_give_every_input_and_the_output_its_unit(seed004_rs):
    rs = seed004_rs
    c_text, st_text = c_source(rs), st_source(rs)
    assert "Returns mass_flow_tph [t/h]" in c_text
    assert "mass_flow_tph : LREAL; (* mass_flow_tph [t/h] *)" in st_text
    for name, coding in zip(rs.factor_names_, rs.factors_, strict=True):
        assert coding.unit  # the seed 004 factors all carry one
        assert re.search(rf"/\* {name} \[{re.escape(coding.unit)}\], fitted range", c_text)
        assert re.search(rf"{name} : LREAL; \(\* {name} \[{re.escape(coding.unit)}\]", st_text)


# --------------------------------------------------------------------- a tiny ST evaluator

_TOKEN = re.compile(r"\s*(?:(\d+\.\d*(?:[Ee][-+]?\d+)?)|([A-Za-z_]\w*)|(:=|<=|>=|[-+*/()<>;]))")


def _tokens(text):
    pos, out = 0, []
    text = text.strip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        assert m, f"unexpected ST text at {text[pos : pos + 20]!r}"
        out.append(m.group(1) or m.group(2) or m.group(3))
        pos = m.end()
    return out


class _Eval:
    """Recursive-descent evaluator for the ST subset the generator emits (no eval())."""

    def __init__(self, tokens, env):
        self.t, self.i, self.env = tokens, 0, env

    def peek(self):
        return self.t[self.i] if self.i < len(self.t) else None

    def take(self):
        self.i += 1
        return self.t[self.i - 1]

    def expr(self):  # or-expression
        v = self.cmp()
        while self.peek() == "OR":
            self.take()
            r = self.cmp()
            v = bool(v) or bool(r)
        return v

    def cmp(self):
        v = self.add()
        if self.peek() in ("<", ">"):
            op, r = self.take(), self.add()
            v = v < r if op == "<" else v > r
        return v

    def add(self):
        v = self.mul()
        while self.peek() in ("+", "-"):
            op, r = self.take(), self.mul()
            v = v + r if op == "+" else v - r
        return v

    def mul(self):
        v = self.atom()
        while self.peek() in ("*", "/"):
            op, r = self.take(), self.atom()
            v = v * r if op == "*" else v / r
        return v

    def atom(self):
        tok = self.take()
        if tok == "(":
            v = self.expr()
            assert self.take() == ")"
            return v
        if tok == "-":
            return -self.atom()
        if re.fullmatch(r"\d+\.\d*(?:[Ee][-+]?\d+)?", tok):
            return float(tok)
        return self.env[tok]


def run_st(source, inputs):
    body = source.split("END_VAR")[-1].replace("END_FUNCTION_BLOCK", "")
    env = dict(inputs)
    for stmt in body.split(";"):
        if not stmt.strip():
            continue
        toks = _tokens(stmt)
        assert toks[1] == ":="
        ev = _Eval(toks[2:], env)
        env[toks[0]] = ev.expr()
        assert ev.peek() is None
    return env


def test_structured_text_structure_and_evaluation(tmp_path, seed004_rs):
    rs = seed004_rs
    rs.to_structured_text(tmp_path / "model.st")
    src = (tmp_path / "model.st").read_text()
    assert src.startswith("FUNCTION_BLOCK FB_mass_flow_tph\n")
    assert src.rstrip().endswith("END_FUNCTION_BLOCK")
    var_input = re.search(r"VAR_INPUT\n(.*?)END_VAR", src, re.S).group(1)
    assert re.findall(r"^\s*(\w+) : LREAL;", var_input, re.M) == rs.factor_names_
    var_output = re.search(r"VAR_OUTPUT\n(.*?)END_VAR", src, re.S).group(1)
    assert re.findall(r"^\s*(\w+) : (\w+);", var_output, re.M) == [
        ("mass_flow_tph", "LREAL"), ("out_of_range", "BOOL"),
        ("outside_design", "BOOL")]  # fmt: skip
    # every coded coefficient appears as a 17-digit literal
    literals = {float(x) for x in re.findall(r"\d\.\d{16}E[-+]\d\d", src)}
    for b in rs.params_:
        assert float(f"{abs(b):.16E}") in literals
    pts = np.vstack([_points(rs, 40, seed=1, margin=0.1), _inside_points(rs, 10, seed=2)])
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expected = rs.predict(pts).mean
    in_hull = design_region(rs).contains(_coded(rs, pts))
    assert in_hull.any() and not in_hull.all()
    for row, y, inside in zip(pts, expected, in_hull, strict=True):
        env = run_st(src, dict(zip(rs.factor_names_, row, strict=True)))
        assert env["mass_flow_tph"] == pytest.approx(y, rel=1e-12)
        outside = bool(np.any((row < rs.data_min_) | (row > rs.data_max_)))
        assert env["out_of_range"] is outside
        assert env["outside_design"] is (not inside)


def test_identifiers_are_sanitised(tmp_path):
    assert c_identifier("speed rpm") == "speed_rpm"
    assert c_identifier("2x") == "f_2x"
    assert c_identifier("double") == "double_in"
    assert st_identifier("D__shaft_") == "D_shaft"
    assert st_identifier("Time") == "Time_IN"  # TIME is an IEC 61131-3 data type
    rs = ResponseSurface("quadratic").fit(chem_react(), "Yield", CHEM_FACTORS, blocks="Block")
    rs.to_structured_text(tmp_path / "chem.st")
    src = (tmp_path / "chem.st").read_text()
    assert "Time_IN : LREAL;" in src
    env = run_st(src, {"Time_IN": 86.0, "Temp": 176.0})
    assert env["Yield"] == pytest.approx(rs.predict({"Time": 86.0, "Temp": 176.0}).mean[0],
                                         rel=1e-12)  # fmt: skip


def test_negative_centre_and_bounds_in_st():
    import pandas as pd
    from rs_published_data import Factor

    rng = np.random.default_rng(3)
    t = rng.uniform(-40, -10, 12)
    frame = pd.DataFrame({"temp_c": t, "y": 1 + 0.02 * t + 0.001 * t**2 + rng.normal(0, 0.01, 12)})
    rs = ResponseSurface("quadratic").fit(frame, "y", [Factor("temp_c", -40, -10)])
    src = st_source(rs)
    assert "(temp_c + 2.5000000000000000E+01)" in src and "- -" not in src
    env = run_st(src, {"temp_c": -22.0})
    assert env["y"] == pytest.approx(rs.predict({"temp_c": -22.0}).mean[0], rel=1e-12)
    assert env["out_of_range"] is False
    assert env["outside_design"] is False  # one factor: the hull is the fitted range
    assert "same as out_of_range" in src
