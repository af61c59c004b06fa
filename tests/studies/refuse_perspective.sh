#!/bin/sh
# A renderer without perspective, for certify's CTest: refuses a perspective scene as the protocol
# asks (exit 2, "refused" on stderr) and hands every other one to the command after the scene.
#   refuse_perspective.sh SCENE COMMAND [ARG ...]
scene=$1
shift
if grep -q '"perspective"' "$scene"; then
  echo "refuse_perspective: refused: no perspective projection" >&2
  exit 2
fi
exec "$@"
