"""An end-to-end study with the real DEM solver (no stand-in): `run_study` with
`simulate_conveyor` at fidelity smoke on the seed 002 screw (periodic, 2 pitches), then the report.

Cost: a smoke point of this screw (47-49 parcels, 4 revolutions) takes about 3 s of CPU with one
numba thread and a warm cache (engine at c1e68bb). Two numba threads took 42 s of CPU and 85 s of
wall time for the same point at load 10, and a different mass flow (0.778 vs 0.810 kg/s), so
every design point runs on one thread (screwdoe.studies._plan.POINT_THREADS, part of its key):
`screwdoe run --workers 2` and `LocalPool(1, threads_per_worker=1)` here.

Checks: every report section exists, the numbers in the report are the store's, the regression
summary equals an independent least-squares fit of the stored values, the flows are physically
plausible (volumetric efficiency in (0.05, 1.05)) and the power rises with the wall friction
(seed 002 Fig. 4c); `screwdoe status`, polled while the runner writes, only grows.
"""

import math
import os
import re
import signal
import subprocess
import sys
import time
from html.parser import HTMLParser

import numpy as np
import pytest

from screwdoe.studies._campaign import run_study
from screwdoe.studies._runner import LocalPool
from screwdoe.studies._spec import parse_spec
from screwdoe.studies._store import RunStore

_SPEC = """
name = "smoke-{name}"
description = "seed 002 screw at smoke fidelity, real solver"
fidelity = "smoke"
mode = "periodic"
seed = 0

[geometry]
screw_diameter = "160mm"
shaft_diameter = "70mm"
pitch = "75mm"
clearance = "5mm"
length = "150mm"

[material]
name = "limestone-powder"

[operating]
speed_rpm = 180
fill_level = 0.5

{factors}

[design]
{design}

[responses]
mass_flow = {{ unit = "kg/s", surrogate = "{model}" }}
power = {{ unit = "W", surrogate = "{model}" }}

[[goals]]
response = "mass_flow"
goal = "max"
low = 0.1
high = 3.0

[confirmation]
enabled = {confirmation}
"""

_SPEED = """[[factors]]
name = "speed_rpm"
field = "operating.speed_rpm"
low = 120
high = 240
unit = "rpm"
"""

_WALL_FRICTION = """
[[factors]]
name = "wall_friction"
field = "material.wall_friction"
low = 0.1
high = 0.5
"""

# 5 points: speed 120 / 150 / ... / 240 rpm at fill 0.5, linear fit, no confirmation run (enough
# points that a status poll sees the campaign part-way)
SMALL = _SPEC.format(
    name="5pt",
    factors=_SPEED,
    design='type = "ff"\nlevels = 5',
    model="linear",
    confirmation="false",
)
# 2^2 + centre over speed and wall friction, main effects (2 error DF), confirmation on. Not fill:
# smoke's 25 mm parcels, two across this screw's channel, pour to about 0.65 of its free volume
# at most, so a fill factor would measure how far the pour falls short rather than the fill.
FULL = _SPEC.format(
    name="ff22c",
    factors=_SPEED + _WALL_FRICTION,
    design='type = "ff"\nlevels = 2\ncenter = 1',
    model="linear",
    confirmation="true",
)

SECTIONS = (
    "Study summary",
    "Design",
    "Results",
    "Response: mass_flow [kg/s]",
    "Response: power [W]",
    "Model summary",
    "Analysis of variance",
    "Regression equation in natural units",
    "Optimisation",
    "Confirmation run",
    "Where the screw wears",
    "Run metadata",
)


class _Tables(HTMLParser):
    """Every <table> of a page: caption and rows of cell texts."""

    def __init__(self):
        super().__init__()
        self.tables, self._cell, self._in_caption = [], None, False

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables.append({"caption": "", "rows": []})
        elif tag == "tr":
            self.tables[-1]["rows"].append([])
        elif tag in ("td", "th"):
            self._cell = ""
        elif tag == "caption":
            self._in_caption = True

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self.tables[-1]["rows"][-1].append(self._cell)
            self._cell = None
        elif tag == "caption":
            self._in_caption = False

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data
        elif self._in_caption:
            self.tables[-1]["caption"] += data


def _tables(page: str) -> list[list[dict]]:
    """Every table of the page as rows of {header: cell}."""
    parser = _Tables()
    parser.feed(page)
    out = []
    for table in parser.tables:
        header, *rows = table["rows"]
        out.append((table["caption"], [dict(zip(header, row, strict=True)) for row in rows]))
    return out


def _table(page: str, caption_start: str) -> list[dict]:
    return next(rows for caption, rows in _tables(page) if caption.startswith(caption_start))


def _run(tmp_path, text):
    pool = LocalPool(workers=1, threads_per_worker=1)
    try:
        outcome = run_study(parse_spec(text), tmp_path, pool, progress=False)
    finally:
        pool.close()
    with RunStore(tmp_path, readonly=True) as store:
        design = store.points_frame("design")
        everything = store.points_frame(None)
    return outcome, design, everything


def _check_report_equals_store(out, spec_text, design, everything):
    page = (out / "report.html").read_text()
    for section in SECTIONS:
        assert section in page, section
    spec = parse_spec(spec_text)
    # results table: every stored response value and error, as the report prints them (6 g)
    results = {int(r["design index"]): r for r in _table(page, "Responses with batch-means")}
    assert set(results) == set(design["design_index"])
    for _, point in design.iterrows():
        row = results[int(point["design_index"])]
        assert row["status"] == "done"
        headers = {
            "mass_flow": "mass flow [kg/s]",
            "mass_flow_stderr": "mass flow s.e. [kg/s]",
            "power": "power [W]",
            "power_stderr": "power s.e. [W]",
            "wall_time": "wall time [s]",
        }
        for name, header in headers.items():
            assert row[header] == f"{point[name]:.6g}", name
    # model summary: R-sq equals an independent least-squares fit of the stored values
    factors = [f.name for f in spec.factors]
    X = np.column_stack([np.ones(len(design))] + [design[n].to_numpy(float) for n in factors])
    for response in ("mass_flow", "power"):
        y = design[response].to_numpy(float)
        beta, *_ = np.linalg.lstsq(X, y, rcond=None)
        r2 = 1 - np.sum((y - X @ beta) ** 2) / np.sum((y - y.mean()) ** 2)
        summary = _model_summary(page, response)
        assert float(summary["R-sq (%)"]) == pytest.approx(100 * r2, abs=0.005)  # 2 decimals
        assert int(summary["n"]) == len(design)
    # run metadata: the total wall time is the store's
    meta = next(
        {r["item"]: r["value"] for r in rows}
        for _, rows in _tables(page)
        if rows and rows[0].get("item") == "fidelity"
    )
    assert meta["fidelity"] == "smoke"
    total = everything.loc[everything["role"] == "design", "wall_time"].sum()
    assert re.search(r"total (\d+)", meta["wall time per point (s)"]).group(1) == f"{total:.0f}"
    # physics: the DEM flow is a plausible fraction of the theoretical capacity
    assert (design["mass_flow"] > 0).all() and (design["power"] > 0).all()
    eta = design["volumetric_efficiency"]
    assert ((eta > 0.05) & (eta < 1.05)).all(), eta.tolist()
    return page


def _model_summary(page: str, response: str) -> dict:
    start = re.search(rf'<h2 id="s\d+">Response: {response} ', page).start()  # not the contents
    return _table(page[start:], "Model summary")[0]


_STATUS = re.compile(
    r"study (\S+): (\d+)/(\d+) design points done, (\d+) running, (\d+) pending, (\d+) failed"
)


def _status(out) -> tuple[int, ...] | None:
    """`screwdoe status DIR` in its own process: (done, total, running, pending, failed)."""
    result = subprocess.run(
        [sys.executable, "-m", "screwdoe.studies.cli", "status", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    if result.returncode == 2 and "file not found" in result.stderr:
        return None  # the runner has not created the store yet
    assert result.returncode == 0, result.stderr
    match = _STATUS.search(result.stdout)
    assert match, result.stdout
    return tuple(int(g) for g in match.groups()[1:])


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """`screwdoe run` of the 5-point study in a subprocess (2 workers, real solver), with
    `screwdoe status` polled while it writes."""
    root = tmp_path_factory.mktemp("smoke")
    spec, out = root / "smoke.toml", root / "out"
    spec.write_text(SMALL)
    runner = subprocess.Popen(
        [sys.executable, "-m", "screwdoe.studies.cli", "run", str(spec), "--out", str(out),
         "--workers", "2", "--no-progress"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )  # fmt: skip
    polls = []
    try:
        deadline = time.time() + 1800
        while runner.poll() is None and time.time() < deadline:
            state = _status(out)
            if state is not None:
                polls.append(state)
            time.sleep(0.5)
        stdout, stderr = runner.communicate(timeout=60)
    finally:
        if runner.poll() is None:
            os.killpg(runner.pid, signal.SIGKILL)
            runner.wait(30)
    assert runner.returncode == 0, stderr[-2000:]
    polls.append(_status(out))
    with RunStore(out, readonly=True) as store:
        design = store.points_frame("design")
        everything = store.points_frame(None)
        progress = store.progress()
    return {
        "out": out,
        "stdout": stdout,
        "polls": polls,
        "design": design,
        "everything": everything,
        "progress": progress,
    }


def test_smoke_study_through_screwdoe_run_with_the_real_solver(cli_run):
    design, out = cli_run["design"], cli_run["out"]
    assert "study smoke-5pt: 5 points done, 0 failed" in cli_run["stdout"]
    assert design["speed_rpm"].tolist() == [120.0, 150.0, 180.0, 210.0, 240.0]
    assert (design["status"] == "done").all()
    page = _check_report_equals_store(out, SMALL, design, cli_run["everything"])
    assert "Confirmation is off in the study file." in page
    # the optimum (mass flow max) reaches the fitted line's maximum over the range (independent
    # lstsq of the stored values; either end, or anywhere when the slope is 0)
    slope, intercept = np.polyfit(design["speed_rpm"], design["mass_flow"], 1)
    best = max(intercept + slope * 120.0, intercept + slope * 240.0)
    predicted = {r["response"]: r for r in _table(page, "Predictions with")}["mass_flow"]
    assert float(predicted["mean"]) == pytest.approx(best, rel=1e-4)
    # the stored records are the solver's: smoke preset, periodic, its speed, the point's seed
    with RunStore(out, readonly=True) as store:
        for _, point in design.iterrows():
            result = store.point(point["key"])["result"]
            assert (result["fidelity"], result["mode"], result["seed"]) == ("smoke", "periodic", 0)
            assert result["mass_flow"] == point["mass_flow"] and result["n_particles"] > 10


def test_status_read_while_the_runner_writes_only_grows(cli_run):
    polls, progress = cli_run["polls"], cli_run["progress"]
    planned = [p for p in polls if p[1] > 0]
    assert planned, polls
    done = [p[0] for p in planned]
    failed = [p[4] for p in planned]
    assert done == sorted(done) and failed == sorted(failed)  # counts only grow
    for d, total, running, pending, f in planned:
        # "running" counts submitted points (the runner submits all at once), not busy workers
        assert total == 5 and d + running + pending + f == total
    # the reader saw the campaign in progress, not only before and after
    assert any(0 < p[0] < 5 for p in planned), polls
    # the last reading is the store's
    assert planned[-1] == (
        progress.done,
        progress.total,
        progress.running,
        progress.pending,
        progress.failed,
    )
    assert progress.done == 5 and progress.failed == 0


def test_full_smoke_study_with_confirmation_on_the_real_solver(tmp_path):
    outcome, design, everything = _run(tmp_path, FULL)
    assert outcome.done == 5 + 1 and outcome.failed == 0
    _check_report_equals_store(tmp_path, FULL, design, everything)
    page = (tmp_path / "report.html").read_text()
    # confirmation: the simulated value in the report is the stored confirmation point's
    confirmation = everything[everything["role"] == "confirmation"].iloc[0]
    rows = {r["response"]: r for r in _table(page, "Predicted versus simulated")}
    simulated = float(rows["mass_flow"]["simulated"])
    assert simulated == pytest.approx(confirmation["mass_flow"], rel=1e-5)
    assert math.isfinite(float(rows["mass_flow"]["rel_error_pct"]))
    # where the wear is: one most-worn surface per design point, and the per-pitch figure
    wear = {r["surface"]: r for r in _table(page, "Per surface class over the")}
    assert sum(int(r["most worn at (points)"]) for r in wear.values()) == len(design)
    assert sum(float(r["area [%]"]) for r in wear.values()) == pytest.approx(100.0, abs=1e-3)
    assert "Shear intensity per pitch and surface class at the confirmation run" in page
    # seed 002 Fig. 4c: the drive power rises with the wall friction (least squares on the store)
    X = np.column_stack([np.ones(len(design)), design["speed_rpm"], design["wall_friction"]])
    beta, *_ = np.linalg.lstsq(X, design["power"].to_numpy(float), rcond=None)
    assert beta[2] > 0, beta
