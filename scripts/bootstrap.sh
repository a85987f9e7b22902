#!/usr/bin/env bash
# Create .venv (Python 3.11) and install the package with the PyPI ROS 2 Jazzy wheels and dev tools, plus the
# extras named as arguments (`scripts/bootstrap.sh plants`: RotorPy and MuJoCo, which `make test` installs
# for the suite's cross-checks; the main job, `make tune`, does not need them).
# Idempotent: skips pip when setup.py and requirements.txt (its install_requires) are unchanged since the last
# successful install of these extras.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv="$root/.venv"
python=${PYTHON:-python3.11}
if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv"
fi
stamp="$venv/.dronetune-installed"
want=$(cat "$root/setup.py" "$root/requirements.txt" | sha256sum | cut -d' ' -f1)
extras="ros dev $*"
installed=0
if [ -f "$stamp" ] && [ "$(head -n1 "$stamp")" = "$want" ]; then
    have=$(sed -n 2p "$stamp")
    installed=1
    for extra in $extras; do
        case " $have " in *" $extra "*) ;; *) installed=0 ;; esac
    done
    extras="$have $extras"   # keep what is installed, add what is asked
fi
if [ "$installed" = 0 ]; then
    extras=$(echo $extras | tr ' ' '\n' | sort -u | tr '\n' ' ' | sed 's/ $//')
    "$venv/bin/python" -m pip install --quiet --upgrade pip setuptools wheel
    "$venv/bin/python" -m pip install --quiet -e "$root[$(echo "$extras" | tr ' ' ',')]"
    printf '%s\n%s\n' "$want" "$extras" > "$stamp"
fi
# Compile the kernels into numba's cache now (about a second once cached): a node's first start would
# otherwise compile for longer than the optimiser waits for it (dronetune_ros/model/warm.py).
"$venv/bin/python" -m dronetune_ros.model.warm
