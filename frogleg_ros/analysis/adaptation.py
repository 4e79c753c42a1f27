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

"""Does adaptation recover the exact model's residual? (beyond the paper), pure numpy.

For each case the simulated robot (Coriolis terms, sensor noise on) differs from the
controllers' model: its couplings are ``(1 + e) K_r`` of the model's, or it carries a wafer the
model does not declare. Each controller makes the warm-up moves and then Table 2's moves twice,
from the same wrong model: once adapting (:func:`frogleg_ros.analysis.experiment.run_adaptive`: the
estimate of :mod:`frogleg_ros.estimation.radial_estimator` replaces the model after each move when
:mod:`frogleg_ros.estimation.estimation_rules` let it) and once without (the estimator runs
alongside, its estimates unused), and once more with the exact model (the robot's own K_r, B_r and
payload: the floor adaptation can reach). :func:`adaptation_study` returns per move the residuals
(the paper's figure of merit) and the estimate after the move, with the truth.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable, Sequence

import numpy as np

from frogleg_ros.analysis.experiment import run_adaptive
from frogleg_ros.analysis.scoring import PAPER_MOVES
from frogleg_ros.core.model import FrogLegModel, payload_model
from frogleg_ros.execution.simulated_robot import PlantParameters

__all__ = ['CASES', 'CONTROLLERS', 'ANGLE_NOISE', 'ACCEL_NOISE', 'adaptation_study',
           'summary']

#: (label, relative K_r error of the robot against the model, undeclared payload [kg]).
CASES = (('K_r -10 %', -0.10, 0.0), ('K_r -5 %', -0.05, 0.0), ('K_r +5 %', 0.05, 0.0),
         ('K_r +10 %', 0.10, 0.0), ('128 g wafer', 0.0, 0.128))
#: The controllers compared.
CONTROLLERS = ('ltv', 'ltv_coriolis')
#: Sensor noise of the study: retainer angles [rad], blade accelerometer [m/s^2].
ANGLE_NOISE = 5e-6
ACCEL_NOISE = 0.05


def _estimate_row(row) -> dict | None:
    e = row.estimate
    if e is None:
        return None
    return {'radial_stiffness': e.radial_stiffness, 'stiffness_std': e.stiffness_std,
            'radial_damping': e.radial_damping, 'damping_std': e.damping_std,
            'payload_mass': e.payload_mass, 'payload_std': e.payload_std,
            'separable': e.separable, 'refusal': row.refusal}


def adaptation_study(model: FrogLegModel, cases: Sequence[tuple[str, float, float]] = CASES,
                     controllers: Sequence[str] = CONTROLLERS,
                     moves: Sequence[tuple[float, float]] = PAPER_MOVES,
                     warmup: Sequence[tuple[float, float]] = PAPER_MOVES[:3],
                     angle_noise: float = ANGLE_NOISE, accel_noise: float = ACCEL_NOISE,
                     progress: Callable[[str], None] | None = None) -> list[dict]:
    """Residual per move with and without adaptation, and the estimates, per case.

    :param model: the controllers' model at the start (no payload).
    :param cases: (label, K_r error, undeclared payload [kg]) of the robot.
    :param moves: the moves scored after ``warmup`` (both run in that order).
    :returns: per case ``{'case', 'stiffness_error', 'payload', 'truth': {radial_stiffness,
        radial_damping, payload_mass}, 'moves': [(start, goal)...], 'warmup': n,
        'with': {controller: [um per move]}, 'without': {...}, 'exact': {...},
        'estimates': {controller: [estimate after each move (adapting) or None]}}``.
    """
    sequence = list(warmup) + list(moves)
    base = PlantParameters(description=model.description, angle_noise=angle_noise,
                           accel_noise=accel_noise)
    rows = []
    for label, error, payload in cases:
        plant = replace(base, description=model.description.replace(payload_mass=payload),
                        stiffness=(model.radial_stiffness * (1.0 + error),) * 2,
                        damping=(model.radial_damping,) * 2)
        row = {'case': label, 'stiffness_error': error, 'payload': payload,
               'truth': {'radial_stiffness': plant.model.radial_stiffness,
                         'radial_damping': plant.model.radial_damping,
                         'payload_mass': payload},
               'moves': sequence, 'warmup': len(warmup), 'with': {}, 'without': {},
               'exact': {}, 'estimates': {}}
        exact = payload_model(model.with_coupling(plant.model.radial_stiffness,
                                                  plant.model.radial_damping), payload)
        for key in controllers:
            if progress:
                progress(f'{label} {key}')
            adapted = run_adaptive(model, plant, sequence, key)
            fixed = run_adaptive(model, plant, sequence, key, adapt=False)
            floor = run_adaptive(exact, plant, sequence, key, adapt=False)
            row['with'][key] = [r.result.rms * 1e6 for r in adapted]
            row['without'][key] = [r.result.rms * 1e6 for r in fixed]
            row['exact'][key] = [r.result.rms * 1e6 for r in floor]
            row['estimates'][key] = [_estimate_row(r) for r in adapted]
        rows.append(row)
    return rows


def summary(row: dict, controller: str) -> dict:
    """One case and controller in numbers: the averages over the scored moves [um] with and
    without adaptation and with the exact model, and the estimate after the warm-up against
    the truth (K_r, B_r [%], payload [g]; None if there was no warm-up or its estimate was
    refused)."""
    n = row['warmup']
    out = {'without_um': float(np.mean(row['without'][controller][n:])),
           'with_um': float(np.mean(row['with'][controller][n:])),
           'exact_um': float(np.mean(row['exact'][controller][n:])),
           'stiffness_error_percent': None, 'damping_error_percent': None,
           'payload_error_g': None}
    e = row['estimates'][controller][n - 1] if n else None
    if e is not None:
        t = row['truth']
        out['stiffness_error_percent'] = 100.0 * (e['radial_stiffness'] / t['radial_stiffness']
                                                  - 1.0)
        out['damping_error_percent'] = 100.0 * (e['radial_damping'] / t['radial_damping'] - 1.0)
        out['payload_error_g'] = 1e3 * (e['payload_mass'] - t['payload_mass'])
    return out
