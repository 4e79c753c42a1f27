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

"""QoS profiles as the YAML mappings rosbag2 stores (no rclpy here): :func:`qos_profile_dict`
builds one, :func:`normalize_qos_profiles` reads what a bag holds (versions <= 8 and 9)."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import yaml

from frogleg_ros.bag.format import INFINITE_DURATION_NS

__all__ = ['normalize_qos_profiles', 'qos_profile_dict']

# QoS policy names as rosbag2 >= version 9 writes them (rmw_qos_*_policy_to_str), and the
# integer encodings of versions <= 8 (the rmw enum values).
_QOS_POLICIES = {
    'history': ('system_default', 'keep_last', 'keep_all', 'unknown'),
    'reliability': ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available'),
    'durability': ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available'),
    'liveliness': ('system_default', 'automatic', 'manual_by_node', 'manual_by_topic', 'unknown',
                   'best_available'),
}
_QOS_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')
_QOS_KEYS = ('history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
             'liveliness', 'liveliness_lease_duration', 'avoid_ros_namespace_conventions')


def _duration_dict(nanoseconds: int) -> dict[str, int]:
    if nanoseconds < 0:
        raise ValueError(f'QoS duration {nanoseconds} ns is negative: use 0 (unspecified) or '
                         f'{INFINITE_DURATION_NS} (infinite)')
    sec, nsec = divmod(int(nanoseconds), 1_000_000_000)
    return {'sec': sec, 'nsec': nsec}


def qos_profile_dict(
    *,
    history: str = 'keep_last',
    depth: int = 10,
    reliability: str = 'reliable',
    durability: str = 'volatile',
    deadline_ns: int = INFINITE_DURATION_NS,
    lifespan_ns: int = INFINITE_DURATION_NS,
    liveliness: str = 'automatic',
    liveliness_lease_duration_ns: int = INFINITE_DURATION_NS,
    avoid_ros_namespace_conventions: bool = False,
) -> dict[str, Any]:
    """Build one QoS mapping in the form rosbag2 (metadata version 9) stores it.

    Policy values are the lower-case rmw names (``keep_last``, ``best_effort``,
    ``transient_local``, ``automatic``, ...); the defaults are those of ``rclcpp::QoS(10)`` as
    rmw reports them for a publisher.

    :returns: a mapping with the keys history, depth, reliability, durability, deadline,
        lifespan, liveliness, liveliness_lease_duration, avoid_ros_namespace_conventions;
        durations as ``{sec, nsec}``.
    :raises ValueError: on an unknown policy name or a negative depth or duration.
    """
    policies = {'history': history, 'reliability': reliability, 'durability': durability,
                'liveliness': liveliness}
    for key, value in policies.items():
        if value not in _QOS_POLICIES[key]:
            raise ValueError(f'QoS {key} {value!r} is not one of {list(_QOS_POLICIES[key])}')
    if depth < 0:
        raise ValueError(f'QoS depth {depth} is negative: use 0 for keep_all or a queue length')
    return {
        'history': history,
        'depth': int(depth),
        'reliability': reliability,
        'durability': durability,
        'deadline': _duration_dict(deadline_ns),
        'lifespan': _duration_dict(lifespan_ns),
        'liveliness': liveliness,
        'liveliness_lease_duration': _duration_dict(liveliness_lease_duration_ns),
        'avoid_ros_namespace_conventions': bool(avoid_ros_namespace_conventions),
    }


def _normalize_qos(entry: Any, index: int) -> dict[str, Any]:
    if not isinstance(entry, Mapping):
        raise ValueError(f'QoS profile {index} is {type(entry).__name__}, not a mapping')
    missing = [key for key in _QOS_KEYS if key not in entry]
    if missing:
        raise ValueError(f'QoS profile {index} lacks {missing}: build it with qos_profile_dict()')
    out: dict[str, Any] = {}
    for key in _QOS_KEYS:
        value = entry[key]
        if key in _QOS_POLICIES:
            names = _QOS_POLICIES[key]
            if isinstance(value, int) and not isinstance(value, bool):
                # metadata version <= 8 stored the rmw enum value
                if not 0 <= value < len(names):
                    raise ValueError(f'QoS profile {index}: {key} {value} is out of range')
                value = names[value]
            elif value not in names:
                raise ValueError(f'QoS profile {index}: {key} {value!r} is not one of '
                                 f'{list(names)}')
        elif key in _QOS_DURATIONS:
            if not (isinstance(value, Mapping) and {'sec', 'nsec'} <= value.keys()):
                raise ValueError(f'QoS profile {index}: {key} must be a mapping {{sec, nsec}}')
            value = {'sec': int(value['sec']), 'nsec': int(value['nsec'])}
        elif key == 'depth':
            value = int(value)
        else:
            value = bool(value)
        out[key] = value
    return out


def normalize_qos_profiles(profiles: str | Mapping | Sequence[Mapping] | None
                           ) -> list[dict[str, Any]]:
    """Turn offered QoS profiles in any rosbag2 spelling into a list of version-9 mappings.

    :param profiles: a YAML string (as in a channel's ``offered_qos_profiles``), one mapping, a
        sequence of mappings, or ``None``/``''`` for none. Integer policies (metadata version
        <= 8) are translated to their names.
    :returns: a new list of mappings with the keys of :func:`qos_profile_dict`.
    :raises ValueError: if the profiles are malformed.
    """
    if profiles is None:
        return []
    if isinstance(profiles, (str, bytes)):
        text = profiles.decode() if isinstance(profiles, bytes) else profiles
        try:
            profiles = yaml.safe_load(text) if text.strip() else []
        except yaml.YAMLError as exc:
            raise ValueError(f'offered_qos_profiles is not YAML: {exc}') from None
        if profiles is None:
            return []
    if isinstance(profiles, Mapping):
        profiles = [profiles]
    if not isinstance(profiles, Sequence):
        raise ValueError('offered_qos_profiles must be a YAML list of QoS mappings, got '
                         f'{type(profiles).__name__}')
    return [_normalize_qos(entry, i) for i, entry in enumerate(profiles)]
