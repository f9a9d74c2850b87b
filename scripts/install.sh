#!/usr/bin/env bash
# Set up (or reuse) the project's virtual environment: torch, the project with its dev
# extras, and imitation the only way it installs beside Gymnasium 1.x.
#
#   scripts/install.sh [VENV]        (default VENV: .venv)
#
# Idempotent: a second run with an unchanged pyproject.toml does nothing. Environment:
#   PYTHON  the interpreter that creates the venv (default: python3, must be >= 3.10)
#   TORCH   a pip requirement for torch that overrides the choice below
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${1:-.venv}
python=${PYTHON:-python3}
stamp="$venv/.tcl-installed"

# The stamp holds the hash of what was installed from; an edit of pyproject.toml or of this
# script installs again.
want=$(cat pyproject.toml "$0" | sha256sum | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  echo "install: $venv is up to date"
  exit 0
fi

"$python" -c 'import sys; sys.exit(sys.version_info < (3, 10))' || {
  echo "error: $python is Python $("$python" -c 'import platform; print(platform.python_version())'); tcl needs 3.10 or newer (set PYTHON=...)" >&2
  exit 2
}
[ -x "$venv/bin/python" ] || "$python" -m venv "$venv"
pip=("$venv/bin/python" -m pip --quiet)
"${pip[@]}" install --upgrade pip

# torch first: from PyPI, torch on Linux is a CUDA build of several GB, which a machine
# without a GPU does not need. Once a build is installed, the project's `torch>=2.8` range
# takes nothing more.
if ! "$venv/bin/python" -c 'import torch' 2>/dev/null; then
  if [ -n "${TORCH:-}" ]; then
    "${pip[@]}" install "$TORCH"
  elif command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi -L >/dev/null 2>&1; then
    echo "install: a GPU is present; installing torch's default (CUDA) build"
    "${pip[@]}" install "torch>=2.8"
  elif "$venv/bin/python" -c 'import urllib.request as u; u.urlopen("https://download.pytorch.org/whl/cpu/", timeout=5)' 2>/dev/null; then
    echo "install: no GPU; installing torch's CPU build from download.pytorch.org"
    "${pip[@]}" install "torch>=2.8" --index-url https://download.pytorch.org/whl/cpu
  else
    # Machines that cannot reach PyTorch's index but hold a CPU build of 2.13.0 locally
    # (a pip find-links folder) take that one.
    echo "install: no GPU and no access to download.pytorch.org; installing torch==2.13.0"
    "${pip[@]}" install torch==2.13.0
  fi
fi

"${pip[@]}" install -e ".[dev]"
# imitation 1.0.1 pins gymnasium 0.29 and SB3 2.2: without --no-deps a resolver falls back
# to a 2023 stack. Its data types work on gymnasium 1.x (docs/install.md).
"${pip[@]}" install --no-deps imitation==1.0.1
"$venv/bin/python" -c 'import torch, tcl_gym, tcl_sb3, imitation; print("install: torch", torch.__version__, "cuda" if torch.cuda.is_available() else "cpu")'
echo "$want" > "$stamp"
