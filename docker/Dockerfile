# cable_transport on the official ROS 2 Jazzy image, built with colcon exactly as on a
# real ROS install. Build from the repository root:
#   docker build -f docker/Dockerfile -t cable_transport:jazzy .
FROM ros:jazzy-ros-base-noble

SHELL ["/bin/bash", "-o", "pipefail", "-c"]

# Ubuntu/ROS packages: the Python stack the core and the tools use, from apt where it
# exists (numpy/scipy built against the system ABI that rclpy uses).
RUN apt-get update \
    && apt-get install -y --no-install-recommends \
        python3-pip \
        python3-numpy \
        python3-scipy \
        python3-numba \
        python3-yaml \
        python3-matplotlib \
        python3-pytest \
        python3-hypothesis \
        ros-jazzy-visualization-msgs \
        ros-jazzy-diagnostic-msgs \
    && rm -rf /var/lib/apt/lists/*

# Python packages that have no apt package, pinned (docker/requirements.txt). The
# constraint keeps pip from replacing the system numpy that rclpy was built against.
COPY docker/requirements.txt /tmp/requirements.txt
RUN python3 -c 'import numpy; print("numpy==" + numpy.__version__)' > /tmp/constraints.txt \
    && pip3 install --no-cache-dir --break-system-packages \
        -c /tmp/constraints.txt -r /tmp/requirements.txt \
    && rm /tmp/requirements.txt /tmp/constraints.txt

WORKDIR /ws
COPY cable_transport_msgs src/cable_transport_msgs
COPY cable_transport src/cable_transport
COPY cable_transport_ros src/cable_transport_ros
COPY sim_node src/sim_node
COPY controller_node src/controller_node
COPY teleop_node src/teleop_node
COPY cable_transport_tools src/cable_transport_tools
COPY ros_ws/config /ws/config

RUN source /opt/ros/jazzy/setup.bash \
    && colcon build --merge-install --event-handlers console_cohesion+ \
        --cmake-args -DBUILD_TESTING=OFF \
    && rm -rf build log

COPY docker/entrypoint.sh /entrypoint.sh
RUN chmod +x /entrypoint.sh

ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    CT_CONFIG_DIR=/ws/config
ENTRYPOINT ["/entrypoint.sh"]
CMD ["ros2", "run", "sim_node", "sim_node"]
