"""The parametric screw conveyor: validated parameters, analytics and cached meshes.

Axis convention for every mesh and vector: the conveyor axis runs along +x from x = 0 (feed end)
to x = length (discharge end), the screw axis passes through y = z = 0, and +z is "up" in the
cross-section (a U-trough opens towards +z). Gravity is applied later in this frame, tilted by
the inclination: an inclined conveyor lifts material towards +x (see `gravity`). The flight is
right-handed and conveys towards +x when the screw spins with angular velocity along -x (see
`conveying_angular_velocity`).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields
from functools import cached_property
from pathlib import Path

import numpy as np
import pandas as pd
import trimesh

import screwdoe._validation as _validate
from screwdoe.geometry import _capacity, _config, _hopper, _mesh, _sections
from screwdoe.geometry._sections import FreeSpace, Housing

MESH_PARTS: tuple[str, ...] = ("flight", "shaft", "screw", "housing")


@dataclass(frozen=True, kw_only=True)
class ScrewConveyor:
    """A single-flight screw conveyor in a tube or U-trough, all lengths in metres.

    Parameters
    ----------
    screw_diameter : float
        Outer flight diameter D, m.
    shaft_diameter : float
        Shaft diameter d < D, m.
    pitch : float
        Axial advance of the flight per turn, m; > flight_thickness.
    clearance : float
        Radial gap between flight tip and housing, m, >= 0; the housing's inner diameter is
        D + 2 * clearance.
    length : float
        Length of screw, shaft and housing along +x, m; >= pitch. The flight runs over the whole
        length and is cut square by the planes x = 0 and x = length.
    flight_thickness : float, optional
        Flight thickness measured along the axis, m (default 2 mm, see
        `screwdoe.geometry._config.DEFAULT_FLIGHT_THICKNESS`).
    housing : {"tube", "u-trough"}, optional
        Housing shape (default "tube").
    inclination_deg : float, optional
        Upward inclination of the axis from the horizontal, degrees, 0 <= . <= 90.
    trough_side_height : float, optional
        U-trough only: height of the vertical sides above the axis, m; default the housing
        radius (the trough is then as deep below the axis as its sides are tall above it).
    mesh_tolerance : float, optional
        Largest deviation of the meshes from the true surfaces as a fraction of D, in
        (0, 0.05]; default 0.005 (0.5% of D, `screwdoe.geometry._config.DEFAULT_MESH_TOLERANCE`).
    segments_per_turn : int, optional
        Explicit helix/circle sampling per turn; must meet `mesh_tolerance`. Default: the
        coarsest that does, and at least 48 (`screwdoe.geometry._config.MIN_SEGMENTS_PER_TURN`).

    Raises
    ------
    ValueError
        At construction, for any value breaking a rule, naming field, rule and value.

    Notes
    -----
    Meshes are `functools.cached_property` values shared by every caller: treat them as read-only
    and ``.copy()`` a mesh before transforming it. Every mesh labels its triangles in
    ``mesh.face_attributes["region"]`` with the codes of `geometry.REGIONS` (shaft, the flight's
    +x and -x faces, rim, root, end caps, housing), also listed in ``mesh.metadata["regions"]``;
    ``mesh.metadata["parameters"]`` holds `to_dict()` and ``mesh.metadata["resolution"]`` the
    `MeshResolution`.
    """

    screw_diameter: float
    shaft_diameter: float
    pitch: float
    clearance: float
    length: float
    flight_thickness: float = _config.DEFAULT_FLIGHT_THICKNESS
    housing: Housing = "tube"
    inclination_deg: float = 0.0
    trough_side_height: float | None = None
    mesh_tolerance: float = _config.DEFAULT_MESH_TOLERANCE
    segments_per_turn: int | None = field(default=None)

    def __post_init__(self) -> None:
        def store(name: str, value) -> None:
            object.__setattr__(self, name, value)

        for name in ("screw_diameter", "shaft_diameter", "pitch", "flight_thickness", "length"):
            store(name, _validate.positive(name, getattr(self, name)))
        store("clearance", _validate.non_negative("clearance", self.clearance))
        store("inclination_deg", _validate.in_range("inclination_deg", self.inclination_deg, 0, 90))
        _sections.check_housing(self.housing)
        if self.shaft_diameter >= self.screw_diameter:
            raise ValueError(
                f"shaft_diameter must be < screw_diameter ({self.screw_diameter:g} m), "
                f"got {self.shaft_diameter:g}"
            )
        if self.pitch <= self.flight_thickness:
            raise ValueError(
                f"pitch must be > flight_thickness ({self.flight_thickness:g} m), "
                f"got {self.pitch:g}"
            )
        if self.length < self.pitch:
            raise ValueError(f"length must be >= pitch ({self.pitch:g} m), got {self.length:g}")
        if self.trough_side_height is not None:
            if self.housing != "u-trough":
                raise ValueError(
                    "trough_side_height applies only to housing 'u-trough', got "
                    f"{self.trough_side_height!r} with housing {self.housing!r}"
                )
            store(
                "trough_side_height",
                _validate.positive("trough_side_height", self.trough_side_height),
            )
        store(
            "mesh_tolerance",
            _validate.in_range(
                "mesh_tolerance",
                self.mesh_tolerance,
                0.0,
                _config.MAX_MESH_TOLERANCE,
                open_low=True,
            ),
        )
        if self.segments_per_turn is not None:
            store(
                "segments_per_turn",
                _validate.positive_int("segments_per_turn", self.segments_per_turn, minimum=3),
            )
            self.mesh_resolution  # noqa: B018 - raises now if too coarse for the tolerance

    def __getstate__(self) -> dict:
        # pickle the parameters only: cached meshes are derived data, rebuilt on demand
        return self.to_dict()

    def __setstate__(self, state: dict) -> None:
        for name, value in state.items():
            object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ parameters
    def to_dict(self) -> dict:
        """The constructor fields as a plain dict (SI units); ``ScrewConveyor(**d)`` rebuilds it."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @property
    def screw_radius(self) -> float:
        """R = D / 2, m."""
        return 0.5 * self.screw_diameter

    @property
    def shaft_radius(self) -> float:
        """r = d / 2, m."""
        return 0.5 * self.shaft_diameter

    @property
    def housing_inner_diameter(self) -> float:
        """D + 2 * clearance, m (tube bore, or the U-trough's half-circle bottom)."""
        return self.screw_diameter + 2.0 * self.clearance

    @property
    def housing_radius(self) -> float:
        """Half the housing inner diameter, m."""
        return 0.5 * self.housing_inner_diameter

    @property
    def side_height(self) -> float | None:
        """U-trough side height above the axis actually used, m; None for a tube."""
        if self.housing != "u-trough":
            return None
        return self.housing_radius if self.trough_side_height is None else self.trough_side_height

    @property
    def turns(self) -> float:
        """Number of flight turns over the length, length / pitch."""
        return self.length / self.pitch

    @property
    def flight_half_angle(self) -> float:
        """alpha = pi t / p: half the angle of the sector the flight cuts from a plane x = const."""
        return math.pi * self.flight_thickness / self.pitch

    # ------------------------------------------------------------------ analytics
    @property
    def swept_area(self) -> float:
        """pi/4 (D^2 - d^2), m2: the annulus the flight sweeps."""
        return 0.25 * math.pi * (self.screw_diameter**2 - self.shaft_diameter**2)

    @cached_property
    def free_space(self) -> FreeSpace:
        """Free cross-section and free volume per pitch inside the housing (see `free_space`)."""
        return _sections.free_space(
            screw_diameter=self.screw_diameter,
            shaft_diameter=self.shaft_diameter,
            pitch=self.pitch,
            flight_thickness=self.flight_thickness,
            housing_inner_diameter=self.housing_inner_diameter,
            housing=self.housing,
            trough_side_height=self.side_height,
        )

    @property
    def volume_per_pitch(self) -> float:
        """Free volume of one pitch inside the housing, m3.

        (housing cross-section - pi d^2/4) * pitch - pi (R^2 - r^2) t: the housing volume of one
        pitch minus the shaft and minus the flight volume of one pitch. The housing cross-section
        is pi R_h^2 for a tube and pi R_h^2 / 2 + 2 R_h h for a U-trough with sides of height h.
        """
        return self.free_space.volume_per_pitch

    @property
    def flight_volume(self) -> float:
        """Analytic flight volume pi (R^2 - r^2) t * length / pitch, m3."""
        return self.free_space.flight_area * self.length

    @property
    def shaft_volume(self) -> float:
        """Analytic shaft volume pi r^2 * length, m3."""
        return math.pi * self.shaft_radius**2 * self.length

    @property
    def flight_area(self) -> float:
        """Analytic surface area of the closed flight (`flight_mesh`), m2.

        Two helicoid faces r..R swept through 2 pi length / pitch, plus the rim band R * 2 alpha *
        length and the root band r * 2 alpha * length (the cylinder strips between the faces),
        plus the two end sectors alpha (R^2 - r^2).
        """
        r, big_r, alpha = self.shaft_radius, self.screw_radius, self.flight_half_angle
        angle = 2.0 * math.pi * self.turns
        faces = 2.0 * _sections.helicoid_area(r, big_r, self.pitch, angle)
        bands = (big_r + r) * 2.0 * alpha * self.length
        ends = 2.0 * alpha * (big_r**2 - r**2)
        return faces + bands + ends

    def inclination_factor(self) -> float:
        """Capacity factor C for this inclination from `screwdoe.geometry.INCLINATION_FACTOR_TABLE`.

        Raises
        ------
        ValueError
            Above 20 deg, where the table ends.
        """
        return _capacity.inclination_factor(self.inclination_deg)

    def theoretical_capacity(
        self,
        speed_rpm: float,
        bulk_density: float,
        fill: float = 1.0,
        inclination_factor: float | None = None,
    ) -> float:
        """Standard volumetric capacity Q = swept_area * pitch * n * rho_bulk * fill * C, kg/s.

        Parameters
        ----------
        speed_rpm : float
            Screw speed n, rev/min, >= 0.
        bulk_density : float
            Loose bulk density, kg/m3, > 0.
        fill : float, optional
            Filling degree of the swept area, in (0, 1].
        inclination_factor : float, optional
            C in (0, 1]; default from the inclination via `screwdoe.geometry.inclination_factor`
            (1 at 0 deg, 0.9 at 5, 0.8 at 10, 0.7 at 15, 0.65 at 20 deg, linear in between).

        Returns
        -------
        float
            Mass flow, kg/s.

        Raises
        ------
        ValueError
            On invalid arguments, or inclination above 20 deg without an explicit factor.
        """
        factor = self.inclination_factor() if inclination_factor is None else inclination_factor
        return _capacity.theoretical_mass_flow(
            swept_area=self.swept_area,
            pitch=self.pitch,
            speed_rpm=speed_rpm,
            bulk_density=bulk_density,
            fill=fill,
            factor=factor,
        )

    def conveying_angular_velocity(self, speed_rpm: float) -> np.ndarray:
        """Angular velocity of the screw that conveys material towards +x, rad/s.

        The right-handed flight advances towards -x under a rotation about +x, so conveying
        towards +x needs the spin -2 pi n / 60 e_x.

        Returns
        -------
        (3,) float
            rad/s.
        """
        speed = _validate.non_negative("speed_rpm", speed_rpm)
        return np.array([-2.0 * math.pi * speed / 60.0, 0.0, 0.0])

    def gravity(self, g: float = 9.80665) -> np.ndarray:
        """Gravity in the conveyor frame for this inclination, m/s2.

        The axis (+x) rises by `inclination_deg` towards the discharge end; +z is up in the
        cross-section: g_vec = -g (sin beta, 0, cos beta).

        Returns
        -------
        (3,) float
            m/s2.
        """
        g = _validate.positive("g", g)
        beta = math.radians(self.inclination_deg)
        return np.array([-g * math.sin(beta), 0.0, -g * math.cos(beta)])

    # ------------------------------------------------------------------ meshes
    @cached_property
    def mesh_resolution(self) -> _mesh.MeshResolution:
        """Discretisation of all meshes and the deviation bound it guarantees."""
        return _mesh.choose_resolution(
            screw_radius=self.screw_radius,
            shaft_radius=self.shaft_radius,
            pitch=self.pitch,
            flight_thickness=self.flight_thickness,
            housing_radius=self.housing_radius,
            tolerance=self.mesh_tolerance * self.screw_diameter,
            segments_per_turn=self.segments_per_turn,
        )

    def _metadata(self, part: str, **extra) -> dict:
        return {
            "part": part,
            "units": "m",
            "axis": "+x from x=0; screw axis at y=z=0; +z up",
            "parameters": self.to_dict(),
            "resolution": self.mesh_resolution.to_dict(),
            **extra,
        }

    def _trimesh(self, vertices, faces, regions, part: str, **extra) -> trimesh.Trimesh:
        mesh = trimesh.Trimesh(
            vertices=vertices,
            faces=faces,
            face_attributes={"region": regions},
            process=False,
            validate=False,
        )
        mesh.metadata.update(self._metadata(part, regions=dict(_mesh.REGIONS), **extra))
        return mesh

    def _helix(self, length: float) -> tuple[np.ndarray, np.ndarray]:
        return _mesh.helix_stations(length, self.pitch, self.mesh_resolution.segments_per_turn)

    @cached_property
    def flight_mesh(self) -> trimesh.Trimesh:
        """Closed, watertight helical flight of axial thickness t from r to R over [0, length].

        Vertices lie on the true surfaces; the faces deviate from the helicoid, rim and root by at
        most `mesh_resolution.max_deviation` (<= mesh_tolerance * D). Ends are square cuts by the
        planes x = 0 and x = length.
        """
        res = self.mesh_resolution
        profile = _mesh.flight_profile(
            self.shaft_radius, self.screw_radius, self.flight_half_angle, res
        )
        x, twist = self._helix(self.length)
        vertices, faces, regions = _mesh.twisted_prism(profile, x, twist, caps=True)
        return self._trimesh(vertices, faces, regions, "flight")

    @cached_property
    def shaft_mesh(self) -> trimesh.Trimesh:
        """Closed cylinder of diameter d over [0, length], vertices on the circle of radius r."""
        res = self.mesh_resolution
        profile = _mesh.disc_profile(self.shaft_radius, res.segments_per_turn)
        x, twist = _mesh.straight_stations(self.length, self.pitch)
        vertices, faces, regions = _mesh.twisted_prism(profile, x, twist, caps=True)
        return self._trimesh(vertices, faces, regions, "shaft")

    @cached_property
    def screw_mesh(self) -> trimesh.Trimesh:
        """Flight and shaft as one closed, watertight solid (their union, no gap between them).

        The flight root and the shaft share vertices along the root helices, so the union is a
        single conforming surface, not two overlapping bodies.
        """
        res = self.mesh_resolution
        profile = _mesh.screw_profile(
            self.shaft_radius, self.screw_radius, self.flight_half_angle, res
        )
        x, twist = self._helix(self.length)
        vertices, faces, regions = _mesh.twisted_prism(profile, x, twist, caps=True)
        return self._trimesh(vertices, faces, regions, "screw")

    def _housing(self, length: float, part: str, **extra) -> trimesh.Trimesh:
        res = self.mesh_resolution
        if self.housing == "tube":
            profile = _mesh.tube_profile(self.housing_radius, res.housing_segments)
        else:
            profile = _mesh.trough_profile(
                self.housing_radius, self.side_height, res.housing_segments
            )
        x, twist = _mesh.straight_stations(length, self.pitch)
        vertices, faces, regions = _mesh.twisted_prism(profile, x, twist, caps=False)
        return self._trimesh(vertices, faces, regions, part, **extra)

    @cached_property
    def housing_mesh(self) -> trimesh.Trimesh:
        """Inner housing surface over [0, length], open at both ends, normals into the material.

        A tube of inner diameter D + 2 clearance, or a U-trough: half circle of that diameter
        below the axis and vertical sides at y = +-R_h up to z = side_height. Normals point into
        the conveying space (towards the axis). Vertices lie on the true surface.
        """
        return self._housing(self.length, "housing")

    def periodic_screw_surface(self, pitches: int = 1) -> trimesh.Trimesh:
        """Open screw surface for periodic DEM sections over exactly `pitches` pitches.

        Helicoid faces, outer rim band and the exposed shaft surface as one conforming surface
        over 0 <= x <= pitches * pitch, with no caps: its only boundary edges are the two seam
        loops in the planes x = 0 and x = pitches * pitch, and the second loop is the first
        translated by exactly (pitches * pitch, 0, 0) (bitwise), so copies placed end to end join
        without a gap. Normals point out of the screw, into the material. Axis along +x, screw
        axis at y = z = 0, the flight centred on +y at x = 0.

        Parameters
        ----------
        pitches : int
            Number of whole pitches, >= 1.

        Returns
        -------
        trimesh.Trimesh
            Open surface; ``metadata["period"]`` is the period along +x, m.
        """
        pitches = _validate.positive_int("pitches", pitches)
        res = self.mesh_resolution
        profile = _mesh.screw_profile(
            self.shaft_radius, self.screw_radius, self.flight_half_angle, res
        )
        period = pitches * self.pitch
        count = pitches * res.segments_per_turn
        x = np.linspace(0.0, period, count + 1)
        twist = 2.0 * math.pi * np.arange(count + 1) / res.segments_per_turn
        vertices, faces, regions = _mesh.twisted_prism(
            profile, x, twist, caps=False, periodic_seam=True
        )
        return self._trimesh(
            vertices,
            faces,
            regions,
            "periodic_screw",
            period=period,
            pitches=pitches,
            seam_x=[0.0, period],
        )

    def periodic_housing_surface(self, pitches: int = 1) -> trimesh.Trimesh:
        """Housing surface over exactly `pitches` pitches, open at both ends (as `housing_mesh`).

        Parameters
        ----------
        pitches : int
            Number of whole pitches, >= 1.

        Returns
        -------
        trimesh.Trimesh
            Open surface, normals into the conveying space; ``metadata["period"]`` in m.
        """
        pitches = _validate.positive_int("pitches", pitches)
        period = pitches * self.pitch
        return self._housing(period, "periodic_housing", period=period, pitches=pitches)

    def mesh(self, part: str) -> trimesh.Trimesh:
        """The mesh of `part` ("flight", "shaft", "screw" or "housing")."""
        if part not in MESH_PARTS:
            known = ", ".join(repr(p) for p in MESH_PARTS)
            raise ValueError(f"part must be one of {known}, got {part!r}")
        return getattr(self, f"{part}_mesh")

    # ------------------------------------------------------------------ summary and export
    def summary(
        self,
        speed_rpm: float | None = None,
        bulk_density: float | None = None,
        fill: float = 1.0,
        inclination_factor: float | None = None,
    ) -> GeometrySummary:
        """Parameters, analytic and mesh-measured areas and volumes, and optionally the capacity.

        Parameters
        ----------
        speed_rpm, bulk_density : float, optional
            Give both to include `theoretical_capacity` (kg/s and t/h).
        fill, inclination_factor : float, optional
            As for `theoretical_capacity`.

        Returns
        -------
        GeometrySummary
        """
        if (speed_rpm is None) != (bulk_density is None):
            raise ValueError(
                "bulk_density must be given together with speed_rpm, got "
                f"speed_rpm={speed_rpm!r}, bulk_density={bulk_density!r}"
            )
        capacity = None
        if speed_rpm is not None:
            factor = self.inclination_factor() if inclination_factor is None else inclination_factor
            kg_per_s = self.theoretical_capacity(speed_rpm, bulk_density, fill, factor)
            capacity = {
                "speed_rpm": float(speed_rpm),
                "bulk_density": float(bulk_density),
                "fill": float(fill),
                "inclination_factor": float(factor),
                "theoretical_capacity": kg_per_s,
                "theoretical_capacity_tph": kg_per_s * 3.6,
            }
        space = self.free_space
        return GeometrySummary(
            parameters=self.to_dict(),
            housing_inner_diameter=self.housing_inner_diameter,
            side_height=self.side_height,
            swept_area=self.swept_area,
            housing_cross_section_area=space.housing_area,
            free_cross_section_area=space.cross_section_area,
            volume_per_pitch=space.volume_per_pitch,
            turns=self.turns,
            flight_volume=self.flight_volume,
            flight_volume_mesh=float(self.flight_mesh.volume),
            flight_area=self.flight_area,
            flight_area_mesh=float(self.flight_mesh.area),
            shaft_volume=self.shaft_volume,
            shaft_volume_mesh=float(self.shaft_mesh.volume),
            screw_volume_mesh=float(self.screw_mesh.volume),
            housing_area_mesh=float(self.housing_mesh.area),
            max_mesh_deviation=self.mesh_resolution.max_deviation,
            segments_per_turn=self.mesh_resolution.segments_per_turn,
            capacity=capacity,
        )

    def export(
        self,
        directory: str | Path,
        *,
        speed_rpm: float | None = None,
        bulk_density: float | None = None,
        fill: float = 1.0,
        inclination_factor: float | None = None,
        hopper=None,
    ) -> GeometryExport:
        """Write flight.stl, shaft.stl, screw.stl, housing.stl and geometry.json to `directory`.

        With a `Hopper`, housing.stl is the housing with the hopper's opening cut out, and
        hopper.stl holds the hopper's walls; geometry.json gains the resolved hopper.

        STL files are binary, in metres, in the package's axis convention. geometry.json holds
        `summary(...).to_dict()`: the parameters, analytics and, when speed_rpm and bulk_density
        are given, the theoretical capacity.

        Parameters
        ----------
        directory : str or Path
            Created if missing.
        speed_rpm, bulk_density, fill, inclination_factor : optional
            As for `summary`.
        hopper : Hopper, optional
            A feed hopper over the inlet (`screwdoe.geometry.Hopper`).

        Returns
        -------
        GeometryExport
        """
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        summary = self.summary(speed_rpm, bulk_density, fill, inclination_factor)
        meshes = {part: self.mesh(part) for part in MESH_PARTS}
        record = summary.to_dict()
        if hopper is not None:
            meshes["housing"] = _hopper.housing_with_opening(self, hopper)
            meshes["hopper"] = _hopper.hopper_walls(self, hopper)
            record["hopper"] = asdict(hopper.resolved(self))
        files = {}
        for part, mesh in meshes.items():
            path = out / f"{part}.stl"
            mesh.export(path, file_type="stl")
            files[part] = path
        path = out / "geometry.json"
        path.write_text(json.dumps(record, indent=2) + "\n")
        files["summary"] = path
        return GeometryExport(directory=out, files=files, summary=summary)


@dataclass(frozen=True)
class GeometrySummary:
    """Parameters and analytics of a `ScrewConveyor` (SI units; *_mesh are measured on meshes).

    Attributes
    ----------
    parameters : dict
        `ScrewConveyor.to_dict()`.
    housing_inner_diameter, swept_area, housing_cross_section_area, free_cross_section_area,
    volume_per_pitch : float
        m, m2, m2, m2, m3.
    side_height : float or None
        U-trough side height above the axis actually used, m; None for a tube.
    turns : float
        length / pitch.
    flight_volume, flight_volume_mesh, shaft_volume, shaft_volume_mesh, screw_volume_mesh : float
        m3.
    flight_area, flight_area_mesh, housing_area_mesh : float
        m2.
    max_mesh_deviation : float
        Bound on the flight/shaft mesh deviation from the true surfaces, m.
    segments_per_turn : int
        Helix sampling.
    capacity : dict or None
        speed_rpm, bulk_density (kg/m3), fill, inclination_factor, theoretical_capacity (kg/s),
        theoretical_capacity_tph (t/h); None when no operating point was given.
    """

    parameters: dict
    housing_inner_diameter: float
    side_height: float | None
    swept_area: float
    housing_cross_section_area: float
    free_cross_section_area: float
    volume_per_pitch: float
    turns: float
    flight_volume: float
    flight_volume_mesh: float
    flight_area: float
    flight_area_mesh: float
    shaft_volume: float
    shaft_volume_mesh: float
    screw_volume_mesh: float
    housing_area_mesh: float
    max_mesh_deviation: float
    segments_per_turn: int
    capacity: dict | None = None

    def to_dict(self) -> dict:
        """A JSON-ready dict."""
        return asdict(self)

    def to_frame(self) -> pd.DataFrame:
        """Analytics and capacity as rows (quantity -> value, unit); parameters excluded."""
        units = {
            "housing_inner_diameter": "m",
            "side_height": "m",
            "swept_area": "m2",
            "housing_cross_section_area": "m2",
            "free_cross_section_area": "m2",
            "volume_per_pitch": "m3",
            "turns": "-",
            "flight_volume": "m3",
            "flight_volume_mesh": "m3",
            "flight_area": "m2",
            "flight_area_mesh": "m2",
            "shaft_volume": "m3",
            "shaft_volume_mesh": "m3",
            "screw_volume_mesh": "m3",
            "housing_area_mesh": "m2",
            "max_mesh_deviation": "m",
            "segments_per_turn": "-",
            "speed_rpm": "rpm",
            "bulk_density": "kg/m3",
            "fill": "-",
            "inclination_factor": "-",
            "theoretical_capacity": "kg/s",
            "theoretical_capacity_tph": "t/h",
        }
        values = {k: v for k, v in self.to_dict().items() if k not in ("parameters", "capacity")}
        values.update(self.capacity or {})
        rows = [(k, v, units[k]) for k, v in values.items()]
        return pd.DataFrame(rows, columns=["quantity", "value", "unit"]).set_index("quantity")


@dataclass(frozen=True)
class GeometryExport:
    """Where `ScrewConveyor.export` wrote its files.

    Attributes
    ----------
    directory : Path
    files : dict of str to Path
        "flight", "shaft", "screw", "housing" (STL) and "summary" (JSON).
    summary : GeometrySummary
        What geometry.json holds.
    """

    directory: Path
    files: dict
    summary: GeometrySummary

    def to_dict(self) -> dict:
        """Paths as strings plus the summary dict."""
        return {
            "directory": str(self.directory),
            "files": {k: str(v) for k, v in self.files.items()},
            "summary": self.summary.to_dict(),
        }

    def to_frame(self) -> pd.DataFrame:
        """One row per written file."""
        rows = [(k, str(v)) for k, v in self.files.items()]
        return pd.DataFrame(rows, columns=["part", "path"]).set_index("part")
