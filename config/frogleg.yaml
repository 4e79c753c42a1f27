# Copyright 2026 The frogleg_ros Authors
# SPDX-License-Identifier: Apache-2.0
#
# frogleg_ros parameters. A ROS 2 params file: `/**` holds the robot description that every node
# shares; node sections are keyed `/**/<node name>` so that they apply in any namespace (and a
# command-line `-p` still overrides them). SI units throughout (m, rad, s, kg, kg m^2, N m/rad,
# N m s/rad).
#
# Link masses and inertias and the coupling stiffness and damping are the paper's Table 1. The
# paper gives no link lengths; the geometry below reproduces the shape of its Fig. 4 (similar
# resonance at 220 and 580 mm, lowest near 400 mm).
/**:
  ros__parameters:
    robot:
      # Geometry [m]
      upper_arm_length: 0.35        # a: links 1 and 3, pivot at the base centre O
      forearm_length: 0.35          # b: links 2 and 4, elbow to wrist pivot
      wrist_half_spacing: 0.03      # c: wrist pivots at (r_w, +c) and (r_w, -c) on the blade
      blade_offset: 0.05            # d: blade reference point at (r_w + d, 0)
      r_min: 0.22                   # workspace, blade reference point [m]
      r_max: 0.58
      # Inertia (Table 1)
      upper_arm_mass: 2.35          # [kg], links 1 and 3 (about O, so it adds nothing)
      upper_arm_inertia: 0.01797    # [kg m^2] about O
      forearm_mass: 0.15            # [kg], links 2 and 4
      forearm_inertia: 0.00074      # [kg m^2] about the forearm midpoint
      blade_mass: 0.17              # [kg], link 5
      blade_inertia: 0.00094        # [kg m^2] about the blade reference point
      # Optional payload on the blade (a 300 mm wafer is about 0.128 kg); none by default
      payload_mass: 0.0             # [kg]
      payload_inertia: 0.0          # [kg m^2] about the payload's centre of mass
      payload_offset_x: 0.0         # [m] from the blade reference point, along the blade
      payload_offset_y: 0.0         # [m] across the blade
      # Magnetic coupling, each of the two (Table 1)
      coupling_stiffness: 153.0     # [N m/rad]
      coupling_damping: 1.12        # [N m s/rad]
    control_period: 0.001           # [s]

# Node sections (doc/interfaces.md, "Node parameters"). Run-time changes are validated.
/**/trajectory_generator:
  ros__parameters:
    max_velocity: 0.2               # blade r [m/s], Eq. 11
    max_acceleration: 3.0           # [m/s^2], Eq. 11
    max_jerk: 100.0                 # [m/s^3], Eq. 11
    max_angular_velocity: 1.0       # blade theta [rad/s]
    max_angular_acceleration: 5.0   # [rad/s^2]
    max_angular_jerk: 100.0         # [rad/s^3]
    settle_time: 0.5                # rest after each move, the reference's last point [s]
    start_delay: 0.2                # a move starts this long after its goal arrives [s]:
                                    # time to compensate and deliver the command
    busy_policy: queue              # queue | refuse | preempt a goal while a reference executes
    handoff_lead: 0.015             # a stop or preempting goal takes over this long after it
                                    # arrives (doc/stopping.md) [s]
    executor_priority: 40           # SCHED_FIFO priority of the executor's thread in its own
                                    # process (0: normal scheduling; refused, the node warns)
    base_frame: frogleg_base        # goals in another frame (not empty) are refused
    # Planning from the arm's measured state (joint_states; frogleg_ros/planning/arm_state.py):
    state_wait: 5.0                 # a goal with no usable arm state waits this long [s]
    delivery_timeout: 5.0           # a goal waits this long for `reference` to match its
                                    # subscribers, then is refused (frogleg_ros/ros/delivery.py) [s]
    state_timeout: 0.5              # joint_states older than this are not used [s]
    rest_velocity: 0.001            # at rest: both motor speeds below this [rad/s] ...
    rest_time: 0.05                 # ... for this long [s]
    position_tolerance: 1.0e-5      # at rest, |r measured - r planned| beyond this: re-sync [m]
    angle_tolerance: 2.0e-5         # ... and |theta measured - theta planned| [rad]
    lost_after: 0.2                 # at rest this long while a reference should move the arm:
                                    # it was lost or refused, re-sync [s]

/**/compensator:
  ros__parameters:
    controller: ltv                 # ltv | ltv_coriolis | lti (at lti_pose) | zv | zvd | ei | none
    lti_pose: 0.40                  # [m]
    identification_file: ''         # K_r, B_r; empty: the installed config/identified.yaml
    degree: 5                       # B-spline degree, 3 to 5 (Eq. 7)
    knot_spacing: 0.02              # [s], at least 2 control periods
    discretization: zoh             # zoh (Eq. 10) | foh
    max_points: 100000              # most reference points, and most control periods spanned
    command_cache_size: 32          # commands of recent references kept by content: a move
                                    # seen before is not solved again; 0: off
    motor_max_velocity: 5.0         # [rad/s]
    motor_max_acceleration: 200.0   # [rad/s^2]
    payload_mass: 0.0               # wafer at the blade now [kg] (300 mm wafer: 0.128); set it
                                    # at run time when a wafer is picked or placed:
                                    # `ros2 param set /compensator payload_mass 0.128`
    # radial_stiffness, radial_damping (K_r, B_r) not set: identification_file's; set at run
    # time (model_estimator with apply: true), the next command uses them
    delivery_timeout: 5.0           # a command waits this long for `command` to match its
                                    # subscribers (the plant), then is refused [s]
    base_frame: frogleg_base        # references in another frame (not empty) are refused
    executor_priority: 40           # SCHED_FIFO priority of the executor's thread in its own
                                    # process (0: normal scheduling; refused, the node warns)

/**/plant:
  ros__parameters:
    mode: realtime                  # realtime (wall-clock pace) | fast (sim time on /clock)
    real_time_factor: 0.0           # fast mode: largest speed-up while executing; 0 = unlimited
    realtime_priority: 50           # realtime mode: SCHED_FIFO priority of the sampling thread
                                    # (0: normal scheduling; refused, the plant warns)
    executor_priority: 40           # realtime mode: ... of the executor's, which takes the
                                    # commands; below realtime_priority (0: normal)
    initial_r: 0.22                 # blade at rest here at start [m]
    initial_theta: 0.0              # [rad]
    # coupling_stiffness_1/2 and coupling_damping_1/2 default to robot.coupling_*; set them
    # here for a true robot whose couplings differ from the description, or at run time to
    # simulate a drift (from the next sample).
    coriolis: true                  # simulate the Coriolis and centrifugal terms
    magnetic_law: false             # (k/p) sin(p delta) coupling torque instead of k delta
    position_noise: 0.0             # blade r noise std [m]
    accel_noise: 0.0                # blade_imu noise std [m/s^2]
    angle_noise: 0.0                # retainer angle noise std [rad]
    payload_mass: 0.0               # wafer on the true robot's blade [kg]; changes at run
                                    # time take effect from the next sample
    seed: 0                         # noise seed
    max_points: 100000              # most points a command may have
    base_frame: frogleg_base        # blade_pose's frame_id

/**/model_estimator:
  ros__parameters:
    apply: false                    # set each estimate the rules accept on the compensator
                                    # (radial_stiffness, radial_damping, payload_mass)
    compensator: compensator        # the compensator's node name (relative: this namespace)
    settle_tail: 0.2                # samples this long after a command's end are its move's [s]
    forgetting: 0.9                 # weight of the past per move (0.9: about ten moves)
    # the rules (frogleg_ros/estimation/estimation_rules.py): relative std of K_r, B_r, std of the
    # payload
    max_stiffness_std: 0.01
    max_damping_std: 0.1
    max_payload_std: 0.01           # [kg]
    # largest change per update: relative for K_r, B_r; the payload [kg]
    max_stiffness_step: 0.3
    max_damping_step: 1.0
    max_payload_step: 0.5
    payload_departure: 0.02         # estimated payload this far from payload_mass two moves
                                    # in a row: ERROR (a wafer lost or left) [kg]
    service_timeout: 2.0            # wait this long for the compensator's answer [s]

/**/recorder:
  ros__parameters:
    # output (the bag directory) is per run: default bags/frogleg_<date>-<time>
    topics: [goal, reference, command, joint_states, blade_pose, blade_imu, /diagnostics,
             /parameter_events]
    max_bag_duration: 0.0           # split into a new file after this long [s]; 0: never
    max_bag_size: 0                 # split when a file reaches this size [bytes]; 0: never
    flush_period: 0.25              # longest time between flushes: what a crash can lose [s]

/**/replay:
  ros__parameters:
    # bag (what to play) is per run; topics not set: every recorded topic
    rate: 1.0                       # speed factor
    loop: false                     # start over at the end
    clock: false                    # publish /clock from bag time
    wait_for_subscribers: false     # hold playback until every topic has a subscriber
