"""The generality suite: the package's learners, and PPO beside them, on tasks they were not tuned on (issue 25)."""
