"""ament_python set-up of cw_ros: the Python package, its executables and its data files."""

from glob import glob

from setuptools import find_packages, setup

package_name = "cw_ros"

# Executables land in lib/cw_ros (setup.cfg), where `ros2 run cw_ros <exe>` looks.
NODES = [
    "wind_stats = cw_ros.nodes.wind_stats:main",
    "wind_warning = cw_ros.nodes.wind_warning:main",
    "bringup = cw_ros.nodes.bringup:main",
    "replay = cw_ros.nodes.replay:main",
    "record = cw_ros.nodes.record:main",
    "operator_page = cw_ros.nodes.operator_page:main",
    "foxglove_bridge = cw_ros.nodes.foxglove_bridge:main",
    "warning_forecast = cw_ros.nodes.warning_forecast:main",
    "surface_generator = cw_ros.nodes.surface_generator:main",
]

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(include=["cw_ros", "cw_ros.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("bin", ["bin/crosswind"]),  # on PATH after sourcing install/setup.bash
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/config/sites",
         glob("config/sites/*.yaml") + glob("config/sites/*.json")),
        ("share/" + package_name + "/config/vehicles", glob("config/vehicles/*.yaml")),
        ("share/" + package_name + "/config/surfaces", glob("config/surfaces/*.npz")),
        ("share/" + package_name + "/config/surfaces/quasi_static",
         glob("config/surfaces/quasi_static/*.npz")),
        ("share/" + package_name + "/msg_defs/cw_msgs/msg", glob("msg_defs/cw_msgs/msg/*.msg")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="cw_ros maintainers",
    maintainer_email="maintainers@cw-ros.org",
    description="Crosswind warnings for road and rail traffic from live anemometer data.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": NODES + ["crosswind = cw_ros.commands:main"],
    },
)
