#!/usr/bin/env bash
# Regenerates the one exact environment of pfslam from the ranges in pyproject.toml.
#   requirements.txt : every package pinned with ==, transitive ones too (uv pip compile, universal
#                      resolution for CPython 3.11 on x86_64 Linux, the machine CI runs on)
#   environment.yml  : the conda form of the same pins, generated from requirements.txt by
#                      environment/conda_env.py (tests/test_environment.py checks that they agree)
# Run it only when pyproject.toml's dependencies change:  bash environment/lock.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cd "$here/.."
uv pip compile pyproject.toml --extra book --extra dev \
    --python-version 3.11 --python-platform x86_64-manylinux_2_28 \
    --no-header --no-annotate -o environment/requirements.txt
python3 environment/conda_env.py > environment/environment.yml
