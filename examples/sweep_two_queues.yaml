# improper-ros sweep examples/sweep_two_queues.yaml --workers 2
# ACIL's actor step and discount on the two-queue cases, 3 seeds each (12 cells x 3 trials).
cases: [nac_equal_rates, nac_unequal_rates]
algorithms: [nac]
steps: 8000
seeds: 3
settings:
  actor_step_size: [0.05, 0.2]
  discount: [0.9, 0.99]
