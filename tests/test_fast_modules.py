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
from stable_baselines3.sac.policies import Actor

from tcl_sb3 import SACLag
from tcl_sb3.sac_lag.actor import SquashedGaussianActor
from tcl_sb3.sac_lag.critics import EnsembleCritic, stacked_q_values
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
