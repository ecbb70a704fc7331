#!/usr/bin/env bash
# Renders every scene of scenes.txt into this folder (about 2-5 minutes a scene on 2 cores).
# Needs Python 3 with `pip install mitsuba numpy scipy pillow`.
set -euo pipefail
cd "$(dirname "$0")"
grep -v '^#' scenes.txt | while read -r shape az el floor _split; do
  python3 render_reference.py "$shape" "$az" "$el" --floor "$floor" --out .
done
