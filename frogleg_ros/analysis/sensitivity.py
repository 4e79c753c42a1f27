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

"""How exact must the model be? Residual against K_r error and payload mismatch, pure numpy.

Both sweeps run Table 2's moves on the default simulated robot (true couplings, Coriolis
terms) and report each controller's average RMS residual (the paper's figure of merit):

* K_r error: the controllers' model has ``K_r (1 + e)`` (B_r as identified) for each e;
* payload mismatch: the robot carries ``truth`` kg at the blade, the controllers' model
  assumes ``truth + delta``.
"""

from __future__ import annotations

from typing import Callable, Sequence

from frogleg_ros.analysis.experiment import PAPER_MOVES, run_experiment
from frogleg_ros.core.model import FrogLegModel, payload_model
from frogleg_ros.execution.simulated_robot import PlantParameters

__all__ = ['STIFFNESS_ERRORS', 'PAYLOAD_DELTAS', 'CONTROLLERS', 'stiffness_sweep',
           'payload_sweep']

#: Relative K_r errors of the controllers' model.
STIFFNESS_ERRORS = (-0.20, -0.10, -0.05, -0.02, 0.0, 0.02, 0.05, 0.10, 0.20)
#: Payload the model assumes minus the true one [kg] (around a 0.128 kg wafer).
PAYLOAD_DELTAS = (-0.128, -0.064, -0.032, -0.016, 0.0, 0.016, 0.032, 0.064, 0.128)
#: The controllers the issue compares.
CONTROLLERS = ('ltv', 'ltv_coriolis', 'zv', 'lti400')


def stiffness_sweep(model: FrogLegModel, errors: Sequence[float] = STIFFNESS_ERRORS,
                    controllers: Sequence[str] = CONTROLLERS, moves=PAPER_MOVES,
                    plant: PlantParameters | None = None,
                    progress: Callable[[str], None] | None = None) -> list[dict]:
    """Average RMS residual [um] per controller with the model's K_r off by each error.

    :param model: the identified model (its K_r is the 0 % point).
    :returns: rows ``{'error': e, 'radial_stiffness': K, 'average_rms_um': {key: um}}``.
    """
    plant = plant or PlantParameters(description=model.description)
    rows = []
    for e in errors:
        if progress:
            progress(f'K_r {e * 100:+.0f} %')
        m = model.with_coupling(model.radial_stiffness * (1.0 + e), model.radial_damping)
        res = run_experiment(m, plant, moves, controllers)
        rows.append({'error': e, 'radial_stiffness': m.radial_stiffness,
                     'average_rms_um': res.averages_um()})
    return rows


def payload_sweep(model: FrogLegModel, truth: float = 0.128,
                  deltas: Sequence[float] = PAYLOAD_DELTAS,
                  controllers: Sequence[str] = CONTROLLERS, moves=PAPER_MOVES,
                  progress: Callable[[str], None] | None = None) -> list[dict]:
    """Average RMS residual [um] per controller with a ``truth`` kg payload on the robot and
    ``truth + delta`` in the model.

    :returns: rows ``{'delta': kg, 'model_payload': kg, 'average_rms_um': {key: um}}``.
    :raises ValueError: if ``truth + delta`` is negative.
    """
    plant = PlantParameters(description=model.description.replace(payload_mass=truth))
    rows = []
    for delta in deltas:
        if truth + delta < 0:
            raise ValueError(f'payload delta {delta:g} kg below the true {truth:g} kg makes a '
                             'negative mass; use deltas >= -truth')
        if progress:
            progress(f'payload {delta * 1e3:+.0f} g')
        m = payload_model(model, truth + delta)
        res = run_experiment(m, plant, moves, controllers)
        rows.append({'delta': delta, 'model_payload': truth + delta,
                     'average_rms_um': res.averages_um()})
    return rows
