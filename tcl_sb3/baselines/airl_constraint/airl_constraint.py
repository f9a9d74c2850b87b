"""AIRL-Constraint (AC): AIRL's learned reward as the constraint, given the task reward.

Fu, J., Luo, K. and Levine, S. "Learning Robust Rewards with Adversarial Inverse
Reinforcement Learning", ICLR 2018, in the constraint variant the TCL paper uses as its AC
baseline ("infers r that satisfies all constraints assuming a known task reward"), built
like GAIL-Constraint (Malik et al. 2021). AIRL's discriminator has a learned reward
inside,

    D(s, a, s') = exp(f(s, a, s')) / (exp(f(s, a, s')) + pi(a|s)),
    f(s, a, s') = g_theta(s, a, s') + gamma h_phi(s') - h_phi(s)          (reward + shaping)

trained by binary cross-entropy between expert and generator samples; since AC knows the
task reward ``r``, the generator maximises ``r_bar = r + f`` (plus SAC's entropy). The
constraint is what the learned reward takes away from ``r``, without the shaping (AIRL's
transferable part, imitation's ``reward_test``):

    c(s', a) = r - (r + g_theta) = -g_theta(s', a),       xi = max_{D_E} c

Implemented with imitation's ``AIRL`` (``ShapedRewardNet`` with an MLP potential ``h``)
and an SB3 SAC generator; the env's reward is the ground-truth task reward ``r``.
``g_theta`` reads the next observation only by default (``constraint_inputs="state"``): Fu et
al. show that a state-only reward is what disentangles from the dynamics and transfers.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

from tcl_sb3.baselines.common.adversarial import AdversarialConstraintLearner, ConstraintInputs
from tcl_sb3.common.checks import check_int_sequence
from tcl_sb3.common.reward_nets import MlpRewardNet, RewardNet


class AIRLConstraint(AdversarialConstraintLearner):
    """AIRL-Constraint: AIRL with the task reward; the constraint is ``-g_theta``.

    See the module docstring for the objective, :class:`AdversarialConstraintLearner
    <tcl_sb3.baselines.common.adversarial.AdversarialConstraintLearner>` for the shared
    arguments (``constraint_inputs`` defaults to ``"state"``), and
    ``docs/algorithms/baselines.md`` for usage::

        ac = AIRLConstraint("TCL/WallFollow-v0", seed=0).learn(20_000)
        ac.constraint.save("ac.npz")

    Needs the optional dependency imitation (``pip install --no-deps imitation==1.0.1``).

    Args:
        env: The env of the demonstrations (an id, a Gymnasium env, or a ``VecEnv``).
        demonstrations: ``D_E`` (``None``: the ones shipped for the env's id).
        potential_net_arch: Hidden layers of AIRL's shaping potential ``h_phi(s)``.
        **kwargs: The arguments of :class:`AdversarialConstraintLearner
            <tcl_sb3.baselines.common.adversarial.AdversarialConstraintLearner>`.
    """

    method_name: ClassVar[str] = "AC"
    default_constraint_inputs: ClassVar[ConstraintInputs] = "state"

    def __init__(
        self,
        env: Any,
        demonstrations: Any = None,
        *,
        potential_net_arch: Sequence[int] = (64, 64),
        **kwargs: Any,
    ) -> None:
        self.potential_net_arch = check_int_sequence(
            "potential_net_arch", potential_net_arch, minimum=1
        )
        super().__init__(env, demonstrations, **kwargs)

    def _make_trainer(self, reward_net: Any, **kwargs: Any) -> Any:
        # f = g(s', a) + gamma h(s') - h(s): imitation's shaping around the project net g
        gamma = float(getattr(kwargs["gen_algo"], "gamma", 0.99))
        shaped = self._imitation.shaped_reward_net(
            reward_net,
            self._imitation.basic_potential(self.observation_space, self.potential_net_arch),
            gamma,
        )
        return self._imitation.AIRLConstraintTrainer(reward_net=shaped, **kwargs)

    def _constraint_terms(self, net: MlpRewardNet) -> dict[str, tuple[float, RewardNet]]:
        # c = r - (r + g) = -g, the unshaped learned reward
        return {"reward": (-1.0, net)}


__all__ = ["AIRLConstraint"]
