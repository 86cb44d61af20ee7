# The graph split as on real vehicles: a ground station (sim_node, the centralized
# controllers, teleop, the recorder: one network namespace, like one machine) and one
# service per vehicle running its uav_controller, each with its own address on the
# `radio` network (a Docker bridge standing for the link between them). DDS runs on UDPv4
# only (containers do not share /dev/shm), discovery by multicast on `radio` by default.
#   docker compose -f docker/compose.yaml build
#   docker compose -f docker/compose.yaml up
# Static peers with multicast off (what `make multihost` tests with network namespaces):
#   CT_FASTDDS_PROFILE=/ws/static_peers.xml docker compose -f docker/compose.yaml up
# Every service lists its peers in ROS_STATIC_PEERS in both modes; the FastDDS profile
# (FASTRTPS_DEFAULT_PROFILES_FILE, both inlined below) decides whether multicast locators
# exist, and raises the unicast peer range to the ground station's 8 participants.
# Both carry the graph's participant announcements (cable_transport_tools/dds_profile.py:
# a restarted node is heard within 0.5 s instead of up to 3 s).
# Parameter files: /ws/config (ros_ws/config in the repository). README "Multi-host
# deployment". UNTESTED: there is no Docker where this file was written; `make test` lints
# docker/Dockerfile only.

x-dds: &dds
  ROS_DOMAIN_ID: "${ROS_DOMAIN_ID:-0}"
  # never LOCALHOST here: the rmw would then use shared memory + UDP and stop at the host
  ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET
  FASTDDS_BUILTIN_TRANSPORTS: UDPv4
  FASTRTPS_DEFAULT_PROFILES_FILE: "${CT_FASTDDS_PROFILE:-/ws/udp_multicast.xml}"

x-ground: &ground
  image: cable_transport:jazzy
  network_mode: "service:sim_node"   # the ground station is one host
  depends_on: [sim_node]
  configs: &profiles
    - source: udp_multicast
      target: /ws/udp_multicast.xml
    - source: static_peers
      target: /ws/static_peers.xml
  environment:
    <<: *dds
    ROS_STATIC_PEERS: "172.28.0.2;172.28.0.10;172.28.0.11;172.28.0.12;172.28.0.13;172.28.0.14;172.28.0.15;172.28.0.16;172.28.0.17"

x-vehicle: &vehicle
  image: cable_transport:jazzy
  configs: *profiles
  environment:
    <<: *dds
    ROS_STATIC_PEERS: "172.28.0.2"

networks:
  radio:
    driver: bridge
    ipam:
      config:
        - subnet: 172.28.0.0/24

configs:
  udp_multicast:   # UDPv4 only, default discovery (multicast), larger unicast peer range
    content: |
      <?xml version="1.0" encoding="UTF-8"?>
      <profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
        <transport_descriptors>
          <transport_descriptor>
            <transport_id>ct_udp</transport_id>
            <type>UDPv4</type>
            <maxInitialPeersRange>32</maxInitialPeersRange>
          </transport_descriptor>
        </transport_descriptors>
        <participant profile_name="ct_udp_multicast" is_default_profile="true">
          <rtps>
            <builtin>
              <discovery_config>
                <initialAnnouncements><count>10</count><period><sec>0</sec><nanosec>50000000</nanosec></period></initialAnnouncements>
                <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
              </discovery_config>
            </builtin>
            <userTransports>
              <transport_id>ct_udp</transport_id>
            </userTransports>
            <useBuiltinTransports>false</useBuiltinTransports>
          </rtps>
        </participant>
      </profiles>
  static_peers:    # the same without multicast locators: only ROS_STATIC_PEERS discover
    content: |
      <?xml version="1.0" encoding="UTF-8"?>
      <profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
        <transport_descriptors>
          <transport_descriptor>
            <transport_id>ct_udp</transport_id>
            <type>UDPv4</type>
            <maxInitialPeersRange>32</maxInitialPeersRange>
          </transport_descriptor>
        </transport_descriptors>
        <participant profile_name="ct_static_peers" is_default_profile="true">
          <rtps>
            <builtin>
              <discovery_config>
                <initialAnnouncements><count>10</count><period><sec>0</sec><nanosec>50000000</nanosec></period></initialAnnouncements>
                <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
              </discovery_config>
              <metatrafficUnicastLocatorList>
                <locator><udpv4/></locator>
              </metatrafficUnicastLocatorList>
            </builtin>
            <userTransports>
              <transport_id>ct_udp</transport_id>
            </userTransports>
            <useBuiltinTransports>false</useBuiltinTransports>
          </rtps>
        </participant>
      </profiles>

services:
  # ------------------------------------------------------------ ground station (172.28.0.2)
  sim_node:
    image: cable_transport:jazzy
    build:
      context: ..
      dockerfile: docker/Dockerfile
    hostname: ground-station
    networks:
      radio:
        ipv4_address: 172.28.0.2
    configs: *profiles
    environment:
      <<: *dds
      ROS_STATIC_PEERS: "172.28.0.2;172.28.0.10;172.28.0.11;172.28.0.12;172.28.0.13;172.28.0.14;172.28.0.15;172.28.0.16;172.28.0.17"
    command: ["ros2", "run", "sim_node", "sim_node",
              "--ros-args", "--params-file", "/ws/config/sim.yaml"]

  task_space_controller:
    <<: *ground
    command: ["ros2", "run", "controller_node", "task_space_controller",
              "--ros-args", "--params-file", "/ws/config/controllers.yaml"]

  tension_distributor:
    <<: *ground
    command: ["ros2", "run", "controller_node", "tension_distributor",
              "--ros-args", "--params-file", "/ws/config/controllers.yaml"]

  anchor_reference:
    <<: *ground
    command: ["ros2", "run", "controller_node", "anchor_reference",
              "--ros-args", "--params-file", "/ws/config/controllers.yaml"]

  teleop_node:
    <<: *ground
    command: ["ros2", "run", "teleop_node", "teleop_node",
              "--ros-args", "--params-file", "/ws/config/teleop.yaml", "-p", "use_sim_time:=true"]

  joy_player:
    <<: *ground
    command: ["ros2", "run", "teleop_node", "joy_player",
              "--ros-args", "-p", "use_sim_time:=true",
              "-p", "script:=/ws/config/pilot_session.yaml"]

  ct_record:
    <<: *ground
    volumes:
      - ../runs:/ws/runs
    command: ["ros2", "run", "cable_transport_tools", "ct_record"]

  # ------------------------------------------------------------ vehicles (172.28.0.10 + i)
  uav_controller_0:
    <<: *vehicle
    hostname: uav0
    networks:
      radio:
        ipv4_address: 172.28.0.10
    command: ["ros2", "run", "controller_node", "uav_controller", "--ros-args",
              "--params-file", "/ws/config/controllers.yaml", "-r", "__ns:=/uav0", "-p", "uav_id:=0"]

  uav_controller_1:
    <<: *vehicle
    hostname: uav1
    networks:
      radio:
        ipv4_address: 172.28.0.11
    command: ["ros2", "run", "controller_node", "uav_controller", "--ros-args",
              "--params-file", "/ws/config/controllers.yaml", "-r", "__ns:=/uav1", "-p", "uav_id:=1"]

  uav_controller_2:
    <<: *vehicle
    hostname: uav2
    networks:
      radio:
        ipv4_address: 172.28.0.12
    command: ["ros2", "run", "controller_node", "uav_controller", "--ros-args",
              "--params-file", "/ws/config/controllers.yaml", "-r", "__ns:=/uav2", "-p", "uav_id:=2"]

  uav_controller_3:
    <<: *vehicle
    hostname: uav3
    networks:
      radio:
        ipv4_address: 172.28.0.13
    command: ["ros2", "run", "controller_node", "uav_controller", "--ros-args",
              "--params-file", "/ws/config/controllers.yaml", "-r", "__ns:=/uav3", "-p", "uav_id:=3"]

  uav_controller_4:
    <<: *vehicle
    hostname: uav4
    networks:
      radio:
        ipv4_address: 172.28.0.14
    command: ["ros2", "run", "controller_node", "uav_controller", "--ros-args",
              "--params-file", "/ws/config/controllers.yaml", "-r", "__ns:=/uav4", "-p", "uav_id:=4"]

  uav_controller_5:
    <<: *vehicle
    hostname: uav5
    networks:
      radio:
        ipv4_address: 172.28.0.15
    command: ["ros2", "run", "controller_node", "uav_controller", "--ros-args",
              "--params-file", "/ws/config/controllers.yaml", "-r", "__ns:=/uav5", "-p", "uav_id:=5"]

  uav_controller_6:
    <<: *vehicle
    hostname: uav6
    networks:
      radio:
        ipv4_address: 172.28.0.16
    command: ["ros2", "run", "controller_node", "uav_controller", "--ros-args",
              "--params-file", "/ws/config/controllers.yaml", "-r", "__ns:=/uav6", "-p", "uav_id:=6"]

  uav_controller_7:
    <<: *vehicle
    hostname: uav7
    networks:
      radio:
        ipv4_address: 172.28.0.17
    command: ["ros2", "run", "controller_node", "uav_controller", "--ros-args",
              "--params-file", "/ws/config/controllers.yaml", "-r", "__ns:=/uav7", "-p", "uav_id:=7"]
