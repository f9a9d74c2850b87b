"""GAIL-Constraint (GC): GAIL's discriminator as the constraint, given the task reward.

Ho, J. and Ermon, S. "Generative Adversarial Imitation Learning", NeurIPS 2016, in the
constraint variant of Malik, S., Anwar, U., Aghasi, A. and Ahmed, A. "Inverse Constrained
Reinforcement Learning", ICML 2021 (Sec. "Experiments"), the TCL paper's GC baseline.
GAIL's saddle point, with the discriminator ``D(s, a)`` the probability that ``(s, a)``
is the expert's,

    min_pi max_D  E_{D_E}[log D(s, a)] + E_pi[log(1 - D(s, a))]          (discriminator: BCE)

and, since GC knows the task reward ``r``, the generator maximises

    r_bar(s, a) = r(s, a) + log D(s, a)                                 (+ SAC's entropy)

so that pairs the expert avoids (``D -> 0``) get ``r_bar -> -inf``. The constraint is what
``r_bar`` takes away from ``r``:

    c(s', a) = r - r_bar = -log D(s', a) = softplus(-L(s', a)) >= 0,    xi = max_{D_E} c

with ``L`` the discriminator's logit. Implemented with imitation's ``GAIL`` (the
discriminator loss, batching and loop) and an SB3 SAC generator; the env's reward is the
ground-truth task reward ``r``. GC is known to constrain too much (Malik et al. 2021: its
agents reach zero cost but do their task worse than the nominal agent once transferred).
"""

from __future__ import annotations

from typing import Any, ClassVar

from tcl_sb3.baselines.common.adversarial import AdversarialConstraintLearner, ConstraintInputs
from tcl_sb3.common.reward_nets import MlpRewardNet, RewardNet, TransformedRewardNet


class GAILConstraint(AdversarialConstraintLearner):
    """GAIL-Constraint: GAIL with the task reward; the constraint is ``-log D``.

    See the module docstring for the objective, :class:`AdversarialConstraintLearner
    <tcl_sb3.baselines.common.adversarial.AdversarialConstraintLearner>` for the
    arguments (``constraint_inputs`` defaults to ``"state_action"``: the discriminator reads
    ``(s', a)``), and ``docs/algorithms/baselines.md`` for usage::

        gc = GAILConstraint("TCL/WallFollow-v0", seed=0).learn(20_000)
        gc.constraint.save("gc.npz")

    Needs the optional dependency imitation (``pip install --no-deps imitation==1.0.1``).
    """

    method_name: ClassVar[str] = "GC"
    default_constraint_inputs: ClassVar[ConstraintInputs] = "state_action"

    def _make_trainer(self, reward_net: Any, **kwargs: Any) -> Any:
        # The discriminator's logits L(s', a) are the project net (through the adapter)
        return self._imitation.GAILConstraintTrainer(reward_net=reward_net, **kwargs)

    def _constraint_terms(self, net: MlpRewardNet) -> dict[str, tuple[float, RewardNet]]:
        # c = -log D = -log sigmoid(L)
        return {"log_discriminator": (-1.0, TransformedRewardNet(net, "log_sigmoid"))}


__all__ = ["GAILConstraint"]
