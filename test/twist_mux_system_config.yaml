# twist_mux's own system-test configuration (ros-teleop/twist_mux, test/system_config.yaml),
# kept as twist_mux has it, node name included: the mixer reads it with -r __node:=twist_mux.
twist_mux:
  ros__parameters:
    topics:
      input1:
        topic   : vel_1
        timeout : 0.7
        priority: 5
      input2:
        topic   : vel_2
        timeout : 0.0
        priority: 1
      input3:
        topic   : vel_3
        timeout : 0.3
        priority: 10
    locks:
      emergency_255:
        topic   : lock_1
        timeout : 0.5
        priority: 255
      emergency_10:
        topic   : lock_2
        timeout : 0.0
        priority: 10
