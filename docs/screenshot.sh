#!/usr/bin/env bash
# Makes docs/viewer.png headless: the pinned Rerun web viewer serves a recording on loopback
# and Debian's Chromium renders it with its software rasteriser.
#   needs: rerun-sdk at .ci/rerun-version (pip), chromium (apt); usage: docs/screenshot.sh [RRD]
set -euo pipefail
cd "$(dirname "$0")/.."
rrd="${1:-out/recording.rrd}"
rerun() { python3 -m rerun "$@"; }  # the pinned CLI, whatever the PATH holds
rerun analytics disable >/dev/null
# In a session of its own, so that the server and the binary the Python CLI starts are one
# process group, stopped by its id (never by a name pattern that could match other processes).
setsid python3 -m rerun --serve-web --web-viewer-port 9090 --port 9876 "$rrd" > /tmp/covert-twin-web.log 2>&1 &
server=$!
trap 'kill -- -"$server" 2>/dev/null || true' EXIT
sleep 5
# The viewer's wasm bundle takes a while to compile under the software rasteriser: try until
# the page shows more than the loading screen (a few kB of PNG).
for attempt in 1 2 3 4; do
chromium --headless=new --no-sandbox --disable-background-networking --disable-component-update \
  --disable-sync --no-first-run --disable-quic --user-data-dir="$(mktemp -d)" \
  --enable-unsafe-swiftshader --use-angle=swiftshader --window-size=1600,1000 \
  --virtual-time-budget=$((60000 * attempt)) --screenshot=docs/viewer.png \
  "http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9876%2Fproxy" 2>/dev/null
  [ "$(stat -c %s docs/viewer.png)" -gt 100000 ] && exit 0
done
echo "the viewer did not render in time" >&2
exit 1
