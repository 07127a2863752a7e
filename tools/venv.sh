#!/usr/bin/env bash
# Ensure the project virtual environment .venv exists and is up to date.
#
#   tools/venv.sh            create .venv if missing, (re)install when pyproject.toml changed
#   PYTHON=/path/to/python3.12 tools/venv.sh   use this interpreter to create .venv
#   EXTRAS=wheel,render,test,dev tools/venv.sh  install other extras (default: wheel,render,test,docs:
#                                               the docs build is one of the tests)
#
# The interpreter is searched for in this order, and each candidate is *run* to check that it
# works and is Python >= 3.12 (a pyenv shim can exist on PATH and still refuse to run):
#   $PYTHON, python3.13, python3.12, python3, python,
#   ${PYENV_ROOT:-$HOME/.pyenv}/versions/*/bin/python3.1[2-9]
#
# The install is redone only when pyproject.toml is newer than the stamp file in .venv, or when
# the requested extras changed, so calling this before every `make test` is cheap.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

VENV="${VENV:-.venv}"
EXTRAS="${EXTRAS:-wheel,render,test,docs}"
STAMP="$VENV/.clce-fem-installed"

log() { printf '[venv] %s\n' "$*" >&2; }

# Print the interpreter path if "$1" runs and is Python >= 3.12 and can create venvs.
usable() {
    local c="$1"
    "$c" -c 'import sys; sys.exit(sys.version_info < (3, 12))' >/dev/null 2>&1 || return 1
    # Debian/Ubuntu split venv/ensurepip into python3.X-venv; without it `-m venv` fails.
    "$c" -c 'import venv, ensurepip' >/dev/null 2>&1 || {
        log "skipping $c: it is Python >= 3.12 but lacks the venv/ensurepip modules"
        return 1
    }
    return 0
}

find_python() {
    local c
    if [[ -n "${PYTHON:-}" ]]; then
        if usable "$PYTHON"; then
            printf '%s\n' "$PYTHON"
            return 0
        fi
        return 1
    fi
    for c in python3.13 python3.12 python3 python; do
        if command -v "$c" >/dev/null 2>&1 && usable "$c"; then
            command -v "$c"
            return 0
        fi
    done
    local pyenv_root="${PYENV_ROOT:-$HOME/.pyenv}"
    shopt -s nullglob
    for c in "$pyenv_root"/versions/*/bin/python3.1[2-9]; do
        if usable "$c"; then
            printf '%s\n' "$c"
            return 0
        fi
    done
    return 1
}

venv_ok() {
    [[ -x "$VENV/bin/python" ]] \
        && "$VENV/bin/python" -c 'import sys; sys.exit(sys.version_info < (3, 12))' >/dev/null 2>&1
}

if ! venv_ok; then
    if [[ -e "$VENV" ]]; then
        log "$VENV exists but its python does not run (or is < 3.12); recreating it"
        rm -rf "$VENV"
    fi
    if ! PY="$(find_python)"; then
        if [[ -n "${PYTHON:-}" ]]; then
            echo "error: PYTHON=$PYTHON does not run as a Python >= 3.12 with the venv module." >&2
        else
            cat >&2 <<'EOF'
error: no usable Python >= 3.12 found.
  Tried python3.13, python3.12, python3, python on PATH and pyenv's versions/*/bin/python3.1[2-9]
  (each one was run; a pyenv shim that refuses to run does not count).
EOF
        fi
        cat >&2 <<'EOF'
  Install Python >= 3.12 with venv support, for example:
    Debian/Ubuntu:  apt install python3.12 python3.12-venv   (or python3.13 python3.13-venv)
    pyenv:          pyenv install 3.12
  or point to an existing interpreter:
    PYTHON=/path/to/python3.12 make test
EOF
        exit 1
    fi
    log "creating $VENV with $PY ($("$PY" -c 'import sys; print(sys.version.split()[0])'))"
    "$PY" -m venv "$VENV"
    rm -f "$STAMP"
fi

# Extras recorded in the stamp by earlier installs; a new install keeps them (so `make lint`,
# which adds "dev", does not make the next `make test` reinstall).
installed=""
[[ -f "$STAMP" ]] && installed="$(cat "$STAMP")"
need_install=0
if [[ ! -f "$STAMP" || pyproject.toml -nt "$STAMP" ]]; then
    need_install=1
fi
IFS=',' read -r -a wanted <<<"$EXTRAS"
for e in "${wanted[@]}"; do
    [[ ",$installed," == *",$e,"* ]] || need_install=1
done

if ((need_install)); then
    all="$(printf '%s\n' "${wanted[@]}" ${installed//,/ } | sed '/^$/d' | sort -u | paste -sd, -)"
    log "installing clce-fem with extras [$all] into $VENV (the first time takes a few minutes)"
    "$VENV/bin/python" -m pip install --upgrade pip >&2
    "$VENV/bin/python" -m pip install -e ".[$all]" >&2
    printf '%s\n' "$all" >"$STAMP"
    log "done"
fi
