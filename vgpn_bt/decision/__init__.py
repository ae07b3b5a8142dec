"""Target decision: Instruction + world (+ pointing) -> Target, and whether pointing is needed."""

from vgpn_bt.decision.approach import (
    ApproachConfig,
    approach_object,
    approach_person,
    approach_point,
)
from vgpn_bt.decision.decide import (
    DecisionConfig,
    Target,
    candidates,
    decide_target,
    describe,
    person_needed,
    pointing_needed,
)
from vgpn_bt.decision.outcomes import (
    Ambiguous,
    DecisionError,
    NoSuchObject,
    PointingRequired,
    Unreachable,
)
from vgpn_bt.decision.rules import RULES, RuleScores, score_candidates

__all__ = [
    "RULES",
    "Ambiguous",
    "ApproachConfig",
    "DecisionConfig",
    "DecisionError",
    "NoSuchObject",
    "PointingRequired",
    "RuleScores",
    "Target",
    "Unreachable",
    "approach_object",
    "approach_person",
    "approach_point",
    "candidates",
    "decide_target",
    "describe",
    "person_needed",
    "pointing_needed",
    "score_candidates",
]
