# Copyright 2026 The frogleg_ros Authors
# SPDX-License-Identifier: Apache-2.0
#
# K_r and B_r of Eq. 5 identified by `ros2 run frogleg_ros identify` (simulated robot).
/**:
  ros__parameters:
    model:
      radial_stiffness: 152.941662
      radial_damping: 1.118029
      estimator: fit
      identification_poses:
      - 0.22
      - 0.4
      - 0.58
