# Copyright 2026 The frogleg_ros Authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""frogleg_ros: pose-dependent vibration compensation for frog-legged wafer robots."""

import os as _os

# The linear algebra here is small (normal equations of a few hundred unknowns). On a 2-core
# machine a multithreaded BLAS spends more time waking and spinning threads than computing,
# and under load a 160 x 160 Cholesky was measured stalling for ~100 ms instead of 0.3 ms.
# One BLAS thread unless the user chose otherwise; this must run before numpy is imported,
# which it does for every frogleg_ros executable and node process.
for _var in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
    _os.environ.setdefault(_var, '1')
del _os, _var
