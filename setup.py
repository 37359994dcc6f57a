from glob import glob

from setuptools import find_packages, setup

package_name = 'parafoil_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'bench']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.xml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='parafoil_sim developers',
    maintainer_email='parafoil-sim@example.com',
    description='Simulation of the opening of a ram-air parafoil, real time and offline.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'opening_node = parafoil_sim.node.opening_node:main',
            'deploy = parafoil_sim.node.deploy_client:main',
            'recorder = parafoil_sim.recorder.recorder_node:main',
            'simulate_opening = parafoil_sim.offline.simulate_opening:main',
            'sobol_study = parafoil_sim.study.sobol_study:main',
            'design_loads = parafoil_sim.loads.design_loads:main',
            'calibrate_opening = parafoil_sim.calibration.calibrate_opening:main',
            'calibrate_descent = parafoil_sim.calibration.calibrate_descent:main',
            'live_view = parafoil_sim.live.live_view:main',
            'deploy_envelope = parafoil_sim.envelope.deploy_envelope:main',
            'homing_guidance = parafoil_sim.node.homing_guidance:main',
            'landing_dispersion = parafoil_sim.dispersion.landing_dispersion:main',
        ],
    },
)
