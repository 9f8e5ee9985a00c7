"""Learn an improper mixture of two base policies on gymnasium's CartPole-v1.

Neither policy balances the pole for long: `angle` pushes towards the side the pole leans to, and
overshoots; `spin` pushes the way the pole is turning, and lets it drift over. Drawn at random per
step from a mixture they keep it up far longer than either alone: the mixture is better than
every policy in it, which is what an improper learner looks for.

    python examples/gym_mixture.py --steps 40000 --plot probabilities.png

It learns with the package's default learner from pi(angle) = --start (an episodic task, so the
`auto` rule picks blocks over whole episodes: core/time_scale.py), then evaluates both policies and
the learned mixture on the same seeds, and prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import math

import gymnasium
import numpy as np

from improper_ros import evaluate_mixture, learn_mixture


def angle(observation: np.ndarray) -> int:
    return int(observation[2] > 0.0)


def spin(observation: np.ndarray) -> int:
    return int(observation[3] > 0.0)


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40_000, help="learning steps")
    parser.add_argument("--start", type=float, default=0.9, help="pi(angle) at the start, in (0, 1)")
    parser.add_argument("--episodes", type=int, default=20, help="evaluation episodes per policy and mixture")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--plot", help="write pi's trajectory to this PNG")
    args = parser.parse_args(argv)
    if not 0.0 < args.start < 1.0:
        parser.error("--start must be in (0, 1)")
    theta = [math.log(args.start / (1.0 - args.start)), 0.0]
    env = gymnasium.make("CartPole-v1")
    policies = [angle, spin]
    result = learn_mixture(env, policies, {"theta_init": theta}, steps=args.steps, seed=args.seed)
    learned = result.output_probabilities
    evaluations = {name: evaluate_mixture(env, policies, probs, args.episodes, seed=args.seed + 1).mean_return
                   for name, probs in (("angle", [1.0, 0.0]), ("spin", [0.0, 1.0]), ("learned", learned))}
    summary = {"steps": args.steps, "start": args.start,
               "learned_mixture": [round(float(p), 4) for p in learned], "episodes": result.episodes,
               "mean_return": {name: round(value, 2) for name, value in evaluations.items()}}
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        figure, axis = plt.subplots(figsize=(6, 3.5))
        axis.plot(result.steps, result.probabilities[:, 0], label="pi(angle)")
        axis.set(xlabel="step", ylabel="probability", ylim=(0, 1), title="the default learner on CartPole-v1")
        axis.legend()
        figure.tight_layout()
        figure.savefig(args.plot, dpi=100)
        plt.close(figure)
    print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    main()
