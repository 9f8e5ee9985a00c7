# Cartpole demo: the table's harsh operating point (appendix 'Cartpole Experiments').
# Two unstable base controllers K1 = K_opt + Delta, K2 = K_opt - Delta (one
# seeded relative Delta, scale 0.7, seed 11) that a mixer learns to mix.
# The table's paper point is `perturbation: absolute`, `perturbation_scale: 5.0`,
# `seed: 446` on k1 and k2 (experiments/paper/cartpole_operating_points.py); its
# SPGE needs rollouts of 500 steps, longer than the mixer's spge (fast) settings.
# The keys match these node names in any namespace (/**/name). Start the controllers with a
# node-name remap, e.g.
#   ros2 run improper_ros lqr_controller --ros-args -r __node:=k1 --params-file config/cartpole_demo.yaml
# `improper-ros demo cartpole` loads this file for every node and overrides the
# run's settings on top (stop_after, seed, the episode cap, and the gains of k1/k2
# as explicit `gain` values designed from the URDF, bit-identical to the table's).
/**/cartpole_sim:
  ros__parameters:
    urdf: gym              # l = 0.5 m; 'paper' bundles the l = 1 m pole of the paper's table
    dt: 0.02
    substeps: 5
    max_steps: 500
    theta_limit_deg: 12.0
    x_limit: 2.4
    initial_range: 0.05
    fall_penalty: 100.0
    q_diag: [1.0, 1.0, 10.0, 1.0]
    r: 0.1
    seed: 0
    min_subscribers: 3     # mixer, k1 and k2 hear s_0 (the demo adds its recorder: 4)
    kick_period: 2.0       # re-send an unanswered state (new stamp) after this; above mixer.command_timeout

/**/k1:
  ros__parameters:
    controller_name: k1
    pole_inertia: 0.0083541667  # the bundled gym URDF's, so K matches the experiment's
    perturbation: relative
    perturbation_scale: 0.7
    perturbation_sign: 1
    seed: 11

/**/k2:
  ros__parameters:
    controller_name: k2
    pole_inertia: 0.0083541667  # the bundled gym URDF's, so K matches the experiment's
    perturbation: relative
    perturbation_scale: 0.7
    perturbation_sign: -1
    seed: 11

/**/k_opt:
  ros__parameters:
    controller_name: k_opt
    pole_inertia: 0.0083541667
    perturbation_scale: 0.0

/**/mixer:
  ros__parameters:
    controllers: [k1, k2]
    command_type: std_msgs/msg/Float64
    state_type: sensor_msgs/msg/JointState
    tick: state
    algorithm: spge        # SPGEConfig.fast() (variant: paper for the paper's settings)
    theta_init: [2.1972245773362196, 0.0]   # log 9: pi(K1) = 0.9, as in the table
    done_topic: done       # the sim's episode-end flags: a fall closes SPGE's rollout
    truncated_topic: truncated   # which endings were the step limit's cut (not a termination)
    reward_limits: [-10000.0, 0.0]   # -(x'Qx + r u^2) - fall_penalty: far beyond a step of these gains
                                     # (a fall costs fall_penalty 100 more); an outlier is rejected, not learned
    command_timeout: 0.5
    seed: 0
    checkpoint_period: 1000
