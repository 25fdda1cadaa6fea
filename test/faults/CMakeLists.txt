# Fault and deployment tests: tracker / daemon killed mid-task, three machines in network
# namespaces, a lossy network, log playback. Python scripts in the tools' venv; real processes under the
# supervisor, udpm ttl=0 on ports 7800-7819 (one per script) or private network namespaces.
# the freeze credit alone, no system
handeye_py_test(test_faults_freeze_credit "faults" 30)
handeye_py_test(test_faults_tracker_kill "integration;faults" 120)
handeye_py_test(test_faults_daemon_kill "integration;faults" 120)
handeye_py_test(test_faults_netns "integration;faults" 120)
handeye_py_test(test_faults_loss "integration;faults" 1500)
handeye_py_test(test_faults_plant_kill "integration;faults" 120)
handeye_py_test(test_faults_tracker_stop "integration;faults" 120)
handeye_py_test(test_faults_views "integration;faults" 240)
handeye_py_test(test_faults_stop_lost "integration;faults" 300)
# the replays are quick: also run by the sanitizer build (label asan) on its binaries
handeye_py_test(test_faults_playback "integration;faults;asan" 60)
