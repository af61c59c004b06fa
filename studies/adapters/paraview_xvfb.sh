#!/bin/sh
# ParaView's adapter as the report card runs it: pvbatch under Xvfb, with the python3-paraview that
# `.ci/setup paraview` unpacked into PARAVIEW_PREFIX (default /opt/vrquad/python3-paraview) first on
# its PYTHONPATH (Debian 12 cannot install it beside python3-vtk9).
#
#   paraview_xvfb.sh [paraview_render.py's arguments]
#   paraview_xvfb.sh --installed     exit 0 when pvbatch and that python3-paraview are there
#
# xvfb-run -a takes the first free display from a start of this shell's pid, so that the two
# renders certify runs at once do not race for one. pvbatch then sometimes finds no X server
# ("bad X server connection": about 1 render in 20 while the card runs alone, and three times in a
# row for one render while CTest ran the whole suite beside it, cause not found): such a run is
# started again, at most twice, a second later each time; any other failure, or a third one, is
# the adapter's exit status.
python="${PARAVIEW_PREFIX:-/opt/vrquad/python3-paraview}/usr/lib/python3/dist-packages"
if [ "${1:-}" = --installed ]; then
  command -v pvbatch > /dev/null && test -d "$python/paraview"
  exit
fi
here=$(dirname "$0")
err=$(mktemp)
trap 'rm -f "$err"' EXIT
for attempt in 1 2 3; do
  PYTHONPATH="$python" xvfb-run -a -n $(($$ % 30000 + 100 + 7 * attempt)) -s '-screen 0 2048x2048x24' \
    pvbatch "$here/paraview_render.py" "$@" 2> "$err"
  status=$?
  [ $status -ne 0 ] && grep -q "bad X server connection" "$err" || break
  echo "paraview_xvfb: no X server (attempt $attempt): starting again" >&2
  sleep $attempt
done
cat "$err" >&2
exit $status
