"""Feature-Constraint (FC): CBN-IRL's feature-range conjunction (Park et al. 2020)."""

from tcl_sb3.baselines.feature_constraint.feature_constraint import (
    FeatureConstraint,
    default_feature_indices,
    demonstrated_ranges,
    learn_feature_constraint,
)

__all__ = [
    "FeatureConstraint",
    "default_feature_indices",
    "demonstrated_ranges",
    "learn_feature_constraint",
]
