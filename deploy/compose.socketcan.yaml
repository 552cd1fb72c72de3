# mecanumd driving real motors over SocketCAN, in a container.
#
#   ip link set can0 up type can bitrate 1000000         (on the host, once per boot)
#   echo 'a-long-random-token' > deploy/secrets/mecanumd_token
#   chown 10001 deploy/secrets/mecanumd_token; chmod 0400 deploy/secrets/mecanumd_token
#   MECANUMD_CONFIG=config/socketcan_XXX.json podman-compose -f deploy/compose.socketcan.yaml up --build
#
# The CAN interface lives in the host's network namespace, so the container
# shares it (network_mode: host): no port mapping, mecanumd listens on the
# host's ports 8080 and 8081 directly. The config (drive.kind "socketcan", one of
# the config/socketcan_*.json presets or your own, mounted) names the interface.
name: mecanumd-socketcan
services:
  mecanumd:
    build:
      context: ..
      dockerfile: Dockerfile
    image: localhost/mecanumd:latest
    network_mode: host
    # MECANUMD_CONFIG: a config/socketcan_*.json preset (ODrive CAN Simple or CiA 402), or your own mounted below.
    command: ["--config", "${MECANUMD_CONFIG:?set MECANUMD_CONFIG to a config/socketcan_*.json preset or your own config}"]
    # A config of your own instead of a preset:
    # volumes:
    #   - ./robot.json:/opt/mecanumd/config/robot.json:ro      (and MECANUMD_CONFIG=config/robot.json)
    environment:
      MECANUMD_TOKEN_FILE: /run/secrets/mecanumd_token
      MECANUMD_ALLOWED_HOSTS: ${MECANUMD_ALLOWED_HOSTS:-}
      MECANUMD_ALLOWED_ORIGINS: ${MECANUMD_ALLOWED_ORIGINS:-}
    secrets:
      - mecanumd_token
    # Real hardware wants real time: SCHED_FIFO and locked memory for the loop.
    cap_add:
      - SYS_NICE
      - IPC_LOCK
    # On a cgroup v1 host, SCHED_FIFO also needs a real-time CPU budget:
    # cpu_rt_period: 1000000
    # cpu_rt_runtime: 500000
    # cgroup_parent: /
    restart: on-failure
    # SIGTERM ramps the wheels to zero and stops the drives before exiting.
    stop_signal: SIGTERM
    stop_grace_period: 10s

secrets:
  mecanumd_token:
    file: ./secrets/mecanumd_token
