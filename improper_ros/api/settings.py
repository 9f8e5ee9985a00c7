"""Every setting name a learner's settings mapping may hold, and a refusal naming the nearest ones.

A researcher's mapping is checked here first, so `actor_step` or `spge_rollout_lenght` is refused
instead of silently doing nothing; a valid name of another algorithm (spge with actor_step_size)
is then refused by core.learners.refuse_foreign_settings, naming the algorithms it belongs to.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from typing import Any

from improper_ros.core.acil_variants import VARIANT_FIELDS
from improper_ros.core.learners import BLOCKS_FIELDS, HALVING_FIELDS, SPGE_FIELDS

SETTING_NAMES: tuple[str, ...] = (
    "algorithm", "variant", "seed", "theta_init", *VARIANT_FIELDS,
    *(f"spge_{name}" for name in SPGE_FIELDS), "exp3_learning_rate", "exp3_exploration", "fixed_probabilities",
    *(f"blocks_{name}" for name in BLOCKS_FIELDS),
    *(f"halving_{name}" for name in HALVING_FIELDS),
)


def check_setting_names(settings: Mapping[str, Any]) -> None:
    """ValueError naming every unknown setting and, for each, the nearest valid names."""
    problems = []
    for name in settings:
        if name in SETTING_NAMES:
            continue
        near = difflib.get_close_matches(str(name), SETTING_NAMES, n=3, cutoff=0.6)
        hint = f" (did you mean {', '.join(near)}?)" if near else ""
        problems.append(f"{name!r}{hint}")
    if problems:
        raise ValueError(f"unknown setting{'s' if len(problems) > 1 else ''} {'; '.join(problems)}; valid settings: "
                         + ", ".join(SETTING_NAMES))
