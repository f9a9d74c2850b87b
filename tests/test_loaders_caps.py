"""Loaders check a file's claims against documented caps before allocating anything.

Every hostile file here is a few kilobytes: the headers claim gigabytes, and the test
asserts a fast ``ValueError`` naming the cap (and, with ``tracemalloc``, that nothing
large was allocated).
"""

from __future__ import annotations

import io
import json
import struct
import time
import tracemalloc
import zipfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import tcl_gym  # noqa: F401  (registers the TCL/ envs)
from tcl_sb3.baselines import FeatureConstraint
from tcl_sb3.common import reward_nets, safe_load
from tcl_sb3.common.constraint import LearnedConstraint, LearnedReward
from tcl_sb3.common.reward_nets import (
    MlpRewardNet,
    TransformedRewardNet,
    reward_net_from_config,
    reward_net_parameter_shapes,
)
from tcl_sb3.experts import POLICY_ACTIVATIONS, load_policy_weights, save_policy_weights
from tcl_sb3.transfer import load_constraint


def make_constraint() -> LearnedConstraint:
    th.manual_seed(0)
    reward = MlpRewardNet(3, 2, hidden_sizes=(8, 8), activation="tanh")
    task = MlpRewardNet(3, 2, obs_indices=[0, 1], use_action=False, feature_transform="norm")
    return LearnedConstraint.from_decomposition(
        reward, task, threshold=0.25, action_low=[-1, -1], action_high=[1, 1]
    )


def npy_bytes(header: dict[str, Any], data: bytes = b"") -> bytes:
    """An npy entry with a crafted header (the data need not match it)."""
    buffer = io.BytesIO()
    np.lib.format.write_array_header_1_0(buffer, header)
    return buffer.getvalue() + data


def array_bytes(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, array, allow_pickle=False)
    return buffer.getvalue()


def write_zip(path: Path, entries: dict[str, bytes]) -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in entries.items():
            archive.writestr(f"{name}.npy", data)
    return path


def entries_of(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as archive:
        return {info.filename[:-4]: archive.read(info) for info in archive.infolist()}


def metadata_of(path: Path) -> dict[str, Any]:
    with np.load(path, allow_pickle=False) as data:
        metadata: dict[str, Any] = json.loads(str(data["metadata"]))
    return metadata


def with_metadata(path: Path, out: Path, metadata: Any) -> Path:
    entries = entries_of(path)
    text = metadata if isinstance(metadata, str) else json.dumps(metadata)
    entries["metadata"] = array_bytes(np.array(text))
    return write_zip(out, entries)


@contextmanager
def cheap(seconds: float = 2.0, megabytes: float = 50.0) -> Iterator[None]:
    """Assert the block is fast and allocates little through Python / numpy."""
    tracemalloc.start()
    start = time.perf_counter()
    try:
        yield
    finally:
        elapsed = time.perf_counter() - start
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    assert elapsed < seconds, f"took {elapsed:.1f} s"
    assert peak < megabytes * 2**20, f"allocated {peak / 2**20:.0f} MiB"


def forbid_building(monkeypatch: pytest.MonkeyPatch) -> None:
    """From here on, building a reward net or a linear layer fails the test."""

    def refuse(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("a net was built before the file was checked")

    monkeypatch.setattr(MlpRewardNet, "__init__", refuse)
    monkeypatch.setattr(th.nn.Linear, "__init__", refuse)


# ------------------------------------------------------------------ nets from a file
@pytest.fixture
def good(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A saved constraint file; from here on, building a net fails the test."""
    path = make_constraint().save(tmp_path / "c.npz")
    forbid_building(monkeypatch)
    return path


def with_hidden_sizes(good: Path, path: Path, hidden_sizes: list[int]) -> Path:
    """The constraint file ``good`` copied to ``path``, its reward net with ``hidden_sizes``."""
    metadata = metadata_of(good)
    metadata["terms"][1]["net"]["hidden_sizes"] = hidden_sizes
    return with_metadata(good, path, metadata)


def test_a_net_over_the_parameter_cap_is_refused_before_building(
    good: Path, tmp_path: Path
) -> None:
    bad = with_hidden_sizes(good, tmp_path / "wide.npz", [60000, 60000])
    assert bad.stat().st_size < 50_000
    with cheap(), pytest.raises(ValueError, match="MAX_NET_PARAMETERS = 4,194,304"):
        LearnedConstraint.load(bad)
    deep = with_hidden_sizes(good, tmp_path / "deep.npz", [1] * (safe_load.MAX_HIDDEN_LAYERS + 1))
    with pytest.raises(ValueError, match="MAX_HIDDEN_LAYERS = 16"):
        LearnedConstraint.load(deep)


def test_net_shapes_are_checked_against_the_stored_weights_before_building(
    good: Path, tmp_path: Path
) -> None:
    # The stored weights are [8, 8].
    bad = with_hidden_sizes(good, tmp_path / "bad.npz", [64, 64])
    with pytest.raises(ValueError, match=r"reward.mlp.0.weight has shape \(8, 5\).*\(64, 5\)"):
        LearnedConstraint.load(bad)
    entries = entries_of(good)
    entries["reward.mlp.0.weight"] = array_bytes(np.zeros((8, 5), dtype=np.int8))
    with pytest.raises(ValueError, match="dtype int8"):
        LearnedConstraint.load(write_zip(tmp_path / "int8.npz", entries))


@pytest.mark.parametrize(
    "config",
    [
        MlpRewardNet(5, 2, hidden_sizes=(7, 3)).config(),
        MlpRewardNet(5, 2, obs_indices=[1, 3], use_action=False, hidden_sizes=()).config(),
        MlpRewardNet(5, 2, obs_indices=[0, 4], feature_transform="norm").config(),
        TransformedRewardNet(MlpRewardNet(5, 2, hidden_sizes=(4,)), "sigmoid").config(),
    ],
)
def test_parameter_shapes_are_those_of_the_built_net(config: dict[str, Any]) -> None:
    built = {k: tuple(v.shape) for k, v in reward_net_from_config(config).state_dict().items()}
    assert reward_net_parameter_shapes(config) == built


def test_reward_net_configs_are_checked_field_by_field() -> None:
    config = MlpRewardNet(5, 2).config()
    for field, value, message in [
        ("hidden_sizes", "64", "hidden_sizes must be a list of integers"),
        ("hidden_sizes", [True], "hidden_sizes must be a list of integers"),
        ("obs_indices", 3, "obs_indices must be a list"),
        ("use_action", "yes", "use_action"),
        ("action_dim", 0, "action_dim"),
    ]:
        with pytest.raises(ValueError, match=message):
            reward_net_parameter_shapes({**config, field: value})
    with pytest.raises(ValueError, match="no"):
        reward_net_parameter_shapes({k: v for k, v in config.items() if k != "hidden_sizes"})


# ------------------------------------------------------------------ npz archives
def _constraint_file(tmp_path: Path) -> Path:
    return make_constraint().save(tmp_path / "c.npz")


def _reward_file(tmp_path: Path) -> Path:
    return LearnedReward(
        {"r": (1.0, MlpRewardNet(3, 2))}, action_low=[-1] * 2, action_high=[1] * 2
    ).save(tmp_path / "r.npz")


def _feature_file(tmp_path: Path) -> Path:
    fc = FeatureConstraint([0], [-1.0], [1.0], observation_dim=3, action_low=[-1], action_high=[1])
    return fc.save(tmp_path / "fc.npz")


def _policy_file(tmp_path: Path) -> Path:
    from tcl_sb3 import SACLag

    model = SACLag("MlpPolicy", "TCL/WallFollow-v0", policy_kwargs={"net_arch": [8]}, seed=0)
    return save_policy_weights(model, tmp_path / "p.npz")


LOADERS: dict[str, tuple[Callable[[Path], Path], Callable[[Path], Any]]] = {
    "LearnedConstraint": (_constraint_file, LearnedConstraint.load),
    "LearnedReward": (_reward_file, LearnedReward.load),
    "FeatureConstraint": (_feature_file, FeatureConstraint.load),
    "load_constraint": (_constraint_file, load_constraint),
    "load_policy_weights": (
        _policy_file,
        lambda path: load_policy_weights(path, gym.make("TCL/WallFollow-v0")),
    ),
}


@pytest.fixture(params=sorted(LOADERS))
def loader(request: pytest.FixtureRequest, tmp_path: Path) -> tuple[Path, Callable[[Path], Any]]:
    make, load = LOADERS[request.param]
    return make(tmp_path), load


def test_every_loader_reads_its_own_file(loader: tuple[Path, Callable[[Path], Any]]) -> None:
    path, load = loader
    assert load(path) is not None


@pytest.mark.parametrize(
    ("descr", "shape", "message"),
    [
        # A header claiming a huge array: refused unallocated.
        ("<f8", (10**9,), r"shape \(1000000000,\).*MAX_NPZ_BYTES"),
        # An entry declaring more than it holds: truncated.
        ("<f4", (10**6,), "truncated or corrupt"),
    ],
    ids=["huge", "truncated"],
)
def test_an_entry_whose_header_overstates_its_data_is_refused(
    loader: tuple[Path, Callable[[Path], Any]],
    tmp_path: Path,
    descr: str,
    shape: tuple[int, ...],
    message: str,
) -> None:
    path, load = loader
    entries = entries_of(path)
    victim = next(name for name in entries if name != "metadata")
    entries[victim] = npy_bytes({"descr": descr, "fortran_order": False, "shape": shape}, b"x")
    with cheap(), pytest.raises(ValueError, match=message):
        load(write_zip(tmp_path / "bad.npz", entries))


def test_zip_sizes_are_checked_before_decompressing(
    loader: tuple[Path, Callable[[Path], Any]], tmp_path: Path
) -> None:
    """A zip directory stating 3.7 GiB for an entry: refused before it is inflated."""
    path, load = loader
    data = bytearray(path.read_bytes())
    central = data.index(b"PK\x01\x02")  # first central-directory record
    struct.pack_into("<I", data, central + 24, 0xF0000000)  # its uncompressed size
    bomb = tmp_path / "bomb.npz"
    bomb.write_bytes(bytes(data))
    with cheap(), pytest.raises(ValueError, match=r"zip directory.*MAX_NPZ_BYTES"):
        load(bomb)


def test_too_many_entries_and_object_arrays_are_refused(tmp_path: Path) -> None:
    tiny = array_bytes(np.zeros(1))
    many = write_zip(tmp_path / "many.npz", {f"e{i}": tiny for i in range(1025)})
    with pytest.raises(ValueError, match=r"1,025 entries.*MAX_NPZ_ENTRIES"):
        LearnedConstraint.load(many)
    objects = npy_bytes({"descr": "|O", "fortran_order": False, "shape": (1,)}, b"\x80\x04N.")
    with pytest.raises(ValueError, match="would need pickle"):
        LearnedConstraint.load(write_zip(tmp_path / "objects.npz", {"metadata": objects}))
    with pytest.raises(ValueError, match="not an array"):
        with zipfile.ZipFile(tmp_path / "text.npz", "w") as archive:
            archive.writestr("notes.txt", "hello")
        LearnedConstraint.load(tmp_path / "text.npz")


# ------------------------------------------------------------------ JSON
def test_deep_or_long_metadata_is_a_value_error(tmp_path: Path) -> None:
    good = _constraint_file(tmp_path)
    deep = with_metadata(good, tmp_path / "deep.npz", "[" * 100_000 + "]" * 100_000)
    with cheap(), pytest.raises(ValueError, match=r"nested 100,000 levels.*MAX_JSON_DEPTH = 64"):
        LearnedConstraint.load(deep)
    long = with_metadata(good, tmp_path / "long.npz", json.dumps({"x": "a" * 2**21}))
    with pytest.raises(ValueError, match="MAX_JSON_BYTES"):
        LearnedConstraint.load(long)
    metadata = metadata_of(good)
    nan = with_metadata(good, tmp_path / "nan.npz", json.dumps({**metadata, "offset": math_nan()}))
    with pytest.raises(ValueError, match="NaN is not a finite number"):
        LearnedConstraint.load(nan)


def math_nan() -> float:
    return float("nan")


def test_json_depth_ignores_brackets_in_strings() -> None:
    assert safe_load.json_depth('{"a": "[[[[{{{{", "b": [1, [2]]}') == 3
    assert safe_load.json_depth('"\\"[[["') == 0
    assert safe_load.loads_json('{"a": [1, [2]]}', what="x") == {"a": [1, [2]]}
    with pytest.raises(ValueError, match="x is not JSON"):
        safe_load.loads_json("{oops", what="x")
    with pytest.raises(ValueError, match="overflows"):
        safe_load.loads_json("1e999", what="x")
    assert safe_load.loads_json("[NaN]", what="x", allow_nan=True)[0] != 0


def test_read_json_file_checks_the_size_first(tmp_path: Path) -> None:
    big = tmp_path / "big.json"
    big.write_text(" " * (safe_load.MAX_JSON_BYTES + 1))
    with pytest.raises(ValueError, match="MAX_JSON_BYTES"):
        safe_load.read_json_file(big)
    with pytest.raises(FileNotFoundError):
        safe_load.read_json_file(tmp_path / "missing.json")


# ------------------------------------------------------------------ policy weights
def test_policy_activation_comes_from_an_allow_list(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    good = _policy_file(tmp_path)
    metadata = metadata_of(good)
    from tcl_sb3.sac_lag import SACLag

    def refuse(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("a model was built before the file was checked")

    monkeypatch.setattr(SACLag, "__init__", refuse)
    env = gym.make("TCL/WallFollow-v0")
    bad = with_metadata(good, tmp_path / "t.npz", {**metadata, "activation_fn": "Transformer"})
    with cheap(), pytest.raises(ValueError, match=r"Unknown activation 'Transformer'.*'ReLU'"):
        load_policy_weights(bad, env)
    wide = with_metadata(good, tmp_path / "w.npz", {**metadata, "net_arch": [60000, 60000]})
    with cheap(), pytest.raises(ValueError, match="MAX_NET_PARAMETERS"):
        load_policy_weights(wide, env)
    other = with_metadata(good, tmp_path / "o.npz", {**metadata, "net_arch": [16]})
    with pytest.raises(ValueError, match=r"latent_pi.0.weight has shape \(8, 3\).*\(16, 3\)"):
        load_policy_weights(other, env)
    strings = with_metadata(good, tmp_path / "s.npz", {**metadata, "net_arch": "64"})
    with pytest.raises(ValueError, match="net_arch must be a list of integers"):
        load_policy_weights(strings, env)
    assert set(POLICY_ACTIVATIONS) == {c.__name__ for c in reward_nets.ACTIVATIONS.values()}


def test_an_actor_with_another_activation_cannot_be_saved(tmp_path: Path) -> None:
    from tcl_sb3 import SACLag

    model = SACLag(
        "MlpPolicy",
        "TCL/WallFollow-v0",
        policy_kwargs={"net_arch": [8], "activation_fn": th.nn.Hardswish},
        seed=0,
    )
    with pytest.raises(ValueError, match="Hardswish cannot be stored"):
        save_policy_weights(model, tmp_path / "p.npz")
