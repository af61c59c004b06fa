#!/bin/sh
# A deliberately broken external renderer for tests/studies/external_renderer.cmake.
# Usage: broken_renderer.sh MODE VRQUAD SCENE IMAGE. Levels 0-2 are rendered correctly by
# `VRQUAD render` (so verify has levels to keep); from level 3 on it fails in the way MODE names:
#   crash   complains on stderr and exits 3      hang  sleeps far past any timeout
#   size    writes an image 16 bytes too short   none  exits 0 without writing an image
#   nan     writes NaN in every channel
mode=$1 vrquad=$2 scene=$3 image=$4
level=$(basename "$(dirname "$image")")
case $level in
  level_0|level_1|level_2) exec "$vrquad" render "$scene" -o "$image" ;;
esac
case $mode in
  crash) echo "broken_renderer: simulated crash while reading $scene" >&2; exit 3 ;;
  hang) echo "broken_renderer: hanging" >&2; sleep 300 ;;
  size) "$vrquad" render "$scene" -o "$image" > /dev/null && truncate -s -16 "$image" ;;
  none) echo "broken_renderer: done (but no image)" ;;
  nan) "$vrquad" render "$scene" -o "$image" > /dev/null && size=$(stat -c %s "$image") &&
       head -c "$size" /dev/zero | tr '\000' '\377' > "$image" ;;
esac
