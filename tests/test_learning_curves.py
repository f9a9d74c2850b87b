"""Learning-curve summaries: scenario means per seed, then the mean and range over seeds."""

from __future__ import annotations

from typing import Any

import pytest

from tcl_sb3.benchmark.learning_curves import (
    first_checkpoint_reaching,
    label_scenario_subsets,
    summarise_curves,
)


def record(
    scenario: str, seed: int, points: list[tuple[int, float, float]], learner: str = "SACLag"
) -> dict[str, Any]:
    return {
        "learner": learner,
        "env_id": "TCL/TrayCarry-v0",
        "scenario": scenario,
        "seed": seed,
        "curve": [{"steps": s, "task_success_rate": p, "violation_rate": v} for s, p, v in points],
    }


def test_scenarios_are_averaged_per_seed_then_over_seeds() -> None:
    rows = [
        record("a", 0, [(5, 0.0, 0.10), (10, 1.0, 0.00)]),
        record("b", 0, [(5, 0.5, 0.02), (10, 0.8, 0.01)]),
        record("a", 1, [(5, 1.0, 0.00), (10, 1.0, 0.00)]),
        record("b", 1, [(5, 1.0, 0.00)]),  # seed 1 lacks scenario b at 10 steps
    ]
    points = summarise_curves(rows)[("TCL/TrayCarry-v0", "SACLag")]
    assert [p.steps for p in points] == [5, 10]
    first, last = points
    assert first.seeds == 2
    assert first.success == pytest.approx((0.25 + 1.0) / 2)
    assert first.success_range == pytest.approx((0.25, 1.0))
    assert first.violation == pytest.approx((0.06 + 0.0) / 2)
    # At 10 steps only seed 0 has every scenario: seed 1's lone scenario is left out
    assert last.seeds == 1
    assert last.success == pytest.approx(0.9)
    assert last.violation_range == pytest.approx((0.005, 0.005))


def test_first_checkpoint_needs_both_targets() -> None:
    rows = [record("a", 0, [(5, 0.97, 0.02), (10, 0.90, 0.001), (15, 0.96, 0.004), (20, 1.0, 0.0)])]
    points = summarise_curves(rows)[("TCL/TrayCarry-v0", "SACLag")]
    reached = first_checkpoint_reaching(points, 0.95, 0.005)
    assert reached is not None and reached.steps == 15
    assert first_checkpoint_reaching(points, 1.01, 0.005) is None


def test_a_learner_on_some_scenarios_is_compared_with_the_reference_on_the_same() -> None:
    rows = [
        record("a", 0, [(5, 1.0, 0.0)]),
        record("b", 0, [(5, 0.0, 0.0)]),
        record("c", 0, [(5, 0.5, 0.0)]),
        record("b", 0, [(5, 0.8, 0.0)], learner="UTD2"),
        record("c", 0, [(5, 0.6, 0.0)], learner="UTD2"),
        record("b", 0, [(5, 0.2, 0.0)], learner="Other"),
        record("c", 0, [(5, 0.2, 0.0)], learner="Other"),
    ]
    summary = summarise_curves(label_scenario_subsets(rows))
    env = "TCL/TrayCarry-v0"
    assert set(summary) == {
        (env, "SACLag"),
        (env, "UTD2 (b, c)"),
        (env, "Other (b, c)"),
        (env, "SACLag (b, c)"),  # added once for the two learners on (b, c)
    }
    assert summary[(env, "SACLag")][0].success == pytest.approx(0.5)  # over a, b, c
    assert summary[(env, "SACLag (b, c)")][0].success == pytest.approx(0.25)
    assert summary[(env, "UTD2 (b, c)")][0].success == pytest.approx(0.7)
    assert rows[3]["learner"] == "UTD2"  # the input is left as it was
