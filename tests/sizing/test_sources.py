"""The independent variable-speed sources: data load, normalisation, bad files, independence."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from hvaclab.errors import ConfigError
from hvaclab.sizing import sources
from hvaclab.sizing.sources import (
    BTU_PER_HOUR,
    RATING_TEMP,
    heating_unit,
    load_source,
    load_sources,
    normalised,
    normalised_table,
    speed_cop_ratio,
    spread,
)

INDEPENDENT = ("sources.py", "reference_heating.py", "scop.py")
SIZING = Path(sources.__file__).parent


@pytest.mark.parametrize("name", INDEPENDENT)
def test_independent_modules_import_nothing_of_the_plant(name):
    tree = ast.parse((SIZING / name).read_text(encoding="utf-8"))
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0
            imported.add(node.module or "")
    ours = {m for m in imported if m.split(".")[0] == "hvaclab"}
    assert ours <= {"hvaclab.errors", "hvaclab.psychro", "hvaclab.sizing.reference"}, ours


def test_independent_modules_load_without_the_plant_in_a_fresh_interpreter():
    probe = (
        "import sys\n"
        "import importlib.util\n"
        "for name in ('reference', 'sources', 'reference_heating', 'scop'):\n"
        f"    path = {str(SIZING)!r} + '/' + name + '.py'\n"
        "    spec = importlib.util.spec_from_file_location('hvaclab.sizing.' + name, path)\n"
        "    module = importlib.util.module_from_spec(spec)\n"
        "    sys.modules[spec.name] = module\n"
        "    spec.loader.exec_module(module)\n"
        "src = sys.modules['hvaclab.sizing.sources']\n"
        "sc = sys.modules['hvaclab.sizing.scop']\n"
        "sc.scop(src.heating_unit(src.load_sources()[0]))\n"
        "print(sorted(m for m in sys.modules if m.startswith('hvaclab.plant')))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=True
    )
    assert result.stdout.strip() == "[]", result.stdout + result.stderr


def test_bundled_sources_load_with_their_citations():
    units = load_sources()
    assert len(units) == 6
    repositories = {u.citation["repository"] for u in units}
    assert repositories == {"NREL/OpenStudio-HPXML", "bigladder/resdx"}
    for unit in units:
        assert len(unit.citation["commit"]) == 40 and unit.citation["path"]
        for mode in ("cooling", "heating"):
            assert unit.rated(mode) is not None, (unit.id, mode)


def test_units_converted_by_hand():
    # Midea (OpenStudio-HPXML): 9100 Btu/h at COP 3.76, 95 °F, minimum speed; MUZ-GL15NAH2
    # (resdx): 14000 Btu/h for 1.08 kW at 95 °F, rated speed; 47 °F is 8.333 °C.
    by_id = {u.id: u for u in load_sources()}
    p = by_id["midea-ductless-3ton"].point("cooling", 35.0, "minimum")
    assert p.capacity == pytest.approx(9100.0 * 0.29307107)
    assert p.power == pytest.approx(9100.0 * 0.29307107 / 3.76)
    q = by_id["mitsubishi-muz-gl15nah2"].point("cooling", 35.0, "rated")
    assert q.power == pytest.approx(1080.0)
    assert q.cop == pytest.approx(14000.0 * BTU_PER_HOUR / 1080.0)
    assert RATING_TEMP["heating"] == pytest.approx(8.3333333)
    assert by_id["midea-ductless-3ton"].point("heating", -25.0, "minimum").cop == 1.52


def test_normalisation_by_the_units_rated_point():
    by_id = {u.id: u for u in load_sources()}
    rows = normalised(by_id["midea-ductless-3ton"], "cooling")
    rated = next(r for r in rows if r["speed"] == "rated" and r["temp_out"] == 35.0)
    assert rated["capacity_ratio"] == rated["power_ratio"] == rated["cop_ratio"] == 1.0
    low = next(r for r in rows if r["speed"] == "minimum" and r["temp_out"] == 35.0)
    assert low["capacity_ratio"] == pytest.approx(9100.0 / 36000.0)
    assert low["cop_ratio"] == pytest.approx(3.76 / 2.49)
    assert low["cop_ratio"] == pytest.approx(low["capacity_ratio"] / low["power_ratio"])
    # York has no nominal point: its file names the maximum speed as the rated one.
    york = by_id["york-hmh7-3ton"]
    assert york.rated_speed == "maximum"
    assert speed_cop_ratio(york, "cooling", 35.0, "minimum") == pytest.approx(4.47 / 2.64)
    assert speed_cop_ratio(york, "cooling", 27.78, "minimum") is None  # not at 27.78 exactly


def test_normalisation_makes_sizes_compare():
    # The same unit scaled by 2 in capacity and power has the same normalised table.
    unit = load_sources()[2]
    double = sources.SourceUnit(
        unit.id,
        unit.name,
        tuple(
            sources.SourcePoint(p.mode, p.temp_out, p.speed, 2 * p.capacity, 2 * p.power)
            for p in unit.points
        ),
        unit.citation,
        unit.rated_speed,
    )
    for a, b in zip(normalised(unit, "heating"), normalised(double, "heating"), strict=True):
        for key in ("capacity_ratio", "power_ratio", "cop_ratio"):
            assert a[key] == pytest.approx(b[key], rel=1e-12)


def test_spread_across_units():
    rows = normalised_table(load_sources())
    low, high, n = spread(rows, "cooling", 35.0, "minimum", "cop_ratio")
    # six units have a minimum-speed point at 95 °F: PUZ-HA36 (1.01) to York (1.69).
    assert n == 6
    assert 1.0 < low < 1.05 and 1.65 < high < 1.72
    assert spread(rows, "cooling", 99.0, "minimum", "cop_ratio")[2] == 0


def test_heating_unit_interpolates_the_table():
    by_id = {u.id: u for u in load_sources()}
    unit = by_id["mitsubishi-puz-a24nha7"]
    model = heating_unit(unit)
    q_max, cop_at, q_min = model(RATING_TEMP["heating"])
    assert q_max == pytest.approx(29000.0 * BTU_PER_HOUR)
    assert q_min == pytest.approx(9000.0 * BTU_PER_HOUR)
    assert cop_at(q_min) == pytest.approx(9000.0 * BTU_PER_HOUR / 450.0)
    # halfway between 17 °F and 47 °F the maximum capacity is the mean of both
    mid = 0.5 * ((17.0 - 32.0) / 1.8 + RATING_TEMP["heating"])
    assert model(mid)[0] == pytest.approx(0.5 * (16600.0 + 29000.0) * BTU_PER_HOUR)


def _write(tmp_path, text: str) -> Path:
    path = tmp_path / "bad_source.toml"
    path.write_text(text, encoding="utf-8")
    return path


GOOD_HEAD = """
[source]
id = "s"
name = "a source"
repository = "owner/repo"
temperature_unit = "C"
capacity_unit = "W"
"""
GOOD_UNIT = """
[[unit]]
id = "u"
name = "a unit"
path = "a/file"
commit = "0000000000000000000000000000000000000000"
cooling = [{ temp_out = 35.0, speed = "rated", capacity = 3000.0, cop = 3.0 }]
"""


def test_a_good_minimal_file_loads(tmp_path):
    (unit,) = load_source(_write(tmp_path, GOOD_HEAD + GOOD_UNIT))
    assert unit.rated("cooling").power == pytest.approx(1000.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("this is = = not toml", "not valid TOML"),
        ("[unit]\nid = 'u'", "missing the [source] table"),
        (GOOD_HEAD, "no [[unit]] tables"),
        (GOOD_HEAD + GOOD_UNIT.replace('speed = "rated"', 'speed = "turbo"'), "speed 'turbo'"),
        (GOOD_HEAD + GOOD_UNIT.replace("capacity = 3000.0", "capacity = -1.0"), "positive"),
        (GOOD_HEAD + GOOD_UNIT.replace("cop = 3.0", "cop = 3.0, power = 1.0"), "exactly one"),
        (GOOD_HEAD + GOOD_UNIT.replace("cop = 3.0", 'cop = "3"'), "must be a number"),
        (GOOD_HEAD.replace('"C"', '"K"') + GOOD_UNIT, "temperature_unit"),
        (GOOD_HEAD + GOOD_UNIT.replace('commit = "0', 'kommit = "0'), "'commit'"),
        (GOOD_HEAD + GOOD_UNIT + GOOD_UNIT, "ids repeat"),
    ],
)
def test_a_bad_source_file_is_a_config_error_naming_file_and_problem(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_source(path)
    assert str(path) in str(info.value)
    assert message in str(info.value)


def test_a_missing_source_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="cannot be read"):
        load_source(tmp_path / "nope.toml")
