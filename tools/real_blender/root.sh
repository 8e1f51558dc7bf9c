#!/usr/bin/env bash
# A Debian root holding Debian's Blender, an X server and the tools of the GUI session, built with
# debootstrap and cached outside the checkout.  Needs root.  SUITE is one of
#
#   trixie   Debian 13, Blender 4.3.2
#   sid      Debian unstable, Blender 5.2.x (the newest LTS when written; it moves with sid)
#
#   tools/real_blender/root.sh ensure SUITE        build SUITE's root unless a finished one is cached
#   tools/real_blender/root.sh run SUITE CMD ARG…  run CMD in it, with the checkout at its own path
#
# REAL_BLENDER_CACHE (default /var/cache/keyrig/real-blender) holds the roots, DEBIAN_MIRROR
# (default http://deb.debian.org/debian) is where they come from, and PYTHON (default python3)
# is a Python with pip, which fetches pytest (and pip-SUITE.txt, if there is one) for Blender's
# Python.  A root's folder is named after its suite and a hash of packages.txt, the pip pins and
# the build steps below, so changing any of them builds a new root of that suite.  It is built
# under a temporary name, its stamp written last, and renamed once complete.
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
CHECKOUT=$(cd "$HERE/../.." && pwd)
CACHE=${REAL_BLENDER_CACHE:-/var/cache/keyrig/real-blender}
MIRROR=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
PYTHON=${PYTHON:-python3}
STAMP=.keyrig-root-complete
# The bpy tiers' pytest, so both tiers run the same test runner.
PYTEST_PIN=$(grep -E '^pytest==' "$CHECKOUT/requirements/dev.txt")

usage() {
  echo "usage: $0 ensure trixie|sid | run trixie|sid CMD [ARG...]" >&2
  exit 2
}

[ "$(id -u)" = 0 ] || { echo "real-blender: $0 needs root (debootstrap, chroot, mounts)" >&2; exit 1; }

COMMAND=${1:-} SUITE=
[ "$COMMAND" = __inside ] || { SUITE=${2:-}; shift 2 || usage; }
# APT_CONF goes into the root's apt.conf.d before its first apt-get.
case "$COMMAND:$SUITE" in
  __inside:) ;;
  *:trixie) DEBIAN="Debian 13 (trixie)" APT_CONF= ;;
  # The mirror's copy of sid's Release is older than its Valid-Until date, which apt refuses
  # (debootstrap does not check it).
  *:sid) DEBIAN="Debian unstable (sid)" APT_CONF='Acquire::Check-Valid-Until "false";' ;;
  *) usage ;;
esac

setup_failed() {
  echo "real-blender: FAILED, the $DEBIAN root with Blender could not be set up: $*; its tier did not run" >&2
  exit 1
}

packages() {
  grep -v -e '^#' -e '^$' "$HERE/packages.txt"
}

# What pip installs for Blender's Python: the bpy tiers' pytest, and the suite's own pins.
pip_requirements() {
  echo "$PYTEST_PIN"
  [ ! -f "$HERE/pip-$SUITE.txt" ] || grep -v -e '^#' -e '^$' "$HERE/pip-$SUITE.txt"
}

# The version of the root's blender package, from its dpkg database.
blender_version() {
  sed -n '/^Package: blender$/,/^$/s/^Version: //p' "$1/var/lib/dpkg/status"
}

host_tools() {
  command -v debootstrap >/dev/null && return
  { apt-get install -y -q debootstrap || { apt-get update -q && apt-get install -y -q debootstrap; }; } ||
    setup_failed "apt-get could not install debootstrap on this host (is its Debian mirror reachable?)"
}

build_root() {
  local build=$1 status=0
  wget -q --tries=3 --timeout=30 -O /dev/null "$MIRROR/dists/$SUITE/Release" ||
    setup_failed "the Debian mirror $MIRROR is unreachable (outside the project)"
  # In a mount namespace of its own: debootstrap mounts proc and sys in the target, and a killed
  # run must not leave them mounted.
  unshare --mount --propagation private debootstrap --variant=minbase "$SUITE" "$build" "$MIRROR" || status=$?
  [ "$status" = 0 ] || setup_failed "debootstrap $SUITE from $MIRROR exited with $status (see above)"
  [ -z "$APT_CONF" ] || echo "$APT_CONF" >"$build/etc/apt/apt.conf.d/99keyrig"
  enter "$build" apt-get -q -o Acquire::Retries=3 update &&
    enter "$build" env DEBIAN_FRONTEND=noninteractive \
      apt-get install -y -q -o Acquire::Retries=3 --no-install-recommends $(packages) &&
    enter "$build" apt-get clean || status=$?
  [ "$status" = 0 ] || setup_failed "apt-get in the root exited with $status (see above)"
  # A full system has this link; without it Blender warns that it cannot list the mounted file systems.
  ln -s ../proc/self/mounts "$build/etc/mtab"
  local python_version
  python_version=$(enter "$build" python3 -c 'import sys; print("%d.%d" % sys.version_info[:2])')
  # Where the root's Python finds it, as Blender's Python and every Blender the tests start do.
  "$PYTHON" -m pip install -q --disable-pip-version-check --no-compile \
    --target "$build/usr/local/lib/python$python_version/dist-packages" \
    --python-version "$python_version" --only-binary=:all: $(pip_requirements) ||
    setup_failed "pip could not fetch $(pip_requirements | paste -sd ' ') for Python $python_version (is PyPI reachable?)"
  touch "$build/$STAMP"
}

# The root's name: what goes into it and how it is built.
if [ "$COMMAND" != __inside ]; then
  KEY=$({ echo "$SUITE"; echo "$APT_CONF"; packages; pip_requirements; declare -f build_root; } |
        sha256sum | cut -c1-16)
  ROOT=$CACHE/$SUITE-$KEY
fi

ensure() {
  mkdir -p "$CACHE"
  exec 9>"$CACHE/.lock"
  flock 9  # one build at a time; a waiting run finds the root finished
  local start=$SECONDS
  if [ -f "$ROOT/$STAMP" ]; then
    echo "real-blender: using the cached $DEBIAN root $ROOT, Blender $(blender_version "$ROOT")"
    return
  fi
  host_tools
  echo "real-blender: building the $DEBIAN root $ROOT (debootstrap $SUITE from $MIRROR, then $(packages | wc -l) packages)"
  local build=$ROOT.partial
  rm -rf --one-file-system "$build" "$ROOT"
  build_root "$build"
  mv "$build" "$ROOT"
  echo "real-blender: built the $DEBIAN root, Blender $(blender_version "$ROOT"), in $((SECONDS - start)) s"
  # This suite's roots of other package lists, and its half-built leftovers, are stale now (other
  # suites' roots are not): each is removed unless a run (from another checkout, say) is using it,
  # which holds its lock shared.
  local old
  for old in "$CACHE/$SUITE"-*/; do
    old=${old%/}
    [ "$old" = "$ROOT" ] ||
      { flock -n -x 8 && rm -rf --one-file-system "$old" "$old.in-use"; } 8>>"$old.in-use" || true
  done
}

# Run a command inside a root, in a private mount namespace (its mounts vanish with it).
enter() {
  unshare --mount --propagation private "$HERE/root.sh" __inside "$@"
}

inside() {
  local root=$1
  shift
  mount -t proc proc "$root/proc"
  mount --rbind /dev "$root/dev"
  mount -t tmpfs tmpfs "$root/tmp"
  # The checkout at its own path, and its git folders when they live elsewhere (a worktree's do).
  local folders=("$CHECKOUT") folder
  for folder in $(git -C "$CHECKOUT" rev-parse --path-format=absolute --git-dir --git-common-dir 2>/dev/null); do
    case "$folder" in "$CHECKOUT"/*) ;; *) folders+=("$folder") ;; esac
  done
  for folder in "${folders[@]}"; do
    mkdir -p "$root$folder"
    mount --bind "$folder" "$root$folder"
  done
  exec chroot "$root" env -i PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    HOME=/root LANG=C.UTF-8 "$@"
}

case "$COMMAND" in
  ensure) [ $# = 0 ] || usage; ensure ;;
  run)
    [ $# -gt 0 ] || usage
    [ -f "$ROOT/$STAMP" ] ||
      { echo "real-blender: no finished $DEBIAN root at $ROOT; run '$0 ensure $SUITE' first" >&2; exit 1; }
    exec 8>>"$ROOT.in-use"
    flock -s 8  # kept by the command: no build from another checkout removes the root under it
    enter "$ROOT" "$@"
    ;;
  __inside) shift; inside "$@" ;;
  *) usage ;;
esac
