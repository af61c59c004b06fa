#!/bin/sh
# ParaView's adapter as the report card runs it: pvbatch under Xvfb, with the python3-paraview that
# `.ci/setup paraview` unpacked into PARAVIEW_PREFIX (default /opt/vrquad/python3-paraview) first on
# its PYTHONPATH (Debian 12 cannot install it beside python3-vtk9).
#
#   paraview_xvfb.sh [paraview_render.py's arguments]
#   paraview_xvfb.sh --installed     exit 0 when pvbatch and that python3-paraview are there
#
# The X server as the VTK adapter starts its own (shared_process.own_x_server), -noreset above
# all: pvbatch opens and closes a probe connection before its real one, and a server that reset
# when the probe left dropped the real one ("bad X server connection", 1 render in 6 two at a
# time, three in a row under CTest's load). --no-mpi: one process renders, and without MPI's start-up it starts sooner.
python="${PARAVIEW_PREFIX:-/opt/vrquad/python3-paraview}/usr/lib/python3/dist-packages"
if [ "${1:-}" = --installed ]; then
  command -v pvbatch > /dev/null && test -d "$python/paraview"
  exit
fi
here=$(dirname "$0")
PYTHONPATH="$python" exec xvfb-run -a -n $(($$ % 30000 + 100)) -s '-screen 0 2048x2048x24 -noreset' \
  pvbatch --no-mpi "$here/paraview_render.py" "$@"
