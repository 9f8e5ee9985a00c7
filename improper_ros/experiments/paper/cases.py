"""The experiments of Sec. 5 and the appendix, as data: one PaperCase each.

A case names its environment, its base controllers, the learner family
(SPGE for the 'Softmax PG' figures, NAC for the NACIL ones), the starting
mixture and pi*, the end state the paper reports. Run lengths come in three
sizes: tiny (the CI test), quick (< 10 minutes for everything on 2 cores) and
full (the paper's 20 trials).

Rate switches are given as fractions of the run length, so every size keeps
the paper's shape; NACIL's switch at ceil(1e5 / 3) is exact in the full size
(1e5 steps).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from improper_ros.core.acil_addons import ADDON_NAMES
from improper_ros.experiments.paper.cartpole_operating_points import OPERATING_POINTS

PAPER_POINT = OPERATING_POINTS["paper"]

SIZES = ("tiny", "quick", "full")

# the paper variant's budget, in multiples of the default's median steps ("> budget" proves >= SPEEDUP x)
SPEEDUP = 100


@dataclass(frozen=True)
class Size:
    trials: int  # trials of the default variant (the paper's #L = 20 in full)
    paper_trials: int  # trials of the paper-hyperparameter variant
    scale: float  # multiplies every case's full-size run length
    paper_cap: int  # most steps one paper-variant trial may take
    delay_trials: int  # trials of the path-graph delay table (paper: 200)
    cartpole_trials: int  # evaluation starts of the cartpole falls table (paper: 100)
    baseline_grid: int  # points of the fixed-mixture grid
    baseline_trials: int  # seeds of every baseline (the first seeds of the default variant)
    path4_pairs: int  # paired MER/MW rollouts of the path-graph analysis (path4_analysis)


SIZE_SETTINGS = {
    "tiny": Size(trials=2, paper_trials=1, scale=0.02, paper_cap=20_000, delay_trials=2,
                 cartpole_trials=3, baseline_grid=3, baseline_trials=1, path4_pairs=10),
    "quick": Size(trials=4, paper_trials=1, scale=1.0, paper_cap=30_000_000, delay_trials=40,
                  cartpole_trials=100, baseline_grid=11, baseline_trials=2, path4_pairs=100),
    "full": Size(trials=20, paper_trials=5, scale=1.0, paper_cap=100_000_000, delay_trials=200,
                 cartpole_trials=100, baseline_grid=21, baseline_trials=20, path4_pairs=300),
}


@dataclass(frozen=True)
class PaperCase:
    name: str
    title: str
    figure: str  # where the paper shows it
    family: str  # "spge" or "nac"
    env: str  # "queue", "chain" or "cartpole"
    controllers: tuple[str, ...]
    target: tuple[float, ...]  # pi*, the paper's end state (of the last phase)
    steps: int  # full-size run length of the default variant
    rates: tuple[float, ...] = ()
    switches: tuple[tuple[float, tuple[float, ...]], ...] = ()  # (fraction of the run, rates after)
    network: str = "two_queue"
    buffer: int = 1000  # the paper caps queues at 1000
    tie_break: str = "random"
    start: tuple[float, ...] | None = None  # initial mixture; None = theta^1_m = 1 (uniform)
    random_start: bool = False  # chain: a random initial mixture per trial (the paper's figure)
    record_every: int = 100
    notes: str = ""
    extra: dict = field(default_factory=dict)
    phase_targets: tuple[tuple[float, ...], ...] = ()  # pi* before the first switch, after each; () = (target,)

    def switch_steps(self, steps: int) -> list[tuple[int, tuple[float, ...]]]:
        return [(math.ceil(steps * fraction), rates) for fraction, rates in self.switches]

    def last_switch(self, steps: int) -> int:
        switches = self.switch_steps(steps)
        return switches[-1][0] if switches else 0

    def phases(self, steps: int) -> list[Phase]:
        """The stationary stretches of a run of `steps`: between switches, each with its own pi*."""
        starts = [(0, self.rates), *self.switch_steps(steps)]
        targets = self.phase_targets or (self.target,)
        if len(targets) != len(starts):
            raise ValueError(f"{self.name}: {len(starts)} phases but {len(targets)} phase targets")
        ends = [start for start, _ in starts[1:]] + [steps]
        return [Phase(i, start, end, rates, tuple(target))
                for i, ((start, rates), end, target) in enumerate(zip(starts, ends, targets, strict=True))]

    def phase_case(self, phase: Phase) -> PaperCase:
        """A stationary case with this phase's rates and pi*, started where a perfect tracker would be.

        Phase 0 keeps the case's own start; phase k > 0 starts at pi* of phase k - 1, the mixture a
        learner that had tracked the previous phase would hold at the switch (never within 0.05 of this
        phase's pi* here), so reaching this phase's pi* has to be earned after the switch.
        """
        if phase.index == 0:
            return dataclasses.replace(self, switches=(), phase_targets=(), target=phase.target)
        start = self.phase_targets[phase.index - 1]
        return dataclasses.replace(self, rates=phase.rates, switches=(), phase_targets=(), target=phase.target,
                                   start=tuple(start), random_start=False)

    def support(self) -> list[int]:
        """Controllers with pi*(m) > 0: the ones c_t watches."""
        return [m for m, p in enumerate(self.target) if p > 0]


@dataclass(frozen=True)
class Phase:
    index: int
    start: int  # first step under these rates
    end: int  # the next switch (or the end of the run)
    rates: tuple[float, ...]
    target: tuple[float, ...]


def two_queue_target(rates: tuple[float, float]) -> tuple[float, float]:
    """pi* of {serve queue 1, serve queue 2} under Bernoulli rates: the square-root rule.

    With p = pi(serve 1), queue i is a discrete-time Geo/Geo/1 queue with mean length
    ~ lambda_i (1 - lambda_i) / (mu_i - lambda_i), mu = (p, 1 - p); minimising the sum splits the
    slack 1 - lambda_1 - lambda_2 in proportion to sqrt(lambda_i (1 - lambda_i)). For (0.4, 0.3)
    this gives the paper's (0.555, 0.445), for equal rates (0.5, 0.5).
    """
    w1, w2 = (math.sqrt(lam * (1 - lam)) for lam in rates)
    p = rates[0] + (1 - sum(rates)) * w1 / (w1 + w2)
    return (round(p, 3), round(1 - p, 3))


TWO = ("serve:0", "serve:1")
PATH4_CONTROLLERS = ("max_weight", "mer", "serve:0+2", "serve:1+3", "serve:0+3")

CASES: tuple[PaperCase, ...] = (
    # the cartpole table's paper operating point (cartpole_operating_points.py): its Delta, and SPGE
    # rollouts of lt = 499 (fast() has 200) so that a rollout sees the falls, which come late
    PaperCase(
        name="spge_cartpole_corner", title="SPGE, cartpole {K_opt, K_opt+Delta}", figure="Fig. 2(a)",
        family="spge", env="cartpole", controllers=("K_opt", "K_opt+Delta"), target=(1.0, 0.0),
        steps=500_000, start=(0.2, 0.8), record_every=500,
        extra={"spge": {"rollout_length": PAPER_POINT.spge_rollout_length}},
        notes="corner optimal; start pi(K_opt) = 0.2 as in the cartpole module; the table's paper-point Delta",
    ),
    PaperCase(
        name="spge_cartpole_mixture", title="SPGE, cartpole {K_opt-Delta, K_opt+Delta}", figure="Fig. 2(b)",
        family="spge", env="cartpole", controllers=("K_opt+Delta", "K_opt-Delta"), target=(0.5, 0.5),
        steps=150_000, start=(0.9, 0.1), record_every=500,
        extra={"spge": {"rollout_length": PAPER_POINT.spge_rollout_length}},
        notes="target = the fixed-mixture grid point with most steps upright (computed per run); the table's "
              "paper-point Delta",
    ),
    PaperCase(
        name="spge_path4", title="SPGE, 4-queue path graph, MW/MER/{1,3}/{2,4}/{1,4}", figure="Fig. 2(c)",
        family="spge", env="queue", network="path4", controllers=PATH4_CONTROLLERS,
        target=(0.0, 1.0, 0.0, 0.0, 0.0), rates=(0.495,) * 4, steps=300_000, tie_break="max_weight",
        record_every=500,
        # tuned for this case (SPGE's own knobs): a 10x larger normalised step, long, little-discounted
        # rollouts, so a rollout sees queues build up, a wide perturbation; and common random numbers (crn):
        # each -u rollout replays the arrivals and controller uniforms of its +u rollout, so the antithetic
        # difference measures MER vs MW (path4_analysis measures how much that pairing removes, every run)
        extra={"spge": {"learning_rate": 0.1, "rollout_length": 500, "discount": 0.998, "perturbation": 1.0},
               "crn": True, "paper_cap": 12_000_000},
        notes="MER ties broken by MaxWeight (random ties make MER unstable here); deviation: the default "
              "variant's antithetic rollout pairs use common random numbers (same arrivals, same controller "
              "uniforms, both from empty queues); per-trial outcomes and the paired MER/MW comparison are in "
              "the discrepancies below",
    ),
    PaperCase(
        name="spge_two_queue_varying", title="SPGE, 2 queues, (0.3,0.6)->(0.6,0.3)->(0.49,0.49)",
        figure="Fig. 2(d)", family="spge", env="queue", controllers=TWO, target=(0.5, 0.5),
        rates=(0.3, 0.6), switches=((1 / 3, (0.6, 0.3)), (2 / 3, (0.49, 0.49))), steps=600_000,
        record_every=500,
        phase_targets=(two_queue_target((0.3, 0.6)), two_queue_target((0.6, 0.3)), (0.5, 0.5)),
        notes="phase targets by the square-root rule (cases.two_queue_target)",
    ),
    PaperCase(
        name="spge_chain", title="SPGE, chain MDP {K1, K2}", figure="appendix, chain MDP figure",
        family="spge", env="chain", controllers=("K1", "K2"), target=(0.5, 0.5), steps=200_000,
        random_start=True, record_every=500,
        # normalised steps of eta * 10: SPGEConfig.fast()'s 0.2 jitters pi by ~0.07 around the flat optimum,
        # more than the 0.05 band; 0.05 per update stays inside it
        extra={"spge": {"learning_rate": 0.005}},
        notes="SPGE tuned so the normalised step stays inside the band",
    ),
    PaperCase(
        name="nac_equal_rates", title="NACIL, 2 queues, lambda = (0.4, 0.4)", figure="Fig. 3(a)",
        family="nac", env="queue", controllers=TWO, target=(0.5, 0.5), rates=(0.4, 0.4), steps=20_000,
        start=(0.8, 0.2), notes="start pi(K1) = 0.8 (from uniform the end state holds at step 0)",
    ),
    PaperCase(
        name="nac_lqf_corner", title="NACIL, 2 queues + LQF, lambda = (0.35, 0.35)", figure="Fig. 3(b)",
        family="nac", env="queue", controllers=(*TWO, "lqf"), target=(0.0, 0.0, 1.0), rates=(0.35, 0.35),
        steps=100_000,
    ),
    PaperCase(
        name="nac_switch", title="NACIL, 2 queues, (0.4,0.3)->(0.3,0.4) at ceil(T/3)", figure="Fig. 3(c)",
        family="nac", env="queue", controllers=TWO, target=(0.445, 0.555), rates=(0.4, 0.3),
        switches=((1 / 3, (0.3, 0.4)),), steps=100_000, phase_targets=((0.555, 0.445), (0.445, 0.555)),
        start=(0.2, 0.8),
        notes="T = 1e5 in the full size, so the switch is at ceil(1e5/3) = 33334; start pi(K1) = 0.2 (uniform is "
              "only 0.055 from phase 1's pi*, so a learner that barely moves would be credited)",
    ),
    PaperCase(
        name="nac_unequal_rates", title="NACIL, 2 queues, lambda = (0.4, 0.3)", figure="appendix, NACIL (0.4,0.3)",
        family="nac", env="queue", controllers=TWO, target=(0.555, 0.445), rates=(0.4, 0.3), steps=20_000,
        start=(0.2, 0.8), notes="start pi(K1) = 0.2 (uniform is 0.055 from the end state)",
    ),
    PaperCase(
        name="nac_chain", title="NACIL, chain MDP {K1, K2}", figure="appendix, NACIL chain MDP",
        family="nac", env="chain", controllers=("K1", "K2"), target=(0.5, 0.5), steps=50_000,
        random_start=True,
        extra={"acil": {"features": "identity",
                        "robust_addons": [a for a in ADDON_NAMES if a != "quadratic"]}},
        notes="default variant with identity (tabular, one-hot) critic features instead of the quadratic add-on: "
              "the quadratic default did not converge on this sparse-reward chain",
    ),
)


def case_steps(case: PaperCase, size: Size) -> int:
    """Run length of the default variant at this size (a multiple of record_every)."""
    steps = max(case.record_every * 4, int(case.steps * size.scale))
    return steps - steps % case.record_every


def select_cases(names: list[str] | None) -> list[PaperCase]:
    if not names:
        return list(CASES)
    known = {case.name: case for case in CASES}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ValueError(f"unknown case(s) {unknown}; expected some of {sorted(known)}")
    return [known[n] for n in names]
