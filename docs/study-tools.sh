# Shared by the scripts that regenerate the docs' tables and figures (sourced,
# from the repository root): build one study tool, and Debian's matplotlib.

# Builds target $1 in $LBL_BUILD_DIR (default build/release, configured with the
# release preset) and sets $build to that folder.
build_study_tool() {
    build=${LBL_BUILD_DIR:-build/release}
    if [ "$build" = build/release ]; then
        cmake --preset release
        cmake --build --preset release --target "$1"
    else
        cmake --build "$build" --target "$1"
    fi
}

# Installs python3-matplotlib for the system python when it is missing.
need_matplotlib() {
    if /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then return; fi
    local sudo=()
    if [ "$(id -u)" -ne 0 ]; then sudo=(sudo); fi
    echo "$(basename "$0"): installing python3-matplotlib" >&2
    "${sudo[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends python3-matplotlib
}
