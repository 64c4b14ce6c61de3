#!/usr/bin/env bash
# Builds the three container images from nothing (FROM scratch: no base image, no registry):
#
#   neurosym-server   neurosym-server + the neurosym CLI: one multi-call binary (neurosym-bundle,
#                     installed as neurosym-server, with neurosym a symlink to it: one copy of
#                     zenoh, tokio, ... instead of two), deploy/ configs in /etc/neurosym
#   neurosym-train    neurosym-train
#   zenohd            zenohd 1.10.2 (the build CI makes) with deploy/zenohd.json5
#
# Each image holds its binaries (stripped), exactly the shared libraries `ldd` lists for them, the CA
# certificates, an /etc/passwd and /etc/group naming the non-root user `neurosym` (10001), and
# an empty /models owned by it (a new named volume mounted there takes that owner). Then it prints
# the image sizes and what makes them up. Run after `cargo build --release -p neurosym-bundle -p
# neurosym-train` and with zenohd built (.ci/run builds both).
#
#   deploy/docker/build.sh                # tag :latest
#   TAG=dev deploy/docker/build.sh        # tag :dev
#
# Environment: NEUROSYM_BIN (the release binaries, default $CARGO_TARGET_DIR/release or
# target/release), ZENOHD (default: on PATH or CI's cache), TAG, DOCKER (default docker; podman
# works too, tests/containers/podman-kube.sh builds with it), IMAGES (which to build, default
# "neurosym-server neurosym-train zenohd").
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BIN="${NEUROSYM_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release}"
ZENOHD="${ZENOHD:-$(command -v zenohd || echo "$HOME/.cache/neurosym/zenohd-1.10.2-tcp-tls/bin/zenohd")}"
TAG="${TAG:-latest}"
DOCKER="${DOCKER:-docker}"
# With DOCKER=podman: the docker image format, which keeps the server's HEALTHCHECK (podman's
# default, OCI, drops it).
export BUILDAH_FORMAT="${BUILDAH_FORMAT:-docker}"
IMAGES="${IMAGES:-neurosym-server neurosym-train zenohd}"
CA="${CA_CERTS:-/etc/ssl/certs/ca-certificates.crt}"
UID_="10001"

log() { printf '[images] %s\n' "$*" >&2; }
die() { log "error: $*"; exit 2; }

[ -f "$CA" ] || die "CA certificates $CA missing (apt-get install ca-certificates)"
command -v strip >/dev/null || die "strip missing (apt-get install binutils)"
WORK="$(mktemp -d /tmp/nsym-images.XXXXXX)"
trap 'rm -rf "$WORK"' EXIT

# libs BINARY...: every shared library ldd lists for the binaries (resolved paths), once each.
libs() {
  local b
  for b in "$@"; do
    ldd "$b" | awk '$2 == "=>" && $3 ~ /^\// { print $3 } $1 ~ /^\// { print $1 }'
  done | sort -u
}

# rootfs DIR BINARY[=NAME]...: the image's file tree (each binary in /usr/local/bin, as NAME when
# given), packed as DIR.tar with numeric owners.
rootfs() {
  local dir="$1" spec b name lib bins=(); shift
  mkdir -p "$dir/usr/local/bin" "$dir/etc/ssl/certs" "$dir/etc/neurosym" "$dir/models" "$dir/tmp"
  for spec in "$@"; do
    b="${spec%%=*}" name="$(basename "${spec%%=*}")"
    [ "$spec" = "$b" ] || name="${spec#*=}"
    [ -x "$b" ] || die "$b missing (cargo build --release; zenohd: see .ci/run)"
    bins+=("$b")
    install -m 0755 "$b" "$dir/usr/local/bin/$name"
    # The symbol tables (release builds keep them) are a quarter of each binary; panics still
    # name their source location.
    strip --strip-all "$dir/usr/local/bin/$name"
  done
  for lib in $(libs "${bins[@]}"); do
    mkdir -p "$dir$(dirname "$lib")"
    cp -L "$lib" "$dir$lib"
  done
  cp "$CA" "$dir/etc/ssl/certs/ca-certificates.crt"
  printf 'root:x:0:0:root:/nonexistent:/nonexistent\nneurosym:x:%s:%s:neurosym:/nonexistent:/nonexistent\n' \
    "$UID_" "$UID_" >"$dir/etc/passwd"
  printf 'root:x:0:\nneurosym:x:%s:\n' "$UID_" >"$dir/etc/group"
  chmod 1777 "$dir/tmp"
  # Fixed modes and times, so the same inputs give the same layer.
  find "$dir" -exec touch -h -d '2000-01-01T00:00:00Z' {} +
  # What takes the space (printed with the sizes at the end): every file of 64 kB or more.
  find "$dir" -type f -size +63k -printf '%s %P\n' | sort -rn |
    awk '{ printf "      %7.1f MB  /%s\n", $1 / 1e6, $2 }' >"$dir.contents"
  tar --sort=name --numeric-owner --owner=0 --group=0 --mtime='2000-01-01T00:00:00Z' \
    -C "$dir" --exclude=./models -cf "$dir.tar" .
  # /models belongs to the user, so the trainer may write into a fresh volume there.
  tar --numeric-owner --owner="$UID_" --group="$UID_" --mtime='2000-01-01T00:00:00Z' \
    -C "$dir" -rf "$dir.tar" ./models
}

# image NAME DOCKERFILE-TAIL: builds NAME:TAG from $WORK/NAME.tar plus the given instructions.
image() {
  local name="$1" ctx="$WORK/$1.context"
  mkdir -p "$ctx"
  mv "$WORK/$name.tar" "$ctx/rootfs.tar"
  {
    echo "FROM scratch"
    echo "ADD rootfs.tar /"
    echo "USER $UID_:$UID_"
    echo "WORKDIR /"
    echo "ENV PATH=/usr/local/bin SSL_CERT_FILE=/etc/ssl/certs/ca-certificates.crt"
    echo "STOPSIGNAL SIGTERM"
    printf '%s\n' "$2"
  } >"$ctx/Dockerfile"
  log "building $name:$TAG"
  # The classic builder: FROM scratch + ADD needs nothing BuildKit adds (nor its images).
  DOCKER_BUILDKIT=0 "$DOCKER" build -t "$name:$TAG" "$ctx" >"$WORK/$name.log" 2>&1 ||
    { cat "$WORK/$name.log" >&2; die "building $name failed"; }
}

for name in $IMAGES; do
  case "$name" in
    neurosym-server)
      mkdir -p "$WORK/$name/etc/neurosym"
      cp "$ROOT"/deploy/zenoh-{server,client}{,-secure}.json5 "$ROOT/deploy/zenoh-peer.json5" "$WORK/$name/etc/neurosym/"
      cp "$ROOT/deploy/server.example.toml" "$WORK/$name/etc/neurosym/server.toml"
      # The multi-call binary runs the CLI when started as `neurosym`.
      mkdir -p "$WORK/$name/usr/local/bin"
      ln -s neurosym-server "$WORK/$name/usr/local/bin/neurosym"
      rootfs "$WORK/$name" "$BIN/neurosym-bundle=neurosym-server"
      image "$name" '
ENV NEUROSYM_SERVE_CONFIG=/etc/neurosym/server.toml NEUROSYM_MODELS_DIR=/models NEUROSYM_PROBE_LISTEN=127.0.0.1:7449 ZENOH_CONFIG=/etc/neurosym/zenoh-server.json5 RUST_LOG=info,zenoh=warn
VOLUME /models
HEALTHCHECK --interval=2s --timeout=3s --start-period=10s --retries=2 CMD ["/usr/local/bin/neurosym-server", "probe"]
ENTRYPOINT ["/usr/local/bin/neurosym-server"]'
      ;;
    neurosym-train)
      rootfs "$WORK/$name" "$BIN/neurosym-train"
      image "$name" '
ENV NEUROSYM_DATA=/data RAYON_NUM_THREADS=1
VOLUME /models
ENTRYPOINT ["/usr/local/bin/neurosym-train"]'
      ;;
    zenohd)
      "$ZENOHD" --version 2>/dev/null | grep -q '1\.10\.2' || die "$ZENOHD is not zenohd 1.10.2"
      mkdir -p "$WORK/$name/etc/neurosym"
      cp "$ROOT"/deploy/zenohd{,-secure}.json5 "$WORK/$name/etc/neurosym/"
      rootfs "$WORK/$name" "$ZENOHD"
      image "$name" '
EXPOSE 7447
ENTRYPOINT ["/usr/local/bin/zenohd"]
CMD ["-c", "/etc/neurosym/zenohd.json5"]'
      ;;
    *) die "unknown image $name" ;;
  esac
done

log "sizes:"
for name in $IMAGES; do
  "$DOCKER" image inspect -f '{{.Size}} {{.Id}}' "$name:$TAG" |
    awk -v n="$name:$TAG" '{ sub(/^sha256:/, "", $2); printf "  %-24s %7.1f MB  %s\n", n, $1 / 1e6, substr($2, 1, 12) }'
  cat "$WORK/$name.contents"

done
