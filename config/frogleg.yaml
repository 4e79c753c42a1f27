# Copyright 2026 The frogleg_ros Authors
# SPDX-License-Identifier: Apache-2.0
#
# frogleg_ros parameters. A ROS 2 params file: `/**` holds the robot description that every node
# shares; node-specific sections are keyed by node name. SI units throughout (m, rad, s, kg,
# kg m^2, N m/rad, N m s/rad).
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
