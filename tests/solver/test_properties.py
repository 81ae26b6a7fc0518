"""Materials, interactions, mixing rule, effective moduli and Rayleigh time."""

from __future__ import annotations

import math

import pytest

from screwdoe.solver import Interaction, Material
from screwdoe.solver._properties import (
    check_interaction_for_models,
    damping_beta,
    effective_moduli,
    mixed_interaction,
    rayleigh_time,
    resolve_interaction,
)


def test_effective_moduli_closed_forms():
    a = Material("a", 2500.0, 1e7, 0.3)
    e, g = effective_moduli(a, a)
    assert e == pytest.approx(1e7 / (2 * (1 - 0.09)), rel=1e-14)
    assert g == pytest.approx((1e7 / 2.6) / (2 * 1.7), rel=1e-14)
    rigid = Material("r", 1.0, 1e30, 0.3)
    e, g = effective_moduli(a, rigid)
    assert e == pytest.approx(1e7 / 0.91, rel=1e-12)


def test_damping_beta_and_rayleigh_time():
    assert damping_beta(1.0) == 0.0
    le = math.log(0.5)
    assert damping_beta(0.5) == pytest.approx(le / math.sqrt(le * le + math.pi**2))
    glass = Material("glass", 2800.0, 4.8e10, 0.2)
    g = 4.8e10 / 2.4
    expected = math.pi * 0.01 * math.sqrt(2800.0 / g) / (0.1631 * 0.2 + 0.8766)
    assert rayleigh_time(glass, 0.01) == pytest.approx(expected, rel=1e-14)


def test_mixing_rule_and_unresolvable_pair():
    a = Interaction(0.4, 0.3, rolling_friction=0.1)
    b = Interaction(0.9, 0.12, rolling_friction=0.0)
    m = mixed_interaction(a, b)
    assert m.restitution == pytest.approx(0.6)
    assert m.friction == pytest.approx((0.3 * 0.12) ** 0.5)
    assert m.rolling_friction == 0.0
    table = {("x", "x"): a, ("y", "y"): b, ("x", "z"): b}
    assert resolve_interaction(table, "y", "x") == m
    assert resolve_interaction(table, "z", "x") == b
    with pytest.raises(ValueError, match=r"pair \('y', 'z'\) or both like pairs"):
        resolve_interaction(table, "y", "z")


def test_models_refuse_parameters_they_would_ignore():
    with pytest.raises(ValueError, match="rolling_stiffness/rolling_damping need rolling_model"):
        check_interaction_for_models(
            ("a", "a"), Interaction(0.5, 0.3, rolling_stiffness=1e-4), "constant-torque", None
        )
    with pytest.raises(ValueError, match="adhesion_distance must be > 0"):
        check_interaction_for_models(
            ("a", "a"), Interaction(0.5, 0.3, adhesion_fraction=0.5), "epsd", "adhesion"
        )
    with pytest.raises(ValueError, match=r"friction must be >= 0, got -0.1"):
        Interaction(0.5, -0.1)
    with pytest.raises(ValueError, match=r"density must be > 0, got 0$"):
        Material("a", 0.0, 1e7, 0.3)


@pytest.mark.parametrize("nu", [-0.1, 0.5])
def test_poisson_ratio_has_one_rule_in_the_engine_the_material_model_and_the_scaling_laws(nu):
    from screwdoe.solver import _scaling, materials

    rule = r"poisson_ratio must be in \[0, 0\.5\), got "
    with pytest.raises(ValueError, match=rule):
        Material("a", 1000.0, 1e7, nu)
    with pytest.raises(ValueError, match=rule):
        materials.Phase("p", radius=1e-3, density=1000.0, youngs_modulus=1e7, poisson_ratio=nu)
    with pytest.raises(ValueError, match=rule):
        materials.WallMaterial(poisson_ratio=nu)
    with pytest.raises(ValueError, match=rule):
        _scaling.shear_modulus(1e7, nu)
    with pytest.raises(ValueError, match=rule):
        _scaling.rayleigh_time(1e-3, 1000.0, 1e7, nu)
