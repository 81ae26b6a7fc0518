"""Code generation for controllers: a C99 function and an IEC 61131-3 Structured Text block.

Both evaluate the fitted surface exactly as ``ResponseSurface.predict`` does (average over
blocks): code each input, ``c_i = (x_i - centre_i) / half_range_i``, then
``y = b0 + sum_j b_j * prod c_i^p_ij`` with the coded coefficients printed to 17 significant
digits (round-trip exact for float64). Comments give every input's and the output's unit.

Two region checks come with the value. The fitted range is the bounding box of the runs. The
region the design supports is smaller: the convex hull of the runs in coded units
(`screwdoe.surrogate._extrapolation.DesignRegion`; an inscribed central composite design leaves the
corners of its box unsampled). It is written as the hull's facets, ``n_f . c + e_f <= 0`` for
every facet f (unit normals, coded units), a point being outside when some facet exceeds
`HULL_ATOL`. Runs that span fewer dimensions than the factors have no such facets; the box is
then the only check and the comments say so.

- C: ``*out_of_range`` is 0 inside the hull, 1 outside the fitted range, 2 inside the fitted
  range but outside the hull.
- Structured Text: ``out_of_range`` is TRUE outside the fitted range, ``outside_design`` TRUE
  outside the hull (and so also outside the fitted range).
"""

from __future__ import annotations

import keyword
import re
from pathlib import Path

import numpy as np

from ._extrapolation import HULL_ATOL

_C_KEYWORDS = {
    "auto",
    "break",
    "case",
    "char",
    "const",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "int",
    "long",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "typedef",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    "y",
    "out_of_range",
}
_ST_KEYWORDS = {
    "AND",
    "OR",
    "XOR",
    "NOT",
    "MOD",
    "IF",
    "THEN",
    "ELSE",
    "ELSIF",
    "END_IF",
    "FOR",
    "TO",
    "DO",
    "VAR",
    "END_VAR",
    "REAL",
    "LREAL",
    "BOOL",
    "INT",
    "TRUE",
    "FALSE",
    "FUNCTION",
    "RETURN",
    "FUNCTION_BLOCK",
    "END_FUNCTION_BLOCK",
    "VAR_INPUT",
    "VAR_OUTPUT",
    "WHILE",
    "CASE",
    "OF",
    "OUT_OF_RANGE",
    "OUTSIDE_DESIGN",
    "TIME",
    "DATE",
    "TOD",
    "DT",
    "STRING",
    "WSTRING",
    "BYTE",
    "WORD",
    "DWORD",
    "LWORD",
    "SINT",
    "DINT",
    "LINT",
    "USINT",
    "UINT",
    "UDINT",
    "ULINT",
    "AT",
    "BY",
    "EXIT",
    "REPEAT",
    "UNTIL",
    "END_FOR",
    "END_WHILE",
    "END_REPEAT",
    "END_CASE",
    "CONSTANT",
    "RETAIN",
    "VAR_TEMP",
    "VAR_IN_OUT",
    "VAR_GLOBAL",
    "VAR_EXTERNAL",
    "PROGRAM",
    "TYPE",
    "STRUCT",
}


def c_identifier(name: str) -> str:
    """A valid C identifier derived from `name` (non-alphanumerics become ``_``)."""
    ident = re.sub(r"[^0-9A-Za-z_]", "_", name)
    if not ident or ident[0].isdigit():
        ident = "f_" + ident
    if ident in _C_KEYWORDS or keyword.iskeyword(ident):
        ident = ident + "_in"
    return ident


def st_identifier(name: str) -> str:
    """A valid IEC 61131-3 identifier: letters, digits, single inner underscores."""
    ident = re.sub(r"[^0-9A-Za-z_]", "_", name)
    ident = re.sub(r"_+", "_", ident).strip("_")
    if not ident or ident[0].isdigit():
        ident = "F_" + ident if ident else "F"
    if ident.upper() in _ST_KEYWORDS:
        ident = ident + "_IN"
    return ident


def _c_num(v: float) -> str:
    return f"{v:.17g}" if "e" in f"{v:.17g}" or "." in f"{v:.17g}" else f"{v:.17g}.0"


def _st_num(v: float) -> str:
    """LREAL literal with a decimal point and exponent (IEC 61131-3 real_literal)."""
    return f"{v:.16E}"


def hull_facets(rs) -> np.ndarray | None:
    """The facets of the convex hull of `rs`'s runs in coded units.

    Parameters
    ----------
    rs : ResponseSurface
        Fitted.

    Returns
    -------
    (f, k + 1) float or None
        One row per distinct facet: the unit outward normal (k coded components) and the
        offset, a point c being inside when ``normal . c + offset <= 0`` for every row; None
        when the runs span fewer than k dimensions (or k is 1, where the hull is the box).
    """
    from scipy.spatial import ConvexHull, QhullError

    points = np.unique(np.round(np.asarray(rs.coded_, dtype=float), 12), axis=0)
    k = points.shape[1]
    if k < 2 or len(points) <= k:
        return None
    try:
        hull = ConvexHull(points)
    except QhullError:  # the runs lie in a lower-dimensional subspace
        return None
    return np.unique(np.round(hull.equations, 15), axis=0)


def _with_unit(unit: str | None) -> str:
    return f" [{unit}]" if unit else ""


def _model_parts(rs):
    nb = len(rs.block_levels_) - 1 if rs.block_levels_ else 0
    coefs = [float(b) for b in rs.params_[1 + nb :]]
    return float(rs.params_[0]), coefs


def _unique(idents: list[str], fold_case: bool) -> None:
    seen = [i.upper() if fold_case else i for i in idents]
    if len(set(seen)) != len(seen):
        raise ValueError(f"factor names must give distinct identifiers, got {idents}")


def c_source(rs, function_name: str | None = None) -> str:
    """Text of a C99 translation unit evaluating `rs` (see the module notes for the flags)."""
    b0, coefs = _model_parts(rs)
    args = [c_identifier(n) for n in rs.factor_names_]
    _unique(args, fold_case=False)
    fname = c_identifier(function_name or f"{rs.response_}_predict")
    unit = _with_unit(rs.response_unit)
    facets = hull_facets(rs)
    region = (
        f"2 when inside it but outside the convex hull of the {len(rs.coded_)} design runs "
        f"({len(facets)} facets in coded units), 0 inside the hull"
        if facets is not None
        else "0 inside it (the runs span fewer dimensions than the factors: no hull check)"
    )
    lines = [
        f"/* Generated by screwdoe: response surface for {rs.response_}{unit}.",
        f" * Returns {rs.response_}{unit}; inputs in natural units:",
        *(
            f" *   {a}{_with_unit(c.unit)}: fitted range [{lo:.10g}, {hi:.10g}]"
            for a, c, lo, hi in zip(args, rs.factors_, rs.data_min_, rs.data_max_, strict=True)
        ),
        f" * Model terms (coded units): {', '.join(rs.terms_)}; the average over blocks.",
        " * *out_of_range (if not NULL) is set to 1 when an input is outside the fitted range,",
        f" * {region}. */",
        "#include <stddef.h>",
        "",
    ]
    params = ", ".join(f"double {a}" for a in args)
    lines.append(f"double {fname}({params}, int *out_of_range)")
    lines.append("{")
    for a, c, lo, hi in zip(args, rs.factors_, rs.data_min_, rs.data_max_, strict=True):
        lines.append(
            f"    const double c_{a} = ({a} - {_c_num(c.centre)}) / "
            f"{_c_num(c.half_range)}; /* {a}{_with_unit(c.unit)}, fitted range "
            f"[{lo:.17g}, {hi:.17g}] */"
        )
    lines.append(f"    double y = {_c_num(b0)}; /* {rs.response_}{unit} */")
    for e, b in zip(rs.terms_exponents_, coefs, strict=True):
        factors = []
        for a, p in zip(args, e, strict=True):
            factors.extend([f"c_{a}"] * p)
        lines.append(f"    y += {_c_num(b)} * {' * '.join(factors)};")
    cond = " || ".join(
        f"{a} < {_c_num(float(lo))} || {a} > {_c_num(float(hi))}"
        for a, lo, hi in zip(args, rs.data_min_, rs.data_max_, strict=True)
    )
    lines.append("    if (out_of_range != NULL) {")
    lines.append(f"        *out_of_range = ({cond}) ? 1 : 0;")
    if facets is not None:
        lines.append("        /* facets n . c + e <= 0 of the design runs' convex hull */")
        lines.append("        if (*out_of_range == 0 && (")
        terms = []
        for row in facets:
            expr = " + ".join(
                f"{_c_num(float(n))} * c_{a}" for n, a in zip(row[:-1], args, strict=True)
            )
            terms.append(f"            {expr} + {_c_num(float(row[-1]))} > {_c_num(HULL_ATOL)}")
        lines.append(" ||\n".join(terms))
        lines.append("        )) {")
        lines.append("            *out_of_range = 2;")
        lines.append("        }")
    lines.append("    }")
    lines.append("    return y;")
    lines.append("}")
    return "\n".join(lines) + "\n"


def st_source(rs, block_name: str | None = None) -> str:
    """Text of an IEC 61131-3 FUNCTION_BLOCK evaluating `rs` (see the module notes)."""
    b0, coefs = _model_parts(rs)
    inputs = [st_identifier(n) for n in rs.factor_names_]
    out = st_identifier(rs.response_)
    _unique(inputs + [out, "OUT_OF_RANGE", "OUTSIDE_DESIGN"], fold_case=True)
    name = st_identifier(block_name or f"FB_{rs.response_}")
    unit = _with_unit(rs.response_unit)
    facets = hull_facets(rs)
    lines = [
        f"FUNCTION_BLOCK {name}",
        f"(* Generated by screwdoe: response surface for {rs.response_}{unit}. *)",
        f"(* Terms (coded units): {', '.join(rs.terms_)}; average over blocks. *)",
        "VAR_INPUT",
    ]
    for ident, c, lo, hi in zip(inputs, rs.factors_, rs.data_min_, rs.data_max_, strict=True):
        lines.append(
            f"    {ident} : LREAL; (* {ident}{_with_unit(c.unit)}, fitted range "
            f"[{lo:.10g}, {hi:.10g}] *)"
        )
    hull_note = (
        f"outside the convex hull of the {len(rs.coded_)} design runs (coded units)"
        if facets is not None
        else "same as out_of_range: the runs span fewer dimensions than the factors"
    )
    lines += [
        "END_VAR",
        "VAR_OUTPUT",
        f"    {out} : LREAL; (* {rs.response_}{unit} *)",
        "    out_of_range : BOOL; (* TRUE when an input is outside the fitted range *)",
        f"    outside_design : BOOL; (* TRUE {hull_note} *)",
        "END_VAR",
        "VAR",
    ]
    for ident in inputs:
        lines.append(f"    c_{ident} : LREAL;")
    lines.append("END_VAR")
    for ident, c in zip(inputs, rs.factors_, strict=True):
        shift = f"- {_st_num(c.centre)}" if c.centre >= 0 else f"+ {_st_num(-c.centre)}"
        lines.append(f"c_{ident} := ({ident} {shift}) / {_st_num(c.half_range)};")
    expr = [f"{out} := {_st_num(b0)}"]
    for e, b in zip(rs.terms_exponents_, coefs, strict=True):
        factors = []
        for ident, p in zip(inputs, e, strict=True):
            factors.extend([f"c_{ident}"] * p)
        sign = "-" if b < 0 else "+"
        expr.append(f"    {sign} {_st_num(abs(b))} * {' * '.join(factors)}")
    lines.append("\n".join(expr) + ";")
    cond = " OR ".join(
        f"({i} < {_st_num(float(lo))}) OR ({i} > {_st_num(float(hi))})"
        for i, lo, hi in zip(inputs, rs.data_min_, rs.data_max_, strict=True)
    )
    lines.append(f"out_of_range := {cond};")
    hull = ["outside_design := out_of_range"]
    for row in facets if facets is not None else ():
        first, *rest = zip(row[:-1], inputs, strict=True)
        parts = [f"{'-' if first[0] < 0 else ''}{_st_num(abs(float(first[0])))} * c_{first[1]}"]
        parts += [f"{'-' if n < 0 else '+'} {_st_num(abs(float(n)))} * c_{i}" for n, i in rest]
        offset = float(row[-1])
        parts.append(f"{'-' if offset < 0 else '+'} {_st_num(abs(offset))}")
        hull.append(f"    OR ({' '.join(parts)} > {_st_num(HULL_ATOL)})")
    lines.append("\n".join(hull) + ";")
    lines.append("END_FUNCTION_BLOCK")
    return "\n".join(lines) + "\n"


def write_c(rs, path, function_name: str | None = None) -> None:
    """Write `c_source(rs)` to `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(c_source(rs, function_name))


def write_structured_text(rs, path, block_name: str | None = None) -> None:
    """Write `st_source(rs)` to `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(st_source(rs, block_name))
