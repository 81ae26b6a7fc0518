"""The report's "Where the screw wears" section: shear work and drive torque per surface class of
the screw (pushing face, trailing face, flight tip, root, shaft, ends), from every finished point's
steady-window loads (`RunStore.wall_regions_frame`, made by `screwdoe.solver._wall_regions`).

Seed 004 found the blade's outer edge (the flight tip facing the housing) worn most; the section
says whether the study agrees, point by point, and flags the points whose parcels do not fit the
flight-housing gap, where the tip's figures come from parcels pressed against it.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from screwdoe.studies._html import HtmlDocument

#: Surface class -> the words the report uses, in table order.
SURFACE_LABELS = {
    "pushing_face": "pushing face",
    "trailing_face": "trailing face",
    "rim": "flight tip (rim)",
    "root": "flight root",
    "shaft": "shaft",
    "end": "flight ends",
}


def surface_loads(regions: pd.DataFrame) -> pd.DataFrame:
    """Per point and surface class: area (m2), shear power (W), torque (N m), shear intensity
    (W/m2), and the surface's shares of the point's area, shear power and torque, and its
    intensity over the whole screw's (``intensity_ratio``).

    Parameters
    ----------
    regions : DataFrame
        One row per (point key, pitch, surface) with ``area``, ``shear_power``, ``torque``.
    """
    per = regions.groupby(["key", "surface"], sort=False)[["area", "shear_power", "torque"]].sum()
    totals = per.groupby(level="key").sum()
    whole = totals.reindex(per.index.get_level_values("key"))
    whole.index = per.index
    per["shear_intensity"] = per["shear_power"] / per["area"]
    per["area_share"] = per["area"] / whole["area"]
    per["shear_share"] = per["shear_power"] / whole["shear_power"].where(whole["shear_power"] > 0)
    per["torque_share"] = per["torque"] / whole["torque"].where(whole["torque"] != 0)
    per["intensity_ratio"] = per["shear_intensity"] / (whole["shear_power"] / whole["area"]).where(
        whole["shear_power"] > 0
    )
    return per.reset_index()


def most_worn(loads: pd.DataFrame) -> pd.Series:
    """Per point key, the surface class with the highest shear intensity."""
    ranked = loads.dropna(subset=["shear_intensity"])
    return ranked.loc[ranked.groupby("key")["shear_intensity"].idxmax()].set_index("key")["surface"]


def inlet_pitch_shares(regions: pd.DataFrame) -> pd.DataFrame:
    """Per point key, the inlet pitch's (pitch 0's) share of the screw's shear power and
    torque (columns ``shear_share``, ``torque_share``)."""
    per = regions.groupby(["key", "pitch"])[["shear_power", "torque"]].sum()
    totals = per.groupby(level="key").sum()
    first = per.xs(0, level="pitch")
    return pd.DataFrame(
        {
            "shear_share": first["shear_power"]
            / totals["shear_power"].where(totals["shear_power"] > 0),
            "torque_share": first["torque"] / totals["torque"].where(totals["torque"] != 0),
        }
    )


def surface_table(loads: pd.DataFrame) -> pd.DataFrame:
    """Across points, per surface class: the median and range of its shares (%) and shear
    intensity, and at how many points it has the screw's highest intensity."""
    worst = most_worn(loads).value_counts()
    rows = {}
    for surface, label in SURFACE_LABELS.items():
        cell = loads[loads["surface"] == surface]
        if not len(cell):
            continue
        rows[label] = {
            "area [%]": 100 * cell["area_share"].median(),
            "shear work [%]": _median_range(100 * cell["shear_share"]),
            "shear intensity [W/m2]": _median_range(cell["shear_intensity"]),
            "intensity / screw mean": _median_range(cell["intensity_ratio"]),
            "torque [%]": _median_range(100 * cell["torque_share"]),
            "most worn at (points)": int(worst.get(surface, 0)),
        }
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("surface")


def _median_range(values: pd.Series) -> str:
    v = values.dropna()
    if not len(v):
        return "n/a"
    return f"{v.median():.3g} ({v.min():.3g} to {v.max():.3g})"


def wear_section(
    doc: HtmlDocument,
    levels: list[tuple[str, pd.DataFrame, list]],
    figures: Path,
    *,
    detail: pd.DataFrame | None = None,
    detail_label: str = "",
) -> None:
    """Write the section.

    Parameters
    ----------
    levels : list of (fidelity name, wall-regions frame, resolution flags)
        One entry per fidelity level with points (the flags of `studies._resolution` at that
        level, whose ``points`` are the design indices whose parcels miss the gap).
    detail : DataFrame, optional
        One point's wall-regions rows, whose per-pitch loads are plotted (the confirmation
        run, else a centre point), described by `detail_label`.
    """
    doc.heading("Where the screw wears")
    levels = [(name, frame, flags) for name, frame, flags in levels if len(frame)]
    if not levels:
        doc.paragraph(
            "No stored result carries per-region screw loads (the evaluator gives none), so "
            "this report cannot say where the wear is.",
            "note",
        )
        return
    doc.paragraph(
        "Shear work rate per surface class of the screw in each point's steady window. The "
        "shear intensity (shear work rate per area) is the wear indicator of seed 004, which "
        "found the blade's outer edge, the flight tip facing the housing, worn most."
    )
    for name, frame, flags in levels:
        loads = surface_loads(frame)
        worst = most_worn(loads)
        n_points = int(loads["key"].nunique())
        n_tip = int((worst == "rim").sum())
        top = worst.value_counts().index[0]
        lines = [
            f"At {n_tip} of {n_points} {name} points the flight tip has the screw's highest "
            "shear intensity"
            + (
                ", as seed 004 found."
                if n_tip == n_points
                else f"; at most of the others it is the {SURFACE_LABELS[top]}."
                if top != "rim"
                else "."
            )
        ]
        inlet = inlet_pitch_shares(frame)
        if len(inlet):
            lines.append(
                f"The inlet pitch carries a median {100 * inlet['shear_share'].median():.0f} % "
                f"of the shear work and {100 * inlet['torque_share'].median():.0f} % of the "
                f"drive torque of the {int(frame['pitch'].max()) + 1} pitches simulated."
            )
        unresolved = _unresolved_points(flags, frame)
        if unresolved:
            lines.append(
                f"At {len(unresolved)} of these points the {name} parcels are not smaller than "
                "the clearance: no particle enters the flight-housing gap, and the tip's loads "
                "come from parcels pressed against it, not from bulk sheared in the gap."
            )
        doc.verdict("warn" if unresolved or n_tip < n_points else "pass", lines[0], lines[1:])
        doc.table(
            surface_table(loads),
            caption=f"Per surface class over the {n_points} {name} points: median (min to "
            "max) of the share of the screw's area, shear work and drive torque, and the "
            "shear intensity",
        )
    if detail is not None and len(detail):
        path = figures / "wear_by_pitch.png"
        _pitch_plot(detail, path)
        doc.figure(
            path,
            f"Shear intensity per pitch and surface class at {detail_label} (pitch 0 is the "
            "inlet; error bars are batch-means standard errors)",
            wide=True,
        )


def _unresolved_points(flags, frame: pd.DataFrame) -> list[int]:
    indices = set(frame["design_index"].dropna().astype(int))
    out = set()
    for flag in flags:
        out.update(i for i in flag.points if i in indices)
    return sorted(out)


def _pitch_plot(cells: pd.DataFrame, path: Path) -> None:
    surfaces = [s for s in SURFACE_LABELS if s in set(cells["surface"])]
    pitches = sorted(cells["pitch"].unique())
    width = 0.8 / len(surfaces)
    fig, ax = plt.subplots(figsize=(8.0, 3.6))
    for k, surface in enumerate(surfaces):
        rows = cells[cells["surface"] == surface].set_index("pitch").reindex(pitches)
        ax.bar(
            np.arange(len(pitches)) + (k - (len(surfaces) - 1) / 2) * width,
            rows["shear_intensity"],
            width,
            yerr=rows.get("shear_intensity_stderr"),
            label=SURFACE_LABELS[surface],
            capsize=2,
        )
    ax.set_xticks(np.arange(len(pitches)), [str(p) for p in pitches])
    ax.set_xlabel("pitch")
    ax.set_ylabel("shear intensity [W/m2]")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.legend(fontsize=8, ncols=3, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
