"""FusedAdam: PyTorch's fused Adam kernel, stepped from given gradients without its wrapper.

At SAC's network sizes on a CPU, ``torch.optim.Adam.step`` costs far more in Python
(``_init_group``, grad-mode and profiler wrappers, grouping by device) than in its fused
kernel, and ``zero_grad`` plus gradient accumulation add to it each step. The learners
compute their gradients with ``torch.autograd.grad`` and hand them to
:meth:`FusedAdam.apply_gradients`, which calls the kernel once. The update is Adam's (Kingma
and Ba 2015) with ``fused=True``, bit for bit (``tests/test_fast_modules.py``), and the state
dict is ``torch.optim.Adam``'s, so checkpoints load in either class.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import torch as th


class FusedAdam(th.optim.Adam):
    """``torch.optim.Adam(..., fused=True)`` with :meth:`apply_gradients`.

    Args:
        params: Parameters or parameter groups, as for ``torch.optim.Adam``.
        lr: Learning rate.
        betas: Coefficients of the running averages of the gradient and its square.
        eps: Term added to the denominator.
        weight_decay: L2 penalty (Adam's, not AdamW's decoupled decay).
        kwargs: The other keyword arguments of ``torch.optim.Adam`` (``fused`` is always
            ``True``).
    """

    def __init__(
        self,
        params: Iterable[Any],
        lr: float = 1e-3,
        betas: tuple[float, float] = (0.9, 0.999),
        eps: float = 1e-8,
        weight_decay: float = 0.0,
        **kwargs: Any,
    ) -> None:
        kwargs.pop("fused", None)
        super().__init__(
            params, lr=lr, betas=betas, eps=eps, weight_decay=weight_decay, fused=True, **kwargs
        )

    @property
    def ordered_params(self) -> list[th.Tensor]:
        """Every parameter, group after group, in the order :meth:`apply_gradients` reads."""
        return [param for group in self.param_groups for param in group["params"]]

    def _lean(self, group: dict[str, Any]) -> bool:
        """Whether the kernel can be called directly for ``group`` (plain CPU/CUDA Adam)."""
        return not (
            group["amsgrad"]
            or group["maximize"]
            or group["capturable"]
            or group["differentiable"]
            or group.get("decoupled_weight_decay", False)
            or isinstance(group["lr"], th.Tensor)
            or any(param.is_complex() for param in group["params"])
        )

    def apply_gradients(self, grads: Sequence[th.Tensor | None]) -> None:
        """One Adam step with ``grads[i]`` as the gradient of parameter ``i``.

        Parameters are in the order of :attr:`ordered_params`; a ``None`` gradient leaves its
        parameter (and its step count) unchanged, as ``Adam.step`` does for a parameter
        without ``.grad``. With options the kernel call does not cover (``amsgrad``,
        ``maximize``, ``capturable``, ``differentiable``, a tensor ``lr``, complex
        parameters) it runs ``Adam.step`` through ``.grad``, which it clears afterwards.

        Args:
            grads: One gradient (or ``None``) per parameter.

        Raises:
            ValueError: If the number of gradients is not the number of parameters.
        """
        params = self.ordered_params
        if len(grads) != len(params):
            raise ValueError(f"Got {len(grads)} gradients for {len(params)} parameters.")
        if not all(self._lean(group) for group in self.param_groups):
            for param, grad in zip(params, grads, strict=True):
                param.grad = grad
            self.step()
            for param in params:
                param.grad = None
            return
        start = 0
        with th.no_grad():
            for group in self.param_groups:
                group_grads = grads[start : start + len(group["params"])]
                start += len(group["params"])
                pairs = [
                    (param, grad)
                    for param, grad in zip(group["params"], group_grads, strict=True)
                    if grad is not None
                ]
                if pairs:
                    self._fused_step(group, pairs)

    def _fused_step(self, group: dict[str, Any], pairs: list[tuple[th.Tensor, th.Tensor]]) -> None:
        """Adam's fused update of one parameter group: ``torch._fused_adam_``, as ``step``."""
        params = [param for param, _ in pairs]
        exp_avgs, exp_avg_sqs, steps = [], [], []
        for param in params:
            state = self.state[param]
            if not state:  # Adam's fused initial state
                state["step"] = th.zeros((), dtype=th.float32, device=param.device)
                state["exp_avg"] = th.zeros_like(param, memory_format=th.preserve_format)
                state["exp_avg_sq"] = th.zeros_like(param, memory_format=th.preserve_format)
            exp_avgs.append(state["exp_avg"])
            exp_avg_sqs.append(state["exp_avg_sq"])
            steps.append(state["step"])
        beta1, beta2 = group["betas"]
        if steps[0].device.type == "cpu":  # a group's parameters share one device
            # A list of tensors: a Python scalar would be converted to a tensor once per step
            th._foreach_add_(steps, [_ONE] * len(steps))
        else:
            th._foreach_add_(steps, 1)
        # The kernel reads memory densely: autograd.grad may hand back an expanded
        # (stride-0) or transposed gradient, which AccumulateGrad would have copied
        grads = [
            grad if grad.stride() == param.stride() else _laid_out_as(grad, param)
            for param, grad in pairs
        ]
        th._fused_adam_(
            params,
            grads,
            exp_avgs,
            exp_avg_sqs,
            [],
            steps,
            amsgrad=False,
            lr=float(group["lr"]),
            beta1=float(beta1),
            beta2=float(beta2),
            weight_decay=float(group["weight_decay"]),
            eps=float(group["eps"]),
            maximize=False,
            grad_scale=None,
            found_inf=None,
        )


_ONE = th.ones((), dtype=th.float32, device="cpu")


def _laid_out_as(grad: th.Tensor, param: th.Tensor) -> th.Tensor:
    """``grad`` copied into memory with ``param``'s strides."""
    return th.empty_like(param, memory_format=th.preserve_format).copy_(grad)


def apply_gradients(optimizers: Sequence[th.optim.Optimizer], loss: th.Tensor) -> None:
    """Minimise ``loss`` by one step of each optimiser over its own parameters.

    With :class:`FusedAdam` optimisers only: one ``torch.autograd.grad`` over all their
    parameters, then one fused kernel call each. Otherwise PyTorch's path: ``zero_grad``,
    ``backward`` restricted to the optimisers' parameters, ``step``.

    Args:
        optimizers: The optimisers; they share no parameter.
        loss: A scalar whose gradient with respect to each optimiser's parameters is
            that optimiser's gradient (e.g. a sum of losses over disjoint parameters).
    """
    if all(isinstance(optimizer, FusedAdam) for optimizer in optimizers):
        groups = [optimizer.ordered_params for optimizer in optimizers]  # type: ignore[attr-defined]
        flat = [param for params in groups for param in params]
        grads = th.autograd.grad(loss, flat, allow_unused=True)
        start = 0
        for optimizer, params in zip(optimizers, groups, strict=True):
            assert isinstance(optimizer, FusedAdam)
            optimizer.apply_gradients(grads[start : start + len(params)])
            start += len(params)
        return
    inputs = []
    for optimizer in optimizers:
        optimizer.zero_grad()
        inputs += [param for group in optimizer.param_groups for param in group["params"]]
    loss.backward(inputs=inputs)
    for optimizer in optimizers:
        optimizer.step()


__all__ = ["FusedAdam", "apply_gradients"]
