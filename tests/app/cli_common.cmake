# Shared by the cli_*.cmake ctest scripts (include() after WORK_DIR and
# GLINT are set): a fresh WORK_DIR, expect_files() and run().
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

# Fails unless WORK_DIR holds exactly the files in ARGN.
function(expect_files)
  file(GLOB _have RELATIVE "${WORK_DIR}" "${WORK_DIR}/*" "${WORK_DIR}/.*")
  list(SORT _have)
  set(_want ${ARGN})
  list(SORT _want)
  if(NOT "${_have}" STREQUAL "${_want}")
    message(FATAL_ERROR "files in ${WORK_DIR}: [${_have}], expected [${_want}]")
  endif()
endfunction()

# run(<expected exit> <stderr regex or ""> args...)
function(run want_rc want_err)
  execute_process(COMMAND "${GLINT}" ${ARGN}
    WORKING_DIRECTORY "${WORK_DIR}"
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("glint ${ARGN} -> ${rc}: ${out}${err}")
  if(NOT rc STREQUAL "${want_rc}")
    message(FATAL_ERROR "exit code ${rc}, expected ${want_rc}\nstdout: ${out}\nstderr: ${err}")
  endif()
  if(want_err AND NOT err MATCHES "${want_err}")
    message(FATAL_ERROR "stderr does not match '${want_err}': ${err}")
  endif()
endfunction()
