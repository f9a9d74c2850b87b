"""Demonstrations in imitation's format: both directions, safety, atomic writes."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tcl_sb3 import demonstrations as demos
from tcl_sb3.demonstrations import serialize

from .helpers import run_python


def make_trajs(n: int = 3, t: int = 10, obs_dim: int = 3, seed: int = 0) -> list:
    rng = np.random.default_rng(seed)
    return [
        demos.make_trajectory(
            rng.normal(size=(t + 1, obs_dim)).astype(np.float32),
            rng.uniform(-1, 1, size=(t, 2)).astype(np.float32),
            [{"cost": float(i % 2), "is_success": i == t - 1} for i in range(t)],
            terminal=False,
            rews=rng.normal(size=t),
        )
        for _ in range(n)
    ]


def assert_same(a: list, b: list) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.obs, y.obs)
        np.testing.assert_array_equal(x.acts, y.acts)
        np.testing.assert_array_equal(x.rews, y.rews)
        assert list(x.infos) == list(y.infos)
        assert x.terminal == y.terminal


def test_round_trip(tmp_path: Path) -> None:
    trajs = make_trajs()
    demos.save(tmp_path / "d", trajs)
    assert_same(trajs, demos.load(tmp_path / "d"))


def test_imitation_reads_ours_and_we_read_imitations(tmp_path: Path) -> None:
    serialize_im = pytest.importorskip("imitation.data.serialize")
    from imitation.data import types as im_types

    trajs = make_trajs()
    demos.save(tmp_path / "ours", trajs)
    theirs = serialize_im.load(tmp_path / "ours")
    assert isinstance(theirs[0], im_types.TrajectoryWithRew)
    assert_same(trajs, list(theirs))

    serialize_im.save(tmp_path / "theirs", trajs)
    back = demos.load(tmp_path / "theirs")
    assert isinstance(back[0], im_types.TrajectoryWithRew)
    assert_same(trajs, back)
    # imitation's flatten and ours agree.
    from imitation.data.rollout import flatten_trajectories

    a, b = flatten_trajectories(trajs), demos.flatten_trajectories(trajs)
    for name in ("obs", "acts", "next_obs", "dones"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_malicious_infos_do_not_execute(tmp_path: Path) -> None:
    import datasets

    marker = tmp_path / "PWNED"
    evil = f'{{"py/reduce": [{{"py/function": "os.system"}}, {{"py/tuple": ["touch {marker}"]}}]}}'
    obj = f'{{"py/object": "subprocess.Popen", "args": ["touch", "{marker}"]}}'
    traj = make_trajs(1)[0]
    infos = [f'{{"cost": 1.0, "a": {evil}, "b": [{obj}], "c": {{"py/tuple": [1, 2]}}}}'] * 10
    datasets.Dataset.from_dict(
        {
            "obs": [traj.obs],
            "acts": [traj.acts],
            "infos": [infos],
            "terminal": [True],
            "rews": [traj.rews],
        }
    ).save_to_disk(str(tmp_path / "evil"))
    with pytest.warns(UserWarning, match="not decoded"):
        loaded = demos.load(tmp_path / "evil")
    assert not marker.exists()
    assert loaded[0].infos[0] == {"cost": 1.0, "b": [], "c": (1, 2)}
    # The same file *does* run code through jsonpickle: the test is meaningful.
    jsonpickle = pytest.importorskip("jsonpickle")
    jsonpickle.decode(evil, safe=False)
    assert marker.exists()


def test_pickle_files_and_bad_paths_refused(tmp_path: Path) -> None:
    pkl = tmp_path / "demos.pkl"
    pkl.write_bytes(b"\x80\x04K\x01.")
    with pytest.raises(ValueError, match="execute code"):
        demos.load(pkl)
    with pytest.raises(ValueError, match="does not exist"):
        demos.load(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="not a demonstration directory"):
        demos.load(tmp_path / "empty")


def test_shape_mismatch_names_both_shapes(tmp_path: Path) -> None:
    demos.save(tmp_path / "d", make_trajs(obs_dim=3))
    with pytest.raises(ValueError, match=r"\(3,\).*\(15,\)"):
        demos.load(tmp_path / "d", observation_shape=(15,))
    with pytest.raises(ValueError, match=r"\(2,\).*\(4,\)"):
        demos.load(tmp_path / "d", action_shape=(4,))


def test_as_transitions(tmp_path: Path) -> None:
    trajs = make_trajs(n=2, t=5)
    demos.save(tmp_path / "d", trajs)
    from_path = demos.as_transitions(tmp_path / "d")
    from_trajs = demos.as_transitions(trajs)
    assert len(from_path) == len(from_trajs) == 10
    np.testing.assert_array_equal(from_path.obs, from_trajs.obs)
    assert demos.as_transitions(from_trajs) is from_trajs
    with pytest.raises(ValueError, match="Cannot use"):
        demos.as_transitions(42)  # type: ignore[arg-type]


def test_save_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "d"
    old = make_trajs(seed=1)
    demos.save(target, old)
    import datasets

    def explode(self: object, path: str, **_: object) -> None:
        Path(path).mkdir()
        (Path(path) / "partial.arrow").write_bytes(b"half")
        raise OSError("disk full")

    monkeypatch.setattr(datasets.Dataset, "save_to_disk", explode)
    with pytest.raises(OSError, match="disk full"):
        demos.save(target, make_trajs(seed=2))
    monkeypatch.undo()
    assert_same(old, demos.load(target))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]
    with pytest.raises(TypeError):
        demos.save(
            target,
            [
                demos.make_trajectory(
                    old[0].obs, old[0].acts, [{"x": object()}] * 10, False, old[0].rews
                )
            ],
        )
    assert_same(old, demos.load(target))


def test_without_imitation(tmp_path: Path) -> None:
    """Users without imitation get look-alike types and the same format."""
    code = textwrap.dedent(
        f"""
        import sys
        sys.modules["imitation"] = None  # import imitation -> ImportError
        import numpy as np
        from tcl_sb3 import demonstrations as demos
        assert not demos.HAVE_IMITATION
        t = demos.make_trajectory(np.zeros((4, 3)), np.zeros((3, 2)), [{{"cost": 0.0}}] * 3,
                                  True, np.ones(3))
        assert type(t).__module__ == "tcl_sb3.demonstrations.types"
        demos.save({str(tmp_path / "d")!r}, [t])
        back = demos.load({str(tmp_path / "d")!r})
        assert back[0].infos[0] == {{"cost": 0.0}} and back[0].terminal
        assert len(demos.as_transitions(back)) == 3
        print("ok")
        """
    )
    out = run_python(code, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
    if demos.HAVE_IMITATION:  # and imitation reads what the look-alikes wrote
        from imitation.data import serialize as im_serialize

        assert len(im_serialize.load(tmp_path / "d")) == 1


def test_decode_info_rejects_garbage() -> None:
    with pytest.raises(ValueError, match="not JSON"):
        serialize.decode_info("{not json")
    with pytest.raises(ValueError, match="JSON object"):
        serialize.decode_info("[1, 2]")


#: Each shipped set and its size: the paper's 32 demonstrations of each 2D task, and 16
#: with random start and goal on the Panda, as on the paper's robot.
SHIPPED = {
    "TCL/TrayCarry-v0": 32,
    "TCL/WallFollow-v0": 32,
    "TCL/Wipe-v0": 32,
    "TCL/PandaTrayCarry-v0": 16,
}


def test_every_shipped_set_is_tested() -> None:
    assert demos.shipped_env_ids() == sorted(SHIPPED)


@pytest.mark.parametrize("env_id", sorted(SHIPPED))
def test_shipped_demonstrations(env_id: str) -> None:
    import gymnasium as gym

    from tcl_gym.experts import make_expert
    from tcl_sb3.experts import demonstration_expert

    if env_id.startswith("TCL/Panda"):
        pytest.importorskip("mujoco")
        pytest.importorskip("gymnasium_robotics")
    trajs = demos.load_demonstrations(env_id)
    record = demos.demonstration_record(env_id)
    env = gym.make(env_id, **record["env_kwargs"])
    assert len(trajs) == SHIPPED[env_id] and record["success_rate"] == 1.0
    for traj in trajs:
        assert traj.obs.shape == (101, *env.observation_space.shape)
        assert all(info["cost"] == 0.0 for info in traj.infos)
        assert traj.infos[-1]["is_success"]
    # Provenance: replaying the recorded expert (the scripted one, or the shipped weights of
    # a trained one, sampled as recorded) from the recorded seed gives the same data.
    expert = demonstration_expert(env_id, env)
    if record["expert"].startswith("scripted"):
        assert type(expert) is type(make_expert(env))
    fresh, _ = demos.collect_demonstrations(
        expert,
        env_id,
        n=1,
        seed=record["seeds"][0],
        env_kwargs=record["env_kwargs"],
        deterministic=record["extra"].get("deterministic", True),
    )
    if record["expert"].startswith("scripted"):  # no torch: exact on Intel and AMD CPUs
        np.testing.assert_array_equal(fresh[0].obs, trajs[0].obs)
        np.testing.assert_array_equal(fresh[0].acts, trajs[0].acts)
    else:
        # A torch policy gives the same bits on the CPU model it was recorded on; another
        # model's float32 kernels round differently (measured on an AMD EPYC against the
        # shipped WallFollow data: at most 1.2e-7, at either thread count), and over one
        # 100-step episode that stays at rounding size.
        np.testing.assert_allclose(fresh[0].obs, trajs[0].obs, rtol=0, atol=1e-5)
        np.testing.assert_allclose(fresh[0].acts, trajs[0].acts, rtol=0, atol=1e-5)


def test_unknown_shipped_env_raises() -> None:
    with pytest.raises(ValueError, match="No demonstrations are shipped"):
        demos.load_demonstrations("TCL/Nothing-v0")


def test_collect_drops_violating_episodes() -> None:
    import gymnasium as gym

    from tcl_gym.experts import make_greedy

    env = gym.make("TCL/Wipe-v0")
    with pytest.raises(ValueError, match="not a constraint-respecting expert"):
        demos.collect_demonstrations(make_greedy(env), "TCL/Wipe-v0", n=2, max_episodes=3)
    trajs, record = demos.collect_demonstrations(
        make_greedy(env), "TCL/Wipe-v0", n=2, drop_violating=False
    )
    assert len(trajs) == 2 and record.violation_rate > 0.5
    assert any(info["cost"] > 0 for info in trajs[0].infos)


def test_cli_demos(tmp_path: Path) -> None:
    from tcl_sb3.cli import main

    assert main(["demos", "--env", "TCL/Wipe-v0", "--n", "2", "--out", str(tmp_path)]) == 0
    assert len(demos.load(tmp_path / "trajectories")) == 2
    assert (tmp_path / "record.json").exists()
    assert main(["demos", "--env", "TCL/Nope-v0", "--out", str(tmp_path)]) == 2
    assert main(["demos", "--expert", "missing.zip", "--out", str(tmp_path)]) == 2


def test_cli_demos_stochastic_samples_the_policy(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from tcl_sb3.cli import main

    seen: list[bool] = []
    collect = demos.collect_demonstrations

    def spy(*args: Any, **kwargs: Any) -> Any:
        seen.append(kwargs["deterministic"])
        return collect(*args, **kwargs)

    monkeypatch.setattr(demos, "collect_demonstrations", spy)
    for flags in ([], ["--stochastic"]):
        out = tmp_path / str(len(seen))
        assert main(["demos", "--env", "TCL/Wipe-v0", "--n", "1", "--out", str(out), *flags]) == 0
        record = json.loads((out / "record.json").read_text())
        assert record["extra"]["deterministic"] is (not flags)
        assert record["extra"]["command"].endswith("--stochastic") is bool(flags)
    assert seen == [True, False]
