"""Plots: valid PNG files whose plotted data are the right statistics (checked, not pixels)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from rs_published_data import CHEM_FACTORS, Factor, chem_react, random_ccd
from scipy import stats

from screwdoe.surrogate import (
    ResponseSurface,
    contour_plot,
    interaction_plot,
    main_effects_plot,
    normal_plot_effects,
    normal_plot_residuals,
    pareto_chart,
    residuals_vs_fits,
    residuals_vs_order,
    surface_plot,
    write_standard_plots,
)

PNG = b"\x89PNG\r\n\x1a\n"


def _is_png(path):
    import matplotlib.image as mpimg

    assert path.read_bytes()[:8] == PNG
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    assert np.ptp(img[..., :3]) > 0  # not a blank canvas


@pytest.fixture(scope="module")
def rs():
    frame, factors = random_ccd(seed=2)
    return ResponseSurface("quadratic").fit(frame, "y", factors, blocks="block")


def test_pareto_critical_t_and_order(tmp_path, rs):
    res = pareto_chart(rs, tmp_path / "pareto.png", alpha=0.05)
    _is_png(res.path)
    # critical t = t(0.975, df_error); effects are |t| of the terms, largest first, no blocks
    assert res.values["critical_t"] == pytest.approx(stats.t.ppf(0.975, rs.df_resid_))
    t = rs.coefficients()["t"].drop(["Constant", "block[1]"]).abs()
    expected = t.sort_values(ascending=False)
    assert list(res.data["term"]) == list(expected.index)
    np.testing.assert_allclose(res.data["effect"], expected.to_numpy())
    assert list(res.data["significant"]) == list(expected.to_numpy() > res.values["critical_t"])
    assert pareto_chart(rs, tmp_path / "p10.png", alpha=0.10).values["critical_t"] == (
        pytest.approx(stats.t.ppf(0.95, rs.df_resid_))
    )


def test_normal_plots_use_blom_scores(tmp_path, rs):
    eff = normal_plot_effects(rs, tmp_path / "ne.png")
    _is_png(eff.path)
    n = len(rs.terms_)
    blom = stats.norm.ppf((np.arange(1, n + 1) - 0.375) / (n + 0.25))
    np.testing.assert_allclose(eff.data["normal_score"], blom)
    assert np.all(np.diff(eff.data["effect"]) >= 0)
    res = normal_plot_residuals(rs, tmp_path / "nr.png")
    _is_png(res.path)
    np.testing.assert_allclose(res.data["residual"], np.sort(rs.y_ - rs.fitted_))
    # residuals are approximately normal: probability-plot correlation near 1
    assert np.corrcoef(res.data["residual"], res.data["normal_score"])[0, 1] > 0.9


def test_residual_plots(tmp_path, rs):
    fits = residuals_vs_fits(rs, tmp_path / "rf.png")
    order = residuals_vs_order(rs, tmp_path / "ro.png")
    for r in (fits, order):
        _is_png(r.path)
    np.testing.assert_allclose(fits.data["fitted"] + fits.data["residual"], rs.y_)
    np.testing.assert_array_equal(order.data["order"], np.arange(1, rs.n_ + 1))


def test_main_effects_are_data_means(tmp_path):
    chem = ResponseSurface("quadratic").fit(chem_react(), "Yield", CHEM_FACTORS, blocks="Block")
    res = main_effects_plot(chem, tmp_path / "me.png")
    _is_png(res.path)
    ref = chem_react().groupby("Time")["Yield"].mean()
    sub = res.data[res.data["factor"] == "Time"].set_index("level")["mean"]
    np.testing.assert_allclose(sub.to_numpy(), ref.to_numpy())
    assert res.values["grand_mean"] == pytest.approx(chem_react()["Yield"].mean())


def test_interaction_contour_surface_show_model_predictions(tmp_path, rs):
    inter = interaction_plot(rs, tmp_path / "ia.png", pairs=[("u", "v")], hold={"w": 2.5})
    _is_png(inter.path)
    row = inter.data.iloc[7]
    direct = rs.predict({"u": row["a_value"], "v": row["b_value"], "w": 2.5}).mean[0]
    assert row["predicted"] == pytest.approx(direct, rel=1e-12)
    assert sorted(set(inter.data["b_value"])) == pytest.approx([0.1, 0.5])  # coded -1, +1
    con = contour_plot(rs, tmp_path / "c.png", "u", "w", hold={"v": 0.2}, n=15)
    _is_png(con.path)
    pick = con.data.sample(5, random_state=0)
    direct = rs.predict(pick.assign(v=0.2)[["u", "v", "w"]]).mean
    np.testing.assert_allclose(pick["predicted"], direct, rtol=1e-12)
    assert con.data["u"].min() == pytest.approx(rs.data_min_[0])
    assert con.values["hold"] == {"v": 0.2}
    surf = surface_plot(rs, tmp_path / "s.png", "u", "v", n=10)
    _is_png(surf.path)
    assert surf.values["hold"] == {"w": pytest.approx(2.0)}  # centre of [1, 3]
    with pytest.raises(ValueError, match="x and y must be different"):
        contour_plot(rs, tmp_path / "bad.png", "u", "u")
    with pytest.raises(ValueError, match="hold must name factors"):
        contour_plot(rs, tmp_path / "bad.png", "u", "v", hold={"zz": 1})


def test_write_standard_plots(tmp_path, rs):
    out = write_standard_plots(rs, tmp_path, max_pairs=2)
    kinds = [r.kind for r in out]
    assert kinds.count("contour") == 2 and kinds.count("surface") == 2
    assert {"pareto", "normal_effects", "normal_residuals", "residuals_vs_fits",
            "residuals_vs_order", "main_effects", "interaction"} <= set(kinds)  # fmt: skip
    for r in out:
        _is_png(r.path)


def test_contour_states_units_and_hold_values_and_hatches_what_the_design_never_sampled(tmp_path):
    import itertools

    from screwdoe import surrogate

    # 2-factor inscribed CCD (factorial at coded +-0.5, axial at +-1, 3 centres) x pitch levels:
    # at the centre pitch, the design's hull in (speed, clearance) is the diamond |x| + |y| <= 1
    square = [(-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5), (1, 0), (-1, 0), (0, 1), (0, -1)]
    runs = [(x, y, p) for (x, y), p in itertools.product(square, (-1.0, 1.0))] + [(0, 0, 0)] * 3
    coded = np.array(runs, dtype=float)
    factors = [
        Factor("speed_rpm", 150, 250, "rpm"),
        Factor("clearance", 2, 10, "mm"),
        Factor("pitch", 75, 90, "mm"),
    ]
    data = pd.DataFrame(
        {
            f.name: (f.low + f.high) / 2 + coded[:, i] * (f.high - f.low) / 2
            for i, f in enumerate(factors)
        }
    )
    data["power"] = 10 + data["speed_rpm"] / 50 + 0.01 * np.sin(np.arange(len(data)))
    rs = surrogate.ResponseSurface("linear", response_unit="W").fit(data, "power", factors)
    plot = surrogate.contour_plot(rs, tmp_path / "c.png", "speed_rpm", "clearance", n=21)
    assert plot.values["xlabel"] == "speed [rpm]" and plot.values["ylabel"] == "clearance [mm]"
    assert plot.values["colorbar"] == "power [W]"
    assert "hold: pitch = 82.5 mm" in plot.values["title"]
    x = (plot.data["speed_rpm"] - 200) / 50
    y = (plot.data["clearance"] - 6) / 4
    hand = (x.abs() + y.abs()) > 1 + 1e-9
    edge = ((x.abs() + y.abs()) - 1).abs() < 1e-9  # on the hull's boundary: either is right
    assert (plot.data["outside_hull"] == hand)[~edge].all()
    assert "hatched: outside the convex hull" in plot.values["title"]


def test_labels_drop_a_unit_suffix_and_use_spaces():
    from screwdoe.surrogate import axis_label, display_name

    assert axis_label("speed_rpm", "rpm") == "speed [rpm]"
    assert axis_label("mass_flow_tph", "t/h") == "mass flow [t/h]"
    assert axis_label("screw_diameter", "mm") == "screw diameter [mm]"
    assert display_name("speed_rpm", None) == "speed rpm"  # no unit given: nothing dropped
