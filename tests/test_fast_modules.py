"""The lean modules of the off-policy learners compute what SB3's and PyTorch's compute.

EnsembleCritic against SB3's ContinuousCritic, SquashedGaussianActor against SB3's SAC
Actor (same noise, same draws), FusedAdam.apply_gradients against Adam(fused=True).step.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import ContinuousCritic
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.common.utils import polyak_update
from stable_baselines3.sac.policies import Actor

from tcl_sb3 import CrossQLag, SACLag, TQCLag
from tcl_sb3.sac_lag.actor import SquashedGaussianActor, samples_jointly
from tcl_sb3.sac_lag.critics import (
    EnsembleCritic,
    can_fuse,
    fused_q_values,
    polyak_update_pairs,
    stacked_q_values,
)
from tcl_sb3.sac_lag.optim import FusedAdam, apply_gradients

from .helpers import TINY_SACLAG, make_toy

OBS = spaces.Box(-1.0, 1.0, (5,), dtype=np.float32)
ACT = spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)


def module_kwargs(net_arch: list[int], **extra: Any) -> dict[str, Any]:
    """What SB3's actor and critic take on ``OBS`` and ``ACT``, over a flatten extractor."""
    return dict(
        observation_space=OBS,
        action_space=ACT,
        net_arch=net_arch,
        features_extractor=FlattenExtractor(OBS),
        features_dim=5,
        **extra,
    )


def critic_kwargs(n_critics: int = 2) -> dict[str, Any]:
    return module_kwargs([16, 8], n_critics=n_critics, share_features_extractor=False)


@pytest.mark.parametrize("n_critics", [1, 2, 5])
def test_ensemble_critic_is_sb3_critic(n_critics: int) -> None:
    th.manual_seed(0)
    sb3 = ContinuousCritic(**critic_kwargs(n_critics))
    ensemble = EnsembleCritic(**critic_kwargs(n_critics))
    ensemble.load_sb3_state_dict(sb3.state_dict())
    obs, actions = th.randn(11, 5), th.rand(11, 3) * 2 - 1
    actions_sb3 = actions.clone().requires_grad_(True)
    actions_ens = actions.clone().requires_grad_(True)
    expected = th.stack(sb3(obs, actions_sb3))
    got = ensemble.q_values(obs, actions_ens)
    assert got.shape == (n_critics, 11, 1)
    th.testing.assert_close(got, expected)
    assert all(th.equal(a, b) for a, b in zip(ensemble(obs, actions), got, strict=True))
    th.testing.assert_close(ensemble.q1_forward(obs, actions), expected[0])
    th.testing.assert_close(stacked_q_values(sb3, obs, actions), expected)
    # Same gradients, with respect to the actions (the actor's path) and the weights
    expected.square().sum().backward()
    got.square().sum().backward()
    th.testing.assert_close(actions_ens.grad, actions_sb3.grad)
    first = sb3.q_networks[0][0]
    assert first.weight.grad is not None and ensemble.weight0.grad is not None
    th.testing.assert_close(ensemble.weight0.grad[0], first.weight.grad.T)


def test_ensemble_critic_initialises_as_linear_layers() -> None:
    th.manual_seed(0)
    critic = EnsembleCritic(**{**critic_kwargs(3), "net_arch": [256]})
    for weight_name, bias_name in critic.layer_names:
        weight, bias = getattr(critic, weight_name), getattr(critic, bias_name)
        bound = 1.0 / np.sqrt(weight.shape[1])
        assert weight.abs().max() <= bound and bias.abs().max() <= bound
        # Heads differ (independent draws), each spread over its bound
        assert not th.equal(weight[0], weight[1])
        assert weight.abs().max() > 0.9 * bound


def test_ensemble_critic_rejects_mismatched_sb3_weights() -> None:
    ensemble = EnsembleCritic(**critic_kwargs(2))
    with pytest.raises(ValueError, match="heads"):
        ensemble.load_sb3_state_dict(ContinuousCritic(**critic_kwargs(3)).state_dict())
    with pytest.raises(ValueError, match="linear layers"):
        ensemble.load_sb3_state_dict(
            ContinuousCritic(**{**critic_kwargs(2), "net_arch": [16]}).state_dict()
        )
    with pytest.raises(ValueError, match="n_critics"):
        EnsembleCritic(**critic_kwargs(0))


def actor_kwargs() -> dict[str, Any]:
    return module_kwargs([16, 16])


def test_squashed_gaussian_actor_is_sb3_actor() -> None:
    th.manual_seed(0)
    sb3 = Actor(**actor_kwargs())
    lean = SquashedGaussianActor(**actor_kwargs())
    lean.load_state_dict(sb3.state_dict())
    obs = th.randn(64, 5) * 3
    for deterministic in (True, False):
        th.manual_seed(1)
        expected = sb3(obs, deterministic)
        th.manual_seed(1)
        th.testing.assert_close(lean(obs, deterministic), expected)
    th.manual_seed(2)
    expected_actions, expected_log_prob = sb3.action_log_prob(obs)
    th.manual_seed(2)
    actions, log_prob = lean.action_log_prob(obs)
    assert log_prob.shape == expected_log_prob.shape == (64,)
    th.testing.assert_close(actions, expected_actions)
    th.testing.assert_close(log_prob, expected_log_prob, rtol=1e-5, atol=1e-4)
    # The reparameterised gradient is SB3's
    (expected_actions.sum() + expected_log_prob.sum()).backward()
    (actions.sum() + log_prob.sum()).backward()
    for (name, p), q in zip(sb3.named_parameters(), lean.parameters(), strict=True):
        assert p.grad is not None and q.grad is not None
        th.testing.assert_close(q.grad, p.grad, rtol=1e-4, atol=1e-4, msg=name)


def make_params(seed: int) -> list[th.nn.Parameter]:
    generator = th.Generator().manual_seed(seed)
    return [th.nn.Parameter(th.randn(shape, generator=generator)) for shape in [(4, 3), (3,), ()]]


@pytest.mark.parametrize("weight_decay", [0.0, 0.01])
def test_fused_adam_is_adam_bit_for_bit(weight_decay: float) -> None:
    reference, lean = make_params(0), make_params(0)
    adam = th.optim.Adam(reference, lr=1e-2, weight_decay=weight_decay, fused=True)
    fused = FusedAdam(lean, lr=1e-2, weight_decay=weight_decay)
    generator = th.Generator().manual_seed(1)
    for step in range(5):
        grads = [th.randn(p.shape, generator=generator) for p in reference]
        if step == 2:  # a parameter without a gradient is not updated
            grads[1] = None  # type: ignore[call-overload]
        if step == 3:  # a gradient laid out unlike its parameter (autograd.grad's may be)
            grads[0] = grads[0].T.contiguous().T
        adam.zero_grad()
        for p, g in zip(reference, grads, strict=True):
            # Laid out as backward() leaves a gradient (AccumulateGrad copies it so)
            p.grad = None if g is None else g.contiguous()
        adam.step()
        fused.apply_gradients(grads)
        for p, q in zip(reference, lean, strict=True):
            assert th.equal(p, q)
            assert q.grad is None
    # The state dict is Adam's: each loads the other's
    other = th.optim.Adam(make_params(0), lr=1e-2, fused=True)
    other.load_state_dict(fused.state_dict())
    assert other.state_dict()["state"][1]["step"] == fused.state_dict()["state"][1]["step"] == 4
    with pytest.raises(ValueError, match="2 gradients for 3 parameters"):
        fused.apply_gradients([th.zeros(4, 3), th.zeros(3)])


def test_fused_adam_falls_back_to_adam_for_other_options() -> None:
    reference, lean = make_params(0), make_params(0)
    adam = th.optim.Adam(reference, lr=1e-2, amsgrad=True)
    fused = FusedAdam(lean, lr=1e-2, amsgrad=True)
    for _ in range(3):
        grads = [th.ones(p.shape) for p in reference]
        for p, g in zip(reference, grads, strict=True):
            p.grad = g
        adam.step()
        fused.apply_gradients(grads)
    for p, q in zip(reference, lean, strict=True):
        th.testing.assert_close(p, q)
        assert q.grad is None


def test_apply_gradients_matches_backward_and_step() -> None:
    def loss_of(params: list[th.nn.Parameter], others: list[th.nn.Parameter]) -> th.Tensor:
        return params[0].square().sum() + (params[1] * others[1]).sum() + others[0].sum()

    a, b = make_params(0), make_params(1)
    c, d = make_params(0), make_params(1)
    apply_gradients([FusedAdam(a, lr=0.1), FusedAdam(b, lr=0.2)], loss_of(a, b))
    generic = [th.optim.Adam(c, lr=0.1, fused=True), th.optim.Adam(d, lr=0.2, fused=True)]
    apply_gradients(generic, loss_of(c, d))
    for p, q in zip([*a, *b], [*c, *d], strict=True):
        assert th.equal(p, q)


def test_policy_module_classes_are_checked() -> None:
    env = "Pendulum-v1"
    with pytest.raises(ValueError, match="critic_class"):
        SACLag("MlpPolicy", env, policy_kwargs={"critic_class": dict})
    with pytest.raises(ValueError, match="actor_class"):
        SACLag("MlpPolicy", env, policy_kwargs={"actor_class": ContinuousCritic})


def test_default_modules_are_the_lean_ones_and_train_deterministically() -> None:
    def run() -> SACLag:
        model = SACLag("MlpPolicy", make_toy(), cost_limit=0.0, **{**TINY_SACLAG, "seed": 4})
        return model.learn(80)

    model = run()
    assert isinstance(model.actor, SquashedGaussianActor)
    assert isinstance(model.critic, EnsembleCritic)
    assert isinstance(model.cost_critic, EnsembleCritic)
    assert isinstance(model.actor.optimizer, FusedAdam)
    assert isinstance(model.ent_coef_optimizer, FusedAdam)
    again = run()
    for (name, p), q in zip(
        model.policy.state_dict().items(), again.policy.state_dict().values(), strict=True
    ):
        assert th.equal(p, q), name


def test_fused_q_values_are_each_critics_own_with_their_gradients() -> None:
    th.manual_seed(0)
    reward, cost = EnsembleCritic(**critic_kwargs(2)), EnsembleCritic(**critic_kwargs(3))
    assert can_fuse([reward, cost])
    obs = th.randn(11, 5)
    actions = (th.rand(11, 3) * 2 - 1).requires_grad_(True)
    fused = fused_q_values([reward, cost], obs, actions)
    assert [q.shape for q in fused] == [(2, 11, 1), (3, 11, 1)]
    (fused[0].square().sum() + fused[1].sum()).backward()
    fused_grads = [p.grad.clone() for p in (*reward.parameters(), *cost.parameters(), actions)]
    for p in (*reward.parameters(), *cost.parameters(), actions):
        p.grad = None
    separate = [reward.q_values(obs, actions), cost.q_values(obs, actions)]
    (separate[0].square().sum() + separate[1].sum()).backward()
    for got, expected in zip(fused, separate, strict=True):
        th.testing.assert_close(got, expected)
    own_grads = [p.grad for p in (*reward.parameters(), *cost.parameters(), actions)]
    for got, expected in zip(fused_grads, own_grads, strict=True):
        th.testing.assert_close(got, expected)


def test_critics_of_other_shapes_or_kinds_are_not_fused() -> None:
    base = EnsembleCritic(**critic_kwargs(2))
    assert not can_fuse([base, EnsembleCritic(**{**critic_kwargs(2), "net_arch": [16, 4]})])
    assert not can_fuse([base, EnsembleCritic(**critic_kwargs(2), activation_fn=th.nn.Tanh)])
    assert not can_fuse([base, ContinuousCritic(**critic_kwargs(2))])
    assert not can_fuse([])
    # A tanh ensemble's own forward is its activation's, not the in-place ReLU
    tanh = EnsembleCritic(**critic_kwargs(1), activation_fn=th.nn.Tanh)
    sb3 = ContinuousCritic(**critic_kwargs(1), activation_fn=th.nn.Tanh)
    tanh.load_sb3_state_dict(sb3.state_dict())
    obs, actions = th.randn(4, 5), th.rand(4, 3)
    th.testing.assert_close(tanh.q_values(obs, actions)[0], sb3(obs, actions)[0])


def test_polyak_update_pairs_is_sb3_polyak_update_bit_for_bit() -> None:
    sources, targets = make_params(0), make_params(1)
    reference = [p.detach().clone() for p in targets]
    polyak_update_pairs((list(sources), list(targets)), 0.005)
    polyak_update(sources, reference, 0.005)
    assert all(th.equal(p, q) for p, q in zip(targets, reference, strict=True))


@pytest.mark.parametrize(
    ("learner", "fused"),
    [(SACLag, (True, True)), (TQCLag, (False, False)), (CrossQLag, (False, False))],
)
def test_which_learners_fuse_their_critics(learner: type, fused: tuple[bool, bool]) -> None:
    model = learner("MlpPolicy", make_toy(), cost_limit=0.0, **TINY_SACLAG)
    assert model._fused_evaluations() == fused
    unconstrained = SACLag("MlpPolicy", make_toy(), cost_limit=None, **TINY_SACLAG)
    assert unconstrained._fused_evaluations() == (False, False)


def test_fused_losses_are_the_unfused_ones(monkeypatch: pytest.MonkeyPatch) -> None:
    model = SACLag(
        "MlpPolicy", make_toy(), cost_limit=0.0, initial_lagrange_multiplier=1.0,
        **{**TINY_SACLAG, "seed": 3},
    ).learn(60)  # fmt: skip
    batch = model.replay_buffer.sample(16)
    actions_pi, log_prob, next_actions, next_log_prob = model._sample_policy_actions(batch, True)
    assert actions_pi is not None and log_prob is not None
    ent_coef, _ = model.entropy_coef_loss(log_prob)
    params = [p for p in model.policy.parameters() if p.requires_grad]

    def losses() -> list[th.Tensor]:
        critic = model.critic_loss(batch, batch.rewards, next_actions, next_log_prob, ent_coef)
        cost = model._auxiliary_critic_losses(batch, next_actions)["cost_critic_loss"]
        actor = model.actor_loss(batch.observations, actions_pi, log_prob, ent_coef)
        return [critic, cost, actor]

    def gradients(loss: th.Tensor) -> list[th.Tensor]:
        grads = th.autograd.grad(loss, params, retain_graph=True, allow_unused=True)
        return [th.zeros_like(p) if g is None else g for p, g in zip(params, grads, strict=True)]

    assert model._fused_evaluations() == (True, True)
    calls = []

    def counted(*args: Any) -> list[th.Tensor]:
        calls.append(args[0])
        return fused_q_values(*args)

    monkeypatch.setattr("tcl_sb3.sac_lag.base.fused_q_values", counted)
    monkeypatch.setattr("tcl_sb3.sac_lag.lagrangian.fused_q_values", counted)
    fused = losses()
    # The critics' targets and predictions, then the actor loss's values: one forward each
    assert calls == [
        [model.critic_target, model.cost_critic_target],
        [model.critic, model.cost_critic],
        [model.critic, model.cost_critic],
    ]
    assert "predictions" not in model._fusion  # the cost critics' call took their values
    fused_grads = [gradients(loss) for loss in fused]
    monkeypatch.setattr(model, "_fused_evaluations", lambda: (False, False))
    unfused = losses()
    for got, expected, got_grads in zip(fused, unfused, fused_grads, strict=True):
        th.testing.assert_close(got, expected)
        for grad, expected_grad in zip(got_grads, gradients(expected), strict=True):
            th.testing.assert_close(grad, expected_grad)


@pytest.mark.parametrize("batch_size", [13, 16])
def test_joint_policy_sample_draws_what_two_samples_draw(batch_size: int) -> None:
    # 13 rows: a noise tensor whose size is no multiple of 16 (torch's normal_ fills in 16s)
    model = SACLag("MlpPolicy", make_toy(), cost_limit=0.0, **TINY_SACLAG).learn(40)
    batch = model.replay_buffer.sample(batch_size)
    assert samples_jointly(model.actor)
    th.manual_seed(7)
    joint = model._sample_policy_actions(batch, update_actor=True)
    after_joint = th.rand(3)
    th.manual_seed(7)
    actions, log_prob = model.actor.action_log_prob(batch.observations)
    next_actions, next_log_prob = model.actor.action_log_prob(batch.next_observations)
    assert th.equal(th.rand(3), after_joint)  # the same draws, in the same order
    separate = (actions, log_prob.reshape(-1, 1), next_actions, next_log_prob.reshape(-1, 1))
    for got, expected in zip(joint, separate, strict=True):
        assert got is not None
        th.testing.assert_close(got, expected)
    assert joint[0] is not None and joint[0].requires_grad and not joint[2].requires_grad


def test_actors_that_sample_on_their_own() -> None:
    assert not samples_jointly(Actor(**actor_kwargs()))  # SB3's: its own two calls
    assert samples_jointly(SquashedGaussianActor(**actor_kwargs()))
    # Batch statistics couple the samples of a batch
    coupled = SquashedGaussianActor(
        **{**actor_kwargs(), "features_extractor": th.nn.Sequential(th.nn.BatchNorm1d(5))}
    )
    assert not samples_jointly(coupled)


def test_critics_sharing_one_features_extractor_fuse() -> None:
    shared = FlattenExtractor(OBS)
    kwargs = {**critic_kwargs(2), "features_extractor": shared, "share_features_extractor": True}
    reward, cost = EnsembleCritic(**kwargs), EnsembleCritic(**kwargs)
    assert can_fuse([reward, cost])
    obs, actions = th.randn(4, 5), th.rand(4, 3)
    for got, critic in zip(
        fused_q_values([reward, cost], obs, actions), (reward, cost), strict=True
    ):
        th.testing.assert_close(got, critic.q_values(obs, actions))
    assert not can_fuse([reward, EnsembleCritic(**kwargs).double()])
