# Sourced by scripts/test.sh and scripts/lint.sh: makes .venv hold training/requirements.txt.
#
# The environment is built once per requirements file and Python version, in the user's
# cache, and `.venv` links to it: a fresh clone on a machine that has run the tests before
# (CI runs in one) starts in seconds instead of unpacking PyTorch again. A `.venv` folder of
# your own is used as it is. MOTION_LAB_VENV_CACHE=0 builds `.venv` in the clone instead.
PYTHON="${PYTHON:-python3}"
venv=.venv
if [ ! -d .venv ] || [ -L .venv ]; then
  if [ "${MOTION_LAB_VENV_CACHE:-1}" = "1" ]; then
    key=$( (cat training/requirements.txt; "$PYTHON" --version) | sha256sum | cut -c1-16)
    venv="${XDG_CACHE_HOME:-$HOME/.cache}/motion-lab/venv-$key"
    mkdir -p "$(dirname "$venv")"
    ln -sfn "$venv" .venv
  fi
fi
# A cached environment is named by its requirements; one in the clone is rebuilt when they change.
if [ ! -x "$venv/bin/python" ] || [ ! -f "$venv/.installed" ] || { [ "$venv" = .venv ] && [ training/requirements.txt -nt .venv/.installed ]; }; then
  echo "== setting up $venv from training/requirements.txt (first run takes a few minutes)"
  "$PYTHON" -m venv "$venv"
  "$venv/bin/pip" install --quiet --upgrade pip
  "$venv/bin/pip" install --quiet -r training/requirements.txt
  touch "$venv/.installed"
fi
# The lint and type-check tools (training/requirements-dev.txt) go into the same environment;
# the file's hash, kept beside them, says when they must be installed again.
dev_key=$(sha256sum training/requirements-dev.txt | cut -c1-16)
if [ "$(cat .venv/.installed-dev 2>/dev/null)" != "$dev_key" ]; then
  echo "== installing the lint tools from training/requirements-dev.txt"
  .venv/bin/pip install --quiet -r training/requirements-dev.txt
  echo "$dev_key" > .venv/.installed-dev
fi
# mypy's cache lives with the environment, so fresh clones on this machine start from it.
export MYPY_CACHE_DIR="${MYPY_CACHE_DIR:-$(cd .venv && pwd -P)/.mypy_cache}"
