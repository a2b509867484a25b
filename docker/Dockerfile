# uv_print print cell: build the workspace, run on ROS 2 Jazzy with rmw_cyclonedds.
#   docker build -f docker/Dockerfile -t uv_print:cell .
# Stage 1: the Rust workspace (the nodes and the uv_print CLI; libtorch from PyPI as in
# scripts/setup.sh, for the crates that link it).
FROM rust:1.85-bookworm AS build
RUN apt-get update && apt-get install -y --no-install-recommends python3 python3-pip && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN bash scripts/setup.sh \
 && cargo build --release --locked -p cnc_importer -p planner -p evaluator -p kuka_bridge -p uv_print_cli

# Stage 2: uv_print_msgs as a ROS 2 interface package (colcon), so `ros2 service call`
# and `ros2 topic echo` know the types.
FROM ros:jazzy-ros-base AS msgs
RUN apt-get update && apt-get install -y --no-install-recommends ros-jazzy-rmw-cyclonedds-cpp \
    ros-jazzy-nav-msgs ros-jazzy-trajectory-msgs && rm -rf /var/lib/apt/lists/*
WORKDIR /ws/src
COPY msgs/uv_print_msgs uv_print_msgs
WORKDIR /ws
RUN . /opt/ros/jazzy/setup.sh && colcon build --packages-select uv_print_msgs --install-base /opt/uv_print_msgs

# Stage 3: runtime.
FROM ros:jazzy-ros-base
RUN apt-get update && apt-get install -y --no-install-recommends ros-jazzy-rmw-cyclonedds-cpp \
    ros-jazzy-nav-msgs ros-jazzy-trajectory-msgs && rm -rf /var/lib/apt/lists/*
COPY --from=msgs /opt/uv_print_msgs /opt/uv_print_msgs
COPY --from=build /src/target/release/cnc_importer /src/target/release/planner \
     /src/target/release/evaluator /src/target/release/kuka_bridge /src/target/release/uv_print /opt/uv_print/bin/
# libtorch (the planner and uv_print link it; their rpath names this build-stage path)
COPY --from=build /src/.deps/libtorch /src/.deps/libtorch
COPY params /opt/uv_print/params
COPY policies /opt/uv_print/policies
COPY urdf /opt/uv_print/urdf
COPY launch /opt/uv_print/launch
COPY crates/uv_rsi/config /opt/uv_print/crates/uv_rsi/config
COPY crates/uv_toolpath/tests/fixtures/windshield /opt/uv_print/crates/uv_toolpath/tests/fixtures/windshield
COPY docker/entrypoint.sh /entrypoint.sh
ENV UV_PRINT_ROOT=/opt/uv_print \
    UV_PRINT_ROBOT_PARAMS=/opt/uv_print/params/robot.yaml \
    RMW_IMPLEMENTATION=rmw_cyclonedds_cpp \
    PATH=/opt/uv_print/bin:$PATH
WORKDIR /opt/uv_print
ENTRYPOINT ["/entrypoint.sh"]
CMD ["uv_print", "cell"]
