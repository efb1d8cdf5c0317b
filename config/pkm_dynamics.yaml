# Parameters of pkm_dynamics_node (ros2 run pkm_dynamics pkm_dynamics_node --ros-args --params-file ...)
# Keyed "/**" so the file applies under any node name and namespace. Defaults = the node's defaults.
/**:
  ros__parameters:
    robot: 3RRR                  # name in config/robots or path to a definition YAML
    model_dir: ""                # "" = $PKM_DYNAMICS_CACHE or the library default
    autostart: true              # configure + activate at startup (no lifecycle manager needed)
    base_frame: base             # expected header.frame_id of all inputs
    input_qos: reliable          # reliable (KEEP_LAST 1000) | sensor_data (best effort) | latest (KEEP_LAST 1)
    sync_tolerance: 0.0          # s; 0 = pose/twist/accel stamps must be equal
    effort_command_topic: ""     # e.g. /effort_controller/commands (JointGroupEffortController)
    # joint_names: [j1, j2, j3]  # empty (the default) = actuator names from the definition
    actuator_preload: []         # redundant robots: null-space preload, one number per actuator (N*m or N)
    zero_on_shutdown: false      # true: one zero command on deactivate/stop (a Delta or hexapod then drops under gravity)
    payload_mass: 0.0            # kg, rigidly attached to the platform
    payload_com: [0.0, 0.0, 0.0]                          # m, in frame P
    payload_inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]       # kg m^2 about the CoM, [xx,yy,zz,xy,xz,yz]
    values_file: ""              # identified values (pkm-dynamics identify); "" = the definition's; settable at run time
    record_path: ""              # new MCAP file to record to (an existing file is refused)
    allow_regeneration: false    # serve ~/regenerate_model
    realtime_priority: 0         # SCHED_FIFO priority 1-99 of the stream threads; 0 = normal scheduling
    cpu_dma_latency_us: -1       # PM QoS CPU wake-up latency held while active (0 = idle CPUs poll); -1 = none
    # definition_dirs: [/path/to/robots]   # not set = the package's config/robots
    regeneration_timeout: 300.0  # s, the generator child is killed after it
    regeneration_memory_mib: 1024  # address-space limit of the generator child
