"""The design store: designs kept on disk between commands, read back only for the same plant
and the same code."""

from __future__ import annotations

import numpy as np
import pytest

from hvaclab.design import cached_design, clear_design_cache, store
from hvaclab.plant.fingerprint import plant_fingerprint


@pytest.fixture
def fresh(monkeypatch):
    """No design of this process's cache: each call designs or reads the store."""
    clear_design_cache()
    yield
    clear_design_cache()


def _same_model(a, b) -> None:
    for name in ("A", "B", "C", "D"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_a_design_is_kept_and_read_back_to_the_bit(short_plant, tmp_path, fresh):
    with store.using(tmp_path):
        made = cached_design("mpc_model", short_plant)
        files = list(tmp_path.glob("design-mpc_model-*.pkl"))
        assert len(files) == 1
        assert made.stored is None  # made here
        clear_design_cache()
        read = cached_design("mpc_model", short_plant)
    assert read.stored == str(files[0])
    assert read.provenance()["stored"] == str(files[0])
    _same_model(made.result, read.result)
    assert read.plant == made.plant
    assert plant_fingerprint(short_plant)["hash"] in files[0].name


def test_without_a_store_nothing_is_written_or_read(short_plant, tmp_path, fresh, monkeypatch):
    with store.using(tmp_path):
        cached_design("mpc_model", short_plant)
    clear_design_cache()
    kept = list(tmp_path.iterdir())
    assert not store.enabled()
    again = cached_design("mpc_model", short_plant)  # outside using(): designed afresh
    assert again.stored is None
    assert list(tmp_path.iterdir()) == kept
    monkeypatch.setenv("HVACLAB_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("HVACLAB_DESIGN_STORE", "0")  # the default store off ...
    clear_design_cache()
    with store.using():
        assert not store.enabled()
        assert cached_design("mpc_model", short_plant).stored is None
    monkeypatch.setenv("HVACLAB_DESIGN_STORE", "1")  # ... and on: under the cache folder
    clear_design_cache()
    with store.using() as place:
        assert place == tmp_path / "designs"
        cached_design("mpc_model", short_plant)
    assert len(list(place.glob("design-mpc_model-*.pkl"))) == 1


def test_other_code_or_a_damaged_file_misses_the_store(short_plant, tmp_path, fresh, monkeypatch):
    with store.using(tmp_path):
        cached_design("mpc_model", short_plant)
        (path,) = tmp_path.glob("design-*.pkl")
        path.write_bytes(b"not a pickle")
        clear_design_cache()
        remade = cached_design("mpc_model", short_plant)
        assert remade.stored is None  # the damaged file is not read ...
        assert path.read_bytes() != b"not a pickle"  # ... and is written again
        monkeypatch.setattr(store, "code_digest", lambda: "other-code")
        clear_design_cache()
        assert cached_design("mpc_model", short_plant).stored is None  # another code's key
    assert len(list(tmp_path.glob("design-*.pkl"))) == 2


def test_the_code_digest_changes_with_any_source_file(tmp_path):
    from pathlib import Path

    import hvaclab

    assert store.code_digest() == store.source_tree_digest(Path(hvaclab.__file__).parent)
    (tmp_path / "plant").mkdir()
    (tmp_path / "plant" / "plant.py").write_text("x = 1\n")
    before = store.source_tree_digest(tmp_path)
    (tmp_path / "plant" / "plant.py").write_text("x = 2\n")
    edited = store.source_tree_digest(tmp_path)
    (tmp_path / "new.py").write_text("")
    added = store.source_tree_digest(tmp_path)
    assert len({before, edited, added}) == 3


def test_a_read_only_store_costs_the_time_not_the_design(short_plant, tmp_path, fresh):
    target = tmp_path / "not-a-folder"
    target.write_text("a file where the store's folder would be")
    with store.using(target):
        made = cached_design("mpc_model", short_plant)
    assert made.stored is None and made.result is not None


def test_a_plant_on_another_site_is_another_plant(short_plant):
    # The sun's position, and so the solar gains, follow the site: its designs are not these.
    import dataclasses

    from hvaclab.plant.fingerprint import fingerprint

    here = plant_fingerprint(short_plant)
    for change in ({"latitude": -30.0}, {"longitude": 40.0}, {"altitude": 900.0}):
        there = dataclasses.replace(short_plant.weather, **change)
        moved = fingerprint(short_plant.house, short_plant.heat_pump, there, short_plant.dt)
        assert moved["hash"] != here["hash"], change
    same = dataclasses.replace(short_plant.weather)
    again = fingerprint(short_plant.house, short_plant.heat_pump, same, short_plant.dt)
    assert again["hash"] == here["hash"]


def test_a_file_others_may_write_is_not_read(short_plant, tmp_path, fresh):
    # A pickle runs code as it loads: a design file or folder another user may write is ignored.
    with store.using(tmp_path):
        cached_design("mpc_model", short_plant)
        (path,) = tmp_path.glob("design-*.pkl")
        assert not path.stat().st_mode & 0o022  # kept writable by its owner only
        for target in (path, tmp_path):
            mode = target.stat().st_mode
            target.chmod(mode | 0o002)
            clear_design_cache()
            assert cached_design("mpc_model", short_plant).stored is None, target
            target.chmod(mode & ~0o022)
        clear_design_cache()
        assert cached_design("mpc_model", short_plant).stored == str(path)


def test_a_plugin_s_design_is_not_kept(short_plant, tmp_path, fresh, monkeypatch):
    # The code digest covers hvaclab's sources only: a plugin's design is made in each command.
    from hvaclab.design import records

    def plugin_design(plant):
        return {"gain": 1.0}

    plugin_design.__module__ = "my_plugin.designs"
    monkeypatch.setitem(records.DESIGNS, "plugin_model", plugin_design)
    with store.using(tmp_path):
        made = cached_design("plugin_model", short_plant)
        clear_design_cache()
        again = cached_design("plugin_model", short_plant)
    assert made.result == again.result == {"gain": 1.0}
    assert again.stored is None
    assert not list(tmp_path.glob("design-plugin_model-*"))


@pytest.mark.parametrize("value", ["0", "false", "No", " off "])
def test_the_default_store_is_turned_off_by_any_usual_no(value, tmp_path, monkeypatch):
    monkeypatch.setenv("HVACLAB_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("HVACLAB_DESIGN_STORE", value)
    with store.using():
        assert not store.enabled()


def test_the_code_digest_follows_what_changes_the_numbers(tmp_path, monkeypatch):
    # numba's pure-Python fallback differs from the kernels in the last digits; pvlib computes
    # the solar gains.
    assert {"numpy", "scipy", "CoolProp", "numba", "pvlib"} <= set(store.LIBRARIES)
    (tmp_path / "a.py").write_text("x = 1\n")
    monkeypatch.delenv("NUMBA_DISABLE_JIT", raising=False)
    compiled = store.source_tree_digest(tmp_path)
    monkeypatch.setenv("NUMBA_DISABLE_JIT", "1")
    assert store.source_tree_digest(tmp_path) != compiled
