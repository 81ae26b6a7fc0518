"""Design of experiments: factors, design generators, design quality and the Design table.

Generators return designs in coded units; :class:`Design` holds the factors and maps the runs
to natural units (``Design.natural``). Natural units are whatever the factors were given in
(a unit is a label). ``Design.coded`` is in the design's coded units (cube +-1, axial +-alpha);
``Design.range_coded`` is each factor's coding ``(x - centre) / half_range``; the two differ
only for inscribed central composite designs. ``Design.to_csv`` writes a two-line commented
JSON header (factors, coding, alpha, generators, defining relation, ...) and one row per run
with natural and ``coded:<name>`` columns; ``Design.from_csv`` reads it back exactly.
Model terms use Minitab names (``"speed_rpm*pitch"``, see :func:`model_terms`).
"""

from ._aliases import AliasTable
from ._box_behnken import box_behnken
from ._central_composite import axial_distance, central_composite
from ._coding_map import CodingMap
from ._crossed import crossed, level_grid
from ._design import Design, DesignSummary
from ._factor import Factor
from ._factorial import full_factorial
from ._fractional import fractional_factorial
from ._latin_hypercube import latin_hypercube
from ._model_terms import MODELS, model_terms
from ._ofat import one_factor_at_a_time
from ._plackett_burman import plackett_burman

__all__ = [
    "AliasTable",
    "CodingMap",
    "Design",
    "DesignSummary",
    "Factor",
    "MODELS",
    "axial_distance",
    "box_behnken",
    "central_composite",
    "crossed",
    "fractional_factorial",
    "full_factorial",
    "latin_hypercube",
    "level_grid",
    "model_terms",
    "one_factor_at_a_time",
    "plackett_burman",
]
