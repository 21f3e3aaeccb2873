# mmr on a full ROS 2 Jazzy install (ros2 run / ros2 launch / ros2 bag work as usual).
# Build from the repository root:   docker build -f docker/Dockerfile -t mmr .
# This file cannot be built in the project's CI (no Docker engine there): see docker/README.md.
FROM ros:jazzy-ros-base

ENV DEBIAN_FRONTEND=noninteractive \
    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    PIP_DISABLE_PIP_VERSION_CHECK=1

RUN apt-get update \
 && apt-get install -y --no-install-recommends python3-pip ros-jazzy-rosbag2-storage-mcap \
 && rm -rf /var/lib/apt/lists/*

WORKDIR /mmr
# One list of Python dependencies for every machine (requirements/python.txt). numpy is not in
# it: ROS 2 brings it, and the message modules are compiled against that numpy, so pip is held
# to the system's version.
COPY requirements/python.txt requirements/python.txt
RUN python3 -c 'import numpy; print("numpy==" + numpy.__version__)' > /tmp/numpy-constraint.txt \
 && pip3 install --break-system-packages --ignore-installed \
      -c /tmp/numpy-constraint.txt -r requirements/python.txt

COPY ros2_ws/src ros2_ws/src
RUN . /opt/ros/jazzy/setup.sh \
 && cd ros2_ws && colcon build --event-handlers console_cohesion- summary+

COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["bash"]
