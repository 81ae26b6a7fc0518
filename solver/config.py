"""Numerics-tuning constants of the DEM engine, each with the reason for its value.

Change them here only; kernels receive them as arguments so tests can vary them.
"""

from __future__ import annotations

#: Default time step as a fraction of the Rayleigh time of the softest/smallest particle.
#: 10-30 % is standard DEM practice; 15 % keeps more than 30 steps per Hertz contact at the
#: impact speeds of bulk flow while staying well inside the explicit stability limit.
DT_RAYLEIGH_FRACTION = 0.15

#: A user-given time step above this fraction of the Rayleigh time is refused. Beyond about
#: 40 % the Hertz contact is resolved by too few steps (energy drift, lost restitution).
DT_RAYLEIGH_FRACTION_MAX = 0.4

#: Default Verlet skin as a fraction of the largest radius (``Simulation(skin_fraction=...)``
#: overrides it). 10 % keeps the list short for dense, slow beds, which rebuild rarely (the
#: settled benchmark bed: 3-4 rebuilds per 1,200 steps); LAMMPS' bench uses 0.2 mm, i.e. 20 % of
#: its 1 mm radius. Fast, dilute flows want more: a heap poured at up to 1.5 m/s rebuilt 3,521
#: times at 10 % and 861 times at 50 % over the same 4-batch pour (4x less CPU).
SKIN_RADIUS_FRACTION = 0.1

#: Particle-steps one compiled call may advance before it returns to Python when no callback
#: asks for it sooner (about 0.5 s on one core): the loop stays inside the kernel between
#: rebuilds, and Ctrl-C (checked between calls) still takes effect within about a second.
PARTICLE_STEPS_PER_CALL = 2_000_000

#: Neighbour-list rebuilds of fewer particles than this run on one thread. A threaded call from
#: Python cost 30-50 us at 1 thread and 1.5-2.6 ms at 2 threads on the shared 2-core box under
#: load 11 (2026-12-12), more than building the list of a small system serially.
THREADED_REBUILD_MIN_PARTICLES = 50_000

#: Warn once per run when the largest overlap passes this fraction of the smaller radius
#: (Hertz theory assumes small strains; 1 % is the usual stiffness-reduction criterion).
OVERLAP_WARN_RATIO = 0.01

#: Stop the run with advice when the largest overlap passes this fraction of the smaller
#: radius: at 20 % the contact model is meaningless and the time step or stiffness is wrong.
OVERLAP_STOP_RATIO = 0.2

#: Particles added with an overlap above this fraction of the smaller radius are refused:
#: such an overlap releases a large elastic energy on the first step.
INITIAL_OVERLAP_LIMIT = 0.05

#: Wall-contact history slots per particle (planes now, mesh triangles next). Four covers a
#: sphere in a corner of three planes plus one more; overflow raises with advice.
WALL_HISTORY_SLOTS = 4

#: Default damping ratio of the elastic-plastic spring-dashpot rolling model (Ai et al. 2011
#: use 0.3 for their rolling tests; it damps rocking of a resting particle in a few periods).
EPSD_DAMPING_RATIO = 0.3

#: Newton iterations of the JKR contact radius: the iteration converges monotonically from
#: above (convex quartic in sqrt(a)); 60 iterations reach round-off even from far starts.
JKR_MAX_ITERATIONS = 60
JKR_RELATIVE_TOLERANCE = 1e-13

#: Cells per particle cap: the grid over non-periodic axes is coarsened when a few far-away
#: particles would make the grid larger than this many cells per particle (memory bound).
MAX_CELLS_PER_PARTICLE = 8

#: Attempts per particle of random sequential addition when filling a region.
FILL_MAX_ATTEMPTS_PER_PARTICLE = 2000

#: Random positions tried per particle of a rate-insertion batch before it counts as shortfall
#: (LIGGGHTS' ``fix insert`` default ``maxattempt``): in a free region nearly every particle
#: fits at the first tries, and a region that is nearly full is better reported than searched.
INSERT_ATTEMPTS_PER_PARTICLE = 50

#: Mesh walls (screwdoe.solver._mesh_walls). Triangle bins are built for the largest particle radius
#: times (1 + margin) and rebuilt only when a larger particle arrives; 5 % leaves room for a
#: slightly larger particle without a rebuild at negligible cost in candidates.
MESH_REACH_MARGIN = 0.05

#: The meshes' neighbour lists hold the triangles within contact + this times the neighbour
#: list's skin of each particle (at the rebuild); they are valid while a particle's displacement
#: plus a mesh's rotation times its radius stays below that margin. On the seed 004 point at
#: fine (200 rpm; benchmarks/README.md, "Conveyor load") 1.0 asked for no more rebuilds than
#: the displacement alone (44.1 against 44.4 per 1,000 steps at 1.5) with 19,600 entries
#: against 26,800, and ran faster (2.10 against 2.01 M particle-steps/s).
MESH_LIST_SKIN_FACTOR = 1.0

#: Raw contacts one particle may have with one mesh per step before the selection reduces them
#: (contacts_kernel slots). A sphere in a corner of a tessellated surface touches a few
#: features; 16 leaves ample room, and overflow stops the run with advice.
MESH_CONTACT_CAPACITY = 16

#: Particles per block of the mesh-contact pass: the scratch (body-frame centres, contact
#: slots) is per block and thread, so its memory does not grow with the particle count.
MESH_BLOCK = 256
