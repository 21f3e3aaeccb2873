# mmr on a full ROS 2 Jazzy install (ros2 run / ros2 launch / ros2 bag work as usual).
# Build from the repository root:   docker build -f docker/Dockerfile -t mmr .
# This file cannot be built in the project's CI (no Docker engine there): see docker/README.md.
FROM ros:jazzy-ros-base

ENV DEBIAN_FRONTEND=noninteractive \
    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    PIP_DISABLE_PIP_VERSION_CHECK=1

RUN apt-get update \
 && apt-get install -y --no-install-recommends python3-pip \
 && rm -rf /var/lib/apt/lists/*

WORKDIR /mmr
# What the packages' package.xml files list, by rosdep (apt for ROS packages and Ubuntu's Python
# modules, pip for the -pip keys); ros2_ws/rosdep.yaml defines the keys rosdistro lacks.
COPY ros2_ws/rosdep.yaml ros2_ws/rosdep.yaml
COPY ros2_ws/src ros2_ws/src
RUN echo "yaml file:///mmr/ros2_ws/rosdep.yaml" > /etc/ros/rosdep/sources.list.d/10-mmr.list \
 && apt-get update && rosdep update --rosdistro jazzy \
 && PIP_BREAK_SYSTEM_PACKAGES=1 rosdep install --from-paths ros2_ws/src --ignore-src -y \
      --rosdistro jazzy \
 && rm -rf /var/lib/apt/lists/*
# Then the one list of pinned Python versions every machine runs (requirements/python.txt; e.g.
# dynamixel-sdk 3.7.31, as rosdep's pip installer takes no versions). numpy is not in it: ROS 2
# brings it, and the message modules are compiled against that numpy, so pip is held to it.
COPY requirements/python.txt requirements/python.txt
RUN python3 -c 'import numpy; print("numpy==" + numpy.__version__)' > /tmp/numpy-constraint.txt \
 && pip3 install --break-system-packages --ignore-installed \
      -c /tmp/numpy-constraint.txt -r requirements/python.txt

RUN . /opt/ros/jazzy/setup.sh \
 && cd ros2_ws && colcon build --event-handlers console_cohesion- summary+

COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["bash"]
