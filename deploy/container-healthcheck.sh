#!/bin/bash
# The image's HEALTHCHECK: GET /healthz on the HTTP port mecanumd (PID 1) was
# started with (the last --port flag, else 8080). bash's /dev/tcp, so the image
# needs no curl. A port set only in a config file is not seen: override the
# check then (--health-cmd), see docs/deploy.md.
port=8080
args=()
while IFS= read -r -d '' a; do args+=("$a"); done </proc/1/cmdline
for ((i = 0; i < ${#args[@]}; i++)); do
  case "${args[i]}" in
    --port) port=${args[i + 1]:-$port} ;;
    --port=*) port=${args[i]#--port=} ;;
  esac
done
exec 3<>"/dev/tcp/127.0.0.1/$port" || exit 1
printf 'GET /healthz HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n' >&3
IFS= read -r -t 3 status <&3 || exit 1
[[ "$status" == HTTP/1.?" 200"* ]]
