#!/usr/bin/env bash
# Screenshots of a recording opened every way the README offers, headless, to show that each
# opens the designed layout (3D mission left, plots right):
#   native.png      `rerun RRD` (the README's instruction), native viewer under Xvfb
#   web-viewer.png  `rerun RRD --web-viewer`, the page the CLI opens (via $BROWSER)
#   served.png      `rerun RRD --serve-web`, the page opened by its URL
#   live.png        a web viewer connected first, the recording streamed to it afterwards
#                   (`covert-twin simulate --spawn`): the case a default-only blueprint loses
# usage: docs/viewer/screenshots.sh SCENE PLAN RRD [OUT_DIR]   (default OUT_DIR: docs/viewer)
# Needs: the pinned rerun-sdk (pip), Debian's xvfb, mesa-vulkan-drivers and chromium, node
# with playwright-core (installed here into a temporary folder from the npm registry).
# Every server it starts runs in a session of its own and is stopped by its process group.
set -euo pipefail
cd "$(dirname "$0")/../.."
scene="${1:?SCENE}"; plan="${2:?PLAN}"; rrd="$(realpath "${3:?RRD}")"; out="$(mkdir -p "${4:-docs/viewer}" && realpath "${4:-docs/viewer}")"
bin="${CARGO_TARGET_DIR:-target}/release/covert-twin"
work="$(mktemp -d)"
groups=()
stop_all() { for g in "${groups[@]}"; do kill -- -"$g" 2>/dev/null || true; done; groups=(); }
trap stop_all EXIT
python3 -m rerun analytics disable >/dev/null
(cd "$work" && npm init -y >/dev/null && npm install --silent playwright-core@1.64.1)
cp docs/viewer/shot.mjs "$work/"
shot() { (cd "$work" && node shot.mjs "$1" "$2" "${3:-60}"); }
# A fresh viewer state for every path: no layout remembered from an earlier run.
fresh() { export XDG_DATA_HOME="$(mktemp -d)" XDG_CONFIG_HOME="$(mktemp -d)" XDG_CACHE_HOME="$(mktemp -d)" XDG_RUNTIME_DIR="$(mktemp -d)"; }

# 1. `rerun RRD`: the native viewer under Xvfb takes its own screenshot.
fresh
setsid Xvfb :91 -screen 0 1600x1000x24 >"$work/xvfb.log" 2>&1 & groups+=($!)
sleep 1
# (The viewer exits with a status of its own after the screenshot: the file is the check.)
rm -f "$out/native.png"
DISPLAY=:91 timeout 300 python3 -m rerun "$rrd" --window-size 1600x1000 --screenshot-to "$out/native.png" >"$work/native.log" 2>&1 || true
[[ -s "$out/native.png" ]] || { echo "the native viewer took no screenshot: $work/native.log" >&2; exit 1; }
stop_all

# 2. `rerun RRD --web-viewer`: $BROWSER receives the URL the CLI opens.
fresh
cat >"$work/browser.sh" <<HOOK
#!/usr/bin/env bash
cd "$work" && node shot.mjs "\$1" "$out/web-viewer.png" 60
touch "$work/web-viewer.done"
HOOK
chmod +x "$work/browser.sh"
BROWSER="$work/browser.sh" setsid python3 -m rerun "$rrd" --web-viewer --web-viewer-port 9191 --port 9871 >"$work/web-viewer.log" 2>&1 & groups+=($!)
for _ in $(seq 240); do [[ -e "$work/web-viewer.done" ]] && break; sleep 1; done
stop_all

# 3. `rerun RRD --serve-web`, opened by its URL.
fresh
setsid python3 -m rerun "$rrd" --serve-web --web-viewer-port 9192 --port 9872 >"$work/served.log" 2>&1 & groups+=($!)
sleep 3
shot "http://127.0.0.1:9192/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9872%2Fproxy" "$out/served.png" 60
stop_all

# 4. Live: the viewer is up and connected before any data arrives (`--spawn` streams to 9876).
fresh
setsid python3 -m rerun --serve-web --web-viewer-port 9193 --port 9876 >"$work/live.log" 2>&1 & groups+=($!)
sleep 3
shot "http://127.0.0.1:9193/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9876%2Fproxy" "$out/live.png" 90 &
browser=$!
sleep 40
"$bin" simulate "$scene" "$plan" --out "$work/report.json" --spawn >"$work/spawn.log" 2>&1
wait "$browser"
stop_all
for f in native web-viewer served live; do echo "$out/$f.png: $(stat -c %s "$out/$f.png") bytes"; done
