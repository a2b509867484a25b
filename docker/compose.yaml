# The print cell: all four nodes + the RSI simulator in one container (`uv_print cell`),
# and a ROS 2 shell in the same network namespace for `ros2 service call` / `topic echo`.
#   docker compose -f docker/compose.yaml up --build
#   docker compose -f docker/compose.yaml exec shell ros2 service call /plan_path uv_print_msgs/srv/PlanPath "{method: move}"
# Both share one network namespace (network_mode: service:cell): DDS peers must, or
# discovery breaks; LOCALHOST keeps every packet on that namespace's loopback.
services:
  cell:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: uv_print:cell
    environment:
      ROS_DOMAIN_ID: "0"
      ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
    command: ["uv_print", "cell"]
    stop_signal: SIGTERM
    stop_grace_period: 15s
  shell:
    image: uv_print:cell
    depends_on: [cell]
    network_mode: service:cell
    environment:
      ROS_DOMAIN_ID: "0"
      ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
    command: ["sleep", "infinity"]
