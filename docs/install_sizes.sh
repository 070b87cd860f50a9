#!/usr/bin/env bash
# The install footprint of the wheel and of each extra: a fresh venv per line, the wheel installed with the
# extra, then the packages pip lists and the size of site-packages. Prints a Markdown table (docs/getting-started.md).
#   bash docs/install_sizes.sh dist/deepsea_gym-*.whl [extra ...]    (default extras: views ray sb3)
set -euo pipefail
wheel="$(realpath "$1")"; shift
if [ $# -gt 0 ]; then extras=("$@"); else extras=(views ray sb3); fi
root="$(mktemp -d)"
trap 'rm -rf "$root"' EXIT
echo "| install | packages | site-packages [MB] | gymnasium |"
echo "|---|---|---|---|"
for extra in "" "${extras[@]}"; do
    venv="$root/venv${extra:+_$extra}"
    python3 -m venv "$venv"
    "$venv/bin/python" -m pip install -q --upgrade pip >/dev/null
    "$venv/bin/python" -m pip install -q "${wheel}${extra:+[$extra]}" >/dev/null
    site="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
    count="$("$venv/bin/python" -m pip list --format=freeze --exclude pip | wc -l)"
    size="$(du -sm "$site" | cut -f1)"
    gym="$("$venv/bin/python" -c 'import importlib.metadata as m; print(m.version("gymnasium"))')"
    echo "| \`deepsea-gym${extra:+[$extra]}\` | $count | $size | $gym |"
    rm -rf "$venv"
done
