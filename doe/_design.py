"""The Design: a table of runs in coded units, its factors, and the map to natural units."""

from __future__ import annotations

import io
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, get_args

import numpy as np
import pandas as pd

import screwdoe._validation as _validate

from . import _quality
from ._aliases import LETTERS, AliasTable, alias_table, parse_signed_word, word_order
from ._coding_map import CodingMap
from ._config import CSV_AGREEMENT_RTOL
from ._factor import Factor, as_factors

Units = Literal["coded", "range", "natural"]
UNITS: tuple[str, ...] = get_args(Units)
AugmentKind = Literal["axial", "replicate", "foldover"]
AUGMENT_KINDS: tuple[str, ...] = get_args(AugmentKind)

RUN_COLUMNS = ("std_order", "run_order", "point_type", "block")
CSV_MAGIC = "# screwdoe-design 1"
CODED_PREFIX = "coded:"


def _check_choice(value, choices: Sequence[str], field: str) -> None:
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{field} must be one of {', '.join(map(repr, choices))}, got {value!r}")


def _json_ready(value):
    if isinstance(value, dict):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_ready(v) for v in value]
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def run_order_for(blocks: np.ndarray, randomize: bool, seed) -> np.ndarray:
    """Run order (1..n) per std-order row: blocks in turn; random within a block if asked."""
    n = len(blocks)
    rng = np.random.default_rng(seed) if randomize else None
    order = np.empty(n, dtype=int)
    position = 1
    for b in sorted(set(blocks.tolist())):
        rows = np.flatnonzero(blocks == b)
        if rng is not None:
            rows = rng.permutation(rows)
        for r in rows:
            order[r] = position
            position += 1
    return order


def generated_design(
    factors: Sequence[Factor],
    points: np.ndarray,
    point_type: Sequence[str],
    *,
    kind: str,
    metadata: dict,
    randomize: bool,
    seed,
    block: np.ndarray | None = None,
    coding: CodingMap | None = None,
    natural=None,
) -> Design:
    """The Design a generator returns, with its run order and run options recorded.

    Parameters
    ----------
    factors : sequence of Factor
    points : (n, k) float
        Runs in coded units, in standard order.
    point_type : sequence of str
        Per run.
    kind : str
        Name of the generator.
    metadata : dict
        The generator's own properties; ``"randomize"`` and ``"seed"`` (an int seed, else
        None: a Generator is not JSON) are appended.
    randomize : bool
        Random run order within each block (see :func:`run_order_for`).
    seed : int or numpy.random.Generator, optional
        Passed to ``numpy.random.default_rng``.
    block : (n,) int, optional
        Block per run (default all 1).
    coding : CodingMap, optional
    natural : (n, k) float, optional
        Passed to :class:`Design`.

    Returns
    -------
    Design
    """
    block = np.ones(len(points), dtype=int) if block is None else block
    return Design(
        factors,
        points,
        point_type=point_type,
        block=block,
        run_order=run_order_for(block, randomize, seed),
        kind=kind,
        coding=coding,
        metadata={
            **metadata,
            "randomize": bool(randomize),
            "seed": seed if isinstance(seed, int) else None,
        },
        natural=natural,
    )


def with_center_runs(cube: np.ndarray, center: int, replicates: int):
    """Factorial runs, then `center` centre runs; the whole repeated `replicates` times.

    Returns
    -------
    points : (replicates * (len(cube) + center), k) float
    point_type : list of str
        ``"factorial"`` and ``"center"``.
    """
    one = np.vstack([cube, np.zeros((center, cube.shape[1]))])
    types = ["factorial"] * len(cube) + ["center"] * center
    return np.vstack([one] * replicates), types * replicates


@dataclass(frozen=True)
class DesignSummary:
    """Properties of a design for a model, as printed by ``screwdoe design``.

    Attributes
    ----------
    kind : str
    runs : int
    factors : tuple of str
    model : str
    resolution : int or None
    defining_relation : tuple of str
    aliases : AliasTable or None
    vif : dict of str to float, or None when the model is not estimable
    d_efficiency : float or None
        Percent.
    condition_number : float or None
    note : str
        Why a figure is missing (e.g. the model is not estimable), else empty.
    """

    kind: str
    runs: int
    factors: tuple[str, ...]
    model: str
    resolution: int | None
    defining_relation: tuple[str, ...]
    aliases: AliasTable | None
    vif: dict | None
    d_efficiency: float | None
    condition_number: float | None
    note: str = ""

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out["factors"] = list(self.factors)
        out["defining_relation"] = list(self.defining_relation)
        out["aliases"] = None if self.aliases is None else self.aliases.to_dict()
        return out

    def to_frame(self) -> pd.DataFrame:
        """One row per model term with its VIF (empty if not estimable)."""
        items = [] if self.vif is None else list(self.vif.items())
        return pd.DataFrame(items, columns=["term", "VIF"])


class Design:
    """A designed experiment: runs in coded units, the factors, and the map to natural units.

    Generators (``central_composite``, ``box_behnken``, ...) build designs; the constructor is
    for custom designs.

    Parameters
    ----------
    factors : sequence of Factor
        One per column.
    coded : (n, k) float
        Runs in coded units, in standard order.
    point_type : sequence of str, optional
        Per run: ``"factorial"``, ``"axial"``, ``"center"``, ``"edge"`` (Box-Behnken),
        ``"space-filling"`` (Latin hypercube), ``"baseline"``/``"sweep"`` (one factor at a
        time) or ``"custom"`` (default).
    block : sequence of int, optional
        Block number per run (default all 1).
    run_order : sequence of int, optional
        Position of each standard-order run in the run sequence (a permutation of 1..n;
        default: standard order).
    kind : str
        Name of the generator.
    coding : CodingMap, optional
        Map from coded to factor-range units (default identity).
    metadata : dict, optional
        JSON-ready properties kept with the design (alpha, generators, defining relation, ...).
    natural : (n, k) float, optional
        Natural values of the runs (standard order) when they are primary, e.g. levels typed
        by the user (one factor at a time) or read from a file, so that they stay exactly as
        given; they must agree with `coded` (relative to each half-range, 1e-9). Default:
        decoded from `coded`.

    Notes
    -----
    ``coded`` is in the design's coded units. For every design except an inscribed central
    composite design these equal the factors' coding ``(x - centre) / half_range``
    (:attr:`range_coded`); an inscribed CCD keeps cube points at +-1 and axial points at
    +-alpha (Minitab, seed 004 Table 2) while the axial points sit at the range ends.
    Quality figures (VIF, D-efficiency, condition number) use the factor coding by default,
    i.e. the geometry of the runs as performed.
    """

    def __init__(
        self,
        factors: Sequence[Factor],
        coded,
        *,
        point_type: Sequence[str] | None = None,
        block: Sequence[int] | None = None,
        run_order: Sequence[int] | None = None,
        kind: str = "custom",
        coding: CodingMap | None = None,
        metadata: dict | None = None,
        natural=None,
    ):
        self._factors = as_factors(factors)
        points = np.array(coded, dtype=float)
        k = len(self._factors)
        if points.ndim != 2 or points.shape[1] != k:
            raise ValueError(f"coded must have shape (n, {k}), got {points.shape}")
        if points.shape[0] < 1:
            raise ValueError("coded must hold at least one run, got 0")
        if not np.all(np.isfinite(points)):
            raise ValueError("coded must be finite, got NaN or infinite values")
        n = points.shape[0]
        ptype = np.array(["custom"] * n if point_type is None else list(point_type), dtype=object)
        blk = np.ones(n, dtype=int) if block is None else np.asarray(block, dtype=int)
        order = np.arange(1, n + 1) if run_order is None else np.asarray(run_order, dtype=int)
        for name, arr in (("point_type", ptype), ("block", blk), ("run_order", order)):
            if arr.shape != (n,):
                raise ValueError(f"{name} must have {n} entries, got {arr.shape[0]}")
        if sorted(order.tolist()) != list(range(1, n + 1)):
            raise ValueError(f"run_order must be a permutation of 1..{n}, got {order.tolist()}")
        self._coded = points
        self._coded.setflags(write=False)
        self._point_type = ptype
        self._block = blk
        self._run_order = order
        self._kind = str(kind)
        self._coding = CodingMap.identity() if coding is None else coding
        self._meta = _json_ready(dict(metadata or {}))
        json.dumps(self._meta)  # must be JSON-ready
        decoded = self._decode(self._coded)
        if natural is None:
            self._natural = decoded
        else:
            given = np.array(natural, dtype=float)
            if given.shape != points.shape:
                raise ValueError(f"natural must have shape {points.shape}, got {given.shape}")
            scale = np.array([f.half_range for f in self._factors])
            bad = ~(np.abs(given - decoded) <= CSV_AGREEMENT_RTOL * scale)
            if np.any(bad):
                row, col = np.argwhere(bad)[0]
                raise ValueError(
                    f"natural column {self._factors[col].name} must agree with its coded column, "
                    f"got {given[row, col]!r} vs {decoded[row, col]!r} at std_order {row + 1}"
                )
            self._natural = given
        self._natural.setflags(write=False)

    def _decode(self, coded: np.ndarray) -> np.ndarray:
        ranged = self._coding.to_range(coded)
        return np.column_stack([f.decode(ranged[:, j]) for j, f in enumerate(self._factors)])

    # ----------------------------------------------------------------- basic properties
    @property
    def factors(self) -> tuple[Factor, ...]:
        """The factors, in column order."""
        return self._factors

    @property
    def factor_names(self) -> list[str]:
        """Factor column names."""
        return [f.name for f in self._factors]

    @property
    def kind(self) -> str:
        """Generator name, e.g. ``"central_composite"``."""
        return self._kind

    @property
    def coding(self) -> CodingMap:
        """Map from coded units to factor-range units."""
        return self._coding

    @property
    def metadata(self) -> dict:
        """Copy of the design's properties (alpha, placement, generators, ...)."""
        return json.loads(json.dumps(self._meta))

    @property
    def n_runs(self) -> int:
        """Number of runs."""
        return int(self._coded.shape[0])

    def __len__(self) -> int:
        return self.n_runs

    @property
    def alpha(self) -> float | None:
        """Axial distance in coded units (central composite designs), else None."""
        value = self._meta.get("alpha")
        return None if value is None else float(value)

    @property
    def generators(self) -> tuple[str, ...]:
        """Generators of the fractional (core) factorial, e.g. ``("E=ABCD",)``."""
        return tuple(self._meta.get("generators") or ())

    @property
    def defining_relation(self) -> tuple[str, ...]:
        """Signed words of the defining relation (``I = ...``); empty if none."""
        return tuple(self._meta.get("defining_relation") or ())

    @property
    def resolution(self) -> int | None:
        """Resolution of the (core) fraction: length of the shortest defining word.

        None for designs without a fractional two-level part (full factorials, Box-Behnken,
        Latin hypercube, ...). Plackett-Burman designs of 12, 20, 24, ... runs are
        non-regular and have resolution 3 (main effects partially aliased with interactions).
        """
        words = self.defining_relation
        if words:
            return min(word_order(parse_signed_word(w, len(self._factors))[1]) for w in words)
        value = self._meta.get("resolution")
        return None if value is None else int(value)

    # ------------------------------------------------------------------------ tables
    def _order(self) -> np.ndarray:
        return np.argsort(self._run_order, kind="stable")

    def _frame(self, values: np.ndarray) -> pd.DataFrame:
        idx = self._order()
        frame = pd.DataFrame(
            {
                "std_order": idx + 1,
                "run_order": self._run_order[idx],
                "point_type": self._point_type[idx].astype(str),
                "block": self._block[idx],
            }
        )
        for j, name in enumerate(self.factor_names):
            frame[name] = values[idx, j]
        return frame

    def points(self, units: Units = "coded") -> np.ndarray:
        """Factor values in standard order, shape (n, k).

        Parameters
        ----------
        units : {"coded", "range", "natural"}
            ``"coded"``: the design's coded units. ``"range"``: each factor's coding
            ``(x - centre) / half_range``. ``"natural"``: the factor units.
        """
        _check_choice(units, UNITS, "units")
        if units == "coded":
            return np.array(self._coded)
        if units == "range":
            return self._coding.to_range(self._coded)
        return np.array(self._natural)

    @property
    def coded(self) -> pd.DataFrame:
        """Runs in run order: std_order, run_order, point_type, block, then coded factors."""
        return self._frame(self.points("coded"))

    @property
    def natural(self) -> pd.DataFrame:
        """Runs in run order with the factors in natural units."""
        return self._frame(self.points("natural"))

    @property
    def range_coded(self) -> pd.DataFrame:
        """Runs in run order with each factor coded by its range (-1 = low, +1 = high)."""
        return self._frame(self.points("range"))

    def to_frame(self, units: Units = "natural") -> pd.DataFrame:
        """The run table in the given units (see :meth:`points`)."""
        return self._frame(self.points(units))

    def to_dict(self) -> dict:
        """JSON-ready dict: kind, factors, coding, metadata and the runs (coded and natural)."""
        coded, natural = self.coded, self.natural
        runs = []
        for i in range(self.n_runs):
            row = {
                "std_order": int(coded["std_order"].iloc[i]),
                "run_order": int(coded["run_order"].iloc[i]),
                "point_type": str(coded["point_type"].iloc[i]),
                "block": int(coded["block"].iloc[i]),
            }
            row["coded"] = {n: float(coded[n].iloc[i]) for n in self.factor_names}
            row["natural"] = {n: float(natural[n].iloc[i]) for n in self.factor_names}
            runs.append(row)
        return {
            "kind": self._kind,
            "factors": [f.to_dict() for f in self._factors],
            "coding": self._coding.to_dict(),
            "metadata": self.metadata,
            "runs": runs,
        }

    # ----------------------------------------------------------------------- quality
    def model_matrix(self, model="quadratic", *, units: Units = "range") -> pd.DataFrame:
        """Model matrix (Intercept + terms) in run order.

        Parameters
        ----------
        model : {"linear", "interaction", "quadratic", "cubic"} or sequence of str
            Standard model or term names (:func:`screwdoe.doe.model_terms`).
        units : {"range", "coded", "natural"}
            Units of the factor values (default: factor coding, the geometry as run).

        Returns
        -------
        DataFrame, (n, 1 + p)
        """
        return _quality.model_matrix(self.points(units)[self._order()], self.factor_names, model)

    def vif(self, model="quadratic", *, units: Units = "range") -> pd.Series:
        """Variance inflation factor of each model term (see :func:`screwdoe.doe._quality.vif`).

        Raises
        ------
        ValueError
            If the model is not estimable with this design.
        """
        return _quality.vif(self.model_matrix(model, units=units))

    def d_efficiency(self, model="quadratic", *, units: Units = "range") -> float:
        """D-efficiency in percent, ``100 det(X'X)^(1/p) / n``; 0 if not estimable."""
        return _quality.d_efficiency(self.model_matrix(model, units=units))

    def condition_number(self, model="quadratic", *, units: Units = "range") -> float:
        """Condition number ``max eig(X'X) / min eig(X'X)``; infinite if not estimable."""
        return _quality.condition_number(self.model_matrix(model, units=units))

    def aliases(self, max_order: int | None = None) -> AliasTable:
        """Defining relation and alias chains of the two-level factorial (core) part.

        Parameters
        ----------
        max_order : int, optional
            Highest interaction order listed (default: all orders up to 10 factors, else 3).

        Returns
        -------
        AliasTable

        Raises
        ------
        ValueError
            If the design has no two-level factorial part, or is a non-regular fraction
            (Plackett-Burman of 12, 20, 24, ... runs: partial aliasing, no alias chains).
        """
        k = len(self._factors)
        if max_order is None:
            max_order = k if k <= 10 else 3
        if not isinstance(max_order, int) or not 1 <= max_order <= k:
            raise ValueError(f"max_order must be an integer in 1..{k}, got {max_order!r}")
        if k > len(LETTERS):
            raise ValueError(f"aliases need at most {len(LETTERS)} lettered factors, got {k}")
        if self._meta.get("regular") is False:
            raise ValueError(
                f"aliases need a regular fraction; this {self._kind} design with "
                f"{self.n_runs} runs is non-regular (partial aliasing)"
            )
        if self.generators and self._meta.get("defining_relation") is None:
            raise ValueError(
                f"aliases need the defining relation; with {len(self.generators)} generators "
                "it is too large to enumerate"
            )
        cube = self._coded[self._point_type == "factorial"]
        if cube.shape[0] == 0 or not np.all(np.isin(np.abs(cube), (1.0,))):
            raise ValueError(
                f"aliases need a two-level factorial part; this {self._kind} design has none"
            )
        words = [parse_signed_word(w, k) for w in self.defining_relation]
        return alias_table(words, self.factor_names, max_order)

    def summary(self, model="quadratic") -> DesignSummary:
        """Runs, resolution, aliases, VIF, D-efficiency and condition number for `model`."""
        note = ""
        try:
            table = self.aliases()
        except ValueError:
            table = None
        try:
            vifs = {k: float(v) for k, v in self.vif(model).items()}
            deff = self.d_efficiency(model)
            cond = self.condition_number(model)
        except ValueError as exc:
            vifs, deff, cond, note = None, None, None, str(exc)
        return DesignSummary(
            kind=self._kind,
            runs=self.n_runs,
            factors=tuple(self.factor_names),
            model=model if isinstance(model, str) else " + ".join(model),
            resolution=self.resolution,
            defining_relation=self.defining_relation,
            aliases=table,
            vif=vifs,
            d_efficiency=deff,
            condition_number=cond,
            note=note,
        )

    # ---------------------------------------------------------------------- files
    def to_csv(self, path) -> Path:
        """Write the design as CSV with a JSON metadata header.

        The first line is ``# screwdoe-design 1``; the second is ``#`` followed by JSON with
        the kind, factors (name, low, high, unit), coding and metadata (alpha, placement,
        generators, defining relation, ...). Then one row per run in run order: std_order,
        run_order, point_type, block, the natural factor columns (named by the factors), and
        the coded columns (``coded:<name>``), all with full float precision.

        Parameters
        ----------
        path : str or Path

        Returns
        -------
        Path
        """
        path = Path(path)
        header = {
            "kind": self._kind,
            "factors": [f.to_dict() for f in self._factors],
            "coding": self._coding.to_dict(),
            "metadata": self._meta,
        }
        table = self.natural
        coded = self.coded
        for name in self.factor_names:
            table[CODED_PREFIX + name] = coded[name].to_numpy()
        with path.open("w", encoding="utf-8", newline="") as fh:
            fh.write(CSV_MAGIC + "\n")
            fh.write("# " + json.dumps(header, sort_keys=True) + "\n")
            table.to_csv(fh, index=False, float_format=None)
        return path

    @classmethod
    def from_csv(cls, path) -> Design:
        """Read a design written by :meth:`to_csv`.

        Raises
        ------
        FileNotFoundError
            If `path` does not exist.
        ValueError
            If the file has no screwdoe header, misses columns, or its natural columns do not
            agree with its coded columns (edited by hand?).
        """
        path = Path(path)
        text = path.read_text(encoding="utf-8")
        lines = text.splitlines()
        if len(lines) < 3 or lines[0].strip() != CSV_MAGIC or not lines[1].startswith("#"):
            raise ValueError(f"design file must start with {CSV_MAGIC!r}, got {str(path)!r}")
        try:
            header = json.loads(lines[1][1:])
        except json.JSONDecodeError as exc:
            raise ValueError(f"design file header must be JSON, got error {exc}") from None
        factors = [Factor.from_dict(f) for f in header["factors"]]
        # pandas < 3 parses floats exactly only with float_precision="round_trip" (the pandas 3
        # default, where the argument is deprecated)
        exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
        body = pd.read_csv(io.StringIO("\n".join(lines[2:])), **exact)
        names = [f.name for f in factors]
        needed = list(RUN_COLUMNS) + names + [CODED_PREFIX + n for n in names]
        missing = [c for c in needed if c not in body.columns]
        if missing:
            raise ValueError(f"design file columns must include {needed}, missing {missing}")
        body = body.sort_values("std_order", kind="stable")
        if body["std_order"].tolist() != list(range(1, len(body) + 1)):
            raise ValueError("design file std_order must be 1..n, got gaps or repeats")
        coded = body[[CODED_PREFIX + n for n in names]].to_numpy(dtype=float)
        given = body[names].to_numpy(dtype=float)
        try:
            design = cls(
                factors,
                coded,
                point_type=body["point_type"].astype(str).tolist(),
                block=body["block"].to_numpy(dtype=int),
                run_order=body["run_order"].to_numpy(dtype=int),
                kind=header.get("kind", "custom"),
                coding=CodingMap.from_dict(header["coding"]),
                metadata=header.get("metadata", {}),
                natural=given,
            )
        except ValueError as exc:
            raise ValueError(f"design file {str(path)!r}: {exc}") from None
        return design

    def equals(self, other: Design) -> bool:
        """True if both designs have the same factors, runs, order, blocks, coding, metadata."""
        return (
            isinstance(other, Design)
            and self._factors == other._factors
            and self._kind == other._kind
            and self._coding == other._coding
            and np.array_equal(self._coded, other._coded)
            and np.array_equal(self._natural, other._natural)
            and np.array_equal(self._point_type, other._point_type)
            and np.array_equal(self._block, other._block)
            and np.array_equal(self._run_order, other._run_order)
            and self._meta == other._meta
        )

    def __repr__(self) -> str:
        return (
            f"Design(kind={self._kind!r}, runs={self.n_runs}, factors={self.factor_names}, "
            f"resolution={self.resolution})"
        )

    # --------------------------------------------------------------------- augment
    def augment(
        self,
        kind: AugmentKind,
        *,
        alpha="rotatable",
        center: int = 0,
        replicates: int = 1,
        factor: str | None = None,
        new_block: bool = True,
        randomize: bool = False,
        seed=None,
    ) -> Design:
        """A new design with runs added (sequential experimentation).

        Parameters
        ----------
        kind : {"axial", "replicate", "foldover"}
            ``"axial"``: add 2k axial points at +-alpha and `center` centre points to a
            two-level factorial, giving a central composite design. ``"replicate"``: append
            `replicates` copies of every run. ``"foldover"``: append the factorial runs with
            the signs of all factors (``factor=None``) or of one factor reversed; the
            defining relation keeps only the words the fold leaves unchanged.
        alpha : {"rotatable", "orthogonal", "spherical", "face"} or float
            Axial distance for ``"axial"`` (see :func:`doe.central_composite`; computed from
            the existing factorial runs).
        center : int
            Centre points added with the axial runs.
        replicates : int
            Copies added by ``"replicate"``.
        factor : str, optional
            Factor name or letter to fold on (``"foldover"``); None folds all factors.
        new_block : bool
            Put the added runs in new block(s).
        randomize : bool
            Randomise the run order of the added runs within their block(s).
        seed : int or numpy.random.Generator, optional
            Passed to ``numpy.random.default_rng`` for the randomisation.

        Returns
        -------
        Design

        Raises
        ------
        ValueError
            Unknown kind, an ``"axial"`` or ``"foldover"`` request on a design without
            two-level factorial runs, or bad counts.
        """
        _check_choice(kind, AUGMENT_KINDS, "kind")
        k = len(self._factors)
        meta = dict(self._meta)
        next_block = int(self._block.max()) + 1
        ptype_cube = self._point_type == "factorial"
        if kind == "replicate":
            replicates = _validate.positive_int("replicates", replicates)
            new_pts = np.vstack([self._coded] * replicates)
            new_type = np.concatenate([self._point_type] * replicates)
            span = next_block - int(self._block.min())
            new_blk = np.concatenate(
                [
                    self._block + (r + 1) * span if new_block else self._block
                    for r in range(replicates)
                ]
            )
            meta["replicates"] = int(meta.get("replicates", 1)) + replicates
            new_kind, coding = self._kind, self._coding
        else:
            cube = self._coded[ptype_cube]
            if cube.shape[0] == 0 or not np.all(np.abs(cube) == 1.0):
                raise ValueError(
                    f"augment {kind!r} needs two-level factorial runs; this {self._kind} "
                    "design has none"
                )
            if kind == "axial":
                if "axial" in set(self._point_type.tolist()):
                    raise ValueError("augment 'axial' needs a design without axial runs")
                center = _validate.positive_int("center", center, minimum=0)
                if not self._coding.is_identity:
                    raise ValueError("augment 'axial' needs a design in factor coding")
                from ._central_composite import axial_distance, axial_points

                n_center_old = int(np.sum(self._point_type == "center"))
                a = axial_distance(
                    alpha,
                    k=k,
                    n_factorial=cube.shape[0],
                    n_center_cube=n_center_old,
                    n_center_axial=center,
                    blocked=new_block,
                )
                new_pts = np.vstack([axial_points(k, a), np.zeros((center, k))])
                new_type = np.array(["axial"] * (2 * k) + ["center"] * center, dtype=object)
                new_blk = np.full(len(new_pts), next_block if new_block else 1, dtype=int)
                meta.update(
                    {"alpha": a, "placement": "circumscribed", "augmented_from": self._kind}
                )
                if isinstance(alpha, str):
                    meta["alpha_rule"] = alpha
                new_kind, coding = "central_composite", self._coding
            else:  # foldover
                if factor is None:
                    flip = np.ones(k, dtype=bool)
                else:
                    flip = np.zeros(k, dtype=bool)
                    flip[self._factor_index(factor)] = True
                new_pts = np.where(flip, -cube, cube)
                new_type = np.array(["factorial"] * len(cube), dtype=object)
                new_blk = np.full(len(cube), next_block if new_block else 1, dtype=int)
                flip_mask = sum(1 << i for i in range(k) if flip[i])
                kept = []
                for w in self.defining_relation:
                    sign, mask = parse_signed_word(w, k)
                    if word_order(mask & flip_mask) % 2 == 0:
                        kept.append(w)
                meta["defining_relation"] = kept
                if meta.get("generators"):
                    # the generators described the fraction before the fold, not the result
                    meta["generators_before_foldover"] = meta["generators"]
                    meta["generators"] = []
                if factor is None and meta.get("resolution") == 3:
                    # a full foldover makes main effects (odd) orthogonal to every two-factor
                    # interaction (even), so a non-regular resolution-III design becomes IV
                    meta["resolution"] = 4
                meta["foldover"] = "all" if factor is None else self.factor_names[flip.argmax()]
                new_kind, coding = self._kind, self._coding
        points = np.vstack([self._coded, new_pts])
        if kind == "replicate":
            new_natural = np.vstack([self._natural] * replicates)
        else:
            new_natural = self._decode(new_pts)
        natural = np.vstack([self._natural, new_natural])
        ptype = np.concatenate([self._point_type, new_type])
        block = np.concatenate([self._block, new_blk])
        added = run_order_for(new_blk, randomize, seed) + self.n_runs
        order = np.concatenate([self._run_order, added])
        return Design(
            self._factors,
            points,
            point_type=ptype,
            block=block,
            run_order=order,
            kind=new_kind,
            coding=coding,
            metadata=meta,
            natural=natural,
        )

    def _factor_index(self, factor: str) -> int:
        names = self.factor_names
        if factor in names:
            return names.index(factor)
        if isinstance(factor, str) and len(factor) == 1 and factor in LETTERS[: len(names)]:
            return LETTERS.index(factor)
        raise ValueError(f"factor must be a factor name or letter of {names}, got {factor!r}")
