# mecanumd on the simulated drive, in a container.
#
#   echo 'a-long-random-token' > deploy/secrets/mecanumd_token
#   chown 10001 deploy/secrets/mecanumd_token; chmod 0400 deploy/secrets/mecanumd_token
#   podman-compose -f deploy/compose.sim.yaml up --build     (or: docker compose -f ... up --build)
#
# Dashboard http://ROBOT:8080/, WebSocket ws://ROBOT:8081/api/v1/ws. The token
# is a mounted secret (MECANUMD_TOKEN_FILE); the image's user (uid 10001) must
# be able to read the file. docs/deploy.md explains every setting.
name: mecanumd-sim
services:
  mecanumd:
    build:
      context: ..
      dockerfile: Dockerfile
    image: localhost/mecanumd:latest
    # The image's entrypoint takes mecanumd's flags; it binds 0.0.0.0 itself.
    command: ["--config", "config/paper_mecanum.json"]
    ports:
      - "8080:8080"
      - "8081:8081"
    environment:
      MECANUMD_TOKEN_FILE: /run/secrets/mecanumd_token
      # Names and origins the browser uses to reach the robot (comma-separated),
      # e.g. MECANUMD_ALLOWED_HOSTS=robot.local, MECANUMD_ALLOWED_ORIGINS=http://robot.local:8080
      MECANUMD_ALLOWED_HOSTS: ${MECANUMD_ALLOWED_HOSTS:-}
      MECANUMD_ALLOWED_ORIGINS: ${MECANUMD_ALLOWED_ORIGINS:-}
    secrets:
      - mecanumd_token
    # Real time for the control loop (SCHED_FIFO, locked memory). Without them it
    # runs at normal priority and says so at start-up and in the state's "realtime".
    cap_add:
      - SYS_NICE
      - IPC_LOCK
    # On a cgroup v1 host, SCHED_FIFO also needs a real-time CPU budget:
    # cpu_rt_period: 1000000
    # cpu_rt_runtime: 500000
    # cgroup_parent: /          # podman: its default parent has no budget to give
    restart: unless-stopped
    stop_signal: SIGTERM
    stop_grace_period: 10s

secrets:
  mecanumd_token:
    file: ./secrets/mecanumd_token
