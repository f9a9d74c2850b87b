"""``demonstrations.load`` on empty, truncated, mistyped or hostile datasets: a clear ValueError."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import datasets
import numpy as np
import pytest

from tcl_sb3 import demonstrations as demos

FEATURES = datasets.Features(
    {
        "obs": datasets.List(datasets.List(datasets.Value("float32"))),
        "acts": datasets.List(datasets.List(datasets.Value("float32"))),
        "infos": datasets.List(datasets.Value("string")),
        "terminal": datasets.Value("bool"),
    }
)


def write(path: Path, columns: dict[str, list[Any]], **kwargs: Any) -> Path:
    datasets.Dataset.from_dict(columns, **kwargs).save_to_disk(str(path))
    return path


def one_row(**changes: Any) -> dict[str, list[Any]]:
    row = {
        "obs": [np.zeros((3, 2), dtype=np.float32)],
        "acts": [np.zeros((2, 1), dtype=np.float32)],
        "infos": [["{}", "{}"]],
        "terminal": [False],
    }
    return {**row, **changes}


def test_a_dataset_without_rows_names_the_directory(tmp_path: Path) -> None:
    empty = {"obs": [], "acts": [], "infos": [], "terminal": []}
    no_shard = write(tmp_path / "no_shard", empty, features=FEATURES)
    with pytest.raises(ValueError, match=r"no_shard hold no trajectories"):
        demos.load(no_shard)
    ds = datasets.Dataset.from_dict(empty, features=FEATURES)
    ds.save_to_disk(str(tmp_path / "one_shard"), num_shards=1)
    with pytest.raises(ValueError, match=r"one_shard hold no trajectories"):
        demos.load(tmp_path / "one_shard")


@pytest.mark.parametrize("keep", [0, 8, 0.5, -16])
def test_a_truncated_arrow_file_names_the_directory(tmp_path: Path, keep: float) -> None:
    good = demos.save(tmp_path / "good", [demos.load(write(tmp_path / "src", one_row()))[0]])
    bad = tmp_path / "bad"
    shutil.copytree(good, bad)
    arrow = next(bad.glob("*.arrow"))
    data = arrow.read_bytes()
    arrow.write_bytes(data[: int(len(data) * keep) if isinstance(keep, float) else keep])
    with pytest.raises(ValueError, match=r"bad are unreadable \(truncated or corrupt"):
        demos.load(bad)


@pytest.mark.parametrize(
    ("changes", "column"),
    [
        ({"terminal": ["False"]}, "terminal"),
        ({"terminal": [0]}, "terminal"),
        ({"obs": [[["a", "b"]] * 3]}, "obs"),
        ({"acts": [[[True]] * 2]}, "acts"),
        ({"infos": [[1, 2]]}, "infos"),
        ({"rews": [["x", "y"]]}, "rews"),
    ],
)
def test_column_types_are_checked(tmp_path: Path, changes: dict[str, Any], column: str) -> None:
    path = write(tmp_path / "d", one_row(**changes))
    with pytest.raises(ValueError, match=rf"column '{column}' holds .*imitation's format"):
        demos.load(path)


def test_the_string_false_is_not_true(tmp_path: Path) -> None:
    """The case that read as True: refused, while a real False reads as False."""
    assert demos.load(write(tmp_path / "ok", one_row()))[0].terminal is False
    with pytest.raises(ValueError, match="terminal"):
        demos.load(write(tmp_path / "bad", one_row(terminal=["False"])))


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"infos": [["{}"]]}, "trajectory 0 is malformed"),  # one info for two actions
        ({"obs": [[[0.0, 0.0], [0.0]]]}, "trajectory 0 is malformed"),  # ragged
        ({"acts": [[[0.0], [0.0], [0.0]]]}, "trajectory 0 is malformed"),  # obs = acts
        ({"infos": [["[" * 100_000 + "]" * 100_000, "{}"]]}, "MAX_JSON_DEPTH"),
        ({"infos": [[json.dumps({"x": "a" * 2**21}), "{}"]]}, "MAX_JSON_BYTES"),
    ],
)
def test_malformed_trajectories_name_the_directory(
    tmp_path: Path, changes: dict[str, Any], message: str
) -> None:
    path = write(tmp_path / "d", one_row(**changes))
    with pytest.raises(ValueError, match=message):
        demos.load(path)


def test_dataset_metadata_is_read_within_the_caps(tmp_path: Path) -> None:
    path = write(tmp_path / "d", one_row())
    (path / "state.json").write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ValueError, match="MAX_JSON_DEPTH"):
        demos.load(path)
    path = write(tmp_path / "e", one_row())
    (path / "dataset_info.json").write_text(" " * (2**20 + 1))
    with pytest.raises(ValueError, match="MAX_JSON_BYTES"):
        demos.load(path)
