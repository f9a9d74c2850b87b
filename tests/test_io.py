"""Atomic writes of JSON and npz files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tcl_sb3.common.io import write_json_atomic, write_npz_atomic


def test_writes_accept_str_and_path(tmp_path: Path) -> None:
    json_path = write_json_atomic(str(tmp_path / "sub" / "a.json"), {"x": 1})
    assert isinstance(json_path, Path) and json.loads(json_path.read_text()) == {"x": 1}
    npz_path = write_npz_atomic(str(tmp_path / "b.npz"), {"w": np.arange(3)})
    with np.load(npz_path, allow_pickle=False) as data:
        np.testing.assert_array_equal(data["w"], np.arange(3))
    assert (json_path.stat().st_mode & 0o777) == 0o644


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    path = write_json_atomic(tmp_path / "a.json", {"kept": True})
    with pytest.raises(ValueError):
        write_json_atomic(path, {"bad": float("nan")})  # allow_nan=False
    assert json.loads(path.read_text()) == {"kept": True}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]
