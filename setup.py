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

"""Build script for frogleg_ros (ament_python: colcon, pip and pip -e all use it)."""

from glob import glob
import os
import sys

from setuptools import find_packages
from setuptools import setup
from setuptools.dist import Distribution

PACKAGE = 'frogleg_ros'

# The executables `ros2 run frogleg_ros <exe>` finds. test/test_ros2run.py reads this literal.
EXECUTABLES = {
    'identify': 'frogleg_ros.tools.identify:main',
    'experiment': 'frogleg_ros.tools.experiment:main',
    'report': 'frogleg_ros.tools.report:main',
    'recover': 'frogleg_ros.tools.recover:main',
    'run_suite': 'frogleg_ros.tools.run_suite:main',
    'compensator': 'frogleg_ros.nodes.compensator:main',
    'trajectory_generator': 'frogleg_ros.nodes.trajectory_generator:main',
    'plant': 'frogleg_ros.nodes.plant.node:main',
    'model_estimator': 'frogleg_ros.nodes.model_estimator:main',
    'recorder': 'frogleg_ros.nodes.recorder:main',
    'replay': 'frogleg_ros.nodes.replay:main',
}


class DataFilesDistribution(Distribution):
    """A Distribution that lets `pip install -e .` install the data files too.

    setuptools' editable_wheel installs them only if the distribution has `has_data()`, which
    only the install command defines, so an editable install would leave out the package marker,
    package.xml, the config and the lib/ wrappers.
    """

    def has_data(self):
        return self.has_data_files()


def tree_data_files(source, destination):
    """Map every non-hidden file under `source` to the same relative place under `destination`."""
    entries = []
    for directory, subdirs, files in os.walk(source):
        # bags/run_*: the main job's output, not part of the package
        subdirs[:] = sorted(d for d in subdirs if not d.startswith(('.', 'run_')))
        files = sorted(os.path.join(directory, f) for f in files if not f.startswith('.'))
        if files:
            relative = os.path.relpath(directory, source)
            entries.append((os.path.normpath(os.path.join(destination, relative)), files))
    return entries


data_files = [
    ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
    ('share/' + PACKAGE, ['package.xml']),
    ('share/' + PACKAGE + '/config', sorted(glob('config/*.yaml'))),
] + tree_data_files('bags', 'share/' + PACKAGE + '/bags')

# `ros2 run` looks for <prefix>/lib/frogleg_ros/<exe>. colcon runs `setup.py install` or
# `setup.py develop`, and setup.cfg sends the console scripts there. pip builds a wheel, which can
# only put them in bin/, so the wheel also carries wrappers/<exe> into lib/frogleg_ros. They are
# left out of install/develop so they cannot overwrite colcon's console scripts.
if not {'install', 'develop'} & set(sys.argv[1:]):
    data_files.append(('lib/' + PACKAGE, ['wrappers/' + exe for exe in EXECUTABLES]))

setup(
    distclass=DataFilesDistribution,
    name=PACKAGE,
    version='0.6.0',
    packages=find_packages(include=[PACKAGE, PACKAGE + '.*']),
    package_data={PACKAGE: ['py.typed']},
    data_files=data_files,
    python_requires='>=3.10',
    install_requires=['numpy', 'scipy', 'matplotlib', 'pyyaml', 'ruckig', 'mcap'],
    extras_require={'test': ['pytest', 'flake8', 'flake8-import-order', 'rosbags', 'hypothesis'],
                    'mutation': ['mutmut>=3.2']},
    zip_safe=False,
    maintainer='The frogleg_ros Authors',
    maintainer_email='maintainers@users.noreply.froglegros.example',
    description='Pose-dependent vibration compensation (LTV FBS) for frog-legged wafer robots',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [f'{exe} = {target}' for exe, target in EXECUTABLES.items()],
    },
)
