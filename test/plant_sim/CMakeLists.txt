handeye_check_test(NAME test_plant SOURCES test_plant.c LIBS handeye_plant TIMEOUT 240)
handeye_check_test(NAME test_plant_lcm SOURCES test_plant_lcm.c LIBS hecommon handeye_lcmtypes
  LABELS integration TIMEOUT 120)
add_dependencies(test_plant_lcm handeye-plant)
handeye_check_test(NAME test_blocks SOURCES test_blocks.c LIBS handeye_plant TIMEOUT 120)
# The stereo frame as its message: the plant's code allocates nothing per frame, counted through a
# malloc wrapper (see test_sim_frame.c).
handeye_check_test(NAME test_sim_frame SOURCES test_sim_frame.c LIBS handeye_plant TIMEOUT 60)
target_link_options(test_sim_frame PRIVATE -Wl,--wrap=malloc)
handeye_py_test(test_plant_gripper_tool "integration" 60)
# The blocks and the gripper's boxes in the images (sim_camera_render_boxes).
handeye_check_test(NAME test_render_boxes SOURCES test_render_boxes.c LIBS handeye_plant TIMEOUT 120)
# The slot's pocket of config/scenes/drive_slot.ini: enters when aligned, jams when not (sim_cavity).
handeye_check_test(NAME test_cavity SOURCES test_cavity.c LIBS handeye_plant TIMEOUT 120)
