#!/usr/bin/env bash
# Validates deploy/k8s/*.yaml offline against a pinned Kubernetes schema (kubernetes-validate,
# strict: unknown fields fail). No cluster is needed or contacted.
#   deploy/k8s/validate.sh
set -euo pipefail
cd "$(dirname "$0")"
K8S_VERSION="${K8S_VERSION:-1.33.0}"
VALIDATOR_VERSION="1.37.0" # the PyPI release, which carries the schemas up to 1.37
if ! kubernetes-validate --version 2>/dev/null | grep -qx "$VALIDATOR_VERSION"; then
  python3 -m pip install --user --quiet "kubernetes-validate==$VALIDATOR_VERSION"
  export PATH="$HOME/.local/bin:$PATH"
fi
kubernetes-validate --strict -k "$K8S_VERSION" ./*.yaml
