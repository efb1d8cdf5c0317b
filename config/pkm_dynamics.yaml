# Parameters of pkm_dynamics_node (ros2 run pkm_dynamics pkm_dynamics_node --ros-args --params-file ...)
pkm_dynamics:
  ros__parameters:
    robot: 3RRR                  # name in config/robots or path to a definition YAML
    model_dir: ""                # "" = $PKM_DYNAMICS_CACHE or the library default
    base_frame: base             # expected header.frame_id of all inputs
    input_qos: reliable          # reliable | sensor_data
    sync_tolerance: 0.0          # s; 0 = pose/twist/accel stamps must be equal
    effort_command_topic: ""     # e.g. /effort_controller/commands (JointGroupEffortController)
    joint_names: [""]            # [""] = actuator names from the definition
    zero_on_shutdown: true       # forward controllers hold the last command: send zeros on stop
    payload_mass: 0.0            # kg, rigidly attached to the platform
    payload_com: [0.0, 0.0, 0.0]                          # m, in frame P
    payload_inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]       # kg m^2 about the CoM, [xx,yy,zz,xy,xz,yz]
