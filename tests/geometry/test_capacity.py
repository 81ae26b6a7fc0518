"""Theoretical capacity against hand calculations and the inclination factor table."""

import math

import pytest

from screwdoe.geometry import INCLINATION_FACTOR_TABLE, inclination_factor, theoretical_mass_flow

# seed 004 optimum: D 80 mm, d 27 mm, pitch 87 mm, 167 rpm; bulk density 1780 kg/m3
HAND_AREA = math.pi / 4.0 * (0.080**2 - 0.027**2)  # 4.4540e-3 m2
HAND_Q = HAND_AREA * 0.087 * (167.0 / 60.0) * 1780.0  # kg/s


def test_hand_calculation_seed_optimum():
    q = theoretical_mass_flow(swept_area=HAND_AREA, pitch=0.087, speed_rpm=167, bulk_density=1780)
    # by hand: 4.4540e-3 m2 * 0.087 m * 2.7833 rev/s * 1780 kg/m3 = 1.9198 kg/s (6.911 t/h)
    assert q == pytest.approx(1.9198, abs=5e-4)
    assert q == pytest.approx(HAND_Q, rel=1e-12)


def test_capacity_is_proportional_to_speed_density_fill_and_factor():
    base = dict(swept_area=HAND_AREA, pitch=0.087, speed_rpm=100.0, bulk_density=1000.0)
    q = theoretical_mass_flow(**base)
    assert theoretical_mass_flow(**{**base, "speed_rpm": 200.0}) == pytest.approx(2 * q)
    assert theoretical_mass_flow(**{**base, "bulk_density": 1500.0}) == pytest.approx(1.5 * q)
    assert theoretical_mass_flow(**base, fill=0.4) == pytest.approx(0.4 * q)
    assert theoretical_mass_flow(**base, factor=0.65) == pytest.approx(0.65 * q)
    assert theoretical_mass_flow(**{**base, "speed_rpm": 0.0}) == 0.0


@pytest.mark.parametrize("angle, expected", [(0, 1.0), (5, 0.9), (10, 0.8), (15, 0.7), (20, 0.65)])
def test_table_values_are_reproduced(angle, expected):
    assert inclination_factor(angle) == pytest.approx(expected, abs=1e-15)
    assert dict(INCLINATION_FACTOR_TABLE)[float(angle)] == expected


@pytest.mark.parametrize("angle, expected", [(2.5, 0.95), (7.5, 0.85), (12.0, 0.76), (17.5, 0.675)])
def test_linear_interpolation_between_table_points(angle, expected):
    assert inclination_factor(angle) == pytest.approx(expected, abs=1e-12)


def test_factor_decreases_monotonically():
    values = [inclination_factor(a / 10) for a in range(0, 201)]
    assert all(b <= a for a, b in zip(values, values[1:], strict=False))
    assert values[0] == 1.0 and values[-1] == 0.65


@pytest.mark.parametrize(
    "angle, message",
    [
        (25.0, r"inclination_deg must be <= 20 .* got 25; pass inclination_factor explicitly"),
        (-1.0, r"inclination_deg must be >= 0, got -1"),
        (float("nan"), r"inclination_deg must be a finite number, got nan"),
    ],
)
def test_factor_outside_table_raises(angle, message):
    with pytest.raises(ValueError, match=message):
        inclination_factor(angle)


@pytest.mark.parametrize(
    "override, message",
    [
        ({"speed_rpm": -1.0}, r"speed_rpm must be >= 0, got -1"),
        ({"bulk_density": 0.0}, r"bulk_density must be > 0, got 0"),
        ({"fill": 0.0}, r"fill must be in \(0, 1\], got 0"),
        ({"fill": 1.2}, r"fill must be in \(0, 1\], got 1.2"),
        ({"factor": 1.5}, r"inclination_factor must be in \(0, 1\], got 1.5"),
        ({"pitch": -0.1}, r"pitch must be > 0, got -0.1"),
    ],
)
def test_invalid_arguments_raise_naming_field(override, message):
    args = dict(swept_area=HAND_AREA, pitch=0.087, speed_rpm=167.0, bulk_density=1780.0)
    args.update(override)
    with pytest.raises(ValueError, match=message):
        theoretical_mass_flow(**args)
