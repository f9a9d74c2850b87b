"""Every number, integer and integer-sequence argument of every algorithm, given a value of
the wrong kind, raises a ``ValueError`` that names it (not a ``TypeError`` deep inside).

The arguments are read off the constructors' signatures (and the ``TypedDict`` of a
``**kwargs: Unpack[...]``), so a new argument is covered without editing this file; SB3's
own arguments (``learning_rate``, ``buffer_size``, ...) are left to SB3.
"""

from __future__ import annotations

import inspect
import re
import sys
from collections.abc import Callable
from typing import Any, ForwardRef

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import SAC

from tcl_sb3 import TCL, DecompositionConfig, RewardLearningConfig, SACLag
from tcl_sb3.baselines import (
    ICRL,
    AIRLConstraint,
    FeatureConstraint,
    GAILConstraint,
    ICLSoft,
)
from tcl_sb3.baselines.feature_constraint import demonstrated_ranges, learn_feature_constraint
from tcl_sb3.common.envs import ActionThresholdEnv
from tcl_sb3.evaluation import decomposition_correlations, evaluate
from tcl_sb3.transfer import RewardDecompositionWrapper, transfer

from .test_baselines_api import ADV_TINY, SAC_TINY, toy_demonstrations


def _constructors() -> dict[str, tuple[type, Callable[..., Any]]]:
    env, demos = ActionThresholdEnv(), toy_demonstrations()

    def tcl(**kw: Any) -> TCL:
        return TCL("MlpPolicy", env, demonstrations=demos, **{"task_feature_indices": [0], **kw})

    return {
        "SACLag": (SACLag, lambda **kw: SACLag("MlpPolicy", env, **{"cost_limit": 0.1, **kw})),
        "TCL": (TCL, lambda **kw: tcl(**kw)),
        # TCL's configurations, given to TCL as mappings of their fields
        "TCL.reward_learning": (RewardLearningConfig, lambda **kw: tcl(reward_learning=kw)),
        "TCL.decomposition": (DecompositionConfig, lambda **kw: tcl(decomposition=kw)),
        "ICRL": (ICRL, lambda **kw: ICRL("MlpPolicy", env, demos, **kw, **SAC_TINY)),
        "ICLSoft": (ICLSoft, lambda **kw: ICLSoft("MlpPolicy", env, demos, **kw, **SAC_TINY)),
        "GAILConstraint": (
            GAILConstraint,
            lambda **kw: GAILConstraint(env, demos, **{**ADV_TINY, **kw}),
        ),
        "AIRLConstraint": (
            AIRLConstraint,
            lambda **kw: AIRLConstraint(env, demos, **{**ADV_TINY, **kw}),
        ),
    }


CONSTRUCTORS = _constructors()
SB3_ARGUMENTS = set(inspect.signature(SAC.__init__).parameters)
WRONG_KIND: dict[str, list[Any]] = {
    "number": ["0.1", True, float("nan"), [0.1]],
    "integer": ["10", True, 10.5, None],
    "sequence": ["64", 64, True, [64, "x"], [1.5]],
}


def _kind(annotation: str) -> str | None:
    if annotation.startswith("Sequence[int]"):
        return "sequence"
    if annotation in ("int", "int | None"):
        return "integer"
    if annotation in ("float", "float | None"):
        return "number"
    return None


def _keyword_annotations(function: Callable[..., Any]) -> dict[str, str]:
    """Each argument's annotation, those of a ``**kwargs: Unpack[SomeTypedDict]`` included."""
    annotations = {}
    for name, parameter in inspect.signature(function).parameters.items():
        annotation = str(parameter.annotation)
        unpacked = re.fullmatch(r"Unpack\[(\w+)\]", annotation)
        if parameter.kind is inspect.Parameter.VAR_KEYWORD and unpacked:
            typed_dict = vars(sys.modules[function.__module__])[unpacked.group(1)]
            for key, value in typed_dict.__annotations__.items():
                annotations[key] = value.__forward_arg__ if isinstance(value, ForwardRef) else value
        else:
            annotations[name] = annotation
    return annotations


def _cases() -> list[tuple[str, str, Any]]:
    cases = []
    for label, (cls, _) in CONSTRUCTORS.items():
        for name, annotation in _keyword_annotations(cls.__init__).items():
            kind = _kind(annotation)
            sb3_argument = name in SB3_ARGUMENTS and "." not in label  # configs have none
            if sb3_argument or name.startswith("_") or kind is None:
                continue
            # None is the documented "off" of an optional integer
            bad_values = [v for v in WRONG_KIND[kind] if not (v is None and "None" in annotation)]
            cases += [(label, name, bad) for bad in bad_values]
    return cases


CASES = _cases()


def test_each_algorithm_has_arguments_to_check() -> None:
    checked = {label for label, _, _ in CASES}
    assert checked == set(CONSTRUCTORS)
    assert len([c for c in CASES if c[0].startswith("TCL")]) >= 60


def _named(label: str, name: str) -> str:
    """How the error names the argument: a configuration's fields by ``Class.field``."""
    cls, _ = CONSTRUCTORS[label]
    return f"{cls.__name__}.{name}" if "." in label else name


@pytest.mark.parametrize(
    ("label", "name", "bad"), CASES, ids=[f"{lb}-{n}-{b!r}" for lb, n, b in CASES]
)
def test_a_wrong_kind_of_value_is_named_in_a_value_error(label: str, name: str, bad: Any) -> None:
    _, make = CONSTRUCTORS[label]
    with pytest.raises(ValueError, match=rf"`{re.escape(_named(label, name))}`"):
        make(**{name: bad})


def test_documented_special_values_are_accepted() -> None:
    demos = toy_demonstrations()
    # inf switches ICRL's KL early stop off (its docstring says so)
    icrl = ICRL(
        "MlpPolicy",
        ActionThresholdEnv(),
        demos,
        max_forward_kl=float("inf"),
        max_reverse_kl=float("inf"),
        **SAC_TINY,
    )
    assert icrl.max_forward_kl == float("inf")
    # a numpy integer array of indices, and numpy integers, are as good as lists and ints
    model = ICLSoft(
        "MlpPolicy",
        ActionThresholdEnv(),
        demos,
        constraint_obs_indices=np.array([0]),
        constraint_batch_size=np.int64(16),
        **SAC_TINY,
    )
    assert model.constraint_obs_indices == [0]
    assert model.constraint_batch_size == 16


WALL = "TCL/WallFollow-v0"
FUNCTION_CASES: list[tuple[Callable[..., Any], tuple[Any, ...], dict[str, Any], str]] = [
    (evaluate, (None, WALL), {"n_episodes": "10"}, "n_episodes"),
    (evaluate, (None, WALL), {"n_envs": 0}, "n_envs"),
    (evaluate, (None, WALL), {"seed": 1.5}, "seed"),
    (decomposition_correlations, (None, WALL), {"n_scenarios": None}, "n_scenarios"),
    (decomposition_correlations, (None, WALL), {"samples_per_scenario": 1}, "samples_per_scenario"),
    (decomposition_correlations, (None, WALL), {"action_noise": "0.1"}, "action_noise"),
    (transfer, ("c.zip", WALL), {"total_timesteps": 1e5}, "total_timesteps"),
    (transfer, ("c.zip", WALL), {"n_envs": True}, "n_envs"),
    (
        RewardDecompositionWrapper,
        (ActionThresholdEnv(), "c.zip"),
        {"indicator_limit": "0.01"},
        "indicator_limit",
    ),
]


@pytest.mark.parametrize(
    ("function", "args", "kwargs", "name"),
    FUNCTION_CASES,
    ids=[f"{f.__name__}-{n}" for f, _, _, n in FUNCTION_CASES],
)
def test_transfer_and_evaluation_arguments_are_named(
    function: Callable[..., Any], args: tuple[Any, ...], kwargs: dict[str, Any], name: str
) -> None:
    """Checked before the constraint file (absent here) or the policy (None) is touched."""
    with pytest.raises(ValueError, match=rf"`{name}`"):
        function(*args, **kwargs)


FC_ARGUMENTS: dict[str, Any] = dict(
    obs_indices=[0, 2],
    low=[0.0, 0.0, 0.0],
    high=[1.0, 1.0, 1.0],
    observation_dim=3,
    action_low=[-1.0, -1.0],
    action_high=[1.0, 1.0],
    action_indices=[1],
)
# bounds of the right length but not real numbers (strings would parse, bools pass as 0/1)
WRONG_BOUNDS: list[Any] = ["x", None, ["0", "1", "1"], [True, False, True], [0.0, None, 1.0]]
FC_CASES: list[tuple[str, Any]] = (
    [(name, bad) for name in ("obs_indices", "action_indices") for bad in WRONG_KIND["sequence"]]
    + [("observation_dim", bad) for bad in WRONG_KIND["integer"]]
    + [(name, bad) for name in ("low", "high") for bad in WRONG_BOUNDS]
    + [(name, bad) for name in ("action_low", "action_high") for bad in WRONG_BOUNDS]
)


@pytest.mark.parametrize(("name", "bad"), FC_CASES, ids=[f"{n}-{b!r}" for n, b in FC_CASES])
def test_feature_constraint_names_a_wrong_kind_of_argument(name: str, bad: Any) -> None:
    if name.startswith("action_") and isinstance(bad, list):
        bad = bad[:2]  # the action box has two components
    with pytest.raises(ValueError, match=rf"`{name}`"):
        FeatureConstraint(**{**FC_ARGUMENTS, name: bad})


def test_feature_constraint_accepts_numpy_bounds_and_indices() -> None:
    fc = FeatureConstraint(
        **{
            **FC_ARGUMENTS,
            "obs_indices": np.array([0, 2]),
            "low": np.zeros(3, dtype=np.float32),
            "high": np.ones(3, dtype=np.int64),
            "observation_dim": np.int64(3),
        }
    )
    assert fc.obs_indices == [0, 2] and fc.observation_dim == 3
    assert fc.cost(np.array([0.5, 9.0, 0.5]), np.array([0.0, 0.5])) == 0.0
    assert fc.cost(np.array([0.5, 9.0, 1.5]), np.array([0.0, 0.5])) == 1.0


@pytest.mark.parametrize("bad", WRONG_KIND["number"])
def test_feature_constraint_margin_is_named(bad: Any) -> None:
    box = gym.spaces.Box(-1, 1, (1,))
    with pytest.raises(ValueError, match="`margin`"):
        demonstrated_ranges(toy_demonstrations(), box, box, obs_indices=[0], margin=bad)
    # checked before the env is made or the shipped demonstrations are read
    with pytest.raises(ValueError, match="`margin`"):
        learn_feature_constraint("no-such-env", margin=bad)


@pytest.mark.parametrize("name", ["obs_indices", "action_indices"])
def test_learn_feature_constraint_names_bad_indices_before_making_the_env(name: str) -> None:
    with pytest.raises(ValueError, match=rf"`{name}`"):
        learn_feature_constraint("no-such-env", **{name: 3})
