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
