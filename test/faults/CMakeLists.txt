# Fault and deployment tests: tracker / daemon killed mid-task, three machines in network
# namespaces, a lossy network, log playback. Python scripts in the tools' venv; real processes under the
# supervisor, udpm ttl=0 on ports 7800-7819 (one per script) or private network namespaces.
set(HE_VENV_PY ${CMAKE_SOURCE_DIR}/.venv/bin/python)

function(handeye_fault_test name timeout)
  set(labels "integration;faults")
  if(ARGN)
    list(APPEND labels ${ARGN})
  endif()
  add_test(NAME ${name} COMMAND ${HE_VENV_PY} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.py
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} LABELS "${labels}"
    ENVIRONMENT "HANDEYE_ROOT=${CMAKE_SOURCE_DIR};HANDEYE_BUILD=${CMAKE_BINARY_DIR};PYTHONPATH=${CMAKE_SOURCE_DIR}/tools;PYTHONDONTWRITEBYTECODE=1")
  handeye_serial_if_realtime(${name} "${labels}")
endfunction()

handeye_fault_test(test_faults_tracker_kill 120)
handeye_fault_test(test_faults_daemon_kill  120)
handeye_fault_test(test_faults_netns       120)
handeye_fault_test(test_faults_loss        1500)
handeye_fault_test(test_faults_plant_kill  120)
handeye_fault_test(test_faults_tracker_stop 120)
handeye_fault_test(test_faults_views       240)
handeye_fault_test(test_faults_stop_lost   300)
# the replays are quick: also run by the sanitizer build (label asan) on its binaries
handeye_fault_test(test_faults_playback    60 asan)
