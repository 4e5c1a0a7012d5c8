# ctest script: the real `glint detect` binary, end to end.
#   cmake -DGLINT=<path to glint> -DWORK_DIR=<scratch dir> -P cli_detect.cmake
cmake_minimum_required(VERSION 3.25)

include("${CMAKE_CURRENT_LIST_DIR}/cli_common.cmake")

# A non-number on line 4 (line 1 is a comment, line 2 the header).
file(WRITE "${WORK_DIR}/bad.csv" "# trace\nsample,adc\n0,100\n1,abc\n2,101\n")
run(2 "^glint detect: bad.csv:4: 'abc' in column adc is not an integer\n$"
    detect bad.csv --events ev.csv --summary sum.json)
expect_files(bad.csv)

# Out of range for 8 bits.
file(WRITE "${WORK_DIR}/bad.csv" "adc\n100\n256\n")
run(2 "bad.csv:3: .*out of range" detect bad.csv --events ev.csv --summary sum.json)
expect_files(bad.csv)

# Missing file.
run(2 "missing.csv" detect missing.csv --events ev.csv --summary sum.json)
expect_files(bad.csv)

# Bad option (CLI11's message).
run(2 "mode" detect bad.csv --events ev.csv --summary sum.json --mode sideways)
expect_files(bad.csv)

# A good trace: both outputs, nothing else.
set(_rows "sample,adc,driven\n")
foreach(i RANGE 0 999)
  string(APPEND _rows "${i},100,1\n")
endforeach()
file(WRITE "${WORK_DIR}/good.csv" "${_rows}")
file(REMOVE "${WORK_DIR}/bad.csv")
run(0 "" detect good.csv --events ev.csv --summary sum.json)
expect_files(good.csv ev.csv sum.json)
file(READ "${WORK_DIR}/sum.json" _json)
string(JSON _samples GET "${_json}" samples)
if(NOT _samples EQUAL 1000)
  message(FATAL_ERROR "summary samples = ${_samples}, expected 1000")
endif()
file(STRINGS "${WORK_DIR}/ev.csv" _ev LIMIT_COUNT 1)
if(NOT _ev STREQUAL "sample,event,value")
  message(FATAL_ERROR "events header is '${_ev}'")
endif()
