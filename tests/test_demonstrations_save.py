"""``demonstrations.save`` never deletes what is not a dataset, and swaps datasets atomically."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tcl_sb3 import demonstrations as demos
from tcl_sb3.demonstrations import serialize


def trajs(seed: int, n: int = 2) -> list[Any]:
    rng = np.random.default_rng(seed)
    return [
        demos.make_trajectory(
            rng.normal(size=(5, 3)).astype(np.float32),
            rng.uniform(-1, 1, size=(4, 2)).astype(np.float32),
            [{"cost": 0.0}] * 4,
            terminal=bool(seed % 2),
            rews=rng.normal(size=4),
        )
        for _ in range(n)
    ]


def same(a: list[Any], b: list[Any]) -> bool:
    return len(a) == len(b) and all(
        np.array_equal(x.obs, y.obs) and np.array_equal(x.acts, y.acts)
        for x, y in zip(a, b, strict=True)
    )


def listing(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir())


def test_a_directory_that_is_not_a_dataset_is_refused(tmp_path: Path) -> None:
    thesis = tmp_path / "work"
    thesis.mkdir()
    (thesis / "thesis.tex").write_text("years of work")
    with pytest.raises(ValueError, match=r"not a demonstrations dataset.*thesis\.tex.*overwrite"):
        demos.save(thesis, trajs(0))
    assert listing(thesis) == ["thesis.tex"]
    assert listing(tmp_path) == ["work"]  # no temporary left
    # The user asks for it explicitly: replaced
    demos.save(thesis, trajs(0), overwrite=True)
    assert same(demos.load(thesis), trajs(0))
    assert not (thesis / "thesis.tex").exists()


def test_a_dataset_with_a_user_file_inside_is_refused(tmp_path: Path) -> None:
    target = demos.save(tmp_path / "d", trajs(0))
    (target / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match=r"notes\.txt"):
        demos.save(target, trajs(1))
    assert (target / "notes.txt").read_text() == "mine"
    assert same(demos.load(target), trajs(0))


@pytest.mark.parametrize("overwrite", [False, True])
def test_a_file_is_refused(tmp_path: Path, overwrite: bool) -> None:
    path = tmp_path / "demos"
    path.write_text("not a directory")
    with pytest.raises(ValueError, match="it is a file"):
        demos.save(path, trajs(0), overwrite=overwrite)
    assert path.read_text() == "not a directory"
    assert listing(tmp_path) == ["demos"]


def test_datasets_and_empty_directories_are_replaced(tmp_path: Path) -> None:
    target = demos.save(tmp_path / "d", trajs(0))
    marker = json.loads((target / demos.MARKER).read_text())
    assert marker == {
        "format": "tcl_sb3.demonstrations",
        "version": 1,
        "n_trajectories": 2,
        "n_steps": 8,
    }
    demos.save(target, trajs(1, n=3))
    assert same(demos.load(target), trajs(1, n=3))
    assert listing(tmp_path) == ["d"]
    (tmp_path / "empty").mkdir()
    demos.save(tmp_path / "empty", trajs(2))
    assert same(demos.load(tmp_path / "empty"), trajs(2))


def test_a_dataset_imitation_wrote_is_recognised(tmp_path: Path) -> None:
    im_serialize = pytest.importorskip("imitation.data.serialize")
    im_serialize.save(tmp_path / "theirs", trajs(0))
    assert not (tmp_path / "theirs" / demos.MARKER).exists()
    demos.save(tmp_path / "theirs", trajs(1))
    assert same(demos.load(tmp_path / "theirs"), trajs(1))
    # ... and imitation reads ours, marker and all
    assert same(list(im_serialize.load(tmp_path / "theirs")), trajs(1))


def test_the_replacement_is_one_exchange(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The old dataset never leaves the path: it is swapped with the new one in one call."""
    target = demos.save(tmp_path / "d", trajs(0))
    calls: list[tuple[Path, Path]] = []
    exchange = serialize._rename_exchange

    def spy(a: Path, b: Path) -> bool:
        assert same(demos.load(b), trajs(0))  # just before: the old one, complete
        done = exchange(a, b)
        assert done, "this file system exchanges directories (Linux)"
        assert same(demos.load(b), trajs(1))  # just after: the new one, complete
        calls.append((a, b))
        return done

    def no_rename(src: Any, dst: Any) -> None:
        raise AssertionError(f"rename {src} -> {dst}: the target would be missing a moment")

    monkeypatch.setattr(serialize, "_rename_exchange", spy)
    monkeypatch.setattr(os, "rename", no_rename)
    demos.save(target, trajs(1))
    assert len(calls) == 1 and calls[0][1] == target
    monkeypatch.undo()
    assert listing(tmp_path) == ["d"]


def test_a_failed_exchange_keeps_the_old_dataset(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = demos.save(tmp_path / "d", trajs(0))

    def fail(a: Path, b: Path) -> bool:
        raise OSError("device error")

    monkeypatch.setattr(serialize, "_rename_exchange", fail)
    with pytest.raises(OSError, match="device error"):
        demos.save(target, trajs(1))
    assert same(demos.load(target), trajs(0))
    assert listing(tmp_path) == ["d"]


class _FailSecondRename:
    """``os.rename`` that fails on its second call (the fallback's rename of the new one in)."""

    def __init__(self) -> None:
        self.calls = 0
        self.rename = os.rename

    def __call__(self, src: Any, dst: Any) -> None:
        self.calls += 1
        if self.calls == 2:
            raise OSError("interrupted")
        self.rename(src, dst)


def test_fallback_without_exchange(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Where directories cannot be exchanged: two renames, the old one moved back on failure."""
    target = demos.save(tmp_path / "d", trajs(0))
    monkeypatch.setattr(serialize, "_rename_exchange", lambda a, b: False)
    demos.save(target, trajs(1))
    assert same(demos.load(target), trajs(1))
    assert listing(tmp_path) == ["d"]
    monkeypatch.setattr(os, "rename", _FailSecondRename())
    with pytest.raises(OSError, match="interrupted"):
        demos.save(target, trajs(2))
    monkeypatch.undo()
    assert same(demos.load(target), trajs(1))
    assert listing(tmp_path) == ["d"]


def test_a_crash_between_the_fallback_renames_loses_nothing(tmp_path: Path) -> None:
    """The state a kill between the two renames leaves: only the backup. Both read it."""
    target = demos.save(tmp_path / "d", trajs(0))
    backup = tmp_path / ".d.tcl-backup"
    os.rename(target, backup)
    shutil.copytree(backup, tmp_path / ".d.tmp-deadbeef")  # the new one, never renamed in
    with pytest.warns(UserWarning, match="interrupted save"):
        assert same(demos.load(target), trajs(0))
    # The next save puts the old one back first (and then replaces it as asked)
    demos.save(target, trajs(1))
    assert same(demos.load(target), trajs(1))
    assert not backup.exists()
    # A save refused by its checks still restores the old dataset
    os.rename(target, backup)
    with pytest.raises(ValueError, match="No trajectories"):
        demos.save(target, [])
    with pytest.raises(ValueError, match="Some trajectories have rewards"):
        demos.save(
            target,
            [
                *trajs(0, n=1),
                demos.make_trajectory(np.zeros((2, 3)), np.zeros((1, 2)), None, False),
            ],
        )
    assert backup.exists()  # the input checks come first: nothing touched
    demos.save(target, trajs(2))
    assert same(demos.load(target), trajs(2)) and not backup.exists()


def test_a_symlink_to_a_dataset_keeps_the_link(tmp_path: Path) -> None:
    real = demos.save(tmp_path / "real", trajs(0))
    link = tmp_path / "link"
    link.symlink_to(real, target_is_directory=True)
    demos.save(link, trajs(1))
    assert link.is_symlink() and same(demos.load(real), trajs(1))


def test_the_target_can_be_checked_before_any_work(tmp_path: Path) -> None:
    """What a recorder calls before spending time on episodes: save's checks, no write."""
    demos.check_save_target(tmp_path / "new")
    demos.check_save_target(demos.save(tmp_path / "d", trajs(0)))
    (tmp_path / "work").mkdir()
    (tmp_path / "work" / "thesis.tex").write_text("x")
    with pytest.raises(ValueError, match="overwrite=True"):
        demos.check_save_target(tmp_path / "work")
    demos.check_save_target(tmp_path / "work", overwrite=True)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="it is a file"):
        demos.check_save_target(tmp_path / "file", overwrite=True)
    assert listing(tmp_path) == ["d", "file", "work"]
    assert listing(tmp_path / "work") == ["thesis.tex"]
