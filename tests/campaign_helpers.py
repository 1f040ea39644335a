"""Small campaign specs for the tests (seconds each) and a comparison of two result directories."""
from __future__ import annotations

from pathlib import Path

import yaml

GOALS = "t,x,y\n0,0.05,0.02\n0.3,-0.03,0.04\n"

#: A small campaign with every kind of output and several kinds of variable.
MIXED = {
    "mechanism": "planar_symmetric", "seed": 11, "samples": 24, "chunk": 4,
    "variables": {"preload": {"dist": "normal", "std": 4.0},
                  "cable_stiffness": {"dist": "uniform", "half_width": 2000.0},
                  "pulley_offsets": {"*": {"dist": "normal", "std": 0.002}, "A1": {"dist": "uniform", "half_width": [0.003, 0.0]}}},
    "maps": {"grid": 13, "payload": [4.0, 4.0], "probability": 0.9},
    "trajectories": {"samples": 2, "runs": [{"goals": "goals.csv", "duration": 0.5}]},
}


def write_spec(directory: Path, spec: dict, name: str = "spec.yaml") -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "goals.csv").write_text(GOALS)
    path = directory / name
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def tables(out: Path) -> dict:
    import pyarrow.parquet as pq
    return {p.stem: pq.read_table(p) for p in sorted(Path(out).glob("*.parquet"))}


def assert_same_results(a: Path, b: Path) -> None:
    """Every results table of two campaign directories is equal, value for value (NaN nowhere:
    a value that does not apply is null), and both hold the same finished tasks."""
    ta, tb = tables(a), tables(b)
    assert ta.keys() == tb.keys() and ta
    for name in ta:
        assert ta[name].equals(tb[name]), f"{name}.parquet differs between {a} and {b}"
    assert sorted(p.name for p in (a / "tasks").iterdir()) == sorted(p.name for p in (b / "tasks").iterdir())
