# System tests: the supervisor, the CLI, record/play, plot and the demo, as Python scripts run
# by the tools' venv. Integration tests use real processes over udpm with ttl=0 on ports of
# their own (7780-7799, 7820-7831: one per script), or private network namespaces.
# the C side of the channel list, compared with hetools.channels by test_system_names
add_executable(channels_dump channels_dump.c)
target_compile_options(channels_dump PRIVATE ${HANDEYE_WARN})
target_link_libraries(channels_dump PRIVATE hecommon)
set_target_properties(channels_dump PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test)

handeye_py_test(test_system_config    "unit;system"        60)
handeye_py_test(test_system_names     "unit;system"        60)
handeye_py_test(test_system_plot      "unit;system"        120)
handeye_py_test(test_system_timing    "unit;system"        60)
handeye_py_test(test_system_score_disk "unit;system"       60)
handeye_py_test(test_system_tower_score "unit;system"      60)
handeye_py_test(test_system_supervisor "integration;system" 120)
handeye_py_test(test_system_crashloop "integration;system" 120)
handeye_py_test(test_system_hang      "integration;system" 120)
handeye_py_test(test_system_sigint    "integration;system" 120)
handeye_py_test(test_system_recordplay "integration;system" 120)
handeye_py_test(test_system_requests  "integration;system" 120)
handeye_py_test(test_system_stations  "integration;system" 120)
handeye_py_test(test_system_trajectory "integration;system" 700)
handeye_py_test(test_system_netns     "integration;system" 120)
handeye_py_test(test_system_demo      "integration;system" 180)
handeye_py_test(test_system_tower     "integration;system" 300)
# the real system under the supervisor: skills to < 1 mm / 1 deg TRUE error, a camera bumped
# mid-run (ports 7792-7797, images on the next port of each), from images with the ground
# truth off (7820/7821), calibration from a bad start (7822/7823)
handeye_py_test(test_system_position  "integration;system" 150)
handeye_py_test(test_system_pose      "integration;system" 150)
handeye_py_test(test_system_bump      "integration;system" 170)
handeye_py_test(test_system_unstable  "integration;system" 200)
handeye_py_test(test_system_truth_off "integration;system" 200)
handeye_py_test(test_system_calibrate "integration;system" 320)
# online calibration: a camera bumped 5 cm / 8 deg during the square, on and off (ports 7880-7883)
handeye_py_test(test_system_online   "integration;system" 700)
# recorded cameras (record-video, source = video) against the bus, the real plant (7824/7825)
handeye_py_test(test_system_video     "integration;system" 150)
# the operator's window under Xvfb (xvfb-run, xdotool) with the real plant (ports 7830-7831)
handeye_py_test(test_system_view      "integration;system" 120)
# the screwdriver on the screw (config/tasks/screwdriver.task) through the demo: port 7860/7861
handeye_py_test(test_system_screwdriver "integration;system" 300)
# the disk into its drive's slot, from images, the daemon's camera 1 off (ports 7852/7853)
handeye_py_test(test_system_disk_slot "integration;system" 320)

# make soak (not part of make test): the square for 10 minutes with random 3 cm / 3 deg camera
# bumps, online calibration on (ports 7884/7885; docs/system.md)
add_custom_target(soak
  COMMAND ${CMAKE_COMMAND} -E env HANDEYE_ROOT=${CMAKE_SOURCE_DIR} HANDEYE_BUILD=${CMAKE_BINARY_DIR}
    PYTHONPATH=${CMAKE_SOURCE_DIR}/tools:${CMAKE_SOURCE_DIR}/test/lib PYTHONDONTWRITEBYTECODE=1
    ${CMAKE_SOURCE_DIR}/.venv/bin/python ${CMAKE_CURRENT_SOURCE_DIR}/soak_online.py
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} USES_TERMINAL)
