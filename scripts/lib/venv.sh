# Sourced by scripts: pinned_venv NAME PIN... creates (once, again when the pins change) the
# virtual environment NAME in the crowdtrack cache ($CROWDTRACK_CACHE, else
# $XDG_CACHE_HOME/crowdtrack, else ~/.cache/crowdtrack), outside the repository, with exactly
# these pins installed, and prints its python.
pinned_venv() {
    local name="$1"; shift
    local cache="${CROWDTRACK_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/crowdtrack}"
    local venv="$cache/$name" stamp="$cache/$name/.pins"
    if [[ ! -x "$venv/bin/python" || "$(cat "$stamp" 2>/dev/null)" != "$*" ]]; then
        rm -rf "$venv"
        python3 -m venv "$venv"
        "$venv/bin/pip" install --quiet --disable-pip-version-check "$@" >&2
        echo "$*" > "$stamp"
    fi
    echo "$venv/bin/python"
}
