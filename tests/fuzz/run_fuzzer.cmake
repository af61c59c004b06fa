# Copies the seed corpus and runs the fuzzer on it for SECONDS; any crash, leak, sanitizer report,
# timeout (10 s per input) or allocation above 2 GB fails the test and leaves the input beside it.
file(REMOVE_RECURSE "${CORPUS}")
file(COPY "${SEEDS}/" DESTINATION "${CORPUS}")
get_filename_component(dir "${CORPUS}" DIRECTORY)
get_filename_component(here "${CMAKE_CURRENT_LIST_FILE}" DIRECTORY)
execute_process(COMMAND ${CMAKE_COMMAND} -E env "LSAN_OPTIONS=suppressions=${here}/lsan.supp:print_suppressions=0"
                        "${FUZZER}" -max_total_time=${SECONDS} -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048
                        -print_final_stats=1 -artifact_prefix=${dir}/ "${CORPUS}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
string(REGEX MATCH "stat::number_of_executed_units: *[0-9]+" runs "${err}")
message("${runs}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "fuzzer ${FUZZER} failed (${rc}):\n${err}")
endif()
