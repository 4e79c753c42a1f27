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

"""The robot description: geometry, link inertia (Table 1) and couplings, loaded and validated.

The description lives in ``config/frogleg.yaml``, a ROS 2 params file, under
``/**: ros__parameters: robot:`` so that every node shares it. This module reads it without
rclpy, checks every value against its allowed range and checks that the geometry reaches the
whole workspace, and names the offending key and the allowed range when it does not.
The identified K_r, B_r (:func:`load_identification`) and the lookup of installed files
(:func:`share_directory`,
:func:`shipped_file`) live here too.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
import math
from pathlib import Path
import sys
from typing import Any, Mapping

import yaml

__all__ = ['RobotDescription', 'ConfigError', 'load_params_file', 'default_params_file',
           'default_identification_file', 'load_identification', 'share_directory',
           'shipped_file', 'PARAMETER_RANGES']


class ConfigError(ValueError):
    """A configuration value is missing, out of range, or inconsistent."""


# name -> (low, high, unit, description). Bounds are inclusive unless noted in the check.
PARAMETER_RANGES: dict[str, tuple[float, float, str, str]] = {
    'upper_arm_length': (0.01, 2.0, 'm', 'a: length of links 1 and 3 (pivot O to elbow)'),
    'forearm_length': (0.01, 2.0, 'm', 'b: length of links 2 and 4 (elbow to wrist pivot)'),
    'wrist_half_spacing': (0.0, 0.5, 'm', 'c: wrist pivots at (r_w, +c), (r_w, -c) on the blade'),
    'blade_offset': (-1.0, 1.0, 'm', 'd: blade reference point at (r_w + d, 0)'),
    'r_min': (0.0, 4.0, 'm', 'nearest blade position of the workspace'),
    'r_max': (0.0, 4.0, 'm', 'farthest blade position of the workspace'),
    'upper_arm_mass': (0.0, 100.0, 'kg', 'mass of links 1 and 3 (about O: adds nothing)'),
    'upper_arm_inertia': (0.0, 10.0, 'kg m^2', 'inertia of links 1 and 3 about O'),
    'forearm_mass': (0.0, 100.0, 'kg', 'mass of links 2 and 4'),
    'forearm_inertia': (0.0, 10.0, 'kg m^2', 'inertia of links 2 and 4 about their midpoint'),
    'blade_mass': (0.0, 100.0, 'kg', 'mass of the blade (link 5)'),
    'blade_inertia': (0.0, 10.0, 'kg m^2', 'inertia of the blade about its reference point'),
    'payload_mass': (0.0, 100.0, 'kg', 'payload (wafer) mass; 0 for none'),
    'payload_inertia': (0.0, 10.0, 'kg m^2', 'payload inertia about its centre of mass'),
    'payload_offset_x': (-1.0, 1.0, 'm', 'payload centre from the blade reference point, along'),
    'payload_offset_y': (-1.0, 1.0, 'm', 'payload centre from the blade reference point, across'),
    'coupling_stiffness': (1e-3, 1e6, 'N m/rad', 'stiffness of each magnetic coupling'),
    'coupling_damping': (0.0, 1e4, 'N m s/rad', 'damping of each magnetic coupling'),
}


@dataclass(frozen=True)
class RobotDescription:
    """Geometry and inertia of the frog-legged robot, SI units.

    Defaults are the paper's Table 1 and the default geometry of ``config/frogleg.yaml``.
    """

    upper_arm_length: float = 0.35
    forearm_length: float = 0.35
    wrist_half_spacing: float = 0.03
    blade_offset: float = 0.05
    r_min: float = 0.22
    r_max: float = 0.58
    upper_arm_mass: float = 2.35
    upper_arm_inertia: float = 17.97e-3
    forearm_mass: float = 0.15
    forearm_inertia: float = 0.74e-3
    blade_mass: float = 0.17
    blade_inertia: float = 0.94e-3
    payload_mass: float = 0.0
    payload_inertia: float = 0.0
    payload_offset_x: float = 0.0
    payload_offset_y: float = 0.0
    coupling_stiffness: float = 153.0
    coupling_damping: float = 1.12

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Check every value and the workspace.

        :raises ConfigError: naming the key and the allowed range.
        """
        for f in fields(self):
            value = getattr(self, f.name)
            low, high, unit, what = PARAMETER_RANGES[f.name]
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ConfigError(f'robot.{f.name} = {value!r} is not a number; give {what} '
                                  f'in {unit}, in [{low:g}, {high:g}]')
            if not math.isfinite(value) or not low <= value <= high:
                raise ConfigError(f'robot.{f.name} = {value!r} {unit} is outside the allowed '
                                  f'range [{low:g}, {high:g}] {unit} ({what})')
        if self.blade_mass + self.payload_mass <= 0.0:
            raise ConfigError('robot.blade_mass must be > 0 kg (the blade carries the sensor)')
        if not self.r_min < self.r_max:
            raise ConfigError(f'robot.r_min = {self.r_min:g} m must be below robot.r_max = '
                              f'{self.r_max:g} m')
        self._check_reach()

    def _check_reach(self) -> None:
        a, b, c, d = (self.upper_arm_length, self.forearm_length, self.wrist_half_spacing,
                      self.blade_offset)
        # Farthest wrist position: O, elbow and wrist in line (phi = atan2(c, r_w)).
        rw_far = math.sqrt(max((a + b) ** 2 - c ** 2, 0.0))
        r_far = rw_far + d
        if self.r_max >= r_far - 1e-6:
            raise ConfigError(
                f'robot.r_max = {self.r_max:g} m cannot be reached: with upper_arm_length '
                f'{a:g} m, forearm_length {b:g} m and wrist_half_spacing {c:g} m the blade '
                f'reaches at most {r_far:.4f} m (arm straight); lower r_max or lengthen the arms')
        # Nearest: the branch ends where the forearm can no longer close (|a sin phi - c| = b)
        # or the upper arms fold back past phi = pi/2, whichever comes first.
        phi_end = math.pi / 2
        if a + c > b:
            phi_end = min(phi_end, math.asin(min((b + c) / a, 1.0)))
        g = a * math.sin(phi_end) - c
        r_near = a * math.cos(phi_end) + math.sqrt(max(b * b - g * g, 0.0)) + d
        if self.r_min <= r_near + 1e-6:
            raise ConfigError(
                f'robot.r_min = {self.r_min:g} m cannot be reached: with this geometry the '
                f'blade comes no nearer than {r_near:.4f} m; raise r_min above that or change '
                'the link lengths')

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], *, where: str = 'robot') -> RobotDescription:
        """Build from a mapping of the ``robot`` keys, rejecting unknown and missing keys.

        :param values: the ``robot`` mapping of a params file.
        :param where: where the mapping came from, for error messages.
        :raises ConfigError: on an unknown, missing or out-of-range key.
        """
        if not isinstance(values, Mapping):
            raise ConfigError(f'{where}: expected a mapping of robot parameters, got '
                              f'{type(values).__name__}')
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ConfigError(f'{where}: unknown key(s) {unknown}; allowed keys are '
                              f'{sorted(known)}')
        missing = sorted(known - set(values))
        if missing:
            lines = ', '.join(f'robot.{k} ({PARAMETER_RANGES[k][3]}, '
                              f'[{PARAMETER_RANGES[k][0]:g}, {PARAMETER_RANGES[k][1]:g}] '
                              f'{PARAMETER_RANGES[k][2]})' for k in missing)
            raise ConfigError(f'{where}: missing key(s): {lines}')
        return cls(**{k: values[k] for k in known})

    @classmethod
    def from_params_file(cls, path: str | Path) -> RobotDescription:
        """Load ``/**: ros__parameters: robot:`` from a ROS 2 params file.

        :raises ConfigError: if the file or a key is missing or a value is out of range.
        """
        params = load_params_file(path)
        if 'robot' not in params:
            raise ConfigError(f'{path}: no robot description: expected /**: ros__parameters: '
                              'robot: {...} (see config/frogleg.yaml)')
        return cls.from_mapping(params['robot'], where=f'{path}: robot')

    def as_dict(self) -> dict[str, float]:
        """The description as a plain ``robot`` mapping."""
        return asdict(self)

    def replace(self, **changes: float) -> RobotDescription:
        """A copy with some values changed (validated)."""
        return replace(self, **changes)


def share_directory(package: str) -> Path | None:
    """The share directory of an installed ROS package, the one lookup of installed files.

    Looks in the ament index (``AMENT_PREFIX_PATH``) first, then in ``<sys.prefix>/share``, where
    pip-installed ROS packages (a venv) put their files.

    :param package: the ROS package name, e.g. ``frogleg_ros`` or ``sensor_msgs``.
    :returns: the directory, or None if neither place has the package.
    """
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(package, print_warning=False))
    except Exception:  # noqa: BLE001 (not installed, AMENT_PREFIX_PATH unset, not found)
        pass
    fallback = Path(sys.prefix) / 'share' / package
    return fallback if fallback.is_dir() else None


def shipped_file(relative: str) -> Path | None:
    """A file this package ships: installed ``share/frogleg_ros/<relative>`` first, else the
    source tree's ``<relative>``.

    :param relative: e.g. ``config/frogleg.yaml``.
    :returns: the first that exists, or None.
    """
    share = share_directory('frogleg_ros')
    candidates = ([share / relative] if share is not None else []) + \
        [Path(__file__).resolve().parent.parent / relative]
    return next((c for c in candidates if c.is_file()), None)


def default_params_file() -> Path:
    """The params file shipped with the package: installed share/ first, else the source tree.

    :raises ConfigError: if neither exists.
    """
    path = shipped_file('config/frogleg.yaml')
    if path is None:
        raise ConfigError('config/frogleg.yaml not found; pass --params-file PATH')
    return path


def load_params_file(path: str | Path, node_name: str | None = None) -> dict[str, Any]:
    """Read a ROS 2 params file and merge ``/**`` with the section of ``node_name``.

    :param path: the YAML file.
    :param node_name: a node section to merge over ``/**`` (e.g. ``compensator``), or None.
    :returns: the merged ``ros__parameters`` mapping (nested, as in the file).
    :raises ConfigError: if the file is missing or not a params file.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f'params file {path} not found; pass an existing file (the default is '
                          'config/frogleg.yaml)')
    try:
        doc = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f'{path} is not valid YAML: {exc}') from exc
    if not isinstance(doc, dict):
        raise ConfigError(f'{path}: expected a ROS 2 params file (a mapping of node names)')
    merged: dict[str, Any] = {}
    # node sections as a params file keys them: '/**/name' (any namespace), 'name', '/name'
    for key in ['/**'] + (['/**/' + node_name, node_name, '/' + node_name] if node_name else []):
        section = doc.get(key)
        if section is None:
            continue
        if not isinstance(section, dict) or 'ros__parameters' not in section:
            raise ConfigError(f'{path}: section {key!r} has no ros__parameters')
        _merge(merged, section['ros__parameters'] or {})
    return merged


def _merge(into: dict[str, Any], new: Mapping[str, Any]) -> None:
    for k, v in new.items():
        if isinstance(v, Mapping) and isinstance(into.get(k), dict):
            _merge(into[k], v)
        else:
            into[k] = dict(v) if isinstance(v, Mapping) else v


def default_identification_file() -> Path:
    """The shipped K_r, B_r: installed share/frogleg_ros/config/identified.yaml, else the
    source tree's config/identified.yaml.

    :raises ConfigError: if neither exists.
    """
    path = shipped_file('config/identified.yaml')
    if path is None:
        raise ConfigError('config/identified.yaml not found; set identification_file to the file '
                          '`ros2 run frogleg_ros identify` wrote')
    return path


def load_identification(path: str | Path = '') -> tuple[float, float]:
    """K_r and B_r (Eq. 5) from an identification file that ``identify`` wrote.

    :param path: the file (``/**: ros__parameters: model: radial_stiffness, radial_damping``);
        empty: the shipped one (:func:`default_identification_file`).
    :returns: (radial_stiffness [N m/rad], radial_damping [N m s/rad]) as floats; the model
        checks that they are physical.
    :raises ConfigError: if the file is missing or malformed.
    """
    path = Path(path) if str(path) else default_identification_file()
    ident = load_params_file(path).get('model')
    if not isinstance(ident, dict) or not {'radial_stiffness', 'radial_damping'} <= set(ident):
        raise ConfigError(f'{path}: expected /**: ros__parameters: model: '
                          '{radial_stiffness, radial_damping}; run `ros2 run frogleg_ros '
                          'identify` to write it')
    try:
        return float(ident['radial_stiffness']), float(ident['radial_damping'])
    except (TypeError, ValueError):
        raise ConfigError(f'{path}: radial_stiffness and radial_damping must be numbers, got '
                          f'{ident["radial_stiffness"]!r}, {ident["radial_damping"]!r}') from None
