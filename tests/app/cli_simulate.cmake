# ctest script: the real `glint simulate` binary, end to end.
#   cmake -DGLINT=<path to glint> -DWORK_DIR=<scratch dir> -P cli_simulate.cmake
# A bad scenario: exit 2, one line on stderr naming file, line and key, and
# nothing created. A good one: exit 0, the documented files, and `glint
# detect` on a simulated trace writes exactly the simulator's events.
cmake_minimum_required(VERSION 3.25)

include("${CMAKE_CURRENT_LIST_DIR}/cli_common.cmake")

# The robot (line 2) has no profile: a typo, `profil`, on line 3.
file(WRITE "${WORK_DIR}/bad.toml" "duration_s = 1\n[[robot]]\nprofil = \"paper:54\"\n")
run(2 "^glint simulate: bad.toml:2:1: key 'robot\\[0\\].profile': missing [^\n]*\n$" simulate bad.toml --out out)
expect_files(bad.toml)

file(WRITE "${WORK_DIR}/bad.toml" "duration_s = 1\nspeed = 3\n[[robot]]\nprofile = \"paper:54\"\n")
run(2 "^glint simulate: bad.toml:2:[0-9]+: key 'speed': unknown key\n$" simulate bad.toml --out out)
expect_files(bad.toml)

# A good scenario: 3 s, a wheel held while driven.
file(WRITE "${WORK_DIR}/good.toml"
  "duration_s = 3\n[arena]\nwalls = false\nheight_mm = 3000\n"
  "[[robot]]\nprofile = \"paper:28\"\nheading_deg = 90\n"
  "[[robot.command]]\nat_s = 0\nspeed_mm_s = [250, 250]\n"
  "[[robot.command]]\nat_s = 1\nblock = \"right\"\n"
  "[[robot.command]]\nat_s = 2\nunblock = \"right\"\n")
file(REMOVE "${WORK_DIR}/bad.toml")
run(0 "" simulate good.toml --out out --threads 1)
expect_files(good.toml out)
foreach(_f summary.json scenario.toml paper-28/left.trace.csv paper-28/right.trace.csv
        paper-28/left.events.csv paper-28/right.events.csv paper-28/truth.json)
  if(NOT EXISTS "${WORK_DIR}/out/${_f}")
    message(FATAL_ERROR "missing out/${_f}")
  endif()
endforeach()
foreach(_w left right)
  run(0 "" detect out/paper-28/${_w}.trace.csv --events ${_w}.events.csv --summary ${_w}.summary.json)
  file(READ "${WORK_DIR}/${_w}.events.csv" _detect)
  file(READ "${WORK_DIR}/out/paper-28/${_w}.events.csv" _sim)
  if(NOT _detect STREQUAL _sim)
    message(FATAL_ERROR "glint detect on the ${_w} trace differs from the simulator's events")
  endif()
endforeach()
file(READ "${WORK_DIR}/out/paper-28/right.events.csv" _ev)
if(NOT _ev MATCHES ",stall_start,0\n")
  message(FATAL_ERROR "the held right wheel was not reported as stalled")
endif()
