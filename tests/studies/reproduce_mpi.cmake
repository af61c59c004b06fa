# mpirun -n RANKS vrquad reproduce --quick FLAGS --out OUT, then compare_runs.py: the same CSV cells
# (times and rates aside) and the same expectations as the one-process run in REFERENCE, but for the
# studies SKIPPED names.
# --oversubscribe: for more ranks than this machine has cores; --bind-to none: Open MPI would otherwise
# pin each rank, and every thread of its studies, to one core.
file(REMOVE_RECURSE "${OUT}")
separate_arguments(FLAGS)
execute_process(COMMAND ${MPIEXEC} --oversubscribe --bind-to none -n ${RANKS} ${VRQUAD} reproduce --quick ${FLAGS} --out ${OUT}
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "mpirun -n ${RANKS} vrquad reproduce exited with ${rc}")
endif()
# SKIPPED: studies the reference ran and this run leaves out (compare_runs.py --skipped).
set(skipped "")
if(SKIPPED)
  set(skipped --skipped ${SKIPPED})
endif()
execute_process(COMMAND ${PYTHON} ${COMPARE} ${skipped} ${REFERENCE} ${OUT} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the run over ${RANKS} ranks differs from the one-process run")
endif()
