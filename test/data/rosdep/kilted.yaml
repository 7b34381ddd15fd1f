# The ros/rosdistro entries of the dependency keys of this repository, written by
# scripts/rosdep_snapshot.py; test/test_rosdep.py checks every key against them.
source: ros/rosdistro
commit: 8468e88ccd523427f9131e39d2af0938f1c298b2
date: '2026-08-22T10:22:07-07:00'
distribution: kilted
platforms:
  debian:
  - bookworm
  rhel:
  - '9'
  ubuntu:
  - noble
rules:
  mcap-ros2-support:
    file: rosdep/python.yaml
    rule:
      debian:
        pip:
          packages:
          - mcap-ros2-support
      fedora:
        pip:
          packages:
          - mcap-ros2-support
      gentoo:
        pip:
          packages:
          - mcap-ros2-support
      nixos:
        pip:
          packages:
          - mcap-ros2-support
      osx:
        pip:
          packages:
          - mcap-ros2-support
      ubuntu:
        pip:
          packages:
          - mcap-ros2-support
  python3-matplotlib:
    file: rosdep/python.yaml
    rule:
      alpine:
      - py3-matplotlib
      arch:
      - python-matplotlib
      debian:
      - python3-matplotlib
      fedora:
      - python3-matplotlib
      freebsd:
      - math/py-matplotlib
      gentoo:
      - dev-python/matplotlib
      nixos:
      - python3Packages.matplotlib
      openembedded:
      - python3-matplotlib@meta-python
      opensuse:
      - python3-matplotlib
      osx:
        pip:
          depends:
          - pkg-config
          - freetype
          - libpng12-dev
          packages:
          - matplotlib
      rhel:
        '*':
        - python%{python3_pkgversion}-matplotlib
        '7': null
      slackware:
      - python3-matplotlib
      ubuntu:
      - python3-matplotlib
  python3-numba:
    file: rosdep/python.yaml
    rule:
      debian:
      - python3-numba
      ubuntu:
      - python3-numba
  python3-numpy:
    file: rosdep/python.yaml
    rule:
      alpine:
      - py3-numpy
      arch:
      - python-numpy
      debian:
      - python3-numpy
      fedora:
      - python3-numpy
      freebsd:
      - math/py-numpy
      gentoo:
      - dev-python/numpy
      nixos:
      - python3Packages.numpy
      openembedded:
      - python3-numpy@openembedded-core
      opensuse:
      - python3-numpy
      rhel:
      - python%{python3_pkgversion}-numpy
      ubuntu:
      - python3-numpy
  python3-pytest:
    file: rosdep/python.yaml
    rule:
      alpine:
      - py3-pytest
      arch:
      - python-pytest
      debian:
      - python3-pytest
      fedora:
      - python3-pytest
      freebsd:
      - devel/py-pytest
      gentoo:
      - dev-python/pytest
      nixos:
      - python3Packages.pytest
      openembedded:
      - python3-pytest@openembedded-core
      opensuse:
      - python3-pytest
      osx:
        pip:
          packages:
          - pytest
      rhel:
      - python%{python3_pkgversion}-pytest
      ubuntu:
      - python3-pytest
  python3-rosbags-pip:
    file: rosdep/python.yaml
    rule:
      debian:
        pip:
          packages:
          - rosbags
      osx:
        pip:
          packages:
          - rosbags
      ubuntu:
        pip:
          packages:
          - rosbags
  python3-scipy:
    file: rosdep/python.yaml
    rule:
      arch:
      - python-scipy
      debian:
      - python3-scipy
      fedora:
      - python3-scipy
      freebsd:
      - py37-scipy
      gentoo:
      - sci-libs/scipy
      macports:
      - py37-scipy
      nixos:
      - python3Packages.scipy
      openembedded:
      - python3-scipy@meta-scipy
      opensuse:
      - python3-scipy
      osx:
        pip:
          depends:
          - gfortran
          packages:
          - scipy
      rhel:
      - python%{python3_pkgversion}-scipy
      ubuntu:
      - python3-scipy
  python3-setuptools:
    file: rosdep/python.yaml
    rule:
      alpine:
      - py3-setuptools
      arch:
      - python-setuptools
      debian:
      - python3-setuptools
      fedora:
      - python3-setuptools
      freebsd:
      - devel/py-setuptools
      gentoo:
      - dev-python/setuptools
      nixos:
      - python3Packages.setuptools
      openembedded:
      - python3-setuptools@openembedded-core
      opensuse:
      - python3-setuptools
      osx:
        pip:
          packages:
          - setuptools
      rhel:
      - python%{python3_pkgversion}-setuptools
      ubuntu:
      - python3-setuptools
  python3-yaml:
    file: rosdep/python.yaml
    rule:
      alpine:
      - py3-yaml
      arch:
      - python-yaml
      debian:
      - python3-yaml
      fedora:
      - python3-PyYAML
      freebsd:
      - devel/py-pyyaml
      gentoo:
      - dev-python/pyyaml
      nixos:
      - python3Packages.pyyaml
      openembedded:
      - python3-pyyaml@openembedded-core
      opensuse:
      - python3-PyYAML
      osx:
        pip:
          packages:
          - pyyaml
      rhel:
      - python%{python3_pkgversion}-yaml
      ubuntu:
      - python3-yaml
packages:
  action_msgs:
    repository: rcl_interfaces
    version: 2.3.2-1
  ament_cmake:
    repository: ament_cmake
    version: 2.7.5-1
  ament_copyright:
    repository: ament_lint
    version: 0.19.3-2
  ament_flake8:
    repository: ament_lint
    version: 0.19.3-2
  ament_index_python:
    repository: ament_index
    version: 1.11.4-1
  ament_lint_auto:
    repository: ament_lint
    version: 0.19.3-2
  ament_lint_common:
    repository: ament_lint
    version: 0.19.3-2
  ament_pep257:
    repository: ament_lint
    version: 0.19.3-2
  builtin_interfaces:
    repository: rcl_interfaces
    version: 2.3.2-1
  composition_interfaces:
    repository: rcl_interfaces
    version: 2.3.2-1
  diagnostic_msgs:
    repository: common_interfaces
    version: 5.5.3-1
  geometry_msgs:
    repository: common_interfaces
    version: 5.5.3-1
  launch:
    repository: launch
    version: 3.8.8-1
  launch_ros:
    repository: launch_ros
    version: 0.28.6-1
  launch_xml:
    repository: launch
    version: 3.8.8-1
  launch_yaml:
    repository: launch
    version: 3.8.8-1
  lifecycle_msgs:
    repository: rcl_interfaces
    version: 2.3.2-1
  rcl_interfaces:
    repository: rcl_interfaces
    version: 2.3.2-1
  rclpy:
    repository: rclpy
    version: 9.1.6-1
  robot_state_publisher:
    repository: robot_state_publisher
    version: 3.4.3-1
  ros2cli:
    repository: ros2cli
    version: 0.38.4-1
  ros2launch:
    repository: launch_ros
    version: 0.28.6-1
  rosgraph_msgs:
    repository: rcl_interfaces
    version: 2.3.2-1
  rosidl_default_generators:
    repository: rosidl_defaults
    version: 1.7.2-1
  rosidl_default_runtime:
    repository: rosidl_defaults
    version: 1.7.2-1
  rosidl_runtime_py:
    repository: rosidl_runtime_py
    version: 0.14.2-1
  sensor_msgs:
    repository: common_interfaces
    version: 5.5.3-1
  std_msgs:
    repository: common_interfaces
    version: 5.5.3-1
  std_srvs:
    repository: common_interfaces
    version: 5.5.3-1
  tf2_ros:
    repository: geometry2
    version: 0.41.9-1
  xacro:
    repository: xacro
    version: 2.1.1-1
missing:
- python3-dask
- python3-distributed
