"""Numerical tuning constants for the geometry package, each with the reason for its value."""

from __future__ import annotations

# Largest allowed deviation of any mesh from the true surface, as a fraction of the screw
# diameter. The flight may deviate from the true helicoid by at most 0.5% of D (the geometry's
# accuracy requirement); the same bound is applied to the shaft, rim and housing circles.
DEFAULT_MESH_TOLERANCE = 0.005

# Upper limit accepted for `mesh_tolerance`. 5% of D (2 mm on an 80 mm screw) is about the size of
# a coarse-grained DEM particle: anything coarser changes the conveying channel a DEM sees.
MAX_MESH_TOLERANCE = 0.05

# Minimum number of angular segments per turn whatever the tolerance allows. The sagitta rule
# alone gives 23 segments per turn at 0.5% of D, where a polygon loses 1.2% of a circle's area;
# 48 segments keep the faceting error of every area and volume below 0.3%
# (1 - 48 sin(2 pi / 48) / (2 pi) = 0.29%), so meshes can be checked against analytics to 1%.
MIN_SEGMENTS_PER_TURN = 48

# Axial segments per pitch of the straight (untwisted) parts: shaft_mesh and housing_mesh. One
# segment would be exact geometrically, but a DEM bins triangles by their bounding boxes: long
# slivers spanning the whole conveyor land in every bin along the axis. Four per pitch keeps the
# housing triangles' aspect ratio near that of the twisted screw triangles.
AXIAL_SEGMENTS_PER_PITCH = 4

# Barycentric sampling density (points per triangle edge) used when bounding how far a flat
# triangle departs from the curved helicoid. The deviation is a smooth quadratic-like function over
# the triangle, so 12 subdivisions locate its maximum to well under 1% of its value.
DEVIATION_SAMPLES_PER_EDGE = 12

# Largest ratio of a flight-face cell's radial size to its arc length at the mean radius. Meeting
# the deviation tolerance alone would leave long radial slivers whose flat triangles tilt against
# the twisted helicoid by an angle that does not vanish as the helix is refined (the Schwarz
# lantern): the face area then drifts away from the analytic value (measured: +1.5% at 192
# segments per turn with 2 radial cells). Bounding the aspect ratio at 2 keeps the cells
# shape-regular, so area and volume errors fall at second order with refinement.
MAX_FACE_CELL_ASPECT = 2.0

# Largest number of radial segments tried when meeting the helicoid tolerance. The required count
# grows like 1/sqrt(tolerance); 400 covers tolerances far below any DEM particle size.
MAX_RADIAL_SEGMENTS = 400

# Default axial flight thickness. The seed studies do not state it (seed 004 gives D, d, pitch and
# clearance only); 2 mm is the usual sheet thickness of cold-rolled helicoid flighting on
# 60-100 mm screws and is 2.5% of the 80 mm reference screw.
DEFAULT_FLIGHT_THICKNESS = 0.002
