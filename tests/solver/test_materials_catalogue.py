"""The material catalogue loads to the parameter values the code held before it moved to data.

``materials_before_toml.json`` (next to this file) holds ``to_dict()`` of every library material
and of ``concrete(batch_time_min=t)`` at five batch times, captured from ``solver.materials``
while the catalogue was still written as Python factories, just before it moved to one TOML
file per material. It pins that data migration as literal numbers: every value must come back
bit for bit and with the same type, and every source and note string unchanged. Change a value
there only together with its TOML file, on purpose.
"""

import json
from pathlib import Path

import pytest

from screwdoe.solver import materials

CAPTURED = json.loads((Path(__file__).parent / "materials_before_toml.json").read_text())[
    "materials"
]
BATCH_TIME_PREFIX = "concrete at batch_time_min="


def _assert_identical(actual, expected, path):
    """Equal values of the same type, recursively (0.1 == 0.1, but 1 is not 1.0)."""
    assert type(actual) is type(expected), f"{path}: {actual!r} is not a {type(expected)}"
    if isinstance(expected, dict):
        assert list(actual) == list(expected), f"{path}: keys {list(actual)} != {list(expected)}"
        for key, value in expected.items():
            _assert_identical(actual[key], value, f"{path}[{key!r}]")
    elif isinstance(expected, list):
        assert len(actual) == len(expected), f"{path}: length {len(actual)} != {len(expected)}"
        for i, (a, e) in enumerate(zip(actual, expected, strict=True)):
            _assert_identical(a, e, f"{path}[{i}]")
    else:
        assert actual == expected, f"{path}: {actual!r} != {expected!r}"


def _record(material):
    """``to_dict()`` as JSON would give it back, without keys added after the capture."""
    record = json.loads(json.dumps(material.to_dict()))
    record.pop("references", None)
    return record


def test_the_catalogue_lists_the_same_materials_in_the_same_order():
    library = [k for k in CAPTURED if not k.startswith(BATCH_TIME_PREFIX)]
    assert list(materials.names()) == library


@pytest.mark.parametrize("name", [k for k in CAPTURED if not k.startswith(BATCH_TIME_PREFIX)])
def test_every_material_loads_to_the_values_captured_before_the_move_to_data(name):
    _assert_identical(_record(materials.get(name)), CAPTURED[name], name)


@pytest.mark.parametrize("key", [k for k in CAPTURED if k.startswith(BATCH_TIME_PREFIX)])
def test_concrete_at_a_batch_time_loads_to_the_values_captured_before_the_move(key):
    material = materials.concrete(batch_time_min=float(key.removeprefix(BATCH_TIME_PREFIX)))
    _assert_identical(_record(material), CAPTURED[key], key)


# ----------------------------------------------------------------------------- the TOML files


def test_every_material_cites_the_works_its_source_and_notes_name():
    for name in materials.names():
        m = materials.get(name)
        assert m.references, name
        for ref in m.references:
            assert ref.label in m.source + m.notes, (name, ref.label)
            assert ref.citation and ref.gives
        assert m.to_dict()["references"][0]["label"] == m.references[0].label


@pytest.fixture
def catalogue(tmp_path, monkeypatch):
    """An empty catalogue folder in place of the shipped one (caches cleared around the test)."""
    monkeypatch.setattr(materials, "CATALOGUE", tmp_path)
    materials._read.cache_clear()
    materials._index.cache_clear()
    yield tmp_path
    materials._read.cache_clear()
    materials._index.cache_clear()


def _write(folder, name, text):
    (folder / f"{name}.toml").write_text(text)


def _copy(folder, name, edit=lambda text: text):
    shipped = Path(materials.__file__).parent / "catalogue" / f"{name}.toml"
    _write(folder, name, edit(shipped.read_text()))
    _write(folder, "index", f'materials = ["{name}"]\n')


def test_a_copied_file_loads_and_an_unlisted_file_is_refused(catalogue):
    _copy(catalogue, "fine-powder")
    assert materials.get("fine-powder").contact("fine-powder", "steel").friction == 0.35
    _write(catalogue, "sand", 'name = "sand"\n')
    materials._index.cache_clear()
    with pytest.raises(RuntimeError, match=r"index.toml lists \['fine-powder'\], the folder holds"):
        materials.names()


def test_an_unknown_or_missing_key_is_refused_with_the_file_and_the_key(catalogue):
    _copy(catalogue, "fine-powder", lambda t: t.replace("friction = 0.35", "fricton = 0.35"))
    with pytest.raises(
        ValueError,
        match=r"fine-powder.toml \[\[contacts\]\] 1 keys must be among pair, restitution, .*"
        r"got fricton",
    ):
        materials.get("fine-powder")


def test_a_value_out_of_range_is_refused_by_the_model(catalogue):
    _copy(catalogue, "fine-powder", lambda t: t.replace("restitution = 0.83", "restitution = 1.2"))
    with pytest.raises(ValueError, match=r"fine-powder restitution must be in \(0, 1\]"):
        materials.get("fine-powder")
