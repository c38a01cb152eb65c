"""A generic, batch-first GARIC (Berenji and Khedkar 1992): it knows nothing of legs.

Parts: :mod:`fuzzy` (membership functions, softmin), :mod:`asn` (action selection
network over a data rule base), :mod:`aen` (action evaluation network), :mod:`sam`
(stochastic action modifier), and :class:`Garic`, which runs the three together.
See ``docs/garic.md`` for a page-long example on another plant.
"""

from gaitsynth.garic.aen import ActionEvaluationNetwork, internal_reinforcement, sigmoid
from gaitsynth.garic.agent import PRESETS, Garic, GaricConfig, GaricStep, preset
from gaitsynth.garic.asn import ActionSelectionNetwork, RuleBase, SelectionOutput
from gaitsynth.garic.fuzzy import softmin, softmin_grad, triangular, triangular_inverse
from gaitsynth.garic.sam import exploration_sigma, gradient_estimate, perturb

__all__ = [
    "PRESETS",
    "ActionEvaluationNetwork",
    "ActionSelectionNetwork",
    "Garic",
    "GaricConfig",
    "GaricStep",
    "RuleBase",
    "SelectionOutput",
    "exploration_sigma",
    "gradient_estimate",
    "internal_reinforcement",
    "perturb",
    "preset",
    "sigmoid",
    "softmin",
    "softmin_grad",
    "triangular",
    "triangular_inverse",
]
