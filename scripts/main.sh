#!/usr/bin/env bash
# The main job: set up, build, and run the flexible-joint design (examples/flexible_joint.toml): the
# paper's design procedure, written to out/ (summary.json, report.md, CSV traces, solutions, PNG figures).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
empc="${EMPC_BUILD_DIR:-$root/build}/apps/empc/empc"
cd "$root"
"$empc" design examples/flexible_joint.toml -o out/
echo "report: $root/out/report.md"
